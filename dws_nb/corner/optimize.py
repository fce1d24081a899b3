"""Move hardpoints towards targets: bounded least squares on the exact sensitivities.

``r = optimize(design, targets, free={"tie_inner": "xyz"}, bounds_mm=20)`` moves the free
coordinates (mm, ISO 8855) inside a box around their start so that the outputs meet the
targets in the least-squares sense: residual ``weight * (output - value)`` per target
pose, solved by :func:`scipy.optimize.least_squares` (trust-region reflective, bounds
kept) with the analytic Jacobian of :func:`dws_nb.corner.sensitivity.sensitivity` (no
finite differences).

Targets (a list, or a JSON file holding that list or ``{"targets": [...]}``), each::

    {"output": "bump_steer_deg_per_mm", "travel_mm": [-30, -20, ..., 30], "rack_mm": 0,
     "value": 0.0, "weight": 1.0, "tol": 1e-4}

``output`` is a key of CONVENTIONS.md this design has; ``travel_mm`` and ``rack_mm``
(default 0) broadcast together to the target's poses; ``value`` (required) is a number or
one per pose, in the output's unit; ``weight`` (default 1) scales its residual; ``tol``
(default :data:`DEFAULT_TOL` by unit) is how close counts as met.

A design that stops assembling (or whose target output becomes undefined) somewhere in
the box is a normal outcome: those residuals are :data:`INFEASIBLE_RESIDUAL` with a zero
Jacobian, so the trust region rejects the step and shrinks; a start that does not
assemble ends at once with status ``infeasible`` and the reason.

Status: ``converged`` (every target met within its tol), ``conflict`` (a least-squares
minimum inside the box where the targets cannot all be met: the best compromise, with its
residual), ``bound`` (not met, stopped against the box: which coordinates), ``max_evaluations``,
``infeasible`` (the start), ``cancelled`` (the ``cancel`` event was set: the best design
so far).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
import json
import math
import os
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares

from . import metrics as M
from .design import Design
from .result import message_at
from .sensitivity import AXES
from .solve import solve
from .tangents import derivatives

Array = NDArray[np.float64]

__all__ = ["Target", "OptimizeResult", "optimize", "parse_targets", "parse_free", "parse_bounds",
           "DEFAULT_BOUND_MM", "DEFAULT_TOL", "STATUSES"]

#: Box half-width of every free coordinate when ``bounds_mm`` is not given (mm).
DEFAULT_BOUND_MM = 20.0
#: How close an output must come to its target to count as met, by unit, unless the target says.
DEFAULT_TOL: Mapping[str, float] = {"deg": 1e-3, "mm": 1e-2, "deg/mm": 1e-5, "-": 1e-4, "%": 1e-2, "N/mm": 1e-2}
#: The residual given to a target pose where the moved design does not assemble (or the
#: output is undefined): far above any real residual, so such a step is rejected.
INFEASIBLE_RESIDUAL = 1e6
#: Evaluations (residual + Jacobian) least_squares may spend.
MAX_EVALUATIONS = 200
#: least_squares' ftol, xtol, gtol (relative; see scipy); the variables are scaled by the
#: Jacobian's columns (``x_scale="jac"``), so a coordinate that barely moves the targets
#: (tie_inner's x on a toe curve) still converges.
LSQ_TOL = 1e-14
#: A free coordinate whose largest effect over its whole box is below this (weighted
#: residual units) does not affect the targets (named in a ``conflict`` message).
IDLE_EFFECT = 1e-9
#: Most poses over all targets.
MAX_TARGET_POSES = 100_000
#: A coordinate within this of its bound counts as stopped there (mm).
AT_BOUND_MM = 1e-6

STATUSES = ("converged", "conflict", "bound", "max_evaluations", "infeasible", "cancelled")
_TARGET_KEYS = ("output", "travel_mm", "rack_mm", "value", "weight", "tol")


@dataclass(frozen=True, eq=False)
class Target:
    """One validated target: output key, poses (broadcast arrays ``P``), value ``P``, weight, tol."""

    output: str
    travel_mm: Array
    rack_mm: Array
    value: Array
    weight: float
    tol: float

    @property
    def size(self) -> int:
        return int(self.value.size)


class _Cancelled(Exception):
    pass


def _as_numbers(v: Any, key: str) -> Array:
    if isinstance(v, (bool, np.bool_, str)) or v is None:
        raise ValueError(f"{key}: must be a number or a list of numbers, got {v!r}")
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{key}: must be a number or a list of numbers, got {v!r}") from None
    if a.ndim > 1:
        raise ValueError(f"{key}: must be a number or a flat list of numbers, got shape {a.shape}")
    if a.size == 0:
        raise ValueError(f"{key}: must not be empty")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{key}: must be finite numbers, got {v!r}")
    return a


def _positive(v: Any, key: str) -> float:
    a = _as_numbers(v, key)
    if a.ndim or a <= 0.0:
        raise ValueError(f"{key}: must be one positive number, got {v!r}")
    return float(a)


def parse_targets(targets: Any, design: Design) -> tuple[Target, ...]:
    """Validate ``targets`` (a list of target objects, or a path to a JSON file of one) for
    ``design``; ``ValueError`` names the target (``targets[k].key``) and the problem."""
    source = "targets"
    if isinstance(targets, (str, os.PathLike)):
        p = Path(targets)
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as exc:
            raise ValueError(f"cannot read targets file {str(p)!r}: {exc.strerror or exc}") from None
        try:
            targets = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"{p}: not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
        source = f"{p}: targets"
        if isinstance(targets, Mapping):
            extra = set(targets) - {"targets"}
            if extra or "targets" not in targets:
                raise ValueError(f"{source}: a targets file holds a list of targets or {{\"targets\": [...]}}, "
                                 f"got the keys {sorted(targets)}")
            targets = targets["targets"]
    if isinstance(targets, Mapping) or not isinstance(targets, Sequence) or isinstance(targets, str):
        raise ValueError(f"{source}: must be a list of target objects, got {type(targets).__name__}")
    if not targets:
        raise ValueError(f"{source}: the list is empty; give at least one target")
    keys = M.output_keys(design)
    out = []
    total = 0
    for k, t in enumerate(targets):
        where = f"{source}[{k}]"
        if not isinstance(t, Mapping):
            raise ValueError(f"{where}: must be an object like {{\"output\": ..., \"value\": ...}}, got {t!r}")
        unknown = [key for key in t if key not in _TARGET_KEYS]
        if unknown:
            raise ValueError(f"{where}.{unknown[0]}: unknown key (allowed: {', '.join(_TARGET_KEYS)})")
        for req in ("output", "value"):
            if req not in t:
                raise ValueError(f"{where}.{req}: missing")
        output = t["output"]
        if output not in keys:
            raise ValueError(f"{where}.output: {output!r} is not an output of this design; its outputs are: "
                             f"{', '.join(keys)}")
        travel = _as_numbers(t.get("travel_mm", 0.0), f"{where}.travel_mm")
        rack = _as_numbers(t.get("rack_mm", 0.0), f"{where}.rack_mm")
        value = _as_numbers(t["value"], f"{where}.value")
        try:
            shape = np.broadcast_shapes(travel.shape, rack.shape, value.shape)
        except ValueError:
            raise ValueError(f"{where}: travel_mm ({travel.size}), rack_mm ({rack.size}) and value ({value.size}) "
                             "must have one length (or be single numbers)") from None
        weight = _positive(t.get("weight", 1.0), f"{where}.weight")
        tol = _positive(t["tol"], f"{where}.tol") if "tol" in t else DEFAULT_TOL[M.UNITS[output]]
        b = lambda a: np.broadcast_to(a, shape).copy()  # noqa: E731
        out.append(Target(output, b(travel), b(rack), b(value), weight, tol))
        total += out[-1].size
    if total > MAX_TARGET_POSES:
        raise ValueError(f"{source}: {total} target poses; at most {MAX_TARGET_POSES} are allowed")
    return tuple(out)


def parse_free(free: Any, design: Design) -> tuple[tuple[str, int], ...]:
    """The free coordinates ``(point, axis index)`` from a mapping ``{"tie_inner": "xyz"}``
    or a list of ``"tie_inner:xyz"``; ``ValueError`` naming a bad point or axis."""
    if isinstance(free, str):
        free = [free]
    if isinstance(free, Mapping):
        items = list(free.items())
    elif isinstance(free, Sequence):
        items = []
        for s in free:
            name, sep, axes = str(s).partition(":")
            if not sep:
                raise ValueError(f"free: {s!r} must be POINT:AXES, e.g. 'tie_inner:xyz'")
            items.append((name, axes))
    else:
        raise ValueError(f"free: must map hardpoint names to axes, like {{'tie_inner': 'xyz'}}, got {free!r}")
    out: list[tuple[str, int]] = []
    points = tuple(design.hardpoints)
    for name, axes in items:
        if name not in points:
            raise ValueError(f"free: unknown hardpoint {name!r}; this design's are: {', '.join(points)}")
        if not isinstance(axes, str) or not axes or any(a not in AXES for a in axes):
            raise ValueError(f"free.{name}: axes must be letters of 'xyz', like 'xz', got {axes!r}")
        for a in axes:
            c = (name, AXES.index(a))
            if c in out:
                raise ValueError(f"free.{name}: axis {a!r} given twice")
            out.append(c)
    if not out:
        raise ValueError("free: no coordinate is free; name at least one, like {'tie_inner': 'xyz'}")
    return tuple(out)


def parse_bounds(bounds_mm: Any, free: Sequence[tuple[str, int]]) -> Array:
    """Box half-widths (mm) per free coordinate: one number for all, or a mapping of
    ``point`` or ``point:axis`` to a number (the others get :data:`DEFAULT_BOUND_MM`)."""
    if isinstance(bounds_mm, Mapping):
        names = {p for p, _ in free} | {f"{p}:{AXES[a]}" for p, a in free}
        for key in bounds_mm:
            if key not in names:
                raise ValueError(f"bounds_mm.{key}: not a free point or point:axis (free: {', '.join(sorted(names))})")
        out = []
        for p, a in free:
            v = bounds_mm.get(f"{p}:{AXES[a]}", bounds_mm.get(p, DEFAULT_BOUND_MM))
            out.append(_positive(v, f"bounds_mm.{p}"))
        return np.array(out)
    return np.full(len(free), _positive(bounds_mm, "bounds_mm"))


@dataclass(frozen=True, eq=False)
class OptimizeResult:
    """What :func:`optimize` returns.

    Attributes
    ----------
    design : the moved :class:`Design` (valid and savable; the start's when nothing could move).
    status : one of :data:`STATUSES`; message : what happened, with the residual.
    before, after : per target, its output at its poses (arrays), at the start and at the end.
    history : cost ``0.5 * sum(residual^2)`` per iteration (the start first).
    moved : ``"point:axis"`` -> mm moved from the start, per free coordinate.
    targets : the validated :class:`Target` s; cost : the final cost; evaluations : how many.
    """

    design: Design
    status: str
    message: str
    before: tuple
    after: tuple
    history: list
    moved: dict
    targets: tuple
    cost: float
    evaluations: int
    start: Design = field(repr=False)

    def deviations(self, which: str = "after") -> list[float]:
        """Per target, the largest |output - value| (its unit) at ``"before"`` or ``"after"``."""
        vals = self.before if which == "before" else self.after
        return [float(np.max(np.abs(v - t.value))) for v, t in zip(vals, self.targets)]

    def summary(self) -> str:
        """A before/after table: per target its output, poses, value and largest deviation."""
        rows = [f"{'#':>2} {'output':<26} {'poses':>5} {'unit':<7} {'target':>12} {'before':>12} {'after':>12}  met"]
        for k, (t, b, a) in enumerate(zip(self.targets, self.deviations("before"), self.deviations("after"))):
            v = t.value.reshape(-1)
            target = f"{v[0]:.6g}" if np.all(v == v[0]) else "curve"
            rows.append(f"{k:>2} {t.output:<26} {t.size:>5} {M.UNITS[t.output]:<7} {target:>12} "
                        f"{_dev(b):>12} {_dev(a):>12}  {'yes' if a <= t.tol else 'no'}")
        rows.append("")
        rows += [f"moved {name}: {mm:+.4f} mm" for name, mm in self.moved.items()]
        return "\n".join(rows)


def _dev(x: float) -> str:
    return "undefined" if not math.isfinite(x) else f"{x:.4g}"


def _moved(design: Design, free, x: Array) -> Design:
    pts: dict[str, Array] = {}
    for (p, a), dx in zip(free, x):
        q = pts.setdefault(p, getattr(design, p).copy())
        q[a] += dx
    return dataclasses.replace(design, **pts)


class _Problem:
    """The residuals of the targets at offsets x of the free coordinates (one solve over every
    target pose) and, on request, their Jacobian (the free coordinates' exact derivatives at
    that solved pose); the last x is cached, since least_squares asks for the residual at a
    trial x and for the Jacobian only where it accepts the step."""

    def __init__(self, design: Design, targets, free, cancel):
        self.design, self.targets, self.free, self.cancel = design, targets, free, cancel
        self.travel = np.concatenate([t.travel_mm.reshape(-1) for t in targets])
        self.rack = np.concatenate([t.rack_mm.reshape(-1) for t in targets])
        self.value = np.concatenate([t.value.reshape(-1) for t in targets])
        self.weight = np.concatenate([np.full(t.size, t.weight) for t in targets])
        self.bounds = np.cumsum([0] + [t.size for t in targets])
        self._key: bytes | None = None
        self._state: tuple = ()
        self._jac: Array | None = None
        self.evaluations = 0

    def evaluate(self, x: Array) -> tuple:
        """(residual, outputs per pose, why-not or '') at ``x``."""
        key = np.asarray(x, dtype=np.float64).tobytes()
        if key == self._key:
            return self._state[:3]
        self.evaluations += 1
        n = self.value.size
        self._key, self._jac = key, None
        try:
            pose = solve(_moved(self.design, self.free, x), self.travel, self.rack)
        except ValueError as exc:  # the moved points make a degenerate or unworkable design
            self._state = (np.full(n, INFEASIBLE_RESIDUAL), np.full(n, np.nan), str(exc), None, np.ones(n, bool))
            return self._state[:3]
        met = M.compute(pose)
        y = np.empty(n)
        for t, lo, hi in zip(self.targets, self.bounds[:-1], self.bounds[1:]):
            y[lo:hi] = met[t.output][lo:hi]
        r = self.weight * (y - self.value)
        bad = ~np.isfinite(r)
        why = ""
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            k = int(np.searchsorted(self.bounds, i, side="right") - 1)
            msg = message_at(pose, (i,)) if not pose.ok[i] else met.reasons.get(self.targets[k].output, "")
            why = f"target {k} ({self.targets[k].output}) at travel {self.travel[i]:.6g} mm, rack " \
                  f"{self.rack[i]:.6g} mm: {msg}"
            r = np.where(bad, INFEASIBLE_RESIDUAL, r)
        self._state = (r, y, why, pose, bad)
        return self._state[:3]

    def jacobian(self, x: Array) -> Array:
        """d residual / d x ``(n_poses, n_free)``: zero rows where the residual is the penalty."""
        self.evaluate(x)
        if self._jac is None:
            _, _, _, pose, bad = self._state
            J = np.zeros((self.value.size, len(self.free)))
            if pose is not None:
                _, der = derivatives(pose, self.free)  # the free coordinates' directions only
                for t, lo, hi in zip(self.targets, self.bounds[:-1], self.bounds[1:]):
                    J[lo:hi] = der[t.output][:, lo:hi].T
                J = self.weight[:, None] * J
                J = np.where(bad[:, None] | ~np.isfinite(J), 0.0, J)
            self._jac = J
        return self._jac


def optimize(design: Design, targets: Any, free: Any, bounds_mm: Any = DEFAULT_BOUND_MM, *,
             progress: Callable[[int, float], None] | None = None, cancel: Any = None,
             max_evaluations: int = MAX_EVALUATIONS) -> OptimizeResult:
    """Move the ``free`` hardpoint coordinates inside the box so the outputs meet ``targets``.

    Parameters
    ----------
    design : Design, the start.
    targets : list of target objects, or a path to a JSON file (see the module docstring).
    free : mapping hardpoint -> axes (``{"tie_inner": "xyz", "uca_outer": "z"}``), or a list
        of ``"point:axes"``.
    bounds_mm : float or mapping
        Box half-width (mm) around each free coordinate's start: one number, or a mapping
        of ``point`` / ``point:axis`` to a number (default :data:`DEFAULT_BOUND_MM`).
    progress : callable ``(iteration, cost)``, optional, called once per iteration.
    cancel : an object with ``is_set()`` (a :class:`threading.Event`), optional; when set
        the run stops with status ``cancelled`` and the best design so far.
    max_evaluations : int, residual+Jacobian evaluations allowed.

    Returns
    -------
    OptimizeResult

    Raises
    ------
    ValueError
        ``design`` is not a Design, or ``targets``, ``free``, ``bounds_mm`` are malformed
        (the message names the entry).
    """
    if not isinstance(design, Design):
        raise ValueError(f"design must be a dws_nb Design, got {type(design).__name__}")
    targets = parse_targets(targets, design)
    free = parse_free(free, design)
    box = parse_bounds(bounds_mm, free)
    if isinstance(max_evaluations, bool) or not isinstance(max_evaluations, int) or max_evaluations < 1:
        raise ValueError(f"max_evaluations must be a positive integer, got {max_evaluations!r}")
    prob = _Problem(design, targets, free, cancel)
    names = [f"{p}:{AXES[a]}" for p, a in free]
    x0 = np.zeros(len(free))
    r0, y0, why0 = prob.evaluate(x0)
    before = _split(prob, y0)
    history = [0.5 * float(r0 @ r0)]

    def finish(x, status, message):
        r, y, _ = prob.evaluate(x)
        moved_design = _moved(design, free, x) if np.any(x) else design
        if moved_design is not design:
            moved_design = dataclasses.replace(moved_design, name=f"{design.name} (optimised)".strip())
        return OptimizeResult(design=moved_design, status=status, message=message, before=before,
                              after=_split(prob, y), history=history, moved=dict(zip(names, map(float, x))),
                              targets=targets, cost=0.5 * float(r @ r), evaluations=prob.evaluations, start=design)

    if why0:
        return finish(x0, "infeasible", f"the start design does not give every target: {why0}")
    if progress is not None:
        progress(0, history[0])
    best = {"x": x0}

    def fun(x):
        if cancel is not None and cancel.is_set():
            raise _Cancelled
        return prob.evaluate(x)[0]

    def jac(x):
        r = prob.evaluate(x)[0]
        J = prob.jacobian(x)
        if not np.array_equal(x, best["x"]):  # a new accepted iterate
            history.append(0.5 * float(r @ r))
            if progress is not None:
                progress(len(history) - 1, history[-1])
        best["x"] = np.array(x)
        return J

    try:
        res = least_squares(fun, x0, jac=jac, bounds=(-box, box), method="trf", x_scale="jac", ftol=LSQ_TOL,
                            xtol=LSQ_TOL, gtol=LSQ_TOL, max_nfev=max_evaluations)
    except _Cancelled:
        return finish(best["x"], "cancelled", f"cancelled after {len(history) - 1} iterations; the best design so "
                                              f"far has cost {history[-1]:.6g}")
    x = np.clip(res.x, -box, box)
    r, y, why = prob.evaluate(x)
    cost = 0.5 * float(r @ r)
    if cost != history[-1]:
        history.append(cost)
    devs = [float(np.max(np.abs(v - t.value))) for v, t in zip(_split(prob, y), targets)]
    met = [d <= t.tol for d, t in zip(devs, targets)]
    worst = int(np.argmax([d / t.tol for d, t in zip(devs, targets)]))
    residual = (f"cost {cost:.6g}, largest deviation {devs[worst]:.4g} {M.UNITS[targets[worst].output]} "
                f"on target {worst} ({targets[worst].output}, tol {targets[worst].tol:g})")
    at_bound = [n for n, xi, b in zip(names, x, box) if abs(abs(xi) - b) <= AT_BOUND_MM]
    if why:
        return finish(x, "infeasible", f"ended where a target pose does not assemble: {why}")
    if all(met):
        bound = f"; at the bound: {', '.join(at_bound)}" if at_bound else ""
        return finish(x, "converged", f"every target met after {len(history) - 1} iterations; {residual}{bound}")
    if res.status == 0:
        return finish(x, "max_evaluations", f"stopped after {prob.evaluations} evaluations without meeting every "
                                            f"target; {residual}")
    if at_bound:
        return finish(x, "bound", f"stopped at the bound of the box ({', '.join(at_bound)}) without meeting every "
                                  f"target; widen bounds_mm or free other coordinates; {residual}")
    idle = [n for n, col, b in zip(names, prob.jacobian(x).T, box) if np.max(np.abs(col)) * b < IDLE_EFFECT]
    idle = f"; {', '.join(idle)} do not affect these targets at these poses" if idle else ""
    return finish(x, "conflict", "the targets cannot all be met by moving these coordinates: this is the best "
                                 f"compromise (a least-squares minimum inside the box); {residual}{idle}")


def _split(prob: _Problem, y: Array) -> tuple:
    return tuple(y[lo:hi].reshape(t.value.shape) for t, lo, hi in zip(prob.targets, prob.bounds[:-1],
                                                                       prob.bounds[1:]))
