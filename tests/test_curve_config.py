"""The scenario's ``line`` section: forms, validation, warnings, and what it switches on."""

from __future__ import annotations

import pytest

from vtsafety.config.loader import scenario_from_text
from vtsafety.errors import ConfigError


@pytest.mark.parametrize("text, message", [
    ("line: {segments: [{type: curve, length: 100 m}]}", "[line -> segments -> 0] a curve needs a radius"),
    ("line: {curve: {radius: 700 m, cant: 250 mm, length: 10 m}}", "[line -> curve -> cant]"),
    ("line: {curve: {radius: 700 m, length: 10 m}, segments: [{type: tangent, length: 5 m}]}",
     "give either segments or the curve shorthand"),
    ("line: {segments: [{type: tangent, length: 5 m, radius: 300 m}]}", "a tangent takes no radius"),
    ("line: {segments: [{type: transition, length: -5 m}]}", "[line -> segments -> 0 -> length]"),
    ("line: {start: 10 m, segments: [{type: curve, length: 100 m, radius: 500 m, cant: 50 mm}]}",
     "the cant changes without a transition at segment 1"),
    ("line: {curve: {radius: 700 m, cant: 120 mm, length: 10 m, start: 5 m}}", "the cant changes without a transition"),
    ("line: {segments: [{type: spiral, length: 5 m}]}", "[line -> segments -> 0 -> type]"),
    ("line: {segments: [{type: curve, length: 100 m, radius: 3000 m}]}", "the run starts at 0 m on tangent track"),
])
def test_bad_lines_are_refused_with_their_place(text, message):
    with pytest.raises(ConfigError) as exc:
        scenario_from_text(text)
    assert message in str(exc.value)
    assert str(exc.value).startswith("<string>:1:")  # located in the text


def test_shorthand_equals_its_segments():
    short = scenario_from_text("line: {curve: {radius: 7000 m, cant: 175 mm, transition: 600 m, length: 1100 m, "
                               "start: 50 m, direction: right}}")
    long = scenario_from_text("""
line:
  start: 50 m
  segments:
    - {type: transition, length: 600 m}
    - {type: curve, length: 1100 m, radius: 7000 m, cant: 175 mm, direction: right}
    - {type: transition, length: 600 m}
""")
    assert short.line_knots() == long.line_knots()
    knots = short.line_knots()
    assert [k[0] for k in knots] == [50.0, 650.0, 1750.0, 2350.0]
    assert knots[1][1] == pytest.approx(-1 / 7000.0)  # right-hand: negative curvature
    assert knots[1][2] > 0  # ... and the left rail (outer) up
    assert short.warnings() == long.warnings()
    assert not any(w.startswith("[line") for w in short.warnings())


def test_warnings_for_curvature_steps_high_cant_and_small_radius():
    s = scenario_from_text("line: {segments: [{type: transition, length: 30 m}, "
                           "{type: curve, length: 100 m, radius: 200 m, cant: 190 mm}, {type: transition, length: 30 m}, "
                           "{type: curve, length: 50 m, radius: 1000 m}]}")
    w = [x for x in s.warnings() if x.startswith("[line")]
    assert any("cant 190 mm is above 180 mm" in x for x in w)
    assert any("radius 200 m" in x for x in w)
    # the transitions ramp between their neighbours; only the last curve ends in a step
    steps = [x for x in w if "curvature step" in x]
    assert len(steps) == 1 and "at the end of segment 4" in steps[0]


def test_a_curved_line_adds_the_track_shift_force_index():
    tangent = scenario_from_text("name: t")
    curved = scenario_from_text("line: {curve: {radius: 3000 m, cant: 100 mm, transition: 100 m, length: 200 m}}")
    assert not tangent.is_curved() and curved.is_curved()
    assert "track_shift_force" not in tangent.limits()
    # EN 14363: (SY_2m)lim = 10 kN + P0/3 with the static axle load P0
    assert curved.limits()["track_shift_force"] == pytest.approx(10e3 + curved.static_axle_load() / 3)
    over = scenario_from_text("line: {curve: {radius: 3000 m, cant: 100 mm, transition: 100 m, length: 200 m}}\n"
                              "evaluation: {limits: {track_shift_force: 40 kN}}")
    assert over.limits()["track_shift_force"] == 40e3
    from vtsafety.simulate import VehicleTrackRunner

    names = VehicleTrackRunner().channels(curved).names
    assert "track_shift_force" in names and "unbalanced_acceleration" in names
    assert "track_shift_force" not in VehicleTrackRunner().channels(tangent).names
