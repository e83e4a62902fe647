"""The fast paths of the track step agree with the direct formulas they replace.

The step loop evaluates the mode shapes sin(k pi x / L) once per wheel and step (blocked
recurrence, cached for the wheel loads), sums the rail heads with vectorised (reordered) sums,
copies instead of projecting when every mode is its own support class, and moves the state of
a moving segment with a precomputed transfer matrix.  Each is checked here against an
independent computation: numpy's sine, the single-point :func:`rail_at`, the general class
projection, and the explicit sample-shift-project of the transfer lattice.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from vtsafety.track import (
    TrackParams,
    build_track,
    new_track_state,
    rail_at,
    rails_at,
    track_predict,
    track_start,
    track_static,
    track_update,
)
from vtsafety.track.kernels import _mode_sines
from vtsafety.track.model import CLASSES_FOLDED, CLASSES_GENERAL, CLASSES_IDENTITY, LOAD_SLOTS, window_shift_matrix

OFFSETS = np.array([0.0, 2.5, 17.5, 20.0])


def _random_state(tm, seed=3):
    st = new_track_state(tm)
    rng = np.random.default_rng(seed)
    for arr in (st.rail_x, st.rail_v, st.rail_a, st.rail_a_prev, st.slab_u, st.slab_v, st.slab_a):
        arr[:] = rng.standard_normal(arr.shape) * 1e-4
    return st


def _loads(n):
    loads = np.zeros((n, 2, 4))
    loads[:, :, 1] = -70e3
    loads[:, 0, 0] = 5e3
    loads[:, 1, 0] = -4e3
    loads[:, :, 2] = 300.0
    return loads


@pytest.mark.parametrize("window", [0.0, 250.0])
def test_mode_sines_match_numpy(window):
    # reference in extended precision (the float64 argument k pi x / L alone would carry an
    # error of ~k eps); the recurrence seeds the first 8 terms, then 8 lanes rotate by 8 theta,
    # each rotation adding a few ulps: bound 2 eps per mode, 2e-13 for the ~1000 modes of a
    # fixed segment over the paper's run, against rail fields that matter at 1e-6 relative
    tm = build_track(TrackParams(window_length=window, window_step=10.0, vehicle_length=20.0,
                                 run_length=1100.0))
    sn = np.zeros(tm.n_modes)
    cs = np.zeros(tm.n_modes)
    k = np.arange(1, tm.n_modes + 1, dtype=np.longdouble)
    pi = np.longdouble("3.14159265358979323846264338327950288")
    for x in (0.3, tm.x_start, 0.5 * tm.length + 0.01, tm.length - 0.2):
        _mode_sines(tm, x, sn, cs)
        ref = np.sin(k * pi * np.longdouble(x) / np.longdouble(tm.length))
        assert float(np.max(np.abs(sn - ref))) < 2.0 * np.finfo(float).eps * tm.n_modes


@pytest.mark.parametrize("n_loads", [1, 4, 5, LOAD_SLOTS])
def test_cached_mode_shapes_are_those_of_one_load(n_loads):
    # the cache computes the loads side by side (four lanes); each load's shapes must be those
    # of _mode_sines for its position alone, bit for bit, in both layouts
    from vtsafety.track.kernels import _load_sines

    tm = build_track(TrackParams(window_length=160.0, window_step=10.0, vehicle_length=20.0, n_rail_modes=408))
    st = new_track_state(tm)
    x = tm.x_start - np.linspace(0.0, 20.0, n_loads) - 0.0123
    assert _load_sines(tm, st, x)
    sn = np.zeros(tm.n_modes)
    cs = np.zeros(tm.n_modes)
    for j in range(n_loads):
        _mode_sines(tm, x[j], sn, cs)
        assert np.array_equal(st.load_sin[j], sn)
        assert np.array_equal(st.load_sin_t[:, j], sn)


@pytest.mark.parametrize("n_loads", [4, LOAD_SLOTS + 1])
def test_rails_at_equals_rail_at(n_loads):
    # more loads than cache slots takes the direct path; both must equal the single-point
    # evaluation (reordered sums of ~200 terms of size 1e-4: 1e-12 relative is generous)
    tm = build_track(TrackParams(window_length=250.0, window_step=10.0, vehicle_length=20.0))
    st = _random_state(tm)
    x = tm.x_start - np.linspace(0.0, 20.0, n_loads)
    x[-1] = tm.length + 1.0  # one wheel outside the segment: zero rows and the status says so
    out = np.zeros((n_loads, 2, 6))
    assert rails_at(tm, st, x, out) == 1
    one = np.zeros((2, 6))
    scale = np.abs(out).max()
    for j in range(n_loads):
        rail_at(tm, st, x[j], one)
        assert np.max(np.abs(out[j] - one)) <= 1e-12 * scale
    assert np.all(out[-1] == 0.0)


def test_cached_mode_shapes_follow_the_positions():
    # the wheel-load projection uses the shapes cached by rails_at only for the same positions:
    # a step whose positions changed must not reuse them (compared with the no-cache path)
    tm = build_track(TrackParams(window_length=250.0, window_step=10.0, vehicle_length=20.0))
    x0 = tm.x_start - OFFSETS
    out = np.zeros((4, 2, 6))
    results = []
    for use_cache in (True, False):
        st = _random_state(tm, seed=5)
        for n in range(5):
            x = x0 + 0.0097 * n
            track_predict(tm, st, 1e-4, 0.5, 0.5)
            if use_cache:
                rails_at(tm, st, x, out)
                xs = x
            else:
                st.load_n[0] = 0
                xs = np.concatenate([x, np.full(LOAD_SLOTS + 1 - 4, -1.0)])  # forces the direct path
            loads = _loads(xs.shape[0])
            loads[4:] = 0.0
            assert track_update(tm, st, xs, loads, 1e-4) in (0, 1)
        results.append(st.rail_a.copy())
    a, b = results
    assert np.max(np.abs(a - b)) <= 1e-12 * np.abs(b).max()


@pytest.mark.parametrize("n_loads", [4, LOAD_SLOTS + 1])
@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_a_non_finite_load_is_reported(n_loads, bad):
    # the acceleration pass checks every modal acceleration for NaN / inf (x * 0.0 summed in
    # four lanes), after the cached and after the direct load path: one bad wheel load must say so
    from vtsafety.track.kernels import TRACK_NONFINITE

    tm = build_track(TrackParams(window_length=250.0, window_step=10.0, vehicle_length=20.0))
    x = tm.x_start - np.linspace(0.0, 20.0, n_loads)
    for j in (0, n_loads - 1):
        st = _random_state(tm)
        loads = _loads(n_loads)
        track_predict(tm, st, 1e-4, 0.5, 0.5)
        assert track_update(tm, st, x, loads, 1e-4) == 0
        loads[j, 1, 1] = bad
        track_predict(tm, st, 1e-4, 0.5, 0.5)
        assert track_update(tm, st, x, loads, 1e-4) == TRACK_NONFINITE


def test_the_acceleration_pass_is_the_modal_equation():
    # rail_a after track_update against the modal equations written out in numpy: modal
    # stiffness and damping, the fasteners' class forces (the step's own fastener coefficients)
    # and each wheel load's mode shape; rail_a_prev holds the accelerations before the step.
    # Sums of a few terms of different size: 1e-12 of the largest term (the shipped layout: 408
    # modes on 255 support classes)
    tm = build_track(TrackParams(window_length=160.0, window_step=10.0, vehicle_length=20.0, n_rail_modes=408))
    assert tm.class_layout == CLASSES_FOLDED
    st = _random_state(tm, seed=11)
    x = tm.x_start - OFFSETS
    loads = _loads(4)
    before = st.rail_a.copy()
    assert track_update(tm, st, x, loads, 1e-4) == 0
    assert np.array_equal(st.rail_a_prev, before)
    k = np.arange(1, tm.n_modes + 1)
    for f in range(3):
        for s in range(2):
            modal = -tm.rail_omega2[f] * st.rail_x[f, s] - tm.rail_damp[f] * st.rail_v[f, s]
            cls = tm.mode_class
            fast = np.where(cls >= 0, tm.mode_sign * st.fastener[f, s, np.maximum(cls, 0)], 0.0)
            fast = fast / tm.rail_field_mass[f] / tm.spacing
            wheel = sum(2.0 / tm.length * loads[j, s, f] / tm.rail_field_mass[f]
                        * np.sin(k * math.pi * x[j] / tm.length) for j in range(4))
            terms = np.abs(np.stack([modal, fast, wheel])).max()
            assert np.max(np.abs(st.rail_a[f, s] - (modal + fast + wheel))) <= 1e-12 * terms


def test_identity_classes_copy_equals_the_general_projection():
    # default mode count: every mode is its own support class, sign +1; the copy path must give
    # exactly the general projection (0 + 1 x = x), hence bit-identical steps
    tm = build_track(TrackParams(run_length=60.0, vehicle_length=20.0))
    assert tm.class_layout == CLASSES_IDENTITY
    general = tm._replace(class_layout=CLASSES_GENERAL)
    x = tm.x_start - OFFSETS
    states = []
    for model in (tm, general):
        st = new_track_state(model)
        assert track_static(model, st, x, _loads(4)) == 0
        for n in range(20):
            track_predict(model, st, 1e-4, 0.5, 0.5)
            assert track_update(model, st, x + 0.01 * n, _loads(4) * (1 + 0.01 * n), 1e-4) == 0
        states.append(st)
    for name in ("rail_x", "rail_v", "rail_a", "slab_u", "fastener"):
        assert np.array_equal(getattr(states[0], name), getattr(states[1], name)), name
    # one mode per support aliases nothing either, but more modes than supports do
    assert build_track(TrackParams(run_length=60.0, vehicle_length=20.0,
                                   n_rail_modes=tm.n_supports + 5)).class_layout != CLASSES_IDENTITY


@pytest.mark.parametrize("extra", [1, 60, "2N+1"])
def test_folded_classes_equal_the_general_projection(extra):
    # more modes than supports, up to 2 N + 1: the modes above N fold back onto the classes
    # (the converged default's 408 modes on 255 supports); the folded projection must give
    # exactly the general one (the same operations in the same order), hence bit-identical
    # steps; beyond 2 N + 1 the modes alias more than twice: the general path
    base = build_track(TrackParams(run_length=60.0, vehicle_length=20.0))
    n_sup = base.n_supports
    n_modes = 2 * n_sup + 1 if extra == "2N+1" else n_sup + extra
    tm = build_track(TrackParams(run_length=60.0, vehicle_length=20.0, n_rail_modes=n_modes))
    assert tm.class_layout == CLASSES_FOLDED
    general = tm._replace(class_layout=CLASSES_GENERAL)
    x = tm.x_start - OFFSETS
    states = []
    for model in (tm, general):
        st = _random_state(model, seed=7)
        assert track_start(model, st, x, _loads(4)) == 0
        for n in range(20):
            track_predict(model, st, 1e-5, 0.5, 0.5)
            assert track_update(model, st, x + 0.001 * n, _loads(4) * (1 + 0.01 * n), 1e-5) == 0
        states.append(st)
    for name in ("rail_x", "rail_v", "rail_a", "support_x", "support_v", "slab_u", "fastener"):
        assert np.array_equal(getattr(states[0], name), getattr(states[1], name)), name
    assert build_track(TrackParams(run_length=60.0, vehicle_length=20.0,
                                   n_rail_modes=2 * n_sup + 2)).class_layout == CLASSES_GENERAL


def test_window_shift_matrix_equals_sample_shift_project():
    # the precomputed transfer is the composite of: sample on the lattice j a / P, shift by
    # shift_bays * P points (zeros entering), DST-I back; done here step by step for random
    # amplitudes (independent of the einsum that builds the matrix)
    n_modes, n_bays, shift_bays = 37, 40, 3
    points = n_modes // n_bays + 1
    t_t = window_shift_matrix(n_modes, n_bays, points, shift_bays)
    total = points * n_bays
    j = np.arange(1, total)
    k = np.arange(1, n_modes + 1)
    basis = np.sin(np.outer(j, k) * math.pi / total)
    rng = np.random.default_rng(11)
    q = rng.standard_normal(n_modes)
    field = basis @ q
    shifted = np.zeros_like(field)
    shift = shift_bays * points
    shifted[: field.size - shift] = field[shift:]
    expected = (2.0 / total) * basis.T @ shifted
    assert np.allclose(q @ t_t, expected, rtol=0, atol=1e-13 * np.abs(expected).max())
    # leading block = transfer of the first modes alone (the slab has fewer modes)
    sub = window_shift_matrix(20, n_bays, points, shift_bays)
    assert np.allclose(sub, t_t[:20, :20], rtol=0, atol=1e-15)


def test_step_kernels_are_built_without_reference_counting():
    # the speed of the step loop rests on numba's private '_nrt' switch (BENCHMARKS.md); a numba
    # that no longer has it must be noticed here rather than as a silent slow-down (the kernels
    # would still be correct, see vtsafety/_jit.py)
    from vtsafety import _jit
    from vtsafety.contact.kernel import wheelset_contact
    from vtsafety.dynamics.kernel import forces_with_rails
    from vtsafety.track.kernels import track_predict, track_update

    assert _jit._NO_REFCOUNT == {"_nrt": False}, "this numba has no '_nrt' option"
    for kernel in (rails_at, track_update, track_predict, wheelset_contact, forces_with_rails):
        assert kernel.targetoptions.get("_nrt") is False, kernel.py_func.__name__
