"""Dynamic verification of the track: frequencies, integrator orders, energy, stability limit,
and the end effects under moving loads."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from vtsafety.track import (
    TRACK_OK,
    TrackParams,
    build_track,
    new_track_state,
    rail_at,
    stable_time_step,
    track_energy,
    track_positions,
    track_predict,
    track_start,
    track_static,
    track_update,
)
from vtsafety.track.foundation import _slab_consistent_acceleration, _slab_newmark
from vtsafety.track.model import _class_matrices

EI = 2.059e11 * 3.217e-5
M_RAIL = 60.64
NO_LOADS_X = np.zeros(0)
NO_LOADS = np.zeros((0, 2, 4))


def _run(track, st, dt, n_steps, x_loads=NO_LOADS_X, loads=NO_LOADS, probe=None):
    """Zhai / Newmark stepping from the current state; returns probe(track, st) per step."""
    assert track_start(track, st, x_loads, loads) == TRACK_OK
    out = []
    for n in range(n_steps):
        c = 0.5 if n else 0.0
        track_predict(track, st, dt, c, c)
        assert track_update(track, st, x_loads, loads, dt) == TRACK_OK
        if probe is not None:
            out.append(probe(track, st))
    return np.array(out)


def _short(**kw):
    base = dict(run_length=8.75, vehicle_length=0.0, end_margin=0.0)  # L = 10 m, N = 15
    base.update(kw)
    return TrackParams(**base)


def test_free_vibration_frequency_of_rail_on_pads():
    # Rail on pads over a rigid foundation, one mode excited: with n_modes <= N the support acts
    # as its smeared stiffness, omega^2 = EI kappa^4 / m + k / (a m) (beam on elastic foundation).
    track = build_track(_short(slab_model="rigid", fastener_vertical_damping=0.0))
    st = new_track_state(track)
    k = 5  # mode index 0-based -> sin(6 pi x / L)
    st.rail_x[1, 0, k] = 1e-4
    dt = 2e-5
    z = _run(track, st, dt, 3000, probe=lambda t, s: s.rail_x[1, 0, k])
    kappa = (k + 1) * math.pi / track.length
    omega = math.sqrt(EI * kappa**4 / M_RAIL + track.kv / (track.spacing * M_RAIL))
    crossings = np.flatnonzero(np.sign(z[:-1]) != np.sign(z[1:]))
    t = (crossings + z[crossings] / (z[crossings] - z[crossings + 1])) * dt + dt
    period = 2.0 * (t[-1] - t[0]) / (len(t) - 1)
    # Zhai's method period error is O((omega dt)^2) ~ 1e-4 here; count resolution ~1e-5.
    assert 2.0 * math.pi / period == pytest.approx(omega, rel=1e-3)


def test_pinned_pinned_frequency_on_stiff_supports():
    # With n_modes > N the aliased modes see the discrete supports.  On very stiff supports the
    # lowest vertical frequency is the pinned-pinned one, the simply supported bay:
    # f = pi / (2 a^2) sqrt(EI / m) = 1329 Hz for CHN60 at a = 0.625 m (Euler beam; measured
    # tracks show ~1 kHz because of shear and rotary inertia, which an Euler beam omits).
    track = build_track(_short(slab_model="rigid", n_rail_modes=2 * 16, fastener_vertical_stiffness=1e12,
                               fastener_vertical_damping=0.0, fastener_lateral_damping=0.0))
    f_pp = math.pi / (2.0 * track.spacing**2) * math.sqrt(EI / M_RAIL)
    lowest = math.inf
    for c in range(track.n_classes):
        kmat, _ = _class_matrices(track, c)
        n = kmat.shape[0] // 3
        w2 = np.linalg.eigvals(kmat[n:2 * n, n:2 * n]).real
        lowest = min(lowest, float(np.sqrt(w2.min())) / (2.0 * math.pi))
    unseen = np.flatnonzero(track.mode_class < 0)
    lowest = min(lowest, float(np.sqrt(track.rail_omega2[1, unseen].min())) / (2.0 * math.pi))
    assert f_pp == pytest.approx(1329.0, rel=1e-3)
    assert lowest == pytest.approx(f_pp, rel=1e-3)
    # and the same rail with the default pads: the free rail's first mode equals the simply
    # supported beam's closed form (pi / L)^2 sqrt(EI / m)
    assert math.sqrt(track.rail_omega2[1, 0]) == pytest.approx((math.pi / track.length) ** 2 * math.sqrt(EI / M_RAIL))


def _rail_reference(track, params, x_load, load, t_end):
    """Exact solution by matrix exponential of the left rail's modal system, assembled directly
    from the supports (dense sampling matrix, no support classes) for a step load from rest."""
    n = track.n_modes
    length = track.length
    xi = np.arange(1, track.n_supports + 1) * track.spacing
    k = np.arange(1, n + 1)
    phi = np.sin(np.outer(xi, k) * math.pi / length)  # [support, mode]
    m = np.concatenate([np.full(2 * n, params.rail_mass), np.full(n, params.rail_density * params.rail_polar_inertia)])
    mm = np.diag(m * length / 2.0)
    kap = k * math.pi / length
    kd = np.concatenate([
        params.rail_young * params.rail_inertia_lateral * kap**4 * length / 2,
        params.rail_young * params.rail_inertia_vertical * kap**4 * length / 2,
        params.rail_torsion_stiffness * kap**2 * length / 2,
    ])
    h, lr2 = params.rail_shear_centre_to_foot, params.rail_foot_half_width**2
    # support displacement operators: foot lateral, seat vertical, roll
    z = np.zeros_like(phi)
    g_y = np.hstack([phi, z, h * phi])
    g_z = np.hstack([z, phi, z])
    g_p = np.hstack([z, z, phi])
    kk = np.diag(kd) + params.fastener_lateral_stiffness * g_y.T @ g_y + params.fastener_vertical_stiffness * (
        g_z.T @ g_z + lr2 * g_p.T @ g_p)
    cc = params.fastener_lateral_damping * g_y.T @ g_y + params.fastener_vertical_damping * (
        g_z.T @ g_z + lr2 * g_p.T @ g_p)
    s = np.sin(k * math.pi * x_load / length)
    f = np.concatenate([load[0] * s, load[1] * s, load[2] * s])
    nd = 3 * n
    minv = np.linalg.inv(mm)
    a = np.zeros((2 * nd, 2 * nd))
    a[:nd, nd:] = np.eye(nd)
    a[nd:, :nd] = -minv @ kk
    a[nd:, nd:] = -minv @ cc
    b = np.concatenate([np.zeros(nd), minv @ f])
    e = expm(a * t_end)
    zt = np.linalg.solve(a, (e - np.eye(2 * nd)) @ b)
    return zt[:nd].reshape(3, n)


def _order(dts, errors):
    return np.polyfit(np.log(dts), np.log(errors), 1)[0]


def test_zhai_explicit_step_is_second_order():
    # Rails on fasteners (rigid foundation), 24 modes on 15 supports (aliased classes included),
    # a suddenly applied lateral, vertical and torsional load: exact solution by expm.
    params = _short(slab_model="rigid", n_rail_modes=24)
    track = build_track(params)
    x_load = 4.1
    load = np.array([20e3, -80e3, 1.5e3])
    t_end = 0.01
    ref = _rail_reference(track, params, x_load, load, t_end)
    dt0 = 0.5 * stable_time_step(track)
    dts, errors = [], []
    loads = np.zeros((1, 2, 4))
    loads[0, 0, :3] = load
    for level in range(4):
        n_steps = int(round(t_end / dt0)) * 2**level
        dt = t_end / n_steps
        st = new_track_state(track)
        _run(track, st, dt, n_steps, np.array([x_load]), loads)
        errors.append(np.max(np.abs(st.rail_x[:, 0, :] - ref)) / np.max(np.abs(ref)))
        dts.append(dt)
    slope = _order(dts, errors)
    assert 1.8 < slope < 2.2, (slope, errors)
    assert errors[-1] < 1e-3


def test_newmark_slab_step_is_second_order():
    # Slab and supporting layer under a rail held at a fixed deflection (support coefficients
    # frozen): per mode a 2-DOF linear system, exact by expm, assembled here from the layer data.
    params = _short(slab_model="crts2")
    track = build_track(params)
    a = track.spacing
    r = 3
    kap = (r + 1) * math.pi / track.length
    bs, hs, bb, hb = params.slab_width, params.slab_thickness, params.base_width, params.base_thickness
    ms, mb = params.slab_density * bs * hs, params.base_density * bb * hb
    kca, kcg = params.mortar_vertical_modulus * bs, params.subgrade_vertical_modulus * bb
    cca, ccg = params.mortar_vertical_damping * bs, params.subgrade_vertical_damping * bb
    kf, cf = 2 * params.fastener_vertical_stiffness / a, 2 * params.fastener_vertical_damping / a
    ks = params.slab_young * bs * hs**3 / 12 * kap**4
    kb = params.base_young * bb * hb**3 / 12 * kap**4
    kk = np.array([[ks + kca + kf, -kca], [-kca, kb + kca + kcg]])
    cc = np.array([[cca + cf, -cca], [-cca, cca + ccg]])
    mm = np.diag([ms, mb])
    u_rail = 1e-3  # support coefficient of both rails [m]
    f = np.array([2 * params.fastener_vertical_stiffness * u_rail / a, 0.0])
    t_end = 0.002
    aa = np.zeros((4, 4))
    aa[:2, 2:] = np.eye(2)
    aa[2:, :2] = -np.linalg.solve(mm, kk)
    aa[2:, 2:] = -np.linalg.solve(mm, cc)
    bvec = np.concatenate([np.zeros(2), np.linalg.solve(mm, f)])
    ref = np.linalg.solve(aa, (expm(aa * t_end) - np.eye(4)) @ bvec)[:2]
    dts, errors = [], []
    # the mortar makes a stiff slab-on-base mode (omega ~ 2.8e4 rad/s): steps well below its
    # period so that the accumulated phase error omega T (omega dt)^2 / 12 stays << 1 and the fit
    # sees the asymptotic range (omega dt from 0.14 to 0.018)
    for n_steps in (400, 800, 1600, 3200):
        dt = t_end / n_steps
        st = new_track_state(track)
        st.support_x[1, :, r] = u_rail
        _slab_consistent_acceleration(track, st)  # Newmark is second order from a consistent start
        for _ in range(n_steps):
            _slab_newmark(track, st, dt)
        errors.append(np.max(np.abs(st.slab_u[1, :, r] - ref)) / np.max(np.abs(ref)))
        dts.append(dt)
    slope = _order(dts, errors)
    assert 1.8 < slope < 2.2, (slope, errors)


def test_coupled_track_converges_at_second_order():
    # Full track (rails explicit, slab implicit, coupled through the fasteners) under a step load:
    # errors against a dt/16 reference fall at second order (fitted slope).
    track = build_track(_short(slab_model="crts2", run_length=18.75))
    loads = np.zeros((1, 2, 4))
    loads[0, :, 1] = -70e3
    loads[0, 0, 0] = 10e3
    x = np.array([9.8])
    t_end = 0.008
    dt0 = t_end / 80

    def final(n_steps):
        st = new_track_state(track)
        _run(track, st, t_end / n_steps, n_steps, x, loads)
        return np.concatenate([st.rail_x.ravel(), st.slab_u.ravel() * 10.0])

    ref = final(80 * 32)
    dts, errors = [], []
    for level in range(3):
        n = 80 * 2**level
        errors.append(np.max(np.abs(final(n) - ref)) / np.max(np.abs(ref)))
        dts.append(t_end / n)
    assert dt0 < stable_time_step(track)
    slope = _order(dts, errors)
    assert 1.7 < slope < 2.3, (slope, errors)


@pytest.mark.parametrize("slab_model", ["crts2", "rigid"])
def test_free_track_without_damping_gains_no_energy(slab_model):
    params = _short(slab_model=slab_model, run_length=20.0, fastener_vertical_damping=0.0,
                    fastener_lateral_damping=0.0, mortar_vertical_damping=0.0, mortar_lateral_damping=0.0,
                    subgrade_vertical_damping=0.0, subgrade_lateral_damping=0.0)
    track = build_track(params)
    rng = np.random.default_rng(7)
    for trial in range(3):
        st = new_track_state(track)
        st.rail_x[:] = rng.normal(size=st.rail_x.shape) * 1e-4 / np.arange(1, track.n_modes + 1) ** 2
        st.rail_v[:] = rng.normal(size=st.rail_v.shape) * 1e-3 / np.arange(1, track.n_modes + 1)
        e0 = track_energy(track, st)
        e = _run(track, st, 1e-4, 12000, probe=lambda t, s: track_energy(t, s)) / e0
        windows = e.reshape(4, -1)
        # The energy at the step instants oscillates by O((omega dt)^2) (~1 % for the highest
        # mode, omega dt = 0.24) but must not grow: window maxima and means stay put.
        assert windows.max() < 1.03
        assert windows[-1].max() <= windows[0].max() * (1.0 + 1e-3)
        assert abs(windows[-1].mean() - windows[0].mean()) < 1e-3


def test_stability_limit_of_the_explicit_step():
    track = build_track(_short(run_length=20.0))
    dt_crit = stable_time_step(track)
    assert 1e-4 < dt_crit < 1e-3  # default sizing allows the paper's 1e-4 s with margin
    rng = np.random.default_rng(3)
    growth = {}
    for factor in (0.97, 1.03):
        st = new_track_state(track)
        st.rail_x[:] = rng.normal(size=st.rail_x.shape) * 1e-6
        e0 = track_energy(track, st)
        _run(track, st, factor * dt_crit, 3000)
        growth[factor] = track_energy(track, st) / e0
    assert growth[0.97] < 1.0
    assert not (growth[1.03] < 1e6)  # exploded (or overflowed to inf / nan)


def _moving(margin, n_modes_per_support, run=30.0, speed=350 / 3.6, dt=1e-4):
    params = TrackParams(run_length=run, end_margin=margin)
    n_sup = build_track(params).n_supports
    nm = 0 if n_modes_per_support is None else int(n_modes_per_support * n_sup)
    track = build_track(params._replace(n_rail_modes=nm))
    st = new_track_state(track)
    offsets = np.array([0.0, 2.5, 17.5, 20.0])
    x = np.empty(4)
    loads = np.zeros((4, 2, 4))
    loads[:, :, 1] = -70e3
    loads[:, 0, 0] = 8e3
    track_positions(track, 0.0, offsets, x)
    assert track_static(track, st, x, loads) == TRACK_OK
    out = np.zeros((2, 6))
    n_steps = int(run / speed / dt)
    hist = np.zeros((n_steps, 4, 2))
    assert track_start(track, st, x, loads) == TRACK_OK
    for n in range(n_steps):
        c = 0.5 if n else 0.0
        track_predict(track, st, dt, c, c)
        track_positions(track, (n + 1) * dt * speed, offsets, x)
        assert track_update(track, st, x, loads, dt) == TRACK_OK
        for j in range(4):
            rail_at(track, st, x[j], out)
            hist[n, j] = out[0, 0], out[0, 1]
    return hist


def test_moving_loads_do_not_see_the_track_ends():
    # Four wheelsets at 350 km/h over 30 m; rail head displacement under every wheel against a
    # track with 150 m margins.  With one mode per support: 60 m margins agree within 0.1 %
    # (measured 0.04 % vertical, 0.06 % lateral).  With the default half as many modes the
    # difference is 0.5 % at 60 m, mostly the truncated modal series sampled on a different
    # wavenumber grid (it falls as 1/L: 2.6 % at 10 m, 1.6 % at 20 m, 0.8 % at 40 m).
    for per_support, tol in ((1.0, 1e-3), (None, 8e-3)):
        ref = _moving(150.0, per_support)
        hist = _moving(60.0, per_support)
        for c in range(2):
            scale = np.max(np.abs(ref[..., c]))
            assert np.max(np.abs(hist[..., c] - ref[..., c])) < tol * scale
