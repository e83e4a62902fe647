"""`vts run` end to end on the shipped quickstart scenario, and its resume."""

from __future__ import annotations

import json
import os
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from vtsafety.cli.main import app

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
runner = CliRunner()


@pytest.mark.timeout(600)
def test_quickstart_end_to_end_then_resume(tmp_path):
    out = tmp_path / "run"
    first = runner.invoke(app, ["run", str(CONFIGS / "quickstart.yaml"), "-o", str(out), "--jobs", "2", "--json", "-q"])
    assert first.exit_code == 0, first.output
    stages = json.loads(first.stdout.strip().splitlines()[-1])
    assert [s["stage"] for s in stages] == ["sample", "simulate", "evolve", "report"]
    assert all(s["status"] == "ran" for s in stages)
    with h5py.File(out / "histories.h5", "r") as f:
        assert np.all(f["status"][()] == 1), f["status_reason"][()]
        hist = f["histories"][()]
        assert np.all(np.isfinite(hist))
        units = [u.decode() if isinstance(u, bytes) else u for u in f["channel_units"][()]]
        assert "m/s^2" in units and "N" in units
    summary = json.loads((out / "report" / "summary.json").read_text())
    assert summary  # the report's own tests check its content; here: it exists and parses
    stamp = {p: os.stat(out / p).st_mtime_ns for p in ("samples.h5", "histories.h5", "evolution.h5")}

    second = runner.invoke(app, ["run", str(CONFIGS / "quickstart.yaml"), "-o", str(out), "--json", "-q"])
    assert second.exit_code == 0, second.output
    stages = json.loads(second.stdout.strip().splitlines()[-1])
    assert all(s["status"] == "reused" for s in stages), stages
    assert {p: os.stat(out / p).st_mtime_ns for p in stamp} == stamp  # nothing recomputed or rewritten


@pytest.mark.timeout(600)
def test_run_without_matplotlib_writes_a_tables_only_report(tmp_path, monkeypatch):
    import importlib.util

    from vtsafety.run import run_study

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "matplotlib" else real(name, *a))
    # as on a first run (empty numba cache): vts run must say that it compiles, before it does
    monkeypatch.setattr("vtsafety._jit.cache_is_warm", lambda module, function: False)
    (tmp_path / "s.yaml").write_text(
        "irregularity: {wavelength_min: 2, wavelength_max: 40, frequencies: 512}\n"
        "sampling: {points: 4, seed: 2, probability_accuracy: 0.2}\n"
        "operation: {speeds: [250 km/h]}\nsolver: {lead_in: 10, evaluation_length: 10, output_spacing: 0.5}\n"
        "track: {model: rigid}\n"
    )
    messages = []
    stages = run_study(tmp_path / "s.yaml", tmp_path / "run", log=messages.append)
    assert [s.name for s in stages] == ["sample", "simulate", "evolve", "report"]
    assert any("matplotlib is not installed" in m for m in messages)
    said = [m for m in messages if m.startswith("compiling")]
    assert len(said) == 2 and "numerical kernels" in said[0] and "GDEE kernels" in said[1]
    assert messages.index(said[0]) < next(i for i, m in enumerate(messages) if m.startswith("simulate:"))
    report = tmp_path / "run" / "report"
    assert (report / "summary.json").exists() and (report / "tables" / "table3.csv").exists()
    assert not list(report.rglob("*.png"))


@pytest.mark.timeout(600)
def test_stage_reuse_follows_content_and_options_not_file_times(tmp_path):
    from vtsafety.run import run_study

    (tmp_path / "s.yaml").write_text(
        "irregularity: {wavelength_min: 2, wavelength_max: 40, frequencies: 512}\n"
        "sampling: {points: 4, seed: 2, probability_accuracy: 0.2}\n"
        "operation: {speeds: [250 km/h]}\nsolver: {lead_in: 10, evaluation_length: 10, output_spacing: 0.5}\n"
        "track: {model: rigid}\n"
    )
    run = tmp_path / "run"

    def statuses(**kw):
        return {s.name: s.status for s in run_study(tmp_path / "s.yaml", run, **kw)}

    assert statuses() == {"sample": "ran", "simulate": "ran", "evolve": "ran", "report": "ran"}
    assert statuses()["evolve"] == "reused"
    # another grid is another result: evolve and report run again (they were reused by file time)
    again = statuses(grid=32)
    assert again["evolve"] == "ran" and again["report"] == "ran"
    with h5py.File(run / "evolution.h5") as f:
        assert f.attrs["grid_nodes"] == 32
    # a foreign evolution file dropped in (newer than the histories) is not taken for this run's
    import shutil

    shutil.copy(run / "evolution.h5", tmp_path / "mine.h5")
    with h5py.File(tmp_path / "mine.h5", "r+") as f:
        f.attrs["grid_nodes"] = 999  # any change of content
    shutil.copy(tmp_path / "mine.h5", run / "evolution.h5")
    assert statuses(grid=32)["evolve"] == "ran"
    with h5py.File(run / "evolution.h5") as f:
        assert f.attrs["grid_nodes"] == 32
    assert statuses(grid=32) == {"sample": "reused", "simulate": "reused", "evolve": "reused", "report": "reused"}
