"""numba kernels of the contact geometry: where each wheel touches its rail.

Frames and the wheelset/rail state vectors as in :mod:`vtsafety.contact.kernel`.

Contact search (paper eqs. 42-44)
---------------------------------
For every wheel profile abscissa u the contact trace point is the point of the wheel circle at u
whose surface normal is perpendicular to the rail (x): with r(s) the radius along the axle and
r' = dr/ds, e_r = cos(theta) d + sin(theta) t, d = lowest radial direction, t = (cos psi, sin psi, 0),
the condition e_r . x = r' a . x gives theta = beta + asin(-r' sin psi cos phi / R),
R = sqrt(cos^2 psi + sin^2 phi sin^2 psi), tan beta = sin phi sin psi / cos psi.  The trace is
transformed into the rail's cross-section frame; the contact point minimises the vertical distance
between the trace and the rail profile (global coarse scan, local fine scan, parabolic vertex).
The normal approach is the vertical overlap times the cosine of the common tangent angle.

The table fast path stores the result of the same search at zero yaw against the relative
lateral shift and roll of wheelset and rail; the vertical gap is linear in the relative height.
Yaw enters the table path through the trace point (moment arms, creepages) but not the gap
(second order in yaw).
"""

from __future__ import annotations

import math

from vtsafety._jit import njit

CONTACT_OK = 0
CONTACT_LIFT = 1  # at least one wheel off its rail (its forces are zero); not an error
CONTACT_RANGE = 2  # a contact point at the edge of a profile or outside the table

# contact-geometry paths (ContactModel.geometry_mode; by name in vtsafety.contact.model.GEOMETRY_MODES)
GEOMETRY_ONLINE = 0  # the search every call
GEOMETRY_TABLE = 1  # the precomputed table's candidates, refined

NO_RAIL_GAP = 1.0  # vertical gap returned where the trace point lies beside the rail head [m]
TABLE_REFINE_STEP = 2.0e-4  # half-width of the parabolic refinement of the table path [m]
#: table fields per contact slot (vtsafety.contact.points.fill_table): gap, wheel u, rail u, ridge u
TABLE_SLOT_FIELDS = 4

# res[] of search_wheel
S_GAP = 0
S_UW = 1
S_UR = 2
S_PX = 3
S_PY = 4
S_PZ = 5
S_STATUS = 6
N_SEARCH = 7


@njit(inline="always")
def _lin(u0, du, arr, u):
    n = arr.shape[0]
    t = (u - u0) / du
    if t <= 0.0:
        return arr[0]
    if t >= n - 1:
        return arr[n - 1]
    i = int(t)
    f = t - i
    return arr[i] + f * (arr[i + 1] - arr[i])


@njit(inline="always")
def _hermite(u0, du, z, dz, u):
    """Cubic Hermite value of (z, dz) at u; returns (value, inside)."""
    n = z.shape[0]
    t = (u - u0) / du
    if t < 0.0 or t > n - 1:
        return NO_RAIL_GAP, False
    i = int(t)
    if i >= n - 1:
        i = n - 2
    f = t - i
    f2 = f * f
    f3 = f2 * f
    h00 = 2.0 * f3 - 3.0 * f2 + 1.0
    h10 = f3 - 2.0 * f2 + f
    h01 = -2.0 * f3 + 3.0 * f2
    h11 = f3 - f2
    return h00 * z[i] + h10 * du * dz[i] + h01 * z[i + 1] + h11 * du * dz[i + 1], True


@njit(inline="always")
def _trace(cm, side, u, h, dh, yc, zc, cphi, sphi, cpsi, spsi, rr):
    """Contact trace point (x, y, z) of the wheel circle at profile abscissa u (eq. 42)."""
    s = side * (cm.b + u)
    r = cm.r0 + h
    rp = side * dh
    if spsi == 0.0:
        ct = 1.0
        st = 0.0
    else:
        sb = sphi * spsi / rr
        cb = cpsi / rr
        q = -rp * spsi * cphi / rr
        if q > 1.0:
            q = 1.0
        elif q < -1.0:
            q = -1.0
        cg = math.sqrt(1.0 - q * q)
        st = sb * cg + cb * q
        ct = cb * cg - sb * q
    px = -s * spsi * cphi + r * (-ct * sphi * spsi + st * cpsi)
    py = yc + s * cpsi * cphi + r * (ct * sphi * cpsi + st * spsi)
    pz = zc + s * sphi - r * ct * cphi
    return px, py, pz


@njit(inline="always")
def _gap_at(cm, side, py, pz, ry, rz, crp, srp):
    """Vertical gap (rail frame) of the trace point and its rail abscissa u_r."""
    dy = py - ry
    dz = pz - rz
    qy = dy * crp + dz * srp
    qz = -dy * srp + dz * crp
    ur = side * qy
    zr, inside = _hermite(cm.rail_u0, cm.rail_du, cm.rail_z, cm.rail_dz, ur)
    if not inside:
        return NO_RAIL_GAP, ur, False
    return qz - zr, ur, True


@njit(inline="always")
def _frame(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """The wheel's and rail's pose as the trace and gap functions take it:
    (yc, zc, cos phi, sin phi, cos psi, sin psi, rr, rail y, rail z, cos rail roll, sin rail roll)."""
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    rr = math.sqrt(cpsi * cpsi + sphi * sphi * spsi * spsi)
    return (y, cm.z0 + z, cphi, sphi, cpsi, spsi, rr, side * cm.rail_y0 + rail_y, rail_z, math.cos(rail_phi),
            math.sin(rail_phi))


@njit(inline="always")
def _coarse_gap(cm, side, i, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """Vertical gap at wheel profile node ``i``."""
    u = cm.wheel_u0 + i * cm.wheel_du
    px, py, pz = _trace(cm, side, u, cm.wheel_h[i], cm.wheel_dh[i], yc, zc, cphi, sphi, cpsi, spsi, rr)
    g, ur, inside = _gap_at(cm, side, py, pz, ry, rz, crp, srp)
    return g


@njit(refcount=False)
def _coarse_min(cm, side, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """Node of the smallest gap on the coarse grid (every ``coarse_stride``-th profile node)."""
    n = cm.wheel_h.shape[0]
    best = 1.0e300
    ibest = 0
    i = 0
    while i < n:
        g = _coarse_gap(cm, side, i, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        if g < best:
            best = g
            ibest = i
        i += cm.coarse_stride
    return ibest


@njit(refcount=False)
def _search(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """Online contact search for one wheel; tuple (gap, u_w, u_r, px, py, pz, status).

    See :func:`search_wheel` for the arguments (the rail row unpacked).
    """
    yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp = _frame(cm, side, y, z, phi, psi, rail_y, rail_z,
                                                                  rail_phi)
    ibest = _coarse_min(cm, side, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    return _refine(cm, side, ibest, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)


@njit(refcount=False)
def _refine(cm, side, ibest, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """The contact point near coarse node ``ibest``: fine scan over +-one coarse stride, then the
    parabolic vertex; tuple (gap, u_w, u_r, px, py, pz, status)."""
    n = cm.wheel_h.shape[0]
    stride = cm.coarse_stride
    # fine scan around the coarse minimum
    lo = ibest - stride
    hi = ibest + stride
    if lo < 0:
        lo = 0
    if hi > n - 1:
        hi = n - 1
    best = 1.0e300
    jbest = lo
    for j in range(lo, hi + 1):
        u = cm.wheel_u0 + j * cm.wheel_du
        px, py, pz = _trace(cm, side, u, cm.wheel_h[j], cm.wheel_dh[j], yc, zc, cphi, sphi, cpsi, spsi, rr)
        g, ur, inside = _gap_at(cm, side, py, pz, ry, rz, crp, srp)
        if g < best:
            best = g
            jbest = j
    status = CONTACT_OK
    u_best = cm.wheel_u0 + jbest * cm.wheel_du
    if jbest == 0 or jbest == n - 1:
        status = CONTACT_RANGE
    else:
        # parabolic vertex through the three nodes around the minimum
        gm = 0.0
        gp = 0.0
        for k in range(2):
            jj = jbest - 1 + 2 * k
            u = cm.wheel_u0 + jj * cm.wheel_du
            px, py, pz = _trace(cm, side, u, cm.wheel_h[jj], cm.wheel_dh[jj], yc, zc, cphi, sphi, cpsi, spsi, rr)
            g, ur, inside = _gap_at(cm, side, py, pz, ry, rz, crp, srp)
            if k == 0:
                gm = g
            else:
                gp = g
        den = gm - 2.0 * best + gp
        if den > 0.0:
            off = 0.5 * (gm - gp) / den
            if off > 0.5:
                off = 0.5
            elif off < -0.5:
                off = -0.5
            u_best = u_best + off * cm.wheel_du
    h, _ = _hermite(cm.wheel_u0, cm.wheel_du, cm.wheel_h, cm.wheel_dh, u_best)
    dh = _lin(cm.wheel_u0, cm.wheel_du, cm.wheel_dh, u_best)
    px, py, pz = _trace(cm, side, u_best, h, dh, yc, zc, cphi, sphi, cpsi, spsi, rr)
    g, ur, inside = _gap_at(cm, side, py, pz, ry, rz, crp, srp)
    if not inside:
        status = CONTACT_RANGE
    return g, u_best, ur, px, py, pz, status


@njit(refcount=False)
def search_wheel(cm, side, y, z, phi, psi, rail_row, res):
    """Online contact search for one wheel.

    Parameters
    ----------
    cm : ContactModel
    side : int
        +1 left wheel/rail, -1 right.
    y, z, phi, psi : float
        Wheelset lateral and vertical displacement [m], roll and yaw [rad].
    rail_row : float64[>=3]
        [y, z, phi] of this rail's head reference point [m, m, rad].
    res : float64[N_SEARCH]
        Filled with S_GAP (vertical gap in the rail frame, < 0 overlapping) [m], S_UW, S_UR
        (profile abscissae) [m], S_PX, S_PY, S_PZ (contact point, track frame) [m], S_STATUS.
    """
    t = _search(cm, side, y, z, phi, psi, rail_row[0], rail_row[1], rail_row[2])
    res[S_GAP] = t[0]
    res[S_UW] = t[1]
    res[S_UR] = t[2]
    res[S_PX] = t[3]
    res[S_PY] = t[4]
    res[S_PZ] = t[5]
    res[S_STATUS] = t[6]


@njit(inline="always")
def _candidate(cm, side, u, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    h, _ = _hermite(cm.wheel_u0, cm.wheel_du, cm.wheel_h, cm.wheel_dh, u)
    dh = _lin(cm.wheel_u0, cm.wheel_du, cm.wheel_dh, u)
    px, py, pz = _trace(cm, side, u, h, dh, yc, zc, cphi, sphi, cpsi, spsi, rr)
    g, ur, inside = _gap_at(cm, side, py, pz, ry, rz, crp, srp)
    return g, ur, px, py, pz, inside


@njit(inline="always")
def _table(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """Table fast path of :func:`_search` (same arguments and results): slot 0 of :func:`table_slot`."""
    return table_slot(cm, side, 0, y, z, phi, psi, rail_y, rail_z, rail_phi)


@njit(refcount=False)
def _cell(cm, side, y, z, phi, rail_y, rail_z, rail_phi):
    """Table cell of a pose: (side index, shift node i, roll node j, fractions fx, fy, status);
    ``CONTACT_RANGE`` (and the clamped cell) outside the table."""
    ry = side * cm.rail_y0 + rail_y
    crp = math.cos(rail_phi)
    srp = math.sin(rail_phi)
    # wheelset centre relative to the rail head point, in the rail frame
    dy = y - ry
    dz = cm.z0 + z - rail_z
    qy = dy * crp + dz * srp
    shift = qy + side * cm.rail_y0
    droll = phi - rail_phi
    s = 0 if side > 0 else 1
    status = CONTACT_OK
    nx = cm.table.shape[2]
    ny = cm.table.shape[3]
    tx = (shift - cm.tab_shift0) / cm.tab_dshift
    ty = (droll - cm.tab_roll0) / cm.tab_droll
    if tx < 0.0 or tx > nx - 1 or ty < 0.0 or ty > ny - 1:
        status = CONTACT_RANGE
    tx = min(max(tx, 0.0), nx - 1.0)
    ty = min(max(ty, 0.0), ny - 1.0)
    i = min(int(tx), nx - 2)
    j = min(int(ty), ny - 2)
    return s, i, j, tx - i, ty - j, status


@njit(inline="always")
def _corners(tab, s, f, i, j):
    """Field ``f`` of side ``s`` at the four nodes of table cell (i, j): (00, 10, 01, 11)."""
    return tab[s, f, i, j], tab[s, f, i + 1, j], tab[s, f, i, j + 1], tab[s, f, i + 1, j + 1]


@njit(inline="always")
def _corner(k, u00, u10, u01, u11):
    """Node ``k`` (0-3: 00, 10, 01, 11) of a cell's four values."""
    if k == 0:
        return u00
    if k == 1:
        return u10
    if k == 2:
        return u01
    return u11


@njit(inline="always")
def table_ridge(cm, side, slot, u0, uk, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """Ridge of the gap between the contact points at wheel abscissae ``u0`` (slot 0) and ``uk``
    (slot ``slot``) at the actual pose: (gap, wheel abscissa) of the highest of the table's
    ridge candidates (bilinear interpolate and the cell's nodes) lying between the two, and of
    the midpoint.  The gap is stationary at the ridge, so a candidate error du costs only
    (1/2) |g''| du^2 (a lower bound of the ridge)."""
    s, i, j, fx, fy, _ = _cell(cm, side, y, z, phi, rail_y, rail_z, rail_phi)
    u00, u10, u01, u11 = _corners(cm.table, s, TABLE_SLOT_FIELDS * slot + 3, i, j)
    # refine False, passed as an expression of the slot: a constant argument is typed as a literal
    # and compiles a reader of its own (see kernel.wheelset_contact)
    return ridge_from_corners(cm, side, u00, u10, u01, u11, fx, fy, u0, uk, y, z, phi, psi, rail_y, rail_z,
                              rail_phi, slot < 0)


@njit(refcount=False)
def ridge_from_corners(cm, side, u00, u10, u01, u11, fx, fy, u0, uk, y, z, phi, psi, rail_y, rail_z, rail_phi,
                       refine):
    """:func:`table_ridge` from the ridge candidates ``u00 .. u11`` of a cell's four nodes (NaN
    where a node has none) and the pose's fractions ``fx, fy`` in the cell; with ``refine`` the
    best candidate is then moved to the maximum by parabolic steps (kept between the two
    points), for cells whose nodes hold the valleys in different slots (their candidates lie
    farther from the ridge; vtsafety.contact.points.matched_cell_points)."""
    yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp = _frame(cm, side, y, z, phi, psi, rail_y, rail_z,
                                                                  rail_phi)
    lo = min(u0, uk)
    hi = max(u0, uk)
    ubest = 0.5 * (u0 + uk)
    gbest, _, _, _, _, _ = _candidate(cm, side, ubest, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    for k in range(5):
        if k == 0:
            uc = (1.0 - fx) * (1.0 - fy) * u00 + fx * (1.0 - fy) * u10 + (1.0 - fx) * fy * u01 + fx * fy * u11
        else:
            uc = _corner(k - 1, u00, u10, u01, u11)
        if not lo < uc < hi:  # also skips NaN (a node without the slot)
            continue
        g, _, _, _, _, _ = _candidate(cm, side, uc, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        if g > gbest:
            gbest = g
            ubest = uc
    if refine:  # parabolic steps towards the maximum, kept between the two points
        hstep = TABLE_REFINE_STEP
        for _ in range(4):
            gm, _, _, _, _, _ = _candidate(cm, side, ubest - hstep, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz,
                                           crp, srp)
            gp, _, _, _, _, _ = _candidate(cm, side, ubest + hstep, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz,
                                           crp, srp)
            den = gm - 2.0 * gbest + gp
            if not den < 0.0:
                break
            off = min(max(0.5 * (gm - gp) / den, -3.0), 3.0)
            uv = min(max(ubest + off * hstep, lo), hi)
            g, _, _, _, _, _ = _candidate(cm, side, uv, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
            if not g > gbest:
                break
            gbest = g
            ubest = uv
            if abs(off) < 1.0e-3:
                break
    return gbest, ubest


@njit(inline="always")
def table_slot(cm, side, slot, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """Contact point of table slot ``slot`` (0: the deepest point; 1, 2: the separate valleys of
    vtsafety.contact.points); the tuple of :func:`_search`, gap NaN where no node of the cell
    holds the slot.

    The table gives candidate wheel abscissae (the bilinear interpolate and the four surrounding
    nodes); the gap is evaluated exactly at each candidate with the actual yaw and rail position
    and the smallest one is the contact.  The gap is stationary at the contact point, so an
    error du in the candidate costs only (1/2) g'' du^2, and a contact-point jump inside a table
    cell is resolved by the corner on the active branch.
    """
    s, i, j, fx, fy, status = _cell(cm, side, y, z, phi, rail_y, rail_z, rail_phi)
    u00, u10, u01, u11 = _corners(cm.table, s, TABLE_SLOT_FIELDS * slot + 1, i, j)
    return slot_from_corners(cm, side, u00, u10, u01, u11, fx, fy, status, y, z, phi, psi, rail_y, rail_z,
                             rail_phi)


# The wrappers (_table, table_slot, table_ridge) are inlined and the readers are not: one call per
# read, as when table_slot held the reader's body (a call passes the model's some forty arrays);
# inlining the readers too doubled the compile time of the step kernel (BENCHMARKS.md).
@njit(refcount=False)
def slot_from_corners(cm, side, u00, u10, u01, u11, fx, fy, status, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """:func:`table_slot` from the wheel abscissae ``u00 .. u11`` of one valley at a cell's four
    nodes (NaN where a node does not hold it), the pose's fractions ``fx, fy`` in the cell and
    the cell's ``status``."""
    yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp = _frame(cm, side, y, z, phi, psi, rail_y, rail_z,
                                                                  rail_phi)
    if math.isfinite(u00) and math.isfinite(u10) and math.isfinite(u01) and math.isfinite(u11):
        ubl = (1.0 - fx) * (1.0 - fy) * u00 + fx * (1.0 - fy) * u10 + (1.0 - fx) * fy * u01 + fx * fy * u11
        best_g, best_ur, best_px, best_py, best_pz, inside = _candidate(
            cm, side, ubl, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        best_u = ubl
    else:  # a separate valley held by some nodes of the cell only: their candidates
        best_g, best_ur, best_px, best_py, best_pz, inside = 1.0e300, math.nan, math.nan, math.nan, math.nan, False
        best_u = math.nan
    for k in range(4):
        uc = _corner(k, u00, u10, u01, u11)
        if not math.isfinite(uc):
            continue
        g, ur, px, py, pz, ins = _candidate(cm, side, uc, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        if g < best_g:
            best_g, best_ur, best_px, best_py, best_pz, inside, best_u = g, ur, px, py, pz, ins, uc
    if not math.isfinite(best_u):
        return math.nan, math.nan, math.nan, math.nan, math.nan, math.nan, CONTACT_OK
    # parabolic refinement on the chosen branch (three evaluations per pass; the gap is flat where
    # the profiles are nearly conformal, so the vertex may lie a few steps away)
    hstep = TABLE_REFINE_STEP
    for _ in range(4):
        gm, urm, pxm, pym, pzm, insm = _candidate(cm, side, best_u - hstep, yc, zc, cphi, sphi, cpsi, spsi,
                                                  rr, ry, rz, crp, srp)
        gp, urp, pxp, pyp, pzp, insp = _candidate(cm, side, best_u + hstep, yc, zc, cphi, sphi, cpsi, spsi,
                                                  rr, ry, rz, crp, srp)
        den = gm - 2.0 * best_g + gp
        if not den > 0.0:
            break
        off = 0.5 * (gm - gp) / den
        if off > 3.0:
            off = 3.0
        elif off < -3.0:
            off = -3.0
        uv = best_u + off * hstep
        g, ur, px, py, pz, ins = _candidate(cm, side, uv, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        if not g < best_g:
            break
        best_g, best_ur, best_px, best_py, best_pz, inside, best_u = g, ur, px, py, pz, ins, uv
        if abs(off) < 1.0e-3:
            break
    if not inside:
        status = CONTACT_RANGE
    return best_g, best_u, best_ur, best_px, best_py, best_pz, status


@njit(refcount=False)
def _locate(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi):
    if cm.geometry_mode == GEOMETRY_TABLE:
        return _table(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi)
    return _search(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi)
