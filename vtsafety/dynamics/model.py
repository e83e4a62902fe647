"""Python layer of the coupled model: parameters, model building, static equilibrium, one run."""

from __future__ import annotations

import time
from typing import Any, NamedTuple

import numpy as np

from vtsafety.dynamics import kernel as K
from vtsafety.dynamics.conical import ConicalContact
from vtsafety.dynamics.indices import channel_table, sperling_index
from vtsafety.dynamics.layout import RunLayout, grid_layout, track_run_length
from vtsafety.integrators import ZHAI_PHI, ZHAI_PSI
from vtsafety.line import LineModel, tangent_line
from vtsafety.line import evaluate as evaluate_line
from vtsafety.line.kernels import N_FRAME
from vtsafety.vehicle.params import (DOF_PER_BODY, DOF_WS, DPITCH, N_DOF, N_WHEEL, N_WHEELSET, VehicleModel,
                                     VehicleParams, build_vehicle, vehicle_length)

RUN_OK = K.RUN_OK
RUN_NONFINITE = K.RUN_NONFINITE
RUN_CONTACT_LOST = K.RUN_CONTACT_LOST
RUN_UNSTABLE = K.RUN_UNSTABLE
RUN_DERAILED = K.RUN_DERAILED
RUN_INPUT = K.RUN_INPUT
RUN_STATIC_FAILED = 6

STATUS_NAMES = {
    RUN_OK: "ok",
    RUN_NONFINITE: "non-finite state",
    RUN_CONTACT_LOST: "wheel off the rail too long",
    RUN_UNSTABLE: "wheelset lateral excursion beyond the limit",
    RUN_DERAILED: "contact outside the profile range (flange climb / derailment)",
    RUN_INPUT: "irregularity input does not cover the run",
    RUN_STATIC_FAILED: "static equilibrium not found",
}


#: ``SolverParams.dt`` value that asks :func:`build_model` to choose the time step:
#: ``min(AUTO_DT_MAX, AUTO_DT_FRACTION x the rail integration's stability limit)``.
AUTO_DT = -1.0
AUTO_DT_MAX = 1.0e-4
AUTO_DT_FRACTION = 0.6
#: Largest usable fraction of the computed stability limit.  The limit comes from the rails'
#: class systems (fastener stiffness and damping) and leaves out the wheel-rail coupling: with
#: one or more rail modes per support the lateral fields, coupled to the wheelsets through the
#: creep forces, oscillate spuriously (Q/P and H extremes 1.5-4 x too large, yet finite): from
#: 0.76 x the limit at 1.0 mode per support, 0.81 x at 1.25 and 1.5, 0.90 x at 1.1; at 0.72 x
#: (1.25) and 0.76 x (1.5) the extremes still agree with a refined reference.
USABLE_DT_FRACTION = 0.7


class SolverParams(NamedTuple):
    """Time integration and run layout (SI).

    The leading wheelset starts at running distance ``x[0] + vehicle length`` (the whole vehicle
    on the irregularity grid), runs ``lead_in`` metres (the irregularity fades in over the first
    ``ramp_length`` of them, from the static equilibrium on perfect track) and then
    ``evaluation_length`` metres, sampled every ``output_spacing``.
    """

    dt: float = 1.0e-4  # Time step [s]; the paper's bound is 1e-4 s; AUTO_DT: chosen by build_model
    lead_in: float = 100.0  # Running distance before the evaluation window [m]
    ramp_length: float = 20.0  # Fade-in of the irregularity at the start of the lead-in [m]
    evaluation_length: float = 400.0  # Length of the evaluation window [m]
    output_spacing: float = 0.25  # Output spacing [m]
    max_contact_loss_time: float = 0.02  # Longest tolerated wheel lift [s]
    lateral_limit: float = 0.012  # Wheelset-to-track lateral offset counted as unstable [m]
    psi: float = ZHAI_PSI  # Zhai's integration parameter psi [-] (vtsafety.integrators)
    phi: float = ZHAI_PHI  # Zhai's integration parameter phi [-]


class EvaluationParams(NamedTuple):
    """Index evaluation (SI).

    ``lowpass_hz``: cut-off of the evaluation filter, a 4th-order Butterworth low-pass applied
    (causally, at the step rate) to wheel loads, lateral forces and car-body accelerations before
    the indices and their extremes are formed; ``None``: no filter, the raw signals at the step
    rate (the paper's processing).  The stored histories pass in addition through an anti-alias
    filter at 0.4 x the output sampling rate (``speed / output_spacing``), which affects only
    what is stored, never the extremes.  ``floor_points``: (x, y) [m] on the
    car-body floor relative to the car-body centre (x forward, y left); the first is the
    reference point of the aggregated accelerations; default: car centre, and 1 m to the left
    above each bogie centre (GB 5599 measuring positions).  ``floor_height``: height of the floor
    above the top of rail [m] (CRH380A: 1.26 m).  ``static_wheel_load``: P-bar of the load
    reduction rate; ``None`` takes each wheel's load at the static equilibrium.
    ``force_lowpass_hz``: evaluation low-pass of the wheel-rail forces only (overrides
    ``lowpass_hz`` for them); ``acc_band_hz``: (low, high) band-pass of the car-body accelerations
    (2nd order per edge; overrides ``lowpass_hz`` for them); ``sliding_window``: trailing sliding
    mean of Q/P and H over this distance [m] (0 = none); ``carbody_points``: indices of the floor
    points the aggregated car-body accelerations are evaluated at (signed value of largest
    magnitude over them).
    """

    lowpass_hz: float | None = None
    floor_points: tuple = ((0.0, 0.0), (8.75, 1.0), (-8.75, 1.0))
    floor_height: float = 1.26
    static_wheel_load: float | None = None
    sperling_segment_s: float = 5.0
    force_lowpass_hz: float | None = None
    acc_band_hz: tuple | None = None
    sliding_window: float = 0.0
    carbody_points: tuple = (0,)


class CoupledModel(NamedTuple):
    """Everything one run needs, compiled once per scenario (see :func:`build_model`)."""

    vehicle: VehicleModel
    vehicle_params: VehicleParams
    contact: Any
    contact_kind: int
    contact_conical: ConicalContact
    contact_profile: Any
    track: Any
    track_kind: int
    track_model: Any
    solver: SolverParams
    evaluation: EvaluationParams
    channels: tuple
    channel_units: tuple
    channel_descriptions: tuple
    floor: np.ndarray
    diag_cols: tuple
    line: LineModel


class RunResult(NamedTuple):
    """Outcome of one sample (:func:`run_sample`)."""

    status: int
    reason: str
    position: np.ndarray  # float64[n_out] running distance of the leading wheelset [m]
    histories: np.ndarray  # float64[n_channel, n_out]
    extreme_max: np.ndarray  # float64[n_channel] evaluation extremes (step rate, evaluation filter)
    extreme_min: np.ndarray  # float64[n_channel]
    sperling_vertical: float
    sperling_lateral: float
    wall_time_s: float
    static_wheel_load: np.ndarray  # float64[8] P-bar per wheel [N]
    states: np.ndarray | None  # float64[35, n_out] when requested
    lowpass_hz: float  # evaluation filter cut-off [Hz]; NaN = none (raw signals)


def build_model(vehicle: VehicleParams | None = None, track=None, contact=None,
                solver: SolverParams | None = None,
                evaluation: EvaluationParams | None = None, line: LineModel | None = None) -> CoupledModel:
    """Compile the coupled model.

    Parameters
    ----------
    vehicle : VehicleParams
    track : TrackParams or None
        ``None``: rigid track (the rails move only with the irregularity).
    contact : a contact model from ``vtsafety.contact.build_contact_model``, or a
        :class:`~vtsafety.dynamics.conical.ConicalContact` (closed-form verification contact),
        or ``None`` for the conical contact with the vehicle's r0 and b0.
    solver, evaluation : SolverParams, EvaluationParams
    line : LineModel or None
        The line's design geometry (``vtsafety.line.build_line``); ``None``: tangent track.
        A run must start on tangent, level track (the static equilibrium is solved there).
    """
    vehicle = VehicleParams() if vehicle is None else vehicle
    solver = SolverParams() if solver is None else solver
    evaluation = EvaluationParams() if evaluation is None else evaluation
    if not solver.dt > 0 and solver.dt != AUTO_DT:
        raise ValueError("dt must be > 0 (or AUTO_DT)")
    if solver.output_spacing <= 0 or solver.evaluation_length <= 0:
        raise ValueError("output_spacing and evaluation_length must be > 0")
    if solver.ramp_length > solver.lead_in:
        raise ValueError("ramp_length must not exceed lead_in")
    veh = build_vehicle(vehicle)
    if contact is None:
        contact = ConicalContact(r0=vehicle.r0, b0=vehicle.b0)
    if isinstance(contact, ConicalContact):
        kind = K.CONTACT_KIND_CONICAL
        from vtsafety.dynamics import conical as C

        diag_cols = (C.DIAG_P, C.DIAG_Q, C.DIAG_INCONTACT)
        cmc, cmp = contact, _placeholder_profile_contact()
    else:
        kind = K.CONTACT_KIND_PROFILE
        from vtsafety.contact import kernel as PC

        diag_cols = (PC.DIAG_P, PC.DIAG_Q, PC.DIAG_INCONTACT)
        cmc, cmp = ConicalContact(), contact
    length = vehicle_length(vehicle)
    if track is None:
        tkind = K.TRACK_KIND_RIGID
        track_model = _placeholder_track()
        if solver.dt == AUTO_DT:
            solver = solver._replace(dt=AUTO_DT_MAX)
    else:
        from vtsafety.track import build_track, stable_time_step

        tkind = K.TRACK_KIND_FLEXIBLE
        # the segment must hold the whole run of this vehicle (the run layout's slack included)
        track = track._replace(run_length=track_run_length(solver.lead_in, solver.evaluation_length),
                               vehicle_length=length)
        track_model = build_track(track)
        dt_crit = stable_time_step(track_model, solver.psi, solver.phi)
        if solver.dt == AUTO_DT:
            solver = solver._replace(dt=min(AUTO_DT_MAX, AUTO_DT_FRACTION * dt_crit))
        if solver.dt > USABLE_DT_FRACTION * dt_crit:
            raise ValueError(
                f"dt = {solver.dt:g} s exceeds {USABLE_DT_FRACTION:g} x the stability limit {dt_crit:.3g} s of "
                f"the explicit rail integration ({USABLE_DT_FRACTION * dt_crit:.3g} s): beyond it the lateral "
                "rail modes oscillate spuriously through the creep forces; use a smaller step or 'auto'")
    fp = np.asarray(evaluation.floor_points, dtype=float).reshape(-1, 2)
    if fp.shape[0] < 1:
        raise ValueError("at least one floor point is needed")
    floor = np.column_stack([fp, np.full(fp.shape[0], evaluation.floor_height - veh.z_cg[0])])
    line = tangent_line() if line is None else line
    names, units, desc = channel_table(fp.shape[0], curved=line.curved, multi_point=_multi_point(kind, cmp))
    return CoupledModel(veh, vehicle, contact, kind, cmc, cmp, track, tkind, track_model, solver, evaluation, names, units, desc,
                        floor, diag_cols, line)


#: Models of the right numba types for the seams a run does not use (the kernel's argument types
#: stay fixed, so that one compiled kernel serves every combination), built once per process.
_PLACEHOLDER: dict[str, Any] = {}


def _placeholder_profile_contact():
    """A profile contact model of the right numba type for runs that use the conical contact."""
    if "contact" not in _PLACEHOLDER:
        from vtsafety.contact.model import build_contact_model

        _PLACEHOLDER["contact"] = build_contact_model()
    return _PLACEHOLDER["contact"]


def _placeholder_track():
    """A small rigid-foundation track of the right numba type for rigid-track runs."""
    if "track" not in _PLACEHOLDER:
        from vtsafety.track import TrackParams, build_track

        _PLACEHOLDER["track"] = build_track(TrackParams(slab_model="rigid", run_length=2.0, vehicle_length=1.0,
                                                        end_margin=1.0))
    return _PLACEHOLDER["track"]


def _multi_point(kind: int, cmp) -> bool:
    """The profile contact carries every separate point (the further-point channels exist)."""
    return kind == K.CONTACT_KIND_PROFILE and bool(cmp.multi_point)


def run_layout(model: CoupledModel, x: np.ndarray) -> RunLayout:
    """The layout of a run of ``model`` on the irregularity grid ``x``."""
    sp = model.solver
    return grid_layout(vehicle_length(model.vehicle_params), float(x[0]), float(x[1] - x[0]), sp.lead_in,
                       sp.evaluation_length, sp.output_spacing)


def _kernel_params(model: CoupledModel, x: np.ndarray, speed: float) -> K.KernelParams:
    sp = model.solver
    lay = run_layout(model, x)
    return K.KernelParams(
        dt=float(sp.dt), psi=float(sp.psi), phi=float(sp.phi), speed=float(speed),
        s_start=lay.s_start, s_out0=lay.s_out0, dx_out=lay.dx_out, n_out=lay.n_out,
        n_steps=lay.n_steps(speed, sp.dt), max_lift_time=float(sp.max_contact_loss_time),
        y_limit=float(sp.lateral_limit), irr_x0=lay.grid_start, irr_dx=lay.grid_spacing,
        ramp_start=lay.s_start, ramp_length=float(sp.ramp_length), contact_kind=int(model.contact_kind),
        diag_p=int(model.diag_cols[0]), diag_q=int(model.diag_cols[1]),
        diag_inc=int(model.diag_cols[2]), n_floor=int(model.floor.shape[0]),
        track_kind=int(model.track_kind), track_shift=float(model.track_model.x_start - lay.s_start),
        n_window=_window_steps(model.evaluation.sliding_window, speed, float(sp.dt)),
        acc_mask=_point_mask(model.evaluation.carbody_points, int(model.floor.shape[0])),
        curved=bool(model.line.curved), rail_spacing=float(model.line.rail_spacing),
        rounding=float(model.line.rounding),
        n_shift=_window_steps(TRACK_SHIFT_WINDOW, speed, float(sp.dt)) if model.line.curved else 1,
        **_further_point_params(model),
    )


def _further_point_params(model: CoupledModel) -> dict:
    """Kernel parameters of the further-point channels P2 (multi-point contact), none otherwise."""
    if not _multi_point(model.contact_kind, model.contact_profile):
        return {}
    from vtsafety.contact import kernel as PC

    return dict(ch_p2=model.channels.index("P2_w1L"), diag_p2=PC.DIAG_SECONDARY + PC.DIAG_P,
                diag_p2_stride=PC.N_POINT_DIAG, diag_p2_count=2)


#: sliding-mean length of the track shift force SY [m] (EN 14363's 2 m sliding mean)
TRACK_SHIFT_WINDOW = 2.0


def _window_steps(window: float, speed: float, dt: float) -> int:
    """Steps of a sliding window of ``window`` metres at ``speed`` (1 = no window)."""
    if not window > 0.0:
        return 1
    return max(int(round(window / (speed * dt))), 1)


def _point_mask(points, n_floor: int) -> int:
    """Bit mask of the evaluated floor points (indices into the model's floor points)."""
    mask = 0
    for p in points:
        if not 0 <= int(p) < n_floor:
            raise ValueError(f"car-body point {p} is not one of the {n_floor} floor points")
        mask |= 1 << int(p)
    if mask == 0:
        raise ValueError("at least one car-body point must be evaluated")
    return mask


def _residual(model, kp, rails, X, out, loads):
    """Static residual: generalised forces at rest (speed 0) at displacement X on given rails."""
    V = np.zeros(N_DOF)
    n_yd = model.vehicle.yd_body.shape[0]
    u = np.zeros(n_yd)
    A = np.zeros(N_DOF)
    F = np.zeros(N_DOF)
    diag = np.zeros((N_WHEELSET, 2, K.N_DIAG))
    K.forces_with_rails(model.vehicle, kp, model.contact_conical, model.contact_profile, X, V, u,
                        rails, A, np.zeros(n_yd), F, np.zeros(16), np.zeros(9), np.zeros(6),
                        loads, diag, np.zeros((7, N_FRAME)))
    out[:] = F
    return diag


def _vehicle_equilibrium(model, kp0, rails, X, tol, max_iter):
    veh = model.vehicle
    weight = -float(np.sum(veh.gravity))
    # every DOF but the wheelsets' spin (pitch), which has no static stiffness
    free = np.array([i for i in range(N_DOF) if not (i >= DOF_WS and i % DOF_PER_BODY == DPITCH)])
    loads = np.zeros((N_WHEELSET, 2, 4))
    R = np.zeros(N_DOF)
    diag = _residual(model, kp0, rails, X, R, loads)
    norm = np.max(np.abs(R[free]))
    h = 1e-8
    Rp = np.zeros(N_DOF)
    lp = np.zeros((N_WHEELSET, 2, 4))
    for _ in range(max_iter):
        if norm < tol * weight:
            return X, diag, loads, True
        J = np.empty((free.size, free.size))
        for c, i in enumerate(free):
            Xp = X.copy()
            Xp[i] += h
            _residual(model, kp0, rails, Xp, Rp, lp)
            J[:, c] = (Rp[free] - R[free]) / h
        step = np.linalg.lstsq(J, -R[free], rcond=1e-12)[0]
        # limit the step (the Hertz law has no stiffness at zero approach)
        big = np.max(np.abs(step))
        if big > 2e-4:
            step *= 2e-4 / big
        lam = 1.0
        for _ in range(20):
            Xt = X.copy()
            Xt[free] += lam * step
            dt_ = _residual(model, kp0, rails, Xt, Rp, lp)
            nt = np.max(np.abs(Rp[free]))
            if nt < norm:
                break
            lam *= 0.5
        X, R, diag, norm = Xt, Rp.copy(), dt_, nt
        loads = lp.copy()
    return X, diag, loads, bool(norm < tol * weight)


def static_equilibrium(model: CoupledModel, kp: K.KernelParams, irr: np.ndarray, tst=None,
                       *, tol: float = 1e-7, max_iter: int = 40):
    """Static equilibrium of the vehicle (and the flexible track) at rest at the start position.

    Vehicle: damped Newton iteration on the 31 DOF that carry stiffness at rest (the wheelset
    spin angles have none) with a finite-difference Jacobian and a least-squares step
    (directions without stiffness at rest keep their minimum-norm value 0).  Flexible track:
    alternately the track's static deflection under the wheel loads (``track_static``) and the
    vehicle's equilibrium on the deflected rails, until the wheelset heights change by less
    than 1e-9 m (the wheel loads of a statically determinate vehicle hardly depend on the rail
    deflection, so two or three rounds suffice).

    Returns
    -------
    X : float64[35]
        Equilibrium displacements.
    diag : float64[4, 2, n_diag]
        Contact diagnostics at the equilibrium.
    converged : bool
        Residual below ``tol`` x the vehicle weight (and the track loop converged).
    """
    from vtsafety.track.kernels import track_static

    kp0 = kp._replace(speed=0.0)
    veh = model.vehicle
    X = np.zeros(N_DOF)
    # start guess: all bodies lowered by the Hertz approach of the weight share (conical-tread
    # coefficient, about right for any profile)
    g_hertz = 4.57e-8 * veh.r0**-0.149
    X[1::5] = -g_hertz * veh.static_wheel_load[0] ** (2.0 / 3.0)
    rails = np.zeros((N_WHEELSET, 2, 6))
    irr_buf = np.zeros((N_WHEELSET, 2))
    el = np.zeros((N_WHEELSET, 2, 6))
    x_loads = np.zeros(N_WHEELSET)
    K.rigid_rails(veh, kp0, irr, kp.s_start, rails, irr_buf)
    X, diag, loads, ok = _vehicle_equilibrium(model, kp0, rails, X, tol, max_iter)
    if model.track_kind == K.TRACK_KIND_RIGID or not ok:
        return X, diag, ok
    for _ in range(10):
        K.track_rails(veh, kp0, model.track_model, tst, irr, kp.s_start, kp.track_shift, rails,
                      irr_buf, el, x_loads)
        rail_z_before = rails[:, :, 1].mean(axis=1).copy()
        if track_static(model.track_model, tst, x_loads, loads) != 0:
            return X, diag, False
        K.track_rails(veh, kp0, model.track_model, tst, irr, kp.s_start, kp.track_shift, rails,
                      irr_buf, el, x_loads)
        # Start the vehicle solve where the contacts stay closed: move every wheelset with its
        # rails' new deflection, each bogie with the mean of its wheelsets, the car body with the
        # mean of all (a Newton step from a lifted wheel has no contact stiffness to work with).
        dz = rails[:, :, 1].mean(axis=1) - rail_z_before
        X[16::5] += dz
        X[6] += 0.5 * (dz[0] + dz[1])
        X[11] += 0.5 * (dz[2] + dz[3])
        X[1] += dz.mean()
        z_old = X[16::5].copy()  # wheelset heights (DOF 1 of bodies 3..6)
        X, diag, loads, ok = _vehicle_equilibrium(model, kp0, rails, X, tol, max_iter)
        if not ok:
            return X, diag, False
        if np.max(np.abs(X[16::5] - z_old)) < 1e-9:
            return X, diag, True
    return X, diag, False


def _lowpass(model: CoupledModel, speed: float):
    """Storage (anti-alias) filter of the histories: 4th-order Butterworth at 0.4 x the output
    sampling rate ``speed / output_spacing`` (at most 0.45 x the step rate).

    It acts only on the stored histories, never on the evaluation (extremes) of the indices.
    Returns ``(sos, zi, cut-off [Hz])``.
    """
    from scipy.signal import butter, sosfilt_zi

    sp = model.solver
    fs = 1.0 / sp.dt
    fc = min(0.4 * speed / sp.output_spacing, 0.45 * fs)
    sos = butter(4, fc, fs=fs, output="sos")
    return np.ascontiguousarray(sos), np.ascontiguousarray(sosfilt_zi(sos)), fc


def _evaluation_filter(model: CoupledModel):
    """Evaluation filters of the signals the indices are formed from.

    Returns ``(sos_force, zi_force, sos_acc, zi_acc, force cut-off [Hz] or NaN)``: a 4th-order
    Butterworth low-pass on the wheel-rail forces (``force_lowpass_hz``, else ``lowpass_hz``),
    and on the car-body accelerations a band-pass (``acc_band_hz``, 2nd order per edge) or the
    same low-pass (``lowpass_hz``).  No filter: zero sections (the raw signals at the step rate).
    """
    from scipy.signal import butter, sosfilt_zi

    ev = model.evaluation
    fs = 1.0 / model.solver.dt
    none = (np.zeros((0, 6)), np.zeros((0, 2)))

    def lowpass(fc):
        if fc is None:
            return none
        sos = butter(4, min(float(fc), 0.45 * fs), fs=fs, output="sos")
        return np.ascontiguousarray(sos), np.ascontiguousarray(sosfilt_zi(sos))

    f_force = ev.force_lowpass_hz if ev.force_lowpass_hz is not None else ev.lowpass_hz
    force = lowpass(f_force)
    if ev.acc_band_hz is not None:
        lo, hi = (float(v) for v in ev.acc_band_hz)
        sos = butter(2, [lo, min(hi, 0.45 * fs)], btype="bandpass", fs=fs, output="sos")
        acc = (np.ascontiguousarray(sos), np.ascontiguousarray(sosfilt_zi(sos)))
    else:
        acc = lowpass(ev.lowpass_hz)
    fc = float("nan") if f_force is None else min(float(f_force), 0.45 * fs)
    return force[0], force[1], acc[0], acc[1], fc


def _new_track_state(model):
    from vtsafety.track import new_track_state

    return new_track_state(model.track_model)


#: the parts of the step kernels that :func:`compile_kernels` compiles on their own
KERNEL_PARTS = ("forces", "track")


def compile_kernels(model: CoupledModel, *, x: np.ndarray, speed: float, part: str) -> None:
    """Compile (or load from numba's on-disk cache) one part of the kernels of :func:`run_sample`,
    with the argument types it uses, without running anything of meaning.

    ``"forces"``: the vehicle and both contact models (:func:`static_equilibrium`'s residual);
    ``"track"``: the rails, slab and supporting layer (static solve, start, step, transfer) and the
    rails under the wheelsets.  Each part compiles into the cache, so that two processes
    compiling one part each share the first run's compilation: the later :func:`run_sample`,
    which compiles the coupled loop, loads both parts from the cache.
    """
    from vtsafety.track.kernels import rails_at, track_predict, track_start, track_static, track_transfer, track_update

    if part not in KERNEL_PARTS:
        raise ValueError(f"part must be one of {KERNEL_PARTS}, got {part!r}")
    x = np.ascontiguousarray(x, dtype=np.float64)
    kp = _kernel_params(model, x, speed)
    kp0 = kp._replace(speed=0.0)
    rails = np.zeros((N_WHEELSET, 2, 6))
    loads = np.zeros((N_WHEELSET, 2, 4))
    if part == "forces":
        _residual(model, kp0, rails, np.zeros(N_DOF), np.zeros(N_DOF), loads)
        return
    # the calls of static_equilibrium and run_kernel, in their argument types (the loads at 0 m,
    # outside the segment, are ignored: nothing here needs a meaningful state)
    tm = model.track_model
    tst = _new_track_state(model)
    x_loads = np.zeros(N_WHEELSET)
    el = np.zeros((N_WHEELSET, 2, 6))
    irr = np.zeros((4, x.size))
    K.track_rails(model.vehicle, kp0, tm, tst, irr, kp.s_start, kp.track_shift, rails, np.zeros((N_WHEELSET, 2)),
                  el, x_loads)
    track_static(tm, tst, x_loads, loads)
    rails_at(tm, tst, x_loads, el)
    track_start(tm, tst, x_loads, loads)
    track_predict(tm, tst, kp.dt, 0.0, 0.0)
    track_update(tm, tst, x_loads, loads, kp.dt)
    track_transfer(tm, tst)


def run_sample(model: CoupledModel, *, x: np.ndarray, rail_irregularity: np.ndarray, speed: float,
               record_states: bool = False) -> RunResult:
    """Run one sample of the coupled model.

    Parameters
    ----------
    model : CoupledModel
    x : float64[n_x]
        Uniform running-distance grid of the irregularity [m].
    rail_irregularity : float64[4, n_x]
        Left vertical, right vertical, left lateral, right lateral rail-head displacements [m]
        (track frame: z up, y left).
    speed : float
        Running speed [m/s].
    record_states : bool
        Also return the 35 vehicle displacements at the output positions.

    Returns
    -------
    RunResult
        ``status`` RUN_OK or a failure code with ``reason``; histories are NaN beyond the point
        where a failed run stopped.  Never raises for a numerical failure of the sample.
    """
    t0 = time.perf_counter()
    x = np.ascontiguousarray(x, dtype=np.float64)
    irr = np.ascontiguousarray(rail_irregularity, dtype=np.float64)
    n_ch = len(model.channels)
    if x.ndim != 1 or x.size < 8 or irr.shape != (4, x.size):
        raise ValueError("x must be float64[n_x >= 8] and rail_irregularity float64[4, n_x]")
    dxs = np.diff(x)
    if not np.allclose(dxs, dxs[0], rtol=1e-9, atol=1e-12) or dxs[0] <= 0:
        raise ValueError("x must be a uniform increasing grid")
    if not speed > 0:
        raise ValueError("speed must be > 0")
    kp = _kernel_params(model, x, speed)
    layout = run_layout(model, x)
    position = layout.positions()
    hist = np.full((n_ch, kp.n_out), np.nan)
    states = np.full((N_DOF, kp.n_out if record_states else 0), np.nan)

    def fail(code, text, p_static=np.full(N_WHEEL, np.nan)):
        return RunResult(code, text, position, hist, np.full(n_ch, np.nan), np.full(n_ch, np.nan),
                         float("nan"), float("nan"), time.perf_counter() - t0, p_static,
                         states if record_states else None, float("nan"))

    if layout.grid_needed_to > x[-1] or not np.all(np.isfinite(irr)):
        return fail(RUN_INPUT, f"irregularity covers up to {x[-1]:.1f} m, the run needs "
                    f"{layout.grid_needed_to:.1f} m (or holds non-finite values)")
    if model.line.curved:
        length = vehicle_length(model.vehicle_params)
        behind = np.linspace(kp.s_start - length - 1.0, kp.s_start, 64)
        at = evaluate_line(model.line, behind)
        if np.any(at["kappa"] != 0.0) or np.any(at["phi"] != 0.0):
            raise ValueError(f"the line must be tangent and level where the vehicle starts "
                             f"({behind[0]:.1f} to {kp.s_start:.1f} m): start the alignment at 0 m or later")
    tst = _new_track_state(model)
    X, diag, ok = static_equilibrium(model, kp, irr, tst)
    if not ok:
        return fail(RUN_STATIC_FAILED, STATUS_NAMES[RUN_STATIC_FAILED])
    p_static = diag[:, :, kp.diag_p].reshape(N_WHEEL).copy()
    if model.evaluation.static_wheel_load is not None:
        p_static[:] = float(model.evaluation.static_wheel_load)
    sos, zi, sos_acc, zi_acc, fc = _evaluation_filter(model)
    sos_store, zi_store, _ = _lowpass(model, speed)
    veh = model.vehicle
    n_yd = veh.yd_body.shape[0]
    V = np.zeros(N_DOF)
    info = np.zeros(4, dtype=np.int64)
    ext_max = np.full(n_ch, np.nan)
    ext_min = np.full(n_ch, np.nan)
    K.run_kernel(veh, kp, model.contact_conical, model.contact_profile, model.track_model, tst, irr,
                 model.line.table, sos, zi, sos_acc, zi_acc, sos_store, zi_store, model.floor, p_static, X, V,
                 np.zeros(N_DOF), np.zeros(N_DOF), np.zeros(n_yd), np.zeros(n_yd), np.zeros(n_yd),
                 hist, ext_max, ext_min, states, info)
    status = int(info[0])
    reason = STATUS_NAMES.get(status, f"status {status}")
    if status != RUN_OK:
        where = kp.s_start + speed * kp.dt * info[1]
        reason = f"{reason} at running distance {where:.2f} m"
        if info[2] >= 0:
            reason += f" (wheelset {info[2] + 1})"
        r = fail(status, reason, p_static)
        return r._replace(lowpass_hz=fc)
    fs = speed / kp.dx_out
    iz = model.channels.index("acc_z_fp0")
    seg = model.evaluation.sperling_segment_s
    wz_v = sperling_index(hist[iz], fs, "vertical", segment_s=seg)
    wz_l = sperling_index(hist[iz + 1], fs, "lateral", segment_s=seg)
    return RunResult(RUN_OK, "ok", position, hist, ext_max, ext_min, wz_v, wz_l,
                     time.perf_counter() - t0, p_static, states if record_states else None, fc)
