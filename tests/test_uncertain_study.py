"""Uncertain parameters through the pipeline: the scenario section, the sample set in 8 + m
dimensions, one model per point, the sensitivity in evolution.h5 and in the report.

The estimators themselves (cell probabilities under the joint density, first-order indices, the
SDOF PDEM check) are verified in test_uncertain.py; here: that every step carries them correctly.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy import stats
from typer.testing import CliRunner

from _histories_factory import Channel, write_histories
from vtsafety.cli.main import app
from vtsafety.config import scenario_from_text, scenario_to_yaml
from vtsafety.errors import ConfigError
from vtsafety.samples import create_sample_set, read_samples, write_samples

runner = CliRunner()
ROOT = Path(__file__).resolve().parents[1]

UNCERTAIN = """
uncertain:
  parameters:
    - {path: vehicle.carbody.mass, distribution: uniform, low: 30 t, high: 42 t, source: assumed}
    - {path: vehicle.primary.kz, distribution: lognormal, mean: 1.176 MN/m, cov: 0.1, source: assumed}
    - {path: contact.flange_back_distance, distribution: truncated_normal, mean: 1353 mm, std: 1 mm,
       low: 1350 mm, high: 1356 mm, source: assumed}
"""

SMALL = """
name: uncertain-smoke
irregularity: {wavelength_min: 2, wavelength_max: 40, frequencies: 512}
sampling: {points: 16, seed: 2, probability_accuracy: 0.2}
operation: {speeds: [250 km/h]}
solver: {lead_in: 10, evaluation_length: 20, output_spacing: 0.5}
track: {model: rigid}
"""


# --------------------------------------------------------------------------------- scenario


def test_the_section_converts_units_and_keeps_other_scenarios_unchanged():
    sc = scenario_from_text(UNCERTAIN)
    mass, kz, b2b = sc.uncertain.parameters
    assert (mass.low, mass.high) == (30e3, 42e3)
    assert kz.mean == pytest.approx(1.176e6) and kz.distribution_spec().std == pytest.approx(1.176e5)
    assert (b2b.mean, b2b.std, b2b.low, b2b.high) == pytest.approx((1.353, 1e-3, 1.350, 1.356))
    assert sc.uncertain.units() == ("kg", "N/m", "m")
    # the text of a scenario without the section has no trace of it (its hash, and so the resume
    # of existing files, is unchanged); with it, the text validates to the same scenario
    assert "\nuncertain:" not in scenario_to_yaml(scenario_from_text(SMALL))
    assert scenario_from_text(scenario_to_yaml(sc)) == sc


@pytest.mark.parametrize("entry, message", [
    ("{path: vehicle.primary.kq, distribution: normal, mean: 1, std: 0.1}", "has no field 'kq'"),
    ("{path: vehicle.geometry.half_wheelbase, distribution: normal, mean: 1.25, std: 0.01}", "run layout"),
    ("{path: track.rail_modes, distribution: normal, mean: 1, std: 0.1}", "not a number field"),
    ("{path: solver.lead_in, distribution: normal, mean: 100, std: 1}", "live in vehicle, track, contact"),
    ("{path: vehicle.primary.kz, distribution: normal, mean: 1.176 MN/m, cov: 0.3}", "must stay > 0"),
    ("{path: contact.friction, distribution: uniform, low: 0.2, high: 1.2}", "must stay <= 1"),
    ("{path: vehicle.primary.kz, distribution: uniform, mean: 1, low: 1, high: 2}", "uniform takes low and high"),
    ("{path: vehicle.primary.kz, distribution: normal, mean: 1 kN, std: 1}", "not a stiffness unit"),
    ("{path: vehicle.primary.kz, distribution: truncated_normal, mean: 1e6, std: 1e5}", "needs low and high"),
])  # fmt: skip
def test_bad_parameters_get_located_errors(entry, message):
    text = f"uncertain:\n  parameters:\n    - {entry}\n"
    with pytest.raises(ConfigError) as exc:
        scenario_from_text(text, source="s.yaml")
    assert "s.yaml:3:" in str(exc.value) and "[uncertain -> parameters -> 0" in str(exc.value)
    assert message in str(exc.value)


def test_duplicates_and_a_bad_correlation_are_refused():
    three = ("uncertain:\n  parameters:\n"
             "    - {path: vehicle.carbody.mass, distribution: uniform, low: 30000, high: 40000}\n"
             "    - {path: vehicle.primary.kz, distribution: uniform, low: 1e6, high: 2e6}\n"
             "    - {path: vehicle.secondary.kz, distribution: uniform, low: 1e5, high: 3e5}\n")  # fmt: skip
    with pytest.raises(ConfigError, match="listed twice: vehicle.primary.kz"):
        scenario_from_text(three.replace("vehicle.secondary.kz", "vehicle.primary.kz"))
    with pytest.raises(ConfigError, match="not positive definite"):
        scenario_from_text(three + "  correlation: [[1, 0.9, -0.9], [0.9, 1, 0.9], [-0.9, 0.9, 1]]\n")
    with pytest.raises(ConfigError, match="entries must lie in"):
        scenario_from_text(three + "  correlation: [[1, 2, 0], [2, 1, 0], [0, 0, 1]]\n")
    with pytest.raises(ConfigError, match="must be 3 x 3"):
        scenario_from_text(three + "  correlation: [[1]]\n")
    ok = scenario_from_text(three + "  correlation: [[1, 0.5, 0], [0.5, 1, 0], [0, 0, 1]]\n")
    assert ok.uncertain.correlation[0] == (1, 0.5, 0)


# ------------------------------------------------------------------------------- sample set


def test_the_sample_set_holds_the_points_values_under_the_joint_density(tmp_path):
    sc = scenario_from_text(SMALL.replace("points: 16", "points: 256").replace("0.2}", "0.1}") + UNCERTAIN)
    ss = create_sample_set(sc)
    n, m = ss.parameter_value.shape
    assert (n, m) == (256, 3) and ss.theta.shape == (256, 8)
    assert np.all((ss.theta >= 0) & (ss.theta < 2 * math.pi))
    assert ss.probability.sum() == 1.0  # exactly: a power-of-two probe count
    # the values are the inverse CDFs of the standard normal coordinates (independent: z = Φ⁻¹(u))
    u = stats.norm.cdf(ss.parameter_z)
    assert np.allclose(ss.parameter_value[:, 0], 30e3 + 12e3 * u[:, 0], rtol=1e-12)
    # the weighted points reproduce the marginals: P(X <= median) = 1/2 within the probabilities'
    # own error (a union of half the cells: relative standard error sqrt((1 - Q)/(M Q)) ~ 0.3 %) plus
    # the Sobol points' discrepancy (~1/N); 0.03 is several times both
    for j, dist in enumerate(sc.uncertain.distributions()):
        med = float(dist.frozen().median())
        assert abs(ss.probability[ss.parameter_value[:, j] <= med].sum() - 0.5) < 0.03
    # the mean of the lognormal stiffness: 1.176e6 within 3 standard errors of a weighted mean
    mean_kz = float(ss.probability @ ss.parameter_value[:, 1])
    assert abs(mean_kz - 1.176e6) < 3 * 1.176e5 / math.sqrt(n)
    path = write_samples(ss, tmp_path / "samples.h5")
    back = read_samples(path)
    assert back.parameter_names == ("vehicle.carbody.mass", "vehicle.primary.kz", "contact.flange_back_distance")
    assert back.parameter_units == ("kg", "N/m", "m")
    assert np.array_equal(back.parameter_value, ss.parameter_value) and np.array_equal(back.parameter_z, ss.parameter_z)
    assert np.array_equal(back.probability, ss.probability)
    k = 17
    point = back.point_scenario(k)
    assert point.uncertain is None
    assert point.vehicle.carbody.mass == ss.parameter_value[k, 0]
    assert point.vehicle.primary.kz == ss.parameter_value[k, 1]
    assert point.contact.flange_back_distance == ss.parameter_value[k, 2]
    assert point.vehicle.secondary == sc.vehicle.secondary  # everything else as the scenario says


def test_a_limit_that_depends_on_a_parameter_is_taken_at_its_strictest():
    # the code set's wheelset lateral force limit is 10 kN + P0/3 with P0 the static axle load:
    # with the car-body mass uncertain the study's limit is that of the lightest car body
    sc = scenario_from_text(SMALL + "evaluation: {limit_set: code}\n" + UNCERTAIN)
    ss = create_sample_set(sc)
    light = float(ss.parameter_value[:, 0].min())
    v = sc.vehicle
    p0 = (light / 4 + v.bogie.mass / 2 + v.wheelset.mass) * 9.81
    assert ss.limits()["wheelset_lateral_force"] == pytest.approx(10e3 + p0 / 3, rel=1e-12)
    assert ss.limits()["wheelset_lateral_force"] < sc.limits()["wheelset_lateral_force"]
    assert ss.limits()["derailment_left"] == sc.limits()["derailment_left"]


def test_monte_carlo_sets_draw_the_parameters_too():
    sc = scenario_from_text(SMALL.replace("method: sobol, ", "").replace("points: 16", "method: mc, points: 64") + UNCERTAIN)
    ss = create_sample_set(sc)
    assert ss.method == "mc" and np.all(ss.probability == 1 / 64)
    assert ss.parameter_value.shape == (64, 3)
    assert np.all((ss.parameter_value[:, 2] >= 1.350) & (ss.parameter_value[:, 2] <= 1.356))


# ---------------------------------------------------------------------------- one model per point


@pytest.mark.timeout(600)
def test_each_point_runs_with_its_own_parameters():
    from vtsafety.contact.characterise import equivalent_conicity
    from vtsafety.runner import VehicleTrackRunner
    from vtsafety.study import contact_model

    sc = scenario_from_text(SMALL.replace("points: 16", "points: 4") + "output: {channels: all}\n" + UNCERTAIN)
    ss = create_sample_set(sc)
    vt = VehicleTrackRunner()
    spec = vt.channels(sc)
    assert "equivalent_conicity" in [s[0] for s in spec.scalars]
    names = list(spec.names)
    v = sc.vehicle
    loads = []
    for k in (int(np.argmin(ss.parameter_value[:, 0])), int(np.argmax(ss.parameter_value[:, 0]))):
        status, _reason, hist, _emax, _emin, scalars = vt.run(ss, k, sc.operation.speeds[0], names)
        assert status == 1
        # the static wheel load of the point's own car body, (m_c/8 + m_t/4 + m_w/2) g: the mean
        # wheel load over the window keeps to it within 1 % (the irregularity's dynamic part averages
        # out over 20 m to well below that; the two points' loads differ by about 20 %)
        p0 = (ss.parameter_value[k, 0] / 8 + v.bogie.mass / 4 + v.wheelset.mass / 2) * 9.81
        p = np.mean([hist[names.index(f"P_w{j}{s}")].mean() for j in range(1, 5) for s in "LR"])
        assert p == pytest.approx(p0, rel=0.01)
        loads.append(p)
        # the conicity of the point's own pair, as an independent build of its contact model gives it
        point = ss.point_scenario(k)
        assert scalars["equivalent_conicity"] == pytest.approx(equivalent_conicity(contact_model(point), 0.003), rel=1e-12)
        assert vt.model(ss, k).contact is vt.contact(point)  # built once for the point's geometry, reused
    assert loads[1] > 1.1 * loads[0]


def test_points_that_share_the_contact_geometry_share_one_contact_model():
    from vtsafety.runner import VehicleTrackRunner

    only_vehicle = UNCERTAIN.split("    - {path: contact")[0]
    ss = create_sample_set(scenario_from_text(SMALL.replace("points: 16", "points: 4") + only_vehicle))
    vt = VehicleTrackRunner()
    vt._cache.clear()
    vt._contacts.clear()
    m0, m1 = vt.model(ss, 0), vt.model(ss, 1)
    assert m0 is not m1
    assert len(vt._contacts) == 1  # one contact model built for both


# ------------------------------------------------------------------- sensitivity: evolve, report


def _with_parameters(path: Path, names, units, values) -> None:
    """Add the parameter datasets vts simulate writes for a study with uncertain parameters."""
    from vtsafety.io.hdf5 import STRING_DTYPE, add_dataset, add_dimension

    with h5py.File(path, "a") as f:
        add_dimension(f, "parameter", np.array(names, dtype=STRING_DTYPE), units="", description="parameters")
        add_dataset(f, "parameter_units", np.array(units, dtype=STRING_DTYPE), units="", dims=("parameter",),
                    description="units")
        add_dataset(f, "parameter_value", values, units="see parameter_units", dims=("point", "parameter"),
                    description="values")


def test_sensitivity_of_a_known_dependence_with_failed_samples(tmp_path):
    from vtsafety.pdem.store import evolve_file
    from vtsafety.report.build import build_report

    n = 200
    x1 = (np.arange(n) + 0.5) / n  # W = x1 exactly: x1 decides everything
    x2 = np.random.default_rng(5).permutation(x1)  # a parameter W does not depend on
    h = np.repeat(x1[:, None, None], 3, axis=2)  # [point, channel, position]: constant along the run
    status = np.ones((1, n), dtype=np.int8)
    status[0, [3, 11]] = 2  # two samples of the lowest x1 bin fail
    path = write_histories(tmp_path / "h.h5", histories=h, probability=np.full(n, 1 / n), status=status,
                           channels=[Channel("derailment_left", "1", "Q/P", "upper", 0.8)],
                           positions=np.array([0.0, 1.0, 2.0]))  # fmt: skip
    _with_parameters(path, ["a.x1", "a.x2"], ["m", "kg"], np.column_stack([x1, x2]))
    evolve_file(path, tmp_path / "e.h5", method="mc")
    with h5py.File(tmp_path / "e.h5") as f:
        g = f["sensitivity"]
        rel = g["bin_reliability"][0, 0]  # [parameter, bin]
        s_w = g["first_order_extreme"][0, 0]
        w = g["point_extreme"][0, 0]
        within = g["point_within"][0, 0]
    # 5 equal-probability bins of 40 samples: in x1's lowest, 2 of 40 failed (exceedance: 38/40);
    # its highest holds x1 > 0.8, all beyond the limit 0.8; the others all within
    assert np.allclose(rel[0], [38 / 40, 1.0, 1.0, 1.0, 0.0], rtol=1e-12, atol=0)  # sums of 1/200: round-off
    # x2 is x1 shuffled: its bins hold a mix, each bin's reliability is its share of x1 <= 0.8 less failures
    assert np.all((rel[1] > 0.6) & (rel[1] < 1.0))
    # S of W = x1 with 14 bins of a uniform x1: 1 - 1/14^2 = 0.995; a shuffled parameter: only the
    # noise of the bin means, about (14 - 1)/198 = 0.07 for independent points
    assert s_w[0] > 0.98 and s_w[1] < 0.2
    assert np.isnan(w[3]) and within[3] == 0 and within[0] == 1 and within[-1] == 0
    out = build_report(tmp_path / "e.h5", tmp_path / "rep", plots=False)
    summary = json.loads((out / "summary.json").read_text())
    sens = summary["sensitivity"]
    assert [p["name"] for p in sens["parameters"]] == ["a.x1", "a.x2"]
    assert sens["parameters"][0]["sample_min"] == pytest.approx(x1.min())
    assert sens["equivalent_conicity_range"] is None
    (dec,) = sens["decisive"]
    assert dec["parameter"] == "a.x1" and dec["by"] == "exceedance"
    assert [b["reliability"] for b in dec["bins"]] == pytest.approx([0.95, 1, 1, 1, 0])
    assert [b["samples"] for b in dec["bins"]] == [40] * 5
    page = (out / "index.html").read_text()
    assert '<section id="sensitivity">' in page and "a.x1" in page
    assert (out / "tables" / "sensitivity.csv").is_file()


@pytest.mark.timeout(900)
def test_vts_run_on_an_uncertain_study(tmp_path):
    import jsonschema

    (tmp_path / "s.yaml").write_text(SMALL + UNCERTAIN)
    res = runner.invoke(app, ["run", str(tmp_path / "s.yaml"), "-o", str(tmp_path / "run"), "--jobs", "2", "-q"])
    assert res.exit_code == 0, res.output
    run = tmp_path / "run"
    with h5py.File(run / "samples.h5") as f, h5py.File(run / "histories.h5") as g:
        assert np.array_equal(f["parameter_value"][()], g["parameter_value"][()])
        assert np.all(g["status"][()] == 1)
        con = g["equivalent_conicity"][()]
    assert np.all(np.isfinite(con)) and con.min() < con.max()  # back-to-back distances differ: so do the pairs
    summary = json.loads((run / "report" / "summary.json").read_text())
    schema = json.loads((ROOT / "vtsafety" / "report" / "summary.schema.json").read_text())
    jsonschema.validate(summary, schema)
    sens = summary["sensitivity"]
    assert [p["name"] for p in sens["parameters"]] == ["vehicle.carbody.mass", "vehicle.primary.kz",
                                                      "contact.flange_back_distance", "equivalent_conicity"]
    assert sens["equivalent_conicity_range"] == pytest.approx([con.min(), con.max()])
    assert len(sens["decisive"]) == 7  # one per index at the one speed
    kinds = {fg["kind"] for fg in summary["files"]["plots"]}
    assert "sensitivity" in kinds


def test_a_point_whose_model_cannot_be_built_is_refused_before_any_output(tmp_path):
    # a fixed time step near the stability limit of the nominal track: the stiffest fasteners of the
    # sample set push the limit below it
    from vtsafety.runner import VehicleTrackRunner
    from vtsafety.study import build_model

    base = scenario_from_text(SMALL.replace("track: {model: rigid}", "track: {model: rails}"))
    dt = build_model(base).solver.dt  # the auto step: 0.6 x the nominal stability limit
    fixed = SMALL.replace("track: {model: rigid}", "track: {model: rails}").replace(
        "solver: {", f"solver: {{time_step: {dt / 0.6 * 0.69:.6e}, ")
    text = fixed + ("uncertain:\n  parameters:\n    - {path: track.fastener.vertical_stiffness, distribution: uniform, "
                    "low: 60 MN/m, high: 600 MN/m}\n")  # fmt: skip
    ss = create_sample_set(scenario_from_text(text))
    with pytest.raises(ConfigError, match=r"\[uncertain\] point \d+ \(track.fastener.vertical_stiffness = ") as exc:
        VehicleTrackRunner().check(ss)
    assert "dt" in str(exc.value)  # the time step, refused for the stiff point's track


def test_a_deterministic_run_says_the_parameters_stay_at_the_scenario_values(tmp_path):
    (tmp_path / "s.yaml").write_text(SMALL + UNCERTAIN)
    res = runner.invoke(app, ["simulate", "--deterministic", "--scenario", str(tmp_path / "s.yaml"),
                              "-o", str(tmp_path / "one.h5")])
    assert res.exit_code == 0, res.output
    assert "holds the 3 uncertain parameter(s) at the scenario's own values" in res.output
    with h5py.File(tmp_path / "one.h5") as f:
        assert np.all(f["status"][()] == 1) and "parameter" not in f
