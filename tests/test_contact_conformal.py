"""The conformal flank patch (vtsafety.contact.conformal).

* Closed form: a cone penetrating a circular rail head.  Along the cone's line the normal
  interpenetration is exactly h(t) = R - sqrt((R - delta)^2 + t^2) around the foot of the
  perpendicular from the circle's centre, so the patch's approach, centroid and equivalent
  curvature are known without the profiles, the search or the kernel.
* The tread keeps its Hertz point bit for bit (the patch enters from 10 degrees of contact angle).
* Where the default pair's flank lies nearly conformal against the gauge corner (6.4-7 mm of
  shift), the loaded balance is met at every 0.01 mm from 0 to 10 mm, and its forces are
  continuous: halving the shift step halves the largest step of H and of the wheel's normal
  force (a jump would not shrink); with one Hertz ellipse at the deepest point instead, the
  balance has no solution there.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from test_contact_points import R_HEAD, TAPER_INNER, TAPER_TREAD, _two_cone_model, _two_cone_reference
from vtsafety import study
from vtsafety.config import scenario_from_text
from vtsafety.contact import kernel as K
from vtsafety.contact.characterise import characterise
from vtsafety.contact.conformal import ANGLE_FULL, ANGLE_START, EPSILON, conformal_share, flank_patch


def test_the_share_rises_smoothly_from_the_tread_to_the_flank():
    assert conformal_share(0.0) == 0.0 and conformal_share(ANGLE_START) == 0.0
    assert conformal_share(ANGLE_FULL) == 1.0 and conformal_share(math.radians(70.0)) == 1.0
    assert conformal_share(0.5 * (ANGLE_START + ANGLE_FULL)) == pytest.approx(0.5, abs=1e-15)
    a = np.linspace(ANGLE_START - 0.01, ANGLE_FULL + 0.01, 2001)
    s = np.array([conformal_share(x) for x in a])
    assert np.all(np.diff(s) >= 0.0)
    # a smoothstep: no step anywhere, and its slope 1.5 / (ANGLE_FULL - ANGLE_START) at most
    assert np.max(np.abs(np.diff(s))) <= 1.5 * (a[1] - a[0]) / (ANGLE_FULL - ANGLE_START) * (1 + 1e-9)


def _exact_patch(approach):
    """(centroid offset along the line from the foot, B_eq) of h(t) = R - sqrt((R - d)^2 + t^2)."""
    r, d = R_HEAD, approach
    level = (1.0 - EPSILON) * d
    half = math.sqrt((r - level) ** 2 - (r - d) ** 2)  # h(half) = level
    integral = quad(lambda t: r - math.sqrt((r - d) ** 2 + t * t) - level, -half, half, epsabs=0, epsrel=1e-13)[0]
    q = 4.0 * EPSILON * d / (3.0 * integral)
    return EPSILON * d * q * q


@pytest.mark.parametrize("y, z", [(0.0, -0.05e-3), (0.2e-3, -0.08e-3), (0.6e-3, -0.10e-3), (0.6e-3, -0.3e-3),
                                  (0.6e-3, -0.6e-3)])
def test_the_patch_of_a_cone_on_a_circular_head_is_its_exact_interpenetration(y, z):
    """Each cone of the two-cone wheel (1:40 tread, 0.2 inner cone, 11.3 degrees) on the circle of
    R = 0.1 m: the patch's approach is the normal approach of the closed form, its centroid the
    foot of the perpendicular from the circle's centre, which lies m delta / sqrt(1 + m^2) from
    the point of equal slopes (the vertical gap's vertex) along the wheel, and its equivalent
    curvature the one of the exact h(t), 1 / (2 (R - delta)) to leading order (not the rail's
    1 / (2 R): the normal interpenetration of a line in a circle is that of a circle of radius
    R - delta)."""
    cm = _two_cone_model("online", conformal=True)
    for (u, approach, _, _), m in zip(_two_cone_reference(cm, y, z), (TAPER_TREAD, TAPER_INNER)):
        delta, u_c, b_eq, ok = flank_patch(cm, 1, y, z, 0.0, 0.0, 0.0, 0.0, 0.0, u, *(math.nan, 1.0, math.nan) * 2)
        assert ok
        # the interpenetration is the vertical gap times the cosine of the rail's slope under the
        # wheel point: the distance to the rail's tangent there, short of the distance to the
        # circle by (1/2) g^2 sin^2(gamma) / R, 1.2e-4 of the approach at the largest one here
        # (measured 1.4e-4 with the vertex fit)
        assert delta == pytest.approx(approach, rel=3e-4)
        # the centroid: measured within 0.5 um of the foot (W linear between nodes 0.1 mm apart)
        assert u_c == pytest.approx(u + m * approach / math.hypot(1.0, m), abs=2e-6)
        # the curvature: the trapezoid's error over nodes du = 0.1 mm apart, (du / half-width)^2
        # / 4 of the integral, twice that in B_eq, is at most 1.2e-3 for these 2-8 mm
        # half-widths (measured 1.1e-3 at the smallest)
        assert b_eq == pytest.approx(_exact_patch(delta), rel=2e-3)
        # and the exact value is the circle of radius R - delta's to leading order (measured
        # within 1.1e-3: the quartic term of the circle over the half-width)
        assert _exact_patch(delta) == pytest.approx(0.5 / (R_HEAD - delta), rel=2e-3)


def _tread_poses():
    rng = np.random.default_rng(7)
    n = 300
    return np.column_stack([rng.uniform(-4e-3, 4e-3, n), rng.uniform(-0.1e-3, 0.0, n), rng.uniform(-1e-3, 1e-3, n),
                            rng.uniform(-3e-3, 3e-3, n)])


@pytest.mark.parametrize("geometry", ["table", "online"])
def test_the_tread_keeps_its_hertz_contact_bit_for_bit(geometry):
    """Random poses of the default pair within 4 mm of shift, 1 mrad of roll and 3 mrad of yaw
    (every point on the tread, below 10 degrees): the model with the patch and the one without give identical forces and
    diagnostics, bit for bit, and the patch's share is 0 throughout."""
    models = [study.contact_model(scenario_from_text(f"contact: {{geometry: {geometry}, flank: {f}}}\n"))
              for f in ("conformal", "hertz")]
    assert (models[0].conformal, models[1].conformal) == (1, 0)
    ws = np.zeros(9)
    rail = np.zeros((2, 6))
    largest = 0.0
    for y, z, phi, psi in _tread_poses():
        ws[:4] = y, z, phi, psi
        ws[4:] = 0.01, -0.02, 0.001, 0.002, 0.3
        outs = []
        for cm in models:
            out_ws, out_rail, d = np.zeros(6), np.zeros((2, 4)), np.zeros((2, K.N_DIAG))
            st = K.wheelset_contact(cm, ws, rail, 97.2, out_ws, out_rail, d)
            outs.append((st, out_ws, out_rail, d))
        (s0, w0, r0, d0), (s1, w1, r1, d1) = outs
        assert s0 == s1
        np.testing.assert_array_equal(w0, w1)
        np.testing.assert_array_equal(r0, r1)
        np.testing.assert_array_equal(d0, d1)
        touching = d0[:, K.DIAG_N] > 0
        largest = max(largest, float(np.max(np.abs(d0[touching, K.DIAG_DELTA]), initial=0.0)))
    assert largest < ANGLE_START  # the poses stay on the tread: the comparison means something


def _sweep(flank, step):
    cm = study.contact_model(scenario_from_text(f"contact: {{flank: {flank}}}\n"))
    shifts = np.arange(0.0, 10.0e-3 + 0.5 * step, step)
    c = characterise(cm, shifts)
    k = [col[0] for col in c.columns].index
    return shifts, c, lambda name: c.rows[:, k(name)]


def test_the_default_pair_balances_through_the_conformal_flank_with_continuous_forces():
    """140 kN on the default pair (table path), 0-10 mm: met at every 0.01 mm.  Through the
    flank (5.8-7.2 mm) the largest step of H and of the left wheel's normal force halves when
    the step does (measured 11.4 -> 5.7 kN, both at the flank's steepest, 6.6 mm, where the far
    wheel unloads): no jump.  From 6.64 mm the far wheel is lifted and the wheelset rests on the
    flank with its resultant through the centre (58.3 degrees, tan = b / r): the balance of a
    roll-free wheelset held at that shift, flagged with the lift status."""
    shifts, c, col = _sweep("conformal", 0.01e-3)
    assert c.converged.all(), f"unconverged at {np.round(shifts[~c.converged] * 1e3, 2)} mm"
    np.testing.assert_allclose(col("Fz_sum"), 140.0, rtol=1e-6)
    fine, cf, colf = _sweep("conformal", 0.005e-3)
    assert cf.converged.all()
    for name in ("H", "N_left"):
        coarse = np.max(np.abs(np.diff(col(name)[(shifts >= 5.8e-3) & (shifts <= 7.2e-3)])))
        half = np.max(np.abs(np.diff(colf(name)[(fine >= 5.8e-3) & (fine <= 7.2e-3)])))
        # continuous: 0.5 up to the curvature of the force over the step; a jump J keeps >= J
        assert half < 0.6 * coarse, (name, coarse, half)
    # the tread keeps its Hertz point up to the flange root (5.47 mm); the flank is the patch
    assert np.all(col("patch_left")[shifts < 5.4e-3] == 0.0) and np.all(col("patch_right") == 0.0)
    assert np.all(col("patch_left")[shifts > 5.9e-3] == 1.0)
    lifted = shifts >= 6.64e-3
    assert np.all(col("N_right")[lifted] == 0.0) and np.all(c.status[lifted] == K.CONTACT_LIFT)
    # the resultant through the centre: tan(delta - roll) = (b + u_w) / r with the point's
    # distances from the centre along and across the axle
    arm = study.contact_model(scenario_from_text("")).b + col("yw_left")[lifted] * 1e-3
    through = np.degrees(np.arctan(arm / (col("r_left")[lifted] * 1e-3)) + col("roll")[lifted] * 1e-3)
    np.testing.assert_allclose(col("angle_left")[lifted], through, atol=1e-6)  # measured 1.2e-9 degrees
    # with one Hertz ellipse at the deepest point the flank has no balance (the contact angle
    # jumps from 34 to 70 degrees within 0.05 mrad of roll)
    shifts_h, ch, _ = _sweep("hertz", 0.05e-3)
    assert not ch.converged[(shifts_h > 6.5e-3) & (shifts_h < 7.5e-3)].any()
