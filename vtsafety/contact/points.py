"""Every separate contact point of a wheel: the valleys of the wheel-rail gap.

Near the gauge corner the vertical gap between wheel and rail, as a function of the wheel
profile abscissa u, has two (rarely three) separate valleys: the tread and the flange root or
flange.  Under load both can overlap the rail at once (two-point contact); a single-point search
takes only the deepest and jumps from one to the other.

:func:`online_points` finds the global minimum of the gap over the wheel's coarse grid (as the
single-point search does), then walks outwards on each side of it and keeps, per side, the
deepest coarse valley at least :data:`MIN_SEPARATION` away and separated from the global one by
a ridge at least :data:`PROMINENCE` high; each is refined like the single point (fine scan,
parabolic vertex).  So at most :data:`MAX_POINTS` = 3 points in fixed slots: the deepest (slot 0,
exactly the single-point search's result), and the deepest separate valley on either side of it
(slot 1 towards smaller wheel abscissa, slot 2 towards larger).  The contact table holds the
three slots per node (filled with a finer walk), :func:`table_points` reads them.

Load (vtsafety.contact.kernel): every slot point that overlaps the rail is a Hertz contact with
its own approach, curvatures, ellipse and creep forces (the multi-Hertzian rule), also where the
overlap regions of two valleys join; the wheel's force is their sum.  This keeps the force
continuous where the deepest point moves from one valley to the other (both carry load before
and after); where a valley first separates from its neighbour it enters with its overlap at
that moment (on the default pair under 140 kN: below 0.8 kN of lateral force per 0.01 mm of
shift; tests/test_contact_points.py), where the single-point balance has no solution.
"""

from __future__ import annotations

import math

from vtsafety._jit import njit
from vtsafety.contact.geometry import (CONTACT_OK, S_GAP, S_PX, S_PY, S_PZ, S_STATUS, S_UR, S_UW,
                                       _coarse_gap, _coarse_min, _frame, _refine, table_slot)

MAX_POINTS = 3
#: height of the ridge between two valleys of the gap for them to count as separate contacts [m];
#: far above the interpolation ripple of the profiles (< 0.01 um), far below a Hertz approach
#: (~0.1 mm under a wheel load)
PROMINENCE = 1.0e-6
#: least distance between two valleys on the wheel profile for them to count as separate
#: contacts [m]: closer valleys lie under one contact patch (its lateral semi-axis is 3-7 mm),
#: where two Hertz ellipses would count the same overlap twice
MIN_SEPARATION = 1.0e-3


@njit(refcount=False)
def _side_valley(cm, side, i1, direction, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """Coarse node of the deepest separate valley beside the global minimum at ``i1`` in
    ``direction`` (+1: larger u), or -1."""
    n = cm.wheel_h.shape[0]
    stride = cm.coarse_stride
    ridge = -1.0e300
    best = 1.0e300
    ibest = -1
    j = i1 + direction * stride
    if not 0 <= j < n:
        return -1
    g_prev = _coarse_gap(cm, side, i1, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    g = _coarse_gap(cm, side, j, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    while True:
        k = j + direction * stride
        if not 0 <= k < n:
            break
        g_next = _coarse_gap(cm, side, k, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        # a coarse valley bottom, behind a ridge (the highest node between it and i1) high enough,
        # far enough from the deepest point
        if (g <= g_prev and g < g_next and ridge - g >= PROMINENCE and g < best
                and abs(j - i1) * cm.wheel_du >= MIN_SEPARATION):
            best = g
            ibest = j
        if g > ridge:
            ridge = g
        g_prev = g
        g = g_next
        j = k
    return ibest


#: an empty slot
_NONE = (math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, CONTACT_OK)


@njit(inline="always")
def separate(t):
    """True when slot point ``t`` (a separate valley: online_points and table_points keep only
    those) carries load of its own: it overlaps the rail (gap < 0) and lies inside the profiles
    (the multi-Hertzian rule: every separate valley of the gap is a Hertz contact with its own
    approach, also where the overlap regions of two valleys join)."""
    return t[0] < 0.0 and t[6] == CONTACT_OK


@njit(refcount=False)
def online_points(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """The three slots of :func:`search_points` as tuples (those of ``_search``; gap NaN where
    a slot is empty): (t0, t1, t2)."""
    yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp = _frame(cm, side, y, z, phi, psi, rail_y, rail_z,
                                                                  rail_phi)
    i1 = _coarse_min(cm, side, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    t0 = _refine(cm, side, i1, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    t1 = _NONE
    t2 = _NONE
    for slot in range(1, 3):
        direction = -1 if slot == 1 else 1
        j = _side_valley(cm, side, i1, direction, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        if j < 0:
            continue
        t = _refine(cm, side, j, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        # a valley that refines onto (or next to) the primary point is the same contact
        if abs(t[1] - t0[1]) < MIN_SEPARATION:
            continue
        if slot == 1:
            t1 = t
        else:
            t2 = t
    return t0, t1, t2


@njit(refcount=False)
def table_points(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """The three slots from the contact table (slot 0 exactly ``_table``'s point), as
    :func:`online_points`."""
    t0 = table_slot(cm, side, 0, y, z, phi, psi, rail_y, rail_z, rail_phi)
    t1 = table_slot(cm, side, 1, y, z, phi, psi, rail_y, rail_z, rail_phi)
    t2 = table_slot(cm, side, 2, y, z, phi, psi, rail_y, rail_z, rail_phi)
    if abs(t1[1] - t0[1]) < MIN_SEPARATION:
        t1 = _NONE
    if abs(t2[1] - t0[1]) < MIN_SEPARATION:
        t2 = _NONE
    return t0, t1, t2


@njit(refcount=False)
def _put(out, row, t):
    out[row, S_GAP] = t[0]
    out[row, S_UW] = t[1]
    out[row, S_UR] = t[2]
    out[row, S_PX] = t[3]
    out[row, S_PY] = t[4]
    out[row, S_PZ] = t[5]
    out[row, S_STATUS] = t[6]


@njit(refcount=False)
def search_points(cm, side, y, z, phi, psi, rail_row, out):
    """Every separate contact point of one wheel (online search).

    Parameters
    ----------
    cm, side, y, z, phi, psi, rail_row
        As for :func:`vtsafety.contact.geometry.search_wheel`.
    out : float64[MAX_POINTS, N_SEARCH]
        <- one row per slot (S_GAP, S_UW, S_UR, S_PX, S_PY, S_PZ, S_STATUS): row 0 the deepest
        point (the single-point search's), row 1 the separate valley at smaller wheel abscissa
        u (towards the flange), row 2 the one at larger u (field side); NaN where a slot is
        empty.

    Returns
    -------
    int
        Number of points (1 to MAX_POINTS).
    """
    t0, t1, t2 = online_points(cm, side, y, z, phi, psi, rail_row[0], rail_row[1], rail_row[2])
    _put(out, 0, t0)
    _put(out, 1, t1)
    _put(out, 2, t2)
    return 1 + int(math.isfinite(t1[0])) + int(math.isfinite(t2[0]))


@njit
def fill_table(cm, shifts, rolls, table):
    """Fill the contact table: table[side, 3 slot + field, i, j] for shift i and relative roll j,
    at zero yaw and nominal relative height.

    Fields per slot: 0 = vertical gap [m], 1 = wheel u, 2 = rail u [m]; NaN where the slot is
    empty (slot 0 is always the deepest point; slots 1, 2 the separate valleys).
    """
    for s in range(2):
        side = 1 if s == 0 else -1
        for i in range(shifts.shape[0]):
            for j in range(rolls.shape[0]):
                t0, t1, t2 = online_points(cm, side, shifts[i], 0.0, rolls[j], 0.0, 0.0, 0.0, 0.0)
                table[s, 0, i, j] = t0[0]
                table[s, 1, i, j] = t0[1]
                table[s, 2, i, j] = t0[2]
                table[s, 3, i, j] = t1[0]
                table[s, 4, i, j] = t1[1]
                table[s, 5, i, j] = t1[2]
                table[s, 6, i, j] = t2[0]
                table[s, 7, i, j] = t2[1]
                table[s, 8, i, j] = t2[2]


__all__ = ["MAX_POINTS", "MIN_SEPARATION", "PROMINENCE", "fill_table", "online_points", "search_points", "separate",
           "table_points"]
