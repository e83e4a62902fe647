"""Moving track segment (TrackParams.window_length > 0): the transfer and the coupled run.

What the transfer must conserve, and what it cannot
---------------------------------------------------
``track_transfer`` samples every field on the support lattice, shifts it by whole bays and
projects it back onto the modes.  With one rail mode per support the modes span every lattice
sequence, so the transfer is an exact shift of the support values, and the static field of
a beam on discrete supports (which decays exponentially away from the loads) is moved with
nothing lost.  With the default mode count (half the supports) the modal series stops at a
wavenumber where the static compliance is still ~1/4 of its low-wavenumber value; that sharp
cut gives the field of a point load a Gibbs tail decaying only like 1/distance, through the
images in the simply supported ends.  A wheel then sees an apparent stiffness ripple of
period two bays whose size depends on its distance from the ends (~1/L mid-segment): a
property of any finite segment with that truncation, the fixed one included, not a loss of
the transfer.  The tests separate the two effects.
"""

from __future__ import annotations

import numpy as np
import pytest

from vtsafety.errors import ConfigError
from vtsafety.track import (
    TrackParams,
    build_track,
    new_track_state,
    rail_at,
    slab_at,
    track_energy,
    track_predict,
    track_static,
    track_transfer,
    track_update,
)

V350 = 350.0 / 3.6
OFFSETS = np.array([0.0, 2.5, 17.5, 20.0])


def _loads():
    loads = np.zeros((4, 2, 4))
    loads[:, :, 1] = -70e3
    loads[:, 0, 0] = 5e3
    loads[:, 1, 0] = -5e3
    loads[:, :, 2] = 300.0
    return loads


def _window(length, *, per_support=False, step=10.0, slab="crts2"):
    p = TrackParams(window_length=length, window_step=step, vehicle_length=20.0, slab_model=slab)
    tm = build_track(p)
    if per_support:
        tm = build_track(p._replace(n_rail_modes=tm.n_supports))
    return tm


def test_fixed_segment_has_no_window_and_transfer_is_a_no_op():
    tm = build_track(TrackParams(run_length=50.0))
    assert tm.window_bays == 0 and tm.window_shift.shape == (0, 0)
    st = new_track_state(tm)
    track_static(tm, st, tm.x_start - OFFSETS, _loads())
    before = [a.copy() for a in st]
    assert track_transfer(tm, st) == 0
    for a, b in zip(before, st):
        assert np.array_equal(a, b)


def test_window_layout_and_errors():
    tm = _window(160.0)
    a = tm.spacing
    assert tm.length == pytest.approx(256 * a)
    assert tm.window_bays == 16  # 10 m = 16 bays of 0.625 m
    rear = tm.x_start - 20.0
    front = tm.length - tm.x_start
    # margins behind and ahead of the vehicle over one transfer cycle
    assert rear >= 20.0 and front - tm.window_bays * a >= rear - 1e-9
    assert abs(rear / a - round(rear / a)) < 1e-9  # the wheels keep their place in the bay
    with pytest.raises(ConfigError, match="window_length"):
        build_track(TrackParams(window_length=60.0, vehicle_length=20.0))
    with pytest.raises(ConfigError, match="window_step"):
        build_track(TrackParams(window_length=160.0, window_step=0.3))


def test_transfer_is_an_exact_shift_of_the_support_lattice():
    # one mode per support: the modes span every sequence on the supports, so the transfer must
    # move the support values by exactly window_bays supports (round-off only) and bring in
    # zeros at the front; random state, rails and slab, displacement and velocity
    tm = _window(100.0, per_support=True)
    st = new_track_state(tm)
    rng = np.random.default_rng(7)
    for arr in (st.rail_x, st.rail_v, st.rail_a, st.rail_a_prev, st.slab_u, st.slab_v, st.slab_a):
        arr[:] = rng.standard_normal(arr.shape) * 1e-4
    n, m = tm.n_supports, tm.window_bays
    out = np.zeros((2, 6))

    def samples(state):
        r = np.zeros((n, 2, 6))
        s = np.zeros((n, 2, 6))
        for i in range(n):
            rail_at(tm, state, (i + 1) * tm.spacing, out)
            r[i] = out
            slab_at(tm, state, (i + 1) * tm.spacing, out)
            s[i] = out
        return r, s

    r0, s0 = samples(st)
    assert track_transfer(tm, st) == 0
    r1, s1 = samples(st)
    scale = np.abs(r0).max()
    # DST-I of a few hundred points in float64: ~1e-15 relative per operation
    assert np.max(np.abs(r1[: n - m] - r0[m:])) < 1e-12 * scale * n
    assert np.max(np.abs(r1[n - m:])) < 1e-12 * scale * n
    assert np.max(np.abs(s1[: n - m] - s0[m:])) < 1e-12 * scale * n
    assert np.max(np.abs(s1[n - m:])) < 1e-12 * scale * n


def _static_pair(tm):
    """(state after a transfer of the static state under the wheels one step ahead, static state
    at the wheels' new position)."""
    d = tm.window_bays * tm.spacing
    loads = _loads()
    moved = new_track_state(tm)
    assert track_static(tm, moved, tm.x_start + d - OFFSETS, loads) == 0
    assert track_transfer(tm, moved) == 0
    fresh = new_track_state(tm)
    assert track_static(tm, fresh, tm.x_start - OFFSETS, loads) == 0
    return moved, fresh


def _wheel_error(tm, a, b):
    o1 = np.zeros((2, 6))
    o2 = np.zeros((2, 6))
    err = np.zeros(3)
    peak = np.zeros(3)
    for x in tm.x_start - OFFSETS:
        rail_at(tm, a, x, o1)
        rail_at(tm, b, x, o2)
        err = np.maximum(err, np.abs(o1[:, :3] - o2[:, :3]).max(axis=0))
        peak = np.maximum(peak, np.abs(o2[:, :3]).max(axis=0))
    return err / peak


def test_static_field_moved_by_a_transfer_one_mode_per_support():
    # the static field decays exponentially (rail: 1/beta ~ 1 m; slab/base laterally ~ 5 m), so
    # at 60+ m from the ends nothing is cut: the moved field equals the static solution at the
    # new position to what the far tails hold (measured ~2e-7); 1e-5 leaves margin
    tm = _window(160.0, per_support=True)
    moved, fresh = _static_pair(tm)
    assert np.all(_wheel_error(tm, moved, fresh) < 1e-5)
    xs = np.arange(0.5, tm.length, 0.1)
    o1, o2 = np.zeros((2, 6)), np.zeros((2, 6))
    diff = peak = 0.0
    for x in xs:
        slab_at(tm, moved, x, o1)
        slab_at(tm, fresh, x, o2)
        diff = max(diff, np.abs(o1[:, :3] - o2[:, :3]).max())
        peak = max(peak, np.abs(o2[:, :3]).max())
    assert diff < 1e-5 * peak
    e_moved, e_fresh = track_energy(tm, moved), track_energy(tm, fresh)
    assert e_moved == pytest.approx(e_fresh, rel=1e-6)  # measured 8e-9


def test_static_field_default_modes_differs_by_the_truncation_tail_only():
    # default mode count: the difference is the 1/distance Gibbs tail of the truncated series
    # (see the module docstring); small, and shrinking with the segment length
    errs = []
    for length in (160.0, 250.0):
        tm = _window(length)
        moved, fresh = _static_pair(tm)
        errs.append(_wheel_error(tm, moved, fresh).max())
        energy = track_energy(tm, moved) / track_energy(tm, fresh) - 1.0
        assert abs(energy) < 1e-3  # measured -4.6e-4 (160 m), -1.9e-4 (250 m)
    assert errs[0] < 1e-3  # measured 4.4e-4 of the deflection under the wheels
    assert errs[1] < 0.6 * errs[0]  # measured ratio 0.40


@pytest.mark.parametrize("per_support", [True, False])
def test_energy_does_not_jump_at_a_transfer(per_support):
    # four wheel loads running at 350 km/h over the slab track with a 60 Hz vertical and 7 Hz
    # lateral modulation (a dynamic field that radiates), 2 s = 19 transfers
    tm = _window(160.0, per_support=per_support)
    st = new_track_state(tm)
    base = _loads()
    x0 = tm.x_start - OFFSETS
    track_static(tm, st, x0, base)
    dt = 1e-4
    d = tm.window_bays * tm.spacing
    shift = 0.0
    loads = base.copy()
    jumps = []
    phase = np.arange(4)[:, None]
    for n in range(20000):
        c = 0.5 if n else 0.0
        track_predict(tm, st, dt, c, c)
        xl = x0 + V350 * (n + 1) * dt + shift
        t = (n + 1) * dt
        loads[:, :, 1] = base[:, :, 1] * (1.0 + 0.1 * np.sin(2 * np.pi * 60.0 * t + phase))
        loads[:, :, 0] = base[:, :, 0] * (1.0 + 0.5 * np.sin(2 * np.pi * 7.0 * t))
        assert track_update(tm, st, xl, loads, dt) == 0
        if xl[0] >= tm.x_start + d:
            e1 = track_energy(tm, st)
            assert track_transfer(tm, st) == 0
            jumps.append(track_energy(tm, st) / e1 - 1.0)
            shift -= d
    jumps = np.array(jumps)
    assert jumps.size >= 15
    if per_support:
        # only what sat in the dropped rear 10 m (60+ m behind the last wheel) leaves
        # (measured |jump| <= 5e-8)
        assert np.max(np.abs(jumps)) < 1e-6
    else:
        # the truncation tail (static test above): same order (measured -4.1e-4 .. -4.7e-4)
        assert np.max(np.abs(jumps)) < 1e-3
