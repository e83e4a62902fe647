"""Hertz normal contact against an independent elliptic-integral solution and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

from vtsafety.contact.hertz import (
    FIT_COEFFS,
    FIT_MAX_REL_ERROR,
    N_HERTZ_OUT,
    AXIS_X_MAX,
    axis_ratio,
    axis_ratio_fast,
    fit_correction_factors,
    hertz_exact,
    hertz_fit,
    hertz_solve,
    hertz_spline_solve,
    hertz_tables,
)

E_STAR = 2.059e11 / (2 * (1 - 0.3**2))


def _independent(curv_a, curv_b, delta):
    """Johnson eqs. 4.39-4.41 solved with scipy's K, E and a bracketing root finder."""
    ratio = curv_b / curv_a

    def f(k):
        m = 1 - k * k
        K, E = ellipk(m), ellipe(m)
        return (E / k**2 - K) / (K - E) - ratio

    k = 1.0 if ratio == 1.0 else brentq(f, 1e-6, 1 - 1e-12, xtol=1e-15, rtol=1e-15)
    m = 1 - k * k
    K, E = ellipk(m), ellipe(m)
    a = math.sqrt(delta * (K - E) / (curv_a * K * m))
    b = k * a
    p0 = delta * E_STAR / (b * K)
    return 2.0 / 3.0 * math.pi * a * b * p0, a, b


RATIOS = [1.0 + 1e-6, 1.01, 1.5, 3.0, 10.0, 50.0, 300.0, 3000.0]


@pytest.mark.parametrize("ratio", RATIOS)
def test_exact_against_independent_solution(ratio):
    out = np.empty(N_HERTZ_OUT)
    curv_a = 1.0 / (2 * 0.43)
    delta = 1.0e-4
    hertz_exact(curv_a, ratio * curv_a, delta, E_STAR, out)
    force, a, b = _independent(curv_a, ratio * curv_a, delta)
    # both are exact solutions of the same equations in double precision: 1e-9 relative
    assert out[0] == pytest.approx(force, rel=1e-9)
    assert out[1] == pytest.approx(a, rel=1e-9)
    assert out[2] == pytest.approx(b, rel=1e-9)


def test_sphere_closed_form():
    # equal curvatures: a = b = sqrt(R delta), P = 4/3 E* sqrt(R) delta^1.5, R = 1/(2A)
    out = np.empty(N_HERTZ_OUT)
    radius, delta = 0.2, 5e-5
    hertz_exact(0.5 / radius, 0.5 / radius, delta, E_STAR, out)
    assert out[1] == pytest.approx(math.sqrt(radius * delta), rel=1e-12)
    assert out[2] == pytest.approx(math.sqrt(radius * delta), rel=1e-12)
    assert out[0] == pytest.approx(4 / 3 * E_STAR * math.sqrt(radius) * delta**1.5, rel=1e-12)


def test_force_law_is_three_halves_and_zero_on_separation():
    out = np.empty(N_HERTZ_OUT)
    forces = []
    for d in (1e-5, 2e-5, 4e-5):
        hertz_exact(1.0, 5.0, d, E_STAR, out)
        forces.append(out[0])
    slope = np.polyfit(np.log([1e-5, 2e-5, 4e-5]), np.log(forces), 1)[0]
    assert slope == pytest.approx(1.5, abs=1e-10)
    hertz_exact(1.0, 5.0, -1e-6, E_STAR, out)
    assert out[0] == 0.0 and out[1] == 0.0


@pytest.mark.parametrize("ratio", np.geomspace(1.0, 1e4, 37))
def test_fit_against_exact(ratio):
    out_e = np.empty(N_HERTZ_OUT)
    out_f = np.empty(N_HERTZ_OUT)
    hertz_exact(1.2, 1.2 * ratio, 1e-4, E_STAR, out_e)
    hertz_fit(1.2, 1.2 * ratio, 1e-4, E_STAR, FIT_COEFFS, out_f)
    # F1, F2, k fitted to 1e-4 relative: P ~ F2^-1.5 -> 1.5e-4; a, b ~ F1 k^-+0.5 -> 1.5e-4
    tol = 1.6 * FIT_MAX_REL_ERROR
    assert out_f[0] == pytest.approx(out_e[0], rel=tol)
    assert out_f[1] == pytest.approx(out_e[1], rel=tol)
    assert out_f[2] == pytest.approx(out_e[2], rel=tol)


def test_fit_is_reproducible():
    coeffs = fit_correction_factors(n=200)
    x = np.linspace(0, math.log(1e4), 50)
    for j in range(3):
        a = np.polyval(coeffs[j, :6], x) / np.polyval(np.r_[1, coeffs[j, 6:]], x)
        b = np.polyval(FIT_COEFFS[j, :6], x) / np.polyval(np.r_[1, FIT_COEFFS[j, 6:]], x)
        assert np.max(np.abs(a / b - 1)) < 2 * FIT_MAX_REL_ERROR


def test_axis_ratio_limits():
    assert axis_ratio(1.0) == 1.0
    # Greenwood's approximation k ~ (A/B)^(2/3) holds to a few per cent for moderate ratios
    assert axis_ratio(10.0) == pytest.approx(10.0 ** (-2 / 3), rel=0.05)


def test_spline_axis_ratio_is_the_secant_solution_to_its_tolerance():
    """The kernel's Hertz law reads the axis ratio from a spline; it must give the secant's k
    (and so the same P, a, b) to the secant's own accuracy: its residual is below 1e-13 in
    ln(B/A), and ln k changes with ln(B/A) at a rate of order one (about 2/3, Greenwood's
    k ~ (A/B)^(2/3)), so ~1e-13 of k (measured: 2.6e-13 at 2 10^4 ratios); 1e-12 leaves room for
    the rounding of the spline and the elliptic integrals (P, a, b depend on k through factors of
    order one)."""
    sp = hertz_tables()
    rng = np.random.default_rng(7)
    ratios = np.concatenate([np.exp(rng.uniform(0.0, AXIS_X_MAX, 3000)),
                             1.0 + np.geomspace(1e-13, 1e-2, 40),  # near the circle
                             np.exp(np.linspace(0.0, AXIS_X_MAX, 1025)),  # at the spline's nodes
                             [1.0, math.exp(AXIS_X_MAX) * (1 - 1e-12)]])
    worst = 0.0
    for ratio in ratios:
        k_exact = axis_ratio(ratio)
        worst = max(worst, abs(axis_ratio_fast(ratio, sp) / k_exact - 1.0))
        fast = hertz_spline_solve(0.6, 0.6 * ratio, 8e-5, E_STAR, sp)
        ref = hertz_solve(0.6, 0.6 * ratio, 8e-5, E_STAR)
        for got, want in zip(fast, ref):
            assert got == pytest.approx(want, rel=1e-12, abs=0.0), ratio
    assert worst < 1e-12
    # beyond the spline the secant itself answers, bit for bit
    for ratio in (1.0e4 * 1.0001, 3.0e4, 1.0e6):
        assert hertz_spline_solve(0.6, 0.6 * ratio, 8e-5, E_STAR, sp) == hertz_solve(0.6, 0.6 * ratio, 8e-5, E_STAR)
    # no load, no ellipse; the circle is the closed form
    assert hertz_spline_solve(0.6, 1.2, -1e-6, E_STAR, sp) == (0.0, 0.0, 0.0)
    radius, delta = 0.2, 5e-5
    force, a, b = hertz_spline_solve(0.5 / radius, 0.5 / radius, delta, E_STAR, sp)
    assert a == b == pytest.approx(math.sqrt(radius * delta), rel=1e-12)
    assert force == pytest.approx(4 / 3 * E_STAR * math.sqrt(radius) * delta**1.5, rel=1e-12)


def test_spline_against_the_independent_solution():
    """The same check as for hertz_exact, against scipy's elliptic integrals and brentq."""
    sp = hertz_tables()
    curv_a = 1.0 / (2 * 0.43)
    for ratio in RATIOS:
        got = hertz_spline_solve(curv_a, ratio * curv_a, 1.0e-4, E_STAR, sp)
        want = _independent(curv_a, ratio * curv_a, 1.0e-4)
        assert got == pytest.approx(want, rel=1e-9)
