"""Verdict logic of vts report: a limit exactly at a quantile, just beyond it, lower limits,
the extreme value at a probability, and the cases without a verdict."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from _histories_factory import Channel, write_histories

from vtsafety.pdem import Limit, evolve_file
from vtsafety.report import build_report
from vtsafety.report.analysis import ROUND_OFF, extreme_at, verdict

N = 1000  # Monte Carlo points, equal weights 1/N: P(W <= w_(k)) = k/N exactly (up to round-off)
REQUIRED = 0.997


def test_verdict_function_edges():
    assert verdict(REQUIRED, REQUIRED, "upper").verdict == "pass"
    assert verdict(REQUIRED - 0.5 * ROUND_OFF, REQUIRED, "upper").verdict == "pass"  # round-off only
    assert verdict(REQUIRED - 1e-6, REQUIRED, "upper").verdict == "fail"  # far below 1/N of any study
    assert verdict(1.0, REQUIRED, "two_sided").verdict == "pass"
    assert verdict(math.nan, REQUIRED, "none").verdict == "no_limit"
    v = verdict(1.0, REQUIRED, "upper", points_used=0)
    assert v.verdict == "unavailable" and "no successful sample" in v.reason
    assert verdict(math.nan, REQUIRED, "upper").verdict == "unavailable"


@pytest.fixture(scope="module")
def mc_histories(tmp_path_factory):
    """N samples whose histories are constant in position: W_k = X_k = (k + 1) / N, k = 0..N-1,
    shuffled so that nothing depends on the order of the points."""
    tmp = tmp_path_factory.mktemp("verdict")
    values = (np.arange(N) + 1.0) / N
    values = np.random.default_rng(3).permutation(values)
    s = np.array([0.0, 1.0, 2.0])
    h = np.repeat(values[:, None, None], s.size, axis=2)
    ch = (Channel("q", "1", "test index", "upper", 2.0),)
    return write_histories(tmp / "h.h5", histories=h, probability=np.full(N, 1.0 / N), channels=ch,
                           positions=s, speeds=[350 / 3.6], sampling_method="mc"), tmp  # fmt: skip


def _result(mc_histories, name: str, limit: Limit, required: float = REQUIRED) -> dict:
    hist, tmp = mc_histories
    ev = tmp / f"{name}.e.h5"
    evolve_file(hist, ev, limits={"q": limit}, grid=128)
    out = build_report(ev, tmp / f"{name}.report", plots=False, required_reliability=required)
    return json.loads((out / "summary.json").read_text())["results"][0]


def test_upper_limit_exactly_at_the_quantile_passes(mc_histories):
    # w_(997) = 0.997: P(W <= 0.997) = 997/1000 = required exactly -> within the limit
    r = _result(mc_histories, "at", Limit("upper", math.nan, 0.997))
    assert r["first_passage_reliability"] == pytest.approx(0.997, abs=1e-12)
    assert r["verdict"] == "pass"
    # the value kept to with probability 0.997 is the limit itself (smallest w with G(w) >= 0.997)
    assert r["extreme_at_required"] == pytest.approx(0.997, abs=1e-12)


def test_upper_limit_one_sample_below_the_quantile_fails(mc_histories):
    # w_(996) = 0.996: P(W <= 0.996) = 0.996 < 0.997
    r = _result(mc_histories, "below", Limit("upper", math.nan, 0.996))
    assert r["first_passage_reliability"] == pytest.approx(0.996, abs=1e-12)
    assert r["verdict"] == "fail"
    assert r["extreme_at_required"] > r["extreme_limit"]


def test_lower_limit_exactly_at_the_quantile_passes_and_above_fails(mc_histories):
    # P(W >= 0.004) = 997/1000 (the values 0.004 .. 1.000): exactly the required probability
    r = _result(mc_histories, "low_at", Limit("lower", 0.004, math.nan))
    assert r["first_passage_reliability"] == pytest.approx(0.997, abs=1e-12)
    assert r["verdict"] == "pass"
    r = _result(mc_histories, "low_above", Limit("lower", 0.005, math.nan))
    assert r["first_passage_reliability"] == pytest.approx(0.996, abs=1e-12)
    assert r["verdict"] == "fail"


def test_no_limit_gives_no_verdict(mc_histories):
    r = _result(mc_histories, "none", Limit("none"))
    assert r["verdict"] == "no_limit" and r["first_passage_reliability"] is None


def test_extreme_at_a_probability_not_among_the_levels(mc_histories):
    """p = 0.99 is not a stored level: G is inverted on the stored extreme-value CDF.  The true
    empirical quantile is 0.990; linear interpolation between grid nodes is off by at most one
    grid spacing dx (plus one sample, 1/N)."""
    hist, tmp = mc_histories
    r = _result(mc_histories, "p99", Limit("upper", math.nan, 0.995), required=0.99)
    import h5py

    with h5py.File(tmp / "p99.e.h5") as f:
        x = f["indices/q/extreme_x"][0]
        assert not np.any(np.isclose(f["level"][()], 0.99))
    dx = x[1] - x[0]
    assert abs(r["extreme_at_required"] - 0.990) <= dx + 1.0 / N
    # P(W <= 0.995) = 0.995 >= 0.99
    assert r["verdict"] == "pass"


def test_extreme_at_inverts_a_closed_form_cdf():
    """Uniform W on [0, 2]: G(w) = w / 2, sampled at nodes, inverted by linear interpolation
    (exact for a linear G); a stored level is taken verbatim; lower limits use 1 - p."""
    x = np.linspace(-0.5, 2.5, 61)
    g = np.clip(x / 2.0, 0.0, 1.0)
    levels, q = np.array([0.5, 0.997]), np.array([1.0, 1.994])
    assert extreme_at(0.9, "upper", x, g, levels, q) == pytest.approx(1.8, abs=1e-12)
    assert extreme_at(0.997, "upper", x, g, levels, q) == 1.994
    assert extreme_at(0.9, "lower", x, g, levels, q) == pytest.approx(0.2, abs=1e-12)
    assert math.isnan(extreme_at(0.9, "upper", x, np.full_like(x, np.nan), levels, q))


def test_failed_samples_make_the_verdict_fail_with_their_reasons(tmp_path):
    """Every finished sample is far inside the limit, but 0.5 % of the probability failed: the
    first-passage reliability is 0.995 < 0.997 exactly (closed form), the verdict fails and the
    report lists the failures with their reasons.  Renormalising them away would give 1.0."""
    n = 200
    h = np.full((n, 3), 0.1)[:, None, :]
    p = np.full(n, 1.0 / n)
    status = np.ones((1, n), dtype=np.int8)
    status[0, [5]] = 2
    reasons = np.full((1, n), "", dtype=object)
    reasons[0, 5] = "contact outside the profile range (flange climb / derailment) at running distance 41.20 m (wheelset 1)"
    ch = (Channel("q", "1", "test index", "upper", 0.8),)
    src = write_histories(tmp_path / "h.h5", histories=h[None], probability=p, channels=ch,
                          positions=np.array([0.0, 1.0, 2.0]), speeds=[350 / 3.6], sampling_method="mc",
                          status=status, status_reason=reasons)  # fmt: skip
    evolve_file(src, tmp_path / "e.h5", grid=64)
    out = build_report(tmp_path / "e.h5", tmp_path / "report", plots=False, required_reliability=REQUIRED)
    summary = json.loads((out / "summary.json").read_text())
    r = summary["results"][0]
    assert r["first_passage_reliability"] == pytest.approx(1.0 - 1.0 / n, abs=1e-12)
    assert r["verdict"] == "fail" and "did not finish" in r["reason"]
    assert r["extreme_at_required"] is None  # the 0.997 quantile lies in the failed mass (+inf)
    assert summary["overall"]["verdict"] == "fail"
    sp = summary["speeds"][0]
    assert sp["failed_samples"] == 1 and sp["probability_lost"] == pytest.approx(1.0 / n)
    assert sp["failure_reasons"] == [{"reason": "contact outside the profile range (flange climb / derailment)",
                                      "count": 1}]
    assert sp["failures_counted_as_exceedance"] is True
    page = (out / "index.html").read_text()
    assert "1 did not finish" in page and "counted as exceedance" in page


@pytest.mark.timeout(600)
@pytest.mark.parametrize("scale", [12.0, 15.0])
def test_a_scenario_that_derails_is_reported_as_failing_with_its_reasons(tmp_path, scale):
    """An irregularity scaled far beyond any real track makes the wheelsets leave the track
    (lateral excursion beyond the limit) in some (12x) or all (15x) samples: the report says
    FAIL, with the failed count, probability and reason, and never renormalises them away."""
    from vtsafety.run import run_study

    (tmp_path / "s.yaml").write_text(
        f"irregularity: {{wavelength_min: 2 m, wavelength_max: 30 m, frequencies: 256, scale: {scale}}}\n"
        "sampling: {points: 4, seed: 3, probability_accuracy: 0.3}\n"
        "operation: {speeds: [350 km/h]}\nsolver: {lead_in: 20 m, evaluation_length: 20 m, output_spacing: 0.5 m}\n"
        "track: {model: rigid}\n"
    )
    run_study(tmp_path / "s.yaml", tmp_path / "run", allow_failed=True)
    summary = json.loads((tmp_path / "run" / "report" / "summary.json").read_text())
    sp = summary["speeds"][0]
    assert sp["failed_samples"] >= 1 and sp["probability_lost"] > 0.003
    assert any("lateral excursion" in r["reason"] for r in sp["failure_reasons"])
    assert summary["overall"]["verdict"] == "fail"
    for r in summary["results"]:
        assert r["verdict"] == "fail", r
        if r["first_passage_reliability"] is not None:
            assert r["first_passage_reliability"] <= 1.0 - sp["probability_lost"] + 1e-12


def test_a_first_passage_reliability_above_the_lowest_instantaneous_one_never_decides(tmp_path):
    """R_fp <= min_s R(s) exactly; with 16 PDEM points of white-noise histories the two densities'
    numerical errors reverse the order for some indices (measured: 5 of 14 index-speed pairs, by
    up to 0.037).  The verdict must then be decided on the lower, instantaneous value."""
    from _histories_factory import PAPER_CHANNELS

    from vtsafety.report.analysis import decisive_reliability

    rng = np.random.default_rng(0)
    pos = np.linspace(0.0, 20.0, 41)
    scale = np.array([0.1, 0.1, 0.05, 0.05, 4e3, 0.2, 0.3])
    h = rng.normal(size=(2, 16, 7, pos.size)) * scale[None, None, :, None]
    hist = write_histories(tmp_path / "h.h5", histories=h, probability=np.full(16, 1 / 16), channels=PAPER_CHANNELS,
                           positions=pos, speeds=[300 / 3.6, 350 / 3.6], sampling_method="sobol")
    ev = tmp_path / "e.h5"
    evolve_file(hist, ev, force=True)
    import h5py

    with h5py.File(ev, "r") as f:
        fp, rmin = f["first_passage_reliability"][()], f["reliability_min"][()]
        names = [n.decode() if isinstance(n, bytes) else str(n) for n in f["index"][()]]
    reversed_ = np.argwhere(fp > rmin + ROUND_OFF)
    assert reversed_.shape[0] >= 1, "the case no longer shows the inconsistency it tests"
    s, i = (int(v) for v in reversed_[0])
    # a required reliability between the two: R_fp alone would pass, the instantaneous one fails
    required = 0.5 * (fp[s, i] + rmin[s, i])
    summary = json.loads((build_report(ev, tmp_path / "r", required_reliability=required, plots=False)
                          / "summary.json").read_text())
    res = {(r["index"], r["speed_kmh"]): r for r in summary["results"]}
    r = res[(names[i], [300.0, 350.0][s])]
    assert r["first_passage_reliability"] >= required
    assert r["verdict"] == "fail" and r["verdict_reliability"] == pytest.approx(rmin[s, i], abs=0)
    assert "lowest instantaneous reliability" in r["reason"]
    assert summary["overall"]["verdict"] == "fail"
    for (name, kmh), r in res.items():  # elsewhere the verdict is R_fp's and carries no note
        k, j = [300.0, 350.0].index(kmh), names.index(name)
        if fp[k, j] <= rmin[k, j] + ROUND_OFF:
            assert r["verdict_reliability"] == r["first_passage_reliability"] and not r["reason"]
    page = (tmp_path / "r" / "index.html").read_text()
    assert f">FAIL {rmin[s, i]:.6f} *<" in page  # the verdict matrix shows the deciding number, marked
    assert decisive_reliability(0.99, 0.98)[0] == 0.98 and decisive_reliability(0.98, 0.99) == (0.98, "")
    value, note = decisive_reliability(math.nan, 0.5)
    assert math.isnan(value) and note == ""  # no first-passage number: the verdict says unavailable
