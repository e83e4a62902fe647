"""``vts simulate``: every representative point at every speed, over a worker pool, into histories.h5.

The parent process is the only writer.  Workers get small picklable inputs (the sample set and a
runner object), return plain arrays, and never raise: each sample comes back as a
:class:`SampleOutcome` with a status, so one bad sample does not abort the batch.  Results are
written as they arrive, in the resume-safe order data → flush → status → flush, into
``NAME.partial``; when every sample has a status the file is marked complete and renamed onto
``NAME``.  ``resume=True`` continues a ``.partial`` file (or a finished file lacking samples) and
never recomputes a finished sample: the finished samples are first copied into a new file, so
that nothing is written into a file whose writer was stopped mid-way (by a kill or a full disk,
after which HDF5 may have left its structure half-updated).  A sample's result depends only on its
point and speed, so the file is bit-identical whatever the worker count, backend or resume history.

histories.h5 layout (``vts_kind = "histories"``; see the README for the full table):
``speed`` [m/s], ``point``, ``channel``, ``position`` [m] dimension scales; ``probability`` [point];
``theta`` [point, variable]; ``histories`` [speed, point, channel, position]; ``extreme_max``,
``extreme_min`` [speed, point, channel]; ``sperling_vertical``, ``sperling_lateral`` [speed, point]
(ride comfort of each sample); ``wall_time`` [speed, point] [s]; ``status`` int8 [speed, point] (0 not run, 1 ok,
2 failed); ``status_reason`` [speed, point] (fixed-length UTF-8); per channel ``channel_units``,
``channel_description``, ``limit_upper``, ``limit_lower``, ``limit_kind``; root attributes
``sampling_method`` and ``samples_sha256``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import time
import traceback
from pathlib import Path
from typing import Callable, Iterable, Sequence

import h5py
import numpy as np

from vtsafety.config import Scenario
from vtsafety.errors import ConfigError, StoreError
from vtsafety.indices import LIMIT_KINDS
from vtsafety.io import hdf5 as h5io
from vtsafety.runner import STATUS_FAILED, STATUS_NOT_RUN, STATUS_OK, ChannelSpec, VehicleTrackRunner
from vtsafety.samples import VARIABLES, SampleSet, read_samples, write_parameters
from vtsafety.study import output_positions

#: Root attribute ``extremes`` of histories.h5: how ``extreme_max``/``extreme_min`` were taken
#: (files without it come from an older vts that took them from the stored samples).
EXTREMES_DEFINITION = "evaluation signals at every time step of the evaluation window"

MAX_CRASH_RETRIES = 3


@dataclasses.dataclass
class SampleOutcome:
    """What a worker returns for one (speed, point) sample."""

    speed_index: int
    point: int
    status: int
    reason: str = ""
    histories: np.ndarray | None = None  # float64[n_channel, n_position]
    extreme_max: np.ndarray | None = None  # float64[n_channel]
    extreme_min: np.ndarray | None = None
    wall_time_s: float = 0.0
    scalars: dict | None = None  # per-sample numbers (e.g. Sperling indices), by name


@dataclasses.dataclass(frozen=True)
class _Context:
    samples: SampleSet
    speeds: tuple[float, ...]
    channels: tuple[str, ...]
    n_position: int
    runner: object


def _run_chunk(ctx: _Context, tasks: Sequence[tuple[int, int]]) -> list[SampleOutcome]:
    """Worker entry point: run a few samples, never raise for a sample's own failure."""
    out = []
    for speed_index, k in tasks:
        start = time.perf_counter()
        try:
            returned = ctx.runner.run(ctx.samples, k, ctx.speeds[speed_index], ctx.channels)
            status, reason, hist, emax, emin = returned[:5]
            scalars = returned[5] if len(returned) > 5 else None
            if status == STATUS_OK:
                hist = np.asarray(hist, dtype=np.float64)
                if hist.shape != (len(ctx.channels), ctx.n_position):
                    raise ValueError(f"runner returned histories of shape {hist.shape}")
                if not np.all(np.isfinite(hist)):
                    status, reason, hist = STATUS_FAILED, "non-finite values in the histories", None
            else:
                status, hist, emax, emin = STATUS_FAILED, None, None, None
        except Exception as exc:  # one sample must not abort the batch (Ctrl-C still stops it)
            scalars = None
            last = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
            where = f" at {Path(last.filename).name}:{last.lineno}" if last else ""
            status, reason, hist, emax, emin = STATUS_FAILED, f"{type(exc).__name__}: {exc}{where}", None, None, None
        if status != STATUS_OK and scalars:  # a failure's Sperling values mean nothing; what it knew before, does
            scalars = {n: v for n, v in scalars.items() if n not in ("sperling_vertical", "sperling_lateral")}
        out.append(SampleOutcome(speed_index, k, status, reason, hist, emax, emin, time.perf_counter() - start,
                                 scalars))
    return out


# ------------------------------------------------------------------------------------- file


def _create_histories(path: Path, samples: SampleSet, speeds: Sequence[float], spec: ChannelSpec,
                      positions: np.ndarray) -> None:
    scenario = samples.scenario
    limits = samples.limits()
    n_s, n_p, n_c, n_x = len(speeds), samples.n_points, len(spec.names), positions.size
    compression = "gzip" if scenario.output.compression else None
    with h5io.create_file(path) as f:
        h5io.write_provenance(f, kind="histories", scenario_yaml=samples.scenario_yaml, seed=samples.seed)
        f.attrs["sampling_method"] = samples.method
        f.attrs["samples_sha256"] = samples.sha256
        f.attrs["extremes"] = EXTREMES_DEFINITION
        h5io.add_dimension(f, "speed", np.asarray(speeds, dtype=np.float64), units="m/s", description="Vehicle speed")
        h5io.add_dimension(f, "point", np.arange(n_p, dtype=np.int64), units="", description="Representative point index k")
        h5io.add_dimension(f, "channel", np.array(spec.names, dtype=h5io.STRING_DTYPE), units="", description="Output channel name")
        h5io.add_dimension(f, "position", positions, units="m", description="Running distance of the output (evaluation window)")
        h5io.add_dimension(f, "variable", np.array(VARIABLES, dtype=h5io.STRING_DTYPE), units="", description="Random variables")
        h5io.add_dataset(f, "probability", samples.probability, units="", dims=("point",), description="Assigned probability P_k")
        h5io.add_dataset(f, "theta", samples.theta, units="rad", dims=("point", "variable"), description="Representative points theta_k")
        if samples.has_parameters:
            write_parameters(f, samples)
        # one chunk per sample and channel: evolve reads one channel at a time, and each chunk's
        # checksum is verified once per read of that channel, not once for every channel
        h5io.add_dataset(f, "histories", shape=(n_s, n_p, n_c, n_x), dtype="f8", fillvalue=np.nan,
                         chunks=(1, 1, 1, n_x), compression=compression, units="see channel_units",
                         dims=("speed", "point", "channel", "position"), description="Channel histories along the run, after the "
                         "storage anti-alias low-pass at 0.4 x speed / output spacing")
        for name, what in (("extreme_max", "Maximum"), ("extreme_min", "Minimum")):
            h5io.add_dataset(f, name, shape=(n_s, n_p, n_c), dtype="f8", fillvalue=np.nan, chunks=(1, n_p, n_c),
                             units="see channel_units", dims=("speed", "point", "channel"),
                             description=f"{what} of each channel over the evaluation window, taken at every time "
                                         "step from the evaluated (not the stored) signals")
        for name, units, description in spec.scalars:
            h5io.add_dataset(f, name, shape=(n_s, n_p), dtype="f8", fillvalue=np.nan, chunks=(1, n_p),
                             units=units, dims=("speed", "point"), description=description)
        h5io.add_dataset(f, "wall_time", shape=(n_s, n_p), dtype="f8", fillvalue=np.nan, chunks=(1, n_p),
                         units="s", dims=("speed", "point"), description="Wall time the sample took in its worker")
        h5io.add_dataset(f, "status", shape=(n_s, n_p), dtype="i1", fillvalue=STATUS_NOT_RUN, chunks=(1, n_p),
                         units="", dims=("speed", "point"), description="0 = not run, 1 = ok, 2 = failed")
        # fixed-length strings live in the dataset's own chunks: variable-length ones go to the
        # file's global heap, which a kill during a write could leave unreadable for --resume
        h5io.add_dataset(f, "status_reason", shape=(n_s, n_p), dtype=h5py.string_dtype("utf-8", REASON_BYTES),
                         chunks=(1, n_p), units="", dims=("speed", "point"),
                         description=f"Why a sample failed (empty when ok; UTF-8, at most {REASON_BYTES} bytes)")
        upper = np.array([limits.get(c, np.nan) for c in spec.names])
        kinds = [LIMIT_KINDS.get(c, "none") for c in spec.names]
        lower = np.array([-limits[c] if LIMIT_KINDS.get(c) == "two_sided" else np.nan for c in spec.names])
        for name, data, units, desc in (
            ("channel_units", np.array(spec.units, dtype=h5io.STRING_DTYPE), "", "Units of each channel"),
            ("channel_description", np.array(spec.descriptions, dtype=h5io.STRING_DTYPE), "", "Description of each channel"),
            ("limit_upper", upper, "see channel_units", "Upper limit (|X| <= limit for kind 'absolute'); NaN = none"),
            ("limit_lower", lower, "see channel_units", "Lower limit; NaN = none"),
            ("limit_kind", np.array(kinds, dtype=h5io.STRING_DTYPE), "", "upper | lower | two_sided | absolute | none"),
        ):
            h5io.add_dataset(f, name, data, units=units, dims=("channel",), description=desc)
        f.flush()


def _check_resumable(f: h5py.File, path: Path, samples: SampleSet, speeds, spec: ChannelSpec, force: bool) -> None:
    if f.attrs.get("vts_kind") != "histories":
        raise StoreError(f"{path}: is not a histories file; cannot resume it")
    if f.attrs.get("vts_format") != h5io.FORMAT_VERSION:
        raise StoreError(f"{path}: was written in layout version {f.attrs.get('vts_format')}, not "
                         f"{h5io.FORMAT_VERSION} (its extremes may be defined differently); cannot resume it, "
                         "pass --force to start again")
    if not force:
        if f.attrs.get("samples_sha256") != samples.sha256:
            raise StoreError(
                f"{path}: was produced from a different scenario or sample set (hash mismatch); "
                "pass --force to discard it and start again"
            )
    stored_speeds = f["speed"][()]
    if stored_speeds.shape != (len(speeds),) or not np.allclose(stored_speeds, speeds, rtol=0, atol=1e-9):
        raise StoreError(f"{path}: holds speeds {np.round(stored_speeds * 3.6, 3).tolist()} km/h, not the ones asked for")
    names = tuple(s.decode() if isinstance(s, bytes) else str(s) for s in f["channel"][()])
    if names != spec.names:
        raise StoreError(f"{path}: holds other channels than this run would write")


REASON_BYTES = 400
"""Length of the stored failure reasons (UTF-8 bytes; longer ones are cut at a character)."""


def _reason_bytes(reason: str) -> bytes:
    """``reason`` as UTF-8, cut to REASON_BYTES without splitting a character."""
    raw = str(reason).encode("utf-8")
    if len(raw) <= REASON_BYTES:
        return raw
    return raw[:REASON_BYTES].decode("utf-8", errors="ignore").encode("utf-8")


class _HistoriesWriter:
    """Writes outcomes into an open histories file: data rows, flush, then status, flush.

    The dataset handles stay open for the writer's life (a temporary handle's close can fail
    unseen, at garbage collection), and the file has no chunk cache (:func:`h5io._open`), so every
    write reaches the disk in the call that makes it, where a failure raises.  A failed write
    stops the writer before it vouches for anything: the
    status of the samples it was writing stays "not run" (a resume reruns them).  With compressed
    output (whose file space grows as it fills) the free space is checked before each batch.
    """

    def __init__(self, f: h5py.File, path: Path, scalar_names: Iterable[str]):
        self.f, self.path = f, path
        self.data = {name: f[name] for name in ("histories", "extreme_max", "extreme_min")}
        self.scalars = {name: f[name] for name in scalar_names if name in f}
        self.status, self.reason = f["status"], f["status_reason"]
        self.wall = f["wall_time"] if "wall_time" in f else None
        self.grows = self.data["histories"].compression is not None
        self.broken: StoreError | None = None

    def _flush(self) -> None:
        try:
            self.f.flush()
        except (OSError, RuntimeError, ValueError) as exc:
            raise h5io.write_failed(self.path, exc) from None

    def write(self, outcomes: Iterable[SampleOutcome]) -> tuple[int, int]:
        if self.broken is not None:
            raise self.broken
        outcomes = list(outcomes)
        try:
            if self.grows:
                row = self.data["histories"].shape[2] * self.data["histories"].shape[3] * 8
                h5io.check_free_space(self.path, 2 * row * len(outcomes) + 8 * 2**20)
            try:
                for o in outcomes:
                    if o.status == STATUS_OK:
                        self.data["histories"][o.speed_index, o.point] = o.histories
                        self.data["extreme_max"][o.speed_index, o.point] = o.extreme_max
                        self.data["extreme_min"][o.speed_index, o.point] = o.extreme_min
                    # a failed sample keeps the scalars known before it ran (its equivalent conicity)
                    for name, value in (o.scalars or {}).items():
                        if name in self.scalars:
                            self.scalars[name][o.speed_index, o.point] = value
            except (OSError, RuntimeError, ValueError) as exc:
                raise h5io.write_failed(self.path, exc) from None
            self._flush()  # the data are on disk before any status vouches for them
            ok = failed = 0
            try:
                for o in outcomes:
                    if self.wall is not None:
                        self.wall[o.speed_index, o.point] = o.wall_time_s
                    self.reason[o.speed_index, o.point] = _reason_bytes(o.reason)
                    self.status[o.speed_index, o.point] = o.status
                    ok += o.status == STATUS_OK
                    failed += o.status == STATUS_FAILED
            except (OSError, RuntimeError, ValueError) as exc:
                raise h5io.write_failed(self.path, exc) from None
            self._flush()
        except StoreError as exc:
            self.broken = exc
            raise
        return ok, failed


# ---------------------------------------------------------------------------------- driver


@dataclasses.dataclass
class SimulateSummary:
    output: Path
    total: int
    ok: int
    failed: int
    ran: int
    skipped: int
    seconds: float
    failures: list[tuple[float, int, str]]


def select_speeds(scenario: Scenario, speeds_kmh: Sequence[float] | None) -> tuple[float, ...]:
    """The scenario's speeds, or the subset given in km/h (each must be one of the scenario's)."""
    if not speeds_kmh:
        return tuple(scenario.operation.speeds)
    chosen = []
    for v in speeds_kmh:
        match = [s for s in scenario.operation.speeds if abs(s * 3.6 - v) < 1e-6]
        if not match:
            have = ", ".join(f"{s * 3.6:g}" for s in scenario.operation.speeds)
            raise ConfigError(f"--speeds {v:g} km/h is not a speed of the scenario ({have} km/h)")
        chosen.append(match[0])
    return tuple(sorted(set(chosen)))


def parse_only(text: str | None, n_points: int) -> list[int] | None:
    """``--only`` as ``K``, ``A..B`` (inclusive) or a comma list of those."""
    if not text:
        return None
    points: set[int] = set()
    for part in text.split(","):
        part = part.strip()
        try:
            if ".." in part:
                a, b = part.split("..", 1)
                lo, hi = int(a), int(b)
                if hi < lo:
                    raise ValueError
                points.update(range(lo, hi + 1))
            else:
                points.add(int(part))
        except ValueError:
            raise ConfigError(f"--only: cannot read {part!r} (use K, A..B or a comma list)") from None
    bad = [p for p in points if not 0 <= p < n_points]
    if bad:
        raise ConfigError(f"--only: point {bad[0]} is outside 0..{n_points - 1}")
    return sorted(points)


def _check_reachable(address: str, timeout: float = 10.0) -> None:
    """Refuse a ``host:port`` cluster address nothing listens on (ray would wait for minutes)."""
    import socket

    if address == "auto":
        return
    hostport = address.split("://", 1)[-1].rsplit("/", 1)[0]
    host, _, port = hostport.rpartition(":")
    if not host or not port.isdigit():
        raise ConfigError(f"--scheduler {address}: expected host:port, ray://host:port or auto")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except OSError as exc:
        raise ConfigError(f"--scheduler {address}: cannot connect to the ray cluster ({exc})") from None


def _parallel_config(backend: str, scheduler: str | None, jobs: int):
    import joblib

    if backend == "loky":
        return contextlib.nullcontext(), jobs, "generator_unordered"
    if backend == "dask":
        try:
            from dask.distributed import Client
        except ImportError:
            raise ConfigError("--backend dask needs the 'dask' extra: pip install 'vtsafety[dask]'") from None
        stack = contextlib.ExitStack()
        try:
            client = stack.enter_context(Client(scheduler, timeout="20s") if scheduler
                                         else Client(processes=True, n_workers=jobs))
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f"--scheduler {scheduler}: cannot connect to the dask scheduler ({exc})") from None
        stack.enter_context(joblib.parallel_config(backend="dask"))
        n = sum(client.nthreads().values()) or jobs
        return stack, n, "generator_unordered"
    if backend == "ray":
        try:
            import ray
            from ray.util.joblib import register_ray
        except ImportError:
            raise ConfigError("--backend ray needs the 'ray' extra: pip install 'vtsafety[ray]'") from None
        stack = contextlib.ExitStack()
        if not ray.is_initialized():
            import logging

            if scheduler:
                _check_reachable(scheduler)
            import signal
            import threading

            in_main = threading.current_thread() is threading.main_thread()
            on_term = signal.getsignal(signal.SIGTERM) if in_main else None
            try:  # a cluster at ``scheduler`` ("auto", "ray://host:10001", "host:6379"), else a local one
                if scheduler:
                    ray.init(address=scheduler, logging_level=logging.WARNING, log_to_driver=False)
                else:
                    ray.init(num_cpus=jobs, include_dashboard=False, logging_level=logging.WARNING,
                             log_to_driver=False)
            except (ConnectionError, RuntimeError, ValueError) as exc:
                raise ConfigError(f"--scheduler {scheduler}: cannot connect to the ray cluster ({exc})") from None
            if in_main and callable(on_term):
                # ray.init installs a native SIGTERM handler that ends the process at once (exit 15,
                # workers left running); the command's own handler stops it cleanly instead
                signal.signal(signal.SIGTERM, on_term)
            stack.callback(ray.shutdown)
            # joblib passes a multiprocessing context that ray's pool ignores, with a warning per run
            logging.getLogger("ray.util.multiprocessing.pool").setLevel(logging.ERROR)
        register_ray()
        stack.enter_context(joblib.parallel_config(backend="ray"))
        n = int(ray.cluster_resources().get("CPU", jobs)) or jobs
        return stack, n, "list"
    raise ConfigError(f"--backend must be loky, dask or ray, got {backend!r}")


def simulate_file(
    samples_path: str | Path | SampleSet,
    output_path: str | Path,
    *,
    jobs: int = 1,
    resume: bool = False,
    force: bool = False,
    speeds_kmh: Sequence[float] | None = None,
    only: str | None = None,
    retry_failed: bool = False,
    backend: str = "loky",
    scheduler: str | None = None,
    runner: object | None = None,
    progress: Callable[[int, int, int], None] | None = None,
    chunk_size: int | None = None,
    log: Callable[[str], None] | None = None,
) -> SimulateSummary:
    """Run every (speed, point) sample of a samples file into a histories file.

    Parameters
    ----------
    samples_path, output_path : samples.h5 (or a SampleSet in memory) and histories.h5 (output).
    jobs : worker processes (loky) or the dask cluster size when no scheduler is given.
    resume : continue ``output.partial`` (or a finished output lacking samples); finished samples
        are never recomputed.
    force : start again over an existing output (the old file is replaced only at the end), or
        resume despite a scenario/sample hash mismatch.
    speeds_kmh, only : run a subset of the scenario's speeds / points (``only`` as ``A..B,K``).
    retry_failed : with ``resume``, also rerun samples recorded as failed.
    backend, scheduler : ``loky`` (local), ``dask`` (``scheduler`` = address of a dask scheduler;
        none: a local cluster of ``jobs`` workers) or ``ray`` (``scheduler`` = ray address; none:
        a local ray instance with ``jobs`` CPUs, shut down at the end).
    runner : object with ``channels(scenario)`` and ``run(samples, k, speed, channels)``; default
        :class:`VehicleTrackRunner`.
    progress : callback ``(done, total, failed)`` after each written batch (first called once the
        kernels are compiled, with done = 0).
    log : callback for one-line notes (e.g. that a first run compiles the kernels).
    """

    if jobs < 1:
        raise ConfigError("--jobs must be at least 1")
    if backend not in ("loky", "dask", "ray"):
        raise ConfigError(f"--backend must be loky, dask or ray, got {backend!r}")
    if retry_failed and not resume:
        raise ConfigError("--retry-failed needs --resume (it reruns the failed samples of an existing output)")
    start = time.perf_counter()
    samples = samples_path if isinstance(samples_path, SampleSet) else read_samples(samples_path)
    speeds = select_speeds(samples.scenario, speeds_kmh)
    selected = parse_only(only, samples.n_points)
    runner = runner if runner is not None else VehicleTrackRunner()
    spec = runner.channels(samples.scenario)
    positions = output_positions(samples.scenario)

    output = Path(output_path)
    partial = output.with_name(output.name + ".partial")
    try:
        # one writer per output: a second simulate on it is refused while this one runs
        with h5io.exclusive(output):
            if not resume:
                h5io.check_output_path(output, force=force, kind="histories")
            if hasattr(runner, "check"):
                runner.check(samples)  # e.g. the time step against the stability limit, before any output exists
            if resume:
                if not partial.exists():
                    if output.exists():
                        with h5io.open_input(output, kind="histories", require_complete=False) as f:
                            _check_resumable(f, output, samples, speeds, spec, force)
                            status = f["status"][()]
                        lacking = status == STATUS_NOT_RUN
                        if retry_failed:
                            lacking |= status == STATUS_FAILED
                        if selected is not None:
                            keep = np.zeros(status.shape[1], dtype=bool)
                            keep[selected] = True
                            lacking &= keep[None, :]
                        if not lacking.any():  # nothing to do: leave the finished file untouched
                            return _summary(output, status, speeds, _reasons(output), 0, int(status.size), start)
                        # work on a new file holding the finished file's samples: the finished file stays
                        # in place, whole, until the new one holds everything and replaces it
                        _rebuild(output, partial, samples, speeds, spec, positions, force)
                    else:
                        resume = False
                else:
                    # never write into a file whose writer stopped (a kill, a full disk): HDF5 may have
                    # left its structure half-updated.  Its finished samples go into a new file.
                    _rebuild(partial, partial, samples, speeds, spec, positions, force)
            if not resume:
                h5io.check_output_path(output, force=force, kind="histories")
                # uncompressed upper bound of the histories plus 1 MiB of metadata
                n_values = len(speeds) * samples.n_points * len(spec.names) * (positions.size + 2)
                h5io.check_free_space(output, 8 * n_values + 2**20)
                if partial.exists():
                    if not force:
                        raise StoreError(f"{partial}: an unfinished run exists; pass --resume to continue it or --force to start again")
                    partial.unlink()
                # built under a unique temporary name and renamed when its layout is written and flushed:
                # a kill during creation never leaves an unopenable file under the name --resume reads
                tmp = _temporary_beside(partial)
                try:
                    _create_histories(tmp, samples, speeds, spec, positions)
                    os.replace(tmp, partial)
                except (OSError, RuntimeError, ValueError) as exc:
                    raise h5io.write_failed(partial, exc) from None
                finally:
                    tmp.unlink(missing_ok=True)

            try:
                final, reasons, complete, done, skipped = _fill(partial, samples, speeds, spec, positions, runner, selected,
                                                               force, retry_failed, backend, scheduler, jobs, chunk_size,
                                                               progress, log)
            except BaseException:
                if not resume:  # a fresh output that failed before finishing any sample leaves nothing behind
                    with contextlib.suppress(Exception):
                        with h5io.open_checked(partial) as f:
                            untouched = bool(np.all(f["status"][()] == STATUS_NOT_RUN))
                        if untouched:
                            partial.unlink()
                raise
            if complete:
                os.replace(partial, output)
                where = output
            else:
                where = partial
            return _summary(where, final, speeds, reasons, done, skipped, start)
    finally:
        if hasattr(runner, "release"):
            runner.release()  # the models this process built (the parent's check) are not needed after


def _rebuild(source: Path, partial: Path, samples: SampleSet, speeds, spec: ChannelSpec, positions,
             force: bool) -> None:
    """Write ``partial`` anew (under a temporary name, renamed at the end) with every sample that
    ``source`` records as finished or failed, copied bit for bit.

    A sample whose stored row fails its checksum is left out (it runs again), so only what the
    file vouches for and can prove is kept.  ``source`` is never written to; a failure (a full disk)
    leaves it as it was.
    """
    h5io.check_free_space(partial, source.stat().st_size + 2**20)
    tmp = _temporary_beside(partial)
    try:
        with h5io.open_checked(source, skip=("histories",)) as old:
            _check_resumable(old, source, samples, speeds, spec, force)
            status = old["status"][()]
            reasons = old["status_reason"][()]
            wall = old["wall_time"][()] if "wall_time" in old else np.zeros(status.shape)
            scalars = {name: old[name][()] for name, _u, _d in spec.scalars if name in old}
            emax, emin = old["extreme_max"][()], old["extreme_min"][()]
            rows = old["histories"]
            _create_histories(tmp, samples, speeds, spec, positions)
            new = h5io.open_checked(tmp, "r+")
            try:
                writer = _HistoriesWriter(new, tmp, scalars)
                batch: list[SampleOutcome] = []
                for s, k in zip(*np.nonzero(status != STATUS_NOT_RUN)):
                    state, hist = int(status[s, k]), None
                    if state == STATUS_OK:
                        try:
                            hist = rows[s, k]
                        except StoreError:
                            continue  # the row cannot prove its content: the sample runs again
                    reason = reasons[s, k]
                    reason = reason.decode("utf-8", errors="replace") if isinstance(reason, bytes) else str(reason)
                    batch.append(SampleOutcome(int(s), int(k), state, reason, hist, emax[s, k], emin[s, k],
                                               float(wall[s, k]),
                                               {n: v[s, k] for n, v in scalars.items()}))
                    if len(batch) == 64:
                        writer.write(batch)
                        batch = []
                if batch:
                    writer.write(batch)
            finally:
                new.close()
        os.replace(tmp, partial)
    except (OSError, RuntimeError, ValueError) as exc:
        raise h5io.write_failed(partial, exc) from None
    finally:
        tmp.unlink(missing_ok=True)


def _temporary_beside(path: Path) -> Path:
    """A name for a temporary file beside ``path`` that no other process uses."""
    return path.with_name(f".{path.name}.{os.getpid()}.{time.monotonic_ns()}.tmp")


def _fill(partial: Path, samples: SampleSet, speeds, spec: ChannelSpec, positions, runner, selected, force: bool,
          retry_failed: bool, backend: str, scheduler, jobs: int, chunk_size, progress, log=None):
    """Run the samples still to do into the open ``partial`` file; return its final state."""
    from joblib.externals.loky.process_executor import TerminatedWorkerError

    # the rows of unfinished samples may hold whatever an interrupted write left: they are
    # rewritten, so the bulk histories are not verified here (evolve verifies the finished rows)
    f = h5io.open_checked(partial, "r+", skip=("histories",))
    writer = None
    try:
        _check_resumable(f, partial, samples, speeds, spec, force)
        status = f["status"][()]
        wanted = np.zeros_like(status, dtype=bool)
        points = range(samples.n_points) if selected is None else selected
        wanted[:, list(points)] = True
        todo_mask = wanted & ((status == STATUS_NOT_RUN) | ((status == STATUS_FAILED) & retry_failed))
        tasks = [(int(s), int(k)) for s, k in zip(*np.nonzero(todo_mask))]
        skipped = int(wanted.sum()) - len(tasks)
        total = len(tasks)
        ctx = _Context(samples, speeds, spec.names, positions.size, runner)
        counts = {"done": 0, "failed": 0}
        if tasks and hasattr(runner, "warm_up"):
            # compile (or load) the kernels before the clock of the progress starts, so that its
            # rate and ETA are those of the samples; with workers, they then load the cache and
            # never race to write it
            if log and getattr(runner, "needs_compiling", lambda: False)():
                log("compiling the numerical kernels: one to three minutes on a first run (cached afterwards)")
            t0 = time.perf_counter()
            runner.warm_up(samples)
            if log and time.perf_counter() - t0 > 5.0:
                log(f"kernels ready in {time.perf_counter() - t0:.0f} s")
        if progress:
            progress(0, total, 0)

        writer = _HistoriesWriter(f, partial, (name for name, _u, _d in spec.scalars))

        def write(outcomes: list[SampleOutcome]) -> None:
            _ok, bad = writer.write(outcomes)
            counts["done"] += len(outcomes)
            counts["failed"] += bad
            if progress:
                progress(counts["done"], total, counts["failed"])

        cfg, n_workers, return_as = _parallel_config(backend, scheduler, jobs)
        crash_errors = (TerminatedWorkerError, *_killed_worker_types())

        def run(batch: list[tuple[int, int]], size: int) -> set[tuple[int, int]]:
            """Run ``batch``; return the tasks written.  Raises a crash error after writing what finished."""
            finished: set[tuple[int, int]] = set()
            chunks = [batch[i:i + size] for i in range(0, len(batch), size)]
            try:
                for outcomes in _stream(ctx, chunks, n_workers, backend, return_as):
                    write(outcomes)
                    finished.update((o.speed_index, o.point) for o in outcomes)
            except crash_errors as exc:
                exc.finished = finished
                raise
            return finished

        with cfg:
            pending = list(tasks)
            size = chunk_size or 1  # samples cost >= 0.1 s: per-task overhead is negligible, progress is finer
            try:
                run(pending, size)
                pending = []
            except crash_errors as exc:
                # A worker died (killed, out of memory, segfault).  What finished is written; the
                # rest runs in small batches, and the samples of a batch that crashes again run
                # one at a time, so that only the sample that kills workers is blamed.
                pending = [t for t in pending if t not in exc.finished]
            for i in range(0, len(pending), n_workers):
                batch = pending[i:i + n_workers]
                try:
                    run(batch, 1)
                    continue
                except crash_errors as exc:
                    left = [t for t in batch if t not in exc.finished]
                for task in left:
                    for attempt in range(1, MAX_CRASH_RETRIES + 1):
                        try:
                            run([task], 1)
                            break
                        except crash_errors as exc:
                            if attempt == MAX_CRASH_RETRIES:
                                write([SampleOutcome(task[0], task[1], STATUS_FAILED,
                                                     f"worker process died {attempt} times running this sample "
                                                     f"({type(exc).__name__})")])
        done = counts["done"]
        final = f["status"][()]
        reasons = f["status_reason"][()]
        complete = bool(np.all(final != STATUS_NOT_RUN))
        try:
            f.attrs["complete"] = complete
            f.flush()
            f.close()
        except (OSError, RuntimeError, ValueError) as exc:
            raise h5io.write_failed(partial, exc) from None
    finally:
        if f.id.valid:
            # after a failed write HDF5 may fail again closing: what was flushed before stands
            with contextlib.suppress(Exception):
                f.close()
    return final, reasons, complete, done, skipped


def _reasons(path: Path) -> np.ndarray:
    with h5io.open_checked(path) as f:
        return f["status_reason"][()]


def _summary(where: Path, status: np.ndarray, speeds, reasons: np.ndarray, ran: int, skipped: int,
             start: float) -> SimulateSummary:
    def text(value) -> str:
        return value.decode() if isinstance(value, bytes) else str(value)

    failures = [(float(speeds[s]), int(k), text(reasons[s, k])) for s, k in zip(*np.nonzero(status == STATUS_FAILED))]
    return SimulateSummary(
        output=where, total=int(status.size), ok=int((status == STATUS_OK).sum()),
        failed=int((status == STATUS_FAILED).sum()), ran=ran, skipped=skipped,
        seconds=time.perf_counter() - start, failures=failures,
    )


def _stream(ctx: _Context, chunks, n_workers: int, backend: str, return_as: str):
    """Yield the outcome lists of ``chunks`` as they finish (in-process when one loky worker)."""
    import warnings

    import joblib

    # a run stopped by an error or an interrupt abandons the generator, and joblib warns about the
    # results it then discards: they are samples whose status was never written, which --resume
    # reruns, so the warning would only add lines to the one-line error
    warnings.filterwarnings("ignore", message=r".*tasks (have been successfully executed|which were still being)",
                            category=UserWarning,
                            module=r"joblib\.parallel")

    if n_workers == 1 and backend == "loky":
        for chunk in chunks:
            yield _interruptible(_run_chunk, ctx, chunk)
        return
    parallel = joblib.Parallel(n_jobs=n_workers, return_as=return_as)
    if return_as == "list":  # backends without generator support (ray): bounded batches
        batch = 2 * n_workers
        for i in range(0, len(chunks), batch):
            yield from parallel(joblib.delayed(_run_chunk)(ctx, c) for c in chunks[i:i + batch])
        return
    yield from parallel(joblib.delayed(_run_chunk)(ctx, c) for c in chunks)


def _interruptible(func, *args):
    """``func(*args)`` in a helper thread while this one waits, so that Ctrl-C and SIGTERM stop
    the command within a fraction of a second even while a sample runs in compiled code (which
    releases the GIL but never returns to the interpreter to run a signal handler).  On an
    interrupt the helper is abandoned: it is a daemon thread, and its result would be discarded
    (nothing it does touches the output file).  Results are the same as a direct call."""
    import threading

    box: dict = {}

    def target() -> None:
        try:
            box["value"] = func(*args)
        except BaseException as exc:  # noqa: BLE001 - handed to the waiting thread
            box["error"] = exc

    helper = threading.Thread(target=target, name="vts-sample", daemon=True)
    helper.start()
    while helper.is_alive():
        helper.join(0.05)
    if "error" in box:
        raise box["error"]
    return box["value"]


def _killed_worker_types() -> tuple[type[BaseException], ...]:
    """Exceptions by which dask and ray report a worker that died under a task."""

    class _NeverRaised(Exception):
        pass

    found: list[type[BaseException]] = [_NeverRaised]
    try:
        from distributed.scheduler import KilledWorker

        found.append(KilledWorker)
    except ImportError:  # pragma: no cover - dask not installed
        pass
    import sys

    if "ray" in sys.modules:  # only when the ray backend imported it (importing ray is slow)
        from ray.exceptions import RayActorError

        found.append(RayActorError)  # ActorDiedError: a pool worker of the joblib backend died
    return tuple(found)


def export_histories_csv(histories_path: str | Path, csv_path: str | Path, *, point: int = 0, force: bool = False) -> Path:
    """CSV of one sample's channels (one row per position; a ``speed_kmh`` column per speed)."""
    csv_path = Path(csv_path)
    if csv_path.exists() and not force:
        raise StoreError(f"{csv_path}: output exists; pass --force to overwrite it")
    with h5io.open_input(histories_path, kind="histories") as f:
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["channel"][()]]
        units = [u.decode() if isinstance(u, bytes) else str(u) for u in f["channel_units"][()]]
        speeds, positions = f["speed"][()], f["position"][()]
        hist = f["histories"][:, point]
    header = "speed_kmh,position_m," + ",".join(f"{n}_{u.replace('/', 'per').replace('^', '')}" if u not in ("", "1", "-") else n
                                                  for n, u in zip(names, units))
    lines = [header]
    for s, speed in enumerate(speeds):
        for j, x in enumerate(positions):
            lines.append(f"{speed * 3.6:.6g},{x:.6g}," + ",".join(f"{v:.8g}" for v in hist[s, :, j]))
    tmp = csv_path.with_name(csv_path.name + ".partial")
    tmp.write_text("\n".join(lines) + "\n")
    os.replace(tmp, csv_path)
    return csv_path


__all__ = ["STATUS_FAILED", "STATUS_NOT_RUN", "STATUS_OK", "ChannelSpec", "SampleOutcome", "SimulateSummary",
           "VehicleTrackRunner", "output_positions", "simulate_file"]

from vtsafety._callable import make_callable  # noqa: E402 - after the module's own names

make_callable(__name__, "simulate")  # vts.simulate(...) is the API step even once this module is imported
