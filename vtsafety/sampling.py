"""Representative points Θ_k of the eight random variables and their assigned probabilities.

The random-function synthesis (:mod:`vtsafety.irregularity.synthesis`) has eight independent
variables uniform on [0, 2π).  PDEM needs a point set θ_1 … θ_N in [0, 2π)⁸ and the probability
P_k = ∫_{V_k} p_Θ(θ) dθ of each point's Voronoi cell V_k (DESIGN 2.7).

Periodic domain
---------------
Θ enters the irregularity only through cas(nΘ) with integer n ≥ 1, which is 2π-periodic: the
sample at Θ and at Θ + 2π e_i is the same.  The natural domain is therefore the torus
(ℝ/2πℤ)⁸, and Voronoi cells are taken with the periodic (wrap-around) distance by default
(``scipy.spatial.cKDTree(..., boxsize=2π)``).  Points near a face of the cube then share the
probability on the far side with their periodic neighbours instead of owning a large boundary
cell alone.  ``periodic=False`` gives the cells of the plain cube [0, period)^d.

Accuracy of P_k
---------------
P_k is estimated by throwing M uniform probe points and counting the nearest representative
point of each (exact nearest neighbours: ``scipy.spatial.cKDTree`` in low dimension; in 8-D a
KD-tree over ~1000 points visits most leaves anyway and a vectorised brute-force kernel is about
seven times faster — both give identical assignments, which a test checks).  The count of cell k is binomial(M, P_k), so the relative standard error of P_k
is √((1 − P_k) / (M P_k)); for a cell of average size (P = 1/N) it is √((N − 1)/M).  The probe
count is chosen for a requested relative standard error ``rel_error`` of an average cell
(default 10 %; what PDEM sums is unions of many cells, and a union of probability Q has
relative standard error √((1 − Q)/(M Q)), e.g. 0.3 % for Q = ½ at N = 1000):
M = (N − 1)/rel_error², rounded up to a power of two.  With M a power of two every
count/M is exact in binary floating point, so Σ P_k = 1 holds **exactly**, in any summation
order.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from scipy.spatial import cKDTree
from scipy.stats import qmc

from vtsafety._jit import njit
from vtsafety.errors import ConfigError

TWO_PI = 2.0 * math.pi
#: spawn_key stream for Monte Carlo points: SeedSequence(seed, spawn_key=(MC_POINTS_STREAM,)).
MC_POINTS_STREAM = 0x4D43  # "MC"
#: spawn_key stream for the Voronoi probe points.
PROBE_STREAM = 0x5052  # "PR"
#: Probe points per batch of nearest-neighbour queries (bounds memory to a few MB).
PROBE_BATCH = 1 << 16
#: Dimension above which the brute-force kernel replaces the KD-tree (method="auto").
KDTREE_MAX_DIM = 4


@njit
def _nearest_count_kernel(points_t, probes, periods, counts):
    """Add to ``counts`` the number of probes whose nearest point is each point.

    Parameters
    ----------
    points_t : float64[d, n]    points, transposed (one row per coordinate)
    probes : float64[m, d]      probe points
    periods : float64[d]        period of each coordinate (minimum-image distance on the torus
                                where > 0; plain distance where 0)
    counts : int64[n]           incremented in place

    Returns
    -------
    int
        0 (OK).
    """
    d, n = points_t.shape
    dist = np.empty(n)
    for j in range(probes.shape[0]):
        for i in range(n):
            dist[i] = 0.0
        for q in range(d):
            pq = probes[j, q]
            row = points_t[q]
            per = periods[q]
            if per > 0.0:
                for i in range(n):
                    t = abs(pq - row[i])
                    t = min(t, per - t)
                    dist[i] += t * t
            else:
                for i in range(n):
                    t = pq - row[i]
                    dist[i] += t * t
        counts[np.argmin(dist)] += 1
    return 0


def _check_n(n) -> int:
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ConfigError(f"number of points must be a positive integer, got {n!r}")
    return int(n)


def sobol_points(n: int, *, seed: int, dim: int = 8) -> np.ndarray:
    """Scrambled Sobol' points in [0, 2π)^dim.

    ``scipy.stats.qmc.Sobol(dim, scramble=True, rng=np.random.default_rng(seed))``, drawn with
    ``random_base2(m)`` when n = 2^m (keeps the balance properties of the sequence), otherwise
    with ``random(n)`` and a :class:`UserWarning`.

    Parameters
    ----------
    n : int
        Number of points (a power of two preferred).
    seed : int
        Seed of the scrambling.
    dim : int
        Dimension (8 for the four-component random function).

    Returns
    -------
    points : float64[n, dim]
        In [0, 2π) [rad].
    """
    n = _check_n(n)
    sampler = qmc.Sobol(d=dim, scramble=True, rng=np.random.default_rng(seed))
    if n & (n - 1) == 0:
        u = sampler.random_base2(int(n).bit_length() - 1)
    else:
        warnings.warn(
            f"{n} Sobol points: not a power of two, the balance properties of the Sobol' sequence "
            f"are lost (use {1 << (n - 1).bit_length() - 1} or {1 << (n - 1).bit_length()})",
            UserWarning,
            stacklevel=2,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # scipy's own version of the same warning
            u = sampler.random(n)
    return u * TWO_PI


def mc_points(n: int, *, seed: int, dim: int = 8) -> np.ndarray:
    """Plain Monte Carlo points, independent uniform on [0, 2π)^dim.

    Drawn from ``default_rng(SeedSequence(seed, spawn_key=(MC_POINTS_STREAM,)))``.

    Returns
    -------
    points : float64[n, dim]
        In [0, 2π) [rad].
    """
    n = _check_n(n)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(MC_POINTS_STREAM,)))
    return rng.random((n, dim)) * TWO_PI


def mc_probabilities(n: int) -> np.ndarray:
    """Equal probabilities P_k = 1/N of a plain Monte Carlo sample set.

    Returns
    -------
    float64[n]
        Σ = 1 exactly when N is a power of two, else to rounding (≤ N ulp).
    """
    n = _check_n(n)
    return np.full(n, 1.0 / n)


def probe_count(n_points: int, rel_error: float) -> int:
    """Probe points M for a relative standard error ``rel_error`` of an average cell.

    M = (N − 1)/rel_error², rounded up to a power of two (at least 2^10).
    """
    if not (0.0 < rel_error < 1.0):
        raise ConfigError(f"rel_error must be in (0, 1), got {rel_error!r}")
    m = max(1, n_points - 1) / rel_error**2
    return 1 << max(10, math.ceil(math.log2(m)))


def voronoi_probabilities(
    points,
    *,
    seed: int,
    n_probe: int | None = None,
    period: float = TWO_PI,
    periodic: bool = True,
    rel_error: float = 0.1,
    method: str = "auto",
) -> tuple[np.ndarray, float]:
    """Voronoi-cell probabilities of the uniform density by nearest-neighbour counting.

    P_k = (number of probe points whose nearest point is θ_k) / M, probes uniform on the
    domain [0, period)^d, nearest neighbours by ``scipy.spatial.cKDTree`` (periodic
    ``boxsize`` when ``periodic``), queried in batches of :data:`PROBE_BATCH`.

    Parameters
    ----------
    points : float64[n, d]
        Representative points, inside [0, period)^d [rad].
    seed : int
        Seed of the probe points (``SeedSequence(seed, spawn_key=(PROBE_STREAM,))``); the
        result is deterministic for a given seed.
    n_probe : int, optional
        Probe count M; default from ``rel_error`` (see :func:`probe_count`).  A power of two
        makes Σ P_k = 1 exact; other counts are normalised by M (Σ = 1 to rounding).
    period : float
        Edge of the domain cube [rad] (2π).
    periodic : bool
        Treat the domain as a torus (default; see module notes).
    rel_error : float
        Target relative standard error of an average cell's P_k when ``n_probe`` is not given.
    method : {"auto", "kdtree", "brute"}
        Nearest-neighbour search: ``cKDTree`` or the brute-force kernel; ``auto`` takes the
        KD-tree up to :data:`KDTREE_MAX_DIM` dimensions.  Same result either way.

    Returns
    -------
    P : float64[n]
        Cell probabilities, Σ P = 1.
    rel_std_error : float
        Relative standard error of the P of an average cell, √((N − 1)/M).
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[0] < 1:
        raise ValueError(f"points must have shape (n, d) with n >= 1, got {pts.shape}")
    if not np.all(np.isfinite(pts)) or np.any(pts < 0.0) or np.any(pts >= period):
        raise ConfigError(f"points must lie in [0, {period:g})^d")
    n, d = pts.shape
    m = probe_count(n, rel_error) if n_probe is None else _check_n(n_probe)
    if method == "auto":
        method = "kdtree" if d <= KDTREE_MAX_DIM else "brute"
    if method not in ("kdtree", "brute"):
        raise ConfigError(f"method must be auto, kdtree or brute; got {method!r}")
    tree = cKDTree(pts, boxsize=period if periodic else None) if method == "kdtree" else None
    points_t = np.ascontiguousarray(pts.T)
    periods = np.full(d, float(period) if periodic else 0.0)
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(PROBE_STREAM,)))
    counts = np.zeros(n, dtype=np.int64)
    done = 0
    while done < m:
        b = min(PROBE_BATCH, m - done)
        probes = rng.random((b, d)) * period
        # rng.random < 1, but the product can round up to `period`; cKDTree's periodic box
        # requires data in [0, boxsize).
        probes[probes >= period] = 0.0
        if tree is not None:
            _, idx = tree.query(probes, k=1)
            counts += np.bincount(idx, minlength=n)
        else:
            _nearest_count_kernel(points_t, probes, periods, counts)
        done += b
    P = counts / float(m)
    return P, math.sqrt(max(n - 1, 0) / m)


__all__ = [
    "sobol_points",
    "mc_points",
    "mc_probabilities",
    "probe_count",
    "voronoi_probabilities",
    "TWO_PI",
]
