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


def test_a_first_run_says_it_compiles_and_the_rate_starts_after(tmp_path, monkeypatch):
    import time

    from _synthetic_runner import SyntheticRunner
    from vtsafety.config import scenario_from_text
    from vtsafety.samples import create_sample_set, write_samples
    from vtsafety.simulate import VehicleTrackRunner, simulate_file

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "empty-cache"))
    assert VehicleTrackRunner().needs_compiling()  # nothing cached there

    events = []

    class Compiling(SyntheticRunner):
        def needs_compiling(self):
            return True

        def warm_up(self, samples):
            events.append("warm_up")
            time.sleep(0.05)

    scenario = scenario_from_text("sampling: {method: sobol, points: 4, seed: 1, probability_accuracy: 0.5}\n"
                                  "irregularity: {frequencies: 64, wavelength_max: 30}\n"
                                  "solver: {lead_in: 5, evaluation_length: 20, output_spacing: 0.5}\n")
    write_samples(create_sample_set(scenario), tmp_path / "s.h5")
    simulate_file(tmp_path / "s.h5", tmp_path / "h.h5", runner=Compiling(), log=events.append,
                  progress=lambda done, total, failed: events.append(done))
    assert events[0].startswith("compiling the numerical kernels") and events[1] == "warm_up"
    assert events[2] == 0 and events[-1] == 4  # the progress clock starts after compiling


def test_progress_in_a_pipe_never_prints_nan(capsys):
    from vtsafety.cli.progress import progress_reporter

    with progress_reporter("simulate", every_s=0.0) as update:
        update(0, 8, 0)
        update(1, 8, 0)
    err = capsys.readouterr().err
    assert "nan" not in err and "ETA unknown" in err and "simulate: 1/8" in err


def test_vts_plot_draws_one_sample_and_writes_its_data(tmp_path):
    import csv

    from _histories_factory import PAPER_CHANNELS, write_histories

    x = np.arange(400) * 0.25
    h = np.zeros((1, 3, 7, x.size))
    h[0, :, :, :] = np.sin(2 * np.pi * x / 5.0)  # a 5 m wavelength: the PSD peaks at 0.2 1/m
    status = np.array([[1, 1, 2]], dtype=np.int8)
    src = write_histories(tmp_path / "h.h5", histories=h, probability=np.full(3, 1 / 3), channels=PAPER_CHANNELS,
                          positions=x, status=status)
    out = tmp_path / "run.png"
    r = runner.invoke(app, ["plot", str(src), "-o", str(out), "--point", "1", "-c", "derailment_left"])
    assert r.exit_code == 0, r.output
    for suffix in (".png", ".svg", ".csv"):
        assert out.with_suffix(suffix).is_file()
    rows = list(csv.reader(out.with_suffix(".csv").open()))
    assert rows[0] == ["position [m]", "derailment_left [1]"] and len(rows) == 1 + x.size
    psd = list(csv.reader((tmp_path / "run.psd.csv").open()))
    peak = max(psd[1:], key=lambda row: float(row[2]))
    assert abs(float(peak[0]) - 0.2) < 0.02  # Welch resolution here: 1 / (nperseg x 0.25 m)
    # errors are one line, exit 2
    for argv, text in ((["-c", "no_such", "--force"], "no channel"), (["--point", "2", "--force"], "did not finish"),
                       (["--point", "9", "--force"], "outside"), ([], "exists")):
        r = runner.invoke(app, ["plot", str(src), "-o", str(out), *argv])
        assert r.exit_code == 2 and text in r.output, (argv, r.output)
