"""Normal contact: Hertz ellipse and force from the approach and the relative curvatures.

Two models, selected by an int code:

* ``NORMAL_HERTZ`` (reference): the elliptic-integral solution.  With A <= B the half-sums of the
  principal relative curvatures and k = b/a <= 1 the axis ratio, e^2 = 1 - k^2 (Johnson 1985,
  eqs. 4.39-4.41)::

      B/A = ((a/b)^2 E(e) - K(e)) / (K(e) - E(e))
      delta = p0 b K(e) / E*,   A = p0 b (K - E) / (E* e^2 a^2),   P = 2/3 pi a b p0

  so that for a given approach delta: a^2 = delta (K - E) / (A K e^2), b = k a,
  P = 2/3 pi a delta E* / K.  K and E are evaluated by the arithmetic-geometric mean, with
  K - E obtained from the AGM series directly (no cancellation near the circle).
* ``NORMAL_FIT``: the paper's correction-factor form (eqs. 31-33): F = 4/3 E* Re^(1/2)
  (delta/F2)^(3/2), c = sqrt(ab) = (3 F Re / (4 E*))^(1/3) F1, with F1, F2 and the axis ratio
  as rational functions of x = ln(B/A) of the eq. 33 form.  The printed Table 1 of the paper is
  incomplete (q1-q4 are missing), so the coefficients here were fitted by least squares to the
  elliptic-integral solution above for B/A in [1, 1e4] (max relative error stated in
  ``FIT_MAX_REL_ERROR``, checked by the tests).

Here a is the semi-axis along the direction of the smaller curvature sum A.  The contact kernel
maps the result onto the rolling (x) and lateral (y) directions.

References
----------
K.L. Johnson, Contact Mechanics, Cambridge University Press 1985, section 4.2.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

from vtsafety._jit import njit

NORMAL_HERTZ = 0
NORMAL_FIT = 1
#: the registered normal-contact laws, by the scenario's name (contact.normal_model)
NORMAL_MODELS = {"hertz": NORMAL_HERTZ, "hertz_fit": NORMAL_FIT}

# out[] columns of hertz_* kernels
H_FORCE = 0  # normal force P [N]
H_A = 1  # semi-axis along the direction of A (the long one) [m]
H_B = 2  # semi-axis along the direction of B [m]
H_P0 = 3  # maximum pressure [Pa]
N_HERTZ_OUT = 4


@njit(refcount=False)
def agm_elliptic(e2):
    """Complete elliptic integrals for modulus squared ``e2`` in [0, 1).

    Returns
    -------
    K : float
        First kind K(e).
    KmE_over_e2 : float
        (K(e) - E(e)) / e^2, finite at e = 0 (pi/4).
    """
    a = 1.0
    b = math.sqrt(1.0 - e2)
    # (K - E) = K * sum_n 2^(n-1) c_n^2 with c_0 = e, c_(n+1) = c_n^2 / (4 a_(n+1)); every term is
    # carried divided by e^2, so that nothing cancels as e -> 0.
    s_over_e2 = 0.5  # n = 0 term
    c_over_e2 = 1.0 / (2.0 * (1.0 + b))  # c_1 = (1 - b_0)/2 = e^2 / (2 (1 + b_0))
    c = e2 * c_over_e2
    weight = 1.0
    an = 0.5 * (a + b)
    bn = math.sqrt(a * b)
    a, b = an, bn
    for _ in range(60):
        s_over_e2 += weight * c * c_over_e2
        if c <= 1e-17 * a:
            break
        an = 0.5 * (a + b)
        bn = math.sqrt(a * b)
        factor = c / (4.0 * an)
        c_over_e2 *= factor
        c *= factor
        a, b = an, bn
        weight *= 2.0
    K = math.pi / (2.0 * a)
    return K, K * s_over_e2


@njit(refcount=False)
def curvature_ratio_of_k(k):
    """B/A of the Hertz ellipse with axis ratio k = b/a in (0, 1] (Johnson eq. 4.39)."""
    e2 = 1.0 - k * k
    if e2 <= 0.0:
        return 1.0
    K, kme = agm_elliptic(e2)  # kme = (K - E)/e^2
    # (a/b)^2 E - K = (E - k^2 K)/k^2 = (e^2 K - (K - E))/k^2 = e^2 (K - kme)/k^2
    return (K - kme) / (k * k * kme)


@njit(refcount=False)
def axis_ratio(ratio):
    """Axis ratio k = b/a <= 1 of the Hertz ellipse for the curvature ratio ``ratio`` = B/A >= 1.

    Solves Johnson eq. 4.39 by secant iteration on ln k (residual ~1e-13).
    """
    if ratio <= 1.0 + 1e-14:
        return 1.0
    lr = math.log(ratio)
    # initial guess k ~ (A/B)^(2/3) (Greenwood); refine on f(t) = ln(B/A(k=e^t)) - ln(ratio)
    t0 = -lr * (2.0 / 3.0)
    t1 = t0 * 0.98
    f0 = math.log(curvature_ratio_of_k(math.exp(t0))) - lr
    f1 = math.log(curvature_ratio_of_k(math.exp(t1))) - lr
    for _ in range(50):
        if f1 == f0:
            break
        t2 = t1 - f1 * (t1 - t0) / (f1 - f0)
        if t2 > 0.0:
            t2 = 0.5 * t1
        t0, f0 = t1, f1
        t1 = t2
        f1 = math.log(curvature_ratio_of_k(math.exp(t1))) - lr
        if abs(f1) < 1e-13:
            break
    return math.exp(t1)


@njit(refcount=False)
def hertz_solve(curv_a, curv_b, approach, e_star):
    """Tuple form of :func:`hertz_exact`: returns (P, a, b) without touching memory."""
    if approach <= 0.0 or curv_a <= 0.0:
        return 0.0, 0.0, 0.0
    k = axis_ratio(curv_b / curv_a)
    e2 = 1.0 - k * k
    K, kme = agm_elliptic(e2)
    a = math.sqrt(approach * kme / (curv_a * K))  # a^2 = delta (K - E) / (A K e^2)
    force = 2.0 / 3.0 * math.pi * a * approach * e_star / K  # P = 2/3 pi a b p0, p0 = delta E*/(b K)
    return force, a, k * a


#: the axis ratio as a spline (:func:`axis_ratio_spline`): ln k over x = ln(B/A) in [0, AXIS_X_MAX]
AXIS_X_MAX = math.log(1.0e4)
#: uniform intervals of that spline: with 1024 its error is the secant's own (2.6e-13 of k
#: against :func:`axis_ratio` at 2 10^4 random ratios in [1, 1e4]; 2048 intervals: the same,
#: 512: 3.1e-12), and its 1024 x 4 coefficients (32 KiB) stay in cache beside the step's arrays
AXIS_INTERVALS = 1024
#: first row of the spline in :func:`hertz_tables` (rows 0-2: FIT_COEFFS)
AXIS_ROW0 = 3


def axis_ratio_spline(n: int = AXIS_INTERVALS, x_max: float = AXIS_X_MAX) -> np.ndarray:
    """Coefficients float64[n, 4] of the not-a-knot cubic spline of ln k(x), x = ln(B/A), through
    :func:`axis_ratio` at the n + 1 nodes x_i = i x_max / n; row i holds (c3, c2, c1, c0) of
    c3 h^3 + c2 h^2 + c1 h + c0 with h = x - x_i (scipy's ``CubicSpline.c``, transposed)."""
    x = np.linspace(0.0, x_max, n + 1)
    lnk = np.array([math.log(axis_ratio(math.exp(v))) for v in x])
    lnk[0] = 0.0  # the circle: axis_ratio returns 1 within 1e-14 of B/A = 1
    return np.ascontiguousarray(CubicSpline(x, lnk).c.T)


def hertz_tables() -> np.ndarray:
    """The normal laws' tables in one array float64[AXIS_ROW0 + AXIS_INTERVALS, 9]: rows 0-2
    ``FIT_COEFFS`` (:func:`hertz_fit_solve`), then the axis-ratio spline (:func:`axis_ratio_spline`)
    in columns 0-3 (:func:`hertz_spline_solve`).  One array, not two: every further array of the
    contact model is passed on each of the contact's calls that are not inlined (a paper
    sample's contact took 11.3 instead of 8.7 us per step with the spline as a field of its own)."""
    tables = np.zeros((AXIS_ROW0 + AXIS_INTERVALS, 9))
    tables[:AXIS_ROW0] = FIT_COEFFS
    tables[AXIS_ROW0:, :4] = axis_ratio_spline()
    return tables


@njit(refcount=False)
def axis_ratio_fast(ratio, tables):
    """:func:`axis_ratio` from the spline in ``tables`` (:func:`hertz_tables`), the secant
    iteration only beyond B/A = e^AXIS_X_MAX = 1e4: the same k to 3e-13 (the iteration's own
    tolerance; tests).  With the elliptic integrals of :func:`hertz_spline_solve` it takes 61 ns
    against 319 ns for :func:`hertz_solve`, whose secant runs some ten evaluations of the
    elliptic integrals, each with a logarithm and an exponential."""
    if ratio <= 1.0 + 1e-14:
        return 1.0
    x = math.log(ratio)
    n = tables.shape[0] - AXIS_ROW0
    dx = AXIS_X_MAX / n
    t = x / dx
    if not t < n:
        return axis_ratio(ratio)
    i = int(t)
    h = x - i * dx
    c = AXIS_ROW0 + i
    return math.exp(((tables[c, 0] * h + tables[c, 1]) * h + tables[c, 2]) * h + tables[c, 3])


@njit(refcount=False)
def hertz_spline_solve(curv_a, curv_b, approach, e_star, tables):
    """:func:`hertz_solve` with the axis ratio from the spline in ``tables`` (:func:`axis_ratio_fast`);
    K and K - E are evaluated exactly for that ratio.  The contact kernel's elliptic-integral
    Hertz law: (P, a, b) within 1e-12 (relative) of :func:`hertz_solve` (tests)."""
    if approach <= 0.0 or curv_a <= 0.0:
        return 0.0, 0.0, 0.0
    k = axis_ratio_fast(curv_b / curv_a, tables)
    e2 = 1.0 - k * k
    K, kme = agm_elliptic(e2)
    a = math.sqrt(approach * kme / (curv_a * K))
    force = 2.0 / 3.0 * math.pi * a * approach * e_star / K
    return force, a, k * a


@njit(refcount=False)
def hertz_exact(curv_a, curv_b, approach, e_star, out):
    """Elliptic-integral Hertz solution for a given approach.

    Parameters
    ----------
    curv_a, curv_b : float
        Half-sums of the principal relative curvatures A <= B [1/m] (swap before the call).
    approach : float
        Normal approach delta [m]; <= 0 gives zero force and zero axes.
    e_star : float
        Contact modulus E* = E / (2 (1 - nu^2)) for equal materials [Pa].
    out : float64[N_HERTZ_OUT]
        Filled with [P, a, b, p0] (a along A, b along B) [N, m, m, Pa].
    """
    force, a, b = hertz_solve(curv_a, curv_b, approach, e_star)
    out[H_FORCE] = force
    out[H_A] = a
    out[H_B] = b
    out[H_P0] = 1.5 * force / (math.pi * a * b) if force > 0.0 else 0.0


# Eq. 33 form F(x) = (q1 x^5 + q2 x^4 + q3 x^3 + q4 x^2 + q5 x + q6) / (x^3 + p1 x^2 + p2 x + p3),
# x = ln(B/A).  Rows: F1 (c = sqrt(ab) factor), F2 (approach factor), k = b/a.  Fitted to
# hertz_exact on x in [0, ln 1e4] by ``fit_correction_factors()`` (reproducible).
FIT_COEFFS = np.array([
    [1.2326827193e-03, -5.7451552738e-02, 7.6282707913e-01, 3.6242542078e+00, 1.8212290549e+01,
     2.3692009872e+01, 3.9620192922e+00, 1.8210419379e+01, 2.3692092361e+01],
    [-1.6910756066e-01, 1.3672914697e+01, -3.3073713203e+02, 1.8056528939e+03, 2.0492299090e+04,
     1.4197831404e+05, 3.7335180998e+03, 2.0509159776e+04, 1.4197683920e+05],
    [2.7651855494e-04, -1.2970505813e-02, 2.3439845832e-01, -1.8081673398e+00, 2.3561894926e+00,
     2.9986572493e+01, 6.3815757390e+00, 2.2360056854e+01, 2.9985811007e+01],
])
FIT_X_MAX = math.log(1.0e4)  # fit range of x = ln(B/A); clamped beyond
FIT_MAX_REL_ERROR = 1.0e-4  # max relative error of F1, F2, k on the fit range


@njit(refcount=False)
def _rational(c, x):
    num = ((((c[0] * x + c[1]) * x + c[2]) * x + c[3]) * x + c[4]) * x + c[5]
    den = ((x + c[6]) * x + c[7]) * x + c[8]
    return num / den


@njit(refcount=False)
def hertz_fit_solve(curv_a, curv_b, approach, e_star, coeffs):
    """Tuple form of :func:`hertz_fit`: returns (P, a, b)."""
    if approach <= 0.0 or curv_a <= 0.0:
        return 0.0, 0.0, 0.0
    x = math.log(curv_b / curv_a)
    if x > FIT_X_MAX:
        x = FIT_X_MAX
    f1 = _rational(coeffs[0], x)
    f2 = _rational(coeffs[1], x)
    k = _rational(coeffs[2], x)
    re = 0.5 / math.sqrt(curv_a * curv_b)  # equivalent radius Re = sqrt(R' R'')
    d = approach / f2
    force = 4.0 / 3.0 * e_star * math.sqrt(re) * d * math.sqrt(d)  # eq. 31
    c = (3.0 * force * re / (4.0 * e_star)) ** (1.0 / 3.0) * f1
    sk = math.sqrt(k)
    return force, c / sk, c * sk


@njit(refcount=False)
def hertz_fit(curv_a, curv_b, approach, e_star, coeffs, out):
    """Hertz solution by the correction factors F1, F2 (paper eqs. 31-33); see module notes.

    Parameters as :func:`hertz_exact`, plus ``coeffs`` = ``FIT_COEFFS`` (float64[3, 9]).
    """
    force, a, b = hertz_fit_solve(curv_a, curv_b, approach, e_star, coeffs)
    out[H_FORCE] = force
    out[H_A] = a
    out[H_B] = b
    out[H_P0] = 1.5 * force / (math.pi * a * b) if force > 0.0 else 0.0


def correction_factors(ratio):
    """Exact (F1, F2, k) for curvature ratio(s) B/A (Python helper for fits and tests)."""
    ratio = np.atleast_1d(np.asarray(ratio, dtype=float))
    out = np.empty(N_HERTZ_OUT)
    res = np.empty((ratio.size, 3))
    e_star, approach, curv_a = 1.0e11, 1.0e-4, 1.0
    for i, r in enumerate(ratio):
        curv_b = r * curv_a
        hertz_exact(curv_a, curv_b, approach, e_star, out)
        force, a, b = out[H_FORCE], out[H_A], out[H_B]
        re = 0.5 / math.sqrt(curv_a * curv_b)
        f2 = approach / (9.0 * force**2 / (16.0 * e_star**2 * re)) ** (1.0 / 3.0)
        f1 = math.sqrt(a * b) / (3.0 * force * re / (4.0 * e_star)) ** (1.0 / 3.0)
        res[i] = (f1, f2, b / a)
    return res


def fit_correction_factors(n: int = 400, max_ratio: float = 1.0e4) -> np.ndarray:
    """Least-squares fit of the eq. 33 rational form to the exact F1, F2, k (returns [3, 9])."""
    from scipy.optimize import least_squares

    x = np.linspace(0.0, math.log(max_ratio), n)
    exact = correction_factors(np.exp(x))
    coeffs = np.empty((3, 9))
    for j in range(3):
        y = exact[:, j]

        def resid(c, y=y):
            num = np.polyval(c[:6], x)
            den = np.polyval(np.concatenate([[1.0], c[6:]]), x)
            return num / den / y - 1.0

        c0 = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0]) * 1.0
        c0[5] = 1.0
        sol = least_squares(resid, c0, method="lm", max_nfev=20000)
        coeffs[j] = sol.x
    return coeffs
