"""From a validated scenario to the numerical models: the one place that maps config → parameters.

The numerical packages define their own parameter NamedTuples (SI floats, documented defaults and
sources); this module fills them from a :class:`~vtsafety.config.Scenario`.  Everything is
already SI here (the scenario converted units at load time).
"""

from __future__ import annotations

import numpy as np

from vtsafety.config import Scenario


def vehicle_length(scenario: Scenario) -> float:
    """Distance from the leading to the trailing wheelset, 2 (L_c + L_t) [m]."""
    from vtsafety.vehicle.params import vehicle_length as length

    return length(vehicle_params(scenario))


def run_layout(scenario: Scenario):
    """The run layout the scenario plans (:func:`vtsafety.dynamics.layout.planned_layout`): the
    leading wheelset starts at running distance 0, the outputs fall on
    ``lead_in + k * output_spacing``."""
    from vtsafety.dynamics.layout import planned_layout

    sol = scenario.solver
    return planned_layout(vehicle_length(scenario), scenario.irregularity.spacing, sol.lead_in,
                          sol.evaluation_length, sol.output_spacing)


def irregularity_grid(scenario: Scenario) -> np.ndarray:
    """Running-distance grid of the irregularity samples [m], from the whole vehicle on the grid
    at the start to a margin beyond the run (:func:`vtsafety.dynamics.layout.planned_grid`)."""
    from vtsafety.dynamics.layout import planned_grid

    return planned_grid(run_layout(scenario))


def output_positions(scenario: Scenario) -> np.ndarray:
    """Running distances of the stored outputs over the evaluation window [m]."""
    return run_layout(scenario).positions()


def vehicle_params(scenario: Scenario):
    from vtsafety.vehicle import VehicleParams

    v = scenario.vehicle
    p, s, g, y = v.primary, v.secondary, v.geometry, v.anti_yaw_damper
    return VehicleParams(
        m_c=v.carbody.mass, I_cx=v.carbody.inertia_roll, I_cy=v.carbody.inertia_pitch, I_cz=v.carbody.inertia_yaw,
        m_t=v.bogie.mass, I_tx=v.bogie.inertia_roll, I_ty=v.bogie.inertia_pitch, I_tz=v.bogie.inertia_yaw,
        m_w=v.wheelset.mass, I_wx=v.wheelset.inertia_roll, I_wy=v.wheelset.inertia_pitch, I_wz=v.wheelset.inertia_yaw,
        k_px=p.kx, k_py=p.ky, k_pz=p.kz, c_px=p.cx, c_py=p.cy, c_pz=p.cz,
        k_sx=s.kx, k_sy=s.ky, k_sz=s.kz, c_sx=s.cx, c_sy=s.cy, c_sz=s.cz,
        d_wk=p.spring_half_spacing, d_wc=p.damper_half_spacing,
        d_sk=s.spring_half_spacing, d_sc=s.damper_half_spacing,
        H_cb=g.h_cb, H_bt=g.h_bt, H_tw=g.h_tw, L_c=g.half_bogie_distance, L_t=g.half_wheelbase,
        r0=g.wheel_radius, b0=g.contact_half_spacing, k_roll=v.anti_roll_stiffness,
        c_yd1=y.damping if y.enabled else 0.0, v_yd0=y.knee_velocity,
        c_yd2=y.damping_beyond_knee if y.enabled else 0.0, k_yd_series=y.series_stiffness, d_yd=y.half_spacing,
    )


def track_params(scenario: Scenario):
    """TrackParams of the scenario, or None for a rigid track."""
    from vtsafety.track import CONVERGED_MODES_PER_SUPPORT, TRACK_MODELS, TrackParams

    t = scenario.track
    foundation = TRACK_MODELS[t.model]
    if foundation is None:
        return None
    r, f = t.rail, t.fastener
    return TrackParams(
        rail_mass=r.mass_per_length, rail_young=r.youngs_modulus, rail_inertia_vertical=r.second_moment_vertical,
        rail_inertia_lateral=r.second_moment_lateral, rail_torsion_stiffness=r.torsional_rigidity,
        rail_density=r.density, rail_polar_inertia=r.polar_second_moment,
        rail_head_to_shear_centre=r.shear_centre_depth, rail_shear_centre_to_foot=r.shear_centre_to_foot,
        rail_foot_half_width=r.foot_half_width, rail_lateral_position=r.lateral_position,
        rail_damping_ratio=r.damping_ratio,
        fastener_spacing=f.spacing, fastener_vertical_stiffness=f.vertical_stiffness,
        fastener_vertical_damping=f.vertical_damping, fastener_lateral_stiffness=f.lateral_stiffness,
        fastener_lateral_damping=f.lateral_damping,
        slab_model=foundation,
        slab_width=t.slab.width, slab_thickness=t.slab.thickness, slab_young=t.slab.youngs_modulus,
        slab_density=t.slab.density, slab_poisson=t.slab.poisson_ratio,
        mortar_vertical_modulus=t.mortar.vertical_stiffness, mortar_vertical_damping=t.mortar.vertical_damping,
        mortar_lateral_modulus=t.mortar.lateral_stiffness, mortar_lateral_damping=t.mortar.lateral_damping,
        base_width=t.base.width, base_thickness=t.base.thickness, base_young=t.base.youngs_modulus,
        base_density=t.base.density, base_poisson=t.base.poisson_ratio,
        subgrade_vertical_modulus=t.subgrade.vertical_stiffness, subgrade_vertical_damping=t.subgrade.vertical_damping,
        subgrade_lateral_modulus=t.subgrade.lateral_stiffness, subgrade_lateral_damping=t.subgrade.lateral_damping,
        end_margin=t.end_margin,  # run_length and vehicle_length: set by the coupled model from its layout
        n_rail_modes=t.rail_modes if isinstance(t.rail_modes, int) else 0, n_slab_modes=t.slab_modes,
        rail_modes_per_support=CONVERGED_MODES_PER_SUPPORT if t.rail_modes == "converged" else 0.0,
        window_length=t.window_length, window_step=t.window_step,
    )


def contact_model(scenario: Scenario):
    """The compiled wheel-rail contact model of the scenario."""
    from vtsafety.contact import ContactParams, build_contact_model
    from vtsafety.contact import model as cm

    c, g = scenario.contact, scenario.vehicle.geometry
    params = ContactParams(
        friction=c.friction, young_modulus=c.youngs_modulus, poisson=c.poisson_ratio,
        rolling_radius=g.wheel_radius, contact_half_distance=g.contact_half_spacing,
        rail_cant=c.rail_cant, track_gauge=c.track_gauge, gauge_depth=c.gauge_measuring_depth,
        back_to_back=c.flange_back_distance, flange_back_position=c.flange_back_position,
        shear_centre_depth=scenario.track.rail.shear_centre_depth,
        normal_model=cm.hertz.NORMAL_MODELS[c.normal_model], creep_model=cm.creep.CREEP_MODELS[c.creep_model],
        geometry_mode=cm.GEOMETRY_MODES[c.geometry], multi_point=c.points == "multi",
        conformal=c.flank == "conformal",
    )
    return build_contact_model(wheel=c.wheel_profile, rail=c.rail_profile, params=params)


def solver_params(scenario: Scenario):
    from vtsafety.dynamics.model import AUTO_DT, SolverParams

    s = scenario.solver
    return SolverParams(
        dt=AUTO_DT if s.time_step == "auto" else s.time_step, lead_in=s.lead_in, ramp_length=min(20.0, s.lead_in), evaluation_length=s.evaluation_length,
        output_spacing=s.output_spacing, max_contact_loss_time=s.max_contact_loss_time,
    )


def evaluation_params(scenario: Scenario):
    from vtsafety.dynamics import EvaluationParams

    e = scenario.evaluation
    g = scenario.vehicle.geometry
    floor = ((e.floor_point_x, e.floor_point_y), (g.half_bogie_distance, 1.0), (-g.half_bogie_distance, 1.0))
    points = {"centre": (0,), "bogies": (1, 2), "all": (0, 1, 2)}[e.carbody_points]
    return EvaluationParams(
        lowpass_hz=e.lowpass, floor_points=floor,
        force_lowpass_hz=None if e.force_lowpass == "none" else float(e.force_lowpass),
        acc_band_hz=None if e.acc_band == "none" else tuple(float(v) for v in e.acc_band),
        sliding_window=float(e.sliding_window), carbody_points=points,
    )


def line_model(scenario: Scenario):
    """The line's design geometry (vtsafety.line.LineModel)."""
    from vtsafety.line import build_line

    return build_line(scenario.line_knots(), rail_spacing=scenario.line.rail_spacing, rounding=scenario.line.rounding)


def build_model(scenario: Scenario, *, contact=None):
    """The coupled vehicle-track model of a scenario (built once per process, then reused);
    ``contact`` a contact model already built for the same contact geometry."""
    from vtsafety import dynamics

    return dynamics.build_model(
        vehicle_params(scenario), track=track_params(scenario),
        contact=contact_model(scenario) if contact is None else contact,
        solver=solver_params(scenario), evaluation=evaluation_params(scenario), line=line_model(scenario),
    )


__all__ = ["build_model", "contact_model", "irregularity_grid", "line_model", "output_positions", "run_layout",
           "solver_params", "track_params",
           "vehicle_length", "vehicle_params"]
