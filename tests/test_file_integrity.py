"""Damaged or foreign files are refused with exit 2 and one located line, never silently used:
a newer layout version, an edited scenario with its old hash, probabilities outside [0, 1] or
not summing to 1, a status outside its codes, and a resume into a file of another layout."""

from __future__ import annotations

import shutil

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from _synthetic_runner import SyntheticRunner
from vtsafety.cli.main import app
from vtsafety.config import scenario_from_text
from vtsafety.samples import create_sample_set, write_samples
from vtsafety.simulate import simulate_file

runner = CliRunner()

SCENARIO = """
irregularity: {wavelength_min: 2, wavelength_max: 30, frequencies: 256}
sampling: {method: sobol, points: 8, seed: 3, probability_accuracy: 0.2}
operation: {speeds: [300 km/h]}
solver: {lead_in: 5, evaluation_length: 20, output_spacing: 0.5}
evaluation: {limits: {derailment: 0.01}}
"""


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("integrity")
    write_samples(create_sample_set(scenario_from_text(SCENARIO)), d / "samples.h5")
    simulate_file(d / "samples.h5", d / "histories.h5", runner=SyntheticRunner())
    from vtsafety.pdem import evolve_file

    evolve_file(d / "histories.h5", d / "evolution.h5", grid=32)
    return d


def _copy(files, name, tmp_path, edit):
    out = tmp_path / name
    shutil.copy(files / name, out)
    with h5py.File(out, "r+") as f:
        edit(f)
    return out


def _refused(argv, *expected):
    r = runner.invoke(app, argv)
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.output.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), r.output
    for text in expected:
        assert text in r.output, r.output


@pytest.mark.parametrize("name,command", [("samples.h5", "simulate"), ("histories.h5", "evolve"),
                                          ("evolution.h5", "report")])
def test_a_file_from_a_newer_layout_is_refused_by_every_command(files, tmp_path, name, command):
    def future(f):
        f.attrs["vts_format"] = 99

    src = _copy(files, name, tmp_path, future)
    _refused([command, str(src), "-o", str(tmp_path / "out")], "layout version 99")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("rehash,expected", [
    (False, "damaged file: dataset /scenario_yaml"),  # the dataset's own checksum no longer matches
    (True, "does not match its stored SHA-256"),  # dataset checksum redone: the root hash still differs
])
def test_an_edited_scenario_with_its_old_hash_is_damaged(files, tmp_path, rehash, expected):
    from vtsafety.io.hdf5 import content_sha256

    def edit(f):
        text = f["scenario_yaml"].asstr()[()].replace("seed: 3", "seed: 5")
        del f["scenario_yaml"]
        f["scenario_yaml"] = text
        if rehash:
            f["scenario_yaml"].attrs["sha256"] = content_sha256(f["scenario_yaml"])

    src = _copy(files, "samples.h5", tmp_path, edit)
    _refused(["simulate", str(src), "-o", str(tmp_path / "h.h5")], expected)


@pytest.mark.parametrize("edit,expected", [
    (lambda f: f["probability"].__setitem__(0, f["probability"][0] + 0.0317), "sums to"),
    (lambda f: f["probability"].__setitem__(1, 1.5), "outside [0, 1]"),
    (lambda f: f["status"].__setitem__((0, 2), 7), "status holds"),
])
def test_damaged_histories_are_refused_by_evolve(files, tmp_path, edit, expected):
    src = _copy(files, "histories.h5", tmp_path, edit)
    _refused(["evolve", str(src), "-o", str(tmp_path / "e.h5")], "damaged histories file", expected)


def test_a_flipped_reliability_cannot_turn_the_verdict(files, tmp_path):
    """0.9 -> 1.8 (one exponent bit) in a stored reliability used to turn FAIL into PASS."""
    with h5py.File(files / "evolution.h5") as f:
        fp = f["first_passage_reliability"][()]
    assert np.nanmin(fp) < 0.997  # the study fails on its tight derailment limit

    def flip(f):
        v = f["first_passage_reliability"][()]
        v[np.isfinite(v)] = 1.8
        f["first_passage_reliability"][...] = v

    src = _copy(files, "evolution.h5", tmp_path, flip)
    _refused(["report", str(src), "-o", str(tmp_path / "r")], "first_passage_reliability", "outside [0, 1]")
    assert not (tmp_path / "r").exists()


def test_resume_into_a_file_of_an_older_layout_is_refused(files, tmp_path):
    def old(f):
        f.attrs["vts_format"] = 1

    src = _copy(files, "histories.h5", tmp_path, old)
    _refused(["simulate", str(files / "samples.h5"), "-o", str(src), "--resume"], "layout version 1")


def test_force_never_deletes_a_directory_of_the_users_own_files(files, tmp_path):
    mine = tmp_path / "mydata"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious\n")
    _refused(["report", str(files / "evolution.h5"), "-o", str(mine), "--force"], "not a vts report directory")
    assert (mine / "thesis.tex").read_text() == "precious\n"
    # a report directory is replaced with --force, and nothing temporary is left beside it
    rep = tmp_path / "rep"
    for _ in range(2):
        r = runner.invoke(app, ["report", str(files / "evolution.h5"), "-o", str(rep), "--force", "--format", "md"])
        assert r.exit_code == 0, r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mydata", "rep"]
    # one stray file added by the user makes it foreign again
    (rep / "notes.txt").write_text("mine\n")
    _refused(["report", str(files / "evolution.h5"), "-o", str(rep), "--force"], "not a vts report directory")
    assert (rep / "notes.txt").exists()


def test_a_kill_during_creation_never_blocks_resume(files, tmp_path, monkeypatch):
    """The histories file is built under a temporary name: dying halfway leaves nothing under
    the .partial name, so the next run (or --resume) simply starts."""
    import vtsafety.simulate as sim

    real = sim._create_histories

    def dies_halfway(path, *args):
        real(path, *args)
        raise KeyboardInterrupt  # as if killed before the rename

    monkeypatch.setattr(sim, "_create_histories", dies_halfway)
    out = tmp_path / "h.h5"
    with pytest.raises(KeyboardInterrupt):
        simulate_file(files / "samples.h5", out, runner=SyntheticRunner())
    assert list(tmp_path.iterdir()) == []  # no .partial, no temporary left
    monkeypatch.setattr(sim, "_create_histories", real)
    summary = simulate_file(files / "samples.h5", out, resume=True, runner=SyntheticRunner())
    assert summary.ok == 8


def test_an_interrupted_retry_leaves_the_finished_file_whole(files, tmp_path):
    """--resume --retry-failed on a finished file works on a copy: interrupted, the finished
    file is still there byte for byte, and the partial copy resumes."""
    import hashlib

    class Interrupting(SyntheticRunner):
        def run(self, samples, k, speed, channels):
            raise KeyboardInterrupt

    out = tmp_path / "h.h5"
    simulate_file(files / "samples.h5", out, runner=SyntheticRunner(fail=(2, 5)))
    digest = hashlib.sha256(out.read_bytes()).hexdigest()
    with pytest.raises(KeyboardInterrupt):
        simulate_file(files / "samples.h5", out, resume=True, retry_failed=True, runner=Interrupting())
    assert hashlib.sha256(out.read_bytes()).hexdigest() == digest
    summary = simulate_file(files / "samples.h5", out, resume=True, retry_failed=True, runner=SyntheticRunner())
    assert summary.ok == 8 and summary.failed == 0
    assert not out.with_name(out.name + ".partial").exists()


@pytest.mark.parametrize("solver", ["{time_step: 1.0e-9 s}", "{evaluation_length: 1.0e7 m}"])
def test_an_absurdly_expensive_run_is_refused_with_its_cost(tmp_path, solver):
    path = tmp_path / "s.yaml"
    path.write_text(f"solver: {solver}\n")
    r = runner.invoke(app, ["config", "validate", str(path)])
    assert r.exit_code == 2 and "time steps" in r.output and "h on one core" in r.output, r.output


@pytest.mark.parametrize("command", ["simulate", "evolve", "report"])
def test_a_second_writer_on_one_output_is_refused_and_a_dead_one_is_taken_over(files, tmp_path, command):
    import socket
    import subprocess

    src = {"simulate": files / "samples.h5", "evolve": files / "histories.h5", "report": files / "evolution.h5"}[command]
    out = tmp_path / ("out" if command == "report" else "out.h5")
    other = subprocess.Popen(["sleep", "60"])  # stands for another vts process writing the output
    try:
        (tmp_path / f"{out.name}.lock").write_text(f"{other.pid} {socket.gethostname()}")
        _refused([command, str(src), "-o", str(out)], f"process {other.pid}", "is writing this output")
        assert not out.exists()
    finally:
        other.kill()
        other.wait()
    r = runner.invoke(app, [command, str(src), "-o", str(out)])  # its process is gone: taken over
    assert r.exit_code == 0, r.output
    assert out.exists() and not (tmp_path / f"{out.name}.lock").exists()
