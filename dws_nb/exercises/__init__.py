"""Classroom exercises on the seed paper's model: tasks and the functions that check them.

Each exercise in ``notebooks/exercises/`` states a goal, lets the student compute or
tune something with :mod:`dws_nb`, and calls one ``check_*`` function here.  A check
takes the student's answer and returns a :class:`CheckResult`: ``ok``, a message that
says whether the answer is right and *why* (what the mechanism does there), and a hint
when it is not.  Checks never raise on a student's answer: a placeholder (``None``,
``...``), a wrong type or a NaN gives ``ok=False`` and says what was expected.

The reference answers are computed here from the exact solver (:func:`dws_nb.solve_paper`)
on the paper's frame and units (x lateral outboard, y longitudinal, z up; unit-less
lengths; radians), so they follow the model, not numbers typed into a notebook.

=========================  =========================================================
check                      the student gives
=========================  =========================================================
:func:`check_transform`    the 4x4 matrix ``ACUCA`` built by hand at :data:`TRANSFORM_TASK`
:func:`check_beta_range`   the interval of ``beta`` in which the Table 2 linkage assembles
:func:`check_tie_rod_range`  the interval of (positive) ``xRodout`` that closes the tie-rod loop
:func:`check_camber_gain`  d(camber)/d(beta) at two upper arm lengths (:data:`CAMBER_TASK`)
:func:`check_bump_steer`   the ``tzcr`` that minimises the steer spread (:data:`BUMP_STEER_TASK`)
:func:`check_sensitivity`  d(bump steer)/d(tie_inner z) of fs_front at +20 mm, and the
                           first-order move that cancels it (:data:`SENSITIVITY_TASK`, mm)
=========================  =========================================================

Pure functions of numpy, scipy, :mod:`dws_nb.paper` and (exercise 6, on a hardpoint design in
mm) :mod:`dws_nb.corner`; no UI imports.
"""

from .check import CheckResult
from .corner_tasks import SENSITIVITY_TASK, check_sensitivity
from .paper_tasks import (
    BETA_RANGE_TASK, BUMP_STEER_TASK, CAMBER_TASK, TIE_ROD_TASK, TRANSFORM_TASK, check_beta_range,
    check_bump_steer, check_camber_gain, check_tie_rod_range, check_transform, steer_spread, upright_camber,
    upright_steer,
)

__all__ = [
    "CheckResult",
    "TRANSFORM_TASK", "BETA_RANGE_TASK", "TIE_ROD_TASK", "CAMBER_TASK", "BUMP_STEER_TASK",
    "check_transform", "check_beta_range", "check_tie_rod_range", "check_camber_gain", "check_bump_steer",
    "upright_camber", "upright_steer", "steer_spread",
    "SENSITIVITY_TASK", "check_sensitivity",
]
