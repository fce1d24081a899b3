"""The app for real: ``dws-nb serve`` (Voila) and JupyterLab, driven by headless Chromium.

One server and one page serve most tests (module fixtures, in file order); the page is
watched over the whole session for kernel ``error`` replies on its websockets and for any
request to a non-loopback address (:class:`app_harness.Watch`), and the last test of the
session checks both lists are empty.  ``test_the_watch_catches_...`` shows the watch fails
on the very bug it is for (a pythreejs ``rotation``) and on Voila's stock page (CDN font).
"""

import contextlib
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

import pytest

import app_harness
import dws_nb
from dws_nb.corner import design as D
from app_harness import (FLOOR_RGB, LAB_SIZES, PAPER_SCOPE, ROOT, VOILA_SIZES, Watch, browser, browser_page,
                         drag_slider, fresh_solve_mismatch, layout_problems, open_app, open_sections, pixel_stats,
                         playwright_session, random_key_moves, scene_colour_counts, server_process, set_slider,
                         settle_ms, slider_values,
                         voila_server, wait_for_pool)

pytestmark = pytest.mark.browser
ARTIFACTS = ROOT / "artifacts"
HP_SCOPE = ".dws-mode-hardpoint"
#: Console lines that are expected and say nothing about our widgets: lab-extension version
#: notices, and bqplot's d3 laying out an axis group before the figure has a height
#: ("translate(580,undefined)", at load; the chart then draws normally, as the screenshots show),
#: and a chart built inside a hidden panel tab (the sensitivity tornado, the optimiser's cost plot)
#: laid out at zero size: its plot area is minus its margins wide ("-170") until the tab is shown.
HARMLESS = re.compile(r"Unsatisfied version|No satisfying version|Available versions|favicon|websocket_ping|"
                      r"DevTools|GPU stall|attribute transform: Trailing garbage, \".*undefined\)\"|"
                      r"<rect> attribute (width|height): A negative value is not valid")
WIDGET_ERRORS = re.compile(r"Error displaying widget|Failed to load model class|Error setting state|"
                           r"Could not create a model|Traceback", re.I)
BAD_UPLOAD = b'{"name": "x", "units": "inch"}'


@pytest.fixture(scope="module")
def server():
    ARTIFACTS.mkdir(exist_ok=True)
    with voila_server(log_path=ARTIFACTS / "voila.log") as (url, log):
        wait_for_pool(log)
        yield url, log


@pytest.fixture(scope="module")
def pw():
    with playwright_session() as p:
        yield p


@pytest.fixture(scope="module")
def context(pw):
    with browser(1440, 900, pw=pw) as ctx:
        yield ctx


@pytest.fixture(scope="module")
def app(server, context):
    """One page of the app for the module's tests: ``(page, watch)``."""
    page = context.new_page()
    watch = Watch(page)
    open_app(page, server[0])
    page.wait_for_timeout(500)
    yield page, watch
    page.close()


def _text(page, selector):
    return page.locator(selector).first.inner_text()


def _wait_text(page, selector, needle, timeout=20_000):
    page.wait_for_function("([s, t]) => document.querySelector(s) && document.querySelector(s).innerText.includes(t)",
                           arg=[selector, needle], timeout=timeout)


def _tab(page, title):
    page.locator(".lm-TabBar-tabLabel", has_text=title).first.click()


def _reset_paper(page):
    _tab(page, "Paper model")
    before = _text(page, f"{PAPER_SCOPE} .dws-readout")
    page.locator(f"{PAPER_SCOPE} .dws-reset").click()
    with contextlib.suppress(Exception):
        page.wait_for_function("(t) => document.querySelector('.dws-mode-paper .dws-readout').innerText !== t",
                               arg=before, timeout=3000)
    settle_ms(page, quiet_ms=400)


def _assert_matches_a_fresh_solve(page):
    """The readout equals a fresh solve of the parameters the sliders show."""
    assert fresh_solve_mismatch(page) == ""


# ---- drawing and following -----------------------------------------------------------------

def test_app_draws_the_linkage_and_follows_the_sliders(app):
    page, _ = app
    page.set_viewport_size({"width": 1440, "height": 900})
    colours = scene_colour_counts(page, f"{PAPER_SCOPE} .dws-scene canvas")
    for c in ("red", "purple", "green", "black"):
        assert colours[c] > 150, colours  # the paper's colour code is on the canvas
    readout = f"{PAPER_SCOPE} .dws-readout"
    assert "solutions in the domain: 1" in _text(page, readout) and "0.015781" in _text(page, readout)
    # a fresh page says what the neutral rule picked, not "closest to the previous solution"
    first = _text(page, f"{PAPER_SCOPE} .dws-status")
    assert "neutral" in first and "previous" not in first
    draws = page.evaluate("window.__dwsDraws")
    set_slider(page, "beta", -0.2, PAPER_SCOPE)
    _wait_text(page, readout, "0.202716")  # beta_cuc at beta = -0.2 (the solver's value)
    page.wait_for_function("(n) => window.__dwsDraws > n", arg=draws)
    page.wait_for_timeout(300)
    moved = page.locator(f"{PAPER_SCOPE} .dws-scene canvas").first.screenshot()

    set_slider(page, "xRodout", 0.2, PAPER_SCOPE)
    _wait_text(page, f"{PAPER_SCOPE} .dws-status", "INFEASIBLE")
    status = _text(page, f"{PAPER_SCOPE} .dws-status")
    assert "tie-rod loop" in status and "misses by" in status
    page.wait_for_timeout(300)
    assert scene_colour_counts(page, f"{PAPER_SCOPE} .dws-scene canvas")["orange"] > 50  # the open joint is drawn
    set_slider(page, "xRodout", 1.8, PAPER_SCOPE)  # the page still answers the next change
    _wait_text(page, f"{PAPER_SCOPE} .dws-status", "OK")
    page.wait_for_timeout(300)
    assert page.locator(f"{PAPER_SCOPE} .dws-scene canvas").first.screenshot() == moved  # same parameters, same picture
    # orbit and zoom with the mouse: the camera syncs back to the kernel (no error, checked at the end)
    b = page.locator(f"{PAPER_SCOPE} .dws-scene canvas").first.bounding_box()
    x, y = b["x"] + b["width"] / 2, b["y"] + b["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    for k in range(20):
        page.mouse.move(x + 5 * k, y + 2 * k)
    page.mouse.up()
    page.mouse.wheel(0, 200)
    page.locator(f"{PAPER_SCOPE} .dws-views button").filter(has_text="3D").click()
    _reset_paper(page)


def test_the_floor_is_a_floor(app):
    """Front view: the floor is a band below the linkage, not a wall of lines facing the
    camera; top view: it fills the picture."""
    page, _ = app
    _tab(page, "Paper model")
    views = page.locator(f"{PAPER_SCOPE} .dws-views button")
    canvas = f"{PAPER_SCOPE} .dws-scene canvas"
    views.filter(has_text="front").click()
    page.wait_for_timeout(500)
    front = pixel_stats(page, canvas, {"floor": FLOOR_RGB}, tol=22)["floor"]
    page.screenshot(path=str(ARTIFACTS / "floor_front.png"))
    views.filter(has_text="top").click()
    page.wait_for_timeout(500)
    top = pixel_stats(page, canvas, {"floor": FLOOR_RGB}, tol=22)["floor"]
    views.filter(has_text="3D").click()
    assert front["count"] > 200 and top["count"] > 1000, (front, top)
    assert front["top"] > 0.5 and front["rows"] < 0.45, front  # a band in the lower part: a floor seen from its side
    assert top["bottom"] - top["top"] > 0.7, top  # seen from above it fills the view


# ---- layout at every size ------------------------------------------------------------------

def _check_sizes(page, scope, label, sizes=VOILA_SIZES, where="voila"):
    problems = {}
    for w, h in sizes:
        page.set_viewport_size({"width": w, "height": h})
        page.wait_for_timeout(250)
        bad = layout_problems(page, scope)
        if bad:
            problems[(w, h)] = bad[:4]
        page.evaluate("() => { window.scrollTo(0, 0); for (const e of document.querySelectorAll('*')) "
                      "if (e.scrollTop) e.scrollTop = 0; }")
        page.screenshot(path=str(ARTIFACTS / f"{where}_{w}x{h}_{label}.png"))
    return problems


def _upload(page, scope, name, payload: bytes):
    """Upload a file as a user does: the button opens the file chooser."""
    with page.expect_file_chooser() as chooser:
        page.locator(f"{scope} .dws-upload").first.click()
    chooser.value.set_files(files=[{"name": name, "mimeType": "application/json", "buffer": payload}])


def _reject_an_upload(page, scope=HP_SCOPE):
    _upload(page, scope, "broken.json", BAD_UPLOAD)
    _wait_text(page, f"{scope} .dws-status", "was not loaded")
    page.locator(f"{scope} .dws-status summary").click()  # the full list, on demand


def test_layout_fits_every_screen_in_voila(app):
    """Every slider's value box visible and its track >= 200 px; controls, scene, readout and
    curves never overlap; with a long infeasible message and with a rejected upload."""
    page, _ = app
    _tab(page, "Paper model")
    open_sections(page, PAPER_SCOPE)
    problems = {"paper": _check_sizes(page, PAPER_SCOPE, "paper")}
    set_slider(page, "xRodout", 0.2, PAPER_SCOPE)
    _wait_text(page, f"{PAPER_SCOPE} .dws-status", "INFEASIBLE")
    problems["paper infeasible"] = _check_sizes(page, PAPER_SCOPE, "paper_infeasible")
    _reset_paper(page)
    _tab(page, "Hardpoints (mm)")
    page.wait_for_selector(f"{HP_SCOPE} .dws-scene canvas", timeout=60_000)
    page.wait_for_timeout(800)
    problems["hardpoints"] = _check_sizes(page, HP_SCOPE, "hardpoints")
    _reject_an_upload(page)
    problems["hardpoints rejected upload"] = _check_sizes(page, HP_SCOPE, "hardpoints_rejected")
    assert "units: must be 'mm'" in _text(page, f"{HP_SCOPE} .dws-status")  # the full list, shown on demand
    page.set_viewport_size({"width": 1440, "height": 900})
    assert not any(problems.values()), problems


# ---- animation, drag, soak ------------------------------------------------------------------

def test_play_runs_beta_through_its_range_and_stops(app):
    page, _ = app
    _tab(page, "Paper model")
    play = f"{PAPER_SCOPE} .dws-play-beta"
    page.locator(f"{play} select").select_option("4x")
    buttons = page.locator(f"{play} .widget-play button")
    buttons.nth(1).click()  # stop: back to the start of the range
    _wait_text(page, f"{PAPER_SCOPE} .dws-slider-beta .widget-readout", "3.140")  # −3.140
    buttons.nth(0).click()  # play
    seen = []
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        v = slider_values(page)["beta"]
        if not seen or v != seen[-1]:
            seen.append(v)
        if v >= 3.14:
            break
        page.wait_for_timeout(40)
    page.wait_for_timeout(800)
    assert slider_values(page)["beta"] == pytest.approx(3.14), seen  # stopped at the end (no loop)
    assert len(seen) > 10 and seen[0] < -3.0 and all(b > a for a, b in zip(seen, seen[1:])), seen
    _assert_matches_a_fresh_solve(page)
    _reset_paper(page)


def test_a_drag_ends_at_a_fresh_solve(app):
    page, _ = app
    _tab(page, "Paper model")
    drag_slider(page, "beta", 60)
    settle_ms(page)
    assert slider_values(page)["beta"] != pytest.approx(-0.4)
    _assert_matches_a_fresh_solve(page)
    _reset_paper(page)


def test_a_random_soak_ends_responsive_and_consistent(app):
    page, _ = app
    _tab(page, "Paper model")
    random_key_moves(page, 200, seed=8)
    settle_ms(page)
    _assert_matches_a_fresh_solve(page)
    before = _text(page, f"{PAPER_SCOPE} .dws-readout")
    t0 = time.monotonic()
    _reset_paper(page)
    assert _text(page, f"{PAPER_SCOPE} .dws-readout") != before or "0.015781" in before
    assert time.monotonic() - t0 < 10
    _assert_matches_a_fresh_solve(page)


# ---- hardpoint tab ---------------------------------------------------------------------------

def test_hardpoint_mode_in_the_browser(app):
    page, _ = app
    page.set_viewport_size({"width": 1440, "height": 900})
    _tab(page, "Hardpoints (mm)")
    page.wait_for_selector(f"{HP_SCOPE} .dws-scene canvas", timeout=60_000)
    readout, status, canvas = f"{HP_SCOPE} .dws-readout", f"{HP_SCOPE} .dws-status", f"{HP_SCOPE} .dws-scene canvas"
    assert "camber_deg" in _text(page, readout) and "roll_center_z_mm" in _text(page, readout)
    colours = scene_colour_counts(page, canvas)
    for c in ("red", "purple", "green", "black"):
        assert colours[c] > 100, colours
    set_slider(page, "travel_mm", 25, HP_SCOPE)
    _wait_text(page, status, "travel 25 mm")
    # another preset: the camera is fitted again, the upper arm (red) stays in the picture
    page.locator(f"{HP_SCOPE} .dws-preset select").select_option("car_sla_front")
    _wait_text(page, status, "Loaded preset car_sla_front")
    page.wait_for_timeout(600)
    assert scene_colour_counts(page, canvas)["red"] > 100
    for toggle in ("dws-show-axis", "dws-show-ic", "dws-show-rc", "dws-pin"):
        page.locator(f"{HP_SCOPE} .{toggle}").first.click()
    set_slider(page, "travel_mm", -20, HP_SCOPE)
    _wait_text(page, status, "travel -20 mm")
    page.wait_for_timeout(600)
    page.screenshot(path=str(ARTIFACTS / "hardpoints_overlays_pinned.png"))
    # a good upload: the selector shows its name
    data = D.design_json(dws_nb.load_preset("fs_front")).replace('"name": "', '"name": "my car ', 1)
    _upload(page, HP_SCOPE, "car.json", data.encode())
    _wait_text(page, status, "Loaded car.json")
    selector = page.locator(f"{HP_SCOPE} .dws-preset select")
    selected = selector.evaluate("s => s.options[s.selectedIndex].text").replace("\xa0", " ")
    assert selected.startswith("my car") and selected.endswith("(uploaded)")
    # play the travel to its end
    play = f"{HP_SCOPE} .dws-play-travel_mm"
    page.locator(f"{play} select").select_option("4x")
    page.locator(f"{play} .widget-play button").nth(0).click()
    _wait_text(page, f"{HP_SCOPE} .dws-slider-travel_mm .widget-readout", "80.0", timeout=60_000)
    _wait_text(page, status, "travel 80 mm")
    for toggle in ("dws-show-axis", "dws-show-ic", "dws-show-rc", "dws-pin"):
        page.locator(f"{HP_SCOPE} .{toggle}").first.click()


# ---- hardpoint tab: sensitivity and optimise panels; the axle tab ---------------------------

def _panel(page, scope, title):
    """Open the analysis panel ``title`` of a mode (its tab strip under the view)."""
    page.locator(f"{scope} .dws-panels .lm-TabBar-tabLabel", has_text=title).first.click()


def _bars(page, scope):
    """The tornado's bars as drawn: one SVG rect per bar, with its size in px."""
    return page.evaluate("""(s) => [...document.querySelectorAll(s + ' .dws-tornado rect.bar')].map(
        r => { const b = r.getBoundingClientRect(); return {w: b.width, h: b.height}; })""", scope)


def _wait_bars(page, scope, n):
    page.wait_for_function("([s, n]) => [...document.querySelectorAll(s + ' .dws-tornado rect.bar')].filter("
                           "r => r.getBoundingClientRect().height > 0).length === n", arg=[scope, n], timeout=20_000)


def test_the_tornado_renders_and_a_click_selects_the_coordinate(app):
    from dws_nb.ui.tornado import BARS  # noqa: PLC0415

    page, _ = app
    page.set_viewport_size({"width": 1280, "height": 800})
    _tab(page, "Hardpoints (mm)")
    page.wait_for_selector(f"{HP_SCOPE} .dws-scene canvas", timeout=60_000)
    preset = page.locator(f"{HP_SCOPE} .dws-preset select")
    if preset.input_value() != "fs_front":  # after the tests above: another preset or an upload
        preset.select_option("fs_front")
        _wait_text(page, f"{HP_SCOPE} .dws-status", "Loaded preset fs_front")
    set_slider(page, "travel_mm", 20, HP_SCOPE)
    _wait_text(page, f"{HP_SCOPE} .dws-status", "travel 20 mm")
    _panel(page, HP_SCOPE, "Sensitivity")
    _wait_text(page, f"{HP_SCOPE} .dws-tornado-note", "travel 20 mm")  # recomputed when opened
    _wait_bars(page, HP_SCOPE, BARS)
    bars = _bars(page, HP_SCOPE)
    assert all(b["w"] > 0 and b["h"] > 2 for b in bars), bars
    note = _text(page, f"{HP_SCOPE} .dws-tornado-note")
    assert "bump_steer_deg_per_mm" in note and "travel 20 mm" in note
    rows = dws_nb.sensitivity(dws_nb.load_preset("fs_front"), 20.0, 0.0).ranked("bump_steer_deg_per_mm", (), BARS)
    assert max(bars, key=lambda b: b["w"]) == bars[0]  # the largest effect first
    select = page.locator(f"{HP_SCOPE} .dws-nudge-point select")  # the nudge editor's point
    k = next(i for i, (p, _, _) in enumerate(rows) if p != select.input_value())
    point, axis, _ = rows[k]
    page.locator(f"{HP_SCOPE} .dws-tornado rect.bar").nth(k).click()
    page.wait_for_function("([s, p]) => document.querySelector(s + ' .dws-nudge-point select').value === p",
                           arg=[HP_SCOPE, point], timeout=10_000)
    page.wait_for_selector(f"{HP_SCOPE} .dws-nudge-{axis}.dws-nudge-selected", timeout=10_000)
    assert page.locator(f"{HP_SCOPE} .dws-nudge-selected").count() == 1
    assert f"selected: {point} {axis}" in _text(page, f"{HP_SCOPE} .dws-nudge-title")
    want = getattr(dws_nb.load_preset("fs_front"), point)["xyz".index(axis)]
    shown = float(page.locator(f"{HP_SCOPE} .dws-nudge-{axis} input").input_value())
    assert shown == pytest.approx(want)
    page.mouse.move(5, 5)  # no tooltip over the chart
    page.evaluate("() => { window.scrollTo(0, 0); for (const e of document.querySelectorAll('*')) "
                  "if (e.scrollTop) e.scrollTop = 0; }")
    page.wait_for_timeout(300)
    page.screenshot(path=str(ARTIFACTS / "hardpoints_sensitivity_top_1280x800.png"))
    page.locator(f"{HP_SCOPE} .dws-tornado").first.scroll_into_view_if_needed()
    page.wait_for_timeout(300)
    page.screenshot(path=str(ARTIFACTS / "hardpoints_sensitivity_1280x800.png"))


def _progress(page):
    """The optimiser's progress bar as drawn: its filled fraction (0..1)."""
    return page.evaluate("""() => { const b = document.querySelector('.dws-optimise-progress .progress-bar');
        return b ? parseFloat(b.style.width || b.style.height || '0') / 100 : -1; }""")


def test_an_optimisation_shows_progress_can_be_cancelled_and_the_page_answers_during_it(app):
    page, _ = app
    page.set_viewport_size({"width": 1440, "height": 900})
    _tab(page, "Hardpoints (mm)")
    _panel(page, HP_SCOPE, "Optimise")
    page.wait_for_selector(f"{HP_SCOPE} .dws-optimise-run", timeout=20_000)
    # a long problem: bump steer and camber both zero over the whole travel, twelve coordinates free
    page.locator(f"{HP_SCOPE} .dws-optimise-add").click()
    page.wait_for_function("(s) => document.querySelectorAll(s + ' .dws-target-output').length === 2",
                           arg=HP_SCOPE, timeout=10_000)
    page.locator(f"{HP_SCOPE} .dws-target-output select").nth(1).select_option("camber_deg")
    for k in range(2):
        box = page.locator(f"{HP_SCOPE} .dws-target-travel input").nth(k)
        box.fill("-70:70:0.1")
        box.press("Enter")
    for p in ("tie_inner", "tie_outer", "uca_outer", "lca_outer"):
        for a in "xyz":
            page.locator(f"{HP_SCOPE} .dws-free-{p}-{a}").click()
    page.wait_for_function("(s) => document.querySelectorAll(s + ' .dws-free-lca_outer-z.mod-active').length",
                           arg=HP_SCOPE, timeout=10_000)
    readout = f"{HP_SCOPE} .dws-readout"
    page.locator(f"{HP_SCOPE} .dws-optimise-run").click()
    page.wait_for_function("() => { const b = document.querySelector('.dws-optimise-progress .progress-bar');"
                           " return b && parseFloat(b.style.width) > 0; }", timeout=30_000)
    first = _progress(page)
    # the page answers a slider during the run: the outputs table follows the travel
    before = _text(page, readout)
    set_slider(page, "travel_mm", -15, HP_SCOPE)
    page.wait_for_function("([s, t]) => document.querySelector(s).innerText !== t", arg=[readout, before],
                           timeout=10_000)
    _wait_text(page, f"{HP_SCOPE} .dws-status", "travel -15 mm")
    assert not page.locator(f"{HP_SCOPE} .dws-optimise-cancel").is_disabled()  # still running
    page.wait_for_function("(v) => { const b = document.querySelector('.dws-optimise-progress .progress-bar');"
                           " return parseFloat(b.style.width) / 100 > v; }", arg=first, timeout=30_000)
    assert page.locator(f"{HP_SCOPE} .dws-optimise-cost path.line").count() >= 1
    page.locator(f"{HP_SCOPE} .dws-optimise-cancel").click()
    _wait_text(page, f"{HP_SCOPE} .dws-optimise-status", "cancelled", timeout=30_000)
    assert not page.locator(f"{HP_SCOPE} .dws-optimise-apply").is_disabled()
    page.locator(f"{HP_SCOPE} .dws-optimise-discard").click()
    _wait_text(page, f"{HP_SCOPE} .dws-optimise-status", "unchanged")
    _panel(page, HP_SCOPE, "Curves")


AXLE_SCOPE = ".dws-mode-axle"


def test_the_axle_tab_draws_follows_the_roll_and_fits_the_screens(app):
    from dws_nb.axle.model import load_axle_preset  # noqa: PLC0415

    page, _ = app
    page.set_viewport_size({"width": 1280, "height": 800})
    _tab(page, "Axle")
    canvas = f"{AXLE_SCOPE} .dws-scene canvas"
    page.wait_for_selector(canvas, timeout=60_000)
    page.wait_for_timeout(800)
    colours = pixel_stats(page, canvas, {**{k: v for k, v in app_harness.LINK_COLOURS.items() if k != "orange"},
                                         "floor": FLOOR_RGB}, tol=30)
    for c in ("red", "purple", "green", "black", "floor"):
        assert colours[c]["count"] > 100, colours
    rc = f"{AXLE_SCOPE} .dws-roll_center_y_mm"
    assert abs(float(_text(page, rc))) < 1e-6  # a symmetric axle at zero roll: on the centreline
    drawn = page.locator(canvas).first.screenshot()
    set_slider(page, "roll_deg", 2, AXLE_SCOPE)
    _wait_text(page, f"{AXLE_SCOPE} .dws-status", "roll 2 deg")
    want = dws_nb.axle_sweep(load_axle_preset("fs_front_axle"), 0.0, 2.0, 0.0)["roll_center_y_mm"][0]
    assert float(_text(page, rc)) == pytest.approx(want, abs=0.006) and abs(want) > 20
    page.wait_for_timeout(400)
    assert page.locator(canvas).first.screenshot() != drawn  # the drawing rolled too
    page.screenshot(path=str(ARTIFACTS / "axle_1280x800.png"))
    problems = _check_sizes(page, AXLE_SCOPE, "axle", sizes=((1024, 768), (1280, 800), (1920, 1080)))
    assert not problems, problems
    set_slider(page, "roll_deg", 0, AXLE_SCOPE)
    _wait_text(page, f"{AXLE_SCOPE} .dws-status", "roll 0 deg")
    page.set_viewport_size({"width": 1440, "height": 900})


def test_no_kernel_error_no_console_error_and_nothing_from_the_internet(app, server):
    """Over the whole session of the module's page (run last among the Voila tests)."""
    page, watch = app
    assert watch.kernel_errors == [], watch.kernel_errors[:3]
    assert watch.outside == [], watch.outside[:5]
    # nor a script that would fetch from outside on some other page (nbconvert's mermaid loader)
    scripts = page.evaluate("[...document.scripts].map(s => s.src + ' ' + s.textContent).join('\\n')")
    outside = re.compile(r"""(?:import\(\s*["'`]|^)(https?://(?!127\.0\.0\.1[:/])[^\s"'`]+)""", re.M)
    assert outside.findall(scripts) == []
    assert not WIDGET_ERRORS.search(page.locator("body").inner_text())
    bad = [m for m in watch.console if m.startswith(("error", "pageerror")) and not HARMLESS.search(m)]
    assert bad == [], bad[:5]
    log = Path(server[1]).read_text()
    assert not WIDGET_ERRORS.search(log), log[-2000:]


# ---- the checks can fail ------------------------------------------------------------------------

GRID_WITH_ROTATION = """{"cells": [{"cell_type": "code", "execution_count": null, "id": "c1", "metadata": {},
 "outputs": [], "source": ["import pythreejs as t\\n", "g = t.GridHelper(4, 8)\\n",
 "g.rotation = (1.5707963, 0.0, 0.0, 'XYZ')\\n",
 "t.Renderer(camera=t.PerspectiveCamera(position=(0, -5, 0)), scene=t.Scene(children=[g]), width=300, height=200)"]}],
 "metadata": {"kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"}},
 "nbformat": 4, "nbformat_minor": 5}"""


def test_the_watch_catches_a_kernel_error_and_an_outside_request(tmp_path, pw):
    """The old scene's bug (a GridHelper with an Euler rotation: pythreejs issue 413) makes the
    kernel answer the page with a TraitError, and Voila's stock page asks a CDN for its
    icon font: the watch sees both, so its empty lists above mean something."""
    nb = tmp_path / "grid.ipynb"
    nb.write_text(GRID_WITH_ROTATION)
    command = lambda port: [sys.executable, "-m", "voila", str(nb), "--no-browser", f"--port={port}",  # noqa: E731
                            "--Voila.ip=127.0.0.1"]
    with (server_process(command, tmp_path, tmp_path / "voila.log") as port,
          browser_page(800, 600, pw=pw) as (page, watch)):
        page.goto(f"http://127.0.0.1:{port}/", wait_until="domcontentloaded", timeout=60_000)
        page.wait_for_selector("canvas", timeout=60_000)
        deadline = time.monotonic() + 20
        while not watch.kernel_errors and time.monotonic() < deadline:
            page.wait_for_timeout(200)
    assert any("TraitError" in e for e in watch.kernel_errors), watch.kernel_errors[:2]
    assert any("cdn.jsdelivr.net" in u for u in watch.outside), watch.outside


def test_a_blank_canvas_fails_the_pixel_check(server, pw):
    """The colour check can fail: with WebGL off nothing of the linkage is drawn."""
    with browser_page(1280, 800, flags=("--disable-webgl", "--disable-3d-apis"), pw=pw) as (page, _):
        page.goto(server[0], wait_until="domcontentloaded")
        page.wait_for_selector(".dws-status", timeout=60_000)
        page.wait_for_timeout(1500)
        canvas = page.locator(".dws-scene canvas")
        colours = scene_colour_counts(page) if canvas.count() else {"red": 0, "purple": 0}
        assert colours["red"] < 150 or colours["purple"] < 150


# ---- serving: kernels of closed pages are culled ------------------------------------------------

def _kernels(pid: int) -> int:
    """Live kernel processes under the server ``pid`` (a culled one may linger as a zombie)."""
    import psutil  # noqa: PLC0415

    n = 0
    for c in psutil.Process(pid).children(recursive=True):
        try:
            n += c.status() != psutil.STATUS_ZOMBIE and "ipykernel_launcher" in " ".join(c.cmdline())
        except psutil.Error:  # it ended while we looked
            pass
    return n


def test_kernels_of_closed_pages_are_culled(tmp_path, context):
    with voila_server(log_path=tmp_path / "voila.log", extra=("--cull-idle=3",)) as (url, log):
        import app_harness  # noqa: PLC0415

        pid = app_harness.server_process.last.pid
        wait_for_pool(log)
        pages = [context.new_page() for _ in range(3)]
        for page in pages:  # three pages open at once: connected kernels are never culled
            open_app(page, url)
        page.wait_for_timeout(4000)  # longer than --cull-idle
        opened = _kernels(pid)
        for page in pages:
            page.close()
        deadline = time.monotonic() + 40
        while _kernels(pid) > 1 and time.monotonic() < deadline:
            time.sleep(0.5)
        left = _kernels(pid)
    assert opened >= 3, opened  # three pages had their kernels (plus the pool's)
    assert left <= 1, (left, Path(log).read_text()[-1500:])  # only the pre-heated one is left


# ---- JupyterLab -----------------------------------------------------------------------------------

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


def test_the_app_fits_a_jupyterlab_cell_without_errors(pw):
    ARTIFACTS.mkdir(exist_ok=True)
    scope = ".jp-OutputArea"
    with _jupyterlab() as url, browser_page(*LAB_SIZES[0], pw=pw) as (page, watch):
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
        with contextlib.suppress(Exception):  # Lab's "get notified about news?" toast covers the page
            page.locator(".jp-toast-button", has_text="No").click(timeout=2000)
        colours = scene_colour_counts(page)
        assert colours["red"] > 100 and colours["purple"] > 100, colours
        paper, hp = f"{scope} {PAPER_SCOPE}", f"{scope} {HP_SCOPE}"
        open_sections(page, paper)
        problems = {"paper": _check_sizes(page, paper, "paper", LAB_SIZES, "lab")}
        set_slider(page, "xRodout", 0.2, paper)
        _wait_text(page, f"{paper} .dws-status", "INFEASIBLE")
        problems["paper infeasible"] = _check_sizes(page, paper, "paper_infeasible", LAB_SIZES, "lab")
        _tab(page, "Hardpoints (mm)")
        page.wait_for_selector(f"{hp} .dws-scene canvas", timeout=60_000)
        page.wait_for_timeout(800)
        problems["hardpoints"] = _check_sizes(page, hp, "hardpoints", LAB_SIZES, "lab")
        _reject_an_upload(page, hp)
        problems["hardpoints rejected upload"] = _check_sizes(page, hp, "hardpoints_rejected", LAB_SIZES, "lab")
        assert not any(problems.values()), problems
        assert not WIDGET_ERRORS.search(page.locator("body").inner_text())
        assert not [m for m in watch.console if WIDGET_ERRORS.search(m)]
        assert watch.kernel_errors == [], watch.kernel_errors[:3]
