"""Uncertain system parameters: distributions, their points, probabilities under the joint density,
and first-order sensitivity from the same samples.

The irregularity's eight variables are uniform on [0, 2π) (vtsafety.sampling).  An uncertain
parameter (a damper rate, a stiffness, the back-to-back distance) is one more random variable
X_j with a distribution F_j.  A point of the study is then a point of [0, 1)^(8 + m) (a scrambled
Sobol point): its first eight coordinates give the angles θ = 2π u, the others the parameters
through the standard normal space,

    z = L Φ⁻¹(u_8+1 .. u_8+m),    x_j = F_j⁻¹(Φ(z_j)),

with L the Cholesky factor of the correlation matrix of z (the Nataf model: the correlation is
given between the standard normal variables; identity for independent parameters).

Probabilities under the joint density
-------------------------------------
The representative points partition the probability space by their Voronoi cells in the space
(θ / σ_θ, z), each coordinate scaled to unit standard deviation (σ_θ = 2π/√12 on the torus for
the angles, which keep their wrap-around distance; z unbounded).  P_k = ∫_{V_k} p dx is estimated
by drawing M probe points from the joint density itself (θ uniform, z ~ N(0, L Lᵀ)) and counting
the nearest representative point of each: the count of cell k is binomial(M, P_k), the relative
standard error of an average cell √((N − 1)/M) as for the irregularity alone, and with M a power
of two Σ P_k = 1 exactly.  Cells in the tails of a parameter are large in z and carry the
probability the density gives them, not their volume in u.

Sensitivity
-----------
:func:`first_order_index` estimates S_j = Var(E[Y | X_j]) / Var(Y) from the weighted samples of
the study itself (no extra runs): the points are sorted into equal-probability bins of X_j and the
probability-weighted variance of the bins' conditional means is taken -- the given-data estimator
of E. Plischke, E. Borgonovo, C. L. Smith, Global sensitivity measures from given data, European
Journal of Operational Research 226 (2013).  Its errors: sampling noise of the bin means adds up
to about (n_bins − 1)/N × (1 − S_j) for independent random points and much less for a Sobol set
(its points are stratified within every bin), and the variation of E[Y | X_j] inside a bin is
lost (the wide tail bins of an unbounded parameter: about 1 % of S_j with √N bins).  No noise
correction is applied: the one for random points over-corrects a Sobol set by that whole amount.
:func:`conditional_reliability` gives P(W within the limit | X_j in bin b), the answer an
engineer reads: which parameter range drives the verdict.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy import stats

from vtsafety.errors import ConfigError
from vtsafety.sampling import PROBE_BATCH, PROBE_STREAM, TWO_PI, _nearest_count_kernel, probe_count

#: standard deviation of an angle uniform on [0, 2π) [rad]: the scale of the angles in the cells' space
SIGMA_THETA = TWO_PI / math.sqrt(12.0)
#: the distribution families, by the scenario's names
DISTRIBUTIONS = ("normal", "lognormal", "uniform", "truncated_normal")


class Distribution(NamedTuple):
    """One parameter's distribution, in the parameter's SI unit.

    ``kind`` one of :data:`DISTRIBUTIONS`; ``mean`` and ``std`` for normal, lognormal (of the
    variable itself, not of its logarithm) and truncated normal (of the parent normal); ``low``
    and ``high`` the bounds of uniform and truncated normal (NaN otherwise).
    """

    kind: str
    mean: float = math.nan
    std: float = math.nan
    low: float = math.nan
    high: float = math.nan

    def frozen(self):
        """The scipy.stats frozen distribution."""
        if self.kind == "normal":
            return stats.norm(loc=self.mean, scale=self.std)
        if self.kind == "lognormal":
            # mean m and standard deviation s of X: ln X ~ N(mu, sigma^2) with
            # sigma^2 = ln(1 + (s/m)^2), mu = ln m - sigma^2 / 2
            s2 = math.log1p((self.std / self.mean) ** 2)
            return stats.lognorm(s=math.sqrt(s2), scale=math.exp(math.log(self.mean) - 0.5 * s2))
        if self.kind == "uniform":
            return stats.uniform(loc=self.low, scale=self.high - self.low)
        if self.kind == "truncated_normal":
            a = (self.low - self.mean) / self.std
            b = (self.high - self.mean) / self.std
            return stats.truncnorm(a, b, loc=self.mean, scale=self.std)
        raise ConfigError(f"unknown distribution {self.kind!r}; valid: {', '.join(DISTRIBUTIONS)}")

    def check(self, where: str = "") -> None:
        """Raise a located :class:`ConfigError` for parameters the family does not allow."""
        at = f"[{where}] " if where else ""
        if self.kind not in DISTRIBUTIONS:
            raise ConfigError(f"{at}unknown distribution {self.kind!r}; valid: {', '.join(DISTRIBUTIONS)}")
        if self.kind in ("normal", "lognormal", "truncated_normal"):
            if not (math.isfinite(self.mean) and math.isfinite(self.std) and self.std > 0):
                raise ConfigError(f"{at}{self.kind} needs a finite mean and a standard deviation > 0")
        if self.kind == "lognormal" and not self.mean > 0:
            raise ConfigError(f"{at}lognormal needs a mean > 0, got {self.mean:g}")
        if self.kind in ("uniform", "truncated_normal"):
            if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
                raise ConfigError(f"{at}{self.kind} needs finite bounds low < high")


def correlation_factor(corr, m: int) -> np.ndarray:
    """Cholesky factor L of the correlation matrix of the standard normal variables (identity
    when ``corr`` is None); a located error for a matrix that is not one."""
    if corr is None:
        return np.eye(m)
    c = np.asarray(corr, dtype=float)
    if c.shape != (m, m):
        raise ConfigError(f"[uncertain -> correlation] must be {m} x {m}, got {c.shape}")
    if not (np.allclose(c, c.T, rtol=0, atol=1e-12) and np.allclose(np.diag(c), 1.0, rtol=0, atol=1e-12)):
        raise ConfigError("[uncertain -> correlation] must be symmetric with ones on the diagonal")
    if np.any(np.abs(c) > 1.0):
        raise ConfigError("[uncertain -> correlation] entries must lie in [-1, 1]")
    try:
        return np.linalg.cholesky(c)
    except np.linalg.LinAlgError:
        raise ConfigError("[uncertain -> correlation] is not positive definite") from None


def standard_coordinates(u, factor) -> np.ndarray:
    """The standard normal coordinates z = L Φ⁻¹(u) of unit-cube coordinates ``u`` [n, m]."""
    u = np.asarray(u, dtype=float)
    return stats.norm.ppf(u) @ np.asarray(factor).T


def parameter_values(z, distributions) -> np.ndarray:
    """Physical values x_j = F_j⁻¹(Φ(z_j)) of standard normal coordinates ``z`` [n, m]."""
    z = np.asarray(z, dtype=float)
    out = np.empty_like(z)
    for j, dist in enumerate(distributions):
        d = dist.frozen()
        # the survival branch keeps the upper tail's resolution (Φ(z) rounds to 1 beyond z ~ 8)
        upper = z[:, j] > 0
        out[:, j] = np.where(upper, d.isf(stats.norm.sf(z[:, j])), d.ppf(stats.norm.cdf(z[:, j])))
    return out


def parameter_quantiles(dist: Distribution, z: float) -> tuple[float, float]:
    """Values of the distribution at the standard normal quantiles −z and +z (the bounds
    themselves for a bounded family): the range a sample set can reach."""
    if dist.kind in ("uniform", "truncated_normal"):
        return float(dist.low), float(dist.high)
    d = dist.frozen()
    return float(d.ppf(stats.norm.cdf(-z))), float(d.isf(stats.norm.sf(z)))


def cell_space(theta, z) -> tuple[np.ndarray, np.ndarray]:
    """Coordinates of points in the cells' space, (θ / σ_θ, z), and the period of each coordinate
    (2π / σ_θ for the angles, 0 = not periodic for z); ``theta`` [n, d_theta], ``z`` [n, m]."""
    pts = np.hstack([theta / SIGMA_THETA, z])
    periods = np.concatenate([np.full(theta.shape[1], TWO_PI / SIGMA_THETA), np.zeros(z.shape[1])])
    return pts, periods


def joint_probabilities(theta, z, factor, *, seed: int, n_probe: int | None = None,
                        rel_error: float = 0.1) -> tuple[np.ndarray, float]:
    """Voronoi-cell probabilities of points (θ, z) under the joint density (θ uniform on the torus,
    z ~ N(0, L Lᵀ)), by nearest-point counting of probes drawn from that density.

    Parameters
    ----------
    theta : float64[n, d_theta] or None
        Angles in [0, 2π) [rad] (None: parameters only).
    z : float64[n, m]
        Standard normal coordinates (:func:`standard_coordinates`).
    factor : float64[m, m]
        Cholesky factor L of their correlation (:func:`correlation_factor`).
    seed : int
        Seed of the probes (``SeedSequence(seed, spawn_key=(PROBE_STREAM,))``).
    n_probe, rel_error
        Probe count M, default from ``rel_error`` as for :func:`vtsafety.sampling.voronoi_probabilities`
        (a power of two: Σ P = 1 exactly).

    Returns
    -------
    P : float64[n]
        Cell probabilities, Σ P = 1.
    rel_std_error : float
        Relative standard error of an average cell's P, √((N − 1)/M).
    """
    z = np.asarray(z, dtype=float)
    n, m = z.shape
    theta = np.zeros((n, 0)) if theta is None else np.asarray(theta, dtype=float)
    if theta.ndim != 2 or theta.shape[0] != n:
        raise ValueError(f"theta must have shape ({n}, d_theta), got {theta.shape}")
    d_theta = theta.shape[1]
    if np.any(theta < 0.0) or np.any(theta >= TWO_PI) or not np.all(np.isfinite(theta)):
        raise ConfigError("angles must lie in [0, 2π)")
    if not np.all(np.isfinite(z)):
        raise ConfigError("standard normal coordinates must be finite")
    factor = np.asarray(factor, dtype=float)
    pts, periods = cell_space(theta, z)
    mp = probe_count(n, rel_error) if n_probe is None else int(n_probe)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(PROBE_STREAM,)))
    counts = np.zeros(n, dtype=np.int64)
    points_t = np.ascontiguousarray(pts.T)
    done = 0
    while done < mp:
        b = min(PROBE_BATCH, mp - done)
        probes = np.empty((b, d_theta + m))
        probes[:, :d_theta] = rng.random((b, d_theta)) * (TWO_PI / SIGMA_THETA)
        probes[:, d_theta:] = rng.standard_normal((b, m)) @ factor.T
        _nearest_count_kernel(points_t, probes, periods, counts)
        done += b
    return counts / float(mp), math.sqrt(max(n - 1, 0) / mp)


def _bins(x, p, n_bins: int) -> np.ndarray:
    """Bin index of each sample: equal-probability bins of ``x`` under the weights ``p`` (a sample
    goes to the bin holding the midpoint of its probability in the sorted order)."""
    order = np.argsort(x, kind="stable")
    cum = np.cumsum(p[order]) / np.sum(p)
    # the bin of a sample: by the probability mass below its midpoint
    mid = cum - 0.5 * p[order] / np.sum(p)
    b = np.minimum((mid * n_bins).astype(int), n_bins - 1)
    out = np.empty(x.size, dtype=int)
    out[order] = b
    return out


def index_bins(n: int) -> int:
    """Bins of :func:`first_order_index` for ``n`` samples: ⌊√n⌋, at least 2."""
    return max(2, int(math.isqrt(n)))


def first_order_index(x, y, p=None, *, n_bins: int | None = None) -> float:
    """First-order (main-effect) sensitivity index S = Var(E[Y|X]) / Var(Y) from weighted samples.

    Parameters
    ----------
    x, y : float64[n]
        The parameter's values and the output at each sample.
    p : float64[n], optional
        Sample probabilities (default equal).
    n_bins : int, optional
        Equal-probability bins of x (default ⌊√n⌋, at least 2).

    Returns
    -------
    float
        The estimate, in [0, 1] (see the module notes for its errors).
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    p = np.full(x.size, 1.0 / x.size) if p is None else np.asarray(p, dtype=float)
    if not (x.shape == y.shape == p.shape) or x.ndim != 1 or x.size < 4:
        raise ValueError("x, y and p must be 1-D arrays of one length (at least 4)")
    p = p / p.sum()
    nb = index_bins(x.size) if n_bins is None else int(n_bins)
    b = _bins(x, p, nb)
    mean = float(np.sum(p * y))
    var = float(np.sum(p * (y - mean) ** 2))
    if var <= 0.0:
        return 0.0
    between = 0.0
    for k in range(nb):
        sel = b == k
        w = float(p[sel].sum())
        if w > 0.0:
            m_k = float(np.sum(p[sel] * y[sel]) / w)
            between += w * (m_k - mean) ** 2
    return between / var


def noise_level(n: int, n_bins: int | None = None) -> tuple[float, float]:
    """What :func:`first_order_index` gives for a parameter of no influence, from ``n`` independent
    random points: its expected value (n_bins − 1)/(n − 1) and that plus two standard deviations,
    (n_bins − 1 + 2 √(2 (n_bins − 1)))/(n − 1) (the between-bin sum of squares of an output
    independent of the parameter is χ² with n_bins − 1 degrees of freedom, in units of Var(Y)/(n − 1)).
    An estimate above the second value separates the parameter from none; a Sobol set's estimates
    are less noisy, so the levels are conservative for it."""
    nb = index_bins(n) if n_bins is None else int(n_bins)
    dof = nb - 1
    return dof / (n - 1), (dof + 2.0 * math.sqrt(2.0 * dof)) / (n - 1)


class ConditionalReliability(NamedTuple):
    edges: np.ndarray  # float64[n_bins + 1] bin edges of the parameter (its sample range)
    probability: np.ndarray  # float64[n_bins] probability of each bin
    reliability: np.ndarray  # float64[n_bins] P(W within the limit | bin)
    count: np.ndarray  # int[n_bins] samples in each bin


def conditional_reliability(x, within, p, *, n_bins: int = 5) -> ConditionalReliability:
    """P(W within the limit | X in bin b) over equal-probability bins of a parameter.

    ``within`` bool[n]: the sample's extreme lies within the limit (a failed sample: False, it
    counts as exceedance).
    """
    x = np.asarray(x, dtype=float)
    within = np.asarray(within, dtype=bool)
    p = np.asarray(p, dtype=float)
    b = _bins(x, p / p.sum(), n_bins)
    prob = np.zeros(n_bins)
    rel = np.full(n_bins, np.nan)
    count = np.zeros(n_bins, dtype=int)
    edges = np.empty(n_bins + 1)
    for k in range(n_bins):
        sel = b == k
        count[k] = int(sel.sum())
        prob[k] = float(p[sel].sum())
        if count[k]:
            rel[k] = float(p[sel & within].sum() / prob[k])
            edges[k] = float(x[sel].min())
            edges[k + 1] = float(x[sel].max())
    return ConditionalReliability(edges, prob, rel, count)


class Sensitivity(NamedTuple):
    """Sensitivity of one index's extreme value W to each parameter (arrays over parameters)."""

    first_order_extreme: np.ndarray  # float64[m] S_j of W over the finished samples
    first_order_exceedance: np.ndarray  # float64[m] S_j of the exceedance indicator (failed = 1); NaN: no variance
    edges: np.ndarray  # float64[m, n_bins + 1] each bin's lowest value, then the highest of the last
    probability: np.ndarray  # float64[m, n_bins]
    reliability: np.ndarray  # float64[m, n_bins] P(W within the limit | bin), failed samples exceed
    count: np.ndarray  # int64[m, n_bins]


def default_bins(n: int) -> int:
    """Bins of the conditional reliability: 5, fewer below 50 samples (about 10 per bin)."""
    return int(min(5, max(2, n // 10)))


def sensitivity(x, extreme, within, p, *, n_bins: int | None = None) -> Sensitivity:
    """First-order indices and conditional reliabilities of one index from the study's samples.

    Parameters
    ----------
    x : float64[n, m]
        Parameter values of every sample.
    extreme : float64[n]
        The sample's extreme value W; NaN where the sample did not finish.
    within : bool[n]
        W within the limit (False for a sample that did not finish: it counts as exceedance).
    p : float64[n]
        Sample probabilities.
    """
    x = np.asarray(x, dtype=float)
    n, m = x.shape
    extreme = np.asarray(extreme, dtype=float)
    within = np.asarray(within, dtype=bool)
    p = np.asarray(p, dtype=float)
    nb = default_bins(n) if n_bins is None else int(n_bins)
    fin = np.isfinite(extreme)
    s_w = np.full(m, np.nan)
    s_e = np.full(m, np.nan)
    exceed = (~within).astype(float)
    q = float(np.sum(p * exceed) / np.sum(p))
    edges = np.full((m, nb + 1), np.nan)
    prob = np.zeros((m, nb))
    rel = np.full((m, nb), np.nan)
    count = np.zeros((m, nb), dtype=np.int64)
    for j in range(m):
        if fin.sum() >= 4 and np.sum(p[fin]) > 0:
            s_w[j] = first_order_index(x[fin, j], extreme[fin], p[fin])
        if 0.0 < q < 1.0:
            s_e[j] = first_order_index(x[:, j], exceed, p)
        cr = conditional_reliability(x[:, j], within, p, n_bins=nb)
        edges[j], prob[j], rel[j], count[j] = cr
    return Sensitivity(s_w, s_e, edges, prob, rel, count)


__all__ = ["DISTRIBUTIONS", "SIGMA_THETA", "ConditionalReliability", "Distribution", "cell_space",
           "conditional_reliability", "correlation_factor", "first_order_index", "joint_probabilities",
           "default_bins", "noise_level", "parameter_quantiles", "parameter_values", "sensitivity", "standard_coordinates",
           "Sensitivity"]
