"""Latency of the app in headless Chromium against Voila: prints figures, asserts nothing.

    python benchmarks/bench_app.py [--steps 30]

slider change -> readout updated (a MutationObserver on the readout) and -> canvas redrawn
(the first WebGL draw call after the change), p50/p95 over the steps; page load to a drawn
linkage, cold (first page on a fresh server) and warm (pre-heated kernel).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from app_harness import browser_page, open_app, voila_server  # noqa: E402

ARM = """
() => {
  window.__dwsT0 = undefined; window.__dwsFirstDraw = undefined; window.__dwsReadout = undefined;
  const readout = document.querySelector('.dws-readout');
  document.addEventListener('keydown', (e) => { if (e.key === 'Enter') window.__dwsT0 = performance.now(); },
                            {capture: true, once: true});
  new MutationObserver((m, o) => {
    if (window.__dwsT0 !== undefined) { window.__dwsReadout = performance.now(); o.disconnect(); }
  }).observe(readout, {childList: true, subtree: true, characterData: true});
}
"""
DONE = "window.__dwsReadout !== undefined && window.__dwsFirstDraw !== undefined"
TIMES = "[window.__dwsReadout - window.__dwsT0, window.__dwsFirstDraw - window.__dwsT0]"


def step(page, value: float) -> tuple[float, float]:
    """Type a beta value into the slider's box and time readout and redraw from the Enter key."""
    box = page.locator(".dws-slider-beta .widget-readout").first
    box.click()
    page.keyboard.press("Control+A")
    page.keyboard.type(f"{value}")
    page.evaluate(ARM)
    page.keyboard.press("Enter")
    page.wait_for_function(DONE, timeout=10_000)
    return tuple(page.evaluate(TIMES))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=30)
    args = ap.parse_args()
    with voila_server() as (url, _):
        with browser_page() as (page, _):
            cold = open_app(page, url)
            page.wait_for_timeout(1000)
            values = np.linspace(-0.7, 0.1, args.steps)  # every step a new value (else nothing changes)
            readout, canvas = [], []
            for v in values:
                r, c = step(page, round(float(v), 3))
                readout.append(r)
                canvas.append(c)
                page.wait_for_timeout(50)
        with browser_page() as (page, _):
            warm = open_app(page, url)
    p = lambda a, q: float(np.percentile(a, q))  # noqa: E731
    print(f"slider -> readout updated: p50 {p(readout, 50):.0f} ms, p95 {p(readout, 95):.0f} ms ({args.steps} steps)")
    print(f"slider -> canvas redrawn:  p50 {p(canvas, 50):.0f} ms, p95 {p(canvas, 95):.0f} ms")
    print(f"page load to a drawn linkage: cold {cold:.2f} s, warm (pre-heated kernel) {warm:.2f} s")


if __name__ == "__main__":
    main()
