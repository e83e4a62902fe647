"""``histories.h5`` -> ``evolution.h5``: the file layer of the density evolution.

Reads a histories file (layout fixed by ``vts simulate``), excludes failed samples with their
probability renormalised, runs :func:`vtsafety.pdem.evolution.evolve_index` for every selected
index and speed (threads: the kernels release the GIL), and writes ``evolution.h5`` as documented
in ``docs/evolution-format.md``.

Memory is bounded by one index at one speed per worker, whatever the number of indices and
speeds: a first pass reads the histories in batches to find the usable samples, then each
(speed, index) task reads its one channel, is evolved and written, and only a few scalars of it
are kept.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import math
import os
import threading
import time
from pathlib import Path
from typing import Callable, Mapping, Sequence

import h5py
import numpy as np

from vtsafety.errors import ConfigError, StoreError
from vtsafety.indices import INDICES, PAPER_INDICES
from vtsafety.io.hdf5 import (
    add_dataset,
    add_dimension,
    atomic_output,
    check_output_path,
    exclusive,
    open_input,
    read_scenario_yaml,
    write_provenance,
)
from vtsafety.pdem.evolution import (
    DEFAULT_LEVELS,
    GdeeSettings,
    IndexEvolution,
    Limit,
    check_limit,
    evolve_index,
    extreme_units,
)
from vtsafety.pdem.limiters import get_limiter


STATUS_NOT_RUN = 0
STATUS_OK = 1
STATUS_FAILED = 2

_STR = h5py.string_dtype(encoding="utf-8")
_REQUIRED = (
    "speed", "point", "channel", "position", "probability", "histories", "extreme_max",
    "extreme_min", "status", "channel_units", "limit_upper", "limit_lower", "limit_kind",
)  # fmt: skip

ProgressFn = Callable[[int, int, str], None]

RIDE_DATASETS = ("sperling_vertical", "sperling_lateral")
"""Per-sample ride-comfort results of a histories file that evolution.h5 carries to the report."""
#: Per-sample equivalent conicity of a study with uncertain parameters
CONICITY = "equivalent_conicity"


@dataclasses.dataclass
class SensitivityData:
    """The sensitivity of every evaluated index to the uncertain parameters (the study's own
    samples: :func:`vtsafety.uncertain.sensitivity`), as evolution.h5's ``sensitivity`` group holds it."""

    names: list  # parameters (the equivalent conicity last, when every point has one)
    units: list
    value: np.ndarray  # float64[point, parameter]
    first_order_extreme: np.ndarray  # float64[index, speed, parameter]
    first_order_exceedance: np.ndarray
    bin_edges: np.ndarray  # float64[index, speed, parameter, bin_edge]
    bin_probability: np.ndarray  # float64[index, speed, parameter, bin]
    bin_reliability: np.ndarray
    bin_count: np.ndarray  # int64[index, speed, parameter, bin]
    point_extreme: np.ndarray  # float64[index, speed, point] W; NaN where the sample did not finish
    point_within: np.ndarray  # int8[index, speed, point] 1 = W within the limit (0 for a failed sample)


def _sensitivity(inp: "HistoriesInput", speeds, chan_limits, n_index: int) -> SensitivityData | None:
    from vtsafety.pdem.evolution import extreme_values, extreme_within
    from vtsafety.uncertain import default_bins, sensitivity

    if inp.parameter_value is None:
        return None
    names, units, value = list(inp.parameter_names), list(inp.parameter_units), inp.parameter_value
    if inp.conicity is not None:
        # one value per point (the pair does not depend on the speed); only when every point has one
        con = np.array([next((v for v in col if np.isfinite(v)), np.nan) for col in inp.conicity.T])
        if np.all(np.isfinite(con)):
            names, units = names + [CONICITY], units + [""]
            value = np.column_stack([value, con])
    n_s, n_p, m = inp.speed.size, inp.point.size, value.shape[1]
    nb = default_bins(n_p)
    shape = (n_index, n_s)
    d = SensitivityData(
        names=names, units=units, value=value, first_order_extreme=np.full(shape + (m,), np.nan),
        first_order_exceedance=np.full(shape + (m,), np.nan), bin_edges=np.full(shape + (m, nb + 1), np.nan),
        bin_probability=np.zeros(shape + (m, nb)), bin_reliability=np.full(shape + (m, nb), np.nan),
        bin_count=np.zeros(shape + (m, nb), dtype=np.int64), point_extreme=np.full(shape + (n_p,), np.nan),
        point_within=np.zeros(shape + (n_p,), dtype=np.int8),
    )  # fmt: skip
    for i in range(n_index):
        lim = chan_limits[i]
        for s, sp in enumerate(speeds):
            w = np.full(n_p, np.nan)
            w[sp.idx] = extreme_values(sp.emax[:, i], sp.emin[:, i], lim)
            within = np.zeros(n_p, dtype=bool)
            within[sp.idx] = extreme_within(w[sp.idx], lim)
            r = sensitivity(value, w, within, inp.probability, n_bins=nb)
            d.first_order_extreme[i, s], d.first_order_exceedance[i, s] = r.first_order_extreme, r.first_order_exceedance
            d.bin_edges[i, s], d.bin_probability[i, s] = r.edges, r.probability
            d.bin_reliability[i, s], d.bin_count[i, s] = r.reliability, r.count
            d.point_extreme[i, s], d.point_within[i, s] = w, within
    return d


@dataclasses.dataclass
class HistoriesInput:
    """What :func:`evolve_file` reads from a histories file (all but the histories themselves)."""

    path: Path
    attrs: dict
    scenario_yaml: str
    speed: np.ndarray
    point: np.ndarray
    channel: list[str]
    position: np.ndarray
    probability: np.ndarray
    status: np.ndarray
    status_reason: np.ndarray
    channel_units: list[str]
    channel_description: list[str]
    limits: list[Limit]
    # per-sample ride comfort (Sperling W_z, vertical and lateral) [speed, point], when stored
    ride: dict = dataclasses.field(default_factory=dict)
    # uncertain parameters, when the study has them: names, units, values [point, parameter]
    parameter_names: list = dataclasses.field(default_factory=list)
    parameter_units: list = dataclasses.field(default_factory=list)
    parameter_value: np.ndarray | None = None
    # each sample's equivalent conicity [speed, point] (studies with uncertain parameters)
    conicity: np.ndarray | None = None


@dataclasses.dataclass
class EvolveSummary:
    """What :func:`evolve_file` did; ``to_dict`` gives a JSON-ready form."""

    output: Path
    method: str
    indices: list[str]
    speeds: list[float]
    probability_lost: list[float]
    points_used: list[int]
    points_excluded: list[int]
    reliability_min: dict[str, list[float]]
    reliability_max: dict[str, list[float]]
    first_passage: dict[str, list[float]]
    min_mass: float
    substeps: int
    elapsed_s: float

    def to_dict(self) -> dict:
        from vtsafety.config.units import kmh

        d = dataclasses.asdict(self)
        d["output"] = str(self.output)
        # speeds in km/h, as everywhere else a user reads them (the file's axis stays in m/s)
        d["speed_kmh"] = [kmh(v) for v in d.pop("speeds")]

        def clean(v):
            if isinstance(v, float) and not math.isfinite(v):
                return None
            if isinstance(v, list):
                return [clean(x) for x in v]
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            return v

        return clean(d)


def _strings(ds) -> list[str]:
    return [str(s) for s in ds.asstr()[()]]


def read_histories_input(f: h5py.File, path: Path) -> HistoriesInput:
    """Read and check the metadata of an open histories file."""
    missing = [name for name in _REQUIRED if name not in f]
    if missing:
        raise StoreError(f"{path}: histories file lacks dataset(s) {', '.join(missing)}")
    attrs = {}
    for k, v in f.attrs.items():
        attrs[k] = v.decode() if isinstance(v, bytes) else v
    speed = f["speed"][()].astype(float)
    point = f["point"][()].astype(np.int64)
    channel = _strings(f["channel"])
    position = f["position"][()].astype(float)
    n_s, n_p, n_c, n_x = speed.size, point.size, len(channel), position.size
    shape = f["histories"].shape
    if shape != (n_s, n_p, n_c, n_x):
        raise StoreError(f"{path}: histories has shape {shape}, expected {(n_s, n_p, n_c, n_x)}")
    if n_x < 2:
        raise StoreError(f"{path}: needs at least two output positions, found {n_x}")
    probability = f["probability"][()].astype(float)
    status = f["status"][()].astype(np.int8)
    if probability.shape != (n_p,) or status.shape != (n_s, n_p):
        raise StoreError(f"{path}: probability/status do not match the point and speed axes")
    if not np.all(np.isfinite(probability)) or np.any(probability < 0) or np.any(probability > 1):
        raise StoreError(f"{path}: damaged histories file: probability holds values outside [0, 1]")
    if n_p and abs(float(probability.sum()) - 1.0) > 1e-6:
        raise StoreError(f"{path}: damaged histories file: probability sums to {probability.sum():.9g}, not 1")
    if np.any((status < 0) | (status > 2)):
        raise StoreError(f"{path}: damaged histories file: status holds values other than 0, 1, 2")
    reason = (
        np.array(f["status_reason"].asstr()[()], dtype=object).reshape(n_s, n_p)
        if "status_reason" in f
        else np.full((n_s, n_p), "", dtype=object)
    )
    units = _strings(f["channel_units"])
    desc = _strings(f["channel_description"]) if "channel_description" in f else [""] * n_c
    kinds = _strings(f["limit_kind"])
    upper = f["limit_upper"][()].astype(float)
    lower = f["limit_lower"][()].astype(float)
    limits = []
    for c, name in enumerate(channel):
        try:
            limits.append(check_limit(Limit(kinds[c], lower[c], upper[c]), f"{path.name} -> {name}"))
        except ConfigError as exc:
            raise StoreError(str(exc)) from None
    ride = {}
    for name in RIDE_DATASETS:
        if name in f and f[name].shape == (n_s, n_p):
            ride[name] = f[name][()].astype(float)
    par = {}
    if "parameter" in f:
        value = f["parameter_value"][()].astype(float)
        names = _strings(f["parameter"])
        if value.shape != (n_p, len(names)) or not np.all(np.isfinite(value)):
            raise StoreError(f"{path}: damaged histories file: parameter_value does not match the points and parameters")
        par = dict(parameter_names=names, parameter_units=_strings(f["parameter_units"]), parameter_value=value)
        if CONICITY in f and f[CONICITY].shape == (n_s, n_p):
            par["conicity"] = f[CONICITY][()].astype(float)
    return HistoriesInput(
        path=path, attrs=attrs, scenario_yaml=read_scenario_yaml(f) if "scenario_yaml" in f else "", speed=speed, point=point,
        channel=channel, position=position, probability=probability, status=status,
        status_reason=reason, channel_units=units, channel_description=desc, limits=limits, ride=ride, **par,
    )  # fmt: skip


def _select_indices(inp: HistoriesInput, indices: Sequence[str] | None) -> list[str]:
    if indices is None or len(indices) == 0:
        chosen = [ix.name for ix in INDICES if ix.name in inp.channel]
        return chosen if chosen else list(inp.channel)
    unknown = [c for c in indices if c not in inp.channel]
    if unknown:
        raise ConfigError(
            f"[indices] unknown channel(s) {', '.join(unknown)}; the file has: {', '.join(inp.channel)}"
        )
    seen: list[str] = []
    for c in indices:
        if c not in seen:
            seen.append(c)
    for c in seen:
        if "/" in c:
            raise ConfigError(f"[indices] channel name {c!r} contains '/'")
    return seen


def _pdf_rows(position: np.ndarray, pdf_positions, pdf_every: int | None) -> np.ndarray:
    n = position.size
    if pdf_positions is not None:
        want = np.atleast_1d(np.asarray(pdf_positions, dtype=float))
        if want.size == 0 or not np.all(np.isfinite(want)):
            raise ConfigError("[pdf_positions] must be finite positions in m")
        lo, hi = position[0], position[-1]
        if np.any(want < min(lo, hi) - 1e-9) or np.any(want > max(lo, hi) + 1e-9):
            raise ConfigError(f"[pdf_positions] outside the stored range [{lo}, {hi}] m")
        rows = np.unique(np.abs(position[None, :] - want[:, None]).argmin(axis=1))
        return rows.astype(np.int64)
    every = 1 if pdf_every is None else int(pdf_every)
    if every < 1:
        raise ConfigError("[pdf_every] must be >= 1")
    rows = np.arange(0, n, every, dtype=np.int64)
    if rows[-1] != n - 1:
        rows = np.append(rows, n - 1)
    return rows


def _check_levels(levels) -> np.ndarray:
    lv = np.asarray(list(levels), dtype=float)
    if lv.size == 0 or np.any(~np.isfinite(lv)) or np.any((lv <= 0) | (lv >= 1)):
        raise ConfigError("[levels] probability levels must lie strictly between 0 and 1")
    return np.sort(np.unique(lv))


def _warm_up() -> float:
    """Compile (or load from the cache) the kernels in this thread before any fan-out."""
    from vtsafety.pdem import kernels

    t0 = time.perf_counter()
    acc = np.zeros((2, 16))
    kernels.evolve_points(
        np.array([[0.0, 0.5]]), np.ones(1), -1.0, 0.125, 16, 0, 0.9, 1e-14, 1000,
        acc, np.zeros(1), np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int8),
    )  # fmt: skip
    kernels.spread_samples(np.zeros(1), np.ones(1), -1.0, 0.125, 16, np.zeros(16))
    return time.perf_counter() - t0


def evolve_file(
    histories_path: str | os.PathLike,
    output_path: str | os.PathLike,
    *,
    indices: Sequence[str] | None = None,
    levels: Sequence[float] = DEFAULT_LEVELS,
    grid: int = 256,
    limiter: str = "superbee",
    cfl: float = 0.9,
    margin: float = 0.1,
    method: str = "auto",
    limits: Mapping[str, Limit] | None = None,
    pdf_positions: Sequence[float] | None = None,
    pdf_every: int | None = None,
    confidence: float = 0.95,
    force: bool = False,
    jobs: int = 1,
    progress: ProgressFn | None = None,
    log: Callable[[str], None] | None = None,
) -> EvolveSummary:
    """Density evolution of the safety indices of a histories file, written to evolution.h5.

    Parameters
    ----------
    histories_path : path
        A complete ``histories`` file of ``vts simulate``.
    output_path : path
        The evolution file to write (atomically: an existing file is replaced only on success).
    indices : sequence of str, optional
        Channels to evaluate; default the paper's seven index channels present in the file, or
        every channel when none of them is.
    levels : sequence of float
        Probability levels of the equal-probability curves [1]. Default 0.5, 0.683, 0.954, 0.997.
    grid : int
        GDEE grid nodes per index and speed. Default 256.
    limiter : str
        ``superbee`` (default), ``minmod`` or ``vanleer``.
    cfl : float
        Largest Courant number per substep, in (0, 1]. Default 0.9.
    margin : float
        Grid range = data range widened by this fraction per side [1]. Default 0.1.
    method : {"auto", "pdem", "mc"}
        ``auto``: Monte Carlo when the file's ``sampling_method`` is ``mc``, else PDEM.
    limits : mapping of channel name to Limit, optional
        Override the limits stored in the file.
    pdf_positions : sequence of float, optional
        Positions [m] at which to store the PDF/CDF surface (nearest stored positions).
    pdf_every : int, optional
        Otherwise keep every n-th position (default every one).
    confidence : float
        Confidence level of the Monte Carlo bands (DKW, Wilson). Default 0.95.
    force : bool
        Overwrite an existing output.
    jobs : int
        Worker threads (over indices and speeds).
    progress : callable, optional
        ``progress(done, total, description)`` with done/total in points evolved.
    log : callable, optional
        Receives one-line messages (excluded samples, compilation).

    Returns
    -------
    EvolveSummary

    Raises
    ------
    StoreError
        Missing/unreadable/wrong-kind/incomplete input, existing output without ``force``.
    ConfigError
        Invalid option (unknown index, level outside (0, 1), unknown limiter or method).
    """
    t_start = time.perf_counter()
    say = log or (lambda msg: None)
    histories_path = Path(histories_path)
    output_path = Path(output_path)
    get_limiter(limiter)
    levels_arr = _check_levels(levels)
    if method not in ("auto", "pdem", "mc"):
        raise ConfigError(f"[method] unknown method {method!r}; valid: auto, pdem, mc")
    if not (isinstance(grid, (int, np.integer)) and 8 <= grid <= 1_000_000):
        raise ConfigError("[grid] number of grid nodes must be an integer >= 8")
    if not (0.0 < cfl <= 1.0):
        raise ConfigError("[cfl] Courant number must lie in (0, 1]")
    if not (0.0 < confidence < 1.0):
        raise ConfigError("[confidence] must lie in (0, 1)")
    if not (margin >= 0.0 and math.isfinite(margin)):
        raise ConfigError("[margin] must be >= 0")
    jobs = max(1, int(jobs))
    if histories_path.resolve() == output_path.resolve():
        raise StoreError(f"{output_path}: output would overwrite the input file")
    check_output_path(output_path, force=force, kind="evolution")

    with exclusive(output_path):  # one writer per output, taken before any work
        with open_input(histories_path, kind="histories") as f:
            inp = read_histories_input(f, histories_path)
            names = _select_indices(inp, indices)
            chan = [inp.channel.index(n) for n in names]
            chan_limits = [inp.limits[c] for c in chan]
            for name, lim in (limits or {}).items():
                if name not in names:
                    raise ConfigError(f"[limits] {name!r} is not among the evaluated indices")
                chan_limits[names.index(name)] = check_limit(Limit(*lim), f"limits -> {name}")
            sampling = str(inp.attrs.get("sampling_method", ""))
            use = ("mc" if sampling == "mc" else "pdem") if method == "auto" else method
            rows = _pdf_rows(inp.position, pdf_positions, pdf_every)
            settings = GdeeSettings(limiter=limiter, cfl=float(cfl), n_grid=int(grid), margin=float(margin))

            n_s, n_p = inp.speed.size, inp.point.size
            used = np.zeros((n_s, n_p), dtype=np.int8)
            lost = np.zeros(n_s)
            ds_h = f["histories"]
            # pass 1, per speed: which samples are usable (status ok and finite in every selected
            # channel), their renormalised probabilities and extremes; only one batch of histories
            # is held at a time
            speeds = [_scan_speed(ds_h, f["extreme_max"], f["extreme_min"], s, inp, chan) for s in range(n_s)]
            for s, sp in enumerate(speeds):
                if sp.n_nonfinite:
                    say(f"speed {inp.speed[s] * 3.6:g} km/h: {sp.n_nonfinite} sample(s) marked ok hold "
                        "non-finite histories; excluded")  # fmt: skip
                used[s, sp.idx] = 1
                total = float(inp.probability.sum())
                kept = float(inp.probability[sp.idx].sum())
                unused = np.ones(n_p, dtype=bool)
                unused[sp.idx] = False
                # the failed probability summed directly (1 - kept/total can round below 0)
                lost[s] = min(max(float(inp.probability[unused].sum()) / total, 0.0), 1.0) if total > 0 else 1.0
                n_ex = n_p - sp.idx.size
                if n_ex:
                    reasons = sorted({str(r) for r in inp.status_reason[s][used[s] == 0] if str(r)})
                    extra = f" ({'; '.join(reasons[:3])}{'; ...' if len(reasons) > 3 else ''})" if reasons else ""
                    say(f"speed {inp.speed[s] * 3.6:g} km/h: {n_ex} of {n_p} sample(s) did not finish; their "
                        f"probability {lost[s]:.4g} counts as exceedance of every index{extra}")  # fmt: skip
                # the finished samples' distribution (renormalised); evolve_index adds the failed mass
                # back as exceedance (failed_mass=lost[s])
                sp.prob = inp.probability[sp.idx] / kept if kept > 0 else inp.probability[sp.idx]

            sens = _sensitivity(inp, speeds, chan_limits, len(names))
            if all(sp.idx.size == 0 for sp in speeds):
                # nothing finished: the file still records that all the probability failed, so that
                # the report can say FAIL instead of having nothing to say
                say("no sample finished at any speed: every result is NaN and all the probability counts as exceedance")
            if use == "pdem":
                from vtsafety._jit import cache_is_warm

                if not cache_is_warm("pdem.kernels", "evolve_points"):
                    say("compiling the GDEE kernels: a few seconds on a first run (cached afterwards)")
                dt = _warm_up()
                if dt > 0.5:
                    say(f"compiled the GDEE kernels in {dt:.1f} s (cached for later runs)")

            tasks = [(s, i) for s in range(n_s) for i in range(len(names)) if speeds[s].idx.size > 0]
            total_work = sum(speeds[s].idx.size for s, _ in tasks)
            done = [0]
            lock = threading.Lock()

            def advance(n: int) -> None:
                if progress is None:
                    return
                with lock:
                    done[0] += n
                    progress(done[0], total_work, "evolving")

            def run(task, block):
                s, i = task
                sp = speeds[s]
                ev = evolve_index(
                    block, sp.prob, sp.emax[:, i], sp.emin[:, i], limit=chan_limits[i], levels=levels_arr,
                    settings=settings, method=use, pdf_rows=rows, confidence=confidence,
                    progress=advance if use == "pdem" else None,
                    failed_mass=min(float(lost[s]), float(np.nextafter(1.0, 0.0))),
                )  # fmt: skip
                if use == "mc":
                    advance(block.shape[0])
                return ev

            summary: dict[tuple[int, int], tuple[float, float, float, float, int]] = {}
            if progress is not None:
                progress(0, total_work, "evolving")
            # pass 2, per index and speed: read that channel, evolve, write, forget.  The file
            # layer (HDF5 reads and writes) stays in this thread; workers only compute, and at most
            # ``jobs`` blocks are held at a time.
            with atomic_output(output_path, force=force, kind="evolution") as out:
                writer = _EvolutionWriter(out, inp, names, chan, chan_limits, use, settings, levels_arr,
                                          rows, confidence, used, lost, n_s)  # fmt: skip
                if sens is not None:
                    _write_sensitivity(out, sens)

                def store(task, ev):
                    writer.write(task, ev)
                    rel = ev.reliability
                    fin = np.any(np.isfinite(rel))
                    summary[task] = (float(np.nanmin(rel)) if fin else math.nan,
                                     float(np.nanmax(rel)) if fin else math.nan,
                                     float(ev.first_passage), float(np.min(ev.mass)), int(ev.substeps))

                def load(task):
                    s, i = task
                    return _read_channel(ds_h, s, speeds[s].idx, chan[i], inp.position.size)

                if jobs == 1 or len(tasks) == 1:
                    for t in tasks:
                        store(t, run(t, load(t)))
                else:
                    with cf.ThreadPoolExecutor(max_workers=jobs) as pool:
                        pending: dict[cf.Future, tuple[int, int]] = {}
                        queue = list(tasks)
                        while queue or pending:
                            while queue and len(pending) < jobs:
                                t = queue.pop(0)
                                pending[pool.submit(run, t, load(t))] = t
                            finished, _ = cf.wait(pending, return_when=cf.FIRST_COMPLETED)
                            for fut in finished:
                                store(pending.pop(fut), fut.result())
                writer.finish(summary)

    rel_min = {n: [math.nan] * n_s for n in names}
    rel_max = {n: [math.nan] * n_s for n in names}
    fpr = {n: [math.nan] * n_s for n in names}
    min_mass = 1.0
    substeps = 0
    for (s, i), (r_min, r_max, fp, mass, sub) in summary.items():
        rel_min[names[i]][s] = r_min
        rel_max[names[i]][s] = r_max
        fpr[names[i]][s] = fp
        min_mass = min(min_mass, mass)
        substeps += sub
    return EvolveSummary(
        output=output_path, method=use, indices=names, speeds=[float(v) for v in inp.speed],
        probability_lost=[float(v) for v in lost], points_used=[int(v) for v in used.sum(axis=1)],
        points_excluded=[int(n_p - v) for v in used.sum(axis=1)], reliability_min=rel_min,
        reliability_max=rel_max, first_passage=fpr, min_mass=min_mass, substeps=substeps,
        elapsed_s=time.perf_counter() - t_start,
    )  # fmt: skip


#: samples per read of the histories dataset (bounds the memory of a read)
READ_BATCH = 256


@dataclasses.dataclass
class _SpeedInput:
    """Usable samples of one speed: point numbers, their extremes per selected channel."""

    idx: np.ndarray  # int64[n_ok] sample numbers used
    emax: np.ndarray  # float64[n_ok, n_chan]
    emin: np.ndarray  # float64[n_ok, n_chan]
    n_nonfinite: int  # samples marked ok but holding non-finite histories
    prob: np.ndarray | None = None  # float64[n_ok], renormalised


def _scan_speed(ds_h, ds_max, ds_min, s: int, inp: HistoriesInput, chan: list[int]) -> _SpeedInput:
    """Usable samples of speed s: status ok and finite histories in every selected channel;
    missing extremes taken from the history.  Reads the histories in batches of READ_BATCH."""
    idx = np.flatnonzero(inp.status[s] == STATUS_OK)
    n = idx.size
    finite = np.ones(n, dtype=bool)
    hmax = np.empty((n, len(chan)))
    hmin = np.empty((n, len(chan)))
    for b0 in range(0, n, READ_BATCH):
        sel = idx[b0 : b0 + READ_BATCH]
        for j, c in enumerate(chan):  # one channel at a time: the file may hold many more
            part = _read_rows(ds_h, s, sel, c)
            finite[b0 : b0 + sel.size] &= np.all(np.isfinite(part), axis=1)
            with np.errstate(invalid="ignore"):
                hmax[b0 : b0 + sel.size, j] = part.max(axis=1)
                hmin[b0 : b0 + sel.size, j] = part.min(axis=1)
    emax = ds_max[s][:, chan][idx]
    emin = ds_min[s][:, chan][idx]
    bad = ~np.isfinite(emax)
    emax[bad] = hmax[bad]
    bad = ~np.isfinite(emin)
    emin[bad] = hmin[bad]
    return _SpeedInput(idx=idx[finite], emax=emax[finite], emin=emin[finite],
                       n_nonfinite=int((~finite).sum()))  # fmt: skip


def _read_rows(ds_h, s: int, sel: np.ndarray, c: int) -> np.ndarray:
    """float64[sel.size, n_x]: channel c of the samples ``sel`` (increasing) at speed s.

    Only those rows are read, one slice per run of consecutive samples: the rows in between
    (samples not finished) are never touched, so a chunk that an interrupted write left
    unverifiable cannot stop the evaluation of the finished ones."""
    if sel.size == 0:
        return np.empty((0, ds_h.shape[3]))
    breaks = np.flatnonzero(np.diff(sel) != 1) + 1
    parts = [ds_h[s, run[0] : run[-1] + 1, c, :] for run in np.split(sel, breaks)]
    return np.concatenate(parts, axis=0)


def _read_channel(ds_h, s: int, idx: np.ndarray, c: int, n_x: int) -> np.ndarray:
    """float64[idx.size, n_x]: channel c of the samples idx at speed s, read in batches."""
    block = np.empty((idx.size, n_x))
    for b0 in range(0, idx.size, READ_BATCH):
        sel = idx[b0 : b0 + READ_BATCH]
        block[b0 : b0 + sel.size] = _read_rows(ds_h, s, sel, c)
    return block


_EXTREME_DEF = {
    "upper": "W = max of X over the evaluation window; safe when W <= limit_upper",
    "lower": "W = min of X over the evaluation window; safe when W >= limit_lower",
    "absolute": "W = max of |X| over the evaluation window; safe when W <= limit_upper",
    "two_sided": "W = max of |X - c| / h over the window, c = (upper + lower)/2, h = (upper - lower)/2; safe when W <= 1",
    "none": "W = max of X over the evaluation window (no limit)",
}


def _reason_text(inp: HistoriesInput, s: int, k: int, used: np.ndarray) -> bytes:
    """Fixed-length UTF-8 reason of an unused sample (empty for a used one)."""
    if used[s, k]:
        return b""
    status = int(inp.status[s, k])
    if status == STATUS_OK:  # marked ok, but its histories are not finite
        text = "non-finite history"
    else:
        text = str(inp.status_reason[s][k]) or ("not run" if status == 0 else "failed")
    raw = text.encode("utf-8")
    return raw if len(raw) <= 400 else raw[:400].decode("utf-8", errors="ignore").encode("utf-8")


def _write_sensitivity(out, d: SensitivityData) -> None:
    g = out.create_group("sensitivity")
    g.attrs["estimator"] = (
        "first_order_extreme: Var(E[W | X_j]) / Var(W) of the extreme value W over the finished samples; "
        "first_order_exceedance: the same of the exceedance indicator 1(W beyond the limit), a failed sample "
        "counting as exceedance (NaN when nothing or everything exceeds); both by the given-data estimator over "
        "equal-probability bins of X_j (sqrt(N) bins), weighted by the samples' probabilities. bin_reliability: "
        "probability-weighted share of the samples in each of the equal-probability bins of X_j whose W lies "
        "within the limit, failed samples counting as exceedance"
    )
    nb = d.bin_probability.shape[-1]
    add_dimension(g, "parameter", np.array(d.names, dtype=_STR), units="", description="Uncertain parameters (scenario paths)")
    add_dimension(g, "bin", np.arange(nb, dtype=np.int64), units="1", description="Equal-probability bin of a parameter")
    add_dimension(g, "bin_edge", np.arange(nb + 1, dtype=np.int64), units="1", description="Edges of the bins")
    add_dataset(g, "parameter_units", np.array(d.units, dtype=_STR), units="", dims=("parameter",),
                description="SI unit of each parameter")
    add_dataset(g, "parameter_value", d.value, units="see parameter_units", dims=("point", "parameter"),
                description="Each point's parameter values")
    for key, desc in (("first_order_extreme", "First-order index of the extreme value W"),
                      ("first_order_exceedance", "First-order index of the exceedance indicator")):
        add_dataset(g, key, getattr(d, key), units="1", dims=("index", "speed", "parameter"), description=desc)
    add_dataset(g, "bin_edges", d.bin_edges, units="see parameter_units", dims=("index", "speed", "parameter", "bin_edge"),
                description="Bin b holds the samples from edge b (its lowest value) to below edge b+1 (the next bin's lowest); the last edge is the highest sample value")
    add_dataset(g, "bin_probability", d.bin_probability, units="1", dims=("index", "speed", "parameter", "bin"),
                description="Probability of the samples in each bin")
    add_dataset(g, "bin_reliability", d.bin_reliability, units="1", dims=("index", "speed", "parameter", "bin"),
                description="P(W within the limit | parameter in the bin); failed samples count as exceedance")
    add_dataset(g, "bin_count", d.bin_count, units="1", dims=("index", "speed", "parameter", "bin"),
                description="Samples in each bin")
    add_dataset(g, "point_extreme", d.point_extreme, units="see index_units", dims=("index", "speed", "point"),
                description="Extreme value W of each sample (NaN where it did not finish)")
    add_dataset(g, "point_within", d.point_within, units="1", dims=("index", "speed", "point"),
                description="1 = the sample's W lies within the limit; 0 = beyond it, or the sample did not finish")


class _EvolutionWriter:
    """Writes evolution.h5 into an open (partial) file: the layout first, with every result
    NaN, then each index and speed as it is computed, then the root tables."""

    def __init__(self, out, inp: HistoriesInput, names, chan, chan_limits, method, settings,
                 levels, rows, confidence, used, lost, n_speed) -> None:  # fmt: skip
        self.out = out
        self.names = names
        n_s, n_l, n_g = n_speed, levels.size, settings.n_grid
        self.n_s = n_s
        write_provenance(out, kind="evolution", scenario_yaml=inp.scenario_yaml, seed=inp.attrs.get("seed"))
        a = out.attrs
        a["method"] = method
        a["source_extremes"] = str(inp.attrs.get("extremes", ""))
        a["failure_treatment"] = ("exceedance: samples that did not finish count as exceedance of every index "
                                  "at every position and of the extreme value (probability_lost)")
        a["limiter"] = settings.limiter if method == "pdem" else ""
        a["cfl"] = settings.cfl
        a["grid_nodes"] = settings.n_grid
        a["grid_margin"] = settings.margin
        a["confidence"] = confidence
        a["time_axis"] = (
            "GDEE evolution variable t = (position - position[0]) / speed [s]; dX/dt constant on each "
            "stored interval (linear interpolation); results are given against position"
        )
        a["source_file"] = str(inp.path)
        for key in ("vts_version", "created", "host", "scenario_sha256", "seed"):
            a[f"source_{key}"] = str(inp.attrs.get(key, ""))
        a["sampling_method"] = str(inp.attrs.get("sampling_method", ""))
        a["samples_sha256"] = str(inp.attrs.get("samples_sha256", ""))

        add_dimension(out, "speed", inp.speed, units="m/s", description="Running speed")
        add_dimension(out, "point", inp.point, units="1", description="Representative-point (sample) number k")
        add_dimension(out, "position", inp.position, units="m", description="Running distance (mileage) of the output positions")
        add_dimension(out, "index", np.array(names, dtype=_STR),
                      units="", description="Evaluated safety indices (channel names of the histories file)")  # fmt: skip
        add_dimension(out, "level", levels, units="1", description="Probability levels of the equal-probability curves")
        add_dimension(out, "grid", np.arange(n_g, dtype=np.int64), units="1", description="Grid node number j")
        add_dimension(out, "pdf_position", inp.position[rows], units="m",
                      description="Positions at which the PDF and CDF surfaces are stored")  # fmt: skip

        t0 = inp.position[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            time_axis = (inp.position[None, :] - t0) / inp.speed[:, None]
        add_dataset(out, "time", time_axis, units="s", dims=("speed", "position"),
                    description="GDEE time t = (position - position[0]) / speed")  # fmt: skip
        add_dataset(out, "probability_lost", lost, units="1", dims=("speed",),
                    description="Probability of the samples that did not finish (failed, not run or non-finite): "
                                "counted as exceedance of every index at every position (a point mass beyond the "
                                "limit, outside pdf), never renormalised away")  # fmt: skip
        add_dataset(out, "failed_count", (used == 0).sum(axis=1).astype(np.int64), units="1", dims=("speed",),
                    description="Number of samples that did not finish (failed, not run or non-finite)")  # fmt: skip
        reasons = np.array([[_reason_text(inp, s, k, used) for k in range(used.shape[1])] for s in range(used.shape[0])],
                           dtype=h5py.string_dtype("utf-8", 400)).reshape(used.shape)
        add_dataset(out, "point_reason", reasons, units="", dims=("speed", "point"),
                    description="Why a sample did not finish (empty when used)")  # fmt: skip
        add_dataset(out, "point_used", used, units="1", dims=("speed", "point"),
                    description="1 = sample used, 0 = excluded (status not ok or non-finite history)")  # fmt: skip
        if inp.ride or inp.parameter_value is not None:  # per-sample results the report shows: their probabilities
            add_dataset(out, "point_probability", inp.probability, units="1", dims=("point",),
                        description="Assigned probability P_k of each point (from the histories file)")  # fmt: skip
            for name, values in inp.ride.items():
                direction = name.rsplit("_", 1)[-1]
                add_dataset(out, name, np.where(used == 1, values, np.nan), units="1", dims=("speed", "point"),
                            description=f"Sperling ride index W_z, {direction}, of each sample (max over 5 s "
                                        "segments at the reference floor point); NaN where the sample did not finish")  # fmt: skip
        add_dataset(out, "index_units", np.array([inp.channel_units[c] for c in chan], dtype=_STR), units="",
                    dims=("index",), description="Unit of each index")  # fmt: skip
        add_dataset(out, "limit_kind", np.array([lim.kind for lim in chan_limits], dtype=_STR), units="",
                    dims=("index",), description="upper | lower | two_sided | absolute | none")  # fmt: skip
        add_dataset(out, "limit_lower", np.array([lim.lower for lim in chan_limits]), units="index unit",
                    dims=("index",), description="Lower limit (NaN = none)")  # fmt: skip
        add_dataset(out, "limit_upper", np.array([lim.upper for lim in chan_limits]), units="index unit",
                    dims=("index",), description="Upper limit, or |X| bound for absolute (NaN = none)")  # fmt: skip

        self.groups = []
        grp_all = out.create_group("indices")
        for i, name in enumerate(names):
            c = chan[i]
            unit = inp.channel_units[c]
            lim = chan_limits[i]
            wunit = extreme_units(lim, unit)
            g = grp_all.create_group(name)
            g.attrs["units"] = unit
            g.attrs["description"] = inp.channel_description[c]
            g.attrs["limit_kind"] = lim.kind
            g.attrs["limit_lower"] = lim.lower
            g.attrs["limit_upper"] = lim.upper
            g.attrs["extreme_definition"] = _EXTREME_DEF[lim.kind]
            g.attrs["extreme_units"] = wunit
            inv = f"1/({unit})" if unit not in ("", "1") else "1"
            winv = f"1/({wunit})" if wunit not in ("", "1") else "1"
            spec = [
                ("x", unit, ("speed", "grid"), "Grid nodes of the index", None),
                ("pdf", inv, ("speed", "pdf_position", "grid"), "PDF p(x, position) of the index at the grid nodes (cell averages)", "gzip"),
                ("cdf", "1", ("speed", "pdf_position", "grid"), "CDF F(x, position) at the grid nodes", "gzip"),
                ("mass", "1", ("speed", "position"), "Integral of the PDF over the grid (1 = nothing lost at the grid ends)", None),
                ("mean", unit, ("speed", "position"), "Mean of the index", None),
                ("std", unit, ("speed", "position"), "Standard deviation of the index", None),
                ("quantile_upper", unit, ("speed", "level", "position"), "Equal-probability curve: x with F(x) = level", None),
                ("quantile_lower", unit, ("speed", "level", "position"), "Equal-probability curve: x with F(x) = 1 - level", None),
                ("reliability", "1", ("speed", "position"), "Instantaneous reliability P(X(position) within the limit)", None),
                ("reliability_low", "1", ("speed", "position"), "Lower Wilson confidence bound of the reliability (Monte Carlo; NaN for PDEM)", None),
                ("reliability_high", "1", ("speed", "position"), "Upper Wilson confidence bound of the reliability (Monte Carlo; NaN for PDEM)", None),
                ("reliability_min", "1", ("speed",), "Minimum of the instantaneous reliability along the positions", None),
                ("reliability_max", "1", ("speed",), "Maximum of the instantaneous reliability along the positions", None),
                ("extreme_x", wunit, ("speed", "grid"), "Grid nodes of the extreme value W (see extreme_definition)", None),
                ("extreme_pdf", winv, ("speed", "grid"), "PDF of the extreme value W over the evaluation window", None),
                ("extreme_cdf", "1", ("speed", "grid"), "CDF of the extreme value W", None),
                ("extreme_mass", "1", ("speed",), "Integral of the extreme-value PDF over its grid", None),
                ("extreme_quantile", wunit, ("speed", "level"), "W at the probability levels: G(w) = level", None),
                ("first_passage_reliability", "1", ("speed",), "P(index within its limit over the whole window)", None),
                ("first_passage_low", "1", ("speed",), "Lower Wilson bound of the first-passage reliability (Monte Carlo; NaN for PDEM)", None),
                ("first_passage_high", "1", ("speed",), "Upper Wilson bound of the first-passage reliability (Monte Carlo; NaN for PDEM)", None),
                ("cdf_band", "1", ("speed",), "DKW half-width: |F_empirical - F| <= cdf_band with the file's confidence (Monte Carlo; NaN for PDEM)", None),
                ("n_eff", "1", ("speed",), "Effective number of samples 1 / sum P_k^2", None),
                ("max_courant", "1", ("speed",), "Largest Courant number used by the GDEE (0 for Monte Carlo)", None),
                ("substeps", "1", ("speed",), "GDEE substeps summed over the points (0 for Monte Carlo)", None),
            ]  # fmt: skip
            n_x, n_r = inp.position.size, rows.size
            shapes = {
                "x": (n_s, n_g), "pdf": (n_s, n_r, n_g), "cdf": (n_s, n_r, n_g), "mass": (n_s, n_x),
                "mean": (n_s, n_x), "std": (n_s, n_x), "quantile_upper": (n_s, n_l, n_x),
                "quantile_lower": (n_s, n_l, n_x), "reliability": (n_s, n_x),
                "reliability_low": (n_s, n_x), "reliability_high": (n_s, n_x),
                "reliability_min": (n_s,), "reliability_max": (n_s,), "extreme_x": (n_s, n_g),
                "extreme_pdf": (n_s, n_g), "extreme_cdf": (n_s, n_g), "extreme_mass": (n_s,),
                "extreme_quantile": (n_s, n_l), "first_passage_reliability": (n_s,),
                "first_passage_low": (n_s,), "first_passage_high": (n_s,), "cdf_band": (n_s,),
                "n_eff": (n_s,), "max_courant": (n_s,), "substeps": (n_s,),
            }  # fmt: skip
            ds = {}
            for key, u, dims, desc, comp in spec:
                integer = key == "substeps"
                chunks = (1, min(n_r, 64), n_g) if key in ("pdf", "cdf") else None
                ds[key] = add_dataset(
                    g, key, units=u, dims=dims, description=desc, compression=comp, chunks=chunks,
                    shape=shapes[key], dtype=np.int64 if integer else np.float64,
                    fillvalue=0 if integer else np.nan,
                )  # fmt: skip
            self.groups.append(ds)

    def write(self, task: tuple[int, int], ev: IndexEvolution) -> None:
        """Store the results of index i at speed s."""
        s, i = task
        ds = self.groups[i]
        fin = np.any(np.isfinite(ev.reliability))
        values = {
            "x": ev.grid.nodes, "pdf": ev.pdf, "cdf": ev.cdf, "mass": ev.mass, "mean": ev.mean,
            "std": ev.std, "quantile_upper": ev.quantile_upper, "quantile_lower": ev.quantile_lower,
            "reliability": ev.reliability, "reliability_low": ev.reliability_low,
            "reliability_high": ev.reliability_high,
            "reliability_min": np.nanmin(ev.reliability) if fin else np.nan,
            "reliability_max": np.nanmax(ev.reliability) if fin else np.nan,
            "extreme_x": ev.extreme_grid.nodes, "extreme_pdf": ev.extreme_pdf,
            "extreme_cdf": ev.extreme_cdf, "extreme_mass": ev.extreme_mass,
            "extreme_quantile": ev.extreme_quantile, "first_passage_reliability": ev.first_passage,
            "first_passage_low": ev.first_passage_low, "first_passage_high": ev.first_passage_high,
            "cdf_band": ev.cdf_band, "n_eff": ev.n_eff, "max_courant": ev.max_courant,
            "substeps": ev.substeps,
        }  # fmt: skip
        for key, value in values.items():
            ds[key][s] = value

    def finish(self, summary: Mapping[tuple[int, int], tuple]) -> None:
        """Root tables (paper Table 3 and first passage) from the per-task summaries."""
        n_i = len(self.names)
        tab_min = np.full((self.n_s, n_i), np.nan)
        tab_max = np.full((self.n_s, n_i), np.nan)
        tab_fp = np.full((self.n_s, n_i), np.nan)
        for (s, i), (r_min, r_max, fp, _mass, _sub) in summary.items():
            tab_min[s, i], tab_max[s, i], tab_fp[s, i] = r_min, r_max, fp
        out = self.out
        add_dataset(out, "reliability_min", tab_min, units="1", dims=("speed", "index"),
                    description="Minimum over the positions of the instantaneous reliability (paper Table 3)")  # fmt: skip
        add_dataset(out, "reliability_max", tab_max, units="1", dims=("speed", "index"),
                    description="Maximum over the positions of the instantaneous reliability (paper Table 3)")  # fmt: skip
        add_dataset(out, "first_passage_reliability", tab_fp, units="1", dims=("speed", "index"),
                    description="P(index within its limit over the whole evaluation window), from the extreme-value distribution")  # fmt: skip


def load_index(path: str | os.PathLike, name: str) -> dict[str, np.ndarray]:
    """Every dataset of one index of an evolution file, plus the root axes, as numpy arrays."""
    path = Path(path)
    with open_input(path, kind="evolution") as f:
        if f"indices/{name}" not in f:
            have = ", ".join(f["indices"].keys())
            raise StoreError(f"{path}: no index {name!r} (has: {have})")
        g = f[f"indices/{name}"]
        out = {k: g[k][()] for k in g.keys()}
        for k in ("speed", "position", "level", "pdf_position", "probability_lost", "point_used"):
            out[k] = f[k][()]
        out["attrs"] = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in g.attrs.items()}
        out["root_attrs"] = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    return out


__all__ = ["PAPER_INDICES", "EvolveSummary", "evolve_file", "load_index", "read_histories_input"]
