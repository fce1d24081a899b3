"""What every classroom check returns (:class:`CheckResult`), and the shared answer parsing."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

# --------------------------------------------------------------------------------------
# The result every check returns
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CheckResult:
    """What a check says: ``ok``, a ``message`` (right or not, and why) and a ``hint``.

    ``bool(result)`` is ``ok``, so a teacher's notebook can ``assert check_...(answer)``.
    Printing it (or leaving it as a cell's last value) shows the message.
    """

    ok: bool
    message: str
    hint: str = ""

    def __bool__(self) -> bool:
        return self.ok

    def __str__(self) -> str:
        head = "RIGHT. " if self.ok else "NOT YET. "
        tail = f"\nHint: {self.hint}" if (self.hint and not self.ok) else ""
        return head + self.message + tail

    def __repr__(self) -> str:
        return str(self)


def _right(message: str) -> CheckResult:
    return CheckResult(True, message)


def _wrong(message: str, hint: str) -> CheckResult:
    return CheckResult(False, message, hint)


def _number(value: Any, name: str) -> tuple[float | None, CheckResult | None]:
    """A student's scalar answer as a float, or the result that says why it is not one."""
    if value is None or value is Ellipsis:
        return None, _wrong(f"no answer yet for {name}: replace the placeholder with your value.",
                            "compute it in the cell above, then run the check again.")
    try:
        x = float(np.asarray(value, dtype=np.float64))
    except (TypeError, ValueError):
        return None, _wrong(f"{name} must be a number, got {value!r}.", "give a plain float, e.g. 0.25.")
    if not math.isfinite(x):
        return None, _wrong(f"{name} is {x}, not a finite number.",
                            "NaN usually means the linkage did not assemble where you evaluated it: "
                            "check the status of your solve_paper results.")
    return x, None


def _interval(low: Any, high: Any) -> tuple[tuple[float, float] | None, CheckResult | None]:
    lo, bad = _number(low, "low")
    if bad is not None:
        return None, bad
    hi, bad = _number(high, "high")
    if bad is not None:
        return None, bad
    if lo > hi:
        return None, _wrong(f"your range starts at {lo:.4g} and ends at {hi:.4g}: low must not exceed high.",
                            "swap the two values.")
    return (lo, hi), None
