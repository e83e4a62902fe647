"""The default wheel-rail pairing: its documented geometry, its two-point region, and coupled runs
through that region without wheel-load chatter.

The default is the S1002 wheel as defined (EN 13715, 32.5 mm flange) at the standard-gauge
nominal back-to-back of 1360 mm on CHN60 at 1:40 in 1435 mm gauge (docs/wheel-rail-pairing.md).
Near the centred position its gap has two valleys under the rail: the tread and the gauge-side
tread (rail abscissa -10.6 mm); the deepest point moves from one to the other at a lateral shift
of 0.83 mm, which gives the pairing its equivalent conicity of 0.16.  One contact point per
wheel jumps there; every separate point carrying load (``contact.points: multi``, the default)
does not.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.optimize import brentq
from typer.testing import CliRunner

from vtsafety import study
from vtsafety.config import Scenario, scenario_from_text
from vtsafety.config.scenario import S1002_FLANGE_THICKNESS, TSI_S1002_ACTIVE_FACES, Contact
from vtsafety.contact import N_DIAG, rigid_contact_position, wheelset_contact


def test_the_default_pairing_is_the_documented_s1002_wheelset():
    c = Contact()
    assert (c.wheel_profile, c.rail_profile, c.points) == ("S1002", "CHN60", "multi")
    assert (c.flange_back_distance, c.track_gauge, c.rail_cant) == (1.360, 1.435, 1.0 / 40.0)
    s_r = c.flange_back_distance + 2.0 * S1002_FLANGE_THICKNESS  # active-face distance 1425 mm
    assert TSI_S1002_ACTIVE_FACES[0] <= s_r <= TSI_S1002_ACTIVE_FACES[1]
    assert not [w for w in Scenario().warnings() if w.startswith("[contact")]
    # the former default: the undocumented name, and an active-face distance of 1418 mm
    old = scenario_from_text("contact: {wheel_profile: S1002CN, flange_back_distance: 1353 mm}\n")
    warnings = [w for w in old.warnings() if w.startswith("[contact")]
    assert any(w.startswith("[contact -> wheel_profile] S1002CN is read as the S1002") for w in warnings)
    assert any(w.startswith("[contact -> flange_back_distance]") and "S_R = 1418 mm" in w for w in warnings)


def test_vts_contact_characterises_the_scenario_default():
    from vtsafety.cli.main import app
    from vtsafety.contact.characterise import equivalent_conicity

    result = CliRunner().invoke(app, ["contact", "--json", "--y-max", "2", "--step", "0.5"])
    assert result.exit_code == 0, result.output
    doc = json.loads([ln for ln in result.stdout.splitlines() if ln.startswith("{")][-1])
    assert (doc["wheel"], doc["rail"]) == ("S1002", "CHN60")
    assert doc["back_to_back_m"] == pytest.approx(1.360)
    # the geometry of the solver's model (which gives the report's conicity): the same to 1e-4
    # (measured 1.4e-5: vts contact builds its own model, with E = 2.059e11 Pa, and the two
    # interpolate the contact table at different poses)
    assert doc["equivalent_conicity"] == pytest.approx(equivalent_conicity(study.contact_model(Scenario())), rel=1e-4)


def _models():
    def model(geometry, points):
        return study.contact_model(scenario_from_text(f"contact: {{geometry: {geometry}, points: {points}}}\n"))

    return {k: model(*k) for k in (("table", "multi"), ("online", "multi"), ("table", "single"))}


def _vertical_force(cm, y, z):
    ws, rail = np.zeros(9), np.zeros((2, 6))
    out_ws, out_rail, diag = np.zeros(6), np.zeros((2, 4)), np.zeros((2, N_DIAG))
    ws[0], ws[1] = y, z
    wheelset_contact(cm, ws, rail, 0.0, out_ws, out_rail, diag)
    return out_ws[2]


def test_the_table_path_keeps_both_points_through_the_two_point_region():
    """The wheelset held at the height where it carries 114 kN centred (the static axle load),
    then shifted through the swap at 0.83 mm.  Before, the table path read each valley from a
    slot of the table's nodes; past the swap the tread valley sits in slot 0 at one node and in
    no slot at the next, so it was lost (measured 0.1 mm below the rigid contact height: the
    vertical force fell from 385 to 189 kN within 2 um of shift).  In cells whose nodes hold
    different valleys the valleys are now matched across the nodes by wheel abscissa
    (vtsafety.contact.points.matched_cell_points), and the forces are continuous (steps shrink
    with the shift step: measured 1.78 kN per um at the swap, 0.18 kN per 0.1 um), while the
    single point jumps by 52.7 kN."""
    cms = _models()
    # the reference: the online search walking every wheel grid node (0.05 mm) instead of every
    # coarse_stride-th, so that its valleys and ridges are found the most exactly
    cms["fine"] = cms[("online", "multi")]._replace(coarse_stride=1)
    rail, pos = np.zeros((2, 6)), np.zeros(2)
    rigid_contact_position(cms[("online", "multi")], 0.0, rail, pos)
    z = brentq(lambda zz: _vertical_force(cms[("online", "multi")], 0.0, zz) - 114e3, pos[0] - 5e-4, pos[0])
    ys = np.arange(0.5e-3, 1.2e-3, 1e-6)
    f = {k: np.array([_vertical_force(cm, y, z) for y in ys]) for k, cm in cms.items()}
    # the table (valleys matched across the cells' nodes, vtsafety.contact.points.
    # matched_cell_points) against the reference: measured 1.08e-4 (13 N of 124 kN), closer than
    # the default online search itself (2.1e-4: its ridges are parabolas through the coarse walk)
    np.testing.assert_allclose(f[("table", "multi")], f["fine"], rtol=1.5e-4)
    np.testing.assert_allclose(f[("online", "multi")], f["fine"], rtol=3e-4)
    # both points carry load around the swap: the largest force 1.37 times the single point's
    # (measured 194.2 against 141.8 kN)
    assert np.max(f[("table", "multi")]) > 1.3 * np.max(f[("table", "single")])
    # a step per um of shift at most twice the steepest measured (1.78 kN; the lost point gave
    # 196 kN at the lower height above)
    assert np.max(np.abs(np.diff(f[("table", "multi")]))) < 3.6e3
    fine = np.arange(0.82e-3, 0.84e-3, 1e-7)
    f_fine = np.array([_vertical_force(cms[("table", "multi")], y, z) for y in fine])
    assert np.max(np.abs(np.diff(f_fine))) < 0.36e3  # ten times smaller: continuous
    assert np.max(np.abs(np.diff(f[("table", "single")]))) > 40e3  # the single point's jump


def _rigid_run(points):
    """350 km/h on rigid track over 200 m of one TB/T 3352 sample (all four components)."""
    from vtsafety import dynamics
    from vtsafety.samples import create_sample_set
    from vtsafety.study import build_model, irregularity_grid

    sc = scenario_from_text(f"""
track: {{model: rigid}}
contact: {{points: {points}}}
sampling: {{points: 2, seed: 20190101}}
solver: {{lead_in: 50 m, evaluation_length: 200 m, output_spacing: 0.25}}
""")
    samples = create_sample_set(sc)
    model = build_model(sc)
    x = irregularity_grid(sc)
    res = dynamics.run_sample(model, x=x, rail_irregularity=samples.rail_irregularity(0, x), speed=350 / 3.6)
    assert res.reason == "ok"
    wheels = [i for i, c in enumerate(model.channels) if c.startswith("P_w")]
    return res.extreme_min[wheels], res.extreme_max[wheels], sc.static_axle_load() / 2.0


def test_the_default_pair_runs_without_wheel_load_chatter():
    """With every point carrying load each wheel's load at the step rate stays within 0.25-1.75
    times the static load (measured 0.33-1.58 on this sample, the leading wheelset; the rigid
    track passes the change of contact stiffness through the swap on undamped; on the slab
    track 0.56-1.41; the former one-valley pair at 1353 mm gives 0.73-1.24 here).  With one point
    per wheel the jump at the swap makes the wheels bounce off the rail (measured 0.00-2.70)."""
    low, high, p0 = _rigid_run("multi")
    assert np.min(low) > 0.25 * p0 and np.max(high) < 1.75 * p0
    low1, high1, _ = _rigid_run("single")
    assert np.min(low1) < 0.1 * p0 and np.max(high1) > 2.0 * p0


def test_table_cells_with_different_valleys_at_their_nodes_are_read_from_the_table():
    """Cells whose nodes hold different valleys (one forms or vanishes inside the cell, or the
    deepest point moves to the other one) are read by matching the nodes' valleys by wheel
    abscissa (matched_cell_points), not by an online search; the wheelset's vertical force
    agrees with the online search.  Random loaded poses of the default pair, 0.02-0.09 mm below
    the rigid contact height (290 of these 1500 fall in such cells, carrying 23-250 kN):
    largest difference measured 26 N (38 N over 552 such poses of 3000; 14 N in the cells whose
    slots agree), so 100 N leaves room for round-off between builds while a lost or doubled
    point (tens of kN) fails."""
    from vtsafety.contact.points import matched_cell_points, uniform_cell

    cms = _models()
    table, online = cms[("table", "multi")], cms[("online", "multi")]
    rng = np.random.default_rng(7)
    rail, pos = np.zeros((2, 6)), np.zeros(2)
    out_ws, out_rail, diag = np.zeros(6), np.zeros((2, 4)), np.zeros((2, N_DIAG))
    diffs, matched, cells = [], 0, 0
    for _ in range(1500):
        y = rng.uniform(-4e-3, 4e-3)
        rigid_contact_position(online, y, rail, pos)
        ws = np.zeros(9)
        ws[0], ws[1], ws[2], ws[3], ws[4] = (y, pos[0] - rng.uniform(2e-5, 9e-5), pos[1] + rng.uniform(-5e-5, 5e-5),
                                             rng.uniform(-2e-3, 2e-3), 0.01)
        sides = [s for s in (1, -1) if not uniform_cell(table, s, y, ws[1], ws[2], 0.0, 0.0, 0.0)]
        if not sides:
            continue
        cells += len(sides)
        matched += sum(bool(matched_cell_points(table, s, y, ws[1], ws[2], ws[3], 0.0, 0.0, 0.0)[0]) for s in sides)
        wheelset_contact(table, ws, rail, 97.0, out_ws, out_rail, diag)
        fz_table = out_ws[2]
        wheelset_contact(online, ws, rail, 97.0, out_ws, out_rail, diag)
        diffs.append(abs(fz_table - out_ws[2]))
    assert len(diffs) > 100  # the poses do reach such cells (measured 290)
    assert matched == cells  # none fell back to the online search
    assert max(diffs) < 100.0, max(diffs)
