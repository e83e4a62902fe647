"""numba kernels of the flexible slab track (no files, configs or terminals here).

All kernels take a :class:`~vtsafety.track.model.TrackModel` and mutate a
:class:`~vtsafety.track.model.TrackState` in place; they return an int status code
(:data:`TRACK_OK`, ...) instead of raising.  Frame: x forward along the track, y LEFT, z UP,
roll about +x (positive roll lifts the left side).  Rail index 0 = left, 1 = right.
"""

from __future__ import annotations

import math

import numpy as np

from vtsafety._jit import njit
from vtsafety.integrators import zhai_coefficients, zhai_displacement, zhai_velocity
from vtsafety.track.foundation import FOUNDATION_CRTS2, foundation_start, foundation_step, slab_at
from vtsafety.track.model import CLASSES_FOLDED, CLASSES_IDENTITY

TRACK_OK = 0
TRACK_LOAD_OUTSIDE = 1  # a wheel load lies outside the modelled segment (0, L)
TRACK_NONFINITE = 2  # a state became NaN / inf
TRACK_SINGULAR = 3  # static solve: singular class system

STATUS_TEXT = {
    TRACK_OK: "ok",
    TRACK_LOAD_OUTSIDE: "wheel load outside the modelled track segment",
    TRACK_NONFINITE: "track state became non-finite",
    TRACK_SINGULAR: "singular system in the static track solve",
}


@njit
def track_positions(track, s_front_wheel, offsets, out):
    """Track positions of the wheels for a running distance of the front wheel.

    Parameters
    ----------
    track : TrackModel
    s_front_wheel : float
        Distance run by the front wheel since the start of the run [m].
    offsets : float64[n]
        Distance of each wheel behind the front wheel (>= 0) [m].
    out : float64[n]
        Track positions x = x_start + s_front_wheel - offsets [m].
    """
    for j in range(offsets.shape[0]):
        out[j] = track.x_start + s_front_wheel - offsets[j]


@njit(refcount=False)
def track_predict(track, st, dt, psi, phi):
    """Zhai's explicit update of the rail modal coordinates from step n to n + 1 (DESIGN 2.4).

    X_{n+1} = X_n + V_n dt + (1/2 + psi) A_n dt^2 - psi A_{n-1} dt^2,
    V_{n+1} = V_n + (1 + phi) A_n dt - phi A_{n-1} dt.
    Use psi = phi = 0 on the first step, 0.5 afterwards.  The slab / supporting layer advance in
    :func:`track_update` (Newmark).

    Parameters
    ----------
    track : TrackModel
    st : TrackState
        rail_x, rail_v updated in place.
    dt : float
        Time step [s].
    psi, phi : float
        Zhai's parameters [-].
    """
    x, v, a, ap = st.rail_x, st.rail_v, st.rail_a, st.rail_a_prev
    c_a, c_ap, d_a, d_ap = zhai_coefficients(dt, psi, phi)
    for f in range(3):
        for s in range(2):
            for k in range(track.n_modes):
                an = a[f, s, k]
                apk = ap[f, s, k]
                vk = v[f, s, k]
                x[f, s, k] = zhai_displacement(x[f, s, k], vk, an, apk, dt, c_a, c_ap)
                v[f, s, k] = zhai_velocity(vk, an, apk, d_a, d_ap)
    return TRACK_OK


@njit(refcount=False)
def rail_at(track, st, x, out):
    """Elastic displacement and velocity of both rail heads at track position x.

    Parameters
    ----------
    track : TrackModel
    st : TrackState
    x : float
        Track position [m]; outside (0, L) the rails are taken as undeformed.
    out : float64[2, 6]
        Row 0 left, row 1 right rail: [y, z, phi, y_dot, z_dot, phi_dot] of the top of the head
        on the rail's centre line [m, m, rad, m/s, m/s, rad/s]; y = y_shear_centre - h phi with
        h the head-to-shear-centre distance (roll about +x moves a point above the axis
        towards -y).  A point of the head at lateral offset e moves vertically by z + e phi.

    Returns
    -------
    int
        TRACK_OK, or TRACK_LOAD_OUTSIDE when x is outside the segment (out is zero).
    """
    for s in range(2):
        for j in range(6):
            out[s, j] = 0.0
    if not (x > 0.0 and x < track.length):
        return TRACK_LOAD_OUTSIDE
    theta = math.pi * x / track.length
    c1 = math.cos(theta)
    s1 = math.sin(theta)
    sk = s1
    ck = c1
    xr = st.rail_x
    vr = st.rail_v
    for k in range(track.n_modes):
        for s in range(2):
            for f in range(3):
                out[s, f] += xr[f, s, k] * sk
                out[s, 3 + f] += vr[f, s, k] * sk
        sk, ck = sk * c1 + ck * s1, ck * c1 - sk * s1
    h = track.head_height
    for s in range(2):
        out[s, 0] -= h * out[s, 2]
        out[s, 3] -= h * out[s, 5]
    return TRACK_OK


# Flat kernels.  numba passes a NamedTuple argument field by field: every array as its seven
# words, so (track, st) make about 310 arguments per call of a kernel the compiler does not
# inline, whatever few of them it reads.  The step's leaf kernels therefore take the arrays and
# numbers they use (``_name_flat``); ``_name(track, st, ...)``, inlined into its callers, picks
# them from the model.  The same operations in the same order: the same results, bit for bit
# (the gain per step: BENCHMARKS.md, speed round two).

SINE_BLOCK = 8
"""Modes per block of the mode-shape recurrence (independent lanes for the vector unit)."""


@njit(refcount=False)
def _mode_sines(track, x, sn, cs):
    """sn[k] = sin((k + 1) theta), theta = pi x / L, for k < n_modes (cs: the cosines, scratch).

    The first SINE_BLOCK terms come from the angle-addition recurrence, the rest from rotating
    the term SINE_BLOCK places back by SINE_BLOCK theta, so that the recurrence runs in
    SINE_BLOCK independent lanes; its round-off grows like (n_modes / SINE_BLOCK) eps.  The step
    computes the same recurrence for all wheels at once (:func:`_load_sines`); this one-position
    form is its reference (tests/test_track_fast_paths.py checks the two bit for bit).
    """
    nm = track.n_modes
    theta = math.pi * x / track.length
    c1 = math.cos(theta)
    s1 = math.sin(theta)
    sk = s1
    ck = c1
    for k in range(min(nm, SINE_BLOCK)):
        sn[k] = sk
        cs[k] = ck
        sk, ck = sk * c1 + ck * s1, ck * c1 - sk * s1
    cb = math.cos(SINE_BLOCK * theta)
    sb = math.sin(SINE_BLOCK * theta)
    for k in range(SINE_BLOCK, nm):
        sn[k] = sn[k - SINE_BLOCK] * cb + cs[k - SINE_BLOCK] * sb
        cs[k] = cs[k - SINE_BLOCK] * cb - sn[k - SINE_BLOCK] * sb


@njit(refcount=False)
def _load_sines_flat(length, nm, cos_t, load_gain, load_n, sn, sin_t, load_x, x_loads):
    """Mode shapes sin((k + 1) pi x_j / L) of the loads at x_loads into load_sin (cached).

    Returns False when there are more loads than cache slots (nothing cached).  Positions
    outside (0, L) get their sines too; callers skip them.
    """
    n = x_loads.shape[0]
    if n > load_x.shape[0]:
        load_n[0] = 0
        return False
    if load_n[0] == n:
        same = True
        for j in range(n):
            if load_x[j] != x_loads[j]:
                same = False
        if same:
            return True
    # _mode_sines for every load, the loads side by side (the same operations per load and mode,
    # so the same bits, tests; four loads as four lanes: 1.7 -> 1.1 us per step): the first
    # SINE_BLOCK terms by the angle-addition recurrence, then each from the one SINE_BLOCK back
    m0 = min(nm, SINE_BLOCK)
    for j in range(n):
        theta = math.pi * x_loads[j] / length
        c1 = math.cos(theta)
        s1 = math.sin(theta)
        sk = s1
        ck = c1
        for k in range(m0):
            sin_t[k, j] = sk
            cos_t[k, j] = ck
            sk, ck = sk * c1 + ck * s1, ck * c1 - sk * s1
        load_gain[j, 0, 0] = math.cos(SINE_BLOCK * theta)  # scratch (the loads' factors come later)
        load_gain[j, 0, 1] = math.sin(SINE_BLOCK * theta)
        load_x[j] = x_loads[j]
    g = load_gain
    j0 = 0
    while j0 + 4 <= n:  # four loads as four lanes
        cb0, cb1, cb2, cb3 = g[j0, 0, 0], g[j0 + 1, 0, 0], g[j0 + 2, 0, 0], g[j0 + 3, 0, 0]
        sb0, sb1, sb2, sb3 = g[j0, 0, 1], g[j0 + 1, 0, 1], g[j0 + 2, 0, 1], g[j0 + 3, 0, 1]
        for k in range(SINE_BLOCK, nm):
            b = k - SINE_BLOCK
            s0, s1_, s2, s3 = sin_t[b, j0], sin_t[b, j0 + 1], sin_t[b, j0 + 2], sin_t[b, j0 + 3]
            c0, c1_, c2, c3 = cos_t[b, j0], cos_t[b, j0 + 1], cos_t[b, j0 + 2], cos_t[b, j0 + 3]
            sin_t[k, j0] = s0 * cb0 + c0 * sb0
            sin_t[k, j0 + 1] = s1_ * cb1 + c1_ * sb1
            sin_t[k, j0 + 2] = s2 * cb2 + c2 * sb2
            sin_t[k, j0 + 3] = s3 * cb3 + c3 * sb3
            cos_t[k, j0] = c0 * cb0 - s0 * sb0
            cos_t[k, j0 + 1] = c1_ * cb1 - s1_ * sb1
            cos_t[k, j0 + 2] = c2 * cb2 - s2 * sb2
            cos_t[k, j0 + 3] = c3 * cb3 - s3 * sb3
        j0 += 4
    for j in range(j0, n):
        cb = g[j, 0, 0]
        sb = g[j, 0, 1]
        for k in range(SINE_BLOCK, nm):
            sin_t[k, j] = sin_t[k - SINE_BLOCK, j] * cb + cos_t[k - SINE_BLOCK, j] * sb
            cos_t[k, j] = cos_t[k - SINE_BLOCK, j] * cb - sin_t[k - SINE_BLOCK, j] * sb
    for j in range(n):
        for k in range(nm):
            sn[j, k] = sin_t[k, j]
    load_n[0] = n
    return True


@njit(inline="always")
def _load_sines(track, st, x_loads):
    """:func:`_load_sines_flat` with its arrays and numbers taken from the model."""
    return _load_sines_flat(track.length, track.n_modes, st.load_cos_t, st.load_gain, st.load_n, st.load_sin,
                            st.load_sin_t, st.load_x, x_loads)


@njit(refcount=False)
def _head_sums_flat(nm, sn, sin_t, vr, xr, n, out):
    """out[j, s, f] = sum_k rail_x[f, s, k] sin_jk, out[j, s, 3 + f] the same for rail_v.

    Four loads at a time run as independent lanes over the transposed mode shapes, each a plain
    sum in mode order (the order of :func:`rail_at`); IEEE arithmetic throughout, so that the
    result does not depend on how the compiler arranged the code.
    """
    j0 = 0
    while j0 + 4 <= n:
        for s in range(2):
            for f in range(3):
                a0 = a1 = a2 = a3 = 0.0
                b0 = b1 = b2 = b3 = 0.0
                for k in range(nm):
                    x = xr[f, s, k]
                    v = vr[f, s, k]
                    a0 += x * sin_t[k, j0]
                    a1 += x * sin_t[k, j0 + 1]
                    a2 += x * sin_t[k, j0 + 2]
                    a3 += x * sin_t[k, j0 + 3]
                    b0 += v * sin_t[k, j0]
                    b1 += v * sin_t[k, j0 + 1]
                    b2 += v * sin_t[k, j0 + 2]
                    b3 += v * sin_t[k, j0 + 3]
                out[j0, s, f] = a0
                out[j0 + 1, s, f] = a1
                out[j0 + 2, s, f] = a2
                out[j0 + 3, s, f] = a3
                out[j0, s, 3 + f] = b0
                out[j0 + 1, s, 3 + f] = b1
                out[j0 + 2, s, 3 + f] = b2
                out[j0 + 3, s, 3 + f] = b3
        j0 += 4
    for j in range(j0, n):
        for s in range(2):
            for f in range(3):
                a = 0.0
                b = 0.0
                for k in range(nm):
                    a += xr[f, s, k] * sn[j, k]
                    b += vr[f, s, k] * sn[j, k]
                out[j, s, f] = a
                out[j, s, 3 + f] = b


@njit(inline="always")
def _head_sums(track, st, n, out):
    """:func:`_head_sums_flat` with its arrays and numbers taken from the model."""
    return _head_sums_flat(track.n_modes, st.load_sin, st.load_sin_t, st.rail_v, st.rail_x, n, out)


@njit(refcount=False)
def rails_at(track, st, x_loads, out):
    """:func:`rail_at` for several track positions at once (the wheelsets of one step).

    Parameters
    ----------
    track : TrackModel
    st : TrackState
        Its mode-shape cache is filled for ``x_loads``, so that the following
        :func:`track_update` with the same positions does not recompute it.
    x_loads : float64[n]
        Track positions [m].
    out : float64[n, 2, 6]
        Per position, the rows of :func:`rail_at` (equal to it but for the last bits of the
        mode shapes, which come from a blocked recurrence).

    Returns
    -------
    int
        TRACK_OK, or TRACK_LOAD_OUTSIDE when a position is outside the segment (its rows are zero).
    """
    n = x_loads.shape[0]
    status = TRACK_OK
    if not _load_sines(track, st, x_loads):
        for j in range(n):
            s_j = rail_at(track, st, x_loads[j], out[j])
            if s_j != TRACK_OK:
                status = s_j
        return status
    _head_sums(track, st, n, out)
    h = track.head_height
    for j in range(n):
        xj = x_loads[j]
        if not (xj > 0.0 and xj < track.length):
            status = TRACK_LOAD_OUTSIDE
            for s in range(2):
                for c in range(6):
                    out[j, s, c] = 0.0
        for s in range(2):
            out[j, s, 0] -= h * out[j, s, 2]
            out[j, s, 3] -= h * out[j, s, 5]
    return status


@njit(refcount=False)
def _support_projection_flat(class_layout, mode_class, mode_sign, n_classes, n_modes, vr, xr, uv, ux):
    """Rail displacement / velocity at the supports as DST coefficients (support_x, support_v)."""
    if class_layout == CLASSES_IDENTITY:
        # every mode is its own class with sign +1: the projection is a copy (0 + 1 x = x)
        for f in range(3):
            for s in range(2):
                for r in range(n_classes):
                    ux[f, s, r] = xr[f, s, r]
                    uv[f, s, r] = vr[f, s, r]
        return
    if class_layout == CLASSES_FOLDED:
        # the general sums written out for the folded layout (the same operations in the same
        # order: 0 + 1 x_r, then + (-1) x_(2N - r)), in contiguous loops: 1.8 -> 1.0-1.1 us per step
        n = n_classes
        for f in range(3):
            for s in range(2):
                uxr = ux[f, s]
                uvr = uv[f, s]
                xrr = xr[f, s]
                vrr = vr[f, s]
                for r in range(n):
                    uxr[r] = 0.0 + xrr[r]
                    uvr[r] = 0.0 + vrr[r]
                for k in range(n + 1, n_modes):
                    uxr[2 * n - k] += -xrr[k]
                    uvr[2 * n - k] += -vrr[k]
        return
    # field by field, each class summing its modes in mode order (one contiguous row at a time
    # rather than six rows touched per mode)
    for f in range(3):
        for s in range(2):
            uxr = ux[f, s]
            uvr = uv[f, s]
            xrr = xr[f, s]
            vrr = vr[f, s]
            for r in range(n_classes):
                uxr[r] = 0.0
                uvr[r] = 0.0
            for k in range(n_modes):
                r = mode_class[k]
                if r < 0:
                    continue
                sg = mode_sign[k]
                uxr[r] += sg * xrr[k]
                uvr[r] += sg * vrr[k]


@njit(inline="always")
def _support_projection(track, st):
    """:func:`_support_projection_flat` with its arrays and numbers taken from the model."""
    return _support_projection_flat(track.class_layout, track.mode_class, track.mode_sign, track.n_classes,
                                    track.n_modes, st.rail_v, st.rail_x, st.support_v, st.support_x)


@njit(refcount=False)
def _fastener_forces_flat(h, ch, cv, foot_half_width, kh, kv, n_classes, ns, rail_y, fa, su, sv, uv, ux):
    """Fastener forces on the rails (eq. 23, energy-consistent form) as DST coefficients; ``h`` is
    the foot's lever arm below the shear centre (track.arm_foot), ``ns`` the slab modes."""
    lr2 = foot_half_width * foot_half_width
    for r in range(n_classes):
        sy = sz = sr = 0.0
        vy = vz = vr = 0.0
        if r < ns:  # classes without a slab mode see the slab at rest
            sy, sz, sr = su[0, 0, r], su[1, 0, r], su[2, 0, r]
            vy, vz, vr = sv[0, 0, r], sv[1, 0, r], sv[2, 0, r]
        for s in range(2):
            d = rail_y[s]
            # relative displacements at the fastener: foot lateral, rail seat vertical, roll
            dy = ux[0, s, r] + h * ux[2, s, r] - sy
            dyv = uv[0, s, r] + h * uv[2, s, r] - vy
            dz = ux[1, s, r] - sz - d * sr
            dzv = uv[1, s, r] - vz - d * vr
            dp = ux[2, s, r] - sr
            dpv = uv[2, s, r] - vr
            fy = -kh * dy - ch * dyv
            fz = -kv * dz - cv * dzv
            fa[0, s, r] = fy
            fa[1, s, r] = fz
            # lateral force at the foot, H_ra below the shear centre, plus the vertical pair at +-L_r
            fa[2, s, r] = h * fy - lr2 * (kv * dp + cv * dpv)


@njit(inline="always")
def _fastener_forces(track, st):
    """:func:`_fastener_forces_flat` with its arrays and numbers taken from the model."""
    return _fastener_forces_flat(track.arm_foot, track.ch, track.cv, track.foot_half_width, track.kh, track.kv,
                                 track.n_classes, track.n_slab_modes, track.rail_y, st.fastener, st.slab_u,
                                 st.slab_v, st.support_v, st.support_x)


@njit(refcount=False)
def _rail_modal_part_flat(class_layout, mode_class, mode_sign, nm, damp, rail_field_mass, w2, a, fa, ra, vr, xr):
    """rail_a = -omega^2 x - 2 zeta omega v + fastener / (a m): the free and supported rail."""
    for f in range(3):
        coef = 1.0 / rail_field_mass[f] / a
        for s in range(2):
            if class_layout == CLASSES_IDENTITY:
                for k in range(nm):
                    acc = -w2[f, k] * xr[f, s, k] - damp[f, k] * vr[f, s, k]
                    ra[f, s, k] = acc + fa[f, s, k] * coef
            else:
                for k in range(nm):
                    acc = -w2[f, k] * xr[f, s, k] - damp[f, k] * vr[f, s, k]
                    r = mode_class[k]
                    if r >= 0:
                        acc += mode_sign[k] * fa[f, s, r] * coef
                    ra[f, s, k] = acc


@njit(inline="always")
def _rail_modal_part(track, st):
    """:func:`_rail_modal_part_flat` with its arrays and numbers taken from the model."""
    return _rail_modal_part_flat(track.class_layout, track.mode_class, track.mode_sign, track.n_modes,
                                 track.rail_damp, track.rail_field_mass, track.rail_omega2, track.spacing,
                                 st.fastener, st.rail_a, st.rail_v, st.rail_x)


@njit(refcount=False)
def _load_terms_flat(nm, sn, ra, n, gains):
    """rail_a[f, s, k] += g_j sn_jk for the loads j < n in order (gains[j, f, s]: load j's factor;
    sn_j: its cached mode shapes), four loads per pass over the modes: the same sums as one pass
    per load, a quarter of the passes."""
    for f in range(3):
        for s in range(2):
            row = ra[f, s]
            j0 = 0
            while j0 + 4 <= n:
                g0 = gains[j0, f, s]
                g1 = gains[j0 + 1, f, s]
                g2 = gains[j0 + 2, f, s]
                g3 = gains[j0 + 3, f, s]
                s0 = sn[j0]
                s1 = sn[j0 + 1]
                s2 = sn[j0 + 2]
                s3 = sn[j0 + 3]
                for k in range(nm):
                    row[k] = (((row[k] + g0 * s0[k]) + g1 * s1[k]) + g2 * s2[k]) + g3 * s3[k]
                j0 += 4
            for j in range(j0, n):
                g = gains[j, f, s]
                sj = sn[j]
                for k in range(nm):
                    row[k] += g * sj[k]


@njit(inline="always")
def _load_terms(track, st, n, gains):
    """:func:`_load_terms_flat` with its arrays and numbers taken from the model."""
    return _load_terms_flat(track.n_modes, st.load_sin, st.rail_a, n, gains)


@njit(refcount=False)
def _all_finite(a):
    """True when every entry of ``a`` (float64[3, 2, n]) is finite: x * 0.0 is 0.0 for every
    finite x and NaN otherwise, summed in four independent lanes (a plain sum is one chain of
    dependent additions, the compiler may not reorder it)."""
    t0 = t1 = t2 = t3 = 0.0
    n = a.shape[2]
    for f in range(3):
        for s in range(2):
            row = a[f, s]
            k = 0
            while k + 4 <= n:
                t0 += row[k] * 0.0
                t1 += row[k + 1] * 0.0
                t2 += row[k + 2] * 0.0
                t3 += row[k + 3] * 0.0
                k += 4
            for kk in range(k, n):
                t0 += row[kk] * 0.0
    return math.isfinite((t0 + t1) + (t2 + t3))


@njit(refcount=False)
def _rail_accelerations(track, st, x_loads, loads):
    """A_{n+1} of every rail mode from modal stiffness, fasteners and wheel loads (eqs. 25-27).
    Returns (status, finite): finite is False when an acceleration is not finite."""
    status = TRACK_OK
    nm = track.n_modes
    ra = st.rail_a
    _rail_modal_part(track, st)
    n = x_loads.shape[0]
    scale = 2.0 / track.length
    field_mass = track.rail_field_mass
    if _load_sines(track, st, x_loads):
        gains = st.load_gain
        for j in range(n):
            xj = x_loads[j]
            inside = xj > 0.0 and xj < track.length
            if not inside:  # ignored (a zero factor)
                status = TRACK_LOAD_OUTSIDE
            for f in range(3):
                for s in range(2):
                    gains[j, f, s] = scale * loads[j, s, f] / field_mass[f] if inside else 0.0
        _load_terms(track, st, n, gains)
        return status, _all_finite(ra)
    for j in range(n):
        xj = x_loads[j]
        if not (xj > 0.0 and xj < track.length):
            status = TRACK_LOAD_OUTSIDE
            continue
        g00 = scale * loads[j, 0, 0] / track.rail_field_mass[0]
        g01 = scale * loads[j, 1, 0] / track.rail_field_mass[0]
        g10 = scale * loads[j, 0, 1] / track.rail_field_mass[1]
        g11 = scale * loads[j, 1, 1] / track.rail_field_mass[1]
        g20 = scale * loads[j, 0, 2] / track.rail_field_mass[2]
        g21 = scale * loads[j, 1, 2] / track.rail_field_mass[2]
        theta = math.pi * xj / track.length
        c1 = math.cos(theta)
        s1 = math.sin(theta)
        sk = s1
        ck = c1
        for k in range(nm):
            ra[0, 0, k] += g00 * sk
            ra[0, 1, k] += g01 * sk
            ra[1, 0, k] += g10 * sk
            ra[1, 1, k] += g11 * sk
            ra[2, 0, k] += g20 * sk
            ra[2, 1, k] += g21 * sk
            sk, ck = sk * c1 + ck * s1, ck * c1 - sk * s1
    return status, _all_finite(ra)


@njit(refcount=False)
def track_update(track, st, x_loads, loads, dt):
    """Second half of a step: slab / supporting layer to n + 1 (Newmark), fastener forces, and the
    rail modal accelerations A_{n+1}; A_n moves to rail_a_prev.

    Call after :func:`track_predict` and after the contact forces of step n + 1 are known.

    Parameters
    ----------
    track : TrackModel
    st : TrackState
    x_loads : float64[n]
        Track positions of the n wheelsets [m].
    loads : float64[n, 2, 4]
        Per wheelset, per rail (0 left, 1 right): [Fy, Fz, Mx, e] = lateral and vertical force of
        the wheel ON the rail in the track frame [N] (a wheel pressing down gives Fz < 0), the
        torsional moment about the rail's shear centre [N m] (eq. 24, about +x), and the lateral
        offset of the contact [m] (not needed here: Mx already holds its lever arm).
    dt : float
        Time step [s].

    Returns
    -------
    int
        TRACK_OK; TRACK_LOAD_OUTSIDE when a load lies outside the segment (that load is
        ignored); TRACK_NONFINITE when the new accelerations are not finite.
    """
    ra, rap = st.rail_a, st.rail_a_prev
    for f in range(3):
        for s in range(2):
            for k in range(track.n_modes):
                rap[f, s, k] = ra[f, s, k]
    _support_projection(track, st)
    foundation_step(track, st, dt)
    _fastener_forces(track, st)
    status, finite = _rail_accelerations(track, st, x_loads, loads)
    if not finite:
        return TRACK_NONFINITE
    return status


@njit(refcount=False)
def track_start(track, st, x_loads, loads):
    """Accelerations A_n of the rails (A_{n-1} = A_n) and of the slab / supporting layer for the
    current state and loads, without advancing anything: the start of a run from an arbitrary
    state (after :func:`track_static` they are ~0)."""
    _support_projection(track, st)
    foundation_start(track, st)
    _fastener_forces(track, st)
    status, _ = _rail_accelerations(track, st, x_loads, loads)
    for f in range(3):
        for s in range(2):
            for k in range(track.n_modes):
                st.rail_a_prev[f, s, k] = st.rail_a[f, s, k]
    return status


# ----------------------------------------------------------------------------------------------
# Static equilibrium


@njit
def _static_residual(track, r, xvec, gsum, dsum, out):
    """Residual of the static equations of support class r for unknowns
    xvec = [U (field*2+rail, 6), slab (3), base (3)]."""
    h = track.arm_foot
    lr2 = track.foot_half_width * track.foot_half_width
    a = track.spacing
    has = track.foundation == FOUNDATION_CRTS2 and r < track.n_slab_modes
    sy = xvec[6]
    sz = xvec[7]
    sr = xvec[8]
    f_y = np.zeros(2)
    f_z = np.zeros(2)
    m_x = np.zeros(2)
    for s in range(2):
        d = track.rail_y[s]
        uy = xvec[0 + s]
        uz = xvec[2 + s]
        up = xvec[4 + s]
        f_y[s] = -track.kh * (uy + h * up - sy)
        f_z[s] = -track.kv * (uz - sz - d * sr)
        m_x[s] = h * f_y[s] - lr2 * track.kv * (up - sr)
        # U = G + D F  (modal flexibility of the class)
        out[0 + s] = uy - dsum[0] * f_y[s] - gsum[0, s]
        out[2 + s] = uz - dsum[1] * f_z[s] - gsum[1, s]
        out[4 + s] = up - dsum[2] * m_x[s] - gsum[2, s]
    if has:
        load = np.zeros(3)
        for s in range(2):
            d = track.rail_y[s]
            load[0] -= f_y[s] / a
            load[1] -= f_z[s] / a
            load[2] -= (d * f_z[s] + (m_x[s] - h * f_y[s])) / a
        for f in range(3):
            kf = 0.0
            if f == 0:
                kf = 2.0 * track.kh / a
            elif f == 1:
                kf = 2.0 * track.kv / a
            else:
                kf = 2.0 * track.kv * (track.rail_y[0] ** 2 + lr2) / a
            s_f = xvec[6 + f]
            b_f = xvec[9 + f]
            # slab_k includes the fastener stiffness kf, which the load above already holds
            out[6 + f] = (track.slab_k[f, r, 0, 0] - kf) * s_f + track.slab_k[f, r, 0, 1] * b_f - load[f]
            out[9 + f] = track.slab_k[f, r, 1, 0] * s_f + track.slab_k[f, r, 1, 1] * b_f
    else:
        for j in range(6, 12):
            out[j] = xvec[j]


@njit
def track_static(track, st, x_loads, loads):
    """Set rails, slab and supporting layer to their static deflection under the wheel loads.

    Velocities and accelerations are set to zero (A_n = A_{n-1} = 0), the state of a track in
    equilibrium; the fastener forces in ``st.fastener`` are the static ones.  Arguments as in
    :func:`track_update`.

    Notes
    -----
    Per support class r the static equations are exact and small: the rail modes of the class
    contribute a modal flexibility D_r = sum_k 1 / (a m omega_k^2) between the fastener force
    coefficient and the support displacement, U_r = G_r + D_r F_r, with G_r the deflection the
    wheel loads alone give; with the slab and supporting layer equations this is a 12 x 12
    linear system per class, solved directly.
    """
    nm = track.n_modes
    a = track.spacing
    g = np.zeros((3, 2, nm))  # load projections divided by field mass
    status = TRACK_OK
    scale = 2.0 / track.length
    for j in range(x_loads.shape[0]):
        xj = x_loads[j]
        if not (xj > 0.0 and xj < track.length):
            status = TRACK_LOAD_OUTSIDE
            continue
        theta = math.pi * xj / track.length
        for k in range(nm):
            sk = math.sin((k + 1) * theta)
            for f in range(3):
                for s in range(2):
                    g[f, s, k] += scale * loads[j, s, f] * sk / track.rail_field_mass[f]
    ncls = track.n_classes
    gsum = np.zeros((ncls, 3, 2))
    dsum = np.zeros((ncls, 3))
    for k in range(nm):
        r = track.mode_class[k]
        if r < 0:
            continue
        sg = track.mode_sign[k]
        for f in range(3):
            w2 = track.rail_omega2[f, k]
            dsum[r, f] += 1.0 / (a * track.rail_field_mass[f] * w2)
            for s in range(2):
                gsum[r, f, s] += sg * g[f, s, k] / w2
    mat = np.zeros((12, 12))
    res0 = np.zeros(12)
    res = np.zeros(12)
    unit = np.zeros(12)
    for r in range(ncls):
        unit[:] = 0.0
        _static_residual(track, r, unit, gsum[r], dsum[r], res0)
        for j in range(12):
            unit[:] = 0.0
            unit[j] = 1.0
            _static_residual(track, r, unit, gsum[r], dsum[r], res)
            for i in range(12):
                mat[i, j] = res[i] - res0[i]
        if abs(np.linalg.det(mat)) == 0.0:
            return TRACK_SINGULAR
        sol = np.linalg.solve(mat, -res0)
        for s in range(2):
            for f in range(3):
                st.support_x[f, s, r] = sol[2 * f + s]
        if track.foundation == FOUNDATION_CRTS2 and r < track.n_slab_modes:
            for f in range(3):
                st.slab_u[f, 0, r] = sol[6 + f]
                st.slab_u[f, 1, r] = sol[9 + f]
    for f in range(3):
        for s in range(2):
            for r in range(ncls):
                st.support_v[f, s, r] = 0.0
    st.slab_v[:] = 0.0
    st.slab_a[:] = 0.0
    _fastener_forces(track, st)
    for k in range(nm):
        r = track.mode_class[k]
        for f in range(3):
            w2 = track.rail_omega2[f, k]
            for s in range(2):
                q = g[f, s, k]
                if r >= 0:
                    q += track.mode_sign[k] * st.fastener[f, s, r] / (a * track.rail_field_mass[f])
                st.rail_x[f, s, k] = q / w2
                st.rail_v[f, s, k] = 0.0
                st.rail_a[f, s, k] = 0.0
                st.rail_a_prev[f, s, k] = 0.0
    return status


# ----------------------------------------------------------------------------------------------
# Moving segment


@njit(refcount=False)
def _shift_modes(track, q, n, buf):
    """Replace the amplitudes q[:n] of the modes 1..n by those of the field shifted backwards by
    one transfer (u_new(x) = u_old(x + window_bays a)): q <- T q with the leading n x n block of
    the transfer matrix (:func:`~vtsafety.track.model.window_shift_matrix`)."""
    t_t = track.window_shift
    for k in range(n):
        buf[k] = q[k]
        q[k] = 0.0
    for kp in range(n):
        c = buf[kp]
        for k in range(n):
            q[k] += c * t_t[kp, k]


@njit(refcount=False)
def track_transfer(track, st):
    """Moving segment: carry the whole track state over to the segment shifted forward by
    ``track.window_bays`` fastener bays (the vehicle's track positions drop by that distance).

    Every field (rail displacement, velocity, accelerations A_n and A_{n-1}, slab and supporting
    layer displacement, velocity, acceleration) is, in effect, sampled on the lattice
    x_j = j a / P (j = 1..P M - 1; M bays, P = n_modes // M + 1 points per bay), shifted by
    ``window_bays * P`` points, and projected back
    onto the modes with the discrete sine transform, which is exact on that lattice (the
    composite linear map is the precomputed ``track.window_shift``):
    sum_j sin(k pi j / (P M)) sin(k' pi j / (P M)) = (P M / 2) delta_kk' for k, k' < P M.
    The track entering at the front starts at rest (the far field ahead of the vehicle), the
    stretch leaving at the rear is dropped.  A field that vanishes near both ends and holds
    wavenumbers up to the highest mode is moved exactly; what is lost is the part of the
    field in the dropped stretch and the content the shifted field has above the highest mode
    (both bounded in tests/test_track_window.py).  The fastener forces are recomputed for the
    new state.

    Returns
    -------
    int
        TRACK_OK (also for a fixed segment, where nothing is done), TRACK_NONFINITE.
    """
    if track.window_bays <= 0:
        return TRACK_OK
    buf = st.window_buf
    nm = track.n_modes
    ns = track.n_slab_modes
    for f in range(3):
        for s in range(2):
            _shift_modes(track, st.rail_x[f, s], nm, buf)
            _shift_modes(track, st.rail_v[f, s], nm, buf)
            _shift_modes(track, st.rail_a[f, s], nm, buf)
            _shift_modes(track, st.rail_a_prev[f, s], nm, buf)
            if ns > 0:
                _shift_modes(track, st.slab_u[f, s], ns, buf)
                _shift_modes(track, st.slab_v[f, s], ns, buf)
                _shift_modes(track, st.slab_a[f, s], ns, buf)
    st.load_n[0] = 0  # the cached mode shapes belong to the old segment positions
    _support_projection(track, st)
    _fastener_forces(track, st)
    for f in range(3):
        for s in range(2):
            for k in range(nm):
                if not (math.isfinite(st.rail_x[f, s, k]) and math.isfinite(st.rail_v[f, s, k])):
                    return TRACK_NONFINITE
    return TRACK_OK


# ----------------------------------------------------------------------------------------------
# Diagnostics


@njit
def fastener_force_at(track, st, i_support, out):
    """Force of fastener ``i_support`` (1..N, at x = i a) ON the left / right rail.

    out : float64[2, 3]: [Fy, Fz, Mx] per rail [N, N, N m], from the last update / static solve.
    """
    m = track.n_supports + 1
    for s in range(2):
        for f in range(3):
            out[s, f] = 0.0
    for r in range(track.n_classes):
        sk = math.sin((r + 1) * math.pi * i_support / m)
        for s in range(2):
            for f in range(3):
                out[s, f] += st.fastener[f, s, r] * sk


@njit
def track_energy(track, st):
    """Mechanical energy of the track [J]: rail and slab kinetic and strain energy, fasteners,
    mortar and subgrade (Parseval on the modes and, for the fasteners, on the supports)."""
    half_l = 0.5 * track.length
    energy = 0.0
    for f in range(3):
        mf = track.rail_field_mass[f]
        for s in range(2):
            for k in range(track.n_modes):
                v = st.rail_v[f, s, k]
                x = st.rail_x[f, s, k]
                energy += 0.5 * mf * half_l * (v * v + track.rail_omega2[f, k] * x * x)
    # fasteners: sum_i 1/2 k delta_i^2 = 1/2 k (M / 2) sum_r delta_r^2
    _support_projection(track, st)
    ux = st.support_x
    h = track.arm_foot
    lr2 = track.foot_half_width * track.foot_half_width
    half_m = 0.5 * (track.n_supports + 1)
    for r in range(track.n_classes):
        sy = sz = sr = 0.0
        if r < track.n_slab_modes:
            sy, sz, sr = st.slab_u[0, 0, r], st.slab_u[1, 0, r], st.slab_u[2, 0, r]
        for s in range(2):
            d = track.rail_y[s]
            dy = ux[0, s, r] + h * ux[2, s, r] - sy
            dz = ux[1, s, r] - sz - d * sr
            dp = ux[2, s, r] - sr
            energy += 0.5 * half_m * (track.kh * dy * dy + track.kv * dz * dz + track.kv * lr2 * dp * dp)
    # slab / supporting layer: slab_k minus the fastener part (counted above)
    a = track.spacing
    for f in range(3):
        if f == 0:
            kf = 2.0 * track.kh / a
        elif f == 1:
            kf = 2.0 * track.kv / a
        else:
            kf = 2.0 * track.kv * (track.rail_y[0] ** 2 + lr2) / a
        for r in range(track.n_slab_modes):
            u0 = st.slab_u[f, 0, r]
            u1 = st.slab_u[f, 1, r]
            v0 = st.slab_v[f, 0, r]
            v1 = st.slab_v[f, 1, r]
            kin = track.slab_mass[f, 0] * v0 * v0 + track.slab_mass[f, 1] * v1 * v1
            pot = (track.slab_k[f, r, 0, 0] - kf) * u0 * u0 + 2.0 * track.slab_k[f, r, 0, 1] * u0 * u1
            pot += track.slab_k[f, r, 1, 1] * u1 * u1
            energy += 0.5 * half_l * (kin + pot)
    return energy


__all__ = [
    "TRACK_OK", "TRACK_LOAD_OUTSIDE", "TRACK_NONFINITE", "TRACK_SINGULAR", "STATUS_TEXT",
    "track_positions", "track_predict", "rail_at", "rails_at", "track_update", "track_start", "track_static",
    "slab_at", "fastener_force_at", "track_energy", "track_transfer",
]
