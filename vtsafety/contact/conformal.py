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
the point the walk climbs h to its local maximum delta, the patch's approach; the patch is the
connected region around that maximum where h exceeds (1 - EPSILON) delta (the virtual
penetration of Kik and Piotrowski's simplified non-Hertzian model, Veh. Syst. Dyn. 46 (2008)
27-48), bounded by the ridges towards the wheel's other contact points.  With the excess
W = h - (1 - EPSILON) delta over the arc length s,

* the resultant acts at the centroid u_c of W (the point where the contact angle, the rolling
  radius and the creepages are evaluated), and
* the lateral curvature half-sum is the one whose parabola h = delta - B s^2 has the same
  integral I of W: B_eq = EPSILON delta (4 EPSILON delta / (3 I))^2; along the rolling
  direction the wheel's curvature at u_c.

The Hertz ellipse of (delta, B_eq) then gives the force and the semi-axes for the creep law.
For a paraboloid gap this is Hertz's own solution (u_c at the vertex, B_eq = B, to the
quadrature error: tests/test_contact_conformal.py); where the gap is not one, delta, u_c and B_eq
are integrals over the region and vary continuously with the pose, also where the deepest point
of the vertical gap jumps along the arc.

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
#: longest walk of the patch, each way [profile nodes]
MAX_NODES = 1200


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
def _penetration(cm, side, i, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """Normal interpenetration at wheel node ``i``: minus the vertical gap times the cosine of
    the rail slope under it (< 0 apart; -1 m beside the rail head)."""
    u = cm.wheel_u0 + i * cm.wheel_du
    px, py, pz = _trace(cm, side, u, cm.wheel_h[i], cm.wheel_dh[i], yc, zc, cphi, sphi, cpsi, spsi, rr)
    g, ur, inside = _gap_at(cm, side, py, pz, ry, rz, crp, srp)
    if not inside:
        return -1.0
    s = _lin(cm.rail_u0, cm.rail_du, cm.rail_dz, ur)
    return -g / math.sqrt(1.0 + s * s)


@njit(inline="always")
def _walk(cm, side, j, direction, ridge, share, level, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp):
    """Sums (sum W ds, sum W ds u) of the patch from node ``j`` in ``direction``, and False where
    it ran off the profile.

    Without a ridge on that side (``ridge`` < 0) the walk ends where h falls to the level.  With
    one (node index ``ridge``: the last node of the point's own region), it goes on to the
    ridge, then, where ``share`` > 0, on through the region beyond, weighted by ``share``, until
    the overlap ends (h <= 0): a valley born inside the patch takes its region over gradually
    (vtsafety.contact.points.approach_weight) instead of cutting it off."""
    n = cm.wheel_h.shape[0]
    sw = 0.0
    swu = 0.0
    factor = 1.0
    beyond = False
    for _ in range(MAX_NODES):
        if j < 1 or j > n - 2:
            return sw, swu, beyond  # off the profile: fatal inside the point's own region
        if ridge >= 0 and (j - ridge) * direction > 0:
            if not share > 0.0:
                break
            beyond = True
            factor = share
        h = _penetration(cm, side, j, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
        if beyond:
            if not h > 0.0:
                break
        elif ridge < 0 and not h > level:
            break
        if h > level:
            dh = cm.wheel_dh[j]
            wgt = factor * (h - level) * math.sqrt(1.0 + dh * dh)
            sw += wgt
            swu += wgt * (cm.wheel_u0 + j * cm.wheel_du)
        j += direction
    return sw, swu, True


@njit(refcount=False)
def flank_patch(cm, side, y, z, phi, psi, rail_y, rail_z, rail_phi, uw, u_lo, f_lo, u_hi, f_hi):
    """The patch around the contact point at wheel abscissa ``uw``.

    ``u_lo``, ``u_hi``: the ridges to the wheel's other points on either side (NaN: none); the
    patch takes the shares ``f_lo``, ``f_hi`` of the regions beyond them (the deepest point:
    1 - the other point's approach weight; a further point: 0, its region ends at the ridge).

    Returns ``(delta, u_c, b_eq, ok)``: the approach [m], the centroid's wheel abscissa [m], the
    equivalent lateral curvature half-sum [1/m]; ``ok`` False where the point does not overlap
    the rail or its own region runs off the profiles (the caller keeps the Hertz point).
    """
    yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp = _frame(cm, side, y, z, phi, psi, rail_y, rail_z,
                                                                  rail_phi)
    n = cm.wheel_h.shape[0]
    # own region: nodes k_lo < i < k_hi (k = -1: no ridge on that side)
    k_lo = -1
    k_hi = -1
    i_lo = 1
    i_hi = n - 2
    if u_lo == u_lo:
        k_lo = max(0, int(math.floor((u_lo - cm.wheel_u0) / cm.wheel_du)))
        i_lo = max(i_lo, k_lo + 1)
    if u_hi == u_hi:
        k_hi = min(n - 1, int(math.ceil((u_hi - cm.wheel_u0) / cm.wheel_du)))
        i_hi = min(i_hi, k_hi - 1)
    i = int(round((uw - cm.wheel_u0) / cm.wheel_du))
    i = min(max(i, i_lo), i_hi)
    if i_hi < i_lo:
        return 0.0, uw, 0.0, False
    # climb the interpenetration to its local maximum inside the own region
    h = _penetration(cm, side, i, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    hm = _penetration(cm, side, i - 1, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    hp = _penetration(cm, side, i + 1, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp, srp)
    step = 1 if (hp > h and hp >= hm and i < i_hi) else (-1 if (hm > h and i > i_lo) else 0)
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
    sw_lo, swu_lo, ok_lo = _walk(cm, side, i, -1, k_lo, f_lo, level, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz, crp,
                                 srp)
    sw_hi, swu_hi, ok_hi = _walk(cm, side, i + 1, 1, k_hi, f_hi, level, yc, zc, cphi, sphi, cpsi, spsi, rr, ry, rz,
                                 crp, srp)
    sw = sw_lo + sw_hi
    if not (ok_lo and ok_hi and sw > 0.0):
        return 0.0, uw, 0.0, False
    integral = sw * cm.wheel_du
    q = 4.0 * EPSILON * delta / (3.0 * integral)
    return delta, (swu_lo + swu_hi) / sw, EPSILON * delta * q * q, True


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
