"""Exact derivatives of every output with respect to every hardpoint coordinate.

The method (forward mode over the closed form, then the implicit function theorem for
the travel definition):

1. Every coordinate of every hardpoint is seeded as a :class:`~dws_nb._dual.Dual`
   direction, and so is the lower arm's angle ``theta`` (the last direction).
2. The solver's prepared model (:func:`dws_nb.corner.model.model`: the arms' circles,
   the loops' lengths, the upright-local coordinates of the wheel, the ground) is
   rebuilt from those Duals by :func:`dual_model`, the same construction as
   ``model._prepare`` (a test checks the two agree to round-off).
3. The closed-form pose :func:`dws_nb.corner.kinematics._kinematics` (two circle/sphere
   intersections and the analytic velocities) and the outputs
   :func:`dws_nb.corner.metrics._values` run on those Duals at the solved ``theta``: every
   output's partial derivatives with respect to each coordinate p (theta held) and to
   theta (p held).  The velocities are closed-form functions of (theta, p), so the gains
   (camber gain, bump steer, motion ratio, instant centres ...) get their exact mixed
   second derivatives this way.
4. The travel is held: the pose satisfies f(theta, p) = W_z(theta, p) - W_z,design(p) -
   travel = 0, so dtheta/dp = -(df/dp) / (df/dtheta) (df/dtheta is the wheel centre's
   vertical velocity, non-zero wherever travel drives the linkage), and every output's
   total derivative is dy/dp = dy/dp|theta + dy/dtheta dtheta/dp.  The rack is held by
   construction (``tie_inner`` moves with its own coordinates).

No finite difference is taken anywhere.  The result is undefined (NaN) exactly where
the output is (an infeasible pose, a toggle for the rates, an instant centre at
infinity): :func:`derivatives` returns the outputs' :class:`~dws_nb.corner.metrics.Metrics`
alongside, whose reasons say why.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from .. import _ops as V
from .._dual import DUAL, Dual, seed, tangent, value
from . import metrics as M
from .design import Design
from .kinematics import _kinematics
from .model import _Model, model
from .result import CornerPose

Array = NDArray[np.float64]

__all__ = ["coordinates", "dual_model", "derivatives"]


def coordinates(design: Design) -> tuple[str, ...]:
    """The hardpoints differentiated for ``design``: its :attr:`~Design.hardpoints`
    (the ten required points, then the damper's two when it has a damper)."""
    return tuple(design.hardpoints)


def _unit(v: V.Vec) -> V.Vec:
    return V.scale(1.0 / V.norm(DUAL, v), v)


def _circle(front: V.Vec, rear: V.Vec, outer: V.Vec):
    """The arm's circle: centre, e1 (towards the outer joint), e2 = k x e1, axis k, radius."""
    k = _unit(V.sub(rear, front))
    c = V.axpy(V.dot(V.sub(outer, front), k), k, front)
    rv = V.sub(outer, c)
    r = V.norm(DUAL, rv)
    e1 = V.scale(1.0 / r, rv)
    return c, e1, V.cross(k, e1), k, r


def _flip(v: V.Vec, ref: V.Vec) -> V.Vec:
    """``v`` oriented like the prepared model's ``ref`` (the model may have turned an axis)."""
    return v if np.dot([np.asarray(value(x)) for x in v], ref) > 0.0 else V.scale(-1.0, v)


def dual_model(m: _Model, pts: dict[str, V.Vec]) -> _Model:
    """The prepared model of :func:`dws_nb.corner.model.model` rebuilt from Dual hardpoints
    ``pts`` (name -> 3-vector of Duals, or of floats for coordinates held fixed): the same
    fields, each carrying its derivatives.

    The branch signs, the side and the start table are those of ``m`` (discrete, they do
    not vary); ``loaded_radius`` is not a hardpoint and stays a number.
    """
    d = m.design
    c_l, e1_l, e2_l, k_l, r_l = _circle(pts["lca_front"], pts["lca_rear"], pts["lca_outer"])
    c_u, e1_u, e2_u, k_u, r_u = _circle(pts["uca_front"], pts["uca_rear"], pts["uca_outer"])
    e2_l, k_l = _flip(e2_l, m.e2_l), _flip(k_l, m.k_l)  # model() orients theta so that + is bump
    L0, U0, T0, W0, S0 = (pts[n] for n in ("lca_outer", "uca_outer", "tie_outer", "wheel_center", "spindle_point"))
    dUL = V.sub(U0, L0)
    e0 = _unit(dUL)
    q = V.sub(T0, L0)
    t_ax = V.dot(q, e0)
    qr = V.axpy(-t_ax, e0, q)
    rho_t = V.norm(DUAL, qr)
    g0 = V.scale(1.0 / rho_t, qr)
    h0 = V.cross(e0, g0)

    def local(p: V.Vec) -> V.Vec:  # a vector in the upright frame (e, g, h)
        return (V.dot(e0, p), V.dot(g0, p), V.dot(h0, p))

    a0 = _flip(_unit(V.sub(S0, W0)), d.spin_axis)
    dn = _unit((a0[2] * a0[0], a0[2] * a0[1], a0[2] * a0[2] - 1.0))
    fields = dict(c_l=c_l, e1_l=e1_l, e2_l=e2_l, k_l=k_l, r_l=r_l, c_u=c_u, e1_u=e1_u, e2_u=e2_u, k_u=k_u, r_u=r_u,
                  l_ul=V.norm(DUAL, dUL), tie_inner=pts["tie_inner"], l_t=V.norm(DUAL, V.sub(T0, pts["tie_inner"])),
                  t_ax=t_ax, rho_t=rho_t, W0=W0, C0=V.axpy(m.radius, dn, W0),
                  local={"W": local(V.sub(W0, L0)), "S": local(V.sub(S0, L0)), "a": local(a0)})
    if d.has_damper:
        D0 = pts["damper_outer"]
        body = d.damper_outer_on
        if body == "upright":
            fields["damper"] = (body, local(V.sub(D0, L0)))
        else:
            c, e1, e2, k = (c_l, e1_l, e2_l, k_l) if body == "lca" else (c_u, e1_u, e2_u, k_u)
            r = V.sub(D0, c)
            fields["damper"] = (body, (V.dot(r, k), V.dot(r, e1), V.dot(r, e2)))
        fields["damper_chassis"] = pts["damper_chassis"]
    return dataclasses.replace(m, **fields)


def derivatives(pose: CornerPose, only: Sequence[tuple[str, int]] | None = None
                ) -> tuple[M.Metrics, dict[str, Array]]:
    """Every output of ``pose`` and its derivatives with respect to every hardpoint coordinate.

    Parameters
    ----------
    pose : CornerPose
        A solved pose (:func:`dws_nb.corner.solve.solve`), scalar or of shape ``S``.
    only : sequence of ``(point, axis index)``, optional
        Differentiate with respect to these coordinates only (the cost grows with their
        number): the optimiser's free coordinates.

    Returns
    -------
    metrics : Metrics
        The outputs (:func:`dws_nb.corner.metrics.compute`), with their NaN reasons.
    derivs : dict
        Output key -> array ``(n_points, 3) + S``: d(output)/d(coordinate) in the output's
        unit per mm, the points in :func:`coordinates` order, the axes x, y, z (ISO 8855),
        at fixed travel and rack; with ``only``, ``(len(only),) + S`` in its order.  NaN
        where the output is NaN.
    """
    d = pose.design
    m = model(d)
    met = M.compute(pose)
    names = coordinates(d)
    shape = pose.shape
    if only is None:
        n = 3 * len(names) + 1  # the coordinates, then theta
        pts = {name: seed(getattr(d, name), n, 3 * i, len(shape)) for i, name in enumerate(names)}
        out_shape = (len(names), 3)
    else:
        n = len(only) + 1
        pts = {name: tuple(float(c) for c in getattr(d, name)) for name in names}
        for j, (name, axis) in enumerate(only):
            p = list(pts[name])
            p[axis] = seed([p[axis]], n, j, len(shape))[0]
            pts[name] = tuple(p)
        out_shape = (len(only),)
    theta = np.asarray(pose.lca_angle_rad, dtype=np.float64)
    d_theta = np.zeros((n,) + shape)
    d_theta[-1] = 1.0
    keys = tuple(met.data)
    with np.errstate(divide="ignore", invalid="ignore"):
        dm = dual_model(m, pts)
        rack = np.asarray(pose.rack_mm, dtype=np.float64)
        k = _kinematics(DUAL, dm, Dual(theta, d_theta), rack, full=True)
        values, _ = M._values(DUAL, dm, k, keys)
        f = tangent(k["W"][2] - dm.W0[2])  # the travel definition's derivatives, (n,) + S
        dth = -f[:-1] / f[-1:]  # d theta / d p at fixed travel
        out = {}
        for key in keys:
            t = np.broadcast_to(tangent(values[key]), (n,) + shape)
            total = t[:-1] + t[-1:] * dth
            total = np.where(np.isnan(np.asarray(met[key])), np.nan, total)
            out[key] = total.reshape(out_shape + shape)
    return met, out
