"""Every separate contact point of a wheel: the local minima of the wheel-rail gap.

Near the gauge corner the vertical gap between wheel and rail, as a function of the wheel
profile abscissa u, has two (rarely three) separate valleys: the tread and the flange root or
flange.  Under load both can overlap the rail at once (two-point contact); a single-point search
takes only the deepest and jumps from one to the other.

:func:`search_points` finds the global minimum of the gap over the wheel's coarse grid (as the
single-point search does), then walks outwards on each side of it and keeps, per side, the
deepest coarse local minimum separated from the global one by a ridge at least
:data:`PROMINENCE` high (the topographic prominence of the valley); each is refined like the
single point (fine scan, parabolic vertex).  So at most :data:`MAX_POINTS` = 3 points in fixed
slots: the deepest (slot 0, exactly the single-point search's result), and the deepest separate
valley on either side of it (slot 1 towards smaller wheel abscissa, slot 2 towards larger).

A secondary point is in contact when its own gap is negative: with the wheelset lowered so that
the primary overlaps by ``delta``, the secondary overlaps when ``gap_2 - gap_1 < delta``.
"""

from __future__ import annotations

import math

from vtsafety._jit import njit
from vtsafety.contact.kernel import (N_SEARCH, S_GAP, S_PX, S_PY, S_PZ, S_STATUS, S_UR, S_UW, _gap_at, _refine,
                                     _trace)

MAX_POINTS = 3
#: height of the ridge between two valleys of the gap for them to count as separate contacts [m];
#: far above the interpolation ripple of the profiles (< 0.01 um), far below a Hertz approach
#: (~0.1 mm under a wheel load)
PROMINENCE = 1.0e-6


@njit(inline="always")
def _coarse_gap(cm, side, i, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    u = cm.wheel_u0 + i * cm.wheel_du
    px, py, pz = _trace(cm, side, u, cm.wheel_h[i], cm.wheel_dh[i], yc, zc, cphi, sphi, cpsi, spsi, rr)
    g, ur, inside = _gap_at(cm, side, py, pz, ry, rz, crp, srp)
    return g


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
        # a coarse valley bottom, behind a ridge (the highest node between it and i1) high enough
        if g <= g_prev and g < g_next and ridge - g >= PROMINENCE and g < best:
            best = g
            ibest = j
        if g > ridge:
            ridge = g
        g_prev = g
        g = g_next
        j = k
    return ibest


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
        As for :func:`vtsafety.contact.kernel.search_wheel`.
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
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    rr = math.sqrt(cpsi * cpsi + sphi * sphi * spsi * spsi)
    yc = y
    zc = cm.z0 + z
    ry = side * cm.rail_y0 + rail_row[0]
    rz = rail_row[1]
    crp = math.cos(rail_row[2])
    srp = math.sin(rail_row[2])
    n = cm.wheel_h.shape[0]
    stride = cm.coarse_stride
    best = 1.0e300
    i1 = 0
    i = 0
    while i < n:
        g = _coarse_gap(cm, side, i, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        if g < best:
            best = g
            i1 = i
        i += stride
    for r in range(out.shape[0]):
        for c in range(N_SEARCH):
            out[r, c] = math.nan
    _put(out, 0, _refine(cm, side, i1, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp))
    count = 1
    for slot in range(1, 3):
        direction = -1 if slot == 1 else 1
        j = _side_valley(cm, side, i1, direction, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        if j < 0:
            continue
        t = _refine(cm, side, j, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        # a valley that refines onto the primary point is the same contact
        if abs(t[1] - out[0, S_UW]) <= stride * cm.wheel_du:
            continue
        _put(out, slot, t)
        count += 1
    return count


__all__ = ["MAX_POINTS", "PROMINENCE", "search_points"]
