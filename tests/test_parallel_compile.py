"""The first run's compilation in two processes (VehicleTrackRunner.warm_up).

On a first run a helper process compiles the track's kernels into numba's cache while the parent
compiles the vehicle's and the contact's; the coupled loop, compiled last in the parent, loads
the helper's code from the cache.  That only saves time if the helper compiles the kernels for
exactly the argument types of the run (otherwise the run compiles them again), and it must never
change a result: the code loaded from the cache is the code the parent would have compiled
(IEEE arithmetic, no fastmath: vtsafety/_jit.py).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from vtsafety.config import Scenario, load_scenario

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "paper-350kmh.yaml"


def _tiny() -> Scenario:
    data = load_scenario(CONFIG).model_dump(mode="json")
    data["solver"].update(lead_in=1.0, evaluation_length=2.0)
    return Scenario.model_validate(data)


def test_compile_kernels_names_its_parts():
    from vtsafety import dynamics
    from vtsafety.study import build_model, irregularity_grid

    tiny = _tiny()
    with pytest.raises(ValueError, match="part must be one of"):
        dynamics.compile_kernels(build_model(tiny), x=irregularity_grid(tiny), speed=97.0, part="rails")


def test_the_compile_helper_runs_and_exits_cleanly():
    # the helper as warm_up starts it, in this test session's cache (it loads or compiles the
    # track kernels there): a failure in the helper's code shows as a non-zero exit
    from vtsafety.runner import _start_compile_helper

    proc = _start_compile_helper(_tiny())
    assert proc is not None
    assert proc.wait(timeout=600) == 0


def test_a_broken_helper_only_costs_its_time(monkeypatch):
    # warm_up does not depend on the helper: one that fails at once leaves the parent to compile
    # (here: load) everything itself, and the warm-up completes
    from vtsafety import runner as R
    from vtsafety.samples import create_sample_set

    started = []

    def failing(scenario):
        started.append(subprocess.Popen([sys.executable, "-c", "raise SystemExit(3)"]))
        return started[-1]

    monkeypatch.setattr(R, "_start_compile_helper", failing)
    monkeypatch.setattr(R.VehicleTrackRunner, "needs_compiling", lambda self: True)
    monkeypatch.setattr(R, "_cores", lambda: 2)
    R.VehicleTrackRunner().warm_up(create_sample_set(_tiny(), points=2))
    assert len(started) == 1 and started[0].returncode == 3  # started, and waited for (no zombie)


_PROBE = """
import hashlib, json, sys
import numpy as np
from numba.core import event
compiled = []
class Rec(event.Listener):
    def on_start(self, e):
        d = e.data["dispatcher"].py_func
        compiled.append(d.__module__ + "." + d.__name__)
    def on_end(self, e):
        pass
from vtsafety.config import Scenario
from vtsafety import dynamics
from vtsafety.study import build_model, irregularity_grid
scenario = Scenario.model_validate_json(sys.stdin.read())
model = build_model(scenario)
x = irregularity_grid(scenario)
if sys.argv[1] == "part":
    dynamics.compile_kernels(model, x=x, speed=float(scenario.operation.speeds[0]), part="track")
else:
    event.register("numba:compile", Rec())
    r = dynamics.run_sample(model, x=x, rail_irregularity=np.zeros((4, x.size)),
                            speed=float(scenario.operation.speeds[0]))
    digest = hashlib.sha256(r.histories.tobytes() + r.extreme_max.tobytes() + r.extreme_min.tobytes()).hexdigest()
    print(json.dumps({"compiled": compiled, "status": int(r.status), "digest": digest}))
"""


@pytest.mark.slow
def test_the_run_loads_the_helpers_track_kernels(tmp_path):
    # from an empty cache: the track part compiled in one process, then a run in another compiles
    # everything else but none of the track's kernels, and gives bit for bit the results of a run
    # that compiled everything itself (about three minutes on two cores)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "split"))
    text = _tiny().model_dump_json()
    first = subprocess.run([sys.executable, "-c", _PROBE, "part"], input=text, text=True, env=env,
                           capture_output=True, timeout=900)
    assert first.returncode == 0, first.stderr[-2000:]
    second = subprocess.run([sys.executable, "-c", _PROBE, "run"], input=text, text=True, env=env,
                            capture_output=True, timeout=900)
    assert second.returncode == 0, second.stderr[-2000:]
    out = json.loads(second.stdout.strip().splitlines()[-1])
    assert out["status"] == 0
    compiled = out["compiled"]
    assert "vtsafety.dynamics.kernel.run_kernel" in compiled  # the run compiled its own loop
    track = [name for name in compiled if name.startswith("vtsafety.track.")]
    assert track == [], f"the run compiled track kernels again: {track}"
    alone = subprocess.run([sys.executable, "-c", _PROBE, "run"], input=text, text=True, capture_output=True,
                           env=dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "alone")), timeout=900)
    assert alone.returncode == 0, alone.stderr[-2000:]
    single = json.loads(alone.stdout.strip().splitlines()[-1])
    assert any(name.startswith("vtsafety.track.") for name in single["compiled"])  # it compiled them itself
    assert single["digest"] == out["digest"]
