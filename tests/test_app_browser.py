"""The app for real: Voila serving the notebook, headless Chromium driving it (and JupyterLab)."""

import contextlib
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

import pytest

from app_harness import ROOT, browser_page, open_app, scene_colour_counts, server_process, set_slider, voila_server

pytestmark = pytest.mark.browser
ARTIFACTS = ROOT / "artifacts"
#: Console lines that are expected and say nothing about our widgets: the icon font from
#: a CDN (offline here), lab-extension version notices, and bqplot's d3 laying out an
#: axis group before the figure has a height ("translate(580,undefined)", once at load;
#: the chart then draws normally, as the screenshots show).
HARMLESS = re.compile(r"ERR_NAME_NOT_RESOLVED|ERR_INTERNET_DISCONNECTED|Unsatisfied version|No satisfying version|"
                      r"Available versions|favicon|websocket_ping|DevTools|GPU stall|"
                      r"attribute transform: Trailing garbage, \".*undefined\)\"")
WIDGET_ERRORS = re.compile(r"Error displaying widget|Failed to load model class|Error setting state|"
                           r"Could not create a model|Traceback", re.I)


@pytest.fixture(scope="module")
def server():
    ARTIFACTS.mkdir(exist_ok=True)
    with voila_server(log_path=ARTIFACTS / "voila.log") as (url, log):
        yield url, log


def _readout(page):
    return page.locator(".dws-readout").inner_text()


def test_app_draws_the_linkage_and_follows_the_sliders(server):
    url, log = server
    with browser_page() as (page, console):
        load_s = open_app(page, url)
        page.wait_for_timeout(500)
        page.screenshot(path=str(ARTIFACTS / "app_baseline.png"), full_page=True)
        colours = scene_colour_counts(page)
        for c in ("red", "purple", "green", "black"):
            assert colours[c] > 150, colours  # the paper's colour code is on the canvas
        assert "solutions in the domain: 1" in _readout(page)
        assert "0.015781" in _readout(page)

        before = _readout(page)
        draws = page.evaluate("window.__dwsDraws")
        set_slider(page, "beta", -0.2)
        page.wait_for_function("(t) => document.querySelector('.dws-readout').innerText !== t", arg=before)
        assert "0.202716" in _readout(page)  # beta_cuc at beta = -0.2 (the solver's value)
        page.wait_for_function("(n) => window.__dwsDraws > n", arg=draws)
        moved = page.locator(".dws-scene canvas").first.screenshot()
        page.screenshot(path=str(ARTIFACTS / "app_beta_-0.2.png"), full_page=True)

        set_slider(page, "xRodout", 0.2)
        page.wait_for_function("document.querySelector('.dws-status').innerText.includes('INFEASIBLE')")
        status = page.locator(".dws-status").inner_text()
        assert "tie-rod loop" in status and "misses by" in status
        page.wait_for_timeout(300)
        page.screenshot(path=str(ARTIFACTS / "app_infeasible.png"), full_page=True)
        assert scene_colour_counts(page)["orange"] > 50  # the open joint is drawn
        broken = page.locator(".dws-scene canvas").first.screenshot()

        set_slider(page, "xRodout", 1.8)  # the page still answers the next change
        page.wait_for_function("document.querySelector('.dws-status').innerText.includes('OK')")
        page.wait_for_timeout(300)
        again = page.locator(".dws-scene canvas").first.screenshot()
        assert again != broken and again == moved  # the same parameters, the same picture

        body = page.locator("body").inner_text()
        assert not WIDGET_ERRORS.search(body)
        bad = [m for m in console if m.startswith(("error", "pageerror")) and not HARMLESS.search(m)]
        assert bad == [] and not [m for m in console if WIDGET_ERRORS.search(m)]
    server_log = Path(log).read_text()
    assert not WIDGET_ERRORS.search(server_log), server_log[-2000:]
    assert load_s < 60


def test_hardpoint_mode_in_the_browser(server):
    url, _ = server
    with browser_page() as (page, console):
        open_app(page, url)
        page.get_by_text("Hardpoints (mm)").click()
        page.wait_for_selector(".dws-mode-hardpoint .dws-scene canvas", timeout=60_000)
        page.wait_for_timeout(1000)
        readout = page.locator(".dws-mode-hardpoint .dws-readout")
        assert "camber_deg" in readout.inner_text() and "roll_center_z_mm" in readout.inner_text()
        colours = scene_colour_counts(page, ".dws-mode-hardpoint .dws-scene canvas")
        for c in ("red", "purple", "green", "black"):
            assert colours[c] > 100, colours
        before = readout.inner_text()
        set_slider(page, "travel_mm", 25, scope=".dws-mode-hardpoint")
        page.wait_for_function(
            "(t) => document.querySelector('.dws-mode-hardpoint .dws-readout').innerText !== t", arg=before)
        assert "travel 25 mm" in page.locator(".dws-mode-hardpoint .dws-status").inner_text()
        page.screenshot(path=str(ARTIFACTS / "app_hardpoints.png"), full_page=True)
        assert not WIDGET_ERRORS.search(page.locator("body").inner_text())
        bad = [m for m in console if m.startswith(("error", "pageerror")) and not HARMLESS.search(m)]
        assert bad == []


def test_a_blank_canvas_fails_the_pixel_check(server):
    """The colour check can fail: with WebGL off nothing of the linkage is drawn."""
    import app_harness
    url, _ = server
    flags = app_harness.CHROMIUM_FLAGS
    app_harness.CHROMIUM_FLAGS = [*flags, "--disable-webgl", "--disable-3d-apis"]
    try:
        with browser_page() as (page, _):
            page.goto(url, wait_until="domcontentloaded")
            page.wait_for_selector(".dws-status", timeout=60_000)
            page.wait_for_timeout(1500)
            canvas = page.locator(".dws-scene canvas")
            colours = scene_colour_counts(page) if canvas.count() else {"red": 0, "purple": 0}
            assert colours["red"] < 150 or colours["purple"] < 150
    finally:
        app_harness.CHROMIUM_FLAGS = flags


@contextlib.contextmanager
def _jupyterlab():
    """JupyterLab on a copy of the notebook, so nothing it saves touches the repository."""
    work = Path(tempfile.mkdtemp(prefix="dws-lab-"))
    (work / "notebooks").mkdir()
    shutil.copy(ROOT / "notebooks" / "DWS_Explorer.ipynb", work / "notebooks")
    command = lambda port: [  # noqa: E731
        sys.executable, "-m", "jupyterlab", "--no-browser", "--allow-root", f"--ServerApp.port={port}",
        "--ServerApp.ip=127.0.0.1", "--IdentityProvider.token=", "--ServerApp.password=",
        "--LabApp.news_url=", "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate"]
    try:
        with server_process(command, work, ARTIFACTS / "jupyterlab.log") as port:
            yield f"http://127.0.0.1:{port}/lab/tree/notebooks/DWS_Explorer.ipynb"
    finally:
        shutil.rmtree(work, ignore_errors=True)


def test_notebook_runs_in_jupyterlab_without_widget_errors():
    ARTIFACTS.mkdir(exist_ok=True)
    with _jupyterlab() as url, browser_page() as (page, console):
        page.goto(url, wait_until="domcontentloaded", timeout=90_000)
        page.wait_for_selector(".jp-Notebook .jp-Cell", timeout=90_000)
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and not page.locator(".dws-scene canvas").count():
            page.locator(".jp-Notebook .jp-Cell").first.click()
            page.keyboard.press("Shift+Enter")
            with contextlib.suppress(Exception):
                page.wait_for_selector(".dws-scene canvas", timeout=20_000)
        page.wait_for_function("window.__dwsDraws > 0", timeout=60_000)
        page.wait_for_timeout(1000)
        page.screenshot(path=str(ARTIFACTS / "jupyterlab.png"))
        assert not WIDGET_ERRORS.search(page.locator("body").inner_text())
        assert not [m for m in console if WIDGET_ERRORS.search(m)]
        colours = scene_colour_counts(page)
        assert colours["red"] > 100 and colours["purple"] > 100, colours
