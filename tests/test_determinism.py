"""Same scenario and seed → identical samples, histories and evolution, whatever the worker count
or resume history, with the real vehicle-track model."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from vtsafety.config import scenario_from_text
from vtsafety.pdem import evolve_file
from vtsafety.samples import create_sample_set, read_samples, write_samples
from vtsafety.simulate import STATUS_OK, simulate_file

SCENARIO = """
name: determinism
irregularity: {wavelength_min: 2, wavelength_max: 40, frequencies: 512}
sampling: {method: sobol, points: 4, seed: 21, probability_accuracy: 0.2}
operation: {speeds: [250 km/h, 350 km/h]}
solver: {lead_in: 10, evaluation_length: 15, output_spacing: 0.5}
track: {end_margin: 30, window_length: 0 m}
"""


def _arrays(path, names):
    with h5py.File(path, "r") as f:
        return {n: f[n][()] for n in names}


@pytest.mark.timeout(900)
def test_bit_identical_across_jobs_and_resume(tmp_path):
    scenario = scenario_from_text(SCENARIO)
    write_samples(create_sample_set(scenario), tmp_path / "a.h5")
    write_samples(create_sample_set(scenario), tmp_path / "b.h5")
    a, b = read_samples(tmp_path / "a.h5"), read_samples(tmp_path / "b.h5")
    for name in ("theta", "probability", "mapping", "sigma"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    x = np.linspace(0, 50, 201)
    assert np.array_equal(a.irregularity(3, x), b.irregularity(3, x))

    one = simulate_file(tmp_path / "a.h5", tmp_path / "h1.h5", jobs=1)
    two = simulate_file(tmp_path / "a.h5", tmp_path / "h2.h5", jobs=2)
    assert one.ok == two.ok == 8, one.failures
    simulate_file(tmp_path / "a.h5", tmp_path / "h3.h5", only="1,3", jobs=2)
    simulate_file(tmp_path / "a.h5", tmp_path / "h3.h5", resume=True, jobs=1)
    names = ("histories", "extreme_max", "extreme_min", "status")
    h1, h2, h3 = (_arrays(tmp_path / f"h{i}.h5", names) for i in (1, 2, 3))
    assert np.all(h1["status"] == STATUS_OK)
    for n in names:
        assert np.array_equal(h1[n], h2[n], equal_nan=True), n
        assert np.array_equal(h1[n], h3[n], equal_nan=True), n
    # the physics responded: finite, non-trivial index histories that differ between samples
    hist = h1["histories"]
    assert np.all(np.isfinite(hist)) and np.ptp(hist[0, :, 0, :], axis=1).min() > 0
    assert not np.array_equal(hist[0, 0], hist[0, 1])

    evolve_file(tmp_path / "h1.h5", tmp_path / "e1.h5", grid=64, jobs=1)
    evolve_file(tmp_path / "h2.h5", tmp_path / "e2.h5", grid=64, jobs=2)
    with h5py.File(tmp_path / "e1.h5", "r") as f1, h5py.File(tmp_path / "e2.h5", "r") as f2:
        def walk(g1, g2):
            for key in g1:
                if isinstance(g1[key], h5py.Group):
                    walk(g1[key], g2[key])
                else:
                    assert np.array_equal(g1[key][()], g2[key][()], equal_nan=g1[key].dtype.kind == "f"), key
        walk(f1, f2)


@pytest.mark.timeout(600)
def test_moving_track_segment_end_to_end(tmp_path):
    # the moving segment through the whole simulate path: ok, and identical for any worker count
    text = SCENARIO.replace("track: {end_margin: 30, window_length: 0 m}", "track: {end_margin: 30, window_length: 80, window_step: 5}")
    text = text.replace("evaluation_length: 15", "evaluation_length: 60")
    write_samples(create_sample_set(scenario_from_text(text)), tmp_path / "s.h5")
    one = simulate_file(tmp_path / "s.h5", tmp_path / "h1.h5", only="0,1", jobs=1)
    two = simulate_file(tmp_path / "s.h5", tmp_path / "h2.h5", only="0,1", jobs=2)
    assert one.ok == two.ok == 4, one.failures
    h1, h2 = (_arrays(tmp_path / f"h{i}.h5.partial", ("histories",))["histories"] for i in (1, 2))
    assert np.array_equal(h1, h2, equal_nan=True)
    assert np.all(np.isfinite(h1[:, :2]))
