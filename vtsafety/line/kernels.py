"""Jitted evaluation of the line table (:mod:`vtsafety.line.geometry`)."""

from __future__ import annotations

import math

from vtsafety._jit import njit

# out[] of line_at
L_KAPPA, L_DKAPPA, L_THETA, L_INTEGRAL, L_PHI, L_DPHI = range(6)
N_LINE_OUT = 6


@njit(refcount=False)
def line_at(table, s, out):
    """Curvature, its rate, heading, heading integral, roll angle and its rate at distance s.

    ``table`` float64[n_seg, 7] (:class:`~vtsafety.line.geometry.LineModel`); ``out``
    float64[6] in the order of the ``L_*`` constants.  Binary search over the segments.
    """
    lo = 0
    hi = table.shape[0] - 1
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if table[mid, 0] <= s:
            lo = mid
        else:
            hi = mid - 1
    u = s - table[lo, 0]
    c0 = table[lo, 1]
    dk = table[lo, 2]
    th0 = table[lo, 3]
    out[L_KAPPA] = c0 + dk * u
    out[L_DKAPPA] = dk
    out[L_THETA] = th0 + c0 * u + 0.5 * dk * u * u
    out[L_INTEGRAL] = table[lo, 4] + th0 * u + 0.5 * c0 * u * u + dk * u * u * u / 6.0
    out[L_PHI] = table[lo, 5] + table[lo, 6] * u
    out[L_DPHI] = table[lo, 6]


# columns of a body's frame row (float64[N_FRAME]), see body_frame
FR_KAPPA = 0  # curvature at the body [1/m]
FR_PHI = 1  # roll angle of the track plane at the body [rad]
FR_DY = 2  # lateral position of the body's CG frame origin in its parent's frame [m]
FR_DPHI = 3  # roll of the body's track frame relative to its parent's [rad]
FR_DPSI = 4  # yaw of the body's track frame relative to its parent's [rad]
FR_VY = 5  # rates of FR_DY, FR_DPHI, FR_DPSI [m/s, rad/s]
FR_VPHI = 6
FR_VPSI = 7
FR_QY = 8  # lateral pseudo-acceleration of gravity and the curve, -(g sin phi + V^2 kappa cos phi) [m/s^2]
FR_AZ = 9  # vertical pseudo-acceleration beyond -g, -g (cos phi - 1) + V^2 kappa sin phi [m/s^2]
FR_ALX = 10  # roll acceleration of the track frame [rad/s^2]
FR_ALZ = 11  # yaw acceleration of the track frame [rad/s^2]
FR_WX = 12  # roll rate of the track frame V dphi/ds [rad/s]
FR_WZ = 13  # yaw rate of the track frame V kappa [rad/s]
N_FRAME = 14

GRAVITY = 9.81


@njit(refcount=False)
def body_frame(table, s_parent, s_body, z_cg, speed, rounding, lp, lb, lq, fr):
    """Track frame of a body at distance ``s_body`` relative to its parent's at ``s_parent``.

    The frames follow the line (origin on the track centre line at rail level, x along the
    tangent, y in the track plane); the body's coordinates are measured in its own frame.  Seen
    from the parent's frame, the body's frame is shifted laterally by ``I(s_b) - I(s_a) -
    theta(s_a) (s_b - s_a)`` and rotated by the heading and roll differences; the body's CG,
    ``z_cg`` above the pivot, moves by ``-dphi z_cg`` with the roll.  ``speed`` 0 gives the
    static frame (no rates).  The frame's angular accelerations are those of the line rounded
    over ``rounding`` metres: ``V^2 (r(s + L/2) - r(s - L/2)) / L`` for the roll rate and
    curvature ``r``.  At the end of a transition the rate jumps; unrounded, every body would get
    its change as an impulse within one time step (an ideal kink), which no track has -- the
    rails' bending alone rounds it over metres.  The impulse is the same, spread over L / V.

    ``lp``, ``lb``, ``lq`` float64[6] are scratch; ``fr`` float64[N_FRAME] receives the row.
    """
    line_at(table, s_parent, lp)
    line_at(table, s_body, lb)
    d = s_body - s_parent
    v = speed
    dphi = lb[L_PHI] - lp[L_PHI]
    fr[FR_KAPPA] = lb[L_KAPPA]
    fr[FR_PHI] = lb[L_PHI]
    fr[FR_DPHI] = dphi
    fr[FR_DPSI] = lb[L_THETA] - lp[L_THETA]
    fr[FR_DY] = lb[L_INTEGRAL] - lp[L_INTEGRAL] - lp[L_THETA] * d - dphi * z_cg
    vphi = v * (lb[L_DPHI] - lp[L_DPHI])
    fr[FR_VPHI] = vphi
    fr[FR_VPSI] = v * (lb[L_KAPPA] - lp[L_KAPPA])
    fr[FR_VY] = v * (lb[L_THETA] - lp[L_THETA] - lp[L_KAPPA] * d) - vphi * z_cg
    c = math.cos(lb[L_PHI])
    sn = math.sin(lb[L_PHI])
    vk = v * v * lb[L_KAPPA]
    fr[FR_QY] = -(GRAVITY * sn + vk * c)
    fr[FR_AZ] = -GRAVITY * (c - 1.0) + vk * sn
    fr[FR_WX] = v * lb[L_DPHI]
    fr[FR_WZ] = v * lb[L_KAPPA]
    if v > 0.0 and rounding > 0.0:
        line_at(table, s_body + 0.5 * rounding, lp)
        line_at(table, s_body - 0.5 * rounding, lq)
        fr[FR_ALX] = v * v * (lp[L_DPHI] - lq[L_DPHI]) / rounding
        fr[FR_ALZ] = v * v * (lp[L_KAPPA] - lq[L_KAPPA]) / rounding
    else:
        fr[FR_ALX] = 0.0
        fr[FR_ALZ] = 0.0
