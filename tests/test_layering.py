"""The core never imports the UI stack (ipywidgets, pythreejs, IPython, voila)."""

import subprocess
import sys

CORE = ["dws_nb", "dws_nb.geometry", "dws_nb.paper", "dws_nb.design", "dws_nb.solver", "dws_nb.metrics",
        "dws_nb.sweep", "dws_nb.cli", "dws_nb.exercises"]


def test_core_imports_no_ui_libraries():
    code = (
        "import sys\n"
        + "".join(f"import {m}\n" for m in CORE)
        + "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
          "{'ipywidgets', 'pythreejs', 'IPython', 'voila', 'bqplot', 'traitlets'})\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
