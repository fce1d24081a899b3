"""The paper's model as hardpoints: a paper pose mapped to a corner design in mm.

The axis map of CONVENTIONS.md (x_iso = -y_paper, y_iso = x_paper, z_iso = z_paper) and
the scale :data:`PAPER_UNIT_MM` (1 paper unit = 100 mm, see docs/PRESETS.md).  The paper
has no wheel; the ``paper_baseline`` preset's is carried rigidly by the upright.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .design import POINT_NAMES, Design, load_preset
from .metrics import steering_axis

Array = NDArray[np.float64]

__all__ = ["PAPER_UNIT_MM", "PAPER_POINT_MAP", "paper_to_iso", "hardpoints_from_paper", "design_from_paper",
           "steering_axis_from_paper"]

#: The length of one of the paper's unit-less "units", in mm, for the paper baseline
#: preset and :func:`hardpoints_from_paper` (see docs/PRESETS.md).
PAPER_UNIT_MM = 100.0

#: Paper point -> hardpoint.  The upright's real lower joint is ``UprightL`` (carried by
#: the lower arm; it equals ``LCAout`` in Table 2), its upper one ``UprightU`` (= ``UCAout``
#: when the loop closes), the steering arm's ``UprightS`` (= ``Rodout``).
PAPER_POINT_MAP: Mapping[str, str] = {
    "uca_front": "UCAinF", "uca_rear": "UCAinR", "uca_outer": "UprightU",
    "lca_front": "LCAinF", "lca_rear": "LCAinR", "lca_outer": "UprightL",
    "tie_inner": "Rodin", "tie_outer": "UprightS",
}


def paper_to_iso(points_paper: ArrayLike, scale_mm: float = PAPER_UNIT_MM) -> Array:
    """Paper axes and units ``(..., 3)`` -> ISO 8855 mm: ``(-y, x, z) * scale_mm``."""
    p = np.asarray(points_paper, dtype=np.float64)
    if p.ndim == 0 or p.shape[-1] != 3:
        raise ValueError(f"points_paper must have shape (..., 3), got {p.shape}")
    return np.stack([-p[..., 1], p[..., 0], p[..., 2]], axis=-1) * scale_mm


def _triad(L: Array, U: Array, S: Array) -> Array:
    """The upright's frame ``(..., 3, 3)`` (rows e, g, h) from its three joints."""
    e = U - L
    e = e / np.linalg.norm(e, axis=-1, keepdims=True)
    q = S - L
    q = q - np.sum(q * e, axis=-1, keepdims=True) * e
    g = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.stack([e, g, np.cross(e, g)], axis=-2)


def hardpoints_from_paper(result, *, scale_mm: float = PAPER_UNIT_MM, wheel_from: Design | None = None
                          ) -> dict[str, Array]:
    """The hardpoints (ISO 8855, mm) of a paper-model pose, scalar or array result.

    ``result`` is a :func:`dws_nb.solve_paper` result (or its ``points`` mapping).  Points
    map by :data:`PAPER_POINT_MAP` and :func:`paper_to_iso`; the wheel, which the paper does
    not have, is ``wheel_from``'s (default: the ``paper_baseline`` preset) carried rigidly
    by the upright frame of (UprightL, UprightU, UprightS).  Returns name -> ``S + (3,)``;
    NaN where the pose did not assemble.
    """
    pts = result.points if hasattr(result, "points") else result
    out = {h: paper_to_iso(pts[p], scale_mm) for h, p in PAPER_POINT_MAP.items()}
    ref = load_preset("paper_baseline") if wheel_from is None else wheel_from
    F0 = _triad(ref.lca_outer, ref.uca_outer, ref.tie_outer)
    F = _triad(out["lca_outer"], out["uca_outer"], out["tie_outer"])
    for name in ("wheel_center", "spindle_point"):
        local = F0 @ (getattr(ref, name) - ref.lca_outer)  # (3,) in the triad
        out[name] = out["lca_outer"] + np.einsum("...ij,i->...j", F, local)
    return out


def design_from_paper(result, *, scale_mm: float = PAPER_UNIT_MM, name: str | None = None,
                      wheel_from: Design | None = None) -> Design:
    """A :class:`Design` at a (scalar, assembled) paper-model pose; see :func:`hardpoints_from_paper`.

    The tyre radius (and damper, vehicle: none) come from ``wheel_from`` (default the
    ``paper_baseline`` preset).  Raises ``ValueError`` if the pose did not assemble.
    """
    status = getattr(result, "status", "ok")
    if not isinstance(status, str):
        raise ValueError("design_from_paper needs a scalar paper result; use hardpoints_from_paper for arrays")
    if status == "infeasible":
        raise ValueError(f"the paper pose did not assemble: {getattr(result, 'message', '')}")
    ref = load_preset("paper_baseline") if wheel_from is None else wheel_from
    hp = hardpoints_from_paper(result, scale_mm=scale_mm, wheel_from=ref)
    return Design(name=ref.name if name is None else name, corner="front-left", loaded_radius=ref.loaded_radius,
                  **{k: hp[k] for k in POINT_NAMES})

def steering_axis_from_paper(result) -> dict[str, Array]:
    """Caster and KPI (deg) of a paper-model pose (:func:`dws_nb.solve_paper` result,
    scalar or array), after the axis map of CONVENTIONS.md; NaN where it did not assemble."""
    hp = hardpoints_from_paper(result)
    return steering_axis(hp["lca_outer"], hp["uca_outer"], 1.0)
