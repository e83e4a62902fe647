"""The simulate fan-out: determinism over workers, failures recorded, resume, crashed workers.

These tests use a synthetic runner (tests/_synthetic_runner.py) so they exercise the pool, the
histories file and the resume logic without the cost of the vehicle-track model.
"""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from _synthetic_runner import SyntheticRunner
from vtsafety.config import scenario_from_text
from vtsafety.errors import ConfigError, StoreError
from vtsafety.io.hdf5 import open_input
from vtsafety.samples import create_sample_set, write_samples
from vtsafety.simulate import REASON_BYTES, STATUS_FAILED, STATUS_OK, simulate_file

SCENARIO = """
name: fanout
irregularity: {wavelength_min: 2, wavelength_max: 30, frequencies: 256}
sampling: {method: sobol, points: 16, seed: 3, probability_accuracy: 0.2}
operation: {speeds: [250 km/h, 300 km/h]}
solver: {lead_in: 5, evaluation_length: 20, output_spacing: 0.5}
"""


@pytest.fixture()
def samples_file(tmp_path):
    path = tmp_path / "samples.h5"
    write_samples(create_sample_set(scenario_from_text(SCENARIO)), path)
    return path


def _read(path):
    with h5py.File(path, "r") as f:
        return f["histories"][()], f["status"][()], f["extreme_max"][()]


def test_jobs_1_and_2_are_bit_identical(samples_file, tmp_path):
    one = simulate_file(samples_file, tmp_path / "h1.h5", jobs=1, runner=SyntheticRunner())
    two = simulate_file(samples_file, tmp_path / "h2.h5", jobs=2, runner=SyntheticRunner())
    assert one.ok == two.ok == 32 and one.failed == two.failed == 0
    h1, s1, e1 = _read(tmp_path / "h1.h5")
    h2, s2, e2 = _read(tmp_path / "h2.h5")
    assert np.array_equal(h1, h2) and np.array_equal(s1, s2) and np.array_equal(e1, e2)
    assert np.all(s1 == STATUS_OK) and np.all(np.isfinite(h1))
    with open_input(tmp_path / "h1.h5", kind="histories") as f:
        assert f["histories"].attrs["units"]
        assert [d.label for d in f["histories"].dims] == ["speed", "point", "channel", "position"]
        assert f["probability"][()].sum() == pytest.approx(1.0, abs=1e-12)


def test_failed_samples_are_recorded_and_the_batch_goes_on(samples_file, tmp_path):
    out = tmp_path / "h.h5"
    summary = simulate_file(samples_file, out, jobs=2, runner=SyntheticRunner(fail={3}, nonfinite={5}))
    assert summary.failed == 4 and summary.ok == 28  # 2 bad points x 2 speeds
    _, status, _ = _read(out)
    assert np.all(status[:, [3, 5]] == STATUS_FAILED)
    with h5py.File(out, "r") as f:
        reasons = f["status_reason"][()]
        # fixed length: the reasons live in the dataset's chunks, not in the global heap
        assert h5py.check_string_dtype(f["status_reason"].dtype).length == REASON_BYTES
    assert b"injected failure at point 3" in reasons[0, 3]
    assert b"non-finite" in reasons[1, 5]
    # retry only the failed ones, now with a runner that works: the rest is not recomputed
    again = simulate_file(samples_file, out, resume=True, retry_failed=True, runner=SyntheticRunner())
    assert again.ran == 4 and again.failed == 0
    reference = simulate_file(samples_file, tmp_path / "ref.h5", runner=SyntheticRunner())
    assert np.array_equal(_read(out)[0], _read(tmp_path / "ref.h5")[0]) and reference.ok == 32


def test_partial_run_resumes_to_the_uninterrupted_result(samples_file, tmp_path):
    out = tmp_path / "h.h5"
    first = simulate_file(samples_file, out, only="0..6", runner=SyntheticRunner())
    assert first.ok == 14 and first.output.name == "h.h5.partial"  # incomplete study stays partial
    with pytest.raises(StoreError, match="--resume"):
        simulate_file(samples_file, out, runner=SyntheticRunner())
    second = simulate_file(samples_file, out, resume=True, jobs=2, runner=SyntheticRunner())
    assert second.ran == 18 and second.skipped == 14 and second.output == out
    simulate_file(samples_file, tmp_path / "ref.h5", runner=SyntheticRunner())
    assert np.array_equal(_read(out)[0], _read(tmp_path / "ref.h5")[0])
    # nothing left to do: a resume runs nothing
    assert simulate_file(samples_file, out, resume=True, runner=SyntheticRunner()).ran == 0


def test_a_worker_that_dies_is_retried_then_recorded(samples_file, tmp_path):
    out = tmp_path / "h.h5"
    summary = simulate_file(samples_file, out, jobs=2, runner=SyntheticRunner(crash={2}))
    _, status, _ = _read(out)
    assert np.all(status[:, 2] == STATUS_FAILED)
    assert summary.ok == 30 and summary.failed == 2
    with h5py.File(out, "r") as f:
        assert b"worker process died" in f["status_reason"][0, 2]


def test_existing_output_is_protected_and_bad_options_refused(samples_file, tmp_path):
    out = tmp_path / "h.h5"
    out.write_bytes(b"precious")
    with pytest.raises(StoreError, match="--force"):
        simulate_file(samples_file, out, runner=SyntheticRunner())
    assert out.read_bytes() == b"precious"
    with pytest.raises(ConfigError, match="not a speed of the scenario"):
        simulate_file(samples_file, tmp_path / "x.h5", speeds_kmh=[123], runner=SyntheticRunner())
    with pytest.raises(ConfigError, match="outside"):
        simulate_file(samples_file, tmp_path / "x.h5", only="0..99", runner=SyntheticRunner())
    with pytest.raises(ConfigError, match="--resume"):
        simulate_file(samples_file, tmp_path / "x.h5", retry_failed=True, runner=SyntheticRunner())
    with pytest.raises(StoreError, match="no such file"):
        simulate_file(samples_file.with_name("nope.h5"), tmp_path / "x.h5", runner=SyntheticRunner())
    simulate_file(samples_file, tmp_path / "hist.h5", runner=SyntheticRunner())
    with pytest.raises(StoreError, match="is a histories file, expected a samples file"):
        simulate_file(tmp_path / "hist.h5", tmp_path / "x.h5", runner=SyntheticRunner())


def test_resume_refuses_a_file_from_another_sample_set(samples_file, tmp_path):
    out = tmp_path / "h.h5"
    simulate_file(samples_file, out, only="0", runner=SyntheticRunner())
    other = tmp_path / "other.h5"
    write_samples(create_sample_set(scenario_from_text(SCENARIO), seed=99), other)
    with pytest.raises(StoreError, match="hash mismatch"):
        simulate_file(other, out, resume=True, runner=SyntheticRunner())


def test_failure_reasons_are_fixed_length_and_cut_at_a_character():
    # a long reason is cut on a UTF-8 boundary
    from vtsafety.simulate import _reason_bytes

    long = "é" * REASON_BYTES  # 2 bytes per character
    cut = _reason_bytes(long)
    assert len(cut) == REASON_BYTES and cut.decode("utf-8") == "é" * (REASON_BYTES // 2)
    odd = _reason_bytes("x" + long)  # the cut would split a character: it is dropped
    assert len(odd) == REASON_BYTES - 1 and odd.decode("utf-8") == "x" + "é" * (REASON_BYTES // 2 - 1)
    assert _reason_bytes("short") == b"short"
