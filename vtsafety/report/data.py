"""Reading an ``evolution.h5`` file for the report: everything in memory but the surfaces, selections checked.

The report never recomputes a density: every number it prints comes from the evolution file
(``vts evolve``).  The only derived quantities are the verdicts, the extreme value at a
probability that is not among the file's levels (interpolated on the stored extreme-value CDF),
and the comparison of two files' CDFs (:mod:`vtsafety.report.compare`).
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import Sequence

import numpy as np

from vtsafety.errors import ConfigError, StoreError

#: Root datasets the report needs (written by ``vtsafety.pdem.store``).
_ROOT = (
    "speed", "position", "index", "level", "pdf_position", "probability_lost", "point_used",
    "index_units", "limit_kind", "limit_lower", "limit_upper", "reliability_min",
    "reliability_max", "first_passage_reliability",
)  # fmt: skip

#: Datasets read per index (``/indices/<name>/...``).
_PER_INDEX = (
    "x", "pdf", "cdf", "mass", "mean", "std", "quantile_upper", "quantile_lower", "reliability",
    "reliability_low", "reliability_high", "extreme_x", "extreme_cdf", "extreme_quantile",
    "first_passage_low", "first_passage_high", "cdf_band", "n_eff",
)  # fmt: skip

#: Per-index surfaces (float64[n_speed, n_pdf, n_grid], 8 MB per speed and index at 4001 positions)
#: left on disk and read where the report uses them (:class:`Surface`).
_SURFACES = ("pdf", "cdf")

#: Speeds closer than this are the same speed [m/s] (0.0036 km/h; speeds are stored from km/h).
SPEED_TOLERANCE = 1e-3


def _stamp(path: Path) -> tuple[int, int, int]:
    st = os.stat(path)
    return st.st_ino, st.st_size, st.st_mtime_ns


class Surface:
    """One index's PDF or CDF surface, read from the evolution file where it is used.

    ``surface[s]`` (one speed's float64[n_pdf, n_grid]), ``surface[s, row]`` (one section) or
    ``np.asarray(surface)`` read just that part, so a report holds one surface at a time instead
    of all of them (2 x 8 MB per index and speed at 4001 positions).  The file is the one
    :func:`read_evolution` checked: a file replaced or rewritten since gives :class:`StoreError`,
    as does a damaged chunk (its checksum fails), so no part of two files is ever mixed.
    """

    def __init__(self, path: Path, name: str, shape: tuple[int, ...], dtype, stamp: tuple[int, int, int]):
        self.path, self.name, self.shape, self.dtype, self._stamp = path, name, shape, np.dtype(dtype), stamp

    @property
    def ndim(self) -> int:
        return len(self.shape)

    def __len__(self) -> int:
        return self.shape[0]

    def __getitem__(self, key) -> np.ndarray:
        from vtsafety.io.hdf5 import _open_or_refuse  # the project's locking and checked reads

        try:
            if _stamp(self.path) != self._stamp:
                raise StoreError(f"{self.path}: the evolution file changed while the report read it; run the report again")
            with _open_or_refuse(self.path, "r") as f:
                return np.asarray(f[self.name][key])
        except (OSError, KeyError, RuntimeError, ValueError) as exc:
            raise StoreError(f"{self.path}: damaged evolution file (/{self.name}: {exc})") from None

    def __array__(self, dtype=None, copy=None) -> np.ndarray:
        a = self[()]
        return a if dtype is None else a.astype(dtype)

    def __repr__(self) -> str:
        return f"Surface({str(self.path)!r}, {self.name!r}, shape={self.shape})"


@dataclasses.dataclass
class IndexData:
    """One index of an evolution file (arrays over the file's speed axis)."""

    name: str
    units: str
    description: str
    limit_kind: str
    limit_lower: float
    limit_upper: float
    extreme_units: str
    extreme_definition: str
    arrays: dict[str, np.ndarray]

    def limit_text(self) -> str:
        """The limit in words, e.g. ``<= 0.8``, ``|x| <= 13000``, ``-1 <= x <= 1``."""
        u = f" {self.units}" if self.units not in ("", "1") else ""
        if self.limit_kind == "upper":
            return f"x <= {self.limit_upper:.6g}{u}"
        if self.limit_kind == "lower":
            return f"x >= {self.limit_lower:.6g}{u}"
        if self.limit_kind == "absolute":
            return f"|x| <= {self.limit_upper:.6g}{u}"
        if self.limit_kind == "two_sided":
            return f"{self.limit_lower:.6g} <= x <= {self.limit_upper:.6g}{u}"
        return "no limit"

    def extreme_limit(self) -> float:
        """The limit on the extreme value W (``extreme_definition``); NaN without a limit."""
        if self.limit_kind in ("upper", "absolute"):
            return self.limit_upper
        if self.limit_kind == "lower":
            return self.limit_lower
        if self.limit_kind == "two_sided":
            return 1.0
        return math.nan


@dataclasses.dataclass
class Evolution:
    """The content of an evolution file that a report shows."""

    path: Path
    attrs: dict
    scenario_yaml: str
    method: str
    speed: np.ndarray  # float64[n_speed] [m/s]
    position: np.ndarray  # float64[n_pos] [m]
    level: np.ndarray  # float64[n_level] [1]
    pdf_position: np.ndarray  # float64[n_pdf] [m]
    probability_lost: np.ndarray  # float64[n_speed] [1] of the samples that did not finish
    points_used: np.ndarray  # int64[n_speed]
    failed_reasons: list[dict]  # per speed: {reason: count} of the samples that did not finish
    failures_counted: bool  # True: failed samples count as exceedance (False: an older file that renormalised)
    n_point: int
    index_names: list[str]
    reliability_min: np.ndarray  # float64[n_speed, n_index] [1]
    reliability_max: np.ndarray  # float64[n_speed, n_index] [1]
    first_passage: np.ndarray  # float64[n_speed, n_index] [1]
    indices: dict[str, IndexData]
    # ride comfort per sample: {"sperling_vertical": float64[n_speed, n_point], ...} and the points'
    # probabilities (empty for files without it)
    ride: dict = dataclasses.field(default_factory=dict)
    point_probability: np.ndarray | None = None
    # the sensitivity group of a study with uncertain parameters: {dataset name: array, "parameter":
    # names, "parameter_units": units, "estimator": text} (None without one)
    sensitivity: dict | None = None

    def speed_kmh(self) -> list[float]:
        from vtsafety.config.units import kmh

        return [kmh(v) for v in self.speed]


def _text(v):
    return v.decode() if isinstance(v, bytes) else v


def _strings(ds) -> list[str]:
    return [str(s) for s in ds.asstr()[()]]


_SENSITIVITY = ("parameter_value", "first_order_extreme", "first_order_exceedance", "bin_edges", "bin_probability",
                "bin_reliability", "bin_count", "point_extreme", "point_within")


def _read_sensitivity(f) -> dict | None:
    g = f.get("sensitivity")
    if g is None:
        return None
    out = {k: g[k][()] for k in _SENSITIVITY}
    out["parameter"] = _strings(g["parameter"])
    out["parameter_units"] = _strings(g["parameter_units"])
    out["estimator"] = _text(g.attrs.get("estimator", ""))
    return out


def read_evolution(path: str | os.PathLike) -> Evolution:
    """Read an evolution file: everything but the PDF and CDF surfaces, which are :class:`Surface`
    objects that read the part of the file they are asked for.

    Raises
    ------
    StoreError
        Missing file, not HDF5, not an evolution file, incomplete, or a layout that lacks
        the datasets the report needs.
    """
    from vtsafety.io.hdf5 import open_input, read_scenario_yaml

    path = Path(path)
    with open_input(path, kind="evolution") as f:
        stamp = _stamp(path)
        missing = [k for k in _ROOT if k not in f]
        if "indices" not in f:
            missing.append("indices")
        if missing:
            raise StoreError(f"{path}: evolution file lacks dataset(s) {', '.join(missing)}")
        attrs = {k: _text(v) for k, v in f.attrs.items()}
        names = _strings(f["index"])
        units = _strings(f["index_units"])
        kinds = _strings(f["limit_kind"])
        lower = f["limit_lower"][()].astype(float)
        upper = f["limit_upper"][()].astype(float)
        indices: dict[str, IndexData] = {}
        for i, name in enumerate(names):
            if name not in f["indices"]:
                raise StoreError(f"{path}: index {name!r} is listed but /indices/{name} is missing")
            g = f["indices"][name]
            lack = [k for k in _PER_INDEX if k not in g]
            if lack:
                raise StoreError(f"{path}: /indices/{name} lacks dataset(s) {', '.join(lack)}")
            ga = {k: _text(v) for k, v in g.attrs.items()}
            indices[name] = IndexData(
                name=name, units=units[i], description=str(ga.get("description", "")),
                limit_kind=kinds[i], limit_lower=float(lower[i]), limit_upper=float(upper[i]),
                extreme_units=str(ga.get("extreme_units", units[i])),
                extreme_definition=str(ga.get("extreme_definition", "")),
                arrays={k: (Surface(path, g[k].name.lstrip("/"), g[k].shape, g[k].dtype, stamp) if k in _SURFACES
                            else g[k][()]) for k in _PER_INDEX},
            )  # fmt: skip
        for key in ("reliability_min", "reliability_max", "first_passage_reliability", "probability_lost"):
            values = f[key][()].astype(float)
            if np.any((values < 0.0) | (values > 1.0 + 1e-9)):  # NaN (no result) passes
                raise StoreError(f"{path}: damaged evolution file: dataset {key} holds probabilities outside [0, 1]")
        used = f["point_used"][()]
        reasons: list[dict] = []
        stored = f["point_reason"].asstr()[()] if "point_reason" in f else None
        for s_i in range(used.shape[0]):
            counts: dict[str, int] = {}
            for k in np.flatnonzero(used[s_i] == 0):
                text = str(stored[s_i, k]) if stored is not None else ""
                text = _reason_kind(text) if text else "did not finish (reason not stored)"
                counts[text] = counts.get(text, 0) + 1
            reasons.append(counts)
        return Evolution(
            path=path, attrs=attrs, scenario_yaml=read_scenario_yaml(f),
            method=str(attrs.get("method", "")), speed=f["speed"][()].astype(float),
            position=f["position"][()].astype(float), level=f["level"][()].astype(float),
            pdf_position=f["pdf_position"][()].astype(float),
            probability_lost=f["probability_lost"][()].astype(float),
            points_used=used.sum(axis=1).astype(np.int64), n_point=int(used.shape[1]),
            failed_reasons=reasons, failures_counted="failure_treatment" in attrs,
            index_names=names, reliability_min=f["reliability_min"][()].astype(float),
            reliability_max=f["reliability_max"][()].astype(float),
            first_passage=f["first_passage_reliability"][()].astype(float), indices=indices,
            ride={k: f[k][()].astype(float) for k in ("sperling_vertical", "sperling_lateral") if k in f},
            point_probability=f["point_probability"][()].astype(float) if "point_probability" in f else None,
            sensitivity=_read_sensitivity(f),
        )  # fmt: skip


def _reason_kind(text: str) -> str:
    """A failure reason without its position and wheelset, so that equal causes group together:
    ``derailment ... at running distance 412.30 m (wheelset 2)`` -> ``derailment ...``."""
    import re

    return re.sub(r"\s+at running distance [-0-9.]+ m(\s*\(wheelset \d+\))?", "", text).strip()


def _fmt_speeds(speeds_ms) -> str:
    return ", ".join(f"{v * 3.6:g}" for v in speeds_ms) + " km/h"


def select_indices(ev: Evolution, wanted: Sequence[str] | None) -> list[str]:
    """The indices to report, in the file's order unless given; unknown names are a ConfigError."""
    if not wanted:
        return list(ev.index_names)
    unknown = [n for n in wanted if n not in ev.indices]
    if unknown:
        raise ConfigError(
            f"[indices] {ev.path.name} has no index {', '.join(unknown)} (has: {', '.join(ev.index_names)})"
        )
    out: list[str] = []
    for n in wanted:
        if n not in out:
            out.append(n)
    return out


def select_speeds(ev: Evolution, wanted_kmh: Sequence[float] | None) -> list[int]:
    """Speed rows to report (given in km/h); a speed the file lacks is a ConfigError."""
    if not wanted_kmh:
        return list(range(ev.speed.size))
    rows: list[int] = []
    for v in wanted_kmh:
        v_ms = float(v) / 3.6
        hit = np.flatnonzero(np.abs(ev.speed - v_ms) <= SPEED_TOLERANCE)
        if hit.size == 0:
            raise ConfigError(f"[speeds] {ev.path.name} has no speed {float(v):g} km/h (has: {_fmt_speeds(ev.speed)})")
        if int(hit[0]) not in rows:
            rows.append(int(hit[0]))
    return rows


def check_comparable(main: Evolution, other: Evolution, names: Sequence[str], speed_rows: Sequence[int]) -> list[int]:
    """Check that ``other`` holds the reported indices and speeds; return its matching speed rows.

    Raises
    ------
    StoreError
        The comparison file lacks an index or a speed of the report.
    """
    lack = [n for n in names if n not in other.indices]
    if lack:
        raise StoreError(
            f"{other.path}: comparison file lacks index(es) {', '.join(lack)} "
            f"(it has: {', '.join(other.index_names)})"
        )
    rows: list[int] = []
    missing: list[float] = []
    for s in speed_rows:
        hit = np.flatnonzero(np.abs(other.speed - main.speed[s]) <= SPEED_TOLERANCE)
        if hit.size == 0:
            missing.append(float(main.speed[s]))
        else:
            rows.append(int(hit[0]))
    if missing:
        raise StoreError(
            f"{other.path}: comparison file lacks speed(s) {_fmt_speeds(missing)} "
            f"(it has: {_fmt_speeds(other.speed)})"
        )
    for n in names:
        a, b = main.indices[n], other.indices[n]
        if a.units != b.units:
            raise StoreError(f"{other.path}: index {n!r} is in {b.units!r} there but in {a.units!r} in {main.path.name}")
    return rows


def section_row(ev: Evolution, section: float | None) -> int:
    """Row of ``pdf_position`` nearest to ``section`` [m] (default: the middle of the stored range)."""
    pp = ev.pdf_position
    if section is None:
        section = 0.5 * (float(pp[0]) + float(pp[-1]))
    lo, hi = min(float(pp[0]), float(pp[-1])), max(float(pp[0]), float(pp[-1]))
    if not math.isfinite(section) or section < lo - 1e-9 or section > hi + 1e-9:
        raise ConfigError(f"[section] {section:g} m is outside the stored PDF positions [{lo:g}, {hi:g}] m")
    return int(np.argmin(np.abs(pp - section)))


__all__ = [
    "Evolution",
    "IndexData",
    "SPEED_TOLERANCE",
    "check_comparable",
    "read_evolution",
    "section_row",
    "select_indices",
    "select_speeds",
]
