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
three slots per node (filled with a finer walk), :func:`table_points` reads them where the
cell's four nodes hold the same valleys in the same slots, matches the nodes' valleys by wheel
abscissa where they do not (a valley forms, vanishes or becomes the deepest inside the cell:
:func:`uniform_cell`, :func:`matched_cell_points`), and searches online only where that
matching is ambiguous.

Load (vtsafety.contact.kernel): every slot point that overlaps the rail is a Hertz contact with
its own approach, curvatures, ellipse and creep forces (the multi-Hertzian rule); the wheel's
force is their sum.  Where the overlap regions of two valleys are joined (the ridge between them
overlaps the rail too), a secondary point's approach is scaled by :func:`approach_weight`, which
grows from 0 when its valley forms inside the loaded patch to 1 when the regions part or the
valleys are equally deep.  So the force is continuous where a valley forms, where two regions
part and where the deepest point moves from one valley to the other (on S1002/CHN60 at 1353 mm
under 140 kN: below 0.14 kN of wheel load and 0.42 kN of lateral force per 0.01 mm of shift, the
slope of the flange contact itself; tests/test_contact_points.py), where the single-point balance
has no solution.  The ridge is the parabolic vertex of the coarse walk's highest node (online) or the
highest of the table's ridge candidates at the actual pose (table path).
"""

from __future__ import annotations

import math

from vtsafety._jit import njit
from vtsafety.contact.geometry import (CONTACT_OK, S_GAP, S_PX, S_PY, S_PZ, S_STATUS, S_UR, S_UW, TABLE_SLOT_FIELDS,
                                       _cell, _coarse_gap, _coarse_min, _corners, _frame, _refine,
                                       ridge_from_corners, slot_from_corners, table_ridge, table_slot)

MAX_POINTS = 3
#: height of the ridge between two valleys of the gap for them to count as separate contacts [m];
#: far above the interpolation ripple of the profiles (< 0.01 um), far below a Hertz approach
#: (~0.1 mm under a wheel load)
PROMINENCE = 1.0e-6
#: least distance between two valleys on the wheel profile for them to count as separate
#: contacts [m]: closer valleys lie under one contact patch (its lateral semi-axis is 3-7 mm),
#: where two Hertz ellipses would count the same overlap twice
MIN_SEPARATION = 1.0e-3
#: spread of the deepest point's wheel abscissa over a table cell's nodes beyond which they are
#: taken to lie on different valleys (uniform_cell) [m]
SWAP_SPREAD = 5.0e-3


@njit(refcount=False)
def _side_valley(cm, side, i1, direction, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """Coarse nodes of the deepest separate valley beside the global minimum at ``i1`` in
    ``direction`` (+1: larger u) and of the highest node (the ridge) between the two, or (-1, -1)."""
    n = cm.wheel_h.shape[0]
    stride = cm.coarse_stride
    ridge = -1.0e300
    iridge = -1
    best = 1.0e300
    ibest = -1
    ibest_ridge = -1
    j = i1 + direction * stride
    if not 0 <= j < n:
        return -1, -1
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
            ibest_ridge = iridge
        if g > ridge:
            ridge = g
            iridge = j
        g_prev = g
        g = g_next
        j = k
    return ibest, ibest_ridge


@njit(refcount=False)
def _ridge_online(cm, side, iridge, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """Ridge of the gap at coarse node ``iridge``: (gap, wheel abscissa) of the parabolic vertex
    through it and its two coarse neighbours (continuous in the pose where the ridge moves from
    one node to the next)."""
    n = cm.wheel_h.shape[0]
    stride = cm.coarse_stride
    gc = _coarse_gap(cm, side, iridge, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    uc = cm.wheel_u0 + iridge * cm.wheel_du
    if iridge - stride < 0 or iridge + stride > n - 1:
        return gc, uc
    gm = _coarse_gap(cm, side, iridge - stride, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    gp = _coarse_gap(cm, side, iridge + stride, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    den = gm - 2.0 * gc + gp
    if not den < 0.0:
        return gc, uc
    off = 0.5 * (gm - gp) / den
    off = min(max(off, -0.5), 0.5)
    return gc - 0.25 * (gm - gp) * off, uc + off * stride * cm.wheel_du


#: an empty slot
_NONE = (math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, CONTACT_OK)
#: no ridge (gap, wheel abscissa)
_NO_RIDGE = (math.nan, math.nan)


@njit(inline="always")
def separate(t):
    """True when slot point ``t`` (a separate valley: online_points and table_points keep only
    those) carries load of its own: it overlaps the rail (gap < 0) and lies inside the profiles
    (the multi-Hertzian rule: every separate valley of the gap is a Hertz contact with its own
    approach, also where the overlap regions of two valleys join)."""
    return t[0] < 0.0 and t[6] == CONTACT_OK


@njit(inline="always")
def approach_weight(g0, gk, ridge):
    """Factor on the normal approach of a separate point with gap ``gk`` (< 0, overlapping) whose
    valley is divided from the deepest one (gap ``g0`` <= ``gk``) by a ridge of gap ``ridge``.

    Where the ridge lies above the rail (ridge >= 0) the two overlap regions are apart: weight 1.
    Where it overlaps too, both valleys lie in one joined region; the weight is
    min(1, max(p_k / p_0, p_k / (-ridge))) with the prominences p = ridge - g of either valley
    above the ridge.  It is 0 when the valley is born (p_k = 0: its load grows from zero instead
    of entering with the full overlap), 1 when the regions part (ridge -> 0) and 1 when both
    valleys are equally deep (p_k = p_0), so that the force is continuous where the deepest point
    moves from one valley to the other and the roles of slot 0 and slot k swap.  A NaN ridge
    (none found between the points) gives weight 1, the plain multi-Hertzian rule.

    The prominences enter beyond the search's threshold, p - PROMINENCE: a valley that
    flattens out is dropped where its prominence falls to PROMINENCE (no longer a separate
    valley), and there its weight has reached 0 (with p_k / p_0 itself it could still be 0.15:
    an 8 kN step of the wheelset's vertical force on the default pair at |y| = 0.99 mm).  At
    equal depths the ratio stays 1, so the swap is unaffected.
    """
    if not ridge < 0.0:
        return 1.0
    pk = ridge - gk - PROMINENCE
    if not pk > 0.0:
        return 0.0
    p0 = ridge - g0 - PROMINENCE
    w = pk / (-ridge)
    if p0 > 0.0 and pk / p0 > w:
        w = pk / p0
    return min(w, 1.0)


@njit(refcount=False)
def online_points(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """The three slots of :func:`search_points` as tuples (those of ``_search``; gap NaN where
    a slot is empty) and the ridges (gap, wheel abscissa) between slot 0 and slots 1, 2 (NaN
    where empty): (t0, t1, t2, q1, q2)."""
    yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp = _frame(cm, side, y, z, phi, psi, rail_y, rail_z,
                                                                  rail_phi)
    i1 = _coarse_min(cm, side, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    t0 = _refine(cm, side, i1, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    t1 = _NONE
    t2 = _NONE
    q1 = _NO_RIDGE
    q2 = _NO_RIDGE
    for slot in range(1, 3):
        direction = -1 if slot == 1 else 1
        j, jr = _side_valley(cm, side, i1, direction, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        if j < 0:
            continue
        t = _refine(cm, side, j, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        # a valley that refines onto (or next to) the primary point is the same contact
        if abs(t[1] - t0[1]) < MIN_SEPARATION:
            continue
        q = _ridge_online(cm, side, jr, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        if slot == 1:
            t1 = t
            q1 = q
        else:
            t2 = t
            q2 = q
    return t0, t1, t2, q1, q2


@njit(refcount=False)
def uniform_cell(cm, side, y, z, phi, rail_y, rail_z, rail_phi):
    """True when each further slot is held by all four nodes of the pose's table cell or by
    none.  Only then does every slot carry one valley across the cell.  Where a valley forms or
    vanishes between the nodes, or the deepest point moves to another valley (whose former slot
    then empties, while the former deepest point takes the slot on its side or vanishes), the
    pattern of held slots differs between the nodes, and interpolating the slots would lose a
    point (past such a swap the former deepest valley is in slot 0 at one node and in no slot at
    the next).  A valley can also cross the whole cell between its nodes (its two-point strip
    runs obliquely through the shift-roll plane: 2 mrad of roll moves the default pair's swap by
    0.5 mm of shift, 2.5 cells), with no further slot held at any node; then the nodes' deepest
    points lie on different valleys, far apart on the wheel.  The deepest point of one valley
    moves along a coned tread by several mm per mm of shift, so only a spread above
    SWAP_SPREAD counts (on the multi-point tables of the default and the 1353 mm pairs, within
    6 mm of shift and 10 mrad of roll, it is below 4 mm in 97-99 % of the cells whose slots
    agree and 6-15 mm in nearly all the others, the swaps)."""
    s, i, j, _, _, _ = _cell(cm, side, y, z, phi, rail_y, rail_z, rail_phi)
    u00, u10, u01, u11 = _corners(cm.table, s, 1, i, j)
    if max(max(u00, u10), max(u01, u11)) - min(min(u00, u10), min(u01, u11)) >= SWAP_SPREAD:
        return False
    for slot in range(1, MAX_POINTS):
        u00, u10, u01, u11 = _corners(cm.table, s, TABLE_SLOT_FIELDS * slot + 1, i, j)
        held = int(math.isfinite(u00)) + int(math.isfinite(u10)) + int(math.isfinite(u01)) + int(math.isfinite(u11))
        if held != 0 and held != 4:
            return False
    return True


#: least distance between two valleys' abscissae among a cell's nodes for them to count as
#: different valleys when the nodes' valleys are matched (matched_cell_points) [m]
MATCH_GAP = 2.0e-3


@njit(inline="always")
def _node_value(tab, s, i, j, e, field):
    """Field ``field`` of slot ``e % 3`` at node ``e // 3`` (0-3: 00, 10, 01, 11) of cell (i, j)."""
    k = e // MAX_POINTS
    return tab[s, TABLE_SLOT_FIELDS * (e % MAX_POINTS) + field, i + (k & 1), j + (k >> 1)]


@njit(inline="always")
def _set_corner(k, u, c0, c1, c2, c3):
    """Corner ``k`` of (c0, c1, c2, c3) set to ``u``; ``clash`` when it was set already."""
    clash = False
    if k == 0:
        clash = math.isfinite(c0)
        c0 = u
    elif k == 1:
        clash = math.isfinite(c1)
        c1 = u
    elif k == 2:
        clash = math.isfinite(c2)
        c2 = u
    else:
        clash = math.isfinite(c3)
        c3 = u
    return c0, c1, c2, c3, clash


@njit(inline="always")
def _ridge_candidate(tab, s, i, j, k, lo, hi):
    """A ridge abscissa stored at node ``k`` of cell (i, j) between ``lo`` and ``hi``, or NaN."""
    for slot in range(1, MAX_POINTS):
        ur = _node_value(tab, s, i, j, MAX_POINTS * k + slot, 3)
        if lo < ur < hi:
            return ur
    return math.nan


@njit(refcount=False)
def matched_cell_points(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """The slots of :func:`table_points` in a cell whose nodes do not hold the same valleys in
    the same slots: a valley forms or vanishes inside the cell, or the deepest point moves from
    one valley to another (such as the tread and the gauge-side tread of the default pair near
    the centred position).  The nodes' valleys are matched by wheel abscissa (in ascending
    order, a new valley wherever consecutive abscissae are MATCH_GAP or more apart); each valley
    is read from the table by the nodes that hold it (:func:`slot_from_corners`), the deepest
    at the pose is slot 0, and the deepest other one on either side takes that side's slot (as
    :func:`online_points` keeps them).  The ridge between slot 0 and a further point starts from
    the highest of the nodes' ridge candidates between the two and their midpoint and is refined
    to its maximum (:func:`ridge_from_corners`): the prominences above it set the approach
    weights, and the candidates of nodes that held the valleys in other slots lie farther from
    it.  A valley that has vanished at the pose shows no prominence above that ridge, so its
    approach weight is 0.

    Returns ``(ok, t0, t1, t2, q1, q2)``; ``ok`` is False (and the caller searches online) where
    the matching is ambiguous: a node with two abscissae in one valley, a valley spreading over
    SWAP_SPREAD or more across the nodes, or more than MAX_POINTS valleys."""
    s, i, j, fx, fy, status = _cell(cm, side, y, z, phi, rail_y, rail_z, rail_phi)
    tab = cm.table
    n_entries = 4 * MAX_POINTS
    taken = 0  # bit e: entry e (node e // 3, slot e % 3) placed
    ta = _NONE
    tb = _NONE
    tc = _NONE
    n_valleys = 0
    c0 = c1 = c2 = c3 = math.nan
    first = math.nan
    prev = math.nan
    while True:
        # the smallest abscissa not yet placed (selection over at most 12 entries)
        e_min = -1
        u_min = math.inf
        for e in range(n_entries):
            if taken & (1 << e):
                continue
            u = _node_value(tab, s, i, j, e, 1)
            if math.isfinite(u) and u < u_min:
                u_min = u
                e_min = e
        if e_min >= 0 and math.isfinite(prev) and u_min - prev < MATCH_GAP:
            taken |= 1 << e_min
            c0, c1, c2, c3, clash = _set_corner(e_min // MAX_POINTS, u_min, c0, c1, c2, c3)
            if clash or u_min - first >= SWAP_SPREAD:
                return False, _NONE, _NONE, _NONE, _NO_RIDGE, _NO_RIDGE
            prev = u_min
            continue
        if math.isfinite(prev):  # a valley is complete: read it
            if n_valleys == MAX_POINTS:
                return False, _NONE, _NONE, _NONE, _NO_RIDGE, _NO_RIDGE
            t = slot_from_corners(cm, side, c0, c1, c2, c3, fx, fy, status, y, z, phi, psi, rail_y, rail_z,
                                  rail_phi)
            if n_valleys == 0:
                ta = t
            elif n_valleys == 1:
                tb = t
            else:
                tc = t
            n_valleys += 1
        if e_min < 0:
            break
        taken |= 1 << e_min
        c0 = c1 = c2 = c3 = math.nan
        c0, c1, c2, c3, _ = _set_corner(e_min // MAX_POINTS, u_min, c0, c1, c2, c3)
        first = u_min
        prev = u_min
    # the deepest valley at the pose, then the deepest other one on either side of it
    t0 = ta
    if tb[0] < t0[0] or not math.isfinite(t0[0]):
        t0 = tb
    if tc[0] < t0[0] or not math.isfinite(t0[0]):
        t0 = tc
    if not math.isfinite(t0[0]):
        return False, _NONE, _NONE, _NONE, _NO_RIDGE, _NO_RIDGE
    t1 = _NONE
    t2 = _NONE
    for v in range(3):
        t = ta if v == 0 else (tb if v == 1 else tc)
        if not math.isfinite(t[0]) or abs(t[1] - t0[1]) < MIN_SEPARATION:
            continue
        if t[1] < t0[1]:
            if not t[0] >= t1[0]:
                t1 = t
        elif not t[0] >= t2[0]:
            t2 = t
    q1 = _NO_RIDGE
    q2 = _NO_RIDGE
    for slot in range(1, 3):
        t = t1 if slot == 1 else t2
        if not separate(t):
            continue
        lo = min(t0[1], t[1])
        hi = max(t0[1], t[1])
        q = ridge_from_corners(cm, side, _ridge_candidate(tab, s, i, j, 0, lo, hi),
                               _ridge_candidate(tab, s, i, j, 1, lo, hi), _ridge_candidate(tab, s, i, j, 2, lo, hi),
                               _ridge_candidate(tab, s, i, j, 3, lo, hi), fx, fy, t0[1], t[1], y, z, phi, psi,
                               rail_y, rail_z, rail_phi, slot > 0)  # refine True, not as a literal (table_ridge)
        if slot == 1:
            q1 = q
        else:
            q2 = q
    return True, t0, t1, t2, q1, q2


@njit(refcount=False)
def table_points(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """The three slots and two ridges from the contact table (slot 0 exactly ``_table``'s point),
    as :func:`online_points`; a ridge is evaluated only for a slot that overlaps the rail.  In a
    cell whose nodes do not hold the same valleys in the same slots (:func:`uniform_cell`) it is
    :func:`matched_cell_points` (the nodes' valleys matched by abscissa), and the online search
    at the actual pose where that matching is ambiguous."""
    if not uniform_cell(cm, side, y, z, phi, rail_y, rail_z, rail_phi):
        ok, t0, t1, t2, q1, q2 = matched_cell_points(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi)
        if ok:
            return t0, t1, t2, q1, q2
        return online_points(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi)
    t0 = table_slot(cm, side, 0, y, z, phi, psi, rail_y, rail_z, rail_phi)
    t1 = table_slot(cm, side, 1, y, z, phi, psi, rail_y, rail_z, rail_phi)
    t2 = table_slot(cm, side, 2, y, z, phi, psi, rail_y, rail_z, rail_phi)
    q1 = _NO_RIDGE
    q2 = _NO_RIDGE
    if abs(t1[1] - t0[1]) < MIN_SEPARATION:
        t1 = _NONE
    elif separate(t1):
        q1 = table_ridge(cm, side, 1, t0[1], t1[1], y, z, phi, psi, rail_y, rail_z, rail_phi)
    if abs(t2[1] - t0[1]) < MIN_SEPARATION:
        t2 = _NONE
    elif separate(t2):
        q2 = table_ridge(cm, side, 2, t0[1], t2[1], y, z, phi, psi, rail_y, rail_z, rail_phi)
    return t0, t1, t2, q1, q2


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
    t0, t1, t2, _, _ = online_points(cm, side, y, z, phi, psi, rail_row[0], rail_row[1], rail_row[2])
    _put(out, 0, t0)
    _put(out, 1, t1)
    _put(out, 2, t2)
    return 1 + int(math.isfinite(t1[0])) + int(math.isfinite(t2[0]))


@njit
def fill_table(cm, shifts, rolls, table):
    """Fill the contact table: table[side, TABLE_SLOT_FIELDS * slot + field, i, j] for shift i and
    relative roll j, at zero yaw and nominal relative height.

    Fields per slot: 0 = vertical gap [m], 1 = wheel u, 2 = rail u [m], 3 = wheel u of the ridge
    between the slot's valley and slot 0's [m]; NaN where the slot is empty (slot 0 is always the
    deepest point, its ridge field NaN; slots 1, 2 the separate valleys).
    """
    for s in range(2):
        side = 1 if s == 0 else -1
        for i in range(shifts.shape[0]):
            for j in range(rolls.shape[0]):
                t0, t1, t2, q1, q2 = online_points(cm, side, shifts[i], 0.0, rolls[j], 0.0, 0.0, 0.0, 0.0)
                for slot in range(MAX_POINTS):
                    t = t0 if slot == 0 else (t1 if slot == 1 else t2)
                    f = TABLE_SLOT_FIELDS * slot
                    table[s, f, i, j] = t[0]
                    table[s, f + 1, i, j] = t[1]
                    table[s, f + 2, i, j] = t[2]
                    table[s, f + 3, i, j] = math.nan if slot == 0 else (q1[1] if slot == 1 else q2[1])


__all__ = ["MAX_POINTS", "MIN_SEPARATION", "PROMINENCE", "approach_weight", "fill_table", "online_points",
           "matched_cell_points", "search_points", "separate", "table_points", "uniform_cell"]
