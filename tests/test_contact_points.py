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


@pytest.fixture(scope="module")
def cm():
    # the default pair (S1002CN on CHN60 at 1:40, 1353 mm back-to-back)
    return study.contact_model(scenario_from_text("contact: {geometry: online}\n"))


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

    cm = study.contact_model(scenario_from_text(f"contact: {{points: {points}}}\n"))
    ok, p_left, h = [], [], []
    for y in shifts:
        _, _, d, converged, _ = _loaded(cm, float(y), 140e3)
        ok.append(converged)
        p_left.append(d[0, K.DIAG_P])
        h.append(d[0, K.DIAG_Q] + d[1, K.DIAG_Q])
    return np.array(ok), np.array(p_left), np.array(h)


def test_the_loaded_balance_converges_through_flange_contact_and_the_forces_stay_continuous():
    """A wheelset carrying 140 kN at rest, shifted 0 to 9.9 mm in 0.01 mm steps (default pair,
    table path): with every separate point carrying load the vertical and roll balance is met at
    every shift, and up to 9.5 mm the left wheel load changes by less than 1.5 % of the static
    wheel load per step and the lateral force by less than 3 % (measured: 0.70 kN and 1.6 kN,
    where the deepest point moves from the tread to the flange root at 4.3 mm).  With the deepest
    point only the balance has no solution at that jump (4.27 and 4.28 mm)."""
    shifts = np.arange(0.0, 9.9001e-3, 0.01e-3)
    ok, p_left, h = _loaded_sweep("multi", shifts)
    assert ok.all(), f"unconverged at {np.round(shifts[~ok] * 1e3, 2)} mm"
    step = 0.015 * 70e3
    # beyond 9.5 mm the flange angle steepens (28 to 40 degrees by 9.9 mm) and the load rises
    # by up to 1.6 kN and H by 5.4 kN per step, with or without the multi-point model
    upto = shifts[:-1] < 9.5e-3
    assert np.max(np.abs(np.diff(p_left))[upto]) < step
    assert np.max(np.abs(np.diff(h))[upto]) < 2 * step
    ok1, _, _ = _loaded_sweep("single", shifts[(shifts > 4.0e-3) & (shifts < 4.6e-3)])
    assert not ok1.all()


def test_the_wheelset_force_is_the_sum_over_every_point():
    from vtsafety.contact.characterise import _loaded

    cm = study.contact_model(scenario_from_text("contact: {points: multi}\n"))
    _, phi, d, ok, fz = _loaded(cm, 9.0e-3, 140e3)  # on the flange, two points on the left wheel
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

    shifts = np.array([0.0, 9.0e-3])
    names = None
    res = {}
    for points in ("multi", "single"):
        cm = study.contact_model(scenario_from_text(f"contact: {{points: {points}}}\n"))
        c = characterise(cm, shifts)
        names = [col[0] for col in c.columns]
        res[points] = c.rows
    multi, single = res["multi"], res["single"]
    k = names.index
    assert multi[0, k("points_left")] == 1 and multi[1, k("points_left")] == 2
    assert multi[1, k("N2_left")] > 1.0 and multi[1, k("yw2_left")] < -10.0  # on the flange [kN, mm]
    assert np.all(single[:, k("points_left")] == 1) and np.all(single[:, k("N2_left")] == 0.0)
    # at 9 mm the second point (flange root, -17.5 mm on the profile) carries 42.9 kN normal force:
    # H -16.0 kN against -26.1 kN with one point
    assert abs(multi[1, k("H")]) < abs(single[1, k("H")]) - 5.0
