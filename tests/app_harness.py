"""Start the explorer (``dws-nb serve``) and drive it in headless Chromium (shared by tests and benchmarks).

Besides the page, console and server log, a :class:`Watch` listens to everything the
page sends and receives: a kernel ``error`` reply on a websocket (a widget message the
kernel rejected: the page shows nothing of it) and any request to a non-loopback address.
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import urlparse

ROOT = Path(__file__).resolve().parent.parent
CHROMIUM = os.environ.get("DWS_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_FLAGS = [
    "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
]
#: The screen sizes the app is checked at (Voila), and those of a JupyterLab window.
VOILA_SIZES = ((1024, 768), (1280, 800), (1366, 768), (1440, 900), (1920, 1080))
LAB_SIZES = ((1280, 800), (1920, 1080))
#: A kernel's reply that a message failed (jupyter protocol), as it appears in a frame.
KERNEL_ERROR = re.compile(rb'"msg_type"\s*:\s*"error"|"ename"\s*:')
LOOPBACK = {"127.0.0.1", "localhost", "::1", "[::1]"}
#: Wrap the WebGL context's draw calls so a test can tell when the canvas was redrawn.
DRAW_PROBE = """
(() => {
  window.__dwsDraws = 0;
  for (const C of [window.WebGLRenderingContext, window.WebGL2RenderingContext]) {
    if (!C) continue;
    for (const name of ['drawArrays', 'drawElements']) {
      const orig = C.prototype[name];
      C.prototype[name] = function (...args) {
        const now = performance.now();
        window.__dwsDraws += 1; window.__dwsLastDraw = now;
        if (window.__dwsT0 !== undefined && window.__dwsFirstDraw === undefined && now > window.__dwsT0) {
          window.__dwsFirstDraw = now;
        }
        return orig.apply(this, args);
      };
    }
  }
})();
"""


#: When the page showed what: per part, the time (ms after navigation start) of the first
#: animation frame at which it was on the page (the scene: its canvas attached after a WebGL
#: draw), and when the page opened its first websocket (the end of the front-end's own boot).
#: An animation frame runs only once the main thread is free, so it is the frame that shows it.
#: Long tasks of the main thread are kept (``__dwsLong``): :func:`page_times` tells from them when
#: the page answered input again after it was drawn.
FRAME_PROBE = """
(() => {
  window.__dwsShown = {}; window.__dwsLong = [];
  new PerformanceObserver((list) => {
    for (const e of list.getEntries()) window.__dwsLong.push([e.startTime, e.startTime + e.duration]);
  }).observe({type: 'longtask', buffered: true});
  const WS = window.WebSocket;
  window.WebSocket = class extends WS {
    constructor(...args) { super(...args); if (window.__dwsSocketAt === undefined) window.__dwsSocketAt = performance.now(); }
  };
  const parts = {scene: '.dws-scene canvas', readout: '.dws-readout', sliders: '.dws-slider .noUi-handle',
                 curves: '.dws-curves svg path.line'};
  const look = () => {
    const now = performance.now();  // not the frame's time stamp: that can be older than this run
    for (const [k, sel] of Object.entries(parts)) {
      if (window.__dwsShown[k] === undefined && document.querySelector(sel) && (k !== 'scene' || window.__dwsDraws > 0)) {
        window.__dwsShown[k] = now;
      }
    }
    if (Object.keys(window.__dwsShown).length < Object.keys(parts).length) requestAnimationFrame(look);
  };
  requestAnimationFrame(look);
})();
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_port(port: int, timeout: float = 60.0, proc: subprocess.Popen | None = None) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc is not None and proc.poll() is not None:
            raise RuntimeError(f"server exited with code {proc.returncode}")
        with contextlib.suppress(OSError), socket.create_connection(("127.0.0.1", port), timeout=0.5):
            return
        time.sleep(0.1)
    raise TimeoutError(f"nothing listening on port {port} after {timeout} s")


@contextlib.contextmanager
def server_process(command, cwd: Path, log_path: Path, env: dict | None = None, timeout: float = 60.0):
    """Run ``command(port)`` on a free loopback port in its own process group; yield the port.

    The process is ``server_process.last`` while it runs.  Waits for the port (not a
    sleep); stops the whole group (SIGTERM, then SIGKILL) after.
    """
    port = free_port()
    with open(log_path, "w") as log:
        proc = subprocess.Popen(command(port), cwd=cwd, env=env, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
        server_process.last = proc
        try:
            wait_for_port(port, timeout=timeout, proc=proc)
            yield port
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()


@contextlib.contextmanager
def voila_server(log_path: Path | None = None, extra: tuple[str, ...] = ()):
    """Yield ``(url, log_path)`` of the app as users start it: ``dws-nb serve`` with its
    defaults, run from a directory outside the repository (the notebook is the package's)."""
    log_path = log_path or Path(tempfile.mkstemp(prefix="voila-", suffix=".log")[1])
    cwd = Path(tempfile.mkdtemp(prefix="dws-serve-"))
    command = lambda port: [sys.executable, "-m", "dws_nb.cli", "serve", f"--port={port}", *extra]  # noqa: E731
    try:
        with server_process(command, cwd, log_path) as port:
            yield f"http://127.0.0.1:{port}/", log_path
    finally:
        shutil.rmtree(cwd, ignore_errors=True)


def wait_for_pool(log_path: Path, timeout: float = 60.0, fills: int = 1) -> None:
    """Wait until Voila said ``fills`` times that its kernel pool is filled (the app pre-built
    in a kernel): once after start, once more after each page took the pooled kernel."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if Path(log_path).read_text().count("is filled with") >= fills:
            return
        time.sleep(0.1)
    raise TimeoutError(f"the kernel pool was not filled {fills} time(s) after {timeout} s")


class Watch:
    """What a page did besides drawing: console lines, kernel error frames, outside requests."""

    def __init__(self, page):
        self.console: list[str] = []
        self.kernel_errors: list[str] = []
        self.outside: list[str] = []
        page.on("console", lambda m: self.console.append(f"{m.type}: {m.text}"))
        page.on("pageerror", lambda e: self.console.append(f"pageerror: {e}"))
        page.on("websocket", self._socket)
        page.on("request", self._request)

    def _socket(self, ws) -> None:
        ws.on("framereceived", self._frame)

    def _frame(self, payload) -> None:
        data = payload.encode() if isinstance(payload, str) else bytes(payload)
        if KERNEL_ERROR.search(data):
            self.kernel_errors.append(data[:2000].decode("utf-8", "replace"))

    def _request(self, request) -> None:
        u = urlparse(request.url)
        if u.scheme in ("http", "https", "ws", "wss") and u.hostname not in LOOPBACK:
            self.outside.append(request.url)


@contextlib.contextmanager
def playwright_session():
    """One Playwright driver; every browser of a test module can be launched from it."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        yield p


@contextlib.contextmanager
def browser(width: int = 1700, height: int = 1300, flags: tuple[str, ...] = (), pw=None):
    """Yield a fresh headless Chromium context (one profile) with the draw probe installed,
    launched from ``pw`` (a :func:`playwright_session`) or from a driver of its own."""
    if pw is None:
        with playwright_session() as own, browser(width, height, flags, own) as ctx:
            yield ctx
        return
    profile = tempfile.mkdtemp(prefix="dws-chromium-")
    try:
        ctx = pw.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=[*CHROMIUM_FLAGS, *flags],
            viewport={"width": width, "height": height})
        ctx.add_init_script(DRAW_PROBE)
        ctx.add_init_script(FRAME_PROBE)
        ctx.profile_dir = profile
        try:
            yield ctx
        finally:
            ctx.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)


@contextlib.contextmanager
def browser_page(width: int = 1700, height: int = 1300, flags: tuple[str, ...] = (), pw=None):
    """Yield ``(page, watch)`` in a fresh headless Chromium profile."""
    with browser(width, height, flags, pw) as ctx:
        page = ctx.pages[0] if ctx.pages else ctx.new_page()
        yield page, Watch(page)


def open_app(page, url: str, timeout_ms: float = 60_000) -> float:
    """Load the app and wait until the linkage is drawn; return seconds from navigation."""
    t0 = time.monotonic()
    page.goto(url, wait_until="domcontentloaded", timeout=timeout_ms)
    page.wait_for_selector(".dws-scene canvas", timeout=timeout_ms)
    page.wait_for_function("window.__dwsDraws > 0", timeout=timeout_ms)
    return time.monotonic() - t0


#: A main thread without a long task (> 50 ms) for this long answers input (ms; Lighthouse's
#: "time to interactive" asks for 5 s of quiet and no network; a page of widgets has its websocket).
QUIET_MS = 500


#: The parts of the app's page that FRAME_PROBE times (all of them shown: the whole page).
APP_PARTS = ("scene", "readout", "sliders", "curves")


def page_times(page, parts: tuple[str, ...] = APP_PARTS,
               timeout_ms: float = 60_000) -> dict[str, float]:
    """Seconds after navigation start (the page's clock, :data:`FRAME_PROBE`) of the frame that
    first showed each of ``parts``, ``"ready"`` (all of them), ``"answers"`` (the end of the long
    tasks that follow it: the page answers input from then on) and ``"socket"`` (first websocket)."""
    page.wait_for_function("(ps) => ps.every(k => window.__dwsShown[k] !== undefined)", arg=list(parts),
                           timeout=timeout_ms)
    page.wait_for_timeout(QUIET_MS + 200)
    shown, socket, long = page.evaluate("[window.__dwsShown, window.__dwsSocketAt, window.__dwsLong]")
    # the frame whose animation callbacks saw a part is on screen once its task has ended
    spans = sorted(long)
    out = {k: max([shown[k]] + [e for s, e in spans if s <= shown[k] <= e]) / 1e3 for k in parts}
    out["ready"] = max(out.values())
    if socket is not None:
        out["socket"] = socket / 1e3
    busy_until = shown_ms = out["ready"] * 1e3  # the end of the run of long tasks after it (gaps < QUIET_MS)
    for start, end in spans:
        if end > busy_until and start < busy_until + QUIET_MS:
            busy_until = end
    out["answers"] = max(busy_until, shown_ms) / 1e3
    return out


def pixel_stats(page, selector: str, colours: dict[str, tuple[int, int, int]], tol: int = 40) -> dict:
    """Per colour: pixel count and the rows (fraction of the height, 0 = top) it occupies."""
    png = page.locator(selector).first.screenshot()
    return page.evaluate(
        """async ([b64, want, tol]) => {
          const img = new Image(); img.src = 'data:image/png;base64,' + b64; await img.decode();
          const c = document.createElement('canvas'); c.width = img.width; c.height = img.height;
          const g = c.getContext('2d'); g.drawImage(img, 0, 0);
          const d = g.getImageData(0, 0, c.width, c.height).data;
          const out = {};
          for (const k of Object.keys(want)) out[k] = {count: 0, rows: new Set()};
          for (let i = 0; i < d.length; i += 4) {
            for (const [k, v] of Object.entries(want)) {
              if (Math.abs(d[i] - v[0]) < tol && Math.abs(d[i + 1] - v[1]) < tol && Math.abs(d[i + 2] - v[2]) < tol) {
                out[k].count++; out[k].rows.add(Math.floor(i / 4 / c.width));
              }
            }
          }
          const res = {};
          for (const [k, v] of Object.entries(out)) {
            const rows = [...v.rows].sort((a, b) => a - b);
            res[k] = {count: v.count, rows: rows.length / c.height,
                      top: rows.length ? rows[0] / c.height : null,
                      bottom: rows.length ? rows[rows.length - 1] / c.height : null};
          }
          return res;
        }""", [__import__("base64").b64encode(png).decode(), colours, tol])


LINK_COLOURS = {"red": (255, 0, 0), "purple": (128, 0, 128), "green": (0, 179, 0), "black": (0, 0, 0),
                "orange": (255, 140, 0)}
FLOOR_RGB = (143, 168, 216)


def scene_colour_counts(page, selector: str = ".dws-scene canvas") -> dict[str, int]:
    """Count canvas pixels near each link colour (screenshot of the 3D view, decoded in-page)."""
    return {k: v["count"] for k, v in pixel_stats(page, selector, LINK_COLOURS).items()}


def open_sections(page, scope: str = "") -> None:
    """Open every closed slider section (as a user clicks their headers) and wait for them."""
    headers = page.locator(f"{scope} button.dws-section-header".strip())
    for k in range(headers.count()):
        h = headers.nth(k)
        if "mod-active" not in (h.get_attribute("class") or ""):
            h.click()
    page.wait_for_function(
        "(s) => [...document.querySelectorAll(s + ' .dws-section')].every("
        "sec => sec.querySelector('.dws-slider') && sec.querySelector('.dws-slider').offsetParent !== null)",
        arg=scope or "body", timeout=20_000)


def set_slider(page, name: str, value: float, scope: str = "") -> None:
    """Type a value into the slider's value box, as a user can, and commit it with Enter."""
    box = page.locator(f"{scope} .dws-slider-{name} .widget-readout".strip()).first
    if not box.is_visible():  # open the slider's section first, as a user would
        open_sections(page, scope)
    box.click()
    page.keyboard.press("Control+A")
    page.keyboard.type(f"{value}")
    page.keyboard.press("Enter")


#: Geometry of the layout from inside the page: per slider, whether its value box is
#: fully visible once scrolled into view (hit-tested) and its track width; the boxes of
#: the controls, scene, readout and curves; any readout or status whose content is wider
#: than its box.
LAYOUT_PROBE = """
(scope) => {
  const root = document.querySelector(scope);
  // fully visible = at 3 x 3 points inside the box, the element on top is the box itself:
  // this sees clipping by any ancestor, the viewport's edge, and anything drawn over it
  const seen = (el) => {
    const r = el.getBoundingClientRect();
    let hits = 0, by = '';
    for (const fx of [0.15, 0.5, 0.85]) for (const fy of [0.2, 0.5, 0.8]) {
      const top = document.elementFromPoint(r.left + fx * r.width, r.top + fy * r.height);
      if (top && (top === el || el.contains(top))) hits++;
      else if (!by) by = top ? (top.className || top.tagName) : 'outside the viewport';
    }
    return {area: r.width * r.height, hits, w: r.width, by};
  };
  const sliders = [];
  for (const s of root.querySelectorAll('.dws-slider')) {
    const name = [...s.classList].find(c => c.startsWith('dws-slider-')).slice(11);
    const value = s.querySelector('.widget-readout');
    value.scrollIntoView({block: 'center', inline: 'nearest'});
    const v = seen(value);
    const track = s.querySelector('.slider-container').getBoundingClientRect().width;
    sliders.push({name, value_area: v.area, hits: v.hits, value_w: v.w, track, text: value.innerText, by: v.by});
  }
  const boxes = [];
  for (const sel of ['.dws-controls', '.dws-scene', '.dws-readout', '.dws-curves']) {
    for (const el of root.querySelectorAll(sel)) {
      const r = el.getBoundingClientRect();
      if (r.width * r.height > 0) {
        boxes.push({sel, l: r.left + scrollX, t: r.top + scrollY, r: r.right + scrollX, b: r.bottom + scrollY});
      }
    }
  }
  const clipped = [...root.querySelectorAll('.dws-readout, .dws-status')].filter(
    el => el.offsetParent !== null && el.scrollWidth > el.clientWidth + 1).map(el => el.className);
  return {sliders, boxes, clipped};
}
"""


def layout_problems(page, scope: str) -> list[str]:
    """Everything wrong with the layout in ``scope`` now, as sentences (empty: all good).

    Boxes are compared in page coordinates after the scroll of the probe, within one
    scrolling container (Voila's body, Lab's notebook panel), so scrolling does not matter.
    """
    from dws_nb.ui.controls import MIN_TRACK_PX  # noqa: PLC0415

    geo = page.evaluate(LAYOUT_PROBE, scope)
    bad = []
    if not geo["sliders"]:
        bad.append(f"no slider found in {scope}")
    for s in geo["sliders"]:
        if s["value_area"] < 100 or s["hits"] < 9:
            bad.append(f"slider {s['name']}: value box ({s['value_area']:.0f} px^2) visible at {s['hits']} of 9 "
                       f"points (covered or clipped by {s['by']})")
        if s["track"] < MIN_TRACK_PX - 10:
            bad.append(f"slider {s['name']}: track {s['track']:.0f} px < 200")
    bad += [f"{c}: its content is wider than its box (clipped)" for c in geo["clipped"]]
    boxes = geo["boxes"]
    for i, a in enumerate(boxes):
        for b in boxes[i + 1:]:
            if min(a["r"], b["r"]) - max(a["l"], b["l"]) > 1 and min(a["b"], b["b"]) - max(a["t"], b["t"]) > 1:
                bad.append(f"{a['sel']} {a} overlaps {b['sel']} {b}")
    return bad


# ---- driving the paper tab (tests and benchmark) ---------------------------------------------

PAPER_SCOPE = ".dws-mode-paper"


def slider_values(page, scope: str = PAPER_SCOPE) -> dict[str, float]:
    """Every slider's value as its box shows it, by name."""
    return page.evaluate("""(scope) => Object.fromEntries([...document.querySelectorAll(scope + ' .dws-slider')].map(
        s => [[...s.classList].find(c => c.startsWith('dws-slider-')).slice(11),
              parseFloat(s.querySelector('.widget-readout').innerText.replace('\u2212', '-'))]))""", scope)


def drag_slider(page, name: str, moves: int = 60, scope: str = PAPER_SCOPE) -> None:
    """Drag slider ``name``'s handle with ``moves`` mouse moves (back and forth, drifting left)."""
    handle = page.locator(f"{scope} .dws-slider-{name} .noUi-handle").first
    handle.scroll_into_view_if_needed()
    b = handle.bounding_box()
    x, y = b["x"] + b["width"] / 2, b["y"] + b["height"] / 2
    page.mouse.move(x, y)
    page.mouse.down()
    for k in range(moves):
        page.mouse.move(x + 30 * math.sin(k / 8) - k, y)
    page.mouse.up()


def random_key_moves(page, moves: int, seed: int, scope: str = PAPER_SCOPE) -> None:
    """``moves`` keyboard steps (arrows, page up/down) on sliders picked at random."""
    import numpy as np  # noqa: PLC0415

    open_sections(page, scope)
    handles = page.locator(f"{scope} .dws-slider .noUi-handle")
    rng = np.random.default_rng(seed)
    keys = ("ArrowLeft", "ArrowRight", "PageUp", "PageDown")
    count = handles.count()
    for _ in range(moves):
        handles.nth(int(rng.integers(count))).focus()
        page.keyboard.press(keys[int(rng.integers(4))])


def settle_ms(page, selector: str = f"{PAPER_SCOPE} .dws-readout", quiet_ms: float = 1000.0,
              timeout_s: float = 60.0) -> float:
    """ms from now (a release) to ``selector``'s last change, once it was quiet for ``quiet_ms``."""
    page.evaluate("""(s) => { window.__dwsRelease = performance.now(); window.__dwsLast = window.__dwsRelease;
      new MutationObserver(() => { window.__dwsLast = performance.now(); }).observe(
        document.querySelector(s), {childList: true, subtree: true, characterData: true}); }""", selector)
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        page.wait_for_timeout(100)
        if page.evaluate("performance.now() - window.__dwsLast") > quiet_ms:
            return page.evaluate("window.__dwsLast - window.__dwsRelease")
    raise TimeoutError(f"{selector} kept changing for {timeout_s} s")


def paper_readout(page) -> tuple[int, dict[str, float]]:
    """(solutions in the domain, unknowns in rad) as the paper readout shows them."""
    from dws_nb.paper import UNKNOWNS  # noqa: PLC0415

    text = page.locator(f"{PAPER_SCOPE} .dws-readout").first.inner_text()
    n = int(re.search(r"solutions in the domain: (\d+)", text).group(1))
    found = {k: re.search(rf"{k}\s+(-?[\d.]+|—)", text).group(1) for k in UNKNOWNS}
    return n, {k: float("nan") if v == "—" else float(v) for k, v in found.items()}


def fresh_solve_mismatch(page) -> str:
    """Empty if the paper readout equals a fresh solve of the values the sliders show, else why not."""
    import dws_nb  # noqa: PLC0415

    values = slider_values(page)
    fresh = dws_nb.solve_paper(values)
    n, shown = paper_readout(page)
    if n != fresh.n_solutions:
        return f"{n} solutions shown, a fresh solve has {fresh.n_solutions} at {values}"
    if n and not any(all(abs(shown[k] - a.unknowns[k]) < 2e-6 for k in shown) for a in fresh.solutions):
        return f"shown {shown} is none of the fresh solutions at {values}"
    return ""
