"""numba kernels: normal and tangential contact and the wheelset forces, over every contact point.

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

Forces
------
Rail-to-wheel force F = N n + Fx x + Fy t with n = (0, -sin alpha, cos alpha) (pointing from the
rail into the wheel), t = (0, cos alpha, sin alpha), alpha the inclination of the common tangent in
the track frame (alpha = delta on the left, -delta on the right, delta the usual contact angle,
positive towards the flange).  This is eqs. 34 and 40-41 written with vectors.  Creep forces are
zero when V < ``V_CREEP_MIN`` (quasi-static use; the creepages are undefined at V = 0).

Contact search: :mod:`vtsafety.contact.geometry` (single point) and :mod:`vtsafety.contact.points`
(every separate point).
"""

from __future__ import annotations

import math

from vtsafety._jit import njit
from vtsafety.contact.conformal import conformal_share, flank_patch, patch_point
from vtsafety.contact.creep import CREEP_KALKER, kalker_fit_t, kalker_lookup_t, she_factor
from vtsafety.contact.geometry import (CONTACT_LIFT, CONTACT_OK, CONTACT_RANGE, GEOMETRY_ONLINE, GEOMETRY_TABLE,
                                       N_SEARCH, NO_RAIL_GAP, S_GAP, S_PX, S_PY, S_PZ, S_STATUS, S_UR, S_UW,
                                       TABLE_REFINE_STEP, TABLE_SLOT_FIELDS, _hermite, _lin, _locate, _search, _table,
                                       search_wheel)
from vtsafety.contact.hertz import NORMAL_HERTZ, hertz_fit_solve, hertz_spline_solve
from vtsafety.contact.points import _NO_RIDGE, _NONE, approach_weight, fill_table, online_points, separate, table_points

V_CREEP_MIN = 1.0e-3  # below this forward speed creep forces are set to zero [m/s]
MIN_CURV_RATIO = 1.0e-2  # the lateral curvature sum is floored at this fraction of the rolling one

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
DIAG_WEIGHT = 25  # factor on the normal approach (vtsafety.contact.points.approach_weight; 1: full)
DIAG_CONFORMAL = 26  # share of the conformal flank patch in the point (vtsafety.contact.conformal; 0: Hertz)
#: columns per contact point; the first block is the deepest point's, except that DIAG_P, DIAG_Q
#: and DIAG_INCONTACT of the first block are the wheel's totals over all its points
N_POINT_DIAG = 27
#: the separate points of slots 1 and 2 (vtsafety.contact.points): the same columns, each
#: point's own, from DIAG_SECONDARY + (slot - 1) * N_POINT_DIAG; zero where no such point touches
DIAG_SECONDARY = N_POINT_DIAG
DIAG_NPOINTS = 3 * N_POINT_DIAG  # number of the wheel's points in contact
N_DIAG = DIAG_NPOINTS + 1

@njit(refcount=False)
def _point(cm, side, ws, rail_row, speed, gap, uw, ur, px, py, pz, weight, u_lo, f_lo, v_lo, u_hi, f_hi, v_hi, o,
           out_ws, out_rail_row, out_diag_row):
    """Forces of one contact point with its normal approach scaled by ``weight``: adds its load
    to ``out_ws`` and ``out_rail_row``, writes its diagnostics from column ``o`` (0: the wheel's
    deepest point, which also sets the rail row's contact position and its geometry columns even
    when lifted).  True when it touches.

    On the flange root and flank (contact angle above conformal.ANGLE_START) the point becomes
    the conformal patch of its valley, blended with the Hertz point up to conformal.ANGLE_FULL:
    position, approach and lateral curvature move from the point's to the patch's.  ``u_lo``,
    ``u_hi`` are the ridges to the wheel's other points (NaN: none), ``v_lo``, ``v_hi`` those
    points' wheel abscissae and ``f_lo``, ``f_hi`` the shares of their regions that the patch
    takes (vtsafety.contact.conformal.flank_patch)."""
    y = ws[0]
    z = ws[1]
    phi = ws[2]
    psi = ws[3]
    dzr = _lin(cm.rail_u0, cm.rail_du, cm.rail_dz, ur)
    alpha_loc = math.atan(side * dzr)
    share = 0.0
    if cm.conformal != 0:
        share = conformal_share(side * alpha_loc)
    approach_patch = 0.0
    b_eq = 0.0
    if share > 0.0:
        delta_p, u_c, b_eq, ok = flank_patch(cm, side, y, z, phi, psi, rail_row[0], rail_row[1], rail_row[2], uw,
                                             u_lo, f_lo, v_lo, u_hi, f_hi, v_hi)
        if ok:
            approach_h = -gap * math.cos(alpha_loc)
            approach_patch = approach_h + share * (delta_p - approach_h)
            uw = uw + share * (u_c - uw)
            gap, ur, px, py, pz, _ = patch_point(cm, side, y, z, phi, psi, rail_row[0], rail_row[1], rail_row[2],
                                                 uw)
            dzr = _lin(cm.rail_u0, cm.rail_du, cm.rail_dz, ur)
            alpha_loc = math.atan(side * dzr)
        else:
            share = 0.0
    # profile quantities at the contact
    h, _ = _hermite(cm.wheel_u0, cm.wheel_du, cm.wheel_h, cm.wheel_dh, uw)
    dh = _lin(cm.wheel_u0, cm.wheel_du, cm.wheel_dh, uw)
    d2h = _lin(cm.wheel_u0, cm.wheel_du, cm.wheel_d2h, uw)
    d2zr = _lin(cm.rail_u0, cm.rail_du, cm.rail_d2z, ur)
    alpha = alpha_loc + rail_row[2]
    r_roll = cm.r0 + h
    # q^1.5 as q sqrt(q): the same to round-off, two square roots instead of two calls of pow
    # (22.8-22.9 against 23.2-23.3 us per step of a paper sample)
    qw = 1.0 + dh * dh
    qr = 1.0 + dzr * dzr
    curv_w = -d2h / (qw * math.sqrt(qw))
    curv_r = -d2zr / (qr * math.sqrt(qr))
    ry = side * cm.rail_y0 + rail_row[0]
    rz = rail_row[1]
    out_diag_row[o + DIAG_DELTA] = side * alpha
    out_diag_row[o + DIAG_R] = r_roll
    out_diag_row[o + DIAG_YW] = uw
    out_diag_row[o + DIAG_YR] = ur
    out_diag_row[o + DIAG_GAP] = gap
    out_diag_row[o + DIAG_CURV_W] = curv_w
    out_diag_row[o + DIAG_CURV_R] = curv_r
    out_diag_row[o + DIAG_X] = px
    out_diag_row[o + DIAG_WEIGHT] = weight
    out_diag_row[o + DIAG_CONFORMAL] = share
    if o == 0:
        out_rail_row[0] = 0.0
        out_rail_row[1] = 0.0
        out_rail_row[2] = 0.0
        out_rail_row[3] = py - ry
    if share > 0.0:
        approach = approach_patch * weight
    else:
        approach = -gap * math.cos(alpha_loc) * weight
    if approach <= 0.0:
        return False
    # normal contact: curvature half-sums along x (rolling) and y (lateral)
    cos_g = 1.0 / math.sqrt(1.0 + dh * dh)
    curv_x = 0.5 * cos_g / r_roll
    curv_y = 0.5 * (curv_w + curv_r)
    if share > 0.0:
        curv_y = curv_y + share * (b_eq - curv_y)
    if curv_y < MIN_CURV_RATIO * curv_x:
        curv_y = MIN_CURV_RATIO * curv_x
    if curv_x <= curv_y:
        ca, cb, long_x = curv_x, curv_y, True
    else:
        ca, cb, long_x = curv_y, curv_x, False
    if cm.normal_model == NORMAL_HERTZ:
        normal, ha, hb = hertz_spline_solve(ca, cb, approach, cm.e_star, cm.hertz_tables)
    else:
        normal, ha, hb = hertz_fit_solve(ca, cb, approach, cm.e_star, cm.hertz_tables)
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
    out_rail_row[0] += -fwy
    out_rail_row[1] += -fwz
    out_rail_row[2] += (py - scy) * (-fwz) - (pz - scz) * (-fwy)
    out_diag_row[o + DIAG_N] = normal
    out_diag_row[o + DIAG_P] = fwz
    out_diag_row[o + DIAG_Q] = fwy
    out_diag_row[o + DIAG_PEN] = approach
    out_diag_row[o + DIAG_XI_X] = xi_x
    out_diag_row[o + DIAG_XI_Y] = xi_y
    out_diag_row[o + DIAG_XI_SP] = xi_sp
    out_diag_row[o + DIAG_A] = sa
    out_diag_row[o + DIAG_B] = sb
    out_diag_row[o + DIAG_INCONTACT] = 1.0
    out_diag_row[o + DIAG_FX] = fx
    out_diag_row[o + DIAG_FY] = fy
    out_diag_row[o + DIAG_MZ] = mz
    out_diag_row[o + DIAG_F11] = f11
    out_diag_row[o + DIAG_F22] = f22
    out_diag_row[o + DIAG_F23] = f23
    out_diag_row[o + DIAG_F33] = f33
    return True


@njit(refcount=False)
def _one_wheel(cm, side, ws, rail_row, speed, out_ws, out_rail_row, out_diag_row):
    """Contact of one wheel over all its points: fills its diagnostics and rail row, adds its
    load to ``out_ws``."""
    y = ws[0]
    z = ws[1]
    phi = ws[2]
    psi = ws[3]
    for k in range(out_diag_row.shape[0]):
        out_diag_row[k] = 0.0
    if not cm.multi_point:
        if cm.geometry_mode == GEOMETRY_TABLE:
            t0 = _table(cm, side, y, z, phi, psi, rail_row[0], rail_row[1], rail_row[2])
        else:
            t0 = _search(cm, side, y, z, phi, psi, rail_row[0], rail_row[1], rail_row[2])
        t1 = _NONE
        t2 = _NONE
        q1 = _NO_RIDGE
        q2 = _NO_RIDGE
    elif cm.geometry_mode == GEOMETRY_TABLE:
        t0, t1, t2, q1, q2 = table_points(cm, side, y, z, phi, psi, rail_row[0], rail_row[1], rail_row[2])
    else:
        t0, t1, t2, q1, q2 = online_points(cm, side, y, z, phi, psi, rail_row[0], rail_row[1], rail_row[2])
    status = t0[6]
    # the separate points' approach weights; a conformal patch of the deepest point takes the
    # rest of each one's region beyond the ridge (conformal.flank_patch)
    w1 = approach_weight(t0[0], t1[0], q1[0]) if separate(t1) else 0.0
    w2 = approach_weight(t0[0], t2[0], q2[0]) if separate(t2) else 0.0
    # the deepest point's columns start at 0, passed as a value: a literal 0 would compile _point
    # a second time, for that constant (about 2 s of a first run), with no faster step for it
    o0 = 0 * N_POINT_DIAG
    touching = _point(cm, side, ws, rail_row, speed, t0[0], t0[1], t0[2], t0[3], t0[4], t0[5], 1.0, q1[1], 1.0 - w1,
                      t1[1], q2[1], 1.0 - w2, t2[1], o0, out_ws, out_rail_row, out_diag_row)
    if not touching:
        # the deepest point does not touch: no other does
        if status == CONTACT_OK:
            status = CONTACT_LIFT
        return status
    n = 1
    for slot in range(1, 3):
        t = t1 if slot == 1 else t2
        if not separate(t):
            continue  # an empty slot, a valley not overlapping or at a profile edge
        q = q1 if slot == 1 else q2
        weight = w1 if slot == 1 else w2
        o = DIAG_SECONDARY + (slot - 1) * N_POINT_DIAG
        # a further point's patch ends at the ridge towards the deepest one
        u_lo = math.nan if slot == 1 else q[1]
        u_hi = q[1] if slot == 1 else math.nan
        if _point(cm, side, ws, rail_row, speed, t[0], t[1], t[2], t[3], t[4], t[5], weight, u_lo, 0.0, math.nan, u_hi,
                  0.0, math.nan, o, out_ws, out_rail_row, out_diag_row):
            out_diag_row[DIAG_P] += out_diag_row[o + DIAG_P]
            out_diag_row[DIAG_Q] += out_diag_row[o + DIAG_Q]
            n += 1
    out_diag_row[DIAG_NPOINTS] = n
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
    # the wheels in a loop, their side a value computed at run time: numba types a constant
    # argument as a literal and compiles the whole contact once per side for _one_wheel(cm, 1, ...)
    # and _one_wheel(cm, -1, ...) (twice the compile time of the step kernel)
    status = CONTACT_OK
    for w in range(2):
        st = _one_wheel(cm, 1 - 2 * w, ws, rail[w], speed, out_ws, out_rail[w], out_diag[w])
        if st == CONTACT_RANGE or (st == CONTACT_LIFT and status == CONTACT_OK):
            status = st
    return status


__all__ = [  # the geometry's names are re-exported: the contact's kernels import from here
    "CONTACT_LIFT", "CONTACT_OK", "CONTACT_RANGE", "DIAG_CONFORMAL", "DIAG_NPOINTS", "DIAG_SECONDARY", "DIAG_WEIGHT",
    "GEOMETRY_ONLINE", "GEOMETRY_TABLE", "MIN_CURV_RATIO", "NO_RAIL_GAP", "N_DIAG", "N_POINT_DIAG", "N_SEARCH", "S_GAP", "S_PX", "S_PY",
    "S_PZ", "S_STATUS", "S_UR", "S_UW", "TABLE_REFINE_STEP", "TABLE_SLOT_FIELDS", "V_CREEP_MIN", "_locate",
    "_search", "_table", "fill_table", "search_wheel", "wheelset_contact",
]
