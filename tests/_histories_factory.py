"""Build small ``histories.h5`` files directly, following the layout ``vts simulate`` writes.

For tests of everything downstream of the solver (``vts evolve``, ``vts report``): give it arrays
with known distributions, get a file with exactly the contracted layout.

Example::

    from _histories_factory import Channel, write_histories   # tests/ is on sys.path under pytest
    write_histories(path, histories=h, probability=p, channels=[Channel("derailment_left",
                    units="1", limit_kind="upper", limit_upper=0.8)], positions=s, speeds=[97.2])
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import h5py
import numpy as np

from vtsafety.io.hdf5 import add_dataset, add_dimension, sha256_text, write_provenance

_STR = h5py.string_dtype(encoding="utf-8")

SCENARIO_YAML = "# synthetic histories for tests\nname: synthetic\n"


@dataclass(frozen=True)
class Channel:
    """One channel's metadata (limits in the channel unit; NaN = no limit on that side)."""

    name: str
    units: str = "1"
    description: str = ""
    limit_kind: str = "upper"
    limit_upper: float = math.nan
    limit_lower: float = math.nan


#: The paper's seven index channels with the paper's section 3.2 limits.
PAPER_CHANNELS = (
    Channel("load_reduction_left", "1", "Wheel load reduction rate, left wheels", "upper", 0.3),
    Channel("load_reduction_right", "1", "Wheel load reduction rate, right wheels", "upper", 0.3),
    Channel("derailment_left", "1", "Derailment coefficient Q/P, left wheels", "upper", 0.15),
    Channel("derailment_right", "1", "Derailment coefficient Q/P, right wheels", "upper", 0.15),
    Channel("wheelset_lateral_force", "N", "Wheelset lateral force H", "absolute", 13e3),
    Channel("carbody_acc_vertical", "m/s^2", "Car-body vertical acceleration", "absolute", 0.5),
    Channel("carbody_acc_lateral", "m/s^2", "Car-body lateral acceleration", "two_sided", 1.0, -1.0),
)


def write_histories(
    path: str | Path,
    *,
    histories: np.ndarray,
    probability: np.ndarray,
    channels: Sequence[Channel],
    positions: np.ndarray,
    speeds: Sequence[float] = (97.22,),
    status: np.ndarray | None = None,
    status_reason: np.ndarray | None = None,
    extreme_max: np.ndarray | None = None,
    extreme_min: np.ndarray | None = None,
    theta: np.ndarray | None = None,
    sampling_method: str = "sobol",
    complete: bool = True,
    scenario_yaml: str = SCENARIO_YAML,
    seed: str = "12345",
) -> Path:
    """Write a histories file.

    Parameters
    ----------
    histories : float64[speed, point, channel, position]
        (a 3-D array [point, channel, position] is taken as one speed).
    probability : float64[point]
    channels : sequence of Channel
    positions : float64[position] [m]
    status : int8[speed, point], optional
        Default all 1 (ok).  Histories of status-2 samples are overwritten with NaN, as the
        simulator leaves them.
    extreme_max, extreme_min : float64[speed, point, channel], optional
        Default: max/min of each history.
    """
    path = Path(path)
    h = np.asarray(histories, dtype=float)
    if h.ndim == 3:
        h = h[None]
    n_s, n_p, n_c, n_x = h.shape
    assert len(channels) == n_c and len(speeds) == n_s and len(positions) == n_x
    status = np.ones((n_s, n_p), dtype=np.int8) if status is None else np.asarray(status, dtype=np.int8)
    if status_reason is None:
        status_reason = np.where(status == 2, "synthetic failure", "").astype(object)
    h = h.copy()
    h[status == 2] = np.nan
    with np.errstate(invalid="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        emax = np.nanmax(h, axis=3) if extreme_max is None else np.asarray(extreme_max, float)
        emin = np.nanmin(h, axis=3) if extreme_min is None else np.asarray(extreme_min, float)
    if theta is None:
        theta = np.zeros((n_p, 8))
    with h5py.File(path, "w") as f:
        write_provenance(f, kind="histories", scenario_yaml=scenario_yaml, seed=seed)
        f.attrs["sampling_method"] = sampling_method
        f.attrs["samples_sha256"] = sha256_text("samples:" + scenario_yaml)
        add_dimension(f, "speed", np.asarray(speeds, float), units="m/s", description="Running speed")
        add_dimension(f, "point", np.arange(n_p, dtype=np.int64), units="1", description="Representative point k")
        add_dimension(f, "channel", np.array([c.name for c in channels], dtype=_STR), units="", description="Channel names")
        add_dimension(f, "position", np.asarray(positions, float), units="m", description="Running distance")
        add_dataset(f, "probability", np.asarray(probability, float), units="1", dims=("point",),
                    description="Assigned probability P_k")  # fmt: skip
        add_dataset(f, "theta", np.asarray(theta, float), units="rad", dims=("point", "variable"),
                    description="Random variables of each point")  # fmt: skip
        ds = add_dataset(f, "histories", shape=h.shape, dtype="f8", chunks=(1, 1, 1, n_x), fillvalue=np.nan,
                         units="channel unit", dims=("speed", "point", "channel", "position"),
                         description="Channel histories")  # fmt: skip
        ds[...] = h
        add_dataset(f, "extreme_max", emax, units="channel unit", dims=("speed", "point", "channel"),
                    description="Maximum over the evaluation window")  # fmt: skip
        add_dataset(f, "extreme_min", emin, units="channel unit", dims=("speed", "point", "channel"),
                    description="Minimum over the evaluation window")  # fmt: skip
        add_dataset(f, "status", status, units="1", dims=("speed", "point"),
                    description="0 = not run, 1 = ok, 2 = failed")  # fmt: skip
        add_dataset(f, "status_reason", np.array(status_reason, dtype=_STR), units="", dims=("speed", "point"),
                    description="Failure reason")  # fmt: skip
        for key, vals in (("channel_units", [c.units for c in channels]),
                          ("channel_description", [c.description for c in channels]),
                          ("limit_kind", [c.limit_kind for c in channels])):  # fmt: skip
            add_dataset(f, key, np.array(vals, dtype=_STR), units="", dims=("channel",), description=key)
        add_dataset(f, "limit_upper", np.array([c.limit_upper for c in channels], float),
                    units="channel unit", dims=("channel",), description="Upper limit")  # fmt: skip
        add_dataset(f, "limit_lower", np.array([c.limit_lower for c in channels], float),
                    units="channel unit", dims=("channel",), description="Lower limit")  # fmt: skip
        f.attrs["complete"] = bool(complete)
    return path


def cosine_model(n_point: int, times: np.ndarray, *, x0: float = 1.0, omega=(1.0, 2.0)):
    """x(t) = x0 cos(omega t), omega uniform on ``omega``: midpoint representative points.

    Returns (histories float64[n_point, n_time], probability float64[n_point], omega float64[n_point]).
    """
    w = omega[0] + (np.arange(n_point) + 0.5) / n_point * (omega[1] - omega[0])
    return x0 * np.cos(np.outer(w, times)), np.full(n_point, 1.0 / n_point), w
