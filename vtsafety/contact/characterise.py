"""Contact-geometry characterisation of a wheel/rail pair (the library side of ``vts contact``).

For a sweep of wheelset lateral displacements y the rigid wheelset is placed on its rails
(:func:`rigid_contact_position`: roll and height at which both wheels touch), then lowered and
rolled until it carries the axle load at its centre with no roll moment (at rest, V = 0, no
creep), and the contact quantities of both wheels are tabulated.  Equivalent conicity follows the kinematic-wavelength definition of UIC 519 /
EN 15302: the free wheelset with the computed rolling-radius difference Delta r(y) oscillates
kinematically (y'' = -Delta r(y) / (2 b r0) along the track); for amplitude y0 its wavelength L
defines lambda_e = 4 pi^2 r0 b / L^2, which equals the taper for a cone.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from vtsafety.contact import (
    DIAG_A,
    DIAG_B,
    DIAG_CONFORMAL,
    DIAG_DELTA,
    DIAG_F11,
    DIAG_F22,
    DIAG_F23,
    DIAG_F33,
    DIAG_N,
    DIAG_NPOINTS,
    DIAG_Q,
    DIAG_R,
    DIAG_SECONDARY,
    DIAG_YR,
    DIAG_YW,
    N_DIAG,
    N_POINT_DIAG,
    ContactModel,
    rigid_contact_position,
    wheelset_contact,
)

# (name, unit, description)
COLUMNS = [
    ("y", "mm", "wheelset lateral displacement (to the left)"),
    ("roll", "mrad", "wheelset roll under the axle load"),
    ("yw_left", "mm", "contact position on the left wheel profile (field side +)"),
    ("yw_right", "mm", "contact position on the right wheel profile (field side +)"),
    ("yr_left", "mm", "contact position on the left rail profile (field side +)"),
    ("yr_right", "mm", "contact position on the right rail profile (field side +)"),
    ("r_left", "mm", "left rolling radius"),
    ("r_right", "mm", "right rolling radius"),
    ("delta_r", "mm", "rolling-radius difference r_left - r_right"),
    ("angle_left", "deg", "left contact angle"),
    ("angle_right", "deg", "right contact angle"),
    ("a_left", "mm", "left contact semi-axis, rolling direction"),
    ("b_left", "mm", "left contact semi-axis, lateral"),
    ("a_right", "mm", "right contact semi-axis, rolling direction"),
    ("b_right", "mm", "right contact semi-axis, lateral"),
    ("N_left", "kN", "left normal force under the axle load"),
    ("N_right", "kN", "right normal force under the axle load"),
    ("f11_left", "MN", "left longitudinal creep coefficient"),
    ("f22_left", "MN", "left lateral creep coefficient"),
    ("f23_left", "kN m", "left lateral-spin creep coefficient"),
    ("f33_left", "N m^2", "left spin creep coefficient"),
    ("f11_right", "MN", "right longitudinal creep coefficient"),
    ("f22_right", "MN", "right lateral creep coefficient"),
]


#: Row status of a loaded solve that did not balance the axle load and the roll moment (the
#: quantities under load are then NaN, never a result); contact statuses are 0..2.
STATUS_UNCONVERGED = 8

#: Force balance accepted as converged: vertical force within this fraction of the axle load and
#: roll moment within this fraction of axle load x contact half-distance.
BALANCE_TOLERANCE = 1e-6

COLUMNS.append(("Fz_sum", "kN", "vertical force of both contacts on the wheelset (must equal the axle load)"))
COLUMNS += [
    ("H", "kN", "lateral force of both rails on the wheelset (to the left), all contact points"),
    ("points_left", "-", "contact points of the left wheel carrying load"),
    ("points_right", "-", "contact points of the right wheel carrying load"),
    ("yw2_left", "mm", "left wheel: position of the second point on the wheel profile (the stronger other point)"),
    ("N2_left", "kN", "left wheel: normal force of the second point"),
    ("yw2_right", "mm", "right wheel: position of the second point on the wheel profile"),
    ("N2_right", "kN", "right wheel: normal force of the second point"),
    ("patch_left", "-", "left wheel: share of the conformal flank patch in the deepest point (0: Hertz ellipse)"),
    ("patch_right", "-", "right wheel: share of the conformal flank patch in the deepest point"),
]


def _second(row):
    """(yw, N) of the stronger of a wheel's secondary points, or (nan, 0)."""
    best = (math.nan, 0.0)
    for o in (DIAG_SECONDARY, DIAG_SECONDARY + N_POINT_DIAG):
        if row[o + DIAG_N] > best[1]:
            best = (row[o + DIAG_YW], row[o + DIAG_N])
    return best


_FZ = [c[0] for c in COLUMNS].index("Fz_sum")


class Characterisation(NamedTuple):
    columns: list  # [(name, unit, description)]
    rows: np.ndarray  # float64[n_shift, n_columns] in the units of ``columns``; NaN where unconverged
    status: np.ndarray  # int[n_shift] contact status per row; STATUS_UNCONVERGED where the load balance failed
    conicity: float  # equivalent conicity at ``amplitude`` [-] (nan if not computable)
    amplitude: float  # [m]
    converged: np.ndarray  # bool[n_shift] loaded force balance met (BALANCE_TOLERANCE)


def _loaded(cm: ContactModel, y: float, axle_load: float, yaw: float = 0.0, start=None):
    """(z, roll) with Fz = axle load and no roll moment (load at the centre, roll free) by Newton
    with finite-difference Jacobian, at wheelset yaw ``yaw`` [rad], from ``start`` = (z, roll)
    (a neighbouring shift's balance) or, where none is given or it does not converge from
    there, from the rigid-contact position.

    Returns ``(status, roll, diag, converged, fz, z)``: ``converged`` when the residual is below
    :data:`BALANCE_TOLERANCE`, ``fz`` the vertical force reached [N]."""
    rail = np.zeros((2, 6))
    pos = np.zeros(2)
    status = rigid_contact_position(cm, y, rail, pos)
    if start is not None:
        st, x, diag, converged, fz = _balance(cm, y, axle_load, yaw, np.array(start, dtype=float))
        if converged:
            return max(status, st), x[1], diag, True, fz, x[0]
    st, x, diag, converged, fz = _balance(cm, y, axle_load, yaw, np.array([pos[0] - 1e-4, pos[1]]))
    return max(status, st), x[1], diag, converged, fz, x[0]


def _balance(cm: ContactModel, y: float, axle_load: float, yaw: float, x: np.ndarray):
    """Newton iteration of :func:`_loaded` from ``x`` = (z, roll): (status, x, diag, converged, fz)."""
    rail = np.zeros((2, 6))
    out_ws, out_rail, diag = np.zeros(6), np.zeros((2, 4)), np.zeros((2, N_DIAG))
    ws = np.zeros(9)
    ws[0] = y
    ws[3] = yaw

    def resid(z, phi):
        ws[1], ws[2] = z, phi
        st = wheelset_contact(cm, ws, rail, 0.0, out_ws, out_rail, diag)
        return np.array([(out_ws[2] - axle_load) / axle_load, out_ws[3] / (axle_load * cm.b)]), st

    st = 0
    for _ in range(40):
        f, st = resid(*x)
        if np.max(np.abs(f)) < 1e-9:
            break
        jac = np.empty((2, 2))
        for k, h in enumerate((1e-8, 1e-8)):
            xp = x.copy()
            xp[k] += h
            jac[:, k] = (resid(*xp)[0] - f) / h
        try:
            dx = np.linalg.solve(jac, -f)
        except np.linalg.LinAlgError:
            break
        # keep steps small: the contact point may jump between branches
        scale = min(1.0, 5e-5 / max(abs(dx[0]), 1e-30), 2e-4 / max(abs(dx[1]), 1e-30))
        # backtracking: where a point's weight switches on, the force has a kink, and full Newton
        # steps can cycle across it (S1002/CHN60 at 1353 mm, 9.39 mm: a cycle between 112 and
        # 152 kN); halve the step until the residual falls
        norm = np.max(np.abs(f))
        for _ in range(12):
            f_try, _ = resid(*(x + scale * dx))
            if np.max(np.abs(f_try)) < norm:
                break
            scale *= 0.5
        x = x + scale * dx
    f, st = resid(*x)
    converged = bool(np.all(np.isfinite(f)) and np.max(np.abs(f)) < BALANCE_TOLERANCE)
    return st, x, diag.copy(), converged, float(out_ws[2])


def characterise(cm: ContactModel, shifts, *, axle_load: float = 140e3, amplitude: float = 0.003,
                 yaw: float = 0.0) -> Characterisation:
    """Tabulate the contact geometry of ``cm`` for lateral displacements ``shifts`` [m].

    Parameters
    ----------
    cm : ContactModel
    shifts : array of float
        Lateral wheelset displacements [m].
    axle_load : float
        Vertical load carried by the wheelset [N].
    amplitude : float
        Amplitude of the kinematic oscillation for the equivalent conicity [m].
    yaw : float
        Wheelset yaw angle for the loaded solve [rad] (the conicity is always at zero yaw).

    Rows whose loaded solve does not balance the axle load and the roll moment get status
    :data:`STATUS_UNCONVERGED` and NaN in every column but ``y`` and ``Fz_sum``.  Every
    separate contact point carries load when the model's ``multi_point`` is set; the columns
    give the points per wheel and the second point's position and normal force.
    """
    shifts = np.asarray(shifts, dtype=float)
    rows = np.empty((shifts.size, len(COLUMNS)))
    status = np.zeros(shifts.size, dtype=int)
    converged = np.zeros(shifts.size, dtype=bool)
    # from the shift nearest the centre outwards, each balance starting from its inner
    # neighbour's: the wheelset is pushed over, along the loading path, and where the flank
    # admits more than one balance (from about 6.6 mm on the default pair: the far wheel lifted
    # and the resultant through the centre, or the wheel climbed onto the flange) this one is
    # taken; the rigid-contact start is the fallback
    solved = {}
    order = np.argsort(shifts, kind="stable")
    centre = int(np.argmin(np.abs(shifts[order]))) if shifts.size else 0
    for k, run in enumerate((order[centre:], order[:centre][::-1])):
        start = None
        if k == 1 and solved and solved[order[centre]][3]:  # downwards from the centre's balance too
            start = (solved[order[centre]][5], solved[order[centre]][1])
        for i in run:
            solved[i] = _loaded(cm, float(shifts[i]), axle_load, yaw, start)
            start = (solved[i][5], solved[i][1]) if solved[i][3] else None
    for i, y in enumerate(shifts):
        st, phi, d, ok, fz, _ = solved[i]
        status[i] = st if ok else STATUS_UNCONVERGED
        converged[i] = ok
        L, R = d[0], d[1]
        rows[i] = [
            y * 1e3, phi * 1e3, L[DIAG_YW] * 1e3, R[DIAG_YW] * 1e3, L[DIAG_YR] * 1e3, R[DIAG_YR] * 1e3,
            L[DIAG_R] * 1e3, R[DIAG_R] * 1e3, (L[DIAG_R] - R[DIAG_R]) * 1e3,
            math.degrees(L[DIAG_DELTA]), math.degrees(R[DIAG_DELTA]),
            L[DIAG_A] * 1e3, L[DIAG_B] * 1e3, R[DIAG_A] * 1e3, R[DIAG_B] * 1e3,
            L[DIAG_N] * 1e-3, R[DIAG_N] * 1e-3,
            L[DIAG_F11] * 1e-6, L[DIAG_F22] * 1e-6, L[DIAG_F23] * 1e-3, L[DIAG_F33],
            R[DIAG_F11] * 1e-6, R[DIAG_F22] * 1e-6, fz * 1e-3,
            (L[DIAG_Q] + R[DIAG_Q]) * 1e-3, L[DIAG_NPOINTS], R[DIAG_NPOINTS],
            _second(L)[0] * 1e3, _second(L)[1] * 1e-3, _second(R)[0] * 1e3, _second(R)[1] * 1e-3,
            L[DIAG_CONFORMAL], R[DIAG_CONFORMAL],
        ]
        if not ok:
            rows[i, 1:] = np.nan
            rows[i, _FZ] = fz * 1e-3
    conicity = equivalent_conicity(cm, amplitude)
    return Characterisation(COLUMNS, rows, status, conicity, amplitude, converged)


def rolling_radius_difference(cm: ContactModel, y: float) -> float:
    """Delta r = r_left - r_right of the rigid wheelset shifted by ``y`` [m] (no load)."""
    rail = np.zeros((2, 6))
    pos = np.zeros(2)
    rigid_contact_position(cm, y, rail, pos)
    out_ws, out_rail, diag = np.zeros(6), np.zeros((2, 4)), np.zeros((2, N_DIAG))
    ws = np.zeros(9)
    ws[0], ws[1], ws[2] = y, pos[0] - 1e-7, pos[1]
    wheelset_contact(cm, ws, rail, 0.0, out_ws, out_rail, diag)
    return float(diag[0, DIAG_R] - diag[1, DIAG_R])


def equivalent_conicity(cm: ContactModel, amplitude: float = 0.003, n_grid: int = 121) -> float:
    """Equivalent conicity by the kinematic wavelength (UIC 519 definition), see module notes.

    Delta r(y) is sampled on [-1.2 A, 1.2 A] and interpolated linearly; the half-period is the
    distance from y = A (psi = 0) to the next turning point.
    """
    from scipy.integrate import solve_ivp

    if amplitude <= 0.0:
        return float("nan")
    ys = np.linspace(-1.2 * amplitude, 1.2 * amplitude, n_grid)
    drs = np.array([rolling_radius_difference(cm, float(y)) for y in ys])
    b, r0 = cm.b, cm.r0

    def rhs(_x, s):
        return [s[1], -np.interp(s[0], ys, drs) / (2.0 * b * r0)]

    def turn(_x, s):
        return s[1]

    turn.direction = 1.0  # psi crosses zero upwards at the opposite turning point (y = -A)
    sol = solve_ivp(rhs, (0.0, 500.0), [amplitude, 0.0], events=turn, max_step=0.5, rtol=1e-9, atol=1e-12)
    ev = [x for x in sol.t_events[0] if x > 1e-6]
    if not ev:
        return float("nan")
    wavelength = 2.0 * ev[0]
    return float(4.0 * math.pi**2 * r0 * b / wavelength**2)
