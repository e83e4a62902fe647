"""The Python interface: the pipeline's steps as functions, and its files as xarray objects.

    import vtsafety as vts

    scenario = vts.load_scenario("configs/quickstart.yaml")
    vts.sample(scenario, "samples.h5")
    vts.simulate("samples.h5", "histories.h5", jobs=2)
    vts.evolve("histories.h5", "evolution.h5")
    vts.report("evolution.h5", "report")

    ev = vts.open_evolution("evolution.h5")          # xarray.DataTree: root + /indices/NAME
    ev["indices/derailment_left"]["reliability"].sel(speed_kmh=350).plot()
    h = vts.open_histories("histories.h5")           # xarray.Dataset
    h["histories"].sel(channel="derailment_left", point=0).plot()

Every step is the one the command line runs (same checks, same files, same errors: a
:class:`~vtsafety.errors.VtsError` where the command would exit 2).  The readers verify the file
(kind, layout version, checksums) before converting it; they need the optional ``xarray`` extra
(``pip install 'vtsafety[xarray]'``).  In the xarray objects the speed axis is ``speed_kmh``
[km/h] (with ``speed_m_s`` beside it), text is decoded to ``str``, and every variable carries
CF-style ``units`` and ``long_name`` attributes.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from vtsafety.config import Scenario, load_scenario, scenario_from_text

PathLike = str | os.PathLike


# ------------------------------------------------------------------------------------ steps


def sample(scenario: Scenario | PathLike, output: PathLike, *, points: int | None = None, method: str | None = None,
           seed: int | None = None, force: bool = False) -> Path:
    """``vts sample``: representative points of the scenario's random variables into ``output``."""
    from vtsafety.samples import create_sample_set, write_samples

    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    return write_samples(create_sample_set(scenario, points=points, method=method, seed=seed), output, force=force)


def simulate(samples: PathLike, output: PathLike, *, jobs: int = 1, resume: bool = False, force: bool = False,
             speeds_kmh: Sequence[float] | None = None, only: str | None = None, retry_failed: bool = False,
             backend: str = "loky", scheduler: str | None = None, progress=None):
    """``vts simulate``: every sample at every speed through the vehicle-track model; returns the
    :class:`~vtsafety.simulate.SimulateSummary` (counts of ok / failed samples, the output path)."""
    from vtsafety.simulate import simulate_file

    return simulate_file(samples, output, jobs=jobs, resume=resume, force=force, speeds_kmh=speeds_kmh, only=only,
                         retry_failed=retry_failed, backend=backend, scheduler=scheduler, progress=progress)


def evolve(histories: PathLike, output: PathLike, **options):
    """``vts evolve``: PDEM (or Monte Carlo) distributions of every index; ``options`` are those of
    :func:`vtsafety.pdem.evolve_file` (``grid``, ``levels``, ``indices``, ``method``, ``jobs``, ...)."""
    from vtsafety.pdem import evolve_file

    return evolve_file(histories, output, **options)


def report(evolution: PathLike, output: PathLike, **options) -> Path:
    """``vts report``: the report directory; ``options`` are those of
    :func:`vtsafety.report.build_report` (``compare``, ``fmt``, ``plots``, ``force``, ...)."""
    from vtsafety.report import build_report

    return build_report(evolution, output, **options)


# ---------------------------------------------------------------------------------- readers


def _xarray():
    try:
        import xarray as xr
    except ImportError:
        from vtsafety.errors import ConfigError

        raise ConfigError("reading files as xarray objects needs the 'xarray' extra: "
                          "pip install 'vtsafety[xarray]'") from None
    return xr


def _text(value) -> Any:
    if isinstance(value, bytes):
        return value.decode("utf-8", errors="replace")
    if isinstance(value, np.ndarray) and value.dtype.kind in "OS":
        return np.vectorize(_text, otypes=[object])(value) if value.size else value.astype(object)
    return value


def _values(ds) -> np.ndarray:
    if ds.dtype.kind in "OS":
        return np.asarray(_text(ds.asstr()[()] if ds.dtype.kind == "O" else ds[()]), dtype=object)
    return ds[()]


def _attrs(obj, skip=("DIMENSION_LIST", "DIMENSION_LABELS", "REFERENCE_LIST", "CLASS", "NAME", "_Netcdf4Dimid",
                       "sha256")) -> dict:
    out = {}
    for k, v in obj.attrs.items():
        if k in skip:
            continue
        v = _text(v)
        out[k] = v.item() if isinstance(v, np.generic) else v
    return out


def _variable_attrs(ds) -> dict:
    attrs = _attrs(ds)
    units = str(attrs.pop("units", "") or "")
    description = str(attrs.pop("description", "") or "")
    out = {"units": units if units not in ("", "-") else "1", "long_name": description or ds.name.rsplit("/", 1)[-1]}
    out.update(attrs)
    return out


def _dims(ds) -> tuple[str, ...]:
    name = ds.name.rsplit("/", 1)[-1]
    return tuple(ds.dims[i].label or f"{name}_dim_{i}" for i in range(ds.ndim))


def _group_dataset(group, root=None):
    """An xarray.Dataset of a group's datasets; dimension scales (of the group or the root) become
    coordinates, and ``speed`` [m/s] becomes ``speed_kmh`` [km/h] with ``speed_m_s`` beside it."""
    import h5py

    from vtsafety.config.units import kmh

    xr = _xarray()
    coords, data = {}, {}
    scales = {}
    for source in ([root] if root is not None else []) + [group]:
        for name, ds in source.items():
            if isinstance(ds, h5py.Dataset) and ds.is_scale:
                scales[name] = ds
    used_dims = {d for ds in group.values() if isinstance(ds, h5py.Dataset) for d in _dims(ds)}
    for name, ds in scales.items():
        if name in used_dims or ds.parent == group:
            coords[name] = (name, _values(ds), _variable_attrs(ds))
    for name, ds in group.items():
        if isinstance(ds, h5py.Dataset) and name not in scales:
            data[name] = (_dims(ds), _values(ds), _variable_attrs(ds))
    out = xr.Dataset(data, coords=coords, attrs=_attrs(group))
    if "speed" in out.coords:
        m_s = out["speed"].values.astype(float)
        out = out.rename({"speed": "speed_kmh"})
        out = out.assign_coords(speed_kmh=("speed_kmh", kmh(m_s), {"units": "km/h", "long_name": "Running speed"}),
                                speed_m_s=("speed_kmh", m_s, {"units": "m/s", "long_name": "Running speed"}))
    return out


def _open(path: PathLike, kind: str):
    from vtsafety.io.hdf5 import open_input

    return open_input(path, kind=kind)


def open_samples(path: PathLike):
    """A samples file as an ``xarray.Dataset`` (theta, probabilities, the series' mapping and amplitudes)."""
    with _open(path, "samples") as f:
        return _group_dataset(f).load()


def open_histories(path: PathLike):
    """A histories file as an ``xarray.Dataset`` (histories [speed_kmh, point, channel, position],
    extremes, status, Sperling indices, limits per channel).  The histories are read into memory:
    for a large study select first with h5py, or read by speed."""
    with _open(path, "histories") as f:
        return _group_dataset(f).load()


def open_evolution(path: PathLike):
    """An evolution file as an ``xarray.DataTree``: the root (axes, Table-3 tables, failed
    probability, ...) and one child per index under ``indices/NAME`` (PDFs, CDFs,
    equal-probability curves, reliabilities, extreme-value distribution)."""
    xr = _xarray()
    with _open(path, "evolution") as f:
        tree = {"/": _group_dataset(f).load()}
        for name, g in f["indices"].items():
            tree[f"/indices/{name}"] = _group_dataset(g, root=f).load()
    return xr.DataTree.from_dict(tree)


__all__ = [
    "evolve",
    "load_scenario",
    "open_evolution",
    "open_histories",
    "open_samples",
    "report",
    "sample",
    "scenario_from_text",
    "simulate",
]
