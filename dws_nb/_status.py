"""The status every solver reports per element: ok, infeasible or singular."""

from __future__ import annotations

import numpy as np

STATUS_OK, STATUS_INFEASIBLE, STATUS_SINGULAR = 0, 1, 2
STATUS_NAMES = np.array(["ok", "infeasible", "singular"])


class StatusMixin:
    """``shape``, ``status`` and ``ok`` from a result's ``status_code`` (int or array)."""

    status_code: object

    @property
    def shape(self) -> tuple[int, ...]:
        return np.shape(self.status_code)

    @property
    def status(self):
        """``"ok"``, ``"infeasible"`` or ``"singular"``: a str, or an array of str."""
        s = STATUS_NAMES[self.status_code]
        return str(s) if np.ndim(s) == 0 else s

    @property
    def ok(self):
        """True where the mechanism assembles (status ok or singular)."""
        return np.asarray(self.status_code) != STATUS_INFEASIBLE
