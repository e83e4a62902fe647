"""Curved track: quasi-static equilibrium, balance speed, pure-rolling offset, transitions.

Every check runs the coupled model on rigid track with the conical verification contact, whose
contact points sit at +-b0 from the wheelset centre and whose lateral forces act at rail level,
so that the closed-form balances below hold to first order without contact-geometry terms.
"""

from __future__ import annotations

import numpy as np
import pytest

from vtsafety.dynamics import RUN_OK, SolverParams, VehicleParams, build_model, run_sample
from vtsafety.dynamics.conical import ConicalContact
from vtsafety.line import (
    Segment,
    alignment_knots,
    balance_speed,
    build_line,
    evaluate,
    roll_angle,
    unbalanced_acceleration,
)

G = 9.81
RADIUS = 20000.0  # large against the vehicle: frame yaw differences below 5e-4 rad


def _run(speed, radius, cant, *, transition=150.0, curve=700.0, vehicle=None, contact=None, states=False):
    start = 30.0
    segs = [Segment("transition", transition), Segment("curve", curve, radius, 1, cant), Segment("transition", transition)]
    line = build_line(alignment_knots(segs, start=start))
    total = start + 2 * transition + curve + 40.0
    model = build_model(vehicle=vehicle, contact=contact,
                        solver=SolverParams(lead_in=20.0, ramp_length=10.0, evaluation_length=total - 20.0),
                        line=line)
    x = np.arange(-40.0, total + 50.0, 0.25)
    res = run_sample(model, x=x, rail_irregularity=np.zeros((4, x.size)), speed=speed, record_states=states)
    assert res.status == RUN_OK, res.reason
    return model, res, line, (start + transition, start + transition + curve)


def _steady(model, res, zone, name):
    """Mean and spread of a channel over 120 m of the circular curve ending 30 m before its end
    (the whole vehicle inside, clear of the exit transition's rounded start)."""
    lo, hi = zone
    m = (res.position >= hi - 150.0) & (res.position <= hi - 30.0)
    h = res.histories[list(model.channels).index(name)][m]
    return float(h.mean()), float(np.ptp(h))


def _total_mass(p: VehicleParams) -> float:
    return p.m_c + 2 * p.m_t + 4 * p.m_w


def test_line_geometry_closed_forms():
    # clothoid of length L to curvature 1/R: heading L/(2R) at its end; circular arc: heading
    # s/R and lateral offset s^2/(2R) from its tangent; cant = s_c sin(phi)
    L, R, h = 200.0, 1000.0, 0.15
    line = build_line(alignment_knots([Segment("transition", L), Segment("curve", 300.0, R, -1, h)], start=10.0))
    at = evaluate(line, np.array([10.0 + L / 2, 10.0 + L, 10.0 + L + 100.0]))
    assert at["kappa"] == pytest.approx([-0.5 / R, -1 / R, -1 / R], rel=1e-12)
    assert at["theta"][1] == pytest.approx(-L / (2 * R), rel=1e-12)
    assert at["theta"][2] - at["theta"][1] == pytest.approx(-100.0 / R, rel=1e-12)
    i1, i2, t1 = at["integral"][1], at["integral"][2], at["theta"][1]
    assert i2 - i1 - t1 * 100.0 == pytest.approx(-100.0**2 / (2 * R), rel=1e-12)
    assert 1.5 * np.sin(-at["phi"][2]) == pytest.approx(-h, rel=1e-12)  # right-hand curve: left rail up
    assert at["phi"][0] == pytest.approx(0.5 * at["phi"][1], rel=1e-12)  # linear roll ramp
    # the balance speed makes the unbalanced acceleration vanish; the railway formula
    # sqrt(g R h / s) is its first-order form
    vb = balance_speed(R, h)
    assert unbalanced_acceleration(vb, 1 / R, -roll_angle(h)) == pytest.approx(0.0, abs=1e-12)
    assert vb == pytest.approx(np.sqrt(G * R * h / 1.5), rel=0.01)


def test_balance_speed_no_lateral_acceleration_no_load_transfer():
    cant = 0.06
    v = balance_speed(RADIUS, cant)
    model, res, line, zone = _run(v, RADIUS, cant)
    aq, _ = _steady(model, res, zone, "unbalanced_acceleration")
    ay, spread = _steady(model, res, zone, "acc_y_fp0")
    assert abs(aq) < 1e-9
    # settled (no residual oscillation) and no quasi-static lateral acceleration: 1e-3 m/s^2 is
    # 0.2 % of the 0.47 m/s^2 this curve gives at 350 km/h without cant
    assert spread < 1e-3 and abs(ay) < 1e-3
    for j in range(1, 5):
        pl, _ = _steady(model, res, zone, f"P_w{j}L")
        pr, _ = _steady(model, res, zone, f"P_w{j}R")
        # What remains (0.8 %) is the wheelsets' gyroscopic roll moment I_wy (V/r0)(V/R) and
        # their curving offset (about -2.6 mm: a bogie with stiff primary yaw does not steer
        # radially) moving the contact points outwards under the vehicle's weight -- both in the
        # roll balance below (which holds at this speed as well); measured up to 1.15 %, while at
        # 350 km/h without cant the same curve transfers about 21 % of P.
        assert abs(pl - pr) < 0.015 * pl


@pytest.mark.parametrize("speed, cant", [(350 / 3.6, 0.0), (60.0, 0.03), (balance_speed(RADIUS, 0.06), 0.06),
                                         (40.0, 0.06)],
                         ids=["deficiency-0.47", "excess-0.016", "balance", "excess-0.31"])
def test_steady_curve_equilibrium_forces_and_roll_moment(speed, cant):
    p = VehicleParams()
    model, res, line, zone = _run(speed, RADIUS, cant, states=True)
    aq_model, _ = _steady(model, res, zone, "unbalanced_acceleration")
    phi = -roll_angle(cant)
    aq = float(unbalanced_acceleration(speed, 1 / RADIUS, phi))
    assert aq_model == pytest.approx(aq, rel=1e-9, abs=1e-12)
    # 1. lateral: the rails carry the whole vehicle's unbalanced lateral force, sum H = M a_q
    h_sum = sum(_steady(model, res, zone, f"H_ws{j}")[0] for j in range(1, 5))
    assert h_sum == pytest.approx(_total_mass(p) * aq, rel=2e-3, abs=2.0)
    # 2. roll: moments about the car body frame's x axis at rail level.  Body weights (g_eff)
    # act at their CGs' lateral positions, the lateral pseudo-forces at their heights, the
    # wheelsets' gyroscopic moments I_wy (V/r0)(V/R) must be held too; the wheel loads act at
    # the wheelset centre +-b0 (conical contact), the lateral contact forces at rail level:
    # b0 sum(P_L - P_R) = sum_b (y_b m_b g_eff + h_b m_b q) - sum_j y_j (P_L + P_R) - M_gyro.
    lo, hi = zone
    m = (res.position >= hi - 150.0) & (res.position <= hi - 30.0)
    k = np.flatnonzero(m)[-1]
    s_front = res.position[k]
    veh = model.vehicle
    x_body = np.concatenate([[0.0], veh.x_bogie, veh.x_wheelset])
    s_body = s_front - (veh.x_wheelset[0] - x_body)
    geo = evaluate(line, np.concatenate([[s_body[0]], s_body]))
    offset = geo["integral"][1:] - geo["integral"][0] - geo["theta"][0] * (s_body - s_body[0])
    masses = veh.mass[0::5]
    g_eff = G * np.cos(phi) - speed**2 / RADIUS * np.sin(phi)
    q = -(G * np.sin(phi) + speed**2 / RADIUS * np.cos(phi))
    y = res.states[0::5, k] + offset
    h = veh.z_cg + res.states[1::5, k]
    ch = list(model.channels)
    PL = np.array([res.histories[ch.index(f"P_w{j}L"), k] for j in range(1, 5)])
    PR = np.array([res.histories[ch.index(f"P_w{j}R"), k] for j in range(1, 5)])
    gyro = 4 * p.I_wy * (speed / p.r0) * (speed / RADIUS)
    lhs = veh.b0 * np.sum(PL - PR)
    rhs = np.sum(y * masses * g_eff + h * masses * q) - np.sum(y[3:] * (PL + PR)) - gyro
    # neglected: second-order terms (frame yaw differences < 5e-4 rad times the pitch moments,
    # roll angles times displacements), below 0.2 % of the transfer (~1.7 kN per wheelset per
    # 0.1 m/s^2); this balance fails by 25 % if the suspension preloads act at their nominal
    # arms (no P-delta moment of the car body's 25 mm offset).  At the balance speed the moment
    # is small (the gyroscopic and offset terms only), so 10 N m of absolute slack, 0.2 % of
    # the 5.5 kN m a 0.1 m/s^2 deficiency gives.
    assert lhs == pytest.approx(rhs, rel=2e-3, abs=10.0)
    # the textbook estimate without displacements (sum m h q / b0) is 20-40 % low: the car
    # body's outward shift on its secondary suspension adds to the transfer
    if abs(aq) > 0.01:
        naive = np.sum(veh.z_cg * masses * q)
        assert 1.0 < lhs / naive < 1.5
        assert np.sign(lhs) == np.sign(q)  # cant deficiency (q < 0, outwards right): right wheels loaded


def test_soft_guided_wheelsets_roll_on_the_pure_rolling_line():
    # Wheelsets almost free in yaw (primary longitudinal stiffness 1e4 N/m instead of 9.8e6, no
    # anti-yaw dampers, soft secondary longitudinal) at the balance speed: each settles radially
    # where the rolling-radius difference 2 lambda y equals 2 r0 b0 / R (pure rolling),
    # y = -r0 b0 / (lambda R) (outwards).  Without yaw stiffness the kinematic mode is only
    # neutrally stable, so the primary carries longitudinal damping (1e6 N s/m: a yaw damping of
    # 2e6 N m s/rad, no static moment) and the offsets are averaged over 8 kinematic wavelengths
    # 2 pi sqrt(r0 b0 / lambda) (16 m).
    lam, R, cant = 0.05, 3000.0, 0.02
    p = VehicleParams(k_px=1.0e4, c_px=1.0e6, k_sx=1.0e3, c_yd1=0.0)
    cm = ConicalContact(conicity=lam, r0=p.r0, b0=p.b0)
    v = balance_speed(R, cant)
    model, res, line, zone = _run(v, R, cant, vehicle=p, contact=cm, transition=100.0, curve=1200.0)
    y0 = -p.r0 * p.b0 / (lam * R)
    wave = 2 * np.pi * np.sqrt(p.r0 * p.b0 / lam)
    end = zone[1] - 30.0
    m = (res.position > end - 8 * wave) & (res.position <= end)
    # The residual primary yaw moment 2 k_px d^2 (L_t/R) must be carried by longitudinal creep,
    # which shifts y by M r0 / (2 f11 b0 lambda): with f11 ~ 8e6 N that is ~1e-7 m, 0.01 % of y0.
    for j in range(1, 5):
        y = res.histories[list(model.channels).index(f"y_ws{j}")][m]
        assert np.max(np.abs(y - y0)) < 0.6 * abs(y0)  # bounded: no hunting
        # measured 0.1-1.4 %: the residual oscillation of the leading bogie's wheelsets
        assert y.mean() == pytest.approx(y0, rel=0.02)


def test_long_transition_follows_the_ramp_without_a_spurious_peak():
    speed, cant = 350 / 3.6, 0.0
    model, res, line, zone = _run(speed, RADIUS / 2, cant, transition=400.0, curve=200.0)
    ch = list(model.channels)
    aq = res.histories[ch.index("unbalanced_acceleration")]
    ay = res.histories[ch.index("acc_y_fp0")]
    h_sum = sum(res.histories[ch.index(f"H_ws{j}")] for j in range(1, 5))
    mass = _total_mass(VehicleParams())
    final = speed**2 * 2 / RADIUS
    assert aq.max() == pytest.approx(final, rel=1e-9)
    pos = res.position
    # In the second half of each 400 m ramp (after the car body's ~1 Hz sway mode has taken up
    # the ramp) the car body's lateral acceleration and the rails' total lateral force follow
    # the quasi-static a_q(s) and M a_q(s) within 1 % of the final value (measured: 0.3-0.4 %).
    for m in ((pos > zone[0] - 200) & (pos < zone[0]), (pos > zone[1] + 200) & (pos < zone[1] + 400)):
        assert np.max(np.abs(ay[m] - aq[m])) < 0.01 * final
        assert np.max(np.abs(h_sum[m] - mass * aq[m])) < 0.01 * mass * final
    # No spurious peak: the largest value is the sway mode's overshoot where the ramp stops
    # (a step of the jerk), measured 4.6 %; an unrounded ramp end would add the frames' roll and
    # yaw impulses on top
    assert ay.max() < 1.06 * final
    # and at the start of the ramp the response lags (no kick ahead of the ramp)
    first = (pos > zone[0] - 400) & (pos < zone[0] - 300)
    assert np.all(ay[first] <= aq[first] + 0.01 * final)


def test_tangent_line_changes_nothing():
    model0 = build_model(solver=SolverParams(lead_in=20.0, ramp_length=10.0, evaluation_length=60.0))
    straight = build_line(alignment_knots([Segment("tangent", 500.0)]))
    assert not straight.curved
    model1 = build_model(solver=SolverParams(lead_in=20.0, ramp_length=10.0, evaluation_length=60.0), line=straight)
    x = np.arange(-40.0, 150.0, 0.25)
    rng = np.random.default_rng(7)
    irr = 1e-3 * np.cumsum(rng.normal(size=(4, x.size)), axis=1) / np.sqrt(x.size)
    r0 = run_sample(model0, x=x, rail_irregularity=irr, speed=80.0)
    r1 = run_sample(model1, x=x, rail_irregularity=irr, speed=80.0)
    assert model0.channels == model1.channels
    assert np.array_equal(r0.histories, r1.histories)
    assert np.array_equal(r0.extreme_max, r1.extreme_max)


def test_a_run_must_start_on_tangent_track():
    line = build_line([(0.0, 1e-3, 0.0), (100.0, 1e-3, 0.0)])
    model = build_model(solver=SolverParams(lead_in=20.0, ramp_length=10.0, evaluation_length=40.0), line=line)
    x = np.arange(-20.5, 120.0, 0.25)  # the leading wheelset starts at 0 m (vehicle length 20 m)
    with pytest.raises(ValueError, match="tangent and level where the vehicle starts"):
        run_sample(model, x=x, rail_irregularity=np.zeros((4, x.size)), speed=50.0)


@pytest.mark.parametrize("speed_kmh", [60.0, 130.0], ids=["excess", "deficiency"])
def test_tight_curve_profile_contact_flange_and_equilibrium(speed_kmh):
    # The shipped tight curve (R = 700 m, 120 mm cant) with the profile contact (S1002 on CHN60
    # at 1353 mm back-to-back, the pair these bounds were measured on; every point of each
    # wheel, conformal flank, table geometry), on rigid track to keep it short.  Whatever the
    # contact geometry, the rails carry the vehicle's whole unbalanced lateral force; and the
    # leading wheelset runs on its flange: beyond the lateral shift where the outer wheel's
    # contact angle jumps (from the contact model's own geometry, ~8.8 mm).
    from vtsafety.config.loader import scenario_from_text
    from vtsafety.contact.characterise import characterise
    from vtsafety.study import build_model as build_scenario_model, contact_model, irregularity_grid

    sc = scenario_from_text(f"""
track: {{model: rigid}}
contact: {{flange_back_distance: 1353 mm}}
line: {{curve: {{radius: 700 m, cant: 120 mm, transition: 120 m, length: 300 m, start: 30 m}}}}
operation: {{speeds: [{speed_kmh} km/h]}}
solver: {{lead_in: 20 m, evaluation_length: 560 m}}
""")
    model = build_scenario_model(sc)
    x = irregularity_grid(sc)
    v = speed_kmh / 3.6
    res = run_sample(model, x=x, rail_irregularity=np.zeros((4, x.size)), speed=v)
    assert res.status == RUN_OK, res.reason
    ch = list(model.channels)
    m = (res.position > 300.0) & (res.position < 420.0)  # whole vehicle in the circular curve
    aq = float(unbalanced_acceleration(v, 1 / 700.0, -roll_angle(0.12)))
    # the sum at each output, then its median; measured within 5e-7 (with one point per wheel
    # the second bogie's leading wheelset, at the flange-contact onset, chatters between tread
    # and flange by 8-10 kN at 130 km/h, and the median of the chattering sum missed by up to
    # 5.8e-3 while its mean met the balance to 3e-5)
    h_sum = sum(res.histories[ch.index(f"H_ws{j}")][m] for j in range(1, 5))
    assert np.median(h_sum) == pytest.approx(_total_mass(VehicleParams()) * aq, rel=1e-5)
    assert np.ptp(h_sum) < 0.05e3  # no chatter
    shifts = -np.arange(0.0, 0.0095, 0.00025)
    angle = characterise(contact_model(sc), shifts).rows[:, 10]  # right wheel contact angle [deg]
    onset = shifts[np.argmax(angle > 15.0)]
    y1 = np.median(res.histories[ch.index("y_ws1")][m])
    assert y1 < onset < -0.008
    assert np.median(res.histories[ch.index("QP_w1R")][m]) > 0.1  # the flange pushes the wheel inwards


def test_cant_ramp_each_bogie_carries_its_share_in_its_own_frame():
    # A slow cant ramp without curvature (a test case, not a real alignment): quasi-statically the
    # rails under each bogie carry the lateral weight components of everything that bogie holds,
    # each in the frame where it acts -- the wheelsets and the bogie at their own roll angle, and
    # the car body's half weight, which reaches the bogie along the car body's vertical, at the
    # bogie's roll angle (to first order).  Without the preload's tilt in the rolled bogie frame
    # the front and rear sums would be off by +-m_c g phi' L_c / 2 (about 4 % here).
    phi1 = -0.1
    line = build_line([(30.0, 0.0, 0.0), (430.0, 0.0, phi1), (900.0, 0.0, phi1)])
    p = VehicleParams()
    model = build_model(solver=SolverParams(lead_in=20.0, ramp_length=10.0, evaluation_length=500.0), line=line)
    x = np.arange(-40.0, 600.0, 0.25)
    speed = 10.0
    res = run_sample(model, x=x, rail_irregularity=np.zeros((4, x.size)), speed=speed)
    assert res.status == RUN_OK, res.reason
    ch = list(model.channels)
    veh = model.vehicle
    k = np.argmin(np.abs(res.position - 250.0))  # the whole vehicle on the ramp
    s_front = res.position[k]

    def phi(x_body):
        return float(evaluate(line, np.array([s_front - (veh.x_wheelset[0] - x_body)]))["phi"][0])

    for bogie, wheelsets in ((0, (1, 2)), (1, (3, 4))):
        h = sum(res.histories[ch.index(f"H_ws{j}"), k] for j in wheelsets)
        expected = G * (p.m_w * sum(np.sin(phi(veh.x_wheelset[j - 1])) for j in wheelsets)
                        + (p.m_t + p.m_c / 2) * np.sin(phi(veh.x_bogie[bogie])))
        # quasi-static at 10 m/s: the frames' roll rate (2.5e-3 rad/s) leaves < 0.3 % dynamic residue
        assert h == pytest.approx(expected, rel=5e-3)
