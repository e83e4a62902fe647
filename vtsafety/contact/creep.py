"""Tangential contact: Kalker linear creep coefficients and Shen-Hedrick-Elkins saturation.

Creep laws (paper eqs. 35-39), with G the combined shear modulus, a the contact semi-axis along
the rolling direction x and b the lateral one, c = sqrt(ab)::

    Fx = -f11 xi_x,  Fy = -f22 xi_y - f23 xi_sp,  Mz = f23 xi_y - f33 xi_sp          (eq. 37)
    f11 = G c^2 C11, f22 = G c^2 C22, f23 = G c^3 C23, f33 = G c^4 C33                (eq. 38)

in the contact frame (x rolling direction, y lateral in the tangent plane, z the normal pointing
from the rail into the wheel), forces and moment acting on the wheel, creepages = (velocity of the
wheel material point - velocity of the rail material point) / V, spin = relative angular velocity
about the normal / V.

Coefficients C_ij: ``CREEP_KALKER`` interpolates Kalker's Table E.3 (values below, published) in
ln(a/b) by a cubic spline of ln C, quadratic in the Poisson ratio through the three tabulated
columns; beyond the table the small-ratio asymptotes of Kalker's theory are used:

* a/b -> 0: C11 -> pi^2 / (4 (1 - nu)), C22 -> pi^2 / 4,
  C23 -> pi sqrt(g) / (3 (1 - nu)) [1 + nu (Lambda/2 + ln 4 - 5)], C33 -> pi^2 / (16 (1 - nu) g),
  g = a/b, Lambda = ln(16/g^2); the table value at a/b = 0.1 is joined by an additive correction
  proportional to g that vanishes in the limit;
* b/a -> 0 (g = b/a): leading-order scaling C11, C22 ~ 1/(g Lambda), C23 ~ 1/(g^1.5 Lambda),
  C33 -> constant, matched to the table value at b/a = 0.1.

``CREEP_FIT`` uses the paper's fit (eq. 39, Meymand et al.) with g = a/b.

Saturation (eqs. 35-36, Shen, Hedrick & Elkins 1983): F_R = |(Fx, Fy)|, beta = F_R / (mu N),
F'_R = mu N (beta - beta^2/3 + beta^3/27) for beta <= 3, mu N beyond; all three of Fx, Fy, Mz are
scaled by F'_R / F_R.

References
----------
J.J. Kalker, Three-dimensional elastic bodies in rolling contact, Kluwer 1990, Table E.3 and
appendix E (asymptotes).
Z.Y. Shen, J.K. Hedrick, J.A. Elkins, A comparison of alternative creep force models for rail
vehicle dynamic analysis, Vehicle System Dynamics 12 (1983) 79-83.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

from vtsafety._jit import njit

CREEP_KALKER = 0
CREEP_FIT = 1
#: the registered creep-coefficient laws, by the scenario's name (contact.creep_model)
CREEP_MODELS = {"kalker_table": CREEP_KALKER, "kalker_fit": CREEP_FIT}

KALKER_NU = (0.0, 0.25, 0.5)

# Kalker 1990, Table E.3.  Rows: a/b (a = semi-axis in the rolling direction); for a >= b the
# table is printed against b/a = 0.9 ... 0.1.  Columns: C11, C22, C23, C33 at nu = 0, 0.25, 0.5.
KALKER_TABLE_E3 = np.array([
    # a/b    C11_0 C11_25 C11_5  C22_0 C22_25 C22_5  C23_0 C23_25 C23_5  C33_0 C33_25 C33_5
    [0.1, 2.51, 3.31, 4.85, 2.51, 2.52, 2.53, 0.334, 0.473, 0.731, 6.42, 8.28, 11.7],
    [0.2, 2.59, 3.37, 4.81, 2.59, 2.63, 2.66, 0.483, 0.603, 0.809, 3.46, 4.27, 5.66],
    [0.3, 2.68, 3.44, 4.80, 2.68, 2.75, 2.81, 0.607, 0.715, 0.889, 2.49, 2.96, 3.72],
    [0.4, 2.78, 3.53, 4.82, 2.78, 2.88, 2.98, 0.720, 0.823, 0.977, 2.02, 2.32, 2.77],
    [0.5, 2.88, 3.62, 4.83, 2.88, 3.01, 3.14, 0.827, 0.929, 1.07, 1.74, 1.93, 2.22],
    [0.6, 2.98, 3.72, 4.91, 2.98, 3.14, 3.31, 0.930, 1.03, 1.18, 1.56, 1.68, 1.86],
    [0.7, 3.09, 3.81, 4.97, 3.09, 3.28, 3.48, 1.03, 1.14, 1.29, 1.43, 1.50, 1.60],
    [0.8, 3.19, 3.91, 5.05, 3.19, 3.41, 3.65, 1.13, 1.25, 1.40, 1.34, 1.37, 1.42],
    [0.9, 3.29, 4.01, 5.12, 3.29, 3.54, 3.82, 1.23, 1.36, 1.51, 1.27, 1.27, 1.27],
    [1.0, 3.40, 4.12, 5.20, 3.40, 3.67, 3.98, 1.33, 1.47, 1.63, 1.21, 1.19, 1.16],
    [1 / 0.9, 3.51, 4.22, 5.30, 3.51, 3.81, 4.16, 1.44, 1.59, 1.77, 1.16, 1.11, 1.06],
    [1 / 0.8, 3.65, 4.36, 5.42, 3.65, 3.99, 4.39, 1.58, 1.75, 1.94, 1.10, 1.04, 0.954],
    [1 / 0.7, 3.82, 4.54, 5.58, 3.82, 4.21, 4.67, 1.76, 1.95, 2.18, 1.05, 0.965, 0.852],
    [1 / 0.6, 4.06, 4.78, 5.80, 4.06, 4.50, 5.04, 2.01, 2.23, 2.50, 1.01, 0.892, 0.751],
    [1 / 0.5, 4.37, 5.10, 6.11, 4.37, 4.90, 5.56, 2.35, 2.62, 2.96, 0.958, 0.819, 0.650],
    [1 / 0.4, 4.84, 5.57, 6.57, 4.84, 5.48, 6.31, 2.88, 3.24, 3.70, 0.912, 0.747, 0.549],
    [1 / 0.3, 5.57, 6.34, 7.34, 5.57, 6.40, 7.51, 3.79, 4.32, 5.01, 0.868, 0.674, 0.446],
    [1 / 0.2, 6.96, 7.78, 8.82, 6.96, 8.14, 9.79, 5.72, 6.63, 7.89, 0.828, 0.601, 0.341],
    [1 / 0.1, 10.7, 11.7, 12.9, 10.7, 12.8, 16.0, 12.2, 14.6, 18.0, 0.795, 0.526, 0.228],
])

# fine table: ln(a/b) from X_MIN to X_MAX
X_MIN = math.log(1.0e-3)
X_MAX = math.log(1.0e3)
N_FINE = 1201


def _nu_column(table: np.ndarray, coef: int, nu: float) -> np.ndarray:
    """Column of C_(coef) at Poisson ratio ``nu`` by the quadratic through nu = 0, 0.25, 0.5."""
    cols = table[:, 1 + 3 * coef: 4 + 3 * coef]
    x = np.array(KALKER_NU)
    out = np.zeros(cols.shape[0])
    for j in range(3):
        lj = 1.0
        for m in range(3):
            if m != j:
                lj *= (nu - x[m]) / (x[j] - x[m])
        out += lj * cols[:, j]
    return out


def _asym_small_a(coef: int, g: np.ndarray, nu: float) -> np.ndarray:
    lam = np.log(16.0 / g**2)
    if coef == 0:
        return np.full_like(g, math.pi**2 / (4.0 * (1.0 - nu)))
    if coef == 1:
        return np.full_like(g, math.pi**2 / 4.0)
    if coef == 2:
        return math.pi * np.sqrt(g) / (3.0 * (1.0 - nu)) * (1.0 + nu * (0.5 * lam + math.log(4.0) - 5.0))
    return math.pi**2 / (16.0 * (1.0 - nu) * g)


def _scale_small_b(coef: int, g: np.ndarray) -> np.ndarray:
    lam = np.log(16.0 / g**2)
    if coef in (0, 1):
        return 1.0 / (g * lam)
    if coef == 2:
        return 1.0 / (g**1.5 * lam)
    return np.ones_like(g)


def kalker_fine_table(nu: float, table: np.ndarray = KALKER_TABLE_E3,
                      n: int = N_FINE) -> tuple[float, float, np.ndarray]:
    """C11, C22, C23, C33 on a uniform grid of ln(a/b) for Poisson ratio ``nu``.

    Returns ``(x0, dx, values)`` with ``values`` float64[4, n]; the kernel interpolates linearly
    (grid step 0.0115 in ln(a/b): interpolation error below 1e-4 relative).
    ``table`` may be a subset of :data:`KALKER_TABLE_E3` rows (used to test interpolation between
    table points); its first and last rows must be a/b = 0.1 and 10.
    """
    x = np.linspace(X_MIN, X_MAX, n)
    ratio = np.exp(x)
    xt = np.log(table[:, 0])
    values = np.empty((4, n))
    for coef in range(4):
        ct = _nu_column(table, coef, nu)
        spline = CubicSpline(xt, np.log(ct), bc_type="not-a-knot")
        inside = (x >= xt[0]) & (x <= xt[-1])
        v = np.empty(n)
        v[inside] = np.exp(spline(x[inside]))
        lo = x < xt[0]
        g_lo = ratio[lo]
        g_t = table[0, 0]
        corr = ct[0] - _asym_small_a(coef, np.array([g_t]), nu)[0]
        v[lo] = _asym_small_a(coef, g_lo, nu) + corr * g_lo / g_t
        hi = x > xt[-1]
        g_hi = 1.0 / ratio[hi]
        g_t = 1.0 / table[-1, 0]
        v[hi] = ct[-1] * _scale_small_b(coef, g_hi) / _scale_small_b(coef, np.array([g_t]))[0]
        values[coef] = v
    return float(x[0]), float(x[1] - x[0]), np.ascontiguousarray(values)


@njit(refcount=False)
def kalker_lookup_t(x0, dx, values, a_over_b):
    """Tuple form of :func:`kalker_lookup`: returns (C11, C22, C23, C33)."""
    n = values.shape[1]
    t = (math.log(a_over_b) - x0) / dx
    if t <= 0.0:
        i = 0
        f = 0.0
    elif t >= n - 1:
        i = n - 2
        f = 1.0
    else:
        i = int(t)
        f = t - i
    return (values[0, i] + f * (values[0, i + 1] - values[0, i]),
            values[1, i] + f * (values[1, i + 1] - values[1, i]),
            values[2, i] + f * (values[2, i + 1] - values[2, i]),
            values[3, i] + f * (values[3, i + 1] - values[3, i]))


@njit(refcount=False)
def kalker_lookup(x0, dx, values, a_over_b, out):
    """C11, C22, C23, C33 at ``a_over_b`` from a fine table (see :func:`kalker_fine_table`).

    Parameters
    ----------
    x0, dx : float
        Grid start and step in ln(a/b).
    values : float64[4, n]
        Fine table.
    a_over_b : float
        Ratio of the rolling-direction to the lateral semi-axis [-] (> 0).
    out : float64[4]
        Filled with C11, C22, C23, C33.
    """
    out[0], out[1], out[2], out[3] = kalker_lookup_t(x0, dx, values, a_over_b)


@njit(refcount=False)
def kalker_fit_t(a_over_b, nu):
    """Paper's fit of the Kalker coefficients (eq. 39), g = a/b, nu = Poisson ratio."""
    g = a_over_b
    c11 = 2.39 + 2.338 * nu + 1.014 * g + 2.736 * nu * nu - 0.0728 * nu * g - 0.0139 * g * g
    c22 = 2.353 - 0.0212 * nu + 1.074 * g + 1.163 * nu * g - 0.0319 * g * g
    c23 = (0.2866 + 0.4467 * nu + 1.049 * g + 0.038 * nu * g - 0.0177 * g * g + 0.005 * g**3
           + 0.1479 * g * g * nu)
    ig = 1.0 / g
    c33 = 0.7375 - 1.177 * nu + 0.4506 * ig + 1.076 * nu * ig - 0.023 * ig * ig
    return c11, c22, c23, c33


@njit(refcount=False)
def kalker_fit(a_over_b, nu, out):
    """Array form of :func:`kalker_fit_t` (out = float64[4])."""
    out[0], out[1], out[2], out[3] = kalker_fit_t(a_over_b, nu)


@njit(refcount=False)
def she_factor(force_resultant, mu_n):
    """Shen-Hedrick-Elkins reduction alpha = F'_R / F_R (eqs. 35-36); 1 for F_R = 0."""
    if force_resultant <= 0.0:
        return 1.0
    if mu_n <= 0.0:
        return 0.0
    beta = force_resultant / mu_n
    if beta <= 3.0:
        sat = mu_n * (beta - beta * beta / 3.0 + beta * beta * beta / 27.0)
    else:
        sat = mu_n
    return sat / force_resultant
