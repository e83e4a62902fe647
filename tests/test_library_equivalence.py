"""What vtsafety computes itself where a library offers the same: equal to the library where the
library applies, and right where it does not (docs/dependencies.md says why each is kept)."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from scipy import stats

from vtsafety.pdem.statistics import dkw_halfwidth, empirical_cdf, empirical_quantiles, wilson_interval


@pytest.mark.parametrize("k,n", [(0, 10), (3, 10), (997, 1000), (1000, 1000), (4990, 5000), (1, 7)])
@pytest.mark.parametrize("confidence", [0.9, 0.95, 0.99])
def test_wilson_interval_equals_scipys_for_integer_counts(k, n, confidence):
    # scipy's binomtest needs integer counts; ours takes the weighted proportion and the
    # effective sample size of a weighted set as well (Kish's n_eff is not an integer)
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=confidence, method="wilson")
    lo, hi = wilson_interval(k / n, n, confidence)
    # both evaluate the same closed form; 1e-12 is a few ulps of the square root and division
    assert float(lo) == pytest.approx(ci.low, abs=1e-12) and float(hi) == pytest.approx(ci.high, abs=1e-12)


def test_dkw_halfwidth_is_massarts_bound():
    # P(sup|F_n - F| > eps) <= 2 exp(-2 n eps^2): at eps the bound equals 1 - confidence exactly
    for n, conf in ((5000, 0.95), (100, 0.99), (37.5, 0.9)):
        eps = dkw_halfwidth(n, conf)
        assert 2.0 * math.exp(-2.0 * n * eps * eps) == pytest.approx(1.0 - conf, rel=1e-12)
    assert dkw_halfwidth(5000, 0.95) == pytest.approx(0.0192, abs=1e-4)  # the paper's Fig. 12 Monte Carlo


def test_weighted_quantiles_equal_numpys_inverted_cdf_away_from_ties():
    rng = np.random.default_rng(5)
    levels = np.array([0.5, 0.683, 0.954, 0.997])
    for _ in range(50):
        n = int(rng.integers(5, 2000))
        v = rng.normal(size=(n, 2))
        w = rng.random(n)  # continuous weights: no cumulative sum lands on a level
        ref = np.quantile(v, levels, axis=0, weights=w / w.sum(), method="inverted_cdf")
        assert np.array_equal(empirical_quantiles(v, w, levels), ref)


def test_weighted_quantiles_follow_the_definition_at_exact_ties():
    # the smallest x with F(x) >= q, F summed exactly: where k / n equals q the cumulative sum of
    # the rounded weights 1/n can fall an ulp short of q; numpy's inverted_cdf then takes the next
    # sample (n = 2254, q = 0.5: index 1127 instead of 1126), ours does not
    for n, q in ((2254, 0.5), (1000, 0.997), (1000, 0.683), (3, 2 / 3), (6, 0.5), (5000, 0.954)):
        v = np.arange(n, dtype=float)
        # exact rational F against the level as written (0.683 means 683/1000, not the binary
        # double just above it)
        k = next(i for i in range(1, n + 1) if Fraction(i, n) >= Fraction(repr(q)))
        assert empirical_quantiles(v, np.full(n, 1.0 / n), [q])[0, 0] == v[k - 1], (n, q)
        w = np.full(n, 2.0)  # any equal weights: the same answer
        assert empirical_quantiles(v, w, [q])[0, 0] == v[k - 1], (n, q)
    # and the CDF at the samples is k / n
    assert np.allclose(empirical_cdf(np.arange(10.0), np.full(10, 0.1), np.array([0.0, 4.0, 9.0])), [0.1, 0.5, 1.0])


def test_the_report_page_escapes_every_text_it_takes_from_the_files(tmp_path):
    from _histories_factory import Channel, write_histories

    from vtsafety.pdem import evolve_file
    from vtsafety.report import build_report

    evil = "<script>alert(1)</script> & <b>bold</b>"
    rng = np.random.default_rng(1)
    h = 0.1 * rng.normal(size=(1, 40, 1, 21))
    hist = write_histories(tmp_path / "h.h5", histories=h, probability=np.full(40, 1 / 40),
                           channels=[Channel("derailment_left", "1", evil, "upper", 0.8)],
                           positions=np.linspace(0.0, 20.0, 21), sampling_method="mc",
                           scenario_yaml=f"name: '{evil}'\ndescription: '{evil}'\n")
    evolve_file(hist, tmp_path / "e.h5")
    page = (build_report(tmp_path / "e.h5", tmp_path / "rep", plots=False) / "index.html").read_text()
    assert "<script>" not in page and "<b>bold" not in page
    assert "&lt;script&gt;alert(1)&lt;/script&gt; &amp; &lt;b&gt;bold&lt;/b&gt;" in page
