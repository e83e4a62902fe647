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
from vtsafety.contact.points import MAX_POINTS, MIN_SEPARATION, POINT_COLUMNS, PROMINENCE, search_points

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
    out = np.empty((MAX_POINTS, POINT_COLUMNS))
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
