"""The track foundation below the fasteners: one seam, chosen by code (``TrackModel.foundation``).

Registered foundations (:data:`FOUNDATIONS`, by the name ``TrackParams.slab_model`` gives):

* ``"rigid"`` (:data:`FOUNDATION_RIGID`): the fasteners stand on a rigid base;
* ``"crts2"`` (:data:`FOUNDATION_CRTS2`): CRTS II slab and supporting layer as beams on
  spring-damper layers, in the rails' sine modes, advanced by average-acceleration Newmark
  (vtsafety.integrators) under the fastener load, the fastener's dependence on the slab implicit.

The rail step calls :func:`foundation_step` (to n + 1, from the rail state in ``support_x`` /
``support_v``) and :func:`foundation_start` (consistent accelerations at a run's start); both
dispatch on the code, so that a new foundation (ballast, a bridge) is a new code, its arrays in
:class:`~vtsafety.track.model.TrackModel` and its two branches here, with the kernels' numba
types unchanged.
"""

from __future__ import annotations

import math

from vtsafety._jit import njit
from vtsafety.integrators import newmark_coefficients, newmark_state

FOUNDATION_RIGID = 0
FOUNDATION_CRTS2 = 1
FOUNDATIONS = {"crts2": FOUNDATION_CRTS2, "rigid": FOUNDATION_RIGID}


@njit(refcount=False)
def foundation_step(track, st, dt):
    """Advance the foundation from n to n + 1 under the fastener load of the rail state in
    ``st.support_x`` / ``st.support_v``."""
    if track.foundation == FOUNDATION_CRTS2:
        _slab_newmark(track, st, dt)


@njit(refcount=False)
def foundation_start(track, st):
    """The foundation's accelerations from its equations of motion at the current state."""
    if track.foundation == FOUNDATION_CRTS2:
        _slab_consistent_acceleration(track, st)


@njit(refcount=False)
def _newmark_cache(track, st, dt):
    """Inverse effective stiffness K + 4/dt^2 M + 2/dt C of every slab mode (average acceleration)."""
    a0, a1, _, _ = newmark_coefficients(dt)
    inv = st.newmark_inv
    for f in range(3):
        for r in range(track.n_slab_modes):
            k11 = track.slab_k[f, r, 0, 0] + a0 * track.slab_mass[f, 0] + a1 * track.slab_c[f, r, 0, 0]
            k12 = track.slab_k[f, r, 0, 1] + a1 * track.slab_c[f, r, 0, 1]
            k21 = track.slab_k[f, r, 1, 0] + a1 * track.slab_c[f, r, 1, 0]
            k22 = track.slab_k[f, r, 1, 1] + a0 * track.slab_mass[f, 1] + a1 * track.slab_c[f, r, 1, 1]
            det = k11 * k22 - k12 * k21
            inv[f, 0, 0, r] = k22 / det
            inv[f, 0, 1, r] = -k12 / det
            inv[f, 1, 0, r] = -k21 / det
            inv[f, 1, 1, r] = k11 / det
    st.newmark_dt[0] = dt


@njit(inline="always")
def _rail_side_load(kh, ch, kv, cv, h, foot_half_width, rail_y, ux, uv, f, r):
    """The rail-driven part of the fastener load on slab mode r, field f, times the spacing a
    (divided by a: the load per unit length [N/m or N m/m]; the part of the fastener driven
    by the slab itself sits in slab_k / slab_c)."""
    lr2 = foot_half_width * foot_half_width
    total = 0.0
    if f == 0:
        for s in range(2):
            total += kh * (ux[0, s, r] + h * ux[2, s, r]) + ch * (uv[0, s, r] + h * uv[2, s, r])
    elif f == 1:
        for s in range(2):
            total += kv * ux[1, s, r] + cv * uv[1, s, r]
    else:
        for s in range(2):
            d = rail_y[s]
            total += kv * (d * ux[1, s, r] + lr2 * ux[2, s, r])
            total += cv * (d * uv[1, s, r] + lr2 * uv[2, s, r])
    return total


@njit(refcount=False)
def _slab_newmark_field_flat(kh, ch, kv, cv, h, foot_half_width, rail_y, spacing, c, slab_mass, n_slab_modes, u, v,
                             acc, ux, uv, inv, dt, f):
    """:func:`_slab_newmark` for one field (a loop over the slab modes with no branch inside), given
    the arrays and numbers it uses rather than the model's NamedTuples (vtsafety.track.kernels,
    "Flat kernels")."""
    a0, a1, a2, hdt = newmark_coefficients(dt)
    inv_a = 1.0 / spacing
    m0 = slab_mass[f, 0]
    m1 = slab_mass[f, 1]
    for r in range(n_slab_modes):
        p0 = _rail_side_load(kh, ch, kv, cv, h, foot_half_width, rail_y, ux, uv, f, r) * inv_a
        u0, u1 = u[f, 0, r], u[f, 1, r]
        v0, v1 = v[f, 0, r], v[f, 1, r]
        w0, w1 = acc[f, 0, r], acc[f, 1, r]
        # rhs = F + M (a0 u + a2 v + a) + C (a1 u + v)
        q0 = a1 * u0 + v0
        q1 = a1 * u1 + v1
        rhs0 = p0 + m0 * (a0 * u0 + a2 * v0 + w0)
        rhs0 += c[f, 0, 0, r] * q0 + c[f, 0, 1, r] * q1
        rhs1 = m1 * (a0 * u1 + a2 * v1 + w1)
        rhs1 += c[f, 1, 0, r] * q0 + c[f, 1, 1, r] * q1
        n0 = inv[f, 0, 0, r] * rhs0 + inv[f, 0, 1, r] * rhs1
        n1 = inv[f, 1, 0, r] * rhs0 + inv[f, 1, 1, r] * rhs1
        v[f, 0, r], na0 = newmark_state(n0, u0, v0, w0, a0, a2, hdt)
        v[f, 1, r], na1 = newmark_state(n1, u1, v1, w1, a0, a2, hdt)
        u[f, 0, r] = n0
        u[f, 1, r] = n1
        acc[f, 0, r] = na0
        acc[f, 1, r] = na1


@njit(inline="always")
def _slab_newmark_field(track, st, dt, f):
    """:func:`_slab_newmark_field_flat` with its arrays and numbers taken from the model."""
    return _slab_newmark_field_flat(track.kh, track.ch, track.kv, track.cv, track.arm_foot, track.foot_half_width,
                                    track.rail_y, track.spacing, track.slab_c_t, track.slab_mass,
                                    track.n_slab_modes, st.slab_u, st.slab_v, st.slab_a, st.support_x,
                                    st.support_v, st.newmark_inv, dt, f)


@njit(refcount=False)
def _slab_newmark(track, st, dt):
    """Advance slab and supporting layer by one average-acceleration Newmark step (beta = 1/4,
    gamma = 1/2) under the fastener load of the rail state in support_x / support_v, the
    fastener's dependence on the slab itself treated implicitly."""
    if st.newmark_dt[0] != dt:
        _newmark_cache(track, st, dt)
    # the field as a constant: numba types it as a literal and compiles the loop once per field,
    # with the field's indices folded in (a loop over the fields compiles it once, 1 s less from
    # an empty cache, but the step costs 1.2 us more: 2.3 -> 3.5 us for slab and base)
    _slab_newmark_field(track, st, dt, 0)
    _slab_newmark_field(track, st, dt, 1)
    _slab_newmark_field(track, st, dt, 2)


@njit(refcount=False)
def _slab_consistent_acceleration(track, st):
    """Slab / supporting layer accelerations from the equations of motion at the current state
    (M a = F - C v - K u), so that a Newmark run starts consistently (second order)."""
    for f in range(3):
        for r in range(track.n_slab_modes):
            p0 = _rail_side_load(track.kh, track.ch, track.kv, track.cv, track.arm_foot, track.foot_half_width,
                                 track.rail_y, st.support_x, st.support_v, f, r) / track.spacing
            u0, u1 = st.slab_u[f, 0, r], st.slab_u[f, 1, r]
            v0, v1 = st.slab_v[f, 0, r], st.slab_v[f, 1, r]
            k, c = track.slab_k, track.slab_c
            r0 = p0 - (k[f, r, 0, 0] * u0 + k[f, r, 0, 1] * u1 + c[f, r, 0, 0] * v0 + c[f, r, 0, 1] * v1)
            r1 = -(k[f, r, 1, 0] * u0 + k[f, r, 1, 1] * u1 + c[f, r, 1, 0] * v0 + c[f, r, 1, 1] * v1)
            st.slab_a[f, 0, r] = r0 / track.slab_mass[f, 0]
            st.slab_a[f, 1, r] = r1 / track.slab_mass[f, 1]



@njit
def slab_at(track, st, x, out):
    """Slab (row 0) and supporting layer (row 1) [y, z, roll, y_dot, z_dot, roll_dot] at x.

    out : float64[2, 6]; zeros for a rigid foundation.
    """
    for i in range(2):
        for j in range(6):
            out[i, j] = 0.0
    for r in range(track.n_slab_modes):
        sk = math.sin((r + 1) * math.pi * x / track.length)
        for layer in range(2):
            for f in range(3):
                out[layer, f] += st.slab_u[f, layer, r] * sk
                out[layer, 3 + f] += st.slab_v[f, layer, r] * sk


__all__ = ["FOUNDATIONS", "FOUNDATION_CRTS2", "FOUNDATION_RIGID", "foundation_start", "foundation_step", "slab_at"]
