"""Execute notebooks headless with nbclient, in the kernel of the Python running this code.

Shared by tests/test_exercises.py (imported) and tests/test_binder.py (run as a script with
a fresh venv's Python: ``python notebook_harness.py NOTEBOOK...``, which prints one JSON line
per notebook).  Needs only nbclient and nbformat, which voila brings along.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient

#: Seconds a single cell may run.
CELL_TIMEOUT = 180
_PROBE = "import sys as _dws_sys; print('DWS-KERNEL-PYTHON=' + _dws_sys.executable)"


def cell_text(cell) -> str:
    """Everything a code cell printed or displayed, as plain text."""
    parts = []
    for out in cell.get("outputs", []):
        if "text" in out:
            parts.append(out["text"])
        parts.append(out.get("data", {}).get("text/plain", ""))
    return "".join(parts)


def execute(path: Path) -> tuple[nbformat.NotebookNode, str]:
    """Run ``path`` top to bottom in its own directory (raises on any cell error).

    The kernel is the ``python3`` kernelspec, which jupyter_client launches with this
    process's interpreter; a probe cell appended in memory returns the kernel's
    ``sys.executable`` so a caller can check which Python really ran the notebook.
    """
    path = Path(path)
    nb = nbformat.read(path, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(_PROBE))
    client = NotebookClient(nb, timeout=CELL_TIMEOUT, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}})
    client.execute()
    probe = cell_text(nb.cells.pop())
    python = probe.split("DWS-KERNEL-PYTHON=", 1)[1].strip() if "DWS-KERNEL-PYTHON=" in probe else ""
    return nb, python


def main(paths: list[str]) -> int:
    status = 0
    for p in paths:
        t0 = time.monotonic()
        try:
            nb, python = execute(Path(p))
            row = {"notebook": p, "ok": True, "python": python, "seconds": round(time.monotonic() - t0, 2),
                   "outputs": [cell_text(c) for c in nb.cells if c.cell_type == "code"]}
        except Exception as exc:  # a script's boundary: report every notebook, then fail
            row = {"notebook": p, "ok": False, "error": f"{type(exc).__name__}: {exc}"[-4000:]}
            status = 1
        print(json.dumps(row), flush=True)
    return status


if __name__ == "__main__":
    os.environ.setdefault("PYDEVD_DISABLE_FILE_VALIDATION", "1")  # quiet debugpy in the kernel
    sys.exit(main(sys.argv[1:]))
