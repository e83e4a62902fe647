"""The ray backend: the real model gives the same file as loky bit for bit, and a killed worker's
task is retried with nothing lost (ray reruns the task of a dead worker)."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

ray = pytest.importorskip("ray")

import _synthetic_runner  # noqa: E402
from _synthetic_runner import SyntheticRunner  # noqa: E402
from vtsafety.config import scenario_from_text  # noqa: E402
from vtsafety.samples import create_sample_set, write_samples  # noqa: E402
from vtsafety.simulate import STATUS_OK, simulate_file  # noqa: E402

pytestmark = [pytest.mark.distributed, pytest.mark.timeout(600)]

SCENARIO = """
name: ray
irregularity: {wavelength_min: 2, wavelength_max: 30, frequencies: 256}
sampling: {method: sobol, points: 4, seed: 11, probability_accuracy: 0.2}
operation: {speeds: [300 km/h]}
solver: {lead_in: 5, evaluation_length: 20, output_spacing: 0.5}
"""


@pytest.fixture(scope="module")
def local_ray():
    import logging

    # the test runner lives outside the package: ship it to the workers by value
    ray.cloudpickle.register_pickle_by_value(_synthetic_runner)
    ray.init(num_cpus=2, include_dashboard=False, logging_level=logging.WARNING, log_to_driver=False)
    yield
    ray.shutdown()
    ray.cloudpickle.unregister_pickle_by_value(_synthetic_runner)


def _hist(path):
    with h5py.File(path, "r") as f:
        return f["status"][()], f["histories"][()]


def test_unreachable_ray_cluster_is_a_clear_error(tmp_path):
    # runs before the module's ray instance exists (file order), so the CLI connects itself
    from typer.testing import CliRunner

    from vtsafety.cli.main import app

    assert not ray.is_initialized()
    samples = tmp_path / "samples.h5"
    write_samples(create_sample_set(scenario_from_text(SCENARIO)), samples)
    result = CliRunner().invoke(app, ["simulate", str(samples), "-o", str(tmp_path / "h.h5"), "--backend", "ray",
                                      "--scheduler", "127.0.0.1:9", "-q"])
    assert result.exit_code == 2, result.output
    assert "cannot connect to the ray cluster" in result.output
    assert not (tmp_path / "h.h5").exists() and not (tmp_path / "h.h5.partial").exists()


def test_ray_matches_loky_with_the_real_model(local_ray, tmp_path):
    samples = tmp_path / "samples.h5"
    write_samples(create_sample_set(scenario_from_text(SCENARIO)), samples)
    simulate_file(samples, tmp_path / "loky.h5", jobs=2)
    summary = simulate_file(samples, tmp_path / "ray.h5", backend="ray", jobs=2)
    assert summary.ok == 4, summary
    s_loky, h_loky = _hist(tmp_path / "loky.h5")
    s_ray, h_ray = _hist(tmp_path / "ray.h5")
    assert np.all(s_loky == STATUS_OK)
    assert np.array_equal(s_loky, s_ray) and np.array_equal(h_loky, h_ray)
    assert np.all(np.isfinite(h_ray))


def test_ray_survives_a_killed_worker(local_ray, tmp_path):
    text = SCENARIO.replace("points: 4", "points: 16")
    samples = tmp_path / "samples.h5"
    write_samples(create_sample_set(scenario_from_text(text)), samples)
    simulate_file(samples, tmp_path / "loky.h5", jobs=2, runner=SyntheticRunner())
    marker = tmp_path / "crash-once"
    marker.write_text("x")
    crashed = simulate_file(samples, tmp_path / "ray-crash.h5", backend="ray", jobs=2,
                            runner=SyntheticRunner(crash={4}, crash_marker=str(marker)))
    assert not marker.exists(), "the injected worker kill did not happen"
    status, hist = _hist(tmp_path / "ray-crash.h5")
    assert crashed.failed == 0 and np.all(status == STATUS_OK)
    assert np.array_equal(hist, _hist(tmp_path / "loky.h5")[1])
