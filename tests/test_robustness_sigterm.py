"""SIGTERM (what batch schedulers send) stops a running simulate like Ctrl-C: exit 130 with one
line, no worker left behind, and a partial file that --resume completes."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from vtsafety.config import scenario_from_text
from vtsafety.samples import create_sample_set, write_samples

TESTS_DIR = Path(__file__).resolve().parent

SCENARIO = """
irregularity: {wavelength_min: 2, wavelength_max: 30, frequencies: 256}
sampling: {method: sobol, points: 64, seed: 5, probability_accuracy: 0.2}
operation: {speeds: [300 km/h]}
solver: {lead_in: 5, evaluation_length: 40, output_spacing: 0.25}
"""

SCRIPT = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {tests!r})
    import typer
    from _synthetic_runner import SyntheticRunner
    from vtsafety.cli._common import handle_errors
    from vtsafety.simulate import simulate_file

    @handle_errors
    def main():
        def progress(done, total, failed):
            print(done, flush=True)
        simulate_file({samples!r}, {out!r}, jobs={jobs}, backend={backend!r}, resume=True, chunk_size=1,
                      runner=SyntheticRunner(delay=0.2), progress=progress)

    try:
        main()
    except typer.Exit as exc:
        sys.exit(exc.exit_code)
    """
)


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


@pytest.mark.timeout(300)
@pytest.mark.parametrize("backend,jobs", [("loky", 1), ("loky", 2), ("dask", 2), ("ray", 2)])
def test_sigterm_stops_cleanly_and_leaves_a_resumable_file(tmp_path, backend, jobs):
    import psutil  # a dependency of dask.distributed

    pytest.importorskip("dask.distributed" if backend == "dask" else "joblib")
    if backend == "ray":
        pytest.importorskip("ray")
    samples = tmp_path / "samples.h5"
    write_samples(create_sample_set(scenario_from_text(SCENARIO)), samples)
    out = tmp_path / "histories.h5"
    script = SCRIPT.format(tests=str(TESTS_DIR), samples=str(samples), out=str(out), jobs=jobs, backend=backend)
    # workers of dask and ray import the synthetic runner by name: the tests folder on their path
    path = os.pathsep.join(p for p in (str(TESTS_DIR), os.environ.get("PYTHONPATH", "")) if p)
    proc = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True, env=dict(os.environ, PYTHONPATH=path))
    seen = 0
    deadline = time.monotonic() + 120
    while seen < 3 and time.monotonic() < deadline:  # a few samples finished: the pool is busy
        line = proc.stdout.readline()
        if not line:
            break
        seen = int(line)
    assert seen >= 3, proc.stderr.read()
    # every process the run started (workers, and for ray its daemons, which leave the group)
    started = psutil.Process(proc.pid).children(recursive=True)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    stopped = time.monotonic() - t0
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err, err
    # one sample of the synthetic runner takes 0.2 s: the stop must not wait for the whole study
    assert stopped < 15.0
    # no worker survives its parent
    for _ in range(100):
        if not _group_alive(proc.pid):
            break
        time.sleep(0.1)
    assert not _group_alive(proc.pid), "worker processes left behind"
    _gone, alive = psutil.wait_procs(started, timeout=30)
    assert not alive, f"{backend}: processes left behind: {[p.info for p in alive] if alive else ''}"
    partial = out.with_name(out.name + ".partial")
    with h5py.File(partial, "r") as f:
        done = int(np.sum(f["status"][()] == 1))
    assert 1 <= done < 64
    # --resume completes it without recomputing what was done
    from _synthetic_runner import SyntheticRunner
    from vtsafety.simulate import simulate_file

    summary = simulate_file(samples, out, resume=True, runner=SyntheticRunner())
    assert summary.ok == 64 and summary.ran == 64 - done
