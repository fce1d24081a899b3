"""Start Voila on the explorer and drive it in headless Chromium (shared by tests and benchmarks)."""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOK = ROOT / "notebooks" / "DWS_Explorer.ipynb"
CHROMIUM = os.environ.get("DWS_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_FLAGS = [
    "--no-sandbox", "--disable-gpu", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
    "--ignore-gpu-blocklist", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
]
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

    Waits for the port (not a sleep); stops the whole group (SIGTERM, then SIGKILL) after.
    """
    port = free_port()
    with open(log_path, "w") as log:
        proc = subprocess.Popen(command(port), cwd=cwd, env=env, stdout=log, stderr=subprocess.STDOUT,
                                start_new_session=True)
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
def voila_server(notebook: Path = NOTEBOOK, log_path: Path | None = None):
    """Yield ``(url, log_path)`` of the app as users start it, ``dws-nb serve``, on the notebook."""
    log_path = log_path or Path(tempfile.mkstemp(prefix="voila-", suffix=".log")[1])
    command = lambda port: [sys.executable, "-m", "dws_nb.cli", "serve", f"--port={port}",  # noqa: E731
                            f"--notebook={notebook}"]
    with server_process(command, notebook.parent, log_path) as port:
        yield f"http://127.0.0.1:{port}/", log_path


@contextlib.contextmanager
def browser_page(width: int = 1700, height: int = 1300):
    """Yield ``(page, console_messages)`` in a fresh headless Chromium profile."""
    from playwright.sync_api import sync_playwright

    profile = tempfile.mkdtemp(prefix="dws-chromium-")
    try:
        with sync_playwright() as p:
            ctx = p.chromium.launch_persistent_context(
                profile, executable_path=CHROMIUM, headless=True, args=CHROMIUM_FLAGS,
                viewport={"width": width, "height": height})
            ctx.add_init_script(DRAW_PROBE)
            page = ctx.pages[0] if ctx.pages else ctx.new_page()
            messages: list[str] = []
            page.on("console", lambda m: messages.append(f"{m.type}: {m.text}"))
            page.on("pageerror", lambda e: messages.append(f"pageerror: {e}"))
            try:
                yield page, messages
            finally:
                ctx.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def open_app(page, url: str, timeout_ms: float = 60_000) -> float:
    """Load the app and wait until the linkage is drawn; return seconds from navigation."""
    t0 = time.monotonic()
    page.goto(url, wait_until="domcontentloaded", timeout=timeout_ms)
    page.wait_for_selector(".dws-scene canvas", timeout=timeout_ms)
    page.wait_for_function("window.__dwsDraws > 0", timeout=timeout_ms)
    return time.monotonic() - t0


def scene_colour_counts(page, selector: str = ".dws-scene canvas") -> dict[str, int]:
    """Count canvas pixels near each link colour (screenshot of the 3D view, decoded in-page)."""
    png = page.locator(selector).first.screenshot()
    return page.evaluate(
        """async (b64) => {
          const img = new Image(); img.src = 'data:image/png;base64,' + b64; await img.decode();
          const c = document.createElement('canvas'); c.width = img.width; c.height = img.height;
          const g = c.getContext('2d'); g.drawImage(img, 0, 0);
          const d = g.getImageData(0, 0, c.width, c.height).data;
          const want = {red: [255, 0, 0], purple: [128, 0, 128], green: [0, 179, 0], black: [0, 0, 0],
                        orange: [255, 140, 0]};
          const n = {red: 0, purple: 0, green: 0, black: 0, orange: 0};
          for (let i = 0; i < d.length; i += 4) {
            for (const [k, v] of Object.entries(want)) {
              if (Math.abs(d[i] - v[0]) < 40 && Math.abs(d[i + 1] - v[1]) < 40 && Math.abs(d[i + 2] - v[2]) < 40) n[k]++;
            }
          }
          return n;
        }""", __import__("base64").b64encode(png).decode())


def set_slider(page, name: str, value: float, scope: str = "") -> None:
    """Type a value into the slider's readout box, as a user can, and commit it with Enter."""
    box = page.locator(f"{scope} .dws-slider-{name} .widget-readout".strip()).first
    if not box.is_visible():  # open the slider's accordion section first, as a user would
        from dws_nb.paper import PARAMETER_BY_NAME
        title = PARAMETER_BY_NAME[name].group.capitalize()
        page.locator(".jupyter-widget-Collapse-header, .lm-AccordionPanel-title, .p-Accordion-title",
                     has_text=title).first.click()
        box.wait_for(state="visible")
    box.click()
    page.keyboard.press("Control+A")
    page.keyboard.type(f"{value}")
    page.keyboard.press("Enter")
