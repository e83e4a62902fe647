"""Every kernel of a coupled run and of the density evolution, recompiled with numba's bounds
checks (NUMBA_BOUNDSCHECK=1, in a subprocess with its own cache): no index leaves its array.

Jitted code does not check indices by default, so an off-by-one reads garbage silently.  The
run covers the static start, the flexible track on a moving segment with its transfers, both
contact geometries (table and online search) and the GDEE; its numbers must equal the normal
build's (bounds checks add branches, not arithmetic; 1e-9 of each channel's range allows for
nothing but a different libm path).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

SCRIPT = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    from vtsafety.config import scenario_from_text
    from vtsafety.samples import create_sample_set
    from vtsafety.simulate import VehicleTrackRunner
    from vtsafety.pdem.evolution import GdeeSettings, Limit, evolve_index

    base = '''
    name: boundscheck
    irregularity: {wavelength_min: 2, wavelength_max: 40, frequencies: 256}
    sampling: {method: sobol, points: 2, seed: 5, probability_accuracy: 0.3}
    operation: {speeds: [300 km/h]}
    solver: {lead_in: 10, evaluation_length: 40, output_spacing: 0.5}
    track: {window_length: 80 m, window_step: 5 m}
    '''
    out = {}
    for geometry in ("table", "online"):
        text = base + "contact: {geometry: %s}\\n" % geometry
        samples = create_sample_set(scenario_from_text(text))
        runner = VehicleTrackRunner()
        names = runner.channels(samples.scenario).names
        status, reason, hist = runner.run(samples, 1, samples.scenario.operation.speeds[0], names)[:3]
        out[geometry] = {"status": int(status), "reason": reason, "hist": np.asarray(hist).tolist()}
    rng = np.random.default_rng(2)
    h = np.cumsum(rng.normal(0.0, 0.01, (40, 60)), axis=1)
    ev = evolve_index(h, np.full(40, 1 / 40), settings=GdeeSettings(n_grid=48),
                      limit=Limit("upper", float("nan"), 0.05))
    out["gdee"] = {"mean": ev.mean.tolist(), "first_passage": ev.first_passage}
    json.dump(out, open(sys.argv[1], "w"))
    """
)


def _run(tmp_path, name, env_extra):
    path = tmp_path / f"{name}.json"
    env = {**os.environ, **env_extra}
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(path)], env=env, capture_output=True,
                          text=True, timeout=1200)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(path.read_text())


@pytest.mark.timeout(1500)
def test_kernels_stay_inside_their_arrays(tmp_path):
    checked = _run(tmp_path, "checked", {"NUMBA_BOUNDSCHECK": "1", "NUMBA_CACHE_DIR": str(tmp_path / "cache")})
    plain = _run(tmp_path, "plain", {})
    for geometry in ("table", "online"):
        assert checked[geometry]["status"] == 1, checked[geometry]["reason"]
        a = np.array(checked[geometry]["hist"])
        b = np.array(plain[geometry]["hist"])
        assert np.all(np.isfinite(a))
        scale = np.ptp(b, axis=-1, keepdims=True) + 1e-12
        assert np.all(np.abs(a - b) <= 1e-9 * scale), geometry
    np.testing.assert_allclose(checked["gdee"]["mean"], plain["gdee"]["mean"], rtol=1e-12, atol=1e-15)
    assert 0.0 < plain["gdee"]["first_passage"] < 1.0
    assert checked["gdee"]["first_passage"] == pytest.approx(plain["gdee"]["first_passage"], abs=1e-12)
