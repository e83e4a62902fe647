"""numba kernels: contact search, normal and tangential contact, wheelset forces.

Frame and state conventions (track frame: x forward, y left, z up)
-------------------------------------------------------------------
``ws`` float64[9] = [y, z, phi, psi, y_dot, z_dot, phi_dot, psi_dot, beta_dot] of the wheelset
centre: lateral and vertical displacement from the nominal centred position [m], roll about +x
(positive lifts the left wheel) and yaw about +z [rad], their rates [m/s, rad/s], and the
perturbation of the spin rate about the axle [rad/s]; the spin is Omega = V/r0 + beta_dot.
Wheelset orientation R = Rz(psi) Rx(phi); axle direction a = (-sin psi cos phi, cos psi cos phi,
sin phi).

``rail`` float64[2, 6], row 0 left, row 1 right = [y, z, phi, y_dot, z_dot, phi_dot] of the rail
head reference point (elastic displacement plus irregularity): the cross-section is translated by
(y, z) and rotated by phi about +x around that point.  A caller whose rail model uses the shear
centre (y_s, z_s, phi) passes y = y_s - h_sc sin(phi) ~ y_s - h_sc phi, z = z_s (+ h_sc(1 - cos phi)).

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

Forces
------
Rail-to-wheel force F = N n + Fx x + Fy t with n = (0, -sin alpha, cos alpha) (pointing from the
rail into the wheel), t = (0, cos alpha, sin alpha), alpha the inclination of the common tangent in
the track frame (alpha = delta on the left, -delta on the right, delta the usual contact angle,
positive towards the flange).  This is eqs. 34 and 40-41 written with vectors.  Creep forces are
zero when V < ``V_CREEP_MIN`` (quasi-static use; the creepages are undefined at V = 0).
"""

from __future__ import annotations

import math

from vtsafety._jit import njit
from vtsafety.contact.creep import CREEP_KALKER, kalker_fit_t, kalker_lookup_t, she_factor
from vtsafety.contact.hertz import NORMAL_HERTZ, hertz_fit_solve, hertz_solve

CONTACT_OK = 0
CONTACT_LIFT = 1  # at least one wheel off its rail (its forces are zero); not an error
CONTACT_RANGE = 2  # a contact point at the edge of a profile or outside the table

# contact-geometry paths (ContactModel.geometry_mode; by name in vtsafety.contact.model.GEOMETRY_MODES)
GEOMETRY_ONLINE = 0  # the search every call
GEOMETRY_TABLE = 1  # the precomputed table's candidates, refined

V_CREEP_MIN = 1.0e-3  # below this forward speed creep forces are set to zero [m/s]
NO_RAIL_GAP = 1.0  # vertical gap returned where the trace point lies beside the rail head [m]
MIN_CURV_RATIO = 1.0e-2
TABLE_REFINE_STEP = 2.0e-4  # half-width of the parabolic refinement of the table path [m]  # lateral curvature sum is floored at this fraction of the rolling one

# columns of out_diag
DIAG_N = 0  # normal force [N]
DIAG_P = 1  # vertical force of rail on wheel, track frame (wheel load) [N]
DIAG_Q = 2  # lateral force of rail on wheel, track frame y [N]
DIAG_DELTA = 3  # contact angle, positive towards the flange [rad]
DIAG_R = 4  # rolling radius [m]
DIAG_YW = 5  # contact position on the wheel profile (u, field side +) [m]
DIAG_YR = 6  # contact position on the rail profile (u, field side +) [m]
DIAG_PEN = 7  # normal approach (penetration), > 0 in contact [m]
DIAG_XI_X = 8  # longitudinal creepage [-]
DIAG_XI_Y = 9  # lateral creepage [-]
DIAG_XI_SP = 10  # spin creepage [1/m]
DIAG_A = 11  # contact semi-axis along the rolling direction [m]
DIAG_B = 12  # lateral contact semi-axis [m]
DIAG_INCONTACT = 13  # 1 in contact, 0 lifted
DIAG_GAP = 14  # signed vertical gap (< 0 overlapping) [m]
DIAG_FX = 15  # longitudinal creep force on the wheel, contact frame, saturated [N]
DIAG_FY = 16  # lateral creep force on the wheel, contact frame, saturated [N]
DIAG_MZ = 17  # spin creep moment on the wheel [N m]
DIAG_F11 = 18  # Kalker coefficient f11 [N]
DIAG_F22 = 19  # f22 [N]
DIAG_F23 = 20  # f23 [N m]
DIAG_F33 = 21  # f33 [N m^2]
DIAG_CURV_W = 22  # lateral curvature of the wheel profile at the contact (convex +) [1/m]
DIAG_CURV_R = 23  # lateral curvature of the rail profile at the contact (convex +) [1/m]
DIAG_X = 24  # longitudinal position of the contact point (yaw lead) [m]
N_DIAG = 25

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


@njit(refcount=False)
def _search(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """Online contact search for one wheel; tuple (gap, u_w, u_r, px, py, pz, status).

    See :func:`search_wheel` for the arguments (the rail row unpacked).
    """
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    rr = math.sqrt(cpsi * cpsi + sphi * sphi * spsi * spsi)
    yc = y
    zc = cm.z0 + z
    ry = side * cm.rail_y0 + rail_y
    rz = rail_z
    crp = math.cos(rail_phi)
    srp = math.sin(rail_phi)
    n = cm.wheel_h.shape[0]
    stride = cm.coarse_stride
    # global coarse scan
    best = 1.0e300
    ibest = 0
    i = 0
    while i < n:
        u = cm.wheel_u0 + i * cm.wheel_du
        px, py, pz = _trace(cm, side, u, cm.wheel_h[i], cm.wheel_dh[i], yc, zc, cphi, sphi, cpsi, spsi, rr)
        g, ur, inside = _gap_at(cm, side, py, pz, ry, rz, crp, srp)
        if g < best:
            best = g
            ibest = i
        i += stride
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


@njit
def fill_table(cm, shifts, rolls, table):
    """Fill the contact table: table[side, field, i, j] for shift i and relative roll j.

    Fields: 0 = vertical gap at nominal relative height [m], 1 = wheel u, 2 = rail u [m].
    """
    for s in range(2):
        side = 1 if s == 0 else -1
        for i in range(shifts.shape[0]):
            for j in range(rolls.shape[0]):
                t = _search(cm, side, shifts[i], 0.0, rolls[j], 0.0, 0.0, 0.0, 0.0)
                table[s, 0, i, j] = t[0]
                table[s, 1, i, j] = t[1]
                table[s, 2, i, j] = t[2]


@njit(inline="always")
def _bilinear(tab, s, f, x0, dx, y0, dy, x, y):
    nx = tab.shape[2]
    ny = tab.shape[3]
    tx = (x - x0) / dx
    ty = (y - y0) / dy
    if tx < 0.0:
        tx = 0.0
    elif tx > nx - 1:
        tx = nx - 1.0
    if ty < 0.0:
        ty = 0.0
    elif ty > ny - 1:
        ty = ny - 1.0
    i = int(tx)
    j = int(ty)
    if i >= nx - 1:
        i = nx - 2
    if j >= ny - 1:
        j = ny - 2
    fx = tx - i
    fy = ty - j
    return ((1.0 - fx) * (1.0 - fy) * tab[s, f, i, j] + fx * (1.0 - fy) * tab[s, f, i + 1, j]
            + (1.0 - fx) * fy * tab[s, f, i, j + 1] + fx * fy * tab[s, f, i + 1, j + 1])


@njit(inline="always")
def _candidate(cm, side, u, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    h, _ = _hermite(cm.wheel_u0, cm.wheel_du, cm.wheel_h, cm.wheel_dh, u)
    dh = _lin(cm.wheel_u0, cm.wheel_du, cm.wheel_dh, u)
    px, py, pz = _trace(cm, side, u, h, dh, yc, zc, cphi, sphi, cpsi, spsi, rr)
    g, ur, inside = _gap_at(cm, side, py, pz, ry, rz, crp, srp)
    return g, ur, px, py, pz, inside


@njit(refcount=False)
def _table(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi):
    """Table fast path of :func:`_search` (same arguments and results).

    The table gives candidate wheel abscissae (the bilinear interpolate and the four surrounding
    nodes); the gap is evaluated exactly at each candidate with the actual yaw and rail position
    and the smallest one is the contact.  The gap is stationary at the contact point, so an
    error du in the candidate costs only (1/2) g'' du^2, and a contact-point jump inside a table
    cell is resolved by the corner on the active branch.
    """
    ry = side * cm.rail_y0 + rail_y
    rz = rail_z
    crp = math.cos(rail_phi)
    srp = math.sin(rail_phi)
    # wheelset centre relative to the rail head point, in the rail frame
    dy = y - ry
    dz = cm.z0 + z - rz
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
    fx = tx - i
    fy = ty - j
    tab = cm.table
    u00 = tab[s, 1, i, j]
    u10 = tab[s, 1, i + 1, j]
    u01 = tab[s, 1, i, j + 1]
    u11 = tab[s, 1, i + 1, j + 1]
    ubl = (1.0 - fx) * (1.0 - fy) * u00 + fx * (1.0 - fy) * u10 + (1.0 - fx) * fy * u01 + fx * fy * u11
    cphi = math.cos(phi)
    sphi = math.sin(phi)
    cpsi = math.cos(psi)
    spsi = math.sin(psi)
    rr = math.sqrt(cpsi * cpsi + sphi * sphi * spsi * spsi)
    yc = y
    zc = cm.z0 + z
    best_g, best_ur, best_px, best_py, best_pz, inside = _candidate(
        cm, side, ubl, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    best_u = ubl
    for k in range(4):
        if k == 0:
            uc = u00
        elif k == 1:
            uc = u10
        elif k == 2:
            uc = u01
        else:
            uc = u11
        g, ur, px, py, pz, ins = _candidate(cm, side, uc, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        if g < best_g:
            best_g, best_ur, best_px, best_py, best_pz, inside, best_u = g, ur, px, py, pz, ins, uc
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


@njit(refcount=False)
def _one_wheel(cm, side, ws, rail_row, speed, out_ws, out_rail_row, out_diag_row):
    """Contact of one wheel: fills its diagnostics and rail row, adds its load to ``out_ws``."""
    y = ws[0]
    z = ws[1]
    phi = ws[2]
    psi = ws[3]
    gap, uw, ur, px, py, pz, status = _locate(cm, side, y, z, phi, psi, rail_row[0], rail_row[1], rail_row[2])
    for k in range(out_diag_row.shape[0]):
        out_diag_row[k] = 0.0
    # profile quantities at the contact
    h, _ = _hermite(cm.wheel_u0, cm.wheel_du, cm.wheel_h, cm.wheel_dh, uw)
    dh = _lin(cm.wheel_u0, cm.wheel_du, cm.wheel_dh, uw)
    d2h = _lin(cm.wheel_u0, cm.wheel_du, cm.wheel_d2h, uw)
    dzr = _lin(cm.rail_u0, cm.rail_du, cm.rail_dz, ur)
    d2zr = _lin(cm.rail_u0, cm.rail_du, cm.rail_d2z, ur)
    alpha_loc = math.atan(side * dzr)
    alpha = alpha_loc + rail_row[2]
    r_roll = cm.r0 + h
    curv_w = -d2h / (1.0 + dh * dh) ** 1.5
    curv_r = -d2zr / (1.0 + dzr * dzr) ** 1.5
    ry = side * cm.rail_y0 + rail_row[0]
    rz = rail_row[1]
    out_diag_row[DIAG_DELTA] = side * alpha
    out_diag_row[DIAG_R] = r_roll
    out_diag_row[DIAG_YW] = uw
    out_diag_row[DIAG_YR] = ur
    out_diag_row[DIAG_GAP] = gap
    out_diag_row[DIAG_CURV_W] = curv_w
    out_diag_row[DIAG_CURV_R] = curv_r
    out_diag_row[DIAG_X] = px
    out_rail_row[0] = 0.0
    out_rail_row[1] = 0.0
    out_rail_row[2] = 0.0
    out_rail_row[3] = py - ry
    approach = -gap * math.cos(alpha_loc)
    if approach <= 0.0:
        if status == CONTACT_OK:
            status = CONTACT_LIFT
        return status
    # normal contact: curvature half-sums along x (rolling) and y (lateral)
    cos_g = 1.0 / math.sqrt(1.0 + dh * dh)
    curv_x = 0.5 * cos_g / r_roll
    curv_y = 0.5 * (curv_w + curv_r)
    if curv_y < MIN_CURV_RATIO * curv_x:
        curv_y = MIN_CURV_RATIO * curv_x
    if curv_x <= curv_y:
        ca, cb, long_x = curv_x, curv_y, True
    else:
        ca, cb, long_x = curv_y, curv_x, False
    if cm.normal_model == NORMAL_HERTZ:
        normal, ha, hb = hertz_solve(ca, cb, approach, cm.e_star)
    else:
        normal, ha, hb = hertz_fit_solve(ca, cb, approach, cm.e_star, cm.hertz_coeffs)
    if long_x:
        sa, sb = ha, hb
    else:
        sa, sb = hb, ha
    sn = math.sin(alpha)
    cs = math.cos(alpha)
    # unit vectors: t = (0, cs, sn), n = (0, -sn, cs)
    fx = 0.0
    fy = 0.0
    mz = 0.0
    xi_x = 0.0
    xi_y = 0.0
    xi_sp = 0.0
    f11 = 0.0
    f22 = 0.0
    f23 = 0.0
    f33 = 0.0
    c2 = sa * sb
    c1 = math.sqrt(c2)
    if cm.creep_model == CREEP_KALKER:
        k11, k22, k23, k33 = kalker_lookup_t(cm.kalker_x0, cm.kalker_dx, cm.kalker_values, sa / sb)
    else:
        k11, k22, k23, k33 = kalker_fit_t(sa / sb, cm.nu)
    f11 = cm.g_mod * c2 * k11  # eq. 38
    f22 = cm.g_mod * c2 * k22
    f23 = cm.g_mod * c2 * c1 * k23
    f33 = cm.g_mod * c2 * c2 * k33
    if speed >= V_CREEP_MIN:
        cphi = math.cos(phi)
        sphi = math.sin(phi)
        cpsi = math.cos(psi)
        spsi = math.sin(psi)
        omega = speed / cm.r0 + ws[8]
        ax = -spsi * cphi
        ay = cpsi * cphi
        az = sphi
        wx = ws[6] * cpsi + omega * ax
        wy = ws[6] * spsi + omega * ay
        wz = ws[7] + omega * az
        rx = px
        ryc = py - y
        rzc = pz - (cm.z0 + z)
        vx = speed + wy * rzc - wz * ryc
        vy = ws[4] + wz * rx - wx * rzc
        vz = ws[5] + wx * ryc - wy * rx
        # rail material point velocity
        vry = rail_row[3] - rail_row[5] * (pz - rz)
        vrz = rail_row[4] + rail_row[5] * (py - ry)
        dvx = vx
        dvy = vy - vry
        dvz = vz - vrz
        xi_x = dvx / speed
        xi_y = (dvy * cs + dvz * sn) / speed
        xi_sp = (wy * (-sn) + wz * cs) / speed  # the rail's roll rate has no normal component
        fx = -f11 * xi_x  # eq. 37
        fy = -f22 * xi_y - f23 * xi_sp
        mz = f23 * xi_y - f33 * xi_sp
        fr = math.sqrt(fx * fx + fy * fy)
        alpha_she = she_factor(fr, cm.mu * normal)  # eqs. 35-36
        fx *= alpha_she
        fy *= alpha_she
        mz *= alpha_she
    # rail-to-wheel force in the track frame
    fwx = fx
    fwy = -normal * sn + fy * cs
    fwz = normal * cs + fy * sn
    rx = px
    ryc = py - y
    rzc = pz - (cm.z0 + z)
    out_ws[0] += fwx
    out_ws[1] += fwy
    out_ws[2] += fwz
    out_ws[3] += ryc * fwz - rzc * fwy
    out_ws[4] += rzc * fwx - rx * fwz - mz * sn
    out_ws[5] += rx * fwy - ryc * fwx + mz * cs
    # wheel-to-rail force and torsion about the shear centre (eq. 24)
    crp = math.cos(rail_row[2])
    srp = math.sin(rail_row[2])
    hsc = cm.shear_centre_depth
    ly = side * hsc * math.sin(cm.cant)
    lz = -hsc * math.cos(cm.cant)
    scy = ry + ly * crp - lz * srp
    scz = rz + ly * srp + lz * crp
    out_rail_row[0] = -fwy
    out_rail_row[1] = -fwz
    out_rail_row[2] = (py - scy) * (-fwz) - (pz - scz) * (-fwy)
    out_diag_row[DIAG_N] = normal
    out_diag_row[DIAG_P] = fwz
    out_diag_row[DIAG_Q] = fwy
    out_diag_row[DIAG_PEN] = approach
    out_diag_row[DIAG_XI_X] = xi_x
    out_diag_row[DIAG_XI_Y] = xi_y
    out_diag_row[DIAG_XI_SP] = xi_sp
    out_diag_row[DIAG_A] = sa
    out_diag_row[DIAG_B] = sb
    out_diag_row[DIAG_INCONTACT] = 1.0
    out_diag_row[DIAG_FX] = fx
    out_diag_row[DIAG_FY] = fy
    out_diag_row[DIAG_MZ] = mz
    out_diag_row[DIAG_F11] = f11
    out_diag_row[DIAG_F22] = f22
    out_diag_row[DIAG_F23] = f23
    out_diag_row[DIAG_F33] = f33
    return status


@njit(refcount=False)
def wheelset_contact(cm, ws, rail, speed, out_ws, out_rail, out_diag):
    """Wheel-rail contact forces of one wheelset on its two rails.

    Parameters
    ----------
    cm : ContactModel
    ws : float64[9]
        [y, z, phi, psi, y_dot, z_dot, phi_dot, psi_dot, beta_dot] of the wheelset centre.
    rail : float64[2, 6]
        Rows left/right: [y, z, phi, y_dot, z_dot, phi_dot] of the rail head reference point.
    speed : float
        Forward speed V [m/s]; below ``V_CREEP_MIN`` the creep forces are zero.
    out_ws : float64[6]
        <- [Fx, Fy, Fz, Mx, My, Mz] of both rails on the wheelset, about its centre, track
        frame [N, N m].
    out_rail : float64[2, 4]
        <- per rail [Fy, Fz, Mx, e]: force of the wheel on the rail [N], torsional moment about
        the rail's shear centre [N m] (eq. 24), lateral position of the contact point from the
        rail head reference point, track y [m].
    out_diag : float64[2, N_DIAG]
        <- per wheel the ``DIAG_*`` columns.

    Returns
    -------
    int
        ``CONTACT_OK``, ``CONTACT_LIFT`` (a wheel off its rail) or ``CONTACT_RANGE`` (a contact
        point at a profile edge or outside the table; forces still computed at the clamped
        point).  No allocation.
    """
    for k in range(6):
        out_ws[k] = 0.0
    st_l = _one_wheel(cm, 1, ws, rail[0], speed, out_ws, out_rail[0], out_diag[0])
    st_r = _one_wheel(cm, -1, ws, rail[1], speed, out_ws, out_rail[1], out_diag[1])
    if st_l == CONTACT_RANGE or st_r == CONTACT_RANGE:
        return CONTACT_RANGE
    if st_l == CONTACT_LIFT or st_r == CONTACT_LIFT:
        return CONTACT_LIFT
    return CONTACT_OK
