"""The jitted time loop of the coupled vehicle-track model (DESIGN 2.4, paper section 2.4).

One call runs one sample from the static equilibrium to the end of the evaluation window.
Per step (Zhai's explicit two-step method, psi = phi = 1/2, start-up step psi = phi = 0):

1. predict vehicle (and rail modal) displacements and velocities at n+1 from A_n, A_{n-1}
   (vtsafety.integrators)::

       X_{n+1} = X_n + V_n dt + (1/2 + psi) A_n dt^2 - psi A_{n-1} dt^2
       V_{n+1} = V_n + (1 + phi) A_n dt - phi A_{n-1} dt

2. on a curved line, the track frames of the seven bodies at their positions on the line
   (vtsafety.dynamics.curve; docs/curved-track.md); rail head states at the eight wheels (elastic
   + irregularity), contact forces of the four wheelsets (track frame), suspension, gyroscopic and
   (curve) pseudo-forces → vehicle accelerations A_{n+1};
3. rail loads → rail accelerations, fastener forces → slab/base (Newmark-beta) (flexible track);
4. status checks; the evaluation filter (the limit set's processing, or none) on the recorded
   signals, the safety indices and their extremes over the evaluation window at the step rate;
   the storage (anti-alias) filter on top, and sampling of the stored channels at the output
   positions by linear interpolation between steps.

Nothing is allocated inside the loop; the buffers are allocated once at the top of
:func:`run_kernel`.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from vtsafety._jit import njit
from vtsafety.contact.kernel import N_DIAG as N_DIAG_PROFILE
from vtsafety.contact.kernel import wheelset_contact
from vtsafety.dynamics.conical import N_DIAG as N_DIAG_CONICAL
from vtsafety.dynamics.conical import conical_contact
from vtsafety.dynamics.curve import vehicle_frames
from vtsafety.dynamics.indices import (AGG_AY, AGG_AZ, AGG_DL, AGG_DR, AGG_H, AGG_LRL, AGG_LRR, CC_AQ, CC_CANT,
                                       CC_KAPPA, CC_SY, CC_SYMAX, CH_ACC, CH_DPP, CH_H, CH_P, CH_Q, CH_QP, CH_YW, N_AGG)
from vtsafety.line.irregularity import irregularity_at
from vtsafety.integrators import zhai_coefficients, zhai_displacement, zhai_velocity
from vtsafety.line.kernels import FR_ALX, FR_ALZ, FR_AZ, FR_KAPPA, FR_PHI, FR_QY, FR_WZ, N_FRAME
from vtsafety.track.kernels import (
    TRACK_NONFINITE,
    TRACK_OK,
    rails_at,
    track_predict,
    track_start,
    track_transfer,
    track_update,
)
from vtsafety.vehicle.forces import vehicle_forces
from vtsafety.vehicle.params import DOF_PER_BODY, DOF_WS, N_DOF, N_WHEEL, N_WHEELSET

RUN_OK = 0
RUN_NONFINITE = 1
RUN_CONTACT_LOST = 2
RUN_UNSTABLE = 3
RUN_DERAILED = 4
RUN_INPUT = 5

CONTACT_KIND_PROFILE = 0
CONTACT_KIND_CONICAL = 1

TRACK_KIND_RIGID = 0
TRACK_KIND_FLEXIBLE = 1

# filtered signals: 8 wheel loads P, 8 lateral forces Q, 5 car-body accelerations, then (multi-point
# contact only) the 8 wheels' loads through their further contact points
N_SIG = 29
SIG_P = 0
SIG_Q = 8
SIG_ACC = 16
SIG_P2 = 21

# channel layout: offsets derived from the channel table (vtsafety.dynamics.indices)


class KernelParams(NamedTuple):
    """Scalars of one run (SI)."""

    dt: float  # time step [s]
    psi: float  # Zhai parameter psi [-]
    phi: float  # Zhai parameter phi [-]
    speed: float  # running speed [m/s]
    s_start: float  # running distance of the leading wheelset at t = 0 [m]
    s_out0: float  # running distance of the first output [m]
    dx_out: float  # output spacing [m]
    n_out: int  # number of outputs
    n_steps: int  # number of time steps
    max_lift_time: float  # longest tolerated loss of contact of a wheel [s]
    y_limit: float  # wheelset-to-track lateral offset that counts as unstable [m]
    irr_x0: float  # irregularity grid origin [m]
    irr_dx: float  # irregularity grid spacing [m]
    ramp_start: float  # irregularity fade-in start [m]
    ramp_length: float  # irregularity fade-in length [m]
    contact_kind: int  # CONTACT_KIND_*
    diag_p: int  # column of the wheel load in the contact diagnostics
    diag_q: int  # column of the lateral force
    diag_inc: int  # column of the in-contact flag
    n_floor: int  # number of car-body floor points
    track_kind: int  # TRACK_KIND_*
    track_shift: float  # track position minus running distance of the leading wheelset [m]
    n_window: int  # steps of the trailing sliding mean of Q/P and H (1 = none)
    acc_mask: int  # bit p set: floor point p is evaluated for the car-body acceleration indices
    curved: bool = False  # the line has curvature or cant somewhere (else every curve term is skipped)
    rail_spacing: float = 1.5  # distance the cant refers to [m]
    rounding: float = 5.0  # length over which the line's rate changes are spread [m]
    n_shift: int = 1  # steps of the 2 m sliding mean of the track shift force (curved lines)
    ch_p2: int = -1  # channel of P2_w1L (multi-point contact; the block's 8 channels follow), -1: none
    diag_p2: int = 0  # contact diagnostics column of the first further point's wheel load (the others
    diag_p2_stride: int = 0  # follow every diag_p2_stride columns, up to diag_p2_count of them)
    diag_p2_count: int = 0


N_DIAG = max(N_DIAG_PROFILE, N_DIAG_CONICAL)


@njit(refcount=False)
def _contact(kind, cmc, cmp, ws, rail, speed, out_ws, out_rail, out_diag):
    """Contact of one wheelset: profile-based (``cmp``, vtsafety.contact) or conical (``cmc``)."""
    if kind == CONTACT_KIND_PROFILE:
        return wheelset_contact(cmp, ws, rail, speed, out_ws, out_rail, out_diag)
    return conical_contact(cmc, ws, rail, speed, out_ws, out_rail, out_diag)


@njit(refcount=False)
def forces_with_rails(veh, kp, cmc, cmp, X, V, u_yd, rails, A, udot, F, work, ws, out_ws, loads, diag, fr):
    """Vehicle accelerations A = M^-1 F(X, V) for given rail-head inputs; returns the worst contact status.

    ``rails`` float64[4, 2, 6] holds the rail-head inputs of each wheelset (rows left/right:
    y, z, phi, y_dot, z_dot, phi_dot); ``loads`` float64[4, 2, 4] and ``diag``
    float64[4, 2, n_diag] receive the contact model's rail loads and diagnostics; ``fr``
    float64[7, N_FRAME] holds the bodies' track frames (read only when ``kp.curved``).  On a
    curve the wheelset's yaw rate seen by the contact is the absolute one, ``psi_dot + V kappa``:
    this puts the curvature into the longitudinal creepage (``-/+ kappa b``) and the spin.
    """
    vehicle_forces(veh, X, V, u_yd, kp.speed, F, udot, work, fr, kp.curved)
    worst = 0
    for j in range(N_WHEELSET):
        b = DOF_WS + DOF_PER_BODY * j
        ws[0] = X[b]
        ws[1] = X[b + 1]
        ws[2] = X[b + 2]
        ws[3] = X[b + 4]
        ws[4] = V[b]
        ws[5] = V[b + 1]
        ws[6] = V[b + 2]
        ws[7] = V[b + 4] + fr[3 + j, FR_WZ] if kp.curved else V[b + 4]
        ws[8] = V[b + 3]
        st = _contact(kp.contact_kind, cmc, cmp, ws, rails[j], kp.speed, out_ws, loads[j], diag[j])
        if st > worst:
            worst = st
        F[b] += out_ws[1]
        F[b + 1] += out_ws[2]
        F[b + 2] += out_ws[3]
        F[b + 3] += out_ws[4]
        F[b + 4] += out_ws[5]
    for i in range(A.shape[0]):
        A[i] = F[i] / veh.mass[i]
    return worst


@njit(refcount=False)
def rigid_rails(veh, kp, irr, s_front, rails, irr_buf):
    """Rail-head inputs of the four wheelsets on rigid track at leading-wheel position s_front."""
    v = kp.speed
    for j in range(N_WHEELSET):
        xw = s_front - (veh.x_wheelset[0] - veh.x_wheelset[j])
        irregularity_at(irr, kp.irr_x0, kp.irr_dx, xw, kp.ramp_start, kp.ramp_length, irr_buf)
        # rows: left, right; irr rows: 0 left vert, 1 right vert, 2 left lat, 3 right lat
        for r in range(2):
            rails[j, r, 0] = irr_buf[2 + r, 0]
            rails[j, r, 1] = irr_buf[r, 0]
            rails[j, r, 2] = 0.0
            rails[j, r, 3] = v * irr_buf[2 + r, 1]
            rails[j, r, 4] = v * irr_buf[r, 1]
            rails[j, r, 5] = 0.0


@njit(refcount=False)
def track_rails(veh, kp, tm, tst, irr, s_front, shift, rails, irr_buf, el, x_loads):
    """Rail-head inputs = irregularity + elastic rail displacement at each wheelset.

    ``shift`` is the track position minus the running distance of the leading wheelset [m]
    (``kp.track_shift`` for a fixed segment; a moving segment lowers it at each transfer).
    ``x_loads`` float64[4] receives the wheelsets' track positions; ``el`` float64[4, 2, 6] is
    scratch.  Returns the worst track status (TRACK_LOAD_OUTSIDE when a wheel is off the
    segment).
    """
    rigid_rails(veh, kp, irr, s_front, rails, irr_buf)
    worst = TRACK_OK
    if kp.track_kind == TRACK_KIND_FLEXIBLE:
        for j in range(N_WHEELSET):
            x_loads[j] = s_front + shift - (veh.x_wheelset[0] - veh.x_wheelset[j])
        worst = rails_at(tm, tst, x_loads, el)
        for j in range(N_WHEELSET):
            for r in range(2):
                for c in range(6):
                    rails[j, r, c] += el[j, r, c]
    return worst


@njit
def state_derivative(veh, kp, cmc, cmp, X, V, u_yd, rails, zdot, p_out):
    """First-order form for linearisation: zdot = [V, A, u_dot] (float64[70 + n_yd]), p_out[8] wheel loads."""
    n_yd = u_yd.shape[0]
    A = np.zeros(N_DOF)
    F = np.zeros(N_DOF)
    udot = np.zeros(n_yd)
    loads = np.zeros((N_WHEELSET, 2, 4))
    diag = np.zeros((N_WHEELSET, 2, N_DIAG))
    forces_with_rails(veh, kp, cmc, cmp, X, V, u_yd, rails, A, udot, F, np.zeros(16), np.zeros(9),
                      np.zeros(6), loads, diag, np.zeros((7, N_FRAME)))
    for i in range(N_DOF):
        zdot[i] = V[i]
        zdot[N_DOF + i] = A[i]
    for d in range(n_yd):
        zdot[70 + d] = udot[d]
    for j in range(N_WHEELSET):
        for w in range(2):
            p_out[2 * j + w] = diag[j, w, kp.diag_p]


@njit(refcount=False)
def _filter_step(sos, zf, sig, x):
    """One sample of the low-pass cascade (direct form II transposed) for signal ``sig``."""
    y = x
    for k in range(sos.shape[0]):
        xin = y
        y = sos[k, 0] * xin + zf[sig, k, 0]
        zf[sig, k, 0] = sos[k, 1] * xin - sos[k, 4] * y + zf[sig, k, 1]
        zf[sig, k, 1] = sos[k, 2] * xin - sos[k, 5] * y
    return y


@njit(refcount=False)
def _channels(veh, kp, X, sigf, p_static, floor, irr_lat, ch):
    """Per-wheel and floor-point channel values from the filtered signals (layout: indices.py).

    The aggregates are formed per output column after the interpolation (:func:`_aggregates`),
    so that they are exactly the maxima of the per-wheel outputs.
    """
    for k in range(N_WHEEL):
        p = sigf[SIG_P + k]
        q = sigf[SIG_Q + k]
        ch[CH_P + k] = p
        ch[CH_Q + k] = q
        ch[CH_DPP + k] = (p_static[k] - p) / p_static[k]
        pp = p if p > 1e-3 * p_static[k] else 1e-3 * p_static[k]
        ch[CH_QP + k] = q / pp
    for j in range(N_WHEELSET):
        ch[CH_H + j] = sigf[SIG_Q + 2 * j] + sigf[SIG_Q + 2 * j + 1]
        ch[CH_YW + j] = X[DOF_WS + DOF_PER_BODY * j] - irr_lat[j]
    ay = sigf[SIG_ACC]
    az = sigf[SIG_ACC + 1]
    aph = sigf[SIG_ACC + 2]
    abe = sigf[SIG_ACC + 3]
    aps = sigf[SIG_ACC + 4]
    for p in range(kp.n_floor):
        xp = floor[p, 0]
        yp = floor[p, 1]
        zp = floor[p, 2]
        ch[CH_ACC + 2 * p] = az + aph * yp - abe * xp
        ch[CH_ACC + 2 * p + 1] = ay + aps * xp - aph * zp
    if kp.ch_p2 >= 0:
        for k in range(N_WHEEL):
            ch[kp.ch_p2 + k] = sigf[SIG_P2 + k]


@njit(refcount=False)
def _further_load(kp, diag, j, w):
    """Wheel load of wheel ``w`` of wheelset ``j`` through its further contact points (all but
    the deepest; multi-point contact)."""
    p2 = 0.0
    for m in range(kp.diag_p2_count):
        p2 += diag[j, w, kp.diag_p2 + m * kp.diag_p2_stride]
    return p2


@njit(refcount=False)
def _aggregates(kp, ch):
    """The seven aggregated indices of channel vector ``ch`` from its per-wheel channels."""
    g = CH_ACC + 2 * kp.n_floor
    lrl = -1e300
    lrr = -1e300
    dl = 0.0
    dr = 0.0
    hmax = 0.0
    for j in range(N_WHEELSET):
        if ch[CH_DPP + 2 * j] > lrl:
            lrl = ch[CH_DPP + 2 * j]
        if ch[CH_DPP + 2 * j + 1] > lrr:
            lrr = ch[CH_DPP + 2 * j + 1]
        if abs(ch[CH_QP + 2 * j]) > dl:
            dl = abs(ch[CH_QP + 2 * j])
        if abs(ch[CH_QP + 2 * j + 1]) > dr:
            dr = abs(ch[CH_QP + 2 * j + 1])
        if abs(ch[CH_H + j]) > hmax:
            hmax = abs(ch[CH_H + j])
    ch[g + AGG_LRL] = lrl
    ch[g + AGG_LRR] = lrr
    ch[g + AGG_DL] = dl
    ch[g + AGG_DR] = dr
    ch[g + AGG_H] = hmax
    # car-body accelerations: the signed value of largest magnitude over the evaluated points
    mz = -1.0
    my = -1.0
    for p in range(kp.n_floor):
        if (kp.acc_mask >> p) & 1:
            vz = ch[CH_ACC + 2 * p]
            vy = ch[CH_ACC + 2 * p + 1]
            if abs(vz) > mz:
                mz = abs(vz)
                ch[g + AGG_AZ] = vz
            if abs(vy) > my:
                my = abs(vy)
                ch[g + AGG_AY] = vy


@njit(refcount=False)
def _acc_signal(veh, kp, A, fr, c):
    """Car-body acceleration signal ``c`` (lateral, vertical, roll, pitch, yaw) as an accelerometer
    on the body sees it: relative to the track frame, plus on a curve the frame's own part --
    the unbalanced lateral acceleration ``-FR_QY``, the lateral acceleration of the frame point
    at the CG height as the frame rolls, the vertical ``-FR_AZ`` and the frame's roll and yaw
    accelerations."""
    a = A[c]
    if kp.curved:
        if c == 0:
            a -= fr[0, FR_QY] + veh.z_cg[0] * fr[0, FR_ALX]
        elif c == 1:
            a -= fr[0, FR_AZ]
        elif c == 2:
            a += fr[0, FR_ALX]
        elif c == 4:
            a += fr[0, FR_ALZ]
    return a


@njit(refcount=False)
def _ring_mean(ring, sums, m, at, first, x):
    """Push ``x`` into row ``m`` of a ring buffer at slot ``at`` and return the row's mean
    (``first``: fill the whole row with ``x``, the static state)."""
    n = ring.shape[1]
    if first:
        for i in range(n):
            ring[m, i] = x
        sums[m] = x * n
    else:
        sums[m] += x - ring[m, at]
        ring[m, at] = x
    return sums[m] / n


@njit(refcount=False)
def _curve_channels(kp, fr, ring, sums, at, first, ch):
    """Curve channels of ``ch`` (after the aggregates): design curvature, cant and unbalanced
    lateral acceleration at the car body, and the track shift force of each wheelset -- the
    trailing 2 m sliding mean (``kp.n_shift`` steps, ``ring``/``sums``) of its H channel."""
    g = CH_ACC + 2 * kp.n_floor + N_AGG
    kappa = fr[0, FR_KAPPA]
    sgn = -1.0 if kappa < 0.0 else 1.0
    ch[g + CC_KAPPA] = kappa
    ch[g + CC_CANT] = -sgn * kp.rail_spacing * np.sin(fr[0, FR_PHI])
    ch[g + CC_AQ] = -sgn * fr[0, FR_QY]
    for j in range(N_WHEELSET):
        ch[g + CC_SY + j] = _ring_mean(ring, sums, j, at, first, ch[CH_H + j])
    _curve_aggregate(kp, ch)


@njit(refcount=False)
def _curve_aggregate(kp, ch):
    """Largest track shift force magnitude over the wheelsets."""
    g = CH_ACC + 2 * kp.n_floor + N_AGG
    m = 0.0
    for j in range(N_WHEELSET):
        if abs(ch[g + CC_SY + j]) > m:
            m = abs(ch[g + CC_SY + j])
    ch[g + CC_SYMAX] = m


N_SLIDE = 12  # channels with a sliding mean: the 8 Q/P, then the 4 H


@njit(refcount=False)
def _slide(ring, sums, at, ch, first):
    """Trailing sliding mean over ``ring.shape[1]`` steps of the Q/P and H channels of ``ch``
    (in place); ``first`` fills the window with the current values (the static state)."""
    for m in range(N_SLIDE):
        c = CH_QP + m if m < 8 else CH_H + (m - 8)
        ch[c] = _ring_mean(ring, sums, m, at, first, ch[c])


@njit(refcount=False)
def _filter_start(sos, zi_unit, zf, sig, x0):
    """Steady-state initial condition of the cascade of signal ``sig`` for the input value ``x0``."""
    for sec in range(sos.shape[0]):
        for q in range(2):
            zf[sig, sec, q] = zi_unit[sec, q] * x0


@njit
def run_kernel(veh, kp, cmc, cmp, tm, tst, irr, line, sos, zi_unit, sos_acc, zi_acc, sos_store, zi_store, floor,
               p_static, X, V, A, A_prev, u_yd, udot, udot_prev, hist, ext_max, ext_min, states, info):
    """Integrate one sample from the state (X, V) (and track state ``tst``) and fill the histories.

    Evaluation and storage are separate.  The safety indices are formed at every time step from
    the signals processed by the *evaluation* filters -- ``sos`` on the wheel-rail forces,
    ``sos_acc`` on the car-body accelerations (zero sections: the raw signals) -- with a trailing
    sliding mean of ``kp.n_window`` steps on Q/P and H, and their extremes over the evaluation
    window are taken at the step rate (``ext_max``, ``ext_min``).  The stored histories are the
    same indices formed from the evaluation signals passed once more through the *storage*
    (anti-alias) filter ``sos_store`` and sampled at the output positions; they never feed the
    extremes, so the output spacing cannot change them.

    Parameters
    ----------
    veh : VehicleModel
    kp : KernelParams
    cmc, cmp : ConicalContact, vtsafety.contact ContactModel
        The two contact models; ``kp.contact_kind`` selects the one used (the other is a
        placeholder of the right type).
    tm, tst : TrackModel, TrackState
        Flexible track and its state at the static equilibrium (``kp.track_kind`` =
        TRACK_KIND_FLEXIBLE), or placeholders for rigid track.
    irr : float64[4, n_x]
        Rail irregularity inputs [m] (left vert, right vert, left lat, right lat).
    line : float64[n_seg, 7]
        The line's design geometry (``vtsafety.line.LineModel.table``); read only when
        ``kp.curved``.
    sos, sos_acc, sos_store : float64[n_sec, 6]
        Evaluation filters (forces, accelerations) and storage low-pass, second-order sections
        (scipy layout) at the step rate; ``n_sec`` may be 0 (no filter).
    zi_unit, zi_acc, zi_store : float64[n_sec, 2]
        Steady-state filter states for a unit input (``scipy.signal.sosfilt_zi``).
    floor : float64[n_floor, 3]
        Car-body floor points relative to the car-body CG [m].
    p_static : float64[8]
        Static wheel loads P-bar (from the equilibrium) [N].
    X, V : float64[35]
        Initial state (static equilibrium) [m, rad, m/s, rad/s]; overwritten with the final state.
    A, A_prev : float64[35]
        Work arrays for the accelerations [m/s^2, rad/s^2].
    u_yd, udot, udot_prev : float64[n_yd]
        Anti-yaw damper internal elongations [m] and their rates [m/s].
    hist : float64[n_channel, n_out]
        Output histories (channel layout of vtsafety.dynamics.indices).
    ext_max, ext_min : float64[n_channel]
        Output: extremes of the evaluation signals over the evaluation window [s_out0,
        s_out0 + (n_out - 1) dx_out]: from the step just before its start to the first step at
        or beyond its end.
    states : float64[35, n_out] or float64[35, 0]
        Optional full vehicle state at the output positions.
    info : int64[4]
        Output: [status, last step, wheelset index of the failure (or -1), outputs written].
    """
    n_ch = hist.shape[0]
    n_base = CH_ACC + 2 * kp.n_floor  # per-wheel and floor-point channels; aggregates follow
    n_diag = N_DIAG
    F = np.zeros(N_DOF)
    work = np.zeros(16)
    ws = np.zeros(9)
    rails = np.zeros((N_WHEELSET, 2, 6))
    irr_buf = np.zeros((N_WHEELSET, 2))
    out_ws = np.zeros(6)
    loads = np.zeros((N_WHEELSET, 2, 4))
    diag = np.zeros((N_WHEELSET, 2, n_diag))
    zf = np.zeros((N_SIG, sos.shape[0], 2))
    za = np.zeros((N_SIG, sos_acc.shape[0], 2))
    n_w = kp.n_window if kp.n_window > 1 else 1
    ring_e = np.zeros((N_SLIDE, n_w))
    ring_s = np.zeros((N_SLIDE, n_w))
    sum_e = np.zeros(N_SLIDE)
    sum_s = np.zeros(N_SLIDE)
    at = 0
    first = True
    zs = np.zeros((N_SIG, sos_store.shape[0], 2))
    sige = np.zeros(N_SIG)
    sigf = np.zeros(N_SIG)
    ch_prev = np.zeros(n_ch)
    ch_cur = np.zeros(n_ch)
    ch_eval = np.zeros(n_ch)
    row = np.zeros(n_ch)
    irr_lat = np.zeros(N_WHEELSET)
    X_prev = np.zeros(N_DOF)
    fr = np.zeros((7, N_FRAME))
    lbuf = np.zeros((3, 6))
    n_sy = kp.n_shift if kp.n_shift > 1 else 1
    ring_ye = np.zeros((4, n_sy))
    ring_ys = np.zeros((4, n_sy))
    sum_ye = np.zeros(N_WHEELSET)
    sum_ys = np.zeros(N_WHEELSET)
    at_y = 0
    first_y = True
    n_ext0 = n_base + N_AGG  # curve and further-point channels (interpolated like the per-wheel ones) from here
    n_sig = N_SIG if kp.ch_p2 >= 0 else SIG_P2
    dt = kp.dt
    v = kp.speed
    info[0] = RUN_OK
    info[1] = 0
    info[2] = -1
    info[3] = 0
    for c in range(n_ch):
        ext_max[c] = -np.inf
        ext_min[c] = np.inf
    # the steps from the one just before the window's start (the first output is interpolated
    # from it) to the first one at or beyond its end (where the loop ends)
    s_eval0 = kp.s_out0 - v * dt

    el = np.zeros((N_WHEELSET, 2, 6))
    x_loads = np.zeros(N_WHEELSET)
    flexible = kp.track_kind == TRACK_KIND_FLEXIBLE
    # moving segment: transfer the track state forward by window_bays bays whenever the leading
    # wheelset has advanced that far past its start position on the segment
    shift = kp.track_shift
    moving = flexible and tm.window_bays > 0
    window_d = tm.window_bays * tm.spacing
    s = kp.s_start
    if kp.curved:
        vehicle_frames(veh, line, s, v, kp.rounding, lbuf, fr)
    track_rails(veh, kp, tm, tst, irr, s, shift, rails, irr_buf, el, x_loads)
    st = forces_with_rails(veh, kp, cmc, cmp, X, V, u_yd, rails, A, udot, F, work, ws, out_ws,
                           loads, diag, fr)
    if flexible:
        track_start(tm, tst, x_loads, loads)
    for i in range(N_DOF):
        A_prev[i] = A[i]
    for d in range(u_yd.shape[0]):
        udot_prev[d] = udot[d]
    # filter initial states: steady state for the initial signal values (the force filters have
    # unit gain at zero frequency, so the storage filter starts from the same values)
    for j in range(N_WHEELSET):
        for w in range(2):
            k = 2 * j + w
            x0p = diag[j, w, kp.diag_p]
            x0q = diag[j, w, kp.diag_q]
            _filter_start(sos, zi_unit, zf, SIG_P + k, x0p)
            _filter_start(sos, zi_unit, zf, SIG_Q + k, x0q)
            _filter_start(sos_store, zi_store, zs, SIG_P + k, x0p)
            _filter_start(sos_store, zi_store, zs, SIG_Q + k, x0q)
            if kp.ch_p2 >= 0:
                x0p2 = _further_load(kp, diag, j, w)
                _filter_start(sos, zi_unit, zf, SIG_P2 + k, x0p2)
                _filter_start(sos_store, zi_store, zs, SIG_P2 + k, x0p2)
    # the storage filter sees the evaluation filter's output: in steady state its zero-frequency
    # gain times the input (1 for a low-pass, 0 for the band-pass of the accelerations)
    dc_acc = 1.0
    for sec in range(sos_acc.shape[0]):
        dc_acc *= (sos_acc[sec, 0] + sos_acc[sec, 1] + sos_acc[sec, 2]) / (sos_acc[sec, 3] + sos_acc[sec, 4] + sos_acc[sec, 5])
    for c in range(5):
        a0 = _acc_signal(veh, kp, A, fr, c)
        _filter_start(sos_acc, zi_acc, za, SIG_ACC + c, a0)
        _filter_start(sos_store, zi_store, zs, SIG_ACC + c, dc_acc * a0)
    lift = np.zeros(8)
    k_out = 0
    s_prev = s
    have_prev = False
    for n in range(kp.n_steps):
        if n == 0:
            ps = 0.0
            ph = 0.0
        else:
            ps = kp.psi
            ph = kp.phi
        c_a, c_ap, d_a, d_ap = zhai_coefficients(dt, ps, ph)
        for i in range(N_DOF):
            X_prev[i] = X[i]
            X[i] = zhai_displacement(X[i], V[i], A[i], A_prev[i], dt, c_a, c_ap)
            V[i] = zhai_velocity(V[i], A[i], A_prev[i], d_a, d_ap)
            A_prev[i] = A[i]
        for d in range(u_yd.shape[0]):
            # the dampers' series deformation: first order, integrated like a velocity
            u_yd[d] = zhai_velocity(u_yd[d], udot[d], udot_prev[d], d_a, d_ap)
            udot_prev[d] = udot[d]
        if flexible:
            track_predict(tm, tst, dt, ps, ph)
        s = kp.s_start + v * (n + 1) * dt
        if kp.curved:
            vehicle_frames(veh, line, s, v, kp.rounding, lbuf, fr)
        tstat = track_rails(veh, kp, tm, tst, irr, s, shift, rails, irr_buf, el, x_loads)
        st = forces_with_rails(veh, kp, cmc, cmp, X, V, u_yd, rails, A, udot, F, work, ws, out_ws,
                               loads, diag, fr)
        if flexible:
            t2 = track_update(tm, tst, x_loads, loads, dt)
            if t2 > tstat:
                tstat = t2
            if moving and x_loads[0] >= tm.x_start + window_d:
                t2 = track_transfer(tm, tst)
                if t2 > tstat:
                    tstat = t2
                shift -= window_d
        info[1] = n + 1
        if tstat == TRACK_NONFINITE:
            info[0] = RUN_NONFINITE
            return
        if tstat != TRACK_OK:
            info[0] = RUN_INPUT
            return
        # status checks
        tot = 0.0
        for i in range(N_DOF):
            tot += A[i] + X[i]
        if not np.isfinite(tot):
            info[0] = RUN_NONFINITE
            return
        for j in range(N_WHEELSET):
            irr_lat[j] = 0.5 * (rails[j, 0, 0] + rails[j, 1, 0])
            if abs(X[DOF_WS + DOF_PER_BODY * j] - irr_lat[j]) > kp.y_limit:
                info[0] = RUN_UNSTABLE
                info[2] = j
                return
            for w in range(2):
                if diag[j, w, kp.diag_inc] > 0.5:
                    lift[2 * j + w] = 0.0
                else:
                    lift[2 * j + w] += dt
                    if lift[2 * j + w] > kp.max_lift_time:
                        info[0] = RUN_CONTACT_LOST
                        info[2] = j
                        return
        if st >= 2:
            info[0] = RUN_DERAILED
            return
        # evaluation signals, then the storage filter on top of them
        for j in range(N_WHEELSET):
            for w in range(2):
                k = 2 * j + w
                sige[SIG_P + k] = _filter_step(sos, zf, SIG_P + k, diag[j, w, kp.diag_p])
                sige[SIG_Q + k] = _filter_step(sos, zf, SIG_Q + k, diag[j, w, kp.diag_q])
                if kp.ch_p2 >= 0:
                    sige[SIG_P2 + k] = _filter_step(sos, zf, SIG_P2 + k, _further_load(kp, diag, j, w))
        for c in range(5):
            sige[SIG_ACC + c] = _filter_step(sos_acc, za, SIG_ACC + c, _acc_signal(veh, kp, A, fr, c))
        for c in range(n_sig):
            sigf[c] = _filter_step(sos_store, zs, c, sige[c])
        for c in range(n_ch):
            ch_prev[c] = ch_cur[c]
        _channels(veh, kp, X, sigf, p_static, floor, irr_lat, ch_cur)
        if kp.curved:  # the track shift force's window is full at s_out0 as well
            _channels(veh, kp, X, sige, p_static, floor, irr_lat, ch_eval)
            _curve_channels(kp, fr, ring_ye, sum_ye, at_y, first_y, ch_eval)
            _curve_channels(kp, fr, ring_ys, sum_ys, at_y, first_y, ch_cur)
            at_y = at_y + 1 if at_y + 1 < n_sy else 0
            first_y = False
        if n_w > 1:  # the sliding mean runs from the start, so its window is full at s_out0
            if not kp.curved:
                _channels(veh, kp, X, sige, p_static, floor, irr_lat, ch_eval)
            _slide(ring_e, sum_e, at, ch_eval, first)
            _slide(ring_s, sum_s, at, ch_cur, first)
            at = at + 1 if at + 1 < n_w else 0
            first = False
        # evaluation: every channel and aggregate at the step rate, extremes over the window
        if s > s_eval0:
            if n_w == 1 and not kp.curved:
                _channels(veh, kp, X, sige, p_static, floor, irr_lat, ch_eval)
            _aggregates(kp, ch_eval)
            for c in range(n_ch):
                if ch_eval[c] > ext_max[c]:
                    ext_max[c] = ch_eval[c]
                if ch_eval[c] < ext_min[c]:
                    ext_min[c] = ch_eval[c]
        # sample outputs in (s_prev, s]
        while k_out < kp.n_out:
            so = kp.s_out0 + k_out * kp.dx_out
            if so > s:
                break
            if have_prev and s > s_prev:
                t = (so - s_prev) / (s - s_prev)
            else:
                t = 1.0
            for c in range(n_base):
                row[c] = (1.0 - t) * ch_prev[c] + t * ch_cur[c]
            _aggregates(kp, row)
            for c in range(n_ext0, n_ch):
                row[c] = (1.0 - t) * ch_prev[c] + t * ch_cur[c]
            if kp.curved:
                _curve_aggregate(kp, row)
            for c in range(n_ch):
                hist[c, k_out] = row[c]
            if states.shape[1] > 0:
                for i in range(N_DOF):
                    states[i, k_out] = (1.0 - t) * X_prev[i] + t * X[i]
            k_out += 1
            info[3] = k_out
        have_prev = True
        s_prev = s
        if k_out >= kp.n_out:
            return
