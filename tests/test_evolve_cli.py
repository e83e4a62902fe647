"""`vts evolve` end to end through typer's CliRunner."""

from __future__ import annotations

import json

import h5py
import numpy as np
from typer.testing import CliRunner

from _histories_factory import PAPER_CHANNELS, write_histories
from vtsafety.cli.main import app

runner = CliRunner()
POS = np.arange(80) * 0.5


def _src(tmp_path, **kw):
    rng = np.random.default_rng(1)
    a = rng.uniform(0.5, 1.5, (1, 40, 7, 1))
    h = 0.1 * a * np.cos(2 * np.pi * POS / 10.0 + rng.uniform(0, 6.3, (1, 40, 7, 1)))
    return write_histories(tmp_path / "h.h5", histories=h, probability=np.full(40, 1 / 40),
                           channels=PAPER_CHANNELS, positions=POS, **kw)  # fmt: skip


def _one_error_line(result):
    lines = [ln for ln in result.output.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, result.output
    assert lines[0].startswith("error:"), result.output
    return lines[0]


def test_missing_file_exits_2_with_one_line(tmp_path):
    r = runner.invoke(app, ["evolve", str(tmp_path / "nope.h5"), "-o", str(tmp_path / "e.h5")])
    assert r.exit_code == 2
    assert "no such file" in _one_error_line(r)


def test_wrong_kind_exits_2_with_one_line(tmp_path):
    with h5py.File(tmp_path / "s.h5", "w") as f:
        f.attrs["vts_kind"] = "samples"
        f.attrs["complete"] = True
    r = runner.invoke(app, ["evolve", str(tmp_path / "s.h5"), "-o", str(tmp_path / "e.h5")])
    assert r.exit_code == 2
    assert "expected a histories file" in _one_error_line(r)
    (tmp_path / "t.txt").write_text("not hdf5")
    r = runner.invoke(app, ["evolve", str(tmp_path / "t.txt"), "-o", str(tmp_path / "e.h5")])
    assert r.exit_code == 2 and "not an HDF5 file" in _one_error_line(r)


def test_bad_options_exit_2(tmp_path):
    src = _src(tmp_path)
    for extra in (["--levels", "0.5,abc"], ["--levels", "1.5"], ["--indices", "nope"], ["--limiter", "x"], ["--cfl", "1.5"]):
        r = runner.invoke(app, ["evolve", str(src), "-o", str(tmp_path / "e.h5"), *extra])
        assert r.exit_code == 2, (extra, r.output)
        _one_error_line(r)
    assert not (tmp_path / "e.h5").exists()


def test_runs_and_prints_path_and_json(tmp_path):
    st = np.ones((1, 40), dtype=np.int8)
    st[0, :4] = 2
    src = _src(tmp_path, status=st)
    out = tmp_path / "e.h5"
    r = runner.invoke(app, ["evolve", str(src), "-o", str(out), "--grid", "48", "--levels", "0.5,0.954", "-i",
                            "derailment_left,derailment_right"])  # fmt: skip
    assert r.exit_code == 0, r.output
    assert r.stdout.strip().splitlines()[-1] == str(out)
    assert "4 of 40 sample(s) did not finish" in r.output and "probability 0.1 counts as exceedance" in r.output
    r = runner.invoke(app, ["evolve", str(src), "-o", str(out), "--grid", "48", "--json", "-q"])
    assert r.exit_code == 2 and "exists" in r.output  # no --force
    r = runner.invoke(app, ["evolve", str(src), "-o", str(out), "--grid", "48", "--json", "-q", "--force", "--method", "mc"])
    assert r.exit_code == 0, r.output
    summary = json.loads(r.stdout)
    assert summary["method"] == "mc" and summary["points_excluded"] == [4]
    with h5py.File(src, "r") as f:  # speeds in km/h, as everywhere a user reads them, without float noise
        assert summary["speed_kmh"] == [round(float(v) * 3.6, 9) for v in f["speed"][()]] and "speeds" not in summary
    assert summary["probability_lost"][0] == 0.1 or abs(summary["probability_lost"][0] - 0.1) < 1e-12
    assert len(summary["indices"]) == 7
