"""``vts run``: sample → simulate → evolve → report in one directory, resumable.

Layout of the run directory::

    DIR/samples.h5  DIR/histories.h5  DIR/evolution.h5  DIR/report/

A re-run continues where the last one stopped: a samples file of the same scenario is reused,
``simulate`` resumes (finished samples are never recomputed), and ``evolve`` / ``report`` are
skipped only when ``DIR/run-state.json`` records that their present output was made from the
present content of their input with the same options (content hashes, never file times).  A run directory holding the files of a
*different* scenario is refused unless ``force``.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Callable

from vtsafety.config import load_scenario, scenario_to_yaml
from vtsafety.errors import StoreError
from vtsafety.io import hdf5 as h5io


@dataclasses.dataclass
class StageReport:
    name: str
    status: str  # "ran" | "reused"
    seconds: float
    output: Path
    detail: str = ""


def _digest(path: Path) -> str | None:
    """SHA-256 of a file's bytes (None when it does not exist)."""
    import hashlib

    if not path.is_file():
        return None
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 22), b""):
            h.update(block)
    return h.hexdigest()


class _RunState:
    """``DIR/run-state.json``: for each derived stage, the content hash of its input, its options
    and the hash of the output it made.  A stage is reused only when all three still match, so a
    changed option (``--grid``), an input that changed, or a foreign output dropped into the
    directory makes it run again; file times are never trusted."""

    def __init__(self, path: Path):
        import json

        self.path = path
        try:
            self.data = json.loads(path.read_text(encoding="utf-8"))
            if not isinstance(self.data, dict):
                self.data = {}
        except (OSError, ValueError):
            self.data = {}

    def matches(self, stage: str, key: dict, output: Path) -> bool:
        entry = self.data.get(stage)
        return (isinstance(entry, dict) and entry.get("key") == key and output.exists()
                and entry.get("output") == _digest(output))

    def record(self, stage: str, key: dict, output: Path) -> None:
        import json
        import os

        self.data[stage] = {"key": key, "output": _digest(output)}
        tmp = self.path.with_name(self.path.name + f".{os.getpid()}.tmp")
        tmp.write_text(json.dumps(self.data, indent=1, sort_keys=True) + "\n", encoding="utf-8")
        os.replace(tmp, self.path)


def run_study(
    scenario_path: str | Path,
    directory: str | Path,
    *,
    jobs: int = 1,
    points: int | None = None,
    force: bool = False,
    allow_failed: bool = False,
    report_format: str = "html",
    grid: int = 256,
    progress_factory: Callable[[str], object] | None = None,
    log: Callable[[str], None] = lambda message: None,
) -> list[StageReport]:
    """Run the whole pipeline for a scenario into ``directory``; return one report per stage.

    ``progress_factory(label)`` returns a context manager yielding a ``(done, total, failed)``
    callback (the CLI's progress reporter); ``log`` gets one line per stage.
    """
    import contextlib

    from vtsafety.samples import create_sample_set, read_samples, write_samples
    from vtsafety.simulate import simulate_file

    scenario = load_scenario(scenario_path)
    if points is not None:
        data = scenario.model_dump(mode="json")
        data["sampling"]["points"] = points
        scenario = type(scenario).model_validate(data)
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    samples_path = directory / "samples.h5"
    histories_path = directory / "histories.h5"
    evolution_path = directory / "evolution.h5"
    report_path = directory / "report"
    stages: list[StageReport] = []
    progress_factory = progress_factory or (lambda label: contextlib.nullcontext(lambda *a: None))

    # 1. sample (reused when the stored scenario is this one)
    t0 = time.perf_counter()
    wanted_hash = h5io.sha256_text(scenario_to_yaml(scenario))
    reuse = False
    if samples_path.exists() and not force:
        existing = read_samples(samples_path)
        if existing.sha256 != wanted_hash:
            raise StoreError(
                f"{samples_path}: belongs to a different scenario (hash mismatch); "
                "use another directory or --force to start again"
            )
        reuse = True
    if reuse:
        samples = existing
    else:
        samples = create_sample_set(scenario)
        write_samples(samples, samples_path, force=True)
        for stale in (histories_path, histories_path.with_name(histories_path.name + ".partial"), evolution_path):
            if stale.exists() and force:
                stale.unlink()
    stages.append(StageReport("sample", "reused" if reuse else "ran", time.perf_counter() - t0, samples_path,
                              f"{samples.n_points} {samples.method} points"))
    log(f"sample: {stages[-1].status}, {stages[-1].detail} ({stages[-1].seconds:.1f} s)")

    # 2. simulate (resume: never recomputes a finished sample)
    t0 = time.perf_counter()
    with progress_factory("simulate") as progress:
        summary = simulate_file(samples_path, histories_path, jobs=jobs, resume=True, progress=progress, log=log)
    status = "ran" if summary.ran else "reused"
    stages.append(StageReport("simulate", status, time.perf_counter() - t0, summary.output,
                              f"{summary.ok} ok, {summary.failed} failed, {summary.ran} run now"))
    log(f"simulate: {status}, {stages[-1].detail} ({stages[-1].seconds:.1f} s)")
    if summary.failed and not allow_failed:
        return stages

    # 3. evolve
    t0 = time.perf_counter()
    from vtsafety.pdem import evolve_file

    from vtsafety import __version__

    state = _RunState(directory / "run-state.json")
    levels = list(scenario.evaluation.probability_levels)
    key = {"input": _digest(histories_path), "grid": int(grid), "levels": levels, "vts_version": __version__}
    if state.matches("evolve", key, evolution_path):
        status = "reused"
    else:
        with progress_factory("evolve") as progress:
            evolve_file(histories_path, evolution_path, levels=levels, grid=grid, force=True, jobs=jobs,
                        progress=(lambda done, total, label: progress(done, total, 0)), log=log)
        state.record("evolve", key, evolution_path)
        status = "ran"
    stages.append(StageReport("evolve", status, time.perf_counter() - t0, evolution_path))
    log(f"evolve: {status} ({stages[-1].seconds:.1f} s)")

    # 4. report
    t0 = time.perf_counter()
    from vtsafety.report import build_report

    import importlib.util

    index = report_path / ("index.html" if report_format == "html" else "index.md")
    plots = importlib.util.find_spec("matplotlib") is not None
    key = {"input": _digest(evolution_path), "format": report_format, "plots": plots, "vts_version": __version__}
    if state.matches("report", key, report_path / "summary.json") and index.exists():
        status = "reused"
    else:
        if not plots:
            log("report: matplotlib is not installed, so the report has tables but no figures "
                "(pip install 'vtsafety[plot]')")
        build_report(evolution_path, report_path, fmt=report_format, force=True, plots=plots)
        state.record("report", key, report_path / "summary.json")
        status = "ran"
    stages.append(StageReport("report", status, time.perf_counter() - t0, report_path))
    log(f"report: {status} ({stages[-1].seconds:.1f} s)")
    return stages


__all__ = ["StageReport", "run_study"]
