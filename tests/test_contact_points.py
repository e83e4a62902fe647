"""Multi-point contact geometry: every separate valley of the wheel-rail gap is found, and the
two-point regions agree with a brute-force evaluation of the gap function.

The reference evaluates the vertical gap of the centred, unrolled, unyawed wheel over every node
of the wheel profile grid (0.05 mm) with numpy, the rail height linearly interpolated, takes its
local minima with scipy's prominence-based peak finder and applies the same selection rule
(the deepest, and per side the deepest valley at least MIN_SEPARATION away) -- independent of
the search's coarse walk, ridge bookkeeping and refinement.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import find_peaks

from vtsafety import study
from vtsafety.config import scenario_from_text
from vtsafety.contact import kernel as K
from vtsafety.contact.points import MAX_POINTS, MIN_SEPARATION, PROMINENCE, search_points

SHIFTS = np.arange(0.0, 12.0e-3, 0.01e-3)  # 0.01 mm steps over the tread and the flange
#: the reference pair of the measurements below: S1002 on CHN60 at 1:40 with 1353 mm back-to-back
#: (the default until the pairing took the S1002's nominal 1360 mm), whose single contact point
#: crosses the tread at 4.27 mm and reaches the flange root beyond 8.8 mm: one pair with every
#: regime (tread jump, flange root, flange) inside 0-10 mm; the default pair's own two-point
#: region is checked in tests/test_default_pairing.py
PAIR = "flange_back_distance: 1353 mm"


@pytest.fixture(scope="module")
def cm():
    return study.contact_model(scenario_from_text(f"contact: {{geometry: online, {PAIR}}}\n"))


def _brute(cm, y):
    """Gaps and wheel abscissae of the contact valleys, deepest first (left wheel, rails at
    rest): the deepest, and on either side of it the deepest valley at least MIN_SEPARATION away."""
    u = cm.wheel_u0 + cm.wheel_du * np.arange(cm.wheel_h.size)
    ur_grid = cm.rail_u0 + cm.rail_du * np.arange(cm.rail_z.size)
    ur = y + cm.b + u - cm.rail_y0
    g = cm.z0 - cm.r0 - cm.wheel_h - np.interp(ur, ur_grid, cm.rail_z)
    g = np.where((ur >= ur_grid[0]) & (ur <= ur_grid[-1]), g, 1.0)
    peaks, _ = find_peaks(-g, prominence=PROMINENCE)
    first = peaks[np.argmin(g[peaks])]
    keep = [first]
    for side in (u[peaks] < u[first], u[peaks] > u[first]):
        cand = peaks[side & (np.abs(u[peaks] - u[first]) >= MIN_SEPARATION)]
        if cand.size:
            keep.append(cand[np.argmin(g[cand])])
    keep = np.array(keep)[np.argsort(g[keep], kind="stable")]
    return g[keep], u[keep]


def _search(cm, y):
    """The search's points, deepest first (slot 0 is the deepest by construction)."""
    out = np.empty((MAX_POINTS, K.N_SEARCH))
    n = search_points(cm, 1, y, 0.0, 0.0, 0.0, np.zeros(6), out)
    rows = out[np.isfinite(out[:, K.S_GAP])]
    assert rows.shape[0] == n and rows[0, K.S_GAP] == out[0, K.S_GAP]
    rows = rows[np.argsort(rows[:, K.S_GAP], kind="stable")]
    return rows[:, K.S_GAP].copy(), rows[:, K.S_UW].copy()


def _edges(flags):
    """Shifts [m] where a boolean sequence over SHIFTS changes, at the midpoint of the step."""
    i = np.flatnonzero(np.diff(flags.astype(int)))
    return 0.5 * (SHIFTS[i] + SHIFTS[i + 1])


def test_the_deepest_point_is_the_single_point_search(cm):
    res = np.empty(K.N_SEARCH)
    for y in np.linspace(-10e-3, 10e-3, 41):
        K.search_wheel(cm, 1, y, 0.0, 0.0, 0.0, np.zeros(6), res)
        gaps, us = _search(cm, y)
        assert (gaps[0], us[0]) == (res[K.S_GAP], res[K.S_UW])


def test_points_match_the_brute_force_valleys(cm):
    checked = 0
    for y in SHIFTS[::10]:
        gaps, us = _search(cm, y)
        gb, ub = _brute(cm, y)
        assert gaps.size == gb.size, f"y = {y * 1e3:.2f} mm"
        # positions within two fine grid steps (0.1 mm), gaps within 0.5 um (0.2 % where the
        # wheel overlaps the steep flange flank by a millimetre): the search refines to a
        # parabolic vertex on the Hermite profile, the reference takes the nearest node of a
        # linear interpolation
        assert np.allclose(us, ub[:gaps.size], atol=2 * cm.wheel_du)
        assert np.allclose(gaps, gb[:gaps.size], rtol=2e-3, atol=5e-7)
        checked += gaps.size > 1
    assert checked >= 3  # the sweep crosses two-point shifts


@pytest.mark.parametrize("approach", [0.02e-3, 0.1e-3])
def test_two_point_regions_agree_with_the_brute_force_to_005_mm(cm, approach):
    """Lowered until the deepest point overlaps by ``approach`` (about the Hertz approach of a
    lightly and of a fully loaded wheel), a second valley at least MIN_SEPARATION away carries
    load where it overlaps too: its gap less than ``approach`` above the first."""

    def two_point(res):
        gaps, us = res
        far = np.abs(us[1:] - us[0]) >= MIN_SEPARATION
        return bool(np.any((gaps[1:] - gaps[0] < approach) & far))

    found = np.array([two_point(_search(cm, y)) for y in SHIFTS])
    ref = np.array([two_point(_brute(cm, y)) for y in SHIFTS])
    e_found, e_ref = _edges(found), _edges(ref)
    print(f"approach {approach * 1e3:.2f} mm: two-point regions {np.round(e_ref * 1e3, 3)} mm (reference), "
          f"{np.round(e_found * 1e3, 3)} mm (search)")
    # the default pair has two-point regions around the tread-to-flange-root jump and on the flange
    assert e_ref.size >= 4
    assert e_found.size == e_ref.size
    assert np.max(np.abs(e_found - e_ref)) <= 0.05e-3
    # the flange region widens with the approach (more of the second valley under the rail)
    assert found.sum() > 10


def test_no_spurious_points_on_the_conical_part_of_the_tread(cm):
    for y in np.linspace(-3e-3, 3e-3, 13):
        gaps, _ = _search(cm, y)
        assert gaps.size == 1


def _loaded_sweep(points, shifts):
    from vtsafety.contact.characterise import _loaded

    cm = study.contact_model(scenario_from_text(f"contact: {{points: {points}, {PAIR}}}\n"))
    ok, p_left, h = [], [], []
    start = None
    for y in shifts:  # from the centre outwards, each from its neighbour's balance (as characterise)
        _, phi, d, converged, _, z = _loaded(cm, float(y), 140e3, 0.0, start)
        start = (z, phi) if converged else None
        ok.append(converged)
        p_left.append(d[0, K.DIAG_P])
        h.append(d[0, K.DIAG_Q] + d[1, K.DIAG_Q])
    return np.array(ok), np.array(p_left), np.array(h)


def test_the_loaded_balance_converges_through_flange_contact_and_the_forces_stay_continuous():
    """A wheelset carrying 140 kN at rest, shifted 0 to 9.9 mm in 0.01 mm steps (default pair,
    table path): with every separate point carrying load the vertical and roll balance is met at
    every shift, and up to 9.5 mm neither the left wheel load nor the lateral force changes by
    more than the local slope of the flange contact gives per step (measured: at most 0.13 kN
    and 0.42 kN, both at 9.41 mm on the flange; before a valley's approach was weighted by its
    prominence (points.approach_weight) a valley born inside the loaded patch made steps of
    0.70 kN and 1.57 kN at 4.6 mm).  With the deepest point only the balance has no solution at
    the tread-to-flange-root jump (4.27 and 4.28 mm)."""
    shifts = np.arange(0.0, 9.9001e-3, 0.01e-3)
    ok, p_left, h = _loaded_sweep("multi", shifts)
    assert ok.all(), f"unconverged at {np.round(shifts[~ok] * 1e3, 2)} mm"
    # beyond 9.5 mm the flange angle steepens (28 to 40 degrees by 9.9 mm) and the load rises
    # by up to 1.6 kN and H by 5.4 kN per step, with or without the multi-point model; below it
    # twice the largest measured step bounds the smooth variation and fails on a jump like the
    # 0.70 / 1.57 kN of an unweighted valley birth
    upto = shifts[:-1] < 9.5e-3
    assert np.max(np.abs(np.diff(p_left))[upto]) < 0.25e3
    assert np.max(np.abs(np.diff(h))[upto]) < 0.8e3
    ok1, _, _ = _loaded_sweep("single", shifts[(shifts > 4.0e-3) & (shifts < 4.6e-3)])
    assert not ok1.all()


def test_the_approach_weight_is_continuous_at_birth_parting_and_the_swap_of_the_deepest_point():
    from vtsafety.contact.points import approach_weight

    g0, ridge = -0.10e-3, -0.04e-3
    # a valley born at the ridge level carries nothing; one whose overlap region has parted from
    # the deepest one's (ridge above the rail) carries its full approach
    assert approach_weight(g0, ridge, ridge) == 0.0
    assert approach_weight(g0, -0.05e-3, 0.0) == 1.0
    assert approach_weight(g0, -0.05e-3, 1.0e-6) == 1.0
    # towards the parting the weight tends to 1 (p_k / -ridge), towards equal depths as well
    # (p_k / p_0): no step where the roles of the points or the regime change
    assert approach_weight(g0, -0.05e-3, -1.0e-9) == pytest.approx(1.0)
    assert approach_weight(g0, g0 + 1.0e-12, ridge) == pytest.approx(1.0, abs=1e-7)
    assert approach_weight(g0, g0, ridge) == 1.0
    # in between: monotone in the valley's depth, within [0, 1]
    gk = np.linspace(ridge, g0, 201)
    w = np.array([approach_weight(g0, g, ridge) for g in gk])
    assert np.all(np.diff(w) >= 0.0) and w[0] == 0.0 and w[-1] == 1.0
    # no ridge found (NaN): the plain multi-Hertzian rule
    assert approach_weight(g0, -0.05e-3, np.nan) == 1.0


# --- closed form: a wheel of two cones on a circular rail head ---------------------------------
# The wheel's tread is a 1:40 cone, inboard of the kink at u = -15.8 mm a 0.2 cone; the rail head a
# circle of radius R = 0.1 m, no cant.  Each cone touches the circle where the circle's slope is
# the cone's: two separate contacts 17 mm apart on the rail, the kink between them a ridge of the
# gap.  For a straight line z = m v + c over the circle z = sqrt(R^2 - v^2) - R the vertical gap is
# c + R - R sqrt(1 + m^2) at v = -m R / sqrt(1 + m^2) and the normal approach is minus that times
# cos(atan m); the Hertz curvature half-sums are cos(gamma) / (2 r) along the rolling direction
# (the cone, Meusnier) and 1 / (2 R) across (the rail, the cone being straight).
TAPER_TREAD, TAPER_INNER, KINK, R_HEAD = 1.0 / 40.0, 0.2, -15.8e-3, 0.1


def _two_cone_model(geometry, conformal=False):
    from vtsafety.contact.model import GEOMETRY_MODES, ContactParams, build_contact_model
    from vtsafety.contact.profiles import Profile, resample

    u = np.linspace(-0.045, 0.065, 2201)
    h = np.where(u >= KINK, -TAPER_TREAD * u, -TAPER_TREAD * KINK - TAPER_INNER * (u - KINK))
    pts = np.column_stack([u, h])
    wheel = Profile("two cones", "wheel", pts, resample(pts), "tests")
    # the circle's head is 36 mm wide: its gauge point is taken 3 mm below the crown; Hertz
    # ellipses on the 11.3 degree inner cone too (its conformal patch: test_contact_conformal.py)
    params = ContactParams(rail_cant=0.0, gauge_depth=3.0e-3, multi_point=True,
                           geometry_mode=GEOMETRY_MODES[geometry], conformal=conformal)
    return build_contact_model(wheel, f"circle:{R_HEAD}", params)


def _two_cone_reference(cm, y, z):
    """(wheel u, normal approach, normal force, contact angle) of each cone's contact, left wheel."""
    from test_contact_hertz import _independent

    d = y + cm.b - cm.rail_y0  # rail abscissa of wheel u = 0
    out = []
    for m, c, h_at in ((TAPER_TREAD, cm.z0 + z - cm.r0 - TAPER_TREAD * d, lambda u: -TAPER_TREAD * u),
                       (TAPER_INNER, cm.z0 + z - cm.r0 + TAPER_TREAD * KINK - TAPER_INNER * (d + KINK),
                        lambda u: -TAPER_TREAD * KINK - TAPER_INNER * (u - KINK))):
        gap = c + R_HEAD - R_HEAD * np.hypot(1.0, m)
        u = -m * R_HEAD / np.hypot(1.0, m) - d
        approach = -gap / np.hypot(1.0, m)
        curv_roll = 0.5 / np.hypot(1.0, m) / (cm.r0 + h_at(u))
        force = _independent(curv_roll, 0.5 / R_HEAD, approach)[0]
        out.append((u, approach, force, np.arctan(m)))
    return out


@pytest.mark.parametrize("geometry", ["online", "table"])
@pytest.mark.parametrize("y, z", [(0.0, -0.05e-3), (0.2e-3, -0.08e-3), (0.6e-3, -0.10e-3)])
def test_two_cones_on_a_circular_head_give_each_point_its_hertz_force(geometry, y, z):
    cm = _two_cone_model(geometry)
    ws = np.zeros(9)
    ws[0], ws[1] = y, z
    out_ws, out_rail, d = np.zeros(6), np.zeros((2, 4)), np.zeros((2, K.N_DIAG))
    assert K.wheelset_contact(cm, ws, np.zeros((2, 6)), 0.0, out_ws, out_rail, d) == K.CONTACT_OK
    assert d[0, K.DIAG_NPOINTS] == 2
    blocks = [o for o in (0, K.DIAG_SECONDARY, K.DIAG_SECONDARY + K.N_POINT_DIAG) if d[0, o + K.DIAG_N] > 0]
    assert len(blocks) == 2
    p_ref = q_ref = 0.0
    for u, approach, force, alpha in _two_cone_reference(cm, y, z):
        o = min(blocks, key=lambda b: abs(d[0, b + K.DIAG_YW] - u))
        # the points lie 8 mm from the kink, where the spline through the cones is straight to
        # round-off; the search's parabolic vertex is exact on a parabola-like gap: positions to
        # 1 um, approaches and forces to 1e-6 (measured 1.4e-8: the Hertz solvers' tolerance)
        assert d[0, o + K.DIAG_YW] == pytest.approx(u, abs=1e-6)
        assert d[0, o + K.DIAG_WEIGHT] == 1.0  # the kink's ridge stays above the rail
        assert d[0, o + K.DIAG_PEN] == pytest.approx(approach, rel=1e-6)
        assert d[0, o + K.DIAG_N] == pytest.approx(force, rel=1e-6)
        assert d[0, o + K.DIAG_DELTA] == pytest.approx(alpha, abs=1e-6)
        p_ref += force * np.cos(alpha)
        q_ref -= force * np.sin(alpha)
    # the wheel's forces are the sums over its points (no creep at rest)
    assert d[0, K.DIAG_P] == pytest.approx(p_ref, rel=1e-6)
    assert d[0, K.DIAG_Q] == pytest.approx(q_ref, rel=1e-6)


def test_the_wheelset_force_is_the_sum_over_every_point():
    from vtsafety.contact.characterise import _loaded

    cm = study.contact_model(scenario_from_text(f"contact: {{points: multi, {PAIR}}}\n"))
    _, phi, d, ok, fz, _ = _loaded(cm, 9.0e-3, 140e3)  # on the flange, two points on the left wheel
    assert ok and d[0, K.DIAG_NPOINTS] == 2
    per_point = sum(d[w, o + K.DIAG_P] for w in range(2)
                    for o in (0, K.DIAG_SECONDARY, K.DIAG_SECONDARY + K.N_POINT_DIAG))
    # DIAG_P of the first block is the wheel's total: the first point's own share plus the others
    own = d[0, K.DIAG_P] - d[0, K.DIAG_SECONDARY + K.DIAG_P] - d[0, K.DIAG_SECONDARY + K.N_POINT_DIAG + K.DIAG_P]
    assert own > 0 and d[0, K.DIAG_SECONDARY + K.DIAG_P] + d[0, K.DIAG_SECONDARY + K.N_POINT_DIAG + K.DIAG_P] > 1e3
    assert d[0, K.DIAG_P] + d[1, K.DIAG_P] == pytest.approx(fz, rel=1e-12)
    assert per_point - d[0, K.DIAG_P] - d[1, K.DIAG_P] == pytest.approx(
        d[0, K.DIAG_SECONDARY + K.DIAG_P] + d[0, K.DIAG_SECONDARY + K.N_POINT_DIAG + K.DIAG_P]
        + d[1, K.DIAG_SECONDARY + K.DIAG_P] + d[1, K.DIAG_SECONDARY + K.N_POINT_DIAG + K.DIAG_P], rel=1e-12)


def test_characterisation_lists_the_points_per_wheel():
    from vtsafety.contact.characterise import characterise

    # 9.1 mm: at 9.00-9.04 mm the single point jumps between tread and flange root, and its
    # balance has no solution (as at 4.27 mm)
    shifts = np.array([0.0, 9.1e-3])
    names = None
    res = {}
    for points in ("multi", "single"):
        cm = study.contact_model(scenario_from_text(f"contact: {{points: {points}, {PAIR}}}\n"))
        c = characterise(cm, shifts)
        names = [col[0] for col in c.columns]
        res[points] = c.rows
    multi, single = res["multi"], res["single"]
    k = names.index
    assert multi[0, k("points_left")] == 1 and multi[1, k("points_left")] == 2
    assert multi[1, k("N2_left")] > 1.0 and multi[1, k("yw2_left")] < -10.0  # on the flange [kN, mm]
    assert np.all(single[:, k("points_left")] == 1) and np.all(single[:, k("N2_left")] == 0.0)
    # at 9.1 mm the second point (-17.9 mm on the profile) carries 33.5 kN normal force:
    # H -18.6 kN against -25.0 kN with one point
    assert abs(multi[1, k("H")]) < abs(single[1, k("H")]) - 5.0


# --- coupled: flange contact in a tight curve ----------------------------------------------------
def _tight_curve(points):
    """R = 700 m, 120 mm cant at 130 km/h (cant deficiency), rigid track, no irregularity: 30 m of
    the circular curve, every channel."""
    from vtsafety import dynamics
    from vtsafety.config import Scenario, load_scenario
    from vtsafety.study import build_model, irregularity_grid
    from conftest import REPO_ROOT

    data = load_scenario(REPO_ROOT / "configs" / "curve-700-tight.yaml").model_dump(mode="json")
    data["track"]["model"] = "rigid"
    data["solver"].update(evaluation_length=30.0, output_spacing=0.5)
    data["contact"]["points"] = points
    data["contact"]["flange_back_distance"] = 1.353  # the reference pair (PAIR)
    data["operation"]["speeds"] = [130 / 3.6]
    sc = Scenario.model_validate(data)
    model = build_model(sc)
    x = irregularity_grid(sc)
    res = dynamics.run_sample(model, x=x, rail_irregularity=np.zeros((4, x.size)), speed=130 / 3.6)
    assert res.reason == "ok"
    names = list(model.channels)
    return {n: res.histories[names.index(n)] for n in names}


def test_a_tight_curve_runs_with_two_points_on_the_flanging_wheel():
    """The second bogie's leading wheelset (ws3) runs at -9 mm, where the outer (right) wheel's gap
    has its tread and flange-root valleys both under the rail: with multi-point contact its
    further point carries 20-36 kN (mean 27 kN) of the 68 kN wheel load over the whole window, and
    the further-point channels P2 say so; every other wheel touches at one point."""
    single, multi = _tight_curve("single"), _tight_curve("multi")
    assert not any(n.startswith("P2_") for n in single)
    p2 = multi["P2_w3R"]
    assert np.all(p2 > 10e3) and np.all(p2 < multi["P_w3R"])
    for w in ("w1L", "w1R", "w2L", "w2R", "w3L", "w4L", "w4R"):
        assert np.max(np.abs(multi[f"P2_{w}"])) < 1.0, w  # round-off of the filter only [N]
    # the wheel load follows the quasi-static balance of the curve: the same to 1 %
    assert np.mean(multi["P_w3R"]) == pytest.approx(np.mean(single["P_w3R"]), rel=0.01)
    # the leading wheelset, on one point in both models, is coupled to ws3 only through the bogies
    # and the car body: its guidance force and Q/P agree to 2 % (measured 0.09 % and 0.06 %)
    assert np.mean(multi["H_ws1"]) == pytest.approx(np.mean(single["H_ws1"]), rel=0.02)
    assert np.mean(multi["QP_w1R"]) == pytest.approx(np.mean(single["QP_w1R"]), rel=0.02)
    # ws3 shares its outer wheel's load between the flange root and the tread: it runs further out
    # (measured -9.00 -> -9.09 mm) and its outer Q/P rises (0.060 -> 0.063); bands a few times the
    # measured change, to catch a sign error or a lost point
    dy = np.mean(multi["y_ws3"]) - np.mean(single["y_ws3"])
    dqp = np.mean(multi["QP_w3R"]) - np.mean(single["QP_w3R"])
    assert -0.3e-3 < dy < 0.0
    assert 0.0 < dqp < 0.015
