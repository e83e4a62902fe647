"""Uncertain parameters: distributions, cell probabilities under a non-uniform joint density, and
the first-order sensitivity estimator, against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats
from scipy.stats import qmc

from vtsafety.errors import ConfigError
from vtsafety.sampling import TWO_PI
from vtsafety.uncertain import (Distribution, conditional_reliability, correlation_factor, first_order_index,
                                joint_probabilities, parameter_values, standard_coordinates)


@pytest.mark.parametrize("dist, mean, std", [
    (Distribution("normal", mean=2.0e5, std=1.0e4), 2.0e5, 1.0e4),
    (Distribution("lognormal", mean=33.2e3, std=2.0e3), 33.2e3, 2.0e3),
    (Distribution("uniform", low=1.353, high=1.359), 1.356, 0.006 / math.sqrt(12)),
])
def test_distributions_have_the_moments_they_are_given(dist, mean, std):
    d = dist.frozen()
    assert d.mean() == pytest.approx(mean, rel=1e-12)
    assert d.std() == pytest.approx(std, rel=1e-12)


def test_truncated_normal_stays_within_its_bounds_and_maps_the_tails():
    dist = Distribution("truncated_normal", mean=1.0, std=0.5, low=0.5, high=2.0)
    z = np.array([[-8.0], [-3.0], [0.0], [3.0], [8.0]])
    x = parameter_values(z, [dist])[:, 0]
    assert np.all((x >= 0.5) & (x <= 2.0)) and np.all(np.diff(x) > 0)
    # x = F^-1(Phi(z)): F(x) is Phi(z) to round-off, the upper tail through the survival function
    assert dist.frozen().cdf(x) == pytest.approx(stats.norm.cdf(z[:, 0]), abs=1e-14)
    assert dist.frozen().sf(x[-1]) == pytest.approx(stats.norm.sf(8.0), rel=1e-6)


@pytest.mark.parametrize("dist, message", [
    (Distribution("normal", mean=1.0, std=0.0), "standard deviation"),
    (Distribution("lognormal", mean=-1.0, std=0.1), "mean > 0"),
    (Distribution("uniform", low=2.0, high=1.0), "low < high"),
    (Distribution("weibull", mean=1.0, std=1.0), "unknown distribution"),
])
def test_bad_distributions_are_refused_with_their_location(dist, message):
    with pytest.raises(ConfigError, match=message) as exc:
        dist.check("uncertain -> vehicle.primary.kz")
    assert "[uncertain -> vehicle.primary.kz]" in str(exc.value)


def test_a_correlation_that_is_not_one_is_refused():
    with pytest.raises(ConfigError, match="positive definite"):
        correlation_factor([[1.0, 0.9, 0.9], [0.9, 1.0, -0.9], [0.9, -0.9, 1.0]], 3)
    with pytest.raises(ConfigError, match="symmetric"):
        correlation_factor([[1.0, 0.5], [0.4, 1.0]], 2)


def _z_scores(p, exact, m):
    """Estimation errors in units of the binomial standard error of a count over m probes."""
    return (p - exact) / np.sqrt(exact * (1.0 - exact) / m)


def test_one_dimensional_normal_cells_converge_to_the_exact_cell_integrals():
    """16 points of a standard normal parameter: the Voronoi cells are the intervals between the
    midpoints of neighbouring points, with exact probability Phi(m_k+1) - Phi(m_k).  The counting
    error is binomial: within 4.5 standard errors for every cell (a 1e-5 two-sided level per cell),
    and its size falls as M^-1/2 (a 64 times larger M: 8 times smaller, within a factor 2.5)."""
    u = np.sort(qmc.Sobol(1, scramble=True, rng=np.random.default_rng(3)).random_base2(4), axis=0)
    z = standard_coordinates(u, np.eye(1))
    mids = np.concatenate([[-np.inf], 0.5 * (z[1:, 0] + z[:-1, 0]), [np.inf]])
    exact = np.diff(stats.norm.cdf(mids))
    rms = []
    for m in (1 << 14, 1 << 20):
        p, rel = joint_probabilities(None, z, np.eye(1), seed=11, n_probe=m)
        assert np.sum(p) == 1.0  # a power-of-two probe count: exact
        zs = _z_scores(p, exact, m)
        assert np.max(np.abs(zs)) < 4.5
        rms.append(np.sqrt(np.mean((p - exact) ** 2)))
        assert rel == pytest.approx(math.sqrt(15 / m))
    assert 8 / 2.5 < rms[0] / rms[1] < 8 * 2.5
    # the cells are not those of the unit cube (the plain Voronoi volumes in u): cells in z between
    # points crowded by the Sobol set hold visibly different probability (measured: up to 0.009,
    # 15 % of an average cell)
    mids_u = np.concatenate([[0.0], 0.5 * (u[1:, 0] + u[:-1, 0]), [1.0]])
    assert np.max(np.abs(exact - np.diff(mids_u))) > 0.005


def test_two_dimensional_cells_of_an_angle_and_a_parameter_are_products_of_exact_integrals():
    """A tensor grid of 4 angles (torus) and 5 normal-parameter values: the Voronoi cells are boxes
    (the distance is a sum over coordinates), so P = (1/4) (Phi(z_hi) - Phi(z_lo))."""
    th = (np.arange(4) + 0.3) * TWO_PI / 4
    zv = np.array([-1.7, -0.6, 0.1, 0.9, 2.2])
    theta, z = (a.reshape(-1, 1) for a in np.meshgrid(th, zv, indexing="ij"))
    mids = np.concatenate([[-np.inf], 0.5 * (zv[1:] + zv[:-1]), [np.inf]])
    exact = (np.ones((4, 1)) / 4 * np.diff(stats.norm.cdf(mids))[None, :]).ravel()
    m = 1 << 20
    p, _ = joint_probabilities(theta, z, np.eye(1), seed=5, n_probe=m)
    assert np.sum(p) == 1.0
    assert np.max(np.abs(_z_scores(p, exact, m))) < 4.5


def test_correlated_parameters_get_the_bivariate_normal_probability_of_their_cells():
    """Two parameters with correlation 0.6 on a 3 x 3 grid of z: the cells are boxes in z and their
    probability is the bivariate normal integral over the box (scipy's multivariate normal CDF,
    accurate to 1e-5, far below the counting error of ~4e-4)."""
    rho = 0.6
    factor = correlation_factor([[1.0, rho], [rho, 1.0]], 2)
    zv = np.array([-1.0, 0.2, 1.3])
    z = np.array([(a, b) for a in zv for b in zv])
    edges = np.concatenate([[-9.0], 0.5 * (zv[1:] + zv[:-1]), [9.0]])  # +-9: the normal's edge to 1e-19
    mvn = stats.multivariate_normal(mean=[0.0, 0.0], cov=[[1.0, rho], [rho, 1.0]])
    exact = []
    for i in range(3):
        for j in range(3):
            lo, hi = (edges[i], edges[j]), (edges[i + 1], edges[j + 1])
            exact.append(mvn.cdf(hi) - mvn.cdf((lo[0], hi[1])) - mvn.cdf((hi[0], lo[1])) + mvn.cdf(lo))
    exact = np.array(exact)
    m = 1 << 20
    p, _ = joint_probabilities(None, z, factor, seed=9, n_probe=m)
    assert np.sum(p) == 1.0
    assert np.max(np.abs(_z_scores(p, exact, m))) < 4.5
    # the correlation moves probability onto the diagonal cells
    indep = np.outer(np.diff(stats.norm.cdf(edges)), np.diff(stats.norm.cdf(edges))).ravel()
    assert exact[0] > indep[0] + 0.03 and exact[8] > indep[8] + 0.03


def _ishigami(x, a=7.0, b=0.1):
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def test_the_first_order_indices_of_the_ishigami_function_are_recovered():
    """Ishigami & Homma (1990), a = 7, b = 0.1, inputs uniform on [-pi, pi]: S1 = 0.3139,
    S2 = 0.4424, S3 = 0 (V = a^2/8 + b pi^4/5 + b^2 pi^8/18 + 1/2, V1 = b pi^4/5 + b^2 pi^8/50 + 1/2,
    V2 = a^2/8).  From 4096 Sobol points with 64 bins: the loss of a smooth E[Y|X] inside the bins
    of a bounded input is below 1e-3 of S, the noise of the bin means at most 63/4096 = 0.015 (random
    points; less for Sobol); 0.03 bounds both."""
    x = (qmc.Sobol(3, scramble=True, rng=np.random.default_rng(1)).random_base2(12) * 2 - 1) * np.pi
    y = _ishigami(x)
    v = 49 / 8 + 0.1 * np.pi**4 / 5 + 0.01 * np.pi**8 / 18 + 0.5
    s_exact = [(0.1 * np.pi**4 / 5 + 0.01 * np.pi**8 / 50 + 0.5) / v, (49 / 8) / v, 0.0]
    for j in range(3):  # measured 0.3140, 0.4405, 4e-7
        assert first_order_index(x[:, j], y) == pytest.approx(s_exact[j], abs=0.03)


def test_the_sensitivity_estimator_uses_the_cell_probabilities():
    """Y = 3 X1 + X2 with X1, X2 independent standard normal: S1 = 9/10, S2 = 1/10.  The points are
    a Sobol set spread 1.5 times wider than the density, so that only their cell probabilities
    make the weighted moments the density's: the estimate recovers the indices (measured 0.892
    and 0.100 from 1024 points, 32 bins: the wide tail bins lose about 1 % of S1)."""
    u = qmc.Sobol(2, scramble=True, rng=np.random.default_rng(2)).random_base2(10)
    z = standard_coordinates(u, np.eye(2)) * 1.5  # points spread wider than the density
    p, _ = joint_probabilities(None, z, np.eye(2), seed=4, n_probe=1 << 18)
    y = 3 * z[:, 0] + z[:, 1]
    assert first_order_index(z[:, 0], y, p) == pytest.approx(0.9, abs=0.03)
    assert first_order_index(z[:, 1], y, p) == pytest.approx(0.1, abs=0.03)
    # the weighted variance of Y is the density's (10), the unweighted one the wider points' (22.5)
    mean = np.sum(p * y)
    assert np.sum(p * (y - mean) ** 2) == pytest.approx(10.0, rel=0.1)
    assert np.var(y) == pytest.approx(22.5, rel=0.1)


def test_conditional_reliability_splits_the_probability_over_parameter_bins():
    rng = np.random.default_rng(0)
    x = rng.random(1000)
    p = np.full(1000, 1e-3)
    within = x < 0.7  # exceedance only in the upper 30 % of the parameter's range
    c = conditional_reliability(x, within, p, n_bins=5)
    assert np.sum(c.probability) == pytest.approx(1.0) and c.count.sum() == 1000
    assert np.all(c.reliability[:3] == 1.0) and np.all(c.reliability[4:] == 0.0)
    # the total reliability is the probability-weighted mean of the conditional ones
    assert np.sum(c.probability * c.reliability) == pytest.approx(np.sum(p[within]))


# --- PDEM with a random parameter: an SDOF oscillator, random stiffness and random excitation ---
ZETA, OMEGA_F, SIGMA_LN_K = 0.05, 2 * np.pi, 0.3  # damping ratio, forcing frequency [rad/s], sd of ln k
T_WINDOW = np.linspace(10.0, 20.0, 1001)  # evaluation window [s]: the transient has decayed to ~4 %
HARMONICS = ((1.0, 1.0), (0.5, 2.3))  # (amplitude, frequency / OMEGA_F); the second has the random phase


def _sdof(theta, z):
    """x'' + 2 zeta w x' + w^2 x = w_f^2 [cos(w_f t) + 0.5 cos(2.3 w_f t + theta)], x(0) = x'(0) = 0,
    w = w_f exp(SIGMA_LN_K z / 2) (a lognormal stiffness): the closed form, per harmonic its
    steady state plus the damped free vibration that cancels its initial values."""
    w = OMEGA_F * np.exp(0.5 * SIGMA_LN_K * z)[:, None]
    wd = w * np.sqrt(1 - ZETA**2)
    t = T_WINDOW[None, :]
    x = np.zeros((z.size, T_WINDOW.size))
    for (a, ratio), phase in zip(HARMONICS, (np.zeros_like(theta), theta)):
        om = ratio * OMEGA_F
        amp = a / np.sqrt((w**2 - om**2) ** 2 + (2 * ZETA * w * om) ** 2)
        lag = np.arctan2(2 * ZETA * w * om, w**2 - om**2)
        th = phase[:, None]
        c1 = -amp * np.cos(th - lag)
        c2 = (amp * om * np.sin(th - lag) + ZETA * w * c1) / wd
        x += amp * np.cos(om * t + th - lag) + np.exp(-ZETA * w * t) * (c1 * np.cos(wd * t) + c2 * np.sin(wd * t))
    return x * OMEGA_F**2


def test_sdof_closed_form_solves_its_equation():
    theta, z = np.array([0.4, 2.0]), np.array([-1.0, 0.7])
    x = _sdof(theta, z)
    dt = T_WINDOW[1] - T_WINDOW[0]
    w = OMEGA_F * np.exp(0.5 * SIGMA_LN_K * z)[:, None]
    t = T_WINDOW[1:-1]
    force = OMEGA_F**2 * (np.cos(OMEGA_F * t) + 0.5 * np.cos(2.3 * OMEGA_F * t + theta[:, None]))
    acc = (x[:, 2:] - 2 * x[:, 1:-1] + x[:, :-2]) / dt**2
    vel = (x[:, 2:] - x[:, :-2]) / (2 * dt)
    resid = acc + 2 * ZETA * w * vel + w**2 * x[:, 1:-1] - force
    assert np.max(np.abs(resid)) < 1e-2 * np.max(np.abs(acc))  # O(dt^2) truncation of the differences


def test_pdem_with_a_random_stiffness_and_excitation_matches_monte_carlo():
    """512 Sobol points in (theta, z) with their cell probabilities under the joint density (the
    angle uniform on its circle, z standard normal): the PDEM extreme-value distribution of max |x|
    over the window at its 10 / 50 / 90 % Monte Carlo quantiles agrees with 10^5 Monte Carlo samples
    within 0.005, three times the Monte Carlo standard error at the median (0.0016; measured:
    at most 0.0016)."""
    from vtsafety.pdem import statistics
    from vtsafety.pdem.evolution import GdeeSettings, Limit, evolve_index

    rng = np.random.default_rng(7)
    w_mc = np.concatenate([np.abs(_sdof(rng.random(10_000) * TWO_PI, rng.standard_normal(10_000))).max(axis=1)
                           for _ in range(10)])
    limits = np.quantile(w_mc, [0.1, 0.5, 0.9])
    u = qmc.Sobol(2, scramble=True, rng=np.random.default_rng(3)).random_base2(9)
    theta, z = u[:, :1] * TWO_PI, standard_coordinates(u[:, 1:], np.eye(1))
    p, _ = joint_probabilities(theta, z, np.eye(1), seed=1, n_probe=1 << 20)
    h = _sdof(theta[:, 0], z[:, 0])
    w = np.abs(h).max(axis=1)
    ev = evolve_index(h[:, ::50], p, w, -w, limit=Limit("absolute", np.nan, limits[1]),
                      settings=GdeeSettings(n_grid=512))
    g_pdem = statistics.cdf_at(ev.extreme_pdf, ev.extreme_grid.x_first, ev.extreme_grid.dx, limits)
    g_mc = np.array([np.mean(w_mc <= b) for b in limits])
    assert np.max(np.abs(g_pdem - g_mc)) < 0.005, (g_pdem, g_mc)
    assert ev.first_passage == pytest.approx(g_pdem[1], abs=1e-12)


def test_the_noise_level_of_the_first_order_index_for_a_parameter_of_no_influence():
    # Ŝ of an output independent of the parameter, from independent random points: the between-bin
    # sum of squares is chi-square with n_bins - 1 degrees of freedom; mean (n_bins - 1)/(n - 1).
    # 400 replications: the sample mean's standard error is sqrt(2 dof)/(n - 1)/20, about 4 % of the
    # mean at n = 128 (dof 10); 15 % is 3.5 of them.  The threshold (mean + 2 sd) is exceeded by about
    # 5 % of a chi-square's draws with 10 dof (4.6 % exactly): 2-10 % of 400.
    from vtsafety.uncertain import first_order_index, noise_level

    rng = np.random.default_rng(11)
    for n in (128, 1024):
        s = np.array([first_order_index(rng.random(n), rng.standard_normal(n)) for _ in range(400)])
        floor, threshold = noise_level(n)
        assert s.mean() == pytest.approx(floor, rel=0.15)
        assert 0.01 <= np.mean(s > threshold) <= 0.10
