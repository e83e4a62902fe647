"""What the command line prints is what an engineer reads: units kept in --help, speeds in km/h
without float noise, seeds as numbers."""

from __future__ import annotations

import json

import numpy as np
from typer.testing import CliRunner

from vtsafety.cli.main import app

runner = CliRunner()


def test_help_keeps_its_units_and_flags_show_no_type():
    # help texts are plain text: "[mm]" and "[km/h]" are units, not rich markup to swallow
    contact = runner.invoke(app, ["contact", "--help"], env={"COLUMNS": "200"})
    assert contact.exit_code == 0
    assert "Track gauge [mm]" in contact.output and "[kN]" in contact.output
    simulate = runner.invoke(app, ["simulate", "--help"], env={"COLUMNS": "200"})
    assert "[km/h]" in simulate.output and "<bool>" not in simulate.output


def test_speeds_in_km_h_come_back_exact():
    from vtsafety.config.units import kmh, to_si

    assert 300 * (1 / 3.6) * 3.6 != 300  # the float noise this guards against (units table: x * (1/3.6))
    for v in (250, 300, 350, 385, 400.5):
        assert kmh(to_si(f"{v} km/h", "speed")) == v
    assert list(kmh(np.array([300, 350]) / 3.6)) == [300.0, 350.0]


def test_sample_json_gives_the_seed_as_a_number(tmp_path):
    config = tmp_path / "s.yaml"
    config.write_text("sampling: {method: sobol, points: 8, seed: 12345678901234567890123}\n"
                      "irregularity: {frequencies: 64, wavelength_max: 30}\n")
    r = runner.invoke(app, ["sample", str(config), "-o", str(tmp_path / "s.h5"), "--json"])
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["seed"] == 12345678901234567890123
