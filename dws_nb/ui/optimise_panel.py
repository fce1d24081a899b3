"""The "Optimise" panel: targets, free coordinates, bounds; run, watch, cancel, apply.

:class:`OptimisePanel` edits targets (one row each: output, travel, rack, value, weight),
picks free coordinates (a toggle per hardpoint axis) and the box half-width, and runs
:func:`dws_nb.optimize` in a background thread, so the page keeps answering (sliders,
the 3D view) during the run.  A progress bar and a live cost plot (log scale) follow the
iterations; Cancel stops the run with the best design so far; Apply hands the moved design
to ``on_apply(design)``, Discard drops it.

The panel takes what it needs as callables: ``get_design() -> Design`` (the start, read
when Run is pressed) and ``on_apply(design)``.  ``run`` (default :func:`dws_nb.optimize`)
may be replaced by a function of the same signature (tests pace it).
"""

from __future__ import annotations

import html
import threading
from typing import Callable

import bqplot as bq
import ipywidgets as w
import numpy as np

from ..cli import parse_range
from ..corner import metrics as M
from ..corner.design import Design
from ..corner.optimize import (DEFAULT_BOUND_MM, MAX_EVALUATIONS, OptimizeResult, optimize, parse_bounds,
                               parse_free, parse_targets)
from ..corner.sensitivity import AXES
from .controls import status_html

__all__ = ["OptimisePanel", "TargetRow"]

#: The travel of a new target row (mm, START:STOP:STEP).
DEFAULT_TRAVEL = "-30:30:5"
#: Status kind of each outcome, for the status line's colour.
_KIND = {"converged": "ok", "conflict": "singular", "bound": "singular", "max_evaluations": "singular",
         "cancelled": "singular", "infeasible": "infeasible"}


def _numbers(text: str, name: str):
    """A number, a comma list, or START:STOP:STEP (STOP included) -> a float or a list."""
    text = text.strip()
    if ":" in text:
        return parse_range(text, name).tolist()
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{name} must be a number, a comma list or START:STOP:STEP, got {text!r}") from None
    if not values:
        raise ValueError(f"{name} is empty")
    return values[0] if len(values) == 1 else values


class TargetRow:
    """One target's widgets; :meth:`target` reads them as a target object."""

    def __init__(self, outputs, on_remove: Callable[["TargetRow"], None], output: str | None = None,
                 travel: str = DEFAULT_TRAVEL, rack: str = "0", value: float = 0.0, weight: float = 1.0):
        self.output = w.Dropdown(options=outputs, value=output or outputs[0], layout=w.Layout(width="210px"))
        self.travel = w.Text(value=travel, placeholder="mm or a:b:step", layout=w.Layout(width="110px"))
        self.rack = w.Text(value=rack, layout=w.Layout(width="70px"))
        self.value = w.FloatText(value=value, layout=w.Layout(width="90px"))
        self.weight = w.FloatText(value=weight, layout=w.Layout(width="60px"))
        self.remove = w.Button(description="✕", tooltip="remove this target", layout=w.Layout(width="34px"))
        self.remove.on_click(lambda _: on_remove(self))
        self.widget = w.HBox([self.output, self.travel, self.rack, self.value, self.weight, self.remove])
        for name in ("output", "travel", "rack", "value", "weight"):
            getattr(self, name).add_class(f"dws-target-{name}")

    def target(self, k: int) -> dict:
        return {"output": self.output.value, "travel_mm": _numbers(self.travel.value, f"target {k} travel"),
                "rack_mm": _numbers(self.rack.value, f"target {k} rack"), "value": self.value.value,
                "weight": self.weight.value}


class OptimisePanel:
    """Targets editor, free coordinates, bounds, Run/Cancel with progress and cost, Apply/Discard.

    Parameters
    ----------
    get_design : callable returning the current :class:`Design` (the start of a run).
    on_apply : callable ``(design)``, called by Apply with the optimised design.
    run : the optimiser, :func:`dws_nb.optimize` by default.
    """

    def __init__(self, get_design: Callable[[], Design], on_apply: Callable[[Design], None],
                 run: Callable[..., OptimizeResult] = optimize):
        self._get_design, self._on_apply, self._run = get_design, on_apply, run
        self.result: OptimizeResult | None = None
        self._thread: threading.Thread | None = None
        self._cancel = threading.Event()
        d = get_design()
        self._outputs = M.output_keys(d)
        self.rows: list[TargetRow] = []
        self.rows_box = w.VBox()
        header = w.HTML("<small>output · travel (mm) · rack (mm) · value · weight</small>")
        self.add = w.Button(description="Add target", icon="plus")
        self.add.add_class("dws-optimise-add")
        self.add.on_click(lambda _: self.add_target())
        self.free: dict[tuple[str, str], w.ToggleButton] = {}
        self.free_box = w.VBox()
        self._free_rows(d)
        self.bounds = w.BoundedFloatText(value=DEFAULT_BOUND_MM, min=0.001, max=1e4, description="± mm",
                                         layout=w.Layout(width="150px"))
        self.run_button = w.Button(description="Run", button_style="primary", icon="play")
        self.cancel_button = w.Button(description="Cancel", icon="stop", disabled=True)
        self.apply_button = w.Button(description="Apply", button_style="success", disabled=True)
        self.discard_button = w.Button(description="Discard", disabled=True)
        self.run_button.on_click(lambda _: self.start())
        self.cancel_button.on_click(lambda _: self.cancel())
        self.apply_button.on_click(lambda _: self.apply())
        self.discard_button.on_click(lambda _: self.discard())
        self.progress = w.IntProgress(value=0, min=0, max=MAX_EVALUATIONS, description="iteration",
                                      layout=w.Layout(width="320px"))
        self.progress.add_class("dws-optimise-progress")
        xs, ys = bq.LinearScale(), bq.LogScale()
        self.cost_line = bq.Lines(x=[], y=[], scales={"x": xs, "y": ys}, marker="circle")
        self.cost_plot = bq.Figure(marks=[self.cost_line], axes=[bq.Axis(scale=xs, label="iteration"),
                                                                  bq.Axis(scale=ys, side="left", label="cost")],
                                   fig_margin={"top": 10, "bottom": 40, "left": 60, "right": 10},
                                   layout=w.Layout(width="360px", height="220px"))
        self.status = w.HTML()
        self.summary = w.HTML()
        for cls, wid in (("run", self.run_button), ("cancel", self.cancel_button), ("apply", self.apply_button),
                         ("discard", self.discard_button), ("status", self.status), ("cost", self.cost_plot)):
            wid.add_class(f"dws-optimise-{cls}")
        self.widget = w.VBox([
            w.HTML("<b>Targets</b>"), header, self.rows_box, self.add,
            w.HTML("<b>Free coordinates</b>"), self.free_box, self.bounds,
            w.HBox([self.run_button, self.cancel_button, self.progress]), self.cost_plot, self.status,
            self.summary, w.HBox([self.apply_button, self.discard_button]),
        ])
        default = "bump_steer_deg_per_mm" if "bump_steer_deg_per_mm" in self._outputs else self._outputs[0]
        self.add_target(default)

    # ---- editing ------------------------------------------------------------------

    def _free_rows(self, d: Design) -> None:
        """One row of x/y/z toggles (tagged ``dws-free-<point>-<axis>``) per hardpoint of ``d``."""
        for p in d.hardpoints:
            for a in AXES:
                if (p, a) not in self.free:
                    self.free[(p, a)] = w.ToggleButton(description=a, value=False, layout=w.Layout(width="36px"))
                    self.free[(p, a)].add_class(f"dws-free-{p}-{a}")
        self.free_box.children = [w.HBox([w.Label(p, layout=w.Layout(width="120px"))]
                                         + [self.free[(p, a)] for a in AXES]) for p in d.hardpoints]

    def follow(self, design: Design) -> None:
        """The app shows ``design`` now: offer its outputs and hardpoints (ticks and targets kept
        where they still apply)."""
        outputs = M.output_keys(design)
        if outputs != self._outputs:
            self._outputs = outputs
            for r in self.rows:
                keep = r.output.value if r.output.value in outputs else outputs[0]
                r.output.options = outputs
                r.output.value = keep
        for (p, _), b in self.free.items():
            if p not in design.hardpoints:
                b.value = False
        self._free_rows(design)

    def add_target(self, output: str | None = None, **fields) -> TargetRow:
        row = TargetRow(self._outputs, self._remove, output, **fields)
        self.rows.append(row)
        self.rows_box.children = [r.widget for r in self.rows]
        return row

    def _remove(self, row: TargetRow) -> None:
        self.rows.remove(row)
        self.rows_box.children = [r.widget for r in self.rows]

    def set_free(self, free: dict[str, str]) -> None:
        """Tick the free coordinates of ``{"tie_inner": "yz"}`` (the others off)."""
        for (p, a), b in self.free.items():
            b.value = a in free.get(p, "")

    def targets(self) -> list[dict]:
        return [r.target(k) for k, r in enumerate(self.rows)]

    def free_coordinates(self) -> dict[str, str]:
        out: dict[str, str] = {}
        for (p, a), b in self.free.items():
            if b.value:
                out[p] = out.get(p, "") + a
        return out

    # ---- running --------------------------------------------------------------------

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def start(self) -> None:
        """Read the inputs, then optimise in a background thread (errors shown at once)."""
        if self.running:
            return
        design = self._get_design()
        try:
            targets, free, bounds = self.targets(), self.free_coordinates(), float(self.bounds.value)
            parse_targets(targets, design)
            parse_bounds(bounds, parse_free(free, design))
        except ValueError as exc:
            self.status.value = status_html("error", str(exc))
            return
        self.result = None
        self._cancel = threading.Event()
        self._history: list[float] = []
        self.cost_line.x, self.cost_line.y = [], []
        self.progress.value = 0
        self._buttons(running=True)
        self.status.value = status_html("ok", "optimising…")
        self.summary.value = ""
        self._thread = threading.Thread(target=self._work, args=(design, targets, free, bounds), daemon=True,
                                        name="dws-optimise")
        self._thread.start()

    def _work(self, design, targets, free, bounds) -> None:
        try:
            r = self._run(design, targets, free, bounds, progress=self._progress, cancel=self._cancel)
        except ValueError as exc:  # a bad target or free coordinate: the message names it
            self.status.value = status_html("error", str(exc))
            self._buttons(running=False)
            return
        except Exception as exc:  # noqa: BLE001  a thread must report, not die silently
            self.status.value = status_html("error", f"the optimisation failed: {type(exc).__name__}: {exc}")
            self._buttons(running=False)
            return
        self.result = r
        self.summary.value = f"<pre style='font-size:12px'>{html.escape(r.summary())}</pre>"
        self._buttons(running=False, result=r.design is not design)
        self.status.value = status_html(_KIND[r.status], f"{r.status}: {r.message}")  # last: all is done

    def _progress(self, k: int, cost: float) -> None:
        self._history.append(cost)
        self.progress.value = min(k, self.progress.max)
        with self.cost_line.hold_sync():
            self.cost_line.x = np.arange(len(self._history))
            self.cost_line.y = np.maximum(np.array(self._history), 1e-300)

    def _buttons(self, running: bool, result: bool = False) -> None:
        self.run_button.disabled = running
        self.cancel_button.disabled = not running
        self.apply_button.disabled = running or not result
        self.discard_button.disabled = running or not result

    def cancel(self) -> None:
        """Ask the running optimisation to stop (it returns its best design so far)."""
        self._cancel.set()

    def wait(self, timeout: float | None = None) -> bool:
        """Block until the run ends (for scripts and tests); True if it has."""
        if self._thread is not None:
            self._thread.join(timeout)
        return not self.running

    def apply(self) -> None:
        if self.result is not None and not self.running:
            self._on_apply(self.result.design)
            self.status.value = status_html("ok", f"applied: {self.result.status}")
            self.result = None
            self._buttons(running=False)

    def discard(self) -> None:
        self.result = None
        self.summary.value = ""
        self.status.value = status_html("ok", "discarded; the design is unchanged")
        self._buttons(running=False)
