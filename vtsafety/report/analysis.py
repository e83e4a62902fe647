"""Verdicts, extreme values at a probability, and the PDEM-against-Monte-Carlo CDF difference.

Plain numpy on the arrays of an evolution file; no files, no plotting.

Verdict.  An index passes at a speed when its first-passage reliability -- the probability that
it stays within its limit over the whole evaluation window, from the equivalent extreme-value
distribution (paper section 2; Li & Chen 2009, section 7.3) -- is at least the required
reliability p_req::

    R_fp = P(W safe) >= p_req        (W the extreme value of the index over the window)

Equivalently the value of W at probability p_req lies within the limit.  A reliability that
equals p_req to within :data:`ROUND_OFF` (the round-off of summing point probabilities) counts
as equal, so a limit placed exactly at the p_req quantile of W passes.  The instantaneous
reliability along the mileage (the paper's Table 3), R(s) = P(X(s) safe), is reported beside it.

Exactly, R_fp <= min_s R(s): staying safe over the window implies staying safe at every section.
The two come from different densities, though (the extreme value's and the process's own at each
section), and with few points their numerical errors can reverse the order.  Then the verdict
takes the lower, min_s R(s), and says so (:func:`decisive_reliability`): an inconsistency of the
numbers never makes a verdict more favourable.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

#: A reliability this close to the required one counts as equal [1].  Reliabilities are sums of
#: up to ~1e5 point probabilities, whose round-off is below 1e5 * 2.2e-16 ~ 2e-11; 1e-9 leaves
#: margin while staying far below any probability difference a study can resolve (1/N_points).
ROUND_OFF = 1e-9

PASS = "pass"
FAIL = "fail"
NO_LIMIT = "no_limit"
UNAVAILABLE = "unavailable"
VERDICTS = (PASS, FAIL, NO_LIMIT, UNAVAILABLE)


class Verdict(NamedTuple):
    """Outcome for one index at one speed."""

    verdict: str  # one of VERDICTS
    reason: str  # one line, empty for pass/fail


def decisive_reliability(first_passage: float, reliability_min: float) -> tuple[float, str]:
    """The reliability a verdict is decided on, and a note when it is not R_fp (module docstring).

    Returns ``(first_passage, "")`` when R_fp <= min_s R(s) (to :data:`ROUND_OFF`) or either is
    NaN, else ``(reliability_min, note)``: the first-passage reliability exceeds the lowest
    instantaneous one, which is impossible exactly, so the lower value decides.
    """
    if math.isfinite(first_passage) and math.isfinite(reliability_min) and reliability_min < first_passage - ROUND_OFF:
        return reliability_min, (
            f"decided on the lowest instantaneous reliability {reliability_min:.6g}: the first-passage "
            f"reliability {first_passage:.6g} exceeds it, which the exact values never do (a numerical "
            "inconsistency between the two densities, largest with few points; more points reduce it)")
    return first_passage, ""


def verdict(first_passage: float, required: float, limit_kind: str, points_used: int = 1) -> Verdict:
    """Pass / fail of one index at one speed (module docstring).

    Parameters
    ----------
    first_passage : float
        First-passage reliability R_fp [1] (NaN when it could not be computed).
    required : float
        Required reliability p_req in (0, 1) [1].
    limit_kind : str
        ``upper``, ``lower``, ``absolute``, ``two_sided`` or ``none``.
    points_used : int
        Successful samples behind the number; 0 makes the verdict unavailable.
    """
    if limit_kind == "none":
        return Verdict(NO_LIMIT, "the index has no limit")
    if points_used <= 0:
        return Verdict(UNAVAILABLE, "no successful sample at this speed")
    if not math.isfinite(first_passage):
        return Verdict(UNAVAILABLE, "the file holds no first-passage reliability for it")
    if first_passage >= required - ROUND_OFF:
        return Verdict(PASS, "")
    return Verdict(FAIL, "")


def extreme_at(
    probability: float,
    limit_kind: str,
    extreme_x: np.ndarray,
    extreme_cdf: np.ndarray,
    levels: np.ndarray,
    extreme_quantile: np.ndarray,
) -> float:
    """Value of the extreme W that is kept to with ``probability`` [unit of W].

    For ``lower`` limits P(W >= w) = probability, i.e. G(w) = 1 - probability; otherwise
    G(w) = probability (G the CDF of W).  The file's own quantile is used when the level is
    one of its ``levels``; otherwise G is inverted by linear interpolation of the stored CDF at
    the grid nodes (exact at the nodes for Monte Carlo, linear between cell edges for PDEM, so
    the interpolation error is below one grid spacing).

    Parameters
    ----------
    probability : float
        Probability in (0, 1) [1].
    limit_kind : str
        Limit kind of the index.
    extreme_x, extreme_cdf : float64[n_grid]
        Grid of W and G at its nodes.
    levels : float64[n_level]
        The file's probability levels; ``extreme_quantile`` float64[n_level] the W at G = level.
    """
    g = 1.0 - probability if limit_kind == "lower" else probability
    hit = np.flatnonzero(np.abs(np.asarray(levels, dtype=float) - g) <= 1e-12)
    if hit.size:
        return float(extreme_quantile[hit[0]])
    x = np.asarray(extreme_x, dtype=float)
    c = np.asarray(extreme_cdf, dtype=float)
    ok = np.isfinite(x) & np.isfinite(c)
    if ok.sum() < 2:
        return math.nan
    x, c = x[ok], np.maximum.accumulate(c[ok])
    if g < c[0] or g > c[-1]:
        return math.nan
    # first node where G reaches g, interpolated from the previous node
    j = int(np.searchsorted(c, g, side="left"))
    if j == 0:
        return float(x[0])
    c0, c1 = c[j - 1], c[j]
    return float(x[j] if c1 == c0 else x[j - 1] + (g - c0) / (c1 - c0) * (x[j] - x[j - 1]))


class CdfDifference(NamedTuple):
    """Largest |F_a(x) - F_b(x)| at a section and where it occurs."""

    max_difference: float  # [1]
    at_x: float  # [unit of the index]


def cdf_difference(
    x_a: np.ndarray, cdf_a: np.ndarray, method_a: str, x_b: np.ndarray, cdf_b: np.ndarray, method_b: str
) -> CdfDifference:
    """Max |F_a - F_b| of two CDFs given at grid nodes (sup-norm distance, as the KS statistic).

    A Monte Carlo CDF is the weighted empirical CDF evaluated exactly at its grid nodes and is a
    step function in between, so its nodes are where the comparison is made; the other CDF
    (PDEM, piecewise linear between cell edges) is interpolated there.  Two CDFs of the same
    kind are compared on the union of their nodes.  Outside its grid a CDF keeps its end values
    (0 below; the mass above, which is 1 up to the grid losses the file reports).
    """
    xa, fa = np.asarray(x_a, float), np.asarray(cdf_a, float)
    xb, fb = np.asarray(x_b, float), np.asarray(cdf_b, float)
    if not (np.all(np.isfinite(fa)) and np.all(np.isfinite(fb))):
        return CdfDifference(math.nan, math.nan)
    if method_a == "mc" and method_b != "mc":
        where = xa
    elif method_b == "mc" and method_a != "mc":
        where = xb
    else:
        where = np.union1d(xa, xb)
    va = np.interp(where, xa, fa, left=fa[0], right=fa[-1])
    vb = np.interp(where, xb, fb, left=fb[0], right=fb[-1])
    d = np.abs(va - vb)
    j = int(np.argmax(d))
    return CdfDifference(float(d[j]), float(where[j]))


__all__ = [
    "CdfDifference",
    "FAIL",
    "NO_LIMIT",
    "PASS",
    "ROUND_OFF",
    "UNAVAILABLE",
    "VERDICTS",
    "Verdict",
    "cdf_difference",
    "extreme_at",
    "verdict",
]
