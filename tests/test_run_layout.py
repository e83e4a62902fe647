"""The run layout has one source: the scenario's planned grid and output positions, and the layout
the coupled model reads from the grid it is given, agree."""

from __future__ import annotations

import numpy as np
import pytest

from vtsafety import dynamics, study
from vtsafety.config import scenario_from_text
from vtsafety.dynamics.layout import END_MARGIN, grid_layout, planned_grid, planned_layout
from vtsafety.dynamics.model import run_layout


@pytest.mark.parametrize("spacing, lead_in, length, out", [
    (0.25, 100.0, 400.0, 0.25), (0.1, 37.3, 123.4, 0.15), (0.5, 60.0, 1000.0, 0.2), (0.3, 10.0, 2.0, 0.07)])
def test_the_model_reads_the_planned_layout_from_the_planned_grid(spacing, lead_in, length, out):
    veh = 17.5 + 2.5 * 2
    plan = planned_layout(veh, spacing, lead_in, length, out)
    x = planned_grid(plan)
    got = grid_layout(veh, float(x[0]), float(x[1] - x[0]), lead_in, length, out)
    # the model's start lies at 0 to the round-off of the grid's first node (a few ulp of 25 m)
    assert abs(got.s_start) < 1e-12
    assert got.n_out == plan.n_out
    assert np.allclose(got.positions(), plan.positions(), rtol=0, atol=1e-12)
    # planned outputs fall exactly on lead_in + k * spacing (selectable by equality)
    assert plan.positions()[0] == lead_in
    assert np.array_equal(plan.positions(), lead_in + out * np.arange(plan.n_out))
    # the grid holds the whole vehicle at the start and the interpolation beyond the last output
    assert x[0] <= -veh - 2 * spacing + 1e-12
    assert x[-1] >= got.grid_needed_to
    assert x[-1] >= lead_in + length + END_MARGIN - 1e-9


def test_an_evaluation_window_of_no_whole_number_of_spacings_ends_at_the_last_whole_one():
    lay = planned_layout(20.0, 0.25, 10.0, 1.0, 0.3)
    assert lay.n_out == 4
    assert lay.positions()[-1] == pytest.approx(10.9)


def test_scenario_grid_outputs_and_model_run_agree():
    scenario = scenario_from_text("solver: {lead_in: 5, evaluation_length: 3, output_spacing: 0.5}\n"
                                  "track: {model: rigid}\n")
    model = study.build_model(scenario)
    x = study.irregularity_grid(scenario)
    res = dynamics.run_sample(model, x=x, rail_irregularity=np.zeros((4, x.size)), speed=50.0)
    assert res.status == dynamics.RUN_OK
    assert np.allclose(res.position, study.output_positions(scenario), rtol=0, atol=1e-12)
    assert np.allclose(run_layout(model, x).positions(), res.position, rtol=0, atol=0)
    assert res.histories.shape[1] == study.output_positions(scenario).size == 7


def test_a_grid_too_short_for_the_run_is_an_input_failure():
    scenario = scenario_from_text("solver: {lead_in: 5, evaluation_length: 3}\ntrack: {model: rigid}\n")
    model = study.build_model(scenario)
    x = study.irregularity_grid(scenario)[:-30]
    res = dynamics.run_sample(model, x=x, rail_irregularity=np.zeros((4, x.size)), speed=50.0)
    assert res.status == dynamics.RUN_INPUT
    assert "covers up to" in res.reason
