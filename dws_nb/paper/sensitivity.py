"""Sensitivities of the paper's model: d(unknown)/d(parameter) and d(point)/d(parameter).

For the solution :func:`dws_nb.solve_paper` chooses, the six constraint equations
F(u, p) = 0 (``deqs``: UprightU - UCAout, UprightS - Rodout) hold identically as the
Table 2 parameters p move, so by the implicit function theorem

    J_u du = -J_p dp,   du/dp = -J_u^{-1} J_p,

with J_u = dF/du (6 x 6) and J_p = dF/dp (6 x 22) evaluated exactly: the paper's global
points (:func:`dws_nb.paper.kernel._forward`) run on dual numbers (:mod:`dws_nb._dual`),
one direction per parameter and per unknown.  Every point's total derivative is then
dP/dp = dP/dp|u + dP/du du/dp, and the upright's camber (its front-view inclination, as
:func:`dws_nb.exercises.upright_camber`) follows by the chain rule.  Paper frame and units:
lengths in units, angles in radians, so d(angle)/d(length) is rad/unit.

Undefined (NaN, with :attr:`PaperSensitivity.reason`) where the linkage does not assemble, is
singular (a toggle: the solver's status), or J_u is singular (gimbal lock of the Euler
angles, where the unknowns are not functions of the parameters).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._dual import DUAL, Dual, seed, tangent, value
from .. import _ops as V
from .._status import STATUS_OK
from .kernel import _forward
from .model import PARAMETER_NAMES, POINTS, UNKNOWNS
from .result import PaperSolution
from .solve import solve_paper

Array = NDArray[np.float64]

__all__ = ["PaperSensitivity", "paper_sensitivity", "MAX_CONDITION", "CAMBER"]

#: Above this condition number of J_u (the equations' Jacobian in the six unknowns) the
#: unknowns are not determined by the parameters (a toggle or gimbal lock): NaN.
MAX_CONDITION = 1e12
#: The name of the upright's camber among the quantities of :meth:`PaperSensitivity.ranked`.
CAMBER = "camber"


@dataclass(frozen=True, eq=False)
class PaperSensitivity:
    """What :func:`paper_sensitivity` returns, for one parameter set or arrays of shape ``S``.

    Attributes
    ----------
    solution : the :class:`~dws_nb.paper.result.PaperSolution` differentiated.
    parameters : the Table 2 names, in order (the last axis of every array below).
    d_unknowns : ``S + (6, 22)``: d unknown / d parameter (rad per unit or per rad), the
        unknowns in ``UNKNOWNS`` order.
    d_points : point name -> ``S + (3, 22)``: d(global point, paper axes)/d parameter.
    camber : ``S``: the upright's front-view inclination atan2(dx, dz) of UprightL->UprightU
        (rad, + = top outboard); d_camber : ``S + (22,)``.
    condition : ``S``, the condition number of J_u.
    """

    solution: PaperSolution
    parameters: tuple[str, ...]
    d_unknowns: Array
    d_points: dict
    camber: object
    d_camber: Array
    condition: object

    @property
    def shape(self) -> tuple[int, ...]:
        return self.solution.shape

    @property
    def reason(self):
        """Why the derivatives are NaN ('' where they are defined): a str, or a list per element."""
        ok = np.asarray(self.solution.status_code) == STATUS_OK
        cond = np.asarray(self.condition)
        msgs = self.solution.message
        msgs = [msgs] if isinstance(msgs, str) else msgs
        out = []
        for i, idx in enumerate(np.ndindex(self.shape)):
            if not ok[idx]:  # infeasible, or singular (a toggle: the rates are infinite)
                out.append(msgs[i])
            elif not cond[idx] <= MAX_CONDITION:
                out.append(f"the six equations' Jacobian in the unknowns is singular (condition {cond[idx]:.3g}): "
                           "at a toggle or at gimbal lock the unknowns do not follow the parameters uniquely")
            else:
                out.append("")
        return out[0] if self.shape == () else out

    def unknown(self, name: str) -> dict[str, object]:
        """d(``name``)/d(each parameter): parameter -> float or array ``S``."""
        if name not in UNKNOWNS:
            raise ValueError(f"unknown {name!r} is not one of the paper's unknowns: {', '.join(UNKNOWNS)}")
        row = self.d_unknowns[..., UNKNOWNS.index(name), :]
        return {p: row[..., j] for j, p in enumerate(self.parameters)}

    def point(self, name: str) -> dict[str, Array]:
        """d(point ``name``)/d(each parameter): parameter -> ``S + (3,)`` (paper axes)."""
        if name not in self.d_points:
            raise ValueError(f"point {name!r} is not one of the paper's points: {', '.join(POINTS)}")
        d = self.d_points[name]
        return {p: d[..., j] for j, p in enumerate(self.parameters)}

    def ranked(self, quantity: str, n: int | None = 10) -> list[tuple[str, float]]:
        """The parameters with the largest effect on ``quantity`` (an unknown, or ``"camber"``)
        at one parameter set: ``(parameter, derivative)`` by decreasing magnitude, at most ``n``."""
        if self.shape != ():
            raise ValueError(f"ranked is for a single parameter set; this result holds shape {self.shape}")
        if quantity == CAMBER:
            row = np.asarray(self.d_camber)
        elif quantity in UNKNOWNS:
            row = self.d_unknowns[UNKNOWNS.index(quantity)]
        else:
            raise ValueError(f"quantity must be one of the unknowns ({', '.join(UNKNOWNS)}) or {CAMBER!r}, "
                             f"got {quantity!r}")
        order = np.argsort(-np.where(np.isnan(row), -np.inf, np.abs(row)), kind="stable")
        rows = [(self.parameters[j], float(row[j])) for j in order]
        return rows if n is None else rows[:n]


def paper_sensitivity(params: Mapping[str, ArrayLike] | None = None, *, previous: ArrayLike | Mapping | None = None,
                      **overrides: ArrayLike) -> PaperSensitivity:
    """Exact derivatives of the chosen solution's unknowns, points and camber with respect
    to every Table 2 parameter (``beta``, the driver, included).

    Parameters
    ----------
    params, previous, **overrides : as :func:`dws_nb.solve_paper` (the solution it chooses
        is the one differentiated).

    Returns
    -------
    PaperSensitivity

    Raises
    ------
    ValueError
        As :func:`dws_nb.solve_paper`.
    """
    sol = solve_paper(params, previous=previous, **overrides)
    shape = sol.shape
    names = PARAMETER_NAMES
    n_p, n = len(names), len(names) + len(UNKNOWNS)
    pd = dict(zip(names, seed([sol.params[k] for k in names], n, 0, len(shape))))
    ud = dict(zip(UNKNOWNS, seed([sol.unknowns[k] for k in UNKNOWNS], n, n_p, len(shape))))
    with np.errstate(divide="ignore", invalid="ignore"):
        pts = _forward(DUAL, pd, ud)
        F = V.sub(pts["UprightU"], pts["UCAout"]) + V.sub(pts["UprightS"], pts["Rodout"])
        J = np.stack([np.broadcast_to(tangent(f), (n,) + shape) for f in F])  # (6, n) + S
        J = np.moveaxis(J, (0, 1), (-2, -1))  # S + (6, n)
        J_p, J_u = J[..., :n_p], J[..., n_p:]
        closed = np.asarray(sol.ok) & np.all(np.isfinite(J_u), axis=(-2, -1))
        J_u_safe = np.where(closed[..., None, None], J_u, np.eye(6))
        cond = np.where(closed, np.linalg.cond(J_u_safe), np.nan)
        good = closed & (np.asarray(sol.status_code) == STATUS_OK) & (cond <= MAX_CONDITION)
        du = -np.linalg.solve(np.where(good[..., None, None], J_u_safe, np.eye(6)), J_p)
        du = np.where(good[..., None, None], du, np.nan)
        d_points, totals = {}, {}
        for name in POINTS:
            comps = []
            for c in pts[name]:
                t = np.moveaxis(np.broadcast_to(tangent(c), (n,) + shape), 0, -1)  # S + (n,)
                comps.append(t[..., :n_p] + np.einsum("...u,...up->...p", t[..., n_p:], du))
            d_points[name] = np.stack(comps, axis=-2)
            totals[name] = tuple(Dual(value(c), np.moveaxis(tc, -1, 0)) for c, tc in zip(pts[name], comps))
        up = V.sub(totals["UprightU"], totals["UprightL"])
        camber = DUAL.atan2(up[0], up[2])
    return PaperSensitivity(solution=sol, parameters=names, d_unknowns=du, d_points=d_points,
                            camber=np.where(good, camber.v, np.nan) if shape else
                            (float(camber.v) if good else np.nan),
                            d_camber=np.moveaxis(camber.d, 0, -1), condition=cond if shape else float(cond))
