"""The Optimise panel in-process: a run in its thread with progress and live cost, Apply
hands the design over, Cancel stops a paced run while the main thread stays free,
Discard, and bad inputs shown at once."""

import dataclasses
import threading

import numpy as np
import pytest

import dws_nb
from dws_nb.corner.optimize import optimize
from dws_nb.ui.optimise_panel import OptimisePanel

FS = dws_nb.load_preset("fs_front")
WAIT_S = 60


@pytest.fixture
def app():
    applied = []
    panel = OptimisePanel(lambda: FS, applied.append)
    return panel, applied


def test_a_run_kills_bump_steer_and_apply_hands_over_the_design(app):
    panel, applied = app
    row = panel.rows[0]
    assert row.output.value == "bump_steer_deg_per_mm" and row.travel.value == "-30:30:5"
    panel.set_free({"tie_inner": "yz"})
    panel.bounds.value = 40.0
    panel.run_button.click()
    assert panel.wait(WAIT_S)
    r = panel.result
    ref = optimize(FS, [{"output": "bump_steer_deg_per_mm", "travel_mm": list(np.arange(-30.0, 31.0, 5.0)),
                         "value": 0.0}], {"tie_inner": "yz"}, 40.0)
    assert r.status == ref.status and np.allclose(r.design.tie_inner, ref.design.tie_inner, atol=1e-9)
    assert r.status in panel.status.value and "moved tie_inner:y" in panel.summary.value
    assert len(panel.cost_line.y) == len(r.history) and panel.progress.value == len(r.history) - 1
    assert not panel.apply_button.disabled and panel.cancel_button.disabled and not panel.run_button.disabled
    panel.apply_button.click()
    assert applied == [r.design] and panel.apply_button.disabled and "applied" in panel.status.value


def test_cancel_stops_a_run_while_the_main_thread_answers(app):
    panel, applied = app
    gate, at_two = threading.Event(), threading.Event()

    def paced(design, targets, free, bounds, progress, cancel):
        def hook(k, cost):
            progress(k, cost)
            if k == 2:
                at_two.set()
                gate.wait(WAIT_S)  # hold the run here until the test has pressed Cancel
        return optimize(design, targets, free, bounds, progress=hook, cancel=cancel)

    panel._run = paced
    moved = dataclasses.replace(FS, tie_inner=FS.tie_inner + [0.0, 0.0, 8.0])
    panel._get_design = lambda: moved
    panel.set_free({"tie_inner": "xyz"})
    panel.run_button.click()
    assert at_two.wait(WAIT_S) and panel.running
    # the main thread is free during the run: widgets answer
    panel.bounds.value = 10.0
    panel.add_target("toe_deg")
    assert len(panel.rows) == 2 and panel.run_button.disabled and not panel.cancel_button.disabled
    panel.cancel_button.click()
    gate.set()
    assert panel.wait(WAIT_S)
    r = panel.result
    assert r.status == "cancelled" and "cancelled" in panel.status.value and len(r.history) == 3
    assert not panel.apply_button.disabled
    panel.discard_button.click()
    assert panel.result is None and applied == [] and "unchanged" in panel.status.value


def test_bad_inputs_are_shown_at_once_without_a_run(app):
    panel, _ = app
    panel.run_button.click()
    assert not panel.running and "no coordinate is free" in panel.status.value
    panel.set_free({"tie_inner": "z"})
    panel.rows[0].travel.value = "-30:abc"
    panel.run_button.click()
    assert not panel.running and "target 0 travel" in panel.status.value
    panel.rows[0].travel.value = "-10, 0, 10"
    panel.rows[0].weight.value = -1.0
    panel.run_button.click()
    assert not panel.running and "weight: must be one positive number" in panel.status.value
    panel.rows[0].remove.click()
    assert panel.rows == []
    panel.run_button.click()
    assert "the list is empty" in panel.status.value
