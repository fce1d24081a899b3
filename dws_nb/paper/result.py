"""What a paper solve returns: the chosen solution, every assembly, and why.

:class:`PaperSolution` holds the status per element, the chosen unknowns and points,
the residual, every in-domain solution (:class:`Assembly`), the assemblies outside the
domain, what to draw when a loop does not close (:class:`Display`), and a message a
student understands.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import struct
from typing import Mapping

import numpy as np
from numpy.typing import NDArray

from .. import _ops as V
from .._status import STATUS_INFEASIBLE, STATUS_OK, STATUS_SINGULAR, StatusMixin
from .kernel import _FULL_TURN, _candidates, _kernel, _principal
from .scalar import points as scalar_points, residual as scalar_residual
from .model import CLOSE_TOL, DOMAIN, DOMAIN_TOL, LENGTH_TOL, POINTS, TOGGLE_TOL, UNKNOWNS

Array = NDArray[np.float64]

# --------------------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------------------


class _once:
    """A property computed on first access and then stored on the instance, like
    ``functools.cached_property`` but without the lock that Python 3.11 takes on every
    first access (a microsecond, a tenth of a scalar solve).  The values are pure
    functions of the result, so two threads computing one at once is harmless."""

    def __init__(self, fn):
        self.fn, self.name, self.__doc__ = fn, fn.__name__, fn.__doc__

    def __get__(self, obj, owner=None):
        if obj is None:
            return self
        value = obj.__dict__[self.name] = self.fn(obj)
        return value


def _made(cls, **fields):
    """An instance of the frozen dataclass ``cls`` with every field given, as ``cls(**fields)``
    makes it, but with the fields stored at once instead of one ``object.__setattr__`` call
    each (for :class:`PaperSolution`'s 12 fields, 2 us of a 20 us scalar solve).  A test
    checks that the two are the same."""
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


_PACK = struct.Struct(f"{3 * len(POINTS)}d").pack
_POINT = np.dtype((np.float64, 3))  # read from a buffer, an array (n, 3) without a reshape


def _packed(flat: tuple) -> dict[str, Array]:
    """The points of one pose from their 33 coordinates in ``POINTS`` order (``scalar.forward``'s
    tuple) as read-only arrays ``(3,)``, rows of one block: the bytes of the floats, read by numpy
    (a third of the time of ``np.fromiter``; an array on ``bytes`` is read-only)."""
    return dict(zip(POINTS, np.frombuffer(_PACK(*flat), _POINT)))


@dataclass(frozen=True, eq=False)
class Assembly:
    """One solution of the six equations: the unknowns (rad), global points, residual."""

    unknowns: dict[str, float]
    points: dict[str, Array]
    residual: float
    in_domain: bool
    toggle: bool
    gimbal: bool


RULE_CONTINUITY = "continuity"
RULE_NEUTRAL = "neutral"
CHOICE_RULES = {
    RULE_CONTINUITY: "closest (Euclidean distance of the six angles) to the previous solution",
    RULE_NEUTRAL: "closest (Euclidean distance of the six angles) to the paper's all-zero neutral configuration",
}


@dataclass(frozen=True, eq=False)
class PaperSolution(StatusMixin):
    """What :func:`solve_paper` returns, for scalar parameters or arrays of shape ``S``.

    Attributes
    ----------
    params : dict, the resolved Table 2 parameters (floats, or arrays of shape ``S``).
    status_code : 0 ok, 1 infeasible, 2 singular, per element (see ``status``).
    unknowns : dict name -> float or array ``S`` (rad), the chosen solution; NaN where none.
    points : dict name -> array ``S + (3,)`` (paper axes, units); NaN where none.  For
        scalar input read-only arrays ``(3,)``, packed on first access from the solve's floats.
        For arrays, a point that depends only on parameters given as scalars (a chassis
        point in a ``beta`` sweep; ``LCAinF`` always) is its one value broadcast to
        ``S + (3,)`` (read-only); the others are arrays of their own.
    residual : float or array ``S``: max |equation| at the chosen solution (units).
    n_solutions : int or array ``S`` (int64): the number of solutions inside the domain (0-4).
    angles_unique : False where the chosen angles are at gimbal lock (pose exact, angles
        one valid choice among infinitely many).
    rule : ``"continuity"`` or ``"neutral"``, how the solution was chosen (``CHOICE_RULES``).
    """

    params: dict
    status_code: object
    unknowns: dict
    _points: dict | None = field(repr=False)  # arrays; None for scalar input (see points)
    residual: object
    n_solutions: object
    angles_unique: object
    rule: str
    _ref: tuple = field(repr=False)
    _chosen: object = field(repr=False)
    _found: tuple | None = field(default=None, repr=False)
    _chosen_points: tuple | None = field(default=None, repr=False)  # scalar input: the 33 coordinates

    @_once
    def points(self) -> dict[str, Array]:
        """Global points of the chosen solution, name -> ``S + (3,)`` (see the class docstring)."""
        return self._points if self._points is not None else _packed(self._chosen_points)

    @_once
    def _kernel(self) -> dict:
        """Every candidate (the reference enumeration), computed on first request: the
        solve itself only picks the in-domain one per pose."""
        return _kernel(V.ARRAY if self.shape else V.SCALAR, self.params, self._ref)

    @property
    def all_unknowns(self) -> Array:
        """Every candidate ``S + (16, 6)`` (rad), shifted by 2 pi k towards the domain."""
        return self._candidate_arrays[0]

    @property
    def valid(self) -> NDArray[np.bool_]:
        """``S + (16,)``: which candidates are solutions inside the domain."""
        return self._candidate_arrays[1]

    @_once
    def _candidate_arrays(self) -> tuple[Array, NDArray[np.bool_]]:
        return _candidates(self._kernel)

    @_once
    def closes(self) -> NDArray[np.bool_]:
        """``S + (16,)``: which candidates close both loops, inside the domain or not."""
        return np.moveaxis(self._kernel["ops"].stack(self._kernel["closes"]), 0, -1)

    @_once
    def diagnostics(self) -> dict[str, Array]:
        """Per loop: ``gap_*`` (units it misses by), ``margin_*`` (units to a toggle),
        ``free_*`` (every angle closes it), ``short_*`` (link too short); ``_S`` ones
        are ``S + (2,)`` over the two upper-loop roots."""
        k = self._kernel
        out = {}
        for f in ("gap", "margin", "free", "short"):
            out[f + "_U"] = np.asarray(getattr(k["loop_U"], f))
            out[f + "_S"] = np.moveaxis(k["ops"].stack([getattr(l, f) for l in k["loops_S"]]), 0, -1)
        out["has_arm"] = np.asarray(k["has_arm"])
        return out

    @property
    def message(self):
        """A sentence a student understands: a str, or a list of str per element."""
        if self.shape == ():
            return _message(self, ())
        return [_message(self, i) for i in np.ndindex(self.shape)]

    def _require_scalar(self, what: str) -> None:
        if self._found is None:  # the solve lists solutions for scalar input only
            raise ValueError(f"{what} is for a single parameter set; this result holds shape {self.shape} "
                             "(use all_unknowns, valid and n_solutions)")

    @_once
    def solutions(self) -> tuple[Assembly, ...]:
        """Every solution inside the domain (scalar input), in enumeration order."""
        self._require_scalar("solutions")
        return tuple([self._solution(*found) for found in self._found])

    @property
    def chosen_index(self) -> int | None:
        """Position of the chosen solution in ``solutions`` (scalar input); None if none."""
        self._require_scalar("chosen_index")
        if not self.n_solutions:
            return None
        return [k for k, *_ in self._found].index(self._chosen)

    def outside(self) -> tuple[Assembly, ...]:
        """Assemblies that close both loops but have no representation inside ``cons``.

        One per pose, with principal angles in ``(-pi, pi]`` (scalar input).
        """
        self._require_scalar("outside")
        closes = self.closes.reshape(4, 4)
        poses = closes.any(axis=1) & ~self.valid.reshape(4, 4).any(axis=1)
        return tuple(self._assembly(int(q * 4 + np.argmax(closes[q]))) for q in np.flatnonzero(poses))

    def display(self) -> "Display":
        """What to draw for this (scalar) result, as the paper's Figure 3 does.

        The chosen solution when the linkage assembles; otherwise an assembly that closes
        both loops outside the domain if there is one, else the pose of nearest approach
        (each arm turned to where it comes closest), whose unclosed joints are listed in
        ``broken`` as pairs of point names with the gap between them.
        """
        self._require_scalar("display")
        if self.n_solutions:
            return Display(self.points, ())
        closes = self.closes
        if closes.any():
            return Display(self._assembly(int(np.argmax(closes))).points, ())
        d = self.diagnostics
        iu = 0 if d["gap_U"] > CLOSE_TOL else _upper_root(self.all_unknowns, d["gap_S"])[0]
        pts = _packed(scalar_points(self.params, tuple(float(v) for v in _principal(self.all_unknowns[iu * 8]))))
        broken = tuple((a, b, float(np.linalg.norm(pts[a] - pts[b])))
                       for a, b in (("UCAout", "UprightU"), ("Rodout", "UprightS"))
                       if np.linalg.norm(pts[a] - pts[b]) > CLOSE_TOL)
        return Display(pts, broken)

    def _solution(self, k: int, values: tuple, toggle: bool, gimbal: bool) -> Assembly:
        """In-domain candidate ``k`` of a scalar result, as the solve found it, as an :class:`Assembly`."""
        if k == self._chosen:  # computed by the solve already; the arrays are read-only, so shared
            return _made(Assembly, unknowns=dict(self.unknowns), points=dict(self.points), residual=self.residual,
                         in_domain=True, toggle=toggle, gimbal=gimbal)
        flat = scalar_points(self.params, values)
        return _made(Assembly, unknowns=dict(zip(UNKNOWNS, values)), points=_packed(flat),
                     residual=scalar_residual(flat), in_domain=True, toggle=toggle, gimbal=gimbal)

    def _assembly(self, k: int) -> Assembly:
        """Candidate ``k`` of the reference enumeration (scalar result, outside the domain) as an
        :class:`Assembly` with principal angles."""
        kern = self._kernel
        values = tuple(float(_principal(v)) for v in kern["cands"][k])
        flat = scalar_points(self.params, values)
        toggle = kern["loop_U"].margin <= TOGGLE_TOL or kern["loops_S"][k // 8].margin <= TOGGLE_TOL
        return Assembly(dict(zip(UNKNOWNS, values)), _packed(flat), scalar_residual(flat), False, bool(toggle),
                        bool(kern["gimbals"][k // 4]))


@dataclass(frozen=True)
class Display:
    """Points to draw (name -> (3,)) and the joints left open: ``(point, point, gap)``."""

    points: dict[str, Array]
    broken: tuple[tuple[str, str, float], ...]



def _message(r: PaperSolution, i: tuple) -> str:
    p = {k: float(np.asarray(v)[i]) for k, v in r.params.items()}
    code = int(np.asarray(r.status_code)[i])
    d = {k: v[i] for k, v in r.diagnostics.items()} if code != STATUS_OK else {}
    if code != STATUS_INFEASIBLE:
        n = int(np.asarray(r.n_solutions)[i])
        text = (f"Assembles: {n} solution{'s' if n != 1 else ''} inside the paper's angle domain; "
                f"showing the one {CHOICE_RULES[r.rule]}.")
        if code == STATUS_SINGULAR:
            text = "Singular: " + _singular_reason(d, p) + " " + text
        if not bool(np.asarray(r.angles_unique)[i]):
            text += (" Note: these Euler angles are at gimbal lock (middle angle at ±90°): the pose is exact, "
                     "but the angles are one valid choice among infinitely many.")
        return text
    if d["gap_U"] > CLOSE_TOL:
        which = "too short" if d["short_U"] else "too long"
        return (f"Infeasible: the upper loop (upper arm to upright) cannot close. The upright "
                f"(|xUprightU| = {abs(p['xUprightU']):.3g}) is {which} to reach the upper arm's outer joint "
                f"at any upper arm angle; it misses by {d['gap_U']:.3g} units.")
    cands = r.all_unknowns[i]
    j, any_in = _upper_root(cands, d["gap_S"])
    if not any_in:
        lo, hi = DOMAIN["beta_cuc"]
        vals = " and ".join(f"{v:.3f}" for v in np.unique(np.round(_principal(cands[::8, 0]), 9)))
        return (f"Infeasible: the upper loop closes only at beta_cuc = {vals} rad, outside the paper's domain "
                f"{lo} <= beta_cuc <= {hi}.")
    gaps = d["gap_S"]
    if gaps[j] > CLOSE_TOL:
        which = "too short" if d["short_S"][j] else "too long"
        return (f"Infeasible: the tie-rod loop (tie rod to upright) cannot close. The tie rod "
                f"(|xRodout| = {abs(p['xRodout']):.3g}) is {which} to reach the upright's steering point "
                f"UprightS, however the upright turns about its axis; it misses by {gaps[j]:.3g} units.")
    return ("Infeasible: both loops close, but only with angles outside the paper's domain: "
            + _domain_violation(cands, r.closes[i]) + ".")


def _upper_root(cands: Array, gap_S: Array) -> tuple[int, bool]:
    """The upper-loop root to blame the tie-rod loop on: the in-domain ``beta_cuc`` root
    with the smaller tie-rod gap (any root if neither is in the domain), and whether
    one is in the domain.  ``cands`` is one element's ``(16, 6)``."""
    lo, hi = DOMAIN["beta_cuc"]
    roots = cands[::8, 0]
    u_in = (roots >= lo - DOMAIN_TOL) & (roots <= hi + DOMAIN_TOL)
    return int(np.argmin(np.where(u_in, gap_S, np.inf) if u_in.any() else gap_S)), bool(u_in.any())


def _domain_violation(cands: Array, closes: NDArray[np.bool_]) -> str:
    """Name the bounds broken by the closing candidate nearest to the domain."""
    lows = np.array([DOMAIN[n][0] for n in UNKNOWNS])
    highs = np.array([DOMAIN[n][1] for n in UNKNOWNS])
    values = np.where(np.isin(np.arange(6), [UNKNOWNS.index(n) for n in _FULL_TURN]), cands, _principal(cands))
    excess = np.maximum(values - highs, 0.0) + np.maximum(lows - values, 0.0)
    k = int(np.argmin(np.where(closes, excess.sum(axis=-1), np.inf)))
    return "; ".join(f"{UNKNOWNS[j]} = {values[k, j]:.3f} rad is outside [{lows[j]:.3g}, {highs[j]:.3g}]"
                     for j in np.flatnonzero(excess[k] > DOMAIN_TOL))


def _singular_reason(d: Mapping, p: Mapping[str, float]) -> str:
    if abs(p["xUprightU"]) <= LENGTH_TOL:
        return "xUprightU = 0, so the upright has no length and its orientation is undetermined."
    if d["free_U"]:
        return ("the upper arm's outer joint stays at the same distance from the upright's base all round its "
                "circle, so every beta_cuc closes the upper loop (one is shown).")
    if not d["has_arm"]:
        return ("the tie-rod point UprightS lies on the upright's own axis (yUprightS = zUprightS = 0), so the "
                "tie rod cannot fix the upright's rotation about that axis (one is shown).")
    if np.any(d["free_S"]):
        return ("UprightS stays at the same distance from the tie rod's inner joint however the upright turns, "
                "so its rotation about its axis is undetermined (one is shown).")
    if d["margin_U"] <= TOGGLE_TOL:
        return ("the upper loop is at a toggle: the upright is at the limit of its reach, where the two upper-arm "
                "angles that close the loop merge into one.")
    return ("the tie-rod loop is at a toggle: the tie rod is at the limit of its reach, where the two ways the "
            "upright can turn to meet it merge into one.")
