"""Fault injection: a full disk at random points of every stage, kills at random moments of
evolve and report, random single-bit flips in every dataset of every file kind, a foreign file
under ``--force``, and a low memory limit.

Each class has a rule that must hold at every fault point tried:

* a command that meets a fault exits 2 with one ``error:`` line (never a traceback or a crash);
* no result is lost or altered: an output that existed before is unchanged (byte for byte), a
  simulate run continues with ``--resume`` to a result bit-identical to an undisturbed run, and a
  flipped bit is either reported as damage or provably harmless (the result is unchanged).

The full disk is a small C library loaded with LD_PRELOAD (``tests/faults/enospc.c``) that fails
every write to the output directory with ENOSPC once a byte budget is spent; the budgets are drawn
at random below the bytes an undisturbed run writes there, so every one of them strikes.
"""

from __future__ import annotations

import hashlib
import os
import resource
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from _synthetic_runner import SyntheticRunner
from vtsafety.config import scenario_from_text
from vtsafety.errors import StoreError
from vtsafety.samples import create_sample_set, read_samples, write_samples
from vtsafety.simulate import simulate_file

TESTS_DIR = Path(__file__).resolve().parent
CLI = [sys.executable, "-m", "vtsafety.cli.main"]
SCALE = max(1, int(os.environ.get("VTS_FAULT_SCALE", "1")))
"""Multiplies the number of fault points of every class (``scripts/fault_campaign.py`` runs more)."""


def _tally(fault_class: str, points: int, refused: int, lost: int = 0, **more: int) -> None:
    """One line per class for the campaign summary (shown with ``pytest -s``)."""
    extra = "".join(f" {k}={v}" for k, v in more.items())
    print(f"\nFAULTS class={fault_class} points={points} one_line_exit_2={refused} lost_or_altered={lost}{extra}")

SCENARIO = """
name: faults
irregularity: {wavelength_min: 2, wavelength_max: 30, frequencies: 256}
sampling: {method: sobol, points: 32, seed: 5, probability_accuracy: 0.2}
operation: {speeds: [300 km/h, 350 km/h]}
solver: {lead_in: 5, evaluation_length: 40, output_spacing: 0.25}
"""

SIMULATE = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {tests!r})
    import typer
    from _synthetic_runner import SyntheticRunner
    from vtsafety.cli._common import handle_errors
    from vtsafety.simulate import simulate_file

    @handle_errors
    def main():
        simulate_file({samples!r}, {out!r}, jobs={jobs}, resume=True, retry_failed={retry}, chunk_size=1,
                      runner=SyntheticRunner(fail={fail}))

    try:
        main()
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    """
)


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _tree(directory: Path) -> dict[str, str]:
    return {str(p.relative_to(directory)): _sha(p) for p in sorted(directory.rglob("*")) if p.is_file()}


def _one_error_line(proc: subprocess.CompletedProcess, *texts: str, where: str = "") -> None:
    """Exit 2 and exactly one ``error:`` line on stderr, naming ``texts`` (``where``: the fault point)."""
    assert proc.returncode == 2, (where, proc.returncode, proc.stderr[-2000:])
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip() and not ln.startswith(("simulate:", "evolve:"))]
    assert len(lines) == 1 and lines[0].startswith("error:"), (where, proc.stderr[-2000:])
    for text in texts:
        assert text in lines[0], (where, lines[0])


def _same_results(a: Path, b: Path) -> bool:
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        return all(np.array_equal(fa[k][()], fb[k][()], equal_nan=True)
                   for k in ("histories", "extreme_max", "extreme_min", "status", "probability"))


@pytest.fixture(scope="module")
def enospc(tmp_path_factory) -> Path:
    """The full-disk injector, compiled for this machine."""
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:  # pragma: no cover - the supported machines have gcc
        pytest.skip("needs a C compiler to build the full-disk injector")
    lib = tmp_path_factory.mktemp("injector") / "enospc.so"
    subprocess.run([compiler, "-shared", "-fPIC", "-O1", "-o", str(lib), str(TESTS_DIR / "faults" / "enospc.c"),
                    "-ldl"], check=True)
    return lib


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """samples.h5, the undisturbed histories (reference.h5, and failed.h5 with two failed points),
    evolution.h5 and a report, outside any fault directory."""
    d = tmp_path_factory.mktemp("study")
    write_samples(create_sample_set(scenario_from_text(SCENARIO)), d / "samples.h5")
    simulate_file(d / "samples.h5", d / "reference.h5", runner=SyntheticRunner())
    simulate_file(d / "samples.h5", d / "failed.h5", runner=SyntheticRunner(fail={3, 7}))
    from vtsafety.pdem import evolve_file

    evolve_file(d / "reference.h5", d / "evolution.h5", grid=32)
    return d


def _faulty_env(lib: Path, directory: Path, budget: int | None, report: Path | None = None) -> dict:
    env = dict(os.environ, LD_PRELOAD=str(lib), VTS_FAULT_DIR=str(directory) + os.sep, CI="true")
    if budget is not None:
        env["VTS_FAULT_BUDGET"] = str(budget)
    if report is not None:
        env["VTS_FAULT_REPORT"] = str(report)
    return env


def _bytes_written(lib: Path, directory: Path, argv: list[str], tmp_path: Path) -> int:
    """Bytes an undisturbed run of ``argv`` writes into ``directory`` (run, then undone)."""
    backup = tmp_path / "backup"
    shutil.copytree(directory, backup)
    count = tmp_path / "written.txt"
    proc = subprocess.run(argv, env=_faulty_env(lib, directory, None, count), capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    shutil.rmtree(directory)
    shutil.copytree(backup, directory)
    shutil.rmtree(backup)
    return int(count.read_text())


# ----------------------------------------------------------------------------------- full disk


@pytest.mark.timeout(600)
def test_a_full_disk_during_simulate_loses_no_finished_sample(enospc, study, tmp_path):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    out = out_dir / "histories.h5"
    script = SIMULATE.format(tests=str(TESTS_DIR), samples=str(study / "samples.h5"), out=str(out), jobs=1,
                             retry=False, fail="()")
    total = _bytes_written(enospc, out_dir, [sys.executable, "-c", script], tmp_path)
    rng = np.random.default_rng(15)
    budgets = sorted(int(b) for b in rng.uniform(0, total, 10 * SCALE))
    struck = 0
    for i, budget in enumerate(budgets):
        for p in out_dir.iterdir():
            p.unlink()
        jobs = 2 if i % 5 == 4 else 1
        script = SIMULATE.format(tests=str(TESTS_DIR), samples=str(study / "samples.h5"), out=str(out), jobs=jobs,
                                 retry=False, fail="()")
        proc = subprocess.run([sys.executable, "-c", script], env=_faulty_env(enospc, out_dir, budget),
                              capture_output=True, text=True, timeout=300)
        _one_error_line(proc, "disk full", where=f"budget {budget} B, jobs {jobs}")
        struck += 1
        # space freed: --resume finishes the study, and the result is the undisturbed one
        again = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
        assert again.returncode == 0, again.stderr[-2000:]
        assert _same_results(out, study / "reference.h5"), f"result altered after a full disk at byte {budget}"
    assert struck == len(budgets) == 10 * SCALE
    _tally("disk-full simulate", len(budgets), struck, bytes_per_run=total)


@pytest.mark.timeout(600)
def test_a_full_disk_while_retrying_failed_samples_keeps_the_finished_file(enospc, study, tmp_path):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    out = out_dir / "histories.h5"
    script = SIMULATE.format(tests=str(TESTS_DIR), samples=str(study / "samples.h5"), out=str(out), jobs=1,
                             retry=True, fail="()")
    shutil.copy(study / "failed.h5", out)
    original = _sha(out)
    total = _bytes_written(enospc, out_dir, [sys.executable, "-c", script], tmp_path)
    assert _sha(out) == original
    rng = np.random.default_rng(2)
    budgets = sorted(int(b) for b in rng.uniform(0, total, 5 * SCALE))
    for budget in budgets:
        for p in out_dir.iterdir():
            p.unlink()
        shutil.copy(study / "failed.h5", out)
        proc = subprocess.run([sys.executable, "-c", script], env=_faulty_env(enospc, out_dir, budget),
                              capture_output=True, text=True, timeout=300)
        _one_error_line(proc, "disk full", where=f"budget {budget} B")
        assert _sha(out) == original, f"the finished file changed after a full disk at byte {budget}"
        again = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
        assert again.returncode == 0, again.stderr[-2000:]
        assert _same_results(out, study / "reference.h5")
    _tally("disk-full simulate --resume --retry-failed", len(budgets), len(budgets), bytes_per_run=total)


def _stage_argv(stage: str, study: Path, out_dir: Path) -> tuple[list[str], Path]:
    if stage == "sample":
        config = out_dir.parent / "scenario.yaml"
        config.write_text(SCENARIO)
        out = out_dir / "samples.h5"
        return [*CLI, "sample", str(config), "-o", str(out), "--force"], out
    if stage == "evolve":
        out = out_dir / "evolution.h5"
        return [*CLI, "evolve", str(study / "reference.h5"), "-o", str(out), "--grid", "32", "--force", "-q"], out
    out = out_dir / "report"
    return [*CLI, "report", str(study / "evolution.h5"), "-o", str(out), "--force", "-q"], out


@pytest.mark.timeout(600)
@pytest.mark.parametrize("stage", ["sample", "evolve", "report"])
def test_a_full_disk_in_sample_evolve_and_report_keeps_the_old_output(enospc, study, tmp_path, stage):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    argv, out = _stage_argv(stage, study, out_dir)
    first = subprocess.run(argv, capture_output=True, text=True, timeout=300)  # the output that must survive
    assert first.returncode == 0, first.stderr[-2000:]
    before = _tree(out_dir)
    total = _bytes_written(enospc, out_dir, argv, tmp_path)
    assert _tree(out_dir) == before
    rng = np.random.default_rng(len(stage))
    tries = (2 if stage == "report" else 3) * SCALE  # a report takes ~8 s (its figures)
    for budget in sorted(int(b) for b in rng.uniform(0, total, tries)):
        proc = subprocess.run(argv, env=_faulty_env(enospc, out_dir, budget), capture_output=True, text=True,
                              timeout=300)
        _one_error_line(proc, "disk full", where=f"{stage}, budget {budget} B")
        assert _tree(out_dir) == before, f"{stage}: old output altered or temporary files left at byte {budget}"
        assert not list(out_dir.glob("*.lock"))
    _tally(f"disk-full {stage}", tries, tries, bytes_per_run=total)


# ------------------------------------------------------------------------------------- kills


@pytest.mark.timeout(600)
@pytest.mark.parametrize("stage", ["evolve", "report"])
def test_a_kill_at_a_random_moment_keeps_the_old_output_or_leaves_the_new_one(study, tmp_path, stage):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    argv, out = _stage_argv(stage, study, out_dir)
    t0 = time.monotonic()
    first = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    duration = time.monotonic() - t0
    assert first.returncode == 0, first.stderr[-2000:]
    before = _tree(out_dir)
    rng = np.random.default_rng(7)
    tries = (2 if stage == "report" else 3) * SCALE  # a report takes ~8 s (its figures)
    for delay in rng.uniform(0.3 * duration, 1.1 * duration, tries):  # after the imports, up to finalisation
        proc = subprocess.Popen(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        # whatever the moment: the old output whole, or the new one whole (equal content for the
        # same input); temporary files or a dead process's lock may remain, and never block
        after = subprocess.run(argv, capture_output=True, text=True, timeout=300)
        assert after.returncode == 0, after.stderr[-2000:]
        if stage == "evolve":
            from vtsafety.report.data import read_evolution

            read_evolution(out)  # complete and verified
        else:
            assert (out / "index.html").exists() and (out / "summary.json").exists()
    kept = {k: v for k, v in _tree(out_dir).items() if not k.startswith(".") and not k.endswith(".lock")}
    assert set(kept) == set(before)
    _tally(f"kill {stage}", tries, 0)


# --------------------------------------------------------------------------------- bit flips


def _stored_extents(ds: h5py.Dataset) -> list[tuple[int, int]]:
    """(file offset, bytes) of a dataset's stored values: each chunk, or its contiguous block."""
    if ds.chunks is not None:
        n = ds.id.get_num_chunks()
        return [(info.byte_offset, info.size) for info in (ds.id.get_chunk_info(i) for i in range(n))]
    offset = ds.id.get_offset()
    return [] if offset is None else [(offset, ds.id.get_storage_size())]


def _flip(path: Path, offset: int, bit: int) -> None:
    with open(path, "r+b") as fh:
        fh.seek(offset)
        byte = fh.read(1)[0]
        fh.seek(offset)
        fh.write(bytes([byte ^ (1 << bit)]))


def _datasets(path: Path) -> list[str]:
    names: list[str] = []
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: names.append(name) if isinstance(obj, h5py.Dataset) else None)
    return names


def _consume(kind: str, path: Path, tmp_path: Path):
    """What every command reads of a file of ``kind``, as comparable arrays."""
    if kind == "samples":
        s = read_samples(path)
        return [s.theta, s.probability, s.sigma, s.mapping, np.frombuffer(s.scenario_yaml.encode(), np.uint8)]
    if kind == "histories":
        from vtsafety.pdem import evolve_file
        from vtsafety.report.data import read_evolution

        out = tmp_path / "flip-evolution.h5"
        evolve_file(path, out, grid=32, method="mc", force=True)
        ev = read_evolution(out)
        return [ev.first_passage, ev.reliability_min, ev.probability_lost,
                *(ev.indices[n].arrays["reliability"] for n in ev.index_names)]
    from vtsafety.report.data import read_evolution

    ev = read_evolution(path)
    return [ev.first_passage, ev.reliability_min, ev.reliability_max, ev.probability_lost, ev.speed, ev.position,
            *(np.asarray(a) for n in ev.index_names for a in ev.indices[n].arrays.values())]  # surfaces read here


@pytest.mark.timeout(600)
@pytest.mark.parametrize("kind,name", [("samples", "samples.h5"), ("histories", "reference.h5"),
                                       ("evolution", "evolution.h5")])
def test_a_flipped_bit_in_any_dataset_is_detected_or_harmless(study, tmp_path, kind, name):
    source = study / name
    reference = _consume(kind, source, tmp_path)
    rng = np.random.default_rng(len(kind))
    detected = harmless = 0
    names = _datasets(source)
    assert len(names) >= 10
    for ds_name in [n for _ in range(SCALE) for n in names]:  # one random bit per dataset and round
        with h5py.File(source, "r") as f:
            extents = _stored_extents(f[ds_name])
        extents = [e for e in extents if e[1] > 0]
        if not extents:
            continue  # compact or empty: its bytes live in the object header
        offset, size = extents[int(rng.integers(len(extents)))]
        victim = tmp_path / name
        shutil.copy(source, victim)
        _flip(victim, offset + int(rng.integers(size)), int(rng.integers(8)))
        try:
            result = _consume(kind, victim, tmp_path)
        except StoreError as exc:
            assert "damaged" in str(exc), f"{ds_name}: {exc}"
            detected += 1
            continue
        same = len(result) == len(reference) and all(
            np.array_equal(np.asarray(a), np.asarray(b), equal_nan=True) for a, b in zip(result, reference))
        assert same, f"a flipped bit in {ds_name} changed the result without being detected"
        harmless += 1
    # the text of the scenario lives in HDF5's global heap: flip a bit inside it too
    victim = tmp_path / name
    shutil.copy(source, victim)
    raw = source.read_bytes()
    at = raw.find(b"wavelength_min")
    assert at > 0
    _flip(victim, at + 3, 1)
    with pytest.raises(StoreError, match="damaged"):
        _consume(kind, victim, tmp_path)
    detected += 1
    _tally(f"bit-flip {kind}", detected + harmless, detected, detected=detected, harmless=harmless,
           datasets=len(names))
    assert detected >= len(names) // 2  # most datasets are read in full, so most flips must be caught


# ---------------------------------------------------------------------- foreign files, memory


@pytest.mark.parametrize("stage", ["sample", "evolve"])
def test_force_never_replaces_a_file_that_vts_did_not_write(study, tmp_path, stage):
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    argv, out = _stage_argv(stage, study, out_dir)
    out.write_text("the user's own notes\n")
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    _one_error_line(proc, "replaces only")
    assert out.read_text() == "the user's own notes\n"
    # a vtsafety file of another kind is refused too
    shutil.copy(study / "reference.h5", out)
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=300)
    _one_error_line(proc, "histories file")
    assert _sha(out) == _sha(study / "reference.h5")
    _tally(f"--force over a foreign file ({stage})", 2, 2)


def test_a_low_memory_limit_is_one_clear_line(study, tmp_path):
    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (2**30, resource.RLIM_INFINITY))

    out = tmp_path / "histories.h5"
    proc = subprocess.run([*CLI, "simulate", str(study / "samples.h5"), "-o", str(out)], capture_output=True,
                          text=True, timeout=300, preexec_fn=limit)
    _one_error_line(proc, "ulimit -v", "1024 MiB")
    assert not out.exists()
    _tally("low memory (ulimit -v 1 GiB)", 1, 1)
