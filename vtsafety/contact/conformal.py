"""The conformal flank patch: normal contact where the patch wraps around the gauge corner.

Hertz's theory takes the gap near the contact point as a paraboloid: the profiles' curvatures
are constant across the patch.  On the flange root and flank they are not.  The wheel's flank
and the rail's gauge corner run nearly parallel along an arc whose contact angle turns through
tens of degrees within a few millimetres (S1002 on CHN60 at 7 mm of shift: the vertical gap is
flat to 6 um from wheel abscissa -38.3 to -33.1 mm, a flank from 34 to 70 degrees), and the
deepest point of the vertical gap, where one Hertz ellipse is placed, jumps from one end of that
arc to the other within 0.05 mrad of roll: the wheel load and the roll moment jump with it, and
no force balance exists between (docs/wheel-rail-pairing.md).

:func:`flank_patch` treats such a point as a patch.  Its normal interpenetration along the
wheel profile is h(u) = -g(u) cos(gamma_r), the vertical gap g of each profile node times the
cosine of the rail's slope under it (the normal approach, as the Hertz point takes it).  From
the point a walk climbs h to a local maximum; the patch is the connected region around it where
h exceeds (1 - EPSILON) delta (the virtual penetration of Kik and Piotrowski's simplified
non-Hertzian model, Veh. Syst. Dyn. 46 (2008) 27-48), delta the largest h of that region, the
patch's approach.  The region ends at the ridges towards the wheel's other contact points; the
deepest point's patch takes the share 1 - w of the region beyond such a ridge, w the other
point's approach weight (vtsafety.contact.points.approach_weight), so that a valley born
inside the patch takes its part over gradually.  With the excess W = h - (1 - EPSILON) delta
over the arc length s,

* the resultant acts at the centroid u_c of W (the point where the contact angle, the rolling
  radius and the creepages are evaluated), and
* the lateral curvature half-sum is the one whose parabola h = delta - B s^2 has the same
  integral I of W: B_eq = EPSILON delta (4 EPSILON delta / (3 I))^2; along the rolling
  direction the wheel's curvature at u_c.

The Hertz ellipse of (delta, B_eq) then gives the force and the semi-axes for the creep law.
For a paraboloid gap this is Hertz's own ellipse (u_c at the deepest point of the normal
interpenetration, B_eq = B, to the quadrature error: on a cone penetrating a circular head the
exact approach, centroid and curvature to 1.4e-4, 0.5 um and 1.1e-3,
tests/test_contact_conformal.py); where the gap is not one, delta, u_c and B_eq are integrals
over the region and vary continuously with the pose, also where the deepest point of the
vertical gap jumps along the arc.  The interpenetration is sampled every PATCH_STEP and taken
as linear between the samples.

The patch applies from a contact angle (measured on the rail profile, towards the flange) of
:data:`ANGLE_START` on and fully from :data:`ANGLE_FULL`, blended in between
(:func:`conformal_share`): the tread, where Hertz holds, keeps its Hertz point, bit for bit, at
no cost.
"""

from __future__ import annotations

import math

from vtsafety._jit import njit
from vtsafety.contact.geometry import _frame, _gap_at, _hermite, _lin, _trace

#: contact angle (rail profile, towards the flange) from which the patch enters [rad]: above every
#: tread contact of the shipped pairs and below the flange root's (S1002 on CHN60 at 1360 and
#: 1353 mm, loaded sweeps over +-10 mm: at most 7.0 degrees on the tread, from 18.1 degrees on
#: the flange root)
ANGLE_START = math.radians(10.0)
#: contact angle from which the point is the patch alone [rad]
ANGLE_FULL = math.radians(16.0)
#: virtual penetration: the patch is where the interpenetration exceeds (1 - EPSILON) of its
#: maximum; 1/2 gives a circular Hertz patch's radius exactly (a^2 = R delta), the value the
#: equivalent curvature is calibrated on (Kik and Piotrowski use 0.55)
EPSILON = 0.5
#: spacing of the nodes on which the patch samples the interpenetration [m] (every second node
#: of the 0.05 mm profile grid; between them W is integrated as linear: on the closed form of
#: tests/test_contact_conformal.py the equivalent curvature is then within 0.11 %)
PATCH_STEP = 1.0e-4
#: longest walk of the patch, each way [sampled nodes]
MAX_NODES = 600


@njit(inline="always")
def conformal_share(angle):
    """Share of the patch in a point at contact angle ``angle`` [rad] (rail profile, towards the
    flange): 0 up to ANGLE_START, 1 from ANGLE_FULL, a smoothstep between (continuous, with a
    continuous slope)."""
    if not angle > ANGLE_START:
        return 0.0
    if angle >= ANGLE_FULL:
        return 1.0
    t = (angle - ANGLE_START) / (ANGLE_FULL - ANGLE_START)
    return t * t * (3.0 - 2.0 * t)


@njit(inline="always")
def _node_penetration(cm, side, i, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """Normal interpenetration at wheel node ``i``: minus the vertical gap times the cosine of
    the rail slope under it (< 0 apart; -1 m beside the rail head)."""
    u = cm.wheel_u0 + i * cm.wheel_du
    px, py, pz = _trace(cm, side, u, cm.wheel_h[i], cm.wheel_dh[i], yc, zc, cphi, sphi, cpsi, spsi, rr)
    g, ur, inside = _gap_at(cm, side, py, pz, ry, rz, crp, srp)
    if not inside:
        return -1.0
    s = _lin(cm.rail_u0, cm.rail_du, cm.rail_dz, ur)
    return -g / math.sqrt(1.0 + s * s)


# The walks are compiled once and called, not inlined: inlined six times (with the evaluation of
# the gap inlined in each) the patch took 60 s to compile.
@njit(refcount=False)
def _penetration(cm, side, i, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """:func:`_node_penetration` as a call (for the few evaluations outside the walks)."""
    return _node_penetration(cm, side, i, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)


@njit(inline="always")
def _piece(u1, w1, u2, w2, length):
    """Integrals (int W+ ds, int W+ u ds) over one piece of the walk, W linear from w1 at u1 to
    w2 at u2, ``length`` the piece's arc length: the positive part only (exact for linear W, so
    a node crossing the level changes nothing abruptly)."""
    if w1 >= 0.0 and w2 >= 0.0:
        return 0.5 * length * (w1 + w2), length * (w1 * (2.0 * u1 + u2) + w2 * (u1 + 2.0 * u2)) / 6.0
    if w1 >= 0.0 and w1 > w2:
        t = w1 / (w1 - w2)
        uc = u1 + t * (u2 - u1)
        return 0.5 * t * length * w1, t * length * w1 * (2.0 * u1 + uc) / 6.0
    if w2 >= 0.0 and w2 > w1:
        t = w2 / (w2 - w1)
        uc = u2 - t * (u2 - u1)
        return 0.5 * t * length * w2, t * length * w2 * (uc + 2.0 * u2) / 6.0
    return 0.0, 0.0


@njit(refcount=False)
def _walk(cm, side, i, stride, direction, ridge, level, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """(int W ds, int W u ds, ok, w_max, j_max, j_end) from node ``i`` in ``direction`` over
    every ``stride``-th node, W = h - level linear between the nodes, until W falls to zero or
    the walk reaches the wheel abscissa ``ridge`` (NaN: none; the piece up to it counts); ``ok``
    False where it ran off the profile; the largest W met and its node; the last node."""
    n = cm.wheel_h.shape[0]
    has_ridge = ridge == ridge
    sw = 0.0
    swu = 0.0
    ua = cm.wheel_u0 + i * cm.wheel_du
    wa = _node_penetration(cm, side, i, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp) - level
    qa = math.sqrt(1.0 + cm.wheel_dh[i] * cm.wheel_dh[i])
    w_max = wa
    j_max = i
    j = i
    for _ in range(MAX_NODES):
        j += direction * stride
        if j < 0 or j > n - 1:
            return sw, swu, False, w_max, j_max, j - direction * stride
        ub = cm.wheel_u0 + j * cm.wheel_du
        wb = _node_penetration(cm, side, j, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp) - level
        qb = math.sqrt(1.0 + cm.wheel_dh[j] * cm.wheel_dh[j])
        length = abs(ub - ua) * 0.5 * (qa + qb)
        if has_ridge and (ub - ridge) * direction > 0.0:
            t = (ridge - ua) / (ub - ua)
            a, b = _piece(ua, wa, ridge, wa + t * (wb - wa), t * length)
            return sw + a, swu + b, True, w_max, j_max, j
        a, b = _piece(ua, wa, ub, wb, length)
        sw += a
        swu += b
        if wb > w_max:
            w_max = wb
            j_max = j
        if not wb > 0.0:
            break
        ua = ub
        wa = wb
        qa = qb
    return sw, swu, True, w_max, j_max, j


@njit(refcount=False)
def _beyond(cm, side, v, stride, direction, ridge, level, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """(int W ds, int W u ds) of the region beyond ``ridge`` (``direction``: the side it lies on)
    that holds the other point, at wheel abscissa ``v``: walked from the ridge outwards until W
    falls to zero, and, where that ends short of the point, from the point both ways until W
    falls to zero (towards the ridge it then stops where the first walk did, at the latest: the
    regions above the level on either side of a stretch below it).  So the walks cover what
    lies above the level near the ridge (where the vertical gap's ridge is no minimum of the
    normal interpenetration, as on a conformal flank) and around the other point, not the
    stretch between."""
    n = cm.wheel_h.shape[0]
    unit = cm.wheel_du * stride
    k = (ridge - cm.wheel_u0) / unit
    j_out = (int(math.floor(k)) if direction < 0 else int(math.ceil(k))) * stride
    j_in = j_out - direction * stride
    if j_out < 0 or j_out > n - 1 or j_in < 0 or j_in > n - 1:
        return 0.0, 0.0
    u_in = cm.wheel_u0 + j_in * cm.wheel_du
    u_out = cm.wheel_u0 + j_out * cm.wheel_du
    w_in = _penetration(cm, side, j_in, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp) - level
    w_out = _penetration(cm, side, j_out, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp) - level
    q_in = math.sqrt(1.0 + cm.wheel_dh[j_in] * cm.wheel_dh[j_in])
    q_out = math.sqrt(1.0 + cm.wheel_dh[j_out] * cm.wheel_dh[j_out])
    t = (ridge - u_in) / (u_out - u_in) if u_out != u_in else 1.0
    w_r = w_in + t * (w_out - w_in)
    sw, swu = _piece(ridge, w_r, u_out, w_out, abs(u_out - ridge) * 0.5 * (q_in + q_out))
    j_end = j_out
    if w_out > 0.0:
        a, b, _, _, _, j_end = _walk(cm, side, j_out, stride, direction, math.nan, level, yc, zc, cphi, sphi, cpsi,
                                     spsi, rr, ry, rz, crp, srp)
        sw += a
        swu += b
    u_end = cm.wheel_u0 + j_end * cm.wheel_du
    if not v == v or (v - u_end) * direction <= 0.0:
        return sw, swu  # the walk from the ridge has passed the point (or there is none)
    kv = int(round((v - cm.wheel_u0) / unit)) * stride
    if (kv - j_end) * direction <= 0 or kv < 0 or kv > n - 1:
        return sw, swu
    a1, b1, _, _, _, _ = _walk(cm, side, kv, stride, -direction, math.nan, level, yc, zc, cphi, sphi, cpsi, spsi, rr,
                               ry, rz, crp, srp)
    a2, b2, _, _, _, _ = _walk(cm, side, kv, stride, direction, math.nan, level, yc, zc, cphi, sphi, cpsi, spsi, rr,
                               ry, rz, crp, srp)
    return sw + a1 + a2, swu + b1 + b2


@njit(refcount=False)
def flank_patch(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi, uw, u_lo, f_lo, v_lo, u_hi, f_hi, v_hi):
    """The patch around the contact point at wheel abscissa ``uw``.

    ``u_lo``, ``u_hi``: the ridges to the wheel's other points on either side (NaN: none), and
    ``v_lo``, ``v_hi`` those points' wheel abscissae; the patch takes the shares ``f_lo``,
    ``f_hi`` of their regions beyond the ridges (the deepest point: 1 - the other point's
    approach weight, so that a valley born inside the patch takes its region over gradually
    (vtsafety.contact.points.approach_weight) instead of cutting it off; a further point: 0,
    its region ends at the ridge).  The interpenetration is sampled every :data:`PATCH_STEP`
    of wheel abscissa, on nodes fixed on the profile (so that the sums move continuously with
    the pose).

    Returns ``(delta, u_c, b_eq, ok)``: the approach [m], the centroid's wheel abscissa [m], the
    equivalent lateral curvature half-sum [1/m]; ``ok`` False where the point does not overlap
    the rail or its own region runs off the profiles (the caller keeps the Hertz point).
    """
    yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp = _frame(cm, side, y, z, phi, psi, rail_y, rail_z,
                                                                  rail_phi)
    n = cm.wheel_h.shape[0]
    stride = max(1, int(round(PATCH_STEP / cm.wheel_du)))
    # the nodes of the own region: between the ridges, one stride inside the profile
    i_lo = stride
    i_hi = ((n - 1) // stride - 1) * stride
    if u_lo == u_lo:
        i_lo = max(i_lo, (int(math.floor((u_lo - cm.wheel_u0) / (cm.wheel_du * stride))) + 1) * stride)
    if u_hi == u_hi:
        i_hi = min(i_hi, (int(math.ceil((u_hi - cm.wheel_u0) / (cm.wheel_du * stride))) - 1) * stride)
    if i_hi < i_lo:
        return 0.0, uw, 0.0, False
    i = int(round((uw - cm.wheel_u0) / (cm.wheel_du * stride))) * stride
    i = min(max(i, i_lo), i_hi)
    delta = 0.0
    level = 0.0
    sw = swu = 0.0
    for _ in range(4):
        # climb the interpenetration to its local maximum inside the own region
        h = _penetration(cm, side, i, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        hm = _penetration(cm, side, i - stride, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        hp = _penetration(cm, side, i + stride, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        step = stride if (hp > h and hp >= hm and i < i_hi) else (-stride if (hm > h and i > i_lo) else 0)
        for _ in range(MAX_NODES):
            if step == 0:
                break
            j = i + step
            if not i_lo <= j <= i_hi:
                break
            hn = _penetration(cm, side, j + step, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
            if step > 0:
                hm, h, hp = h, hp, hn
            else:
                hp, h, hm = h, hm, hn
            i = j
            if not (hp > h if step > 0 else hm > h):
                break
        # the maximum: the parabolic vertex through the node and its neighbours
        delta = h
        den = hm - 2.0 * h + hp
        if den < 0.0:
            delta = h - 0.125 * (hp - hm) * (hp - hm) / den
        if not delta > 0.0:
            return 0.0, uw, 0.0, False
        level = (1.0 - EPSILON) * delta
        # both ways in a loop, the direction a value computed at run time: a constant argument
        # would be compiled once per value (tests/test_kernel_specialisation.py)
        sw = swu = 0.0
        w_lo = w_hi = -1.0
        j_lo = j_hi = i
        for k in range(2):
            direction = 2 * k - 1
            a, b, ok, w_k, j_k, _ = _walk(cm, side, i, stride, direction, u_lo if k == 0 else u_hi, level, yc, zc, cphi,
                                          sphi, cpsi, spsi, rr, ry, rz, crp, srp)
            if not ok:
                return 0.0, uw, 0.0, False
            sw += a
            swu += b
            if k == 0:
                w_lo, j_lo = w_k, j_k
            else:
                w_hi, j_hi = w_k, j_k
        # the patch's approach is the largest interpenetration of its region, not the nearest
        # local maximum: where the region holds two, the climb from the point may reach either
        # as the pose changes (and the approach would jump between them)
        if w_lo > h - level and w_lo >= w_hi:
            i = j_lo
        elif w_hi > h - level:
            i = j_hi
        else:
            break
    for k in range(2):
        ridge = u_lo if k == 0 else u_hi
        v = v_lo if k == 0 else v_hi
        f = f_lo if k == 0 else f_hi
        if ridge == ridge and f > 0.0:
            a, b = _beyond(cm, side, v, stride, 2 * k - 1, ridge, level, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp,
                           srp)
            sw += f * a
            swu += f * b
    if not sw > 0.0:
        return 0.0, uw, 0.0, False
    q = 4.0 * EPSILON * delta / (3.0 * sw)
    return delta, swu / sw, EPSILON * delta * q * q, True


@njit(inline="always")
def patch_point(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi, u):
    """Gap, rail abscissa and trace point (px, py, pz) at wheel abscissa ``u``."""
    yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp = _frame(cm, side, y, z, phi, psi, rail_y, rail_z,
                                                                  rail_phi)
    h, _ = _hermite(cm.wheel_u0, cm.wheel_du, cm.wheel_h, cm.wheel_dh, u)
    dh = _lin(cm.wheel_u0, cm.wheel_du, cm.wheel_dh, u)
    px, py, pz = _trace(cm, side, u, h, dh, yc, zc, cphi, sphi, cpsi, spsi, rr)
    g, ur, inside = _gap_at(cm, side, py, pz, ry, rz, crp, srp)
    return g, ur, px, py, pz, inside
