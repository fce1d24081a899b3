"""Latency of the app in headless Chromium against ``dws-nb serve``: prints figures next to
their targets, asserts nothing.

    python benchmarks/bench_app.py [--steps 30] [--soak 1000] [--cold 5]

- page load to a drawn linkage through ``dws-nb serve``: cold (the first page of a fresh
  browser profile, its kernel pre-heated by the pool: the first page of a fresh server, then
  ``--cold`` - 1 more, each in a new profile once the pool is filled again; median) and warm
  (a second page, browser cache filled).  Two clocks: the wall clock of the test driver
  (navigation to the driver seeing the drawn canvas, as before) and the page's own (navigation
  start to the animation frame that first showed the drawn linkage, and the whole page:
  sliders, readout, curves; ``app_harness.FRAME_PROBE``), with the moment the page opened
  its websocket (the front-end's own boot, the same for any notebook), and the CPU seconds
  of all the browser's processes for the load (a measure of work that the other programs of
  a shared machine inflate much less than the clocks);
- paper tab: a value typed into a slider box -> readout updated (a MutationObserver on the
  readout) and -> canvas redrawn (the first WebGL draw call after the Enter key), p50/p95;
- hardpoint tab: travel or rack -> outputs table updated and -> curves redrawn (both charts'
  SVG changed: the other chart is recomputed, this one's marker moves), p50/p95;
- hardpoint tab with its Sensitivity panel shown: travel -> outputs table and -> tornado
  redrawn (the chart is recomputed with every move while it is shown), p50/p95;
- a drag of the beta slider (60 mouse moves): from the release to the last readout change,
  and whether the final state equals a fresh solve;
- a random soak (keyboard steps on random sliders): whether the page answers after it and
  shows a fresh solve's numbers.

Every measurement starts once the server's kernel pool is filled again and its kernel has
run the notebook (no kernel start competes with it).

    python benchmarks/bench_app.py --floor 5

measures the floor of the stack instead: cold loads of pages with one HTML widget, with one
pythreejs renderer (a line), with one bqplot figure, and of the app, each through ``dws-nb
serve`` (same template, preload list and pool), interleaved round by round; medians of the
page's clock and of the browser's CPU seconds.

    python benchmarks/bench_app.py --trace 3

says where a cold load's time goes: a Chrome trace of each load (DevTools protocol), the
main thread's busy time before and after the websocket, its longest tasks and the scripts
whose evaluation took longest (the tracing itself slows the page by 10-20 %).

    python benchmarks/bench_app.py --record-preload

records the scripts a cold page asks for (served without preload links) into the list that
``dws-nb serve`` preloads (``dws_nb.cli.PRELOAD_LIST``); run it after an upgrade of Voila or
of a widget library (``tests/test_ui.py`` says when the list no longer matches).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import psutil

from dws_nb.cli import PRELOAD_LIST

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from app_harness import (APP_PARTS, browser, drag_slider, fresh_solve_mismatch, open_app, page_times,  # noqa: E402
                         playwright_session, random_key_moves, settle_ms, voila_server, wait_for_pool)

TARGETS = {"paper_readout": 40, "paper_canvas": 50, "hp_table": 60, "hp_curves": 100, "drag_settle": 150, "cold": 2.0,
           "hp_tornado": 100}
#: Arm the probes: t0 at the Enter key; the time each watched element first changes after it.
ARM = """
(sels) => {
  window.__dwsT0 = undefined; window.__dwsFirstDraw = undefined; window.__dwsSeen = {};
  document.addEventListener('keydown', (e) => { if (e.key === 'Enter') window.__dwsT0 = performance.now(); },
                            {capture: true, once: true});
  for (const s of sels) {
    new MutationObserver((m, o) => {
      if (window.__dwsT0 !== undefined) { window.__dwsSeen[s] = performance.now() - window.__dwsT0; o.disconnect(); }
    }).observe(document.querySelector(s), {childList: true, subtree: true, characterData: true, attributes: true});
  }
}
"""
PAPER, HP = ".dws-mode-paper", ".dws-mode-hardpoint"


def _p(a, q) -> float:
    return float(np.percentile(a, q))


def _line(label: str, values, target: float, unit: str = "ms") -> str:
    p50, p95 = _p(values, 50), _p(values, 95)
    ok = "meets" if p95 <= target else "MISSES"
    return f"{label:<34} p50 {p50:6.0f} {unit}, p95 {p95:6.0f} {unit}   (target p95 <= {target:g} {unit}: {ok})"


def step(page, scope: str, name: str, value: float, watched: list[str], canvas: bool) -> dict[str, float]:
    """Type ``value`` into slider ``name``'s box; ms from the Enter key to each watched change."""
    box = page.locator(f"{scope} .dws-slider-{name} .widget-readout").first
    box.click()
    page.keyboard.press("Control+A")
    page.keyboard.type(f"{value}")
    page.evaluate(ARM, watched)
    page.keyboard.press("Enter")
    done = " && ".join(f"window.__dwsSeen[{s!r}] !== undefined" for s in watched)
    if canvas:
        done += " && window.__dwsFirstDraw !== undefined"
    page.wait_for_function(done, timeout=10_000)
    out = page.evaluate("window.__dwsSeen")
    if canvas:
        out["canvas"] = page.evaluate("window.__dwsFirstDraw - window.__dwsT0")
    return out


def drag(page) -> tuple[float, bool]:
    drag_slider(page, "beta", 60)
    return settle_ms(page), fresh_solve_mismatch(page) == ""


def soak(page, moves: int) -> tuple[float, bool]:
    t0 = time.perf_counter()
    random_key_moves(page, moves, seed=1)
    settle_ms(page)
    return time.perf_counter() - t0, fresh_solve_mismatch(page) == ""


#: The scripts of a page (resource timing), as paths under the server's root with their query.
SCRIPTS = """(root) => performance.getEntriesByType('resource').filter(e => e.initiatorType === 'script')
  .map(e => e.name.slice(root.length)).filter(p => p.startsWith('voila/static/') || p.startsWith('voila/labextensions/'))"""


def record_preload() -> None:
    PRELOAD_LIST.write_text('{"scripts": []}\n')  # a page without preload links asks for each script itself
    with voila_server() as (url, log), playwright_session() as pw:
        wait_for_pool(log)
        with browser(1440, 900, pw=pw) as ctx:
            page = ctx.pages[0] if ctx.pages else ctx.new_page()
            open_app(page, url)
            page.wait_for_timeout(3000)  # the chunks a first view asks for after it is drawn
            scripts = page.evaluate(SCRIPTS, url)
    PRELOAD_LIST.write_text(json.dumps({"scripts": scripts}, indent=0) + "\n")
    print(f"{len(scripts)} scripts written to {PRELOAD_LIST}")


#: The floor pages: a notebook each, and the part of the page that tells it is shown.
FLOOR_PAGES = {
    "one HTML widget": ("import ipywidgets as w\nw.HTML('hello').add_class('dws-readout')", "readout"),
    "one pythreejs renderer": (
        "import numpy as np, pythreejs as t\ncam = t.PerspectiveCamera(position=(0, 0, 5))\n"
        "line = t.LineSegments(t.BufferGeometry(attributes={'position': t.BufferAttribute(\n"
        "    array=np.array([[0, 0, 0], [1, 1, 0]], dtype=np.float32))}), t.LineBasicMaterial(color='red'))\n"
        "t.Renderer(camera=cam, scene=t.Scene(children=[cam, line]), width=720, height=540,\n"
        "           antialias=True).add_class('dws-scene')", "scene"),
    "one bqplot figure": (
        "import bqplot as bq, ipywidgets as w\nxs, ys = bq.LinearScale(), bq.LinearScale()\n"
        "bq.Figure(marks=[bq.Lines(x=[0, 1, 2], y=[0, 1, 4], scales={'x': xs, 'y': ys})],\n"
        "          axes=[bq.Axis(scale=xs), bq.Axis(scale=ys, orientation='vertical')],\n"
        "          layout=w.Layout(width='600px', height='300px')).add_class('dws-curves')", "curves"),
    "the app": (None, None),
}


def quiet_pools(logs_fills) -> None:
    """Wait until every server's pool is filled ``fills`` times (``(log, fills)`` pairs) and
    its kernel has run the notebook: no kernel start competes with the next page load."""
    for log, fills in logs_fills:
        wait_for_pool(log, fills=fills)
    time.sleep(2)


def browser_cpu_s(profile: str) -> float:
    """CPU seconds (user + system) so far of the Chromium started with ``profile`` and all its
    processes (renderer, GPU, network): the work of a page load, whatever else the machine runs."""
    total = 0.0
    for proc in psutil.process_iter(["cmdline"]):
        if any(profile in a for a in proc.info["cmdline"] or ()):
            with contextlib.suppress(psutil.Error):
                for p in (proc, *proc.children(recursive=True)):
                    t = p.cpu_times()
                    total += t.user + t.system
            break
    return total


def cold_load(pw, url: str, parts=APP_PARTS) -> dict[str, float]:
    """One cold page load (a fresh browser profile, the pool's kernel pre-heated): the driver's
    wall clock to the drawn canvas (``wall``, only with a scene), the page's own times, and the
    browser's CPU seconds from navigation to the end of them (``cpu``)."""
    with browser(1440, 900, pw=pw) as ctx:
        page = ctx.pages[0] if ctx.pages else ctx.new_page()
        profile = ctx.profile_dir
        cpu0 = browser_cpu_s(profile)
        if "scene" in parts:
            wall = open_app(page, url)
        else:
            wall = page.goto(url, wait_until="domcontentloaded") and None
        out = page_times(page, parts)
        out["cpu"] = browser_cpu_s(profile) - cpu0
    if wall is not None:
        out["wall"] = wall
    return out


def _median(loads: list[dict], key: str) -> float:
    return float(np.median([d[key] for d in loads]))


def floor(rounds: int) -> None:
    """Cold loads of the floor pages and of the app, interleaved; medians (s)."""
    folder = Path(tempfile.mkdtemp(prefix="dws-floor-"))
    with contextlib.ExitStack() as stack:
        servers = {}
        for name, (source, _) in FLOOR_PAGES.items():
            extra = ()
            if source is not None:
                nb = folder / f"floor{len(servers)}.ipynb"
                nb.write_text(json.dumps({"cells": [{"cell_type": "code", "execution_count": None, "id": "c1",
                                                     "metadata": {}, "outputs": [], "source": source}],
                                          "metadata": {"kernelspec": {"name": "python3", "display_name": "Python 3",
                                                                      "language": "python"}},
                                          "nbformat": 4, "nbformat_minor": 5}))
                extra = (f"--notebook={nb}",)
            servers[name] = stack.enter_context(voila_server(extra=extra))
        pw = stack.enter_context(playwright_session())
        loads = {name: [] for name in FLOOR_PAGES}
        fills = {name: 1 for name in FLOOR_PAGES}
        for _ in range(rounds):
            for name, (_, part) in FLOOR_PAGES.items():
                quiet_pools((servers[n][1], f) for n, f in fills.items())
                loads[name].append(cold_load(pw, servers[name][0], (part,) if part else APP_PARTS))
                fills[name] += 1
    print(f"cold page loads through dws-nb serve, median of {rounds} (interleaved), seconds after navigation start:")
    for name, (_, part) in FLOOR_PAGES.items():
        ls, key = loads[name], part or "scene"
        extra = f", whole page {_median(ls, 'ready'):.2f} s" if part is None else ""
        wall = f", driver's wall clock {_median(ls, 'wall'):.2f} s" if "wall" in ls[0] else ""
        each = ", ".join(f"{d[key]:.2f}" for d in ls)
        print(f"  {name:<24} websocket opened {_median(ls, 'socket'):.2f} s, shown {_median(ls, key):.2f} s{extra}"
              f"{wall}; browser CPU {_median(ls, 'cpu'):.2f} s (each shown: {each})")


TRACE_CATEGORIES = "devtools.timeline,v8,v8.execute,loading,toplevel,blink.user_timing"


#: How long to wait for Chromium to hand over a trace (s).
TRACE_WAIT_S = 60.0


def _main_thread(events) -> tuple[float, list[dict]]:
    """(navigation start in us, the renderer main thread's top-level tasks) of a trace: the
    thread that started the navigation to the app (not the first, blank page's)."""
    navs = [e for e in events if e["name"] == "navigationStart"
            and (e.get("args", {}).get("data") or {}).get("documentLoaderURL", "").startswith("http")]
    if not navs:
        raise SystemExit("the trace holds no navigation to the app (navigationStart of an http page): "
                         "is TRACE_CATEGORIES still what this Chromium records?")
    nav = max(navs, key=lambda e: e["ts"])
    t0, main = nav["ts"], (nav["pid"], nav["tid"])
    tasks, end = [], 0.0
    for e in sorted((e for e in events if (e["pid"], e["tid"]) == main and e.get("ph") == "X" and "dur" in e),
                    key=lambda e: e["ts"]):
        if e["ts"] >= end:
            tasks.append(e)
            end = e["ts"] + e["dur"]
    return t0, tasks


def traced_load(pw, url: str) -> None:
    """One cold load under a Chrome trace: where the main thread's time went, printed."""
    with browser(1440, 900, pw=pw) as ctx:
        page = ctx.pages[0] if ctx.pages else ctx.new_page()
        cdp = ctx.new_cdp_session(page)
        events, done = [], []
        cdp.on("Tracing.dataCollected", lambda e: events.extend(e["value"]))
        cdp.on("Tracing.tracingComplete", lambda e: done.append(True))
        cdp.send("Tracing.start", {"categories": TRACE_CATEGORIES, "transferMode": "ReportEvents"})
        wall = open_app(page, url)
        times = page_times(page)
        cdp.send("Tracing.end")
        deadline = time.monotonic() + TRACE_WAIT_S
        while not done:
            if time.monotonic() > deadline:
                raise SystemExit(f"Chromium did not finish the trace within {TRACE_WAIT_S:g} s")
            page.wait_for_timeout(100)
    t0, tasks = _main_thread(events)
    socket, scene = times["socket"] * 1e3, times["scene"] * 1e3

    def ms(e):  # an event's start, ms after navigation start
        return (e["ts"] - t0) / 1e3

    def busy(a, b):
        return sum(max(0.0, min(ms(e) + e["dur"] / 1e3, b) - max(ms(e), a)) for e in tasks)

    print(f"load: driver {wall:.2f} s, page: websocket {socket:.0f} ms, linkage shown {scene:.0f} ms; main thread busy "
          f"{busy(0, socket):.0f} of the {socket:.0f} ms before the websocket, {busy(socket, scene):.0f} of the "
          f"{scene - socket:.0f} ms after it")
    evals = {}
    for e in events:
        if e["name"] == "EvaluateScript" and "dur" in e and ms(e) < scene:
            key = (e.get("args", {}).get("data") or {}).get("url", "").rsplit("/", 1)[-1].split("?")[0]
            evals[key] = evals.get(key, 0.0) + e["dur"] / 1e3
    top = sorted(evals.items(), key=lambda kv: -kv[1])[:8]
    print("  scripts evaluated longest (ms): " + ", ".join(f"{k} {v:.0f}" for k, v in top))
    longest = sorted((e for e in tasks if ms(e) < scene), key=lambda e: -e["dur"])[:8]
    print("  longest tasks (start ms +ms): " + ", ".join(f"{ms(e):.0f} +{e['dur'] / 1e3:.0f}"
                                                         for e in sorted(longest, key=ms)))


def trace(loads: int) -> None:
    with voila_server() as (url, log), playwright_session() as pw:
        for k in range(loads):
            quiet_pools([(log, k + 1)])
            traced_load(pw, url)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=30)
    ap.add_argument("--soak", type=int, default=1000)
    ap.add_argument("--record-preload", action="store_true", help="record the scripts to preload, then stop")
    ap.add_argument("--cold", type=int, default=5, help="cold page loads (fresh profiles) for the median")
    ap.add_argument("--floor", type=int, metavar="ROUNDS", help="measure the stack's floor pages, then stop")
    ap.add_argument("--trace", type=int, metavar="LOADS", help="say where cold loads' time goes, then stop")
    args = ap.parse_args()
    if args.record_preload:
        record_preload()
        return
    if args.floor:
        floor(args.floor)
        return
    if args.trace:
        trace(args.trace)
        return
    load_before = psutil.getloadavg()[0]
    with voila_server() as (url, log), playwright_session() as pw:
        wait_for_pool(log)
        time.sleep(3)  # the pool's kernel has run the notebook
        with browser(1440, 900, pw=pw) as ctx:
            page = ctx.pages[0] if ctx.pages else ctx.new_page()
            wall = open_app(page, url)
            colds = [dict(page_times(page), wall=wall)]
            quiet_pools([(log, 2)])  # the pool's next kernel started (``dws-nb serve --fill-delay``) and ran the app
            paper = [step(page, PAPER, "beta", round(float(v), 3), [f"{PAPER} .dws-readout"], True)
                     for v in np.linspace(-0.7, 0.1, args.steps)]
            page.locator(".lm-TabBar-tabLabel", has_text="Hardpoints (mm)").first.click()
            page.wait_for_selector(f"{HP} .dws-scene canvas", timeout=60_000)
            page.wait_for_timeout(1000)
            watched = [f"{HP} .dws-readout", f"{HP} .dws-curves-travel", f"{HP} .dws-curves-rack"]
            hp = [step(page, HP, name, round(float(v), 1), watched, False)
                  for name, values in (("travel_mm", np.linspace(-40, 40, args.steps)),
                                       ("rack_mm", np.linspace(-20, 20, args.steps))) for v in values]
            page.locator(f"{HP} .dws-panels .lm-TabBar-tabLabel", has_text="Sensitivity").first.click()
            page.wait_for_timeout(1000)
            shown = [f"{HP} .dws-readout", f"{HP} .dws-tornado"]
            tornado = [step(page, HP, "travel_mm", round(float(v), 1), shown, False)
                       for v in np.linspace(-30, 30, args.steps)]
            page.locator(f"{HP} .dws-panels .lm-TabBar-tabLabel", has_text="Curves").first.click()
            page.locator(".lm-TabBar-tabLabel", has_text="Paper model").first.click()
            page.wait_for_timeout(500)
            drags = [drag(page) for _ in range(3)]
            soak_s, soak_ok = soak(page, args.soak)
            t0 = time.perf_counter()
            answer = step(page, PAPER, "beta", -0.25, [f"{PAPER} .dws-readout"], False)[f"{PAPER} .dws-readout"]
            responsive = time.perf_counter() - t0
        for k in range(args.cold - 1):
            quiet_pools([(log, k + 2)])
            colds.append(cold_load(pw, url))
        quiet_pools([(log, args.cold + 1)])
        with browser(1440, 900, pw=pw) as ctx:
            page = ctx.pages[0] if ctx.pages else ctx.new_page()
            open_app(page, url)  # fills the cache
            quiet_pools([(log, args.cold + 2)])
            warm = open_app(page, url)
    print(_line("paper: slider -> readout", [s[f"{PAPER} .dws-readout"] for s in paper], TARGETS["paper_readout"]))
    print(_line("paper: slider -> canvas redrawn", [s["canvas"] for s in paper], TARGETS["paper_canvas"]))
    print(_line("hardpoints: travel/rack -> table", [s[f"{HP} .dws-readout"] for s in hp], TARGETS["hp_table"]))
    print(_line("hardpoints: travel/rack -> curves", [max(s[f"{HP} .dws-curves-travel"], s[f"{HP} .dws-curves-rack"])
                                                      for s in hp], TARGETS["hp_curves"]))
    print(_line("hardpoints, tornado shown: -> table", [s[f"{HP} .dws-readout"] for s in tornado], TARGETS["hp_table"]))
    print(_line("hardpoints, tornado shown: -> tornado", [s[f"{HP} .dws-tornado"] for s in tornado],
                TARGETS["hp_tornado"]))
    for k, (ms, ok) in enumerate(drags):
        print(f"drag {k + 1} (60 mouse moves): settles {ms:4.0f} ms after release (target <= "
              f"{TARGETS['drag_settle']} ms: {'meets' if ms <= TARGETS['drag_settle'] else 'MISSES'}), "
              f"final state {'equals' if ok else 'DIFFERS FROM'} a fresh solve")
    print(f"soak of {args.soak} random moves: {soak_s:.1f} s, then {'equals' if soak_ok else 'DIFFERS FROM'} a fresh "
          f"solve; the next change answered in {answer:.0f} ms ({responsive:.2f} s with typing)")
    cold = _median(colds, "wall")
    each = ", ".join(f"{d['wall']:.2f}" for d in colds)
    print(f"page load to a drawn linkage via dws-nb serve: cold {cold:.2f} s, median of {len(colds)} fresh profiles "
          f"(target <= {TARGETS['cold']:g} s: {'meets' if cold <= TARGETS['cold'] else 'MISSES'}; the first page of "
          f"the server {colds[0]['wall']:.2f} s; each: {each}), warm {warm:.2f} s")
    print(f"  the same cold loads on the page's clock (medians): websocket opened {_median(colds, 'socket'):.2f} s "
          f"(the front-end's own boot), linkage shown {_median(colds, 'scene'):.2f} s, whole page (sliders, readout, "
          f"curves) {_median(colds, 'ready'):.2f} s" + (f"; the browser's CPU time for a cold load (all its processes) "
                                                      f"{_median(colds[1:], 'cpu'):.2f} s" if colds[1:] else ""))
    print(f"  the machine's load average (1 min) {load_before:.2f} at the start, {psutil.getloadavg()[0]:.2f} at the "
          f"end (the clocks above grow with it; compare with --floor run at the same time)")


if __name__ == "__main__":
    main()
