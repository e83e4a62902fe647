"""The safety indices are one table (vtsafety.indices): the simulator's channels, the kernel's
offsets, the scenario's limits and limit kinds and the report's labels all follow from it."""

from __future__ import annotations

import numpy as np
import pytest

from vtsafety import dynamics, study
from vtsafety.config import scenario_from_text
from vtsafety.dynamics import indices as DI
from vtsafety.indices import BY_NAME, CURVE_INDICES, INDICES, LIMIT_KINDS, PAPER_INDICES, line_indices
from vtsafety.report.plots import quantity
from vtsafety.samples import create_deterministic_set

CURVE = "line: {curve: {radius: 3000, cant: 100mm, transition: 100, length: 300, start: 50}}\n"


@pytest.mark.parametrize("curved", [False, True])
def test_channel_table_carries_every_index_of_the_line_with_its_units_and_description(curved):
    names, units, desc = DI.channel_table(3, curved=curved)
    for ix in line_indices(curved):
        k = names.index(ix.name)
        assert (units[k], desc[k]) == (ix.units, ix.description)
    assert ("track_shift_force" in names) == curved
    # the aggregates follow the floor channels in table order
    first = names.index(PAPER_INDICES[0])
    assert names[first:first + DI.N_AGG] == PAPER_INDICES
    assert first == DI.CH_ACC + 2 * 3


def test_the_kernel_offsets_point_at_the_named_channels():
    names, _, _ = DI.channel_table(2, curved=True)
    assert names[DI.CH_P] == "P_w1L" and names[DI.CH_Q] == "Q_w1L" and names[DI.CH_DPP] == "dPP_w1L"
    assert names[DI.CH_QP] == "QP_w1L" and names[DI.CH_H] == "H_ws1" and names[DI.CH_YW] == "y_ws1"
    assert names[DI.CH_ACC] == "acc_z_fp0" and names[DI.CH_ACC + 3] == "acc_y_fp1"
    g = DI.CH_ACC + 4
    for off, name in ((DI.AGG_LRL, "load_reduction_left"), (DI.AGG_DR, "derailment_right"),
                      (DI.AGG_H, "wheelset_lateral_force"), (DI.AGG_AY, "carbody_acc_lateral")):
        assert names[g + off] == name
    c = g + DI.N_AGG
    assert names[c + DI.CC_KAPPA] == "curvature" and names[c + DI.CC_AQ] == "unbalanced_acceleration"
    assert names[c + DI.CC_SY + 3] == "SY_ws4" and names[c + DI.CC_SYMAX] == "track_shift_force"
    assert len(names) == c + DI.N_CURVE_CH


@pytest.mark.parametrize("text, curved", [("", False), (CURVE, True)])
def test_scenario_limits_and_kinds_follow_the_table(text, curved):
    for limit_set in ("paper", "code"):
        sc = scenario_from_text(text + f"evaluation: {{limit_set: {limit_set}}}\n")
        limits = sc.limits()
        assert list(limits) == [ix.name for ix in line_indices(curved)]
        assert all(np.isfinite(v) and v > 0 for v in limits.values())
    assert set(LIMIT_KINDS) == {ix.name for ix in INDICES}
    assert LIMIT_KINDS["load_reduction_left"] == "upper" and LIMIT_KINDS["wheelset_lateral_force"] == "absolute"
    # left and right share the scenario's one entry
    sc = scenario_from_text(text + "evaluation: {limits: {derailment: 0.5}}\n")
    assert sc.limits()["derailment_left"] == sc.limits()["derailment_right"] == 0.5


def test_labels_come_from_the_table():
    assert quantity("derailment_left") == BY_NAME["derailment_left"].quantity + ", left"
    assert quantity("carbody_acc_lateral") == BY_NAME["carbody_acc_lateral"].quantity
    assert quantity("track_shift_force") == BY_NAME[CURVE_INDICES[0]].quantity
    assert quantity("some_other_channel") == "some other channel"


def test_the_kernel_writes_each_aggregate_from_its_own_channels():
    """Exact: an aggregate's extreme over the window is the extreme over its wheels' channels
    (the extremes are taken on the same step-rate samples)."""
    sc = scenario_from_text("solver: {lead_in: 20, evaluation_length: 30}\ntrack: {model: rigid}\n"
                            "irregularity: {scale: 3}\n")
    model = study.build_model(sc)
    x = study.irregularity_grid(sc)
    res = dynamics.run_sample(model, x=x, rail_irregularity=create_deterministic_set(sc).rail_irregularity(0, x),
                              speed=80.0)
    assert res.status == dynamics.RUN_OK
    ch = list(model.channels)

    def mx(name):
        return res.extreme_max[ch.index(name)]

    def absmax(name):
        return max(res.extreme_max[ch.index(name)], -res.extreme_min[ch.index(name)])

    for side, s in (("left", "L"), ("right", "R")):
        assert mx(f"load_reduction_{side}") == max(mx(f"dPP_w{j}{s}") for j in range(1, 5))
        assert mx(f"derailment_{side}") == max(absmax(f"QP_w{j}{s}") for j in range(1, 5))
    assert mx("wheelset_lateral_force") == max(absmax(f"H_ws{j}") for j in range(1, 5))
    assert mx("carbody_acc_vertical") == mx("acc_z_fp0")
    assert mx("carbody_acc_lateral") == mx("acc_y_fp0")
    assert mx("wheelset_lateral_force") > 100.0  # a run with forces to aggregate
