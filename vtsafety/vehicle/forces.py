"""Jitted force elements of the 35-DOF vehicle (suspensions, anti-roll bars, anti-yaw dampers, gyroscopic terms).

All kernels write into preallocated arrays and allocate nothing.  Kinematics are first order in
the rotations: the attachment point at arm ``a`` of a body with CG displacement ``(0, y, z)``
and rotations ``theta = (phi, beta, psi)`` moves by ``(0, y, z) + theta x a``.
"""

from __future__ import annotations


from vtsafety._jit import njit
from vtsafety.line.kernels import (
    FR_ALX,
    FR_ALZ,
    FR_AZ,
    FR_DPHI,
    FR_DPSI,
    FR_DY,
    FR_QY,
    FR_VPHI,
    FR_VPSI,
    FR_VY,
    FR_WX,
    FR_WZ,
)
from vtsafety.vehicle.params import DOF_PER_BODY, DOF_WS, N_BODY, N_WHEELSET


@njit(refcount=False)
def _motion(y, z, ph, be, ps, vy, vz, vph, vbe, vps, ax, ay, az, out, off):
    """r = (0, y, z) + theta x a, theta = (ph, be, ps), and its rate, into out[off:off+6]."""
    out[off + 0] = be * az - ps * ay
    out[off + 1] = y + ps * ax - ph * az
    out[off + 2] = z + ph * ay - be * ax
    out[off + 3] = vbe * az - vps * ay
    out[off + 4] = vy + vps * ax - vph * az
    out[off + 5] = vz + vph * ay - vbe * ax


@njit(refcount=False)
def _point_motion(X, V, body, ax, ay, az, out, off):
    """Displacement and velocity of an attachment point: out[off:off+3] and out[off+3:off+6]."""
    k = 5 * body
    _motion(X[k], X[k + 1], X[k + 2], X[k + 3], X[k + 4], V[k], V[k + 1], V[k + 2], V[k + 3], V[k + 4],
            ax, ay, az, out, off)


@njit(refcount=False)
def _point_motion_line(X, V, body, ax, ay, az, fr, out, off):
    """:func:`_point_motion` of a body seen from its parent's track frame on a curved line:
    the body's displacements plus its frame's offsets ``fr[body]`` (vtsafety.line.kernels)."""
    k = 5 * body
    f = fr[body]
    _motion(X[k] + f[FR_DY], X[k + 1], X[k + 2] + f[FR_DPHI], X[k + 3], X[k + 4] + f[FR_DPSI],
            V[k] + f[FR_VY], V[k + 1], V[k + 2] + f[FR_VPHI], V[k + 3], V[k + 4] + f[FR_VPSI],
            ax, ay, az, out, off)


@njit(refcount=False)
def _child_motion(X, V, body, ax, ay, az, fr, curved, out, off):
    """The lower body's attachment point of an element: through its frame offsets on a curve."""
    if curved:
        _point_motion_line(X, V, body, ax, ay, az, fr, out, off)
    else:
        _point_motion(X, V, body, ax, ay, az, out, off)


@njit(refcount=False)
def _preload_lever(veh, X, a, b, arm, fz, fr, work, F):
    """Moments of a vertical preload ``fz`` (on body a, -fz on b) acting along one line through
    the midpoint of the two displaced attachment points, instead of at the nominal arms.

    First-order element kinematics apply the preload at each body's nominal arm, so a body
    displaced or rolled on its springs carries its weight as if it were centred: the pair is a
    couple ``fz x (r_a - r_b)`` and the P-delta moment of the suspension is lost.  In a curve the
    car body's quasi-static offset on its secondary suspension (about 25 mm at 0.5 m/s^2) makes
    that a quarter of the load transfer.  In a cant ramp the preload (along a's vertical) also has
    a lateral component in b's rolled frame.  ``work[0:3]``, ``work[6:9]`` hold the displacements
    of the two attachment points (as computed for the element).
    """
    ka = 5 * a
    kb = 5 * b
    pha, bea, psa = X[ka + 2], X[ka + 3], X[ka + 4]
    phb = X[kb + 2] + fr[b, FR_DPHI]
    beb = X[kb + 3]
    psb = X[kb + 4] + fr[b, FR_DPSI]
    # rotation parts theta x arm of each point's displacement
    rax = bea * arm[2] - psa * arm[1]
    ray = psa * arm[0] - pha * arm[2]
    rbx = beb * arm[5] - psb * arm[4]
    rby = psb * arm[3] - phb * arm[5]
    hx = 0.5 * (work[0] - work[6])
    hy = 0.5 * (work[1] - work[7])
    # lever of the force on a about a's CG beyond its nominal arm: rot_a - half the gap; on b:
    # rot_b + half the gap (the force -fz)
    F[ka + 2] += (ray - hy) * fz
    F[ka + 3] -= (rax - hx) * fz
    F[kb + 2] -= (rby + hy) * fz
    F[kb + 3] += (rbx + hx) * fz
    # the preload acts along a's vertical, which b's frame (rolled by dphi against a's in a cant
    # ramp) sees tilted: a lateral component -fz dphi on b (weight times dphi: first order)
    F[kb] -= fz * fr[b, FR_DPHI]


@njit(refcount=False)
def _apply(F, body, ax, ay, az, fx, fy, fz):
    """Add the force (fx, fy, fz) acting at arm a to the generalised forces of a body."""
    k = 5 * body
    F[k] += fy
    F[k + 1] += fz
    # moment a x f about x (roll), y (pitch), z (yaw)
    F[k + 2] += ay * fz - az * fy
    F[k + 3] += az * fx - ax * fz
    F[k + 4] += ax * fy - ay * fx


@njit(refcount=False)
def yaw_damper_law(v, c1, v0, c2):
    """Bilinear anti-yaw damper force [N] at relative velocity v [m/s] (eq. 19 when c2 = 0).

    ``F = c1 v`` for ``|v| < v0``, ``F = sign(v) (c1 v0 + c2 (|v| - v0))`` beyond.
    """
    av = abs(v)
    if av < v0:
        return c1 * v
    f = c1 * v0 + c2 * (av - v0)
    return f if v >= 0.0 else -f


@njit(refcount=False)
def yaw_damper_velocity(f, c1, v0, c2):
    """Inverse of :func:`yaw_damper_law`: damper velocity [m/s] that carries force f [N].

    With ``c2 <= 0`` (pure saturation, eq. 19) the inverse beyond F_max is replaced by a slope of
    1e-3 c1, so that a series spring never carries more than F_max by more than a tiny margin.
    """
    fmax = c1 * v0
    af = abs(f)
    if af < fmax:
        return f / c1
    slope = c2 if c2 > 0.0 else 1e-3 * c1
    v = v0 + (af - fmax) / slope
    return v if f >= 0.0 else -v


@njit(refcount=False)
def vehicle_forces(veh, X, V, u_yd, speed, F, udot_yd, work, fr, curved):
    """Generalised forces of gravity and all vehicle-internal elements.

    Parameters
    ----------
    veh : VehicleModel
    X, V : float64[35]
        Displacements [m, rad] and velocities [m/s, rad/s].
    u_yd : float64[n_yd]
        Damper-element elongation of each anti-yaw damper (series model) [m].
    speed : float
        Running speed [m/s] (gyroscopic terms, eq. 18).
    F : float64[35]
        Output: generalised forces [N, N m] (overwritten).
    udot_yd : float64[n_yd]
        Output: rate of ``u_yd`` [m/s].
    work : float64[>= 12]
        Scratch.
    fr : float64[7, N_FRAME]
        Track frame of each body on the line (``vtsafety.line.kernels.body_frame``; the car
        body's row relative to itself, each bogie's to the car body, each wheelset's to its
        bogie).
    curved : bool
        False: tangent track, ``fr`` is not read (and the arithmetic is that of a model
        without a line).

    Notes
    -----
    Gyroscopic terms (eq. 18, written for this frame): with total spin Omega = V/r0 + beta_dot,
    roll gets ``+I_wy Omega psi_dot`` and yaw ``-I_wy Omega phi_dot``.  Anti-roll bar (eq. 20):
    ``M = K_rx (phi_c - phi_t)`` acting −M on the car body and +M on the bogie.

    On a curved line (docs/curved-track.md) every element sees its lower body through the frame
    offsets of :func:`_point_motion_line`, the preloads act along the displaced attachment
    points (:func:`_preload_lever`), each body carries the pseudo-forces of its moving frame
    (``m FR_QY`` laterally plus ``m z_cg FR_ALX`` for the frame's roll about the rail-level
    pivot, ``m FR_AZ`` vertically, ``-I_x FR_ALX`` and ``-I_z FR_ALZ``), and the gyroscopic
    terms use the absolute yaw and roll rates (frame rates added).
    """
    for i in range(F.shape[0]):
        F[i] = veh.gravity[i]
    arm = veh.el_arm
    for e in range(veh.el_body.shape[0]):
        a = veh.el_body[e, 0]
        b = veh.el_body[e, 1]
        _point_motion(X, V, a, arm[e, 0], arm[e, 1], arm[e, 2], work, 0)
        _child_motion(X, V, b, arm[e, 3], arm[e, 4], arm[e, 5], fr, curved, work, 6)
        fx = -veh.el_k[e, 0] * (work[0] - work[6]) - veh.el_c[e, 0] * (work[3] - work[9]) + veh.el_f0[e, 0]
        fy = -veh.el_k[e, 1] * (work[1] - work[7]) - veh.el_c[e, 1] * (work[4] - work[10]) + veh.el_f0[e, 1]
        fz = -veh.el_k[e, 2] * (work[2] - work[8]) - veh.el_c[e, 2] * (work[5] - work[11]) + veh.el_f0[e, 2]
        _apply(F, a, arm[e, 0], arm[e, 1], arm[e, 2], fx, fy, fz)
        _apply(F, b, arm[e, 3], arm[e, 4], arm[e, 5], -fx, -fy, -fz)
        if curved and veh.el_f0[e, 2] != 0.0:
            _preload_lever(veh, X, a, b, arm[e], veh.el_f0[e, 2], fr, work, F)
    # anti-roll bars (eq. 20)
    for r in range(veh.roll_body.shape[0]):
        c = veh.roll_body[r, 0]
        t = veh.roll_body[r, 1]
        m = veh.roll_k[r] * (X[5 * c + 2] - X[5 * t + 2])
        if curved:
            m -= veh.roll_k[r] * fr[t, FR_DPHI]
        F[5 * c + 2] -= m
        F[5 * t + 2] += m
    # anti-yaw dampers (eq. 19 with series stiffness): longitudinal, tension-free sign convention
    c1 = veh.yd_par[0]
    v0 = veh.yd_par[1]
    c2 = veh.yd_par[2]
    ks = veh.yd_par[3]
    arm = veh.yd_arm
    for d in range(veh.yd_body.shape[0]):
        a = veh.yd_body[d, 0]
        b = veh.yd_body[d, 1]
        _point_motion(X, V, a, arm[d, 0], arm[d, 1], arm[d, 2], work, 0)
        _child_motion(X, V, b, arm[d, 3], arm[d, 4], arm[d, 5], fr, curved, work, 6)
        ext = work[0] - work[6]
        vext = work[3] - work[9]
        if ks > 0.0:
            f = ks * (ext - u_yd[d])
            udot_yd[d] = yaw_damper_velocity(f, c1, v0, c2)
        else:
            f = yaw_damper_law(vext, c1, v0, c2)
            udot_yd[d] = vext
        _apply(F, a, arm[d, 0], arm[d, 1], arm[d, 2], -f, 0.0, 0.0)
        _apply(F, b, arm[d, 3], arm[d, 4], arm[d, 5], f, 0.0, 0.0)
    # wheelset gyroscopic terms (eq. 18)
    for j in range(N_WHEELSET):
        k = DOF_WS + DOF_PER_BODY * j
        omega = speed / veh.r0 + V[k + 3]
        if curved:
            F[k + 2] += veh.I_wy * omega * (V[k + 4] + fr[3 + j, FR_WZ])
            F[k + 4] -= veh.I_wy * omega * (V[k + 2] + fr[3 + j, FR_WX])
        else:
            F[k + 2] += veh.I_wy * omega * V[k + 4]
            F[k + 4] -= veh.I_wy * omega * V[k + 2]
    if curved:
        for b in range(N_BODY):
            k = DOF_PER_BODY * b
            m = veh.mass[k]
            F[k] += m * (fr[b, FR_QY] + veh.z_cg[b] * fr[b, FR_ALX])
            F[k + 1] += m * fr[b, FR_AZ]
            F[k + 2] -= veh.mass[k + 2] * fr[b, FR_ALX]
            F[k + 4] -= veh.mass[k + 4] * fr[b, FR_ALZ]
