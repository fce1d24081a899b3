"""Exercise 6, on a hardpoint design (mm): the sensitivity of bump steer to a hardpoint."""

from __future__ import annotations

from typing import Any, Mapping

from .check import CheckResult, _number, _right, _wrong

# --------------------------------------------------------------------------------------
# Exercise 6: sensitivity of bump steer to the tie rod's inner joint (hardpoint model, mm)
# --------------------------------------------------------------------------------------

#: The fs_front preset at ``travel_mm`` (rack 0): how fast does bump steer change per mm of
#: ``point``'s ``axis``, and how far must that coordinate move (first order) to cancel it?
SENSITIVITY_TASK: Mapping[str, Any] = {
    "preset": "fs_front", "travel_mm": 20.0, "output": "bump_steer_deg_per_mm", "point": "tie_inner",
    "axis": "z", "rel_tol": 0.02, "move_rel_tol": 0.05,
}


def _sensitivity_reference() -> dict[str, float]:
    """The exact derivative (dws_nb.sensitivity), the output's value, and toe's derivative (a slip)."""
    from ..corner.design import load_preset
    from ..corner.sensitivity import AXES, sensitivity

    t = SENSITIVITY_TASK
    d = load_preset(t["preset"])
    j = AXES.index(t["axis"])
    S = sensitivity(d, t["travel_mm"])
    return {"derivative": float(S[t["output"]][t["point"]][j]), "value": float(S.metrics[t["output"]]),
            "toe": float(S["toe_deg"][t["point"]][j])}


def _bump_steer_after(move_mm: float) -> float:
    """Bump steer at the task's travel, exactly, with the task's coordinate moved by ``move_mm``."""
    import dataclasses

    from ..corner.design import load_preset
    from ..corner.metrics import compute
    from ..corner.sensitivity import AXES
    from ..corner.solve import solve

    t = SENSITIVITY_TASK
    d = load_preset(t["preset"])
    p = getattr(d, t["point"]).copy()
    p[AXES.index(t["axis"])] += move_mm
    moved = dataclasses.replace(d, **{t["point"]: p})
    return float(compute(solve(moved, t["travel_mm"], 0.0))[t["output"]])


def check_sensitivity(derivative: Any, move_mm: Any) -> CheckResult:
    """Check d(bump steer)/d(tie_inner z) at fs_front's +20 mm ((deg/mm) per mm) and the
    first-order move of tie_inner z (mm) that cancels the bump steer there.

    The derivative is right within 2 % of the exact one (:func:`dws_nb.sensitivity`), the move
    within 5 % of -bump_steer / derivative.  The message names the usual slips: the sign, a
    difference divided by one step instead of two, toe instead of bump steer; and says how
    good the linear prediction is.
    """
    t = SENSITIVITY_TASK
    ref = _sensitivity_reference()
    g, bad = _number(derivative, "the derivative")
    if bad is not None:
        return bad
    exact = ref["derivative"]
    tol = t["rel_tol"] * abs(exact)
    where = f"{t['output']} at travel {t['travel_mm']:g} mm per mm of {t['point']} {t['axis']}"
    if abs(g - exact) > tol:
        if abs(g + exact) <= tol:
            return _wrong(f"your derivative {g:.5g} has the right size but the wrong sign.",
                          "(value with the point moved UP - value moved DOWN) / (2 h): + means raising it "
                          "raises the output.")
        if abs(g - 2 * exact) <= 2 * tol or abs(g - 0.5 * exact) <= tol:
            return _wrong(f"your derivative {g:.5g} is {g / exact:.2f} times the right one.",
                          "a central difference divides by the whole distance between the two points, 2 h.")
        if abs(g - ref["toe"]) <= t["rel_tol"] * abs(ref["toe"]):
            return _wrong(f"your {g:.5g} is the derivative of toe_deg, not of the bump steer.",
                          "difference the column bump_steer_deg_per_mm (deg of toe per mm of travel).")
        return _wrong(f"your derivative {g:.5g} is not {where} (it is off by {abs(g - exact):.2g}).",
                      "move only that coordinate, by +h and -h (h about 0.1 mm), re-solve at the same travel "
                      "and rack, and divide the change by 2 h; or read it from dws_nb.sensitivity.")
    m, bad = _number(move_mm, "the move")
    if bad is not None:
        return bad
    want = -ref["value"] / exact
    if abs(m - want) > t["move_rel_tol"] * abs(want):
        if abs(m + want) <= t["move_rel_tol"] * abs(want):
            return _wrong(f"your move {m:.4g} mm goes the wrong way: it doubles the bump steer instead of "
                          "cancelling it.", "the move is -(bump steer) / derivative.")
        return _wrong(f"your move {m:.4g} mm does not cancel the bump steer to first order.",
                      "to first order the output changes by derivative x move: solve value + derivative x "
                      "move = 0 for the move.")
    after = _bump_steer_after(m)
    return _right(
        f"the derivative is {exact:.5f} (deg/mm) per mm (yours {g:.5f}) and the first-order move is "
        f"{want:.3f} mm (yours {m:.3f}). Re-solved exactly with your move the bump steer at {t['travel_mm']:g} mm "
        f"goes from {ref['value']:.5f} to {after:.6f} deg/mm: the linear prediction removes "
        f"{100 * (1 - abs(after) / abs(ref['value'])):.1f} % of it, and the rest is the curvature of the "
        "derivative itself. The derivative is negative: raising the rack end of the tie rod reduces the toe-in per "
        "mm of bump here, so with the bump steer positive (toe-in in bump) the move is up. One pose is not a "
        "curve: the same move changes the bump steer elsewhere too, and dws_nb.optimize balances the whole "
        "travel range.")
