"""The tornado panels in-process: the bars are the ranked exact sensitivities, a click (the
front end's element_click message) picks the coordinate or parameter, bad poses are told."""

import numpy as np
import pytest

import dws_nb
from dws_nb.ui.tornado import BARS, PaperTornadoPanel, TornadoPanel


def _click(chart, i):
    """What bqplot's front end sends when bar ``i`` is clicked."""
    chart.bars._handle_custom_msgs(chart.bars, {"event": "element_click", "data": {"index": i, "x": "", "y": 0.0}})


@pytest.fixture
def corner():
    state = {"design": dws_nb.load_preset("fs_front"), "pose": (20.0, 0.0), "picked": []}
    panel = TornadoPanel(lambda: state["design"], lambda: state["pose"], lambda p, a: state["picked"].append((p, a)))
    return panel, state


def test_bars_are_the_ten_largest_signed_effects_at_the_pose(corner):
    panel, state = corner
    assert panel.output.value == "bump_steer_deg_per_mm"
    S = dws_nb.sensitivity(state["design"], 20.0, 0.0)
    want = S.ranked("bump_steer_deg_per_mm", (), BARS)
    assert len(panel.chart.bars.x) == BARS and list(panel.chart.bars.x) == [f"{p} {a}" for p, a, _ in want]
    np.testing.assert_array_equal(panel.chart.bars.y, [v for _, _, v in want])
    assert set(np.sign(panel.chart.bars.y)) == set(panel.chart.bars.color) and {-1.0, 1.0} <= set(panel.chart.bars.color)
    assert "deg/mm per mm" in panel.chart.value_axis.label and "travel 20 mm" in panel.note.value


def test_clicking_a_bar_picks_that_point_and_axis(corner):
    panel, state = corner
    _click(panel.chart, 3)
    p, a, _ = panel.rows[3]
    assert state["picked"] == [(p, a)]
    _click(panel.chart, 99)  # outside the bars: ignored
    assert len(state["picked"]) == 1


def test_output_pose_and_design_changes_redraw(corner):
    panel, state = corner
    panel.output.value = "camber_deg"
    S = dws_nb.sensitivity(state["design"], 20.0, 0.0)
    assert panel.chart.bars.y[0] == S.ranked("camber_deg", (), 1)[0][2]
    state["pose"] = (400.0, 0.0)
    panel.refresh()
    assert len(panel.chart.bars.x) == 0 and "Infeasible at travel 400 mm" in panel.note.value
    state["design"], state["pose"] = dws_nb.load_preset("paper_baseline"), (0.0, 0.0)
    panel.refresh()
    assert "motion_ratio" not in panel.output.options and panel.output.value == "camber_deg"
    state["pose"] = (-30.0, 0.0)
    panel.output.value = "svic_x_mm"
    assert "undefined here" in panel.note.value and "side-view" in panel.note.value


def test_paper_tornado_ranks_table2_parameters_and_picks_one():
    picked = []
    params = {"beta": -0.4}
    panel = PaperTornadoPanel(lambda: params, picked.append)
    S = dws_nb.paper_sensitivity(params)
    assert list(panel.chart.bars.y) == [v for _, v in S.ranked("camber", BARS)]
    assert panel.chart.bars.x[0].startswith(S.ranked("camber", 1)[0][0] + " (")
    panel.quantity.value = "beta_cr"
    assert panel.rows == S.ranked("beta_cr", BARS)
    _click(panel.chart, 0)
    assert picked == [panel.rows[0][0]]
    params["xRodout"] = 0.2
    panel.refresh()
    assert len(panel.chart.bars.x) == 0 and "tie-rod loop" in panel.note.value
