"""The Binder environment, as far as a machine without Docker can build it.

mybinder.org (repo2docker) installs ``binder/requirements.txt`` with pip on the Python of
``binder/runtime.txt``, then runs ``binder/postBuild`` from the repository root, then starts
a Jupyter server with Voila's extension.  Here: a fresh venv, the same two steps, then in
that venv every notebook executes headless and the server answers the two Binder links,
``/voila/render/notebooks/DWS_Explorer.ipynb`` (with a kernel that ran the explorer) and
``/lab``.
"""

import contextlib
import json
import os
import subprocess
import sys
import tomllib
import urllib.request
from pathlib import Path

import pytest

from app_harness import server_process

ROOT = Path(__file__).resolve().parent.parent
BINDER = ROOT / "binder"
EXPLORER = "notebooks/DWS_Explorer.ipynb"
NOTEBOOKS = [EXPLORER] + sorted(str(p.relative_to(ROOT)) for p in (ROOT / "notebooks" / "exercises").rglob("*.ipynb")
                                if ".ipynb_checkpoints" not in p.parts)
#: Seconds for pip to install the pinned set (about a minute with a warm cache).
INSTALL_TIMEOUT = 1200
#: Seconds for a server to answer the Voila page (it runs the notebook first).
PAGE_TIMEOUT = 180


def _pins() -> dict[str, str]:
    pins = {}
    for line in (BINDER / "requirements.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            pins[name.strip().lower().replace("_", "-")] = version.strip()
    return pins


def test_requirements_are_pinned_and_runtime_matches_numpy():
    pins = _pins()
    assert all(pins.values()), "every requirement is pinned with =="
    for name in ("numpy", "scipy", "ipywidgets", "pythreejs", "bqplot", "voila", "jupyterlab", "ipykernel"):
        assert name in pins, name
    assert (BINDER / "runtime.txt").read_text().strip() == "python-3.11"  # numpy 2.4 / scipy 1.17 need >= 3.11
    assert os.access(BINDER / "postBuild", os.X_OK), "repo2docker executes postBuild directly"


def test_the_app_extra_pins_what_binder_pins():
    # Binder needs a full pin set of its own; the `app` extra pins every package that ships
    # front-end files (the page's preload list is recorded against those exact files), so
    # the two must name the same versions where both pin a package.
    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]["app"]
    pinned = {}
    for req in extra:
        name, sep, version = req.partition("==")
        if sep:
            pinned[name.strip().lower().replace("_", "-")] = version.strip()
    assert len(pinned) >= 7, pinned  # the front-end packages and Voila, JupyterLab
    pins = _pins()
    assert {n: pins.get(n) for n in pinned} == pinned


@pytest.fixture(scope="module")
def binder_venv(tmp_path_factory):
    """A fresh venv built the way repo2docker builds the image: (python, env)."""
    venv = tmp_path_factory.mktemp("binder") / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=300)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    env.update(PATH=f"{venv / 'bin'}{os.pathsep}{env.get('PATH', '')}", VIRTUAL_ENV=str(venv),
               PYDEVD_DISABLE_FILE_VALIDATION="1")
    python = venv / "bin" / "python"
    subprocess.run([str(python), "-m", "pip", "install", "-q", "-r", str(BINDER / "requirements.txt")],
                   check=True, env=env, timeout=INSTALL_TIMEOUT)
    subprocess.run([str(BINDER / "postBuild")], cwd=ROOT, check=True, env=env, timeout=INSTALL_TIMEOUT)
    return python, env


def test_the_venv_holds_the_pinned_set_and_this_checkout(binder_venv):
    python, env = binder_venv
    code = ("import json, importlib.metadata as m, dws_nb\n"
            "print(json.dumps({'dws_nb': dws_nb.__file__, 'versions': {d.metadata['Name'].lower().replace('_', '-'):"
            " d.version for d in m.distributions()}}))")
    out = json.loads(subprocess.run([str(python), "-c", code], capture_output=True, text=True, check=True,
                                    env=env, cwd="/").stdout)
    assert Path(out["dws_nb"]).resolve() == (ROOT / "dws_nb" / "__init__.py").resolve()  # editable: this checkout
    for name, version in _pins().items():
        assert out["versions"].get(name) == version, name
    labext = subprocess.run([str(python), "-m", "jupyter", "labextension", "list"], capture_output=True, text=True,
                            env=env, check=True)
    listing = labext.stdout + labext.stderr
    for ext in ("jupyter-threejs", "bqplot", "@jupyter-widgets/jupyterlab-manager", "@voila-dashboards/jupyterlab-preview"):
        assert ext in listing, ext


def test_every_notebook_executes_in_the_binder_venv(binder_venv):
    python, env = binder_venv
    run = subprocess.run([str(python), str(ROOT / "tests" / "notebook_harness.py"), *NOTEBOOKS], cwd=ROOT,
                         capture_output=True, text=True, env=env, timeout=1200)
    rows = [json.loads(line) for line in run.stdout.splitlines() if line.startswith("{")]
    assert [r["notebook"] for r in rows] == NOTEBOOKS, run.stderr[-3000:]
    for r in rows:
        assert r["ok"], f"{r['notebook']}: {r.get('error')}"
        assert Path(r["python"]).parent == python.parent, r["python"]  # the venv's kernel ran it
        if "/solutions/" in r["notebook"]:
            assert any(o.startswith("RIGHT.") for o in r["outputs"]), r["notebook"]
    assert run.returncode == 0


@contextlib.contextmanager
def _jupyter_server(python: Path, env: dict, log_path: Path):
    """JupyterLab from the venv on a free loopback port, as Binder starts it (no token)."""
    command = lambda port: [  # noqa: E731
        str(python), "-m", "jupyter", "lab", "--no-browser", f"--port={port}", "--ServerApp.ip=127.0.0.1",
        "--ServerApp.token=", "--ServerApp.password=", "--ServerApp.allow_root=True",
        f"--ServerApp.root_dir={ROOT}"]  # no Voila extension_denylist: as an extension, voila 0.5.13
    # raises on it unless an allowlist is set too (500 on every page)
    with server_process(command, ROOT, log_path, env=env, timeout=90) as port:
        yield f"http://127.0.0.1:{port}"


def _get(url: str) -> tuple[int, str]:
    with urllib.request.urlopen(url, timeout=PAGE_TIMEOUT) as r:
        return r.status, r.read().decode("utf-8", "replace")


def test_both_binder_links_are_served_from_the_venv(binder_venv, tmp_path):
    python, env = binder_venv
    log = tmp_path / "jupyter.log"
    with _jupyter_server(python, env, log) as base:
        status, page = _get(f"{base}/voila/render/{EXPLORER}")  # the Voila link
        assert status == 200
        assert "application/vnd.jupyter.widget-view+json" in page  # the explorer's widget was displayed
        assert '"model_id"' in page and "Traceback" not in page
        assert '"kernelId"' in page  # Voila's kernel ran the notebook and stays for the page
        status, lab = _get(f"{base}/lab")  # the JupyterLab link
        assert status == 200 and "JupyterLab" in lab
        status, listing = _get(f"{base}/api/contents/notebooks/exercises")
        assert status == 200 and "01_homogeneous_transform.ipynb" in listing
    text = log.read_text()
    assert "Kernel started" in text, text[-3000:]
