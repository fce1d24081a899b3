"""Numbers as a student reads them: fixed decimals per unit, no ``-0.000``, no ``1e-15``."""

from __future__ import annotations

import math

#: Decimals shown per unit.  A value is rounded to these before printing, so round-off
#: noise (``-6.4e-15 deg``) shows as ``0.000`` and never as ``-0.000``.
DECIMALS = {"deg": 3, "mm": 2, "units": 4, "rad": 6, "%": 1, "deg/mm": 4, "-": 4, "N/mm": 2, "deg/deg": 4}
#: What a value that is not finite shows (an undefined output, a missing solution).
UNDEFINED = "—"


def fmt(value: float, unit: str) -> str:
    """``value`` with the decimals of ``unit`` (:data:`DECIMALS`), ``-0`` shown as ``0``.

    Raises ``ValueError`` for a unit without a rule, so a new unit is a decision, not a
    silent default.
    """
    if unit not in DECIMALS:
        raise ValueError(f"unit must be one of {', '.join(DECIMALS)}, got {unit!r}")
    v = float(value)
    if not math.isfinite(v):
        return UNDEFINED
    d = DECIMALS[unit]
    return f"{round(v, d) + 0.0:.{d}f}"  # + 0.0 turns the -0.0 of a rounded -1e-15 into 0.0
