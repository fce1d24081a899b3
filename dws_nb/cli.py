"""The ``dws-nb`` command line: solve and sweep the paper's model, sweep and measure hardpoint
designs (``sweep --design FILE|--preset NAME``, ``metrics``), move hardpoints towards targets
(``optimize``), serve the app.

Every command prints to stdout and returns 0 on success; a bad name or value prints one
line ``dws-nb: error: ...`` naming it on stderr and returns 2.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Iterator, Sequence

import numpy as np

from . import __version__
from . import paper
from .corner import design as hp_design
from .corner import metrics as hp_metrics
from .corner.from_paper import steering_axis_from_paper
from .corner.sweep import csv_text
from .corner.sweep import json_number as _num
from .corner.sweep import sweep as sweep_design
from .axle import model as axle_model
from .axle.sweep import axle_sweep
from .geometry import as_finite

#: The app's own directory: its notebook and its Voila page template ship there.
UI_DIR = Path(__file__).resolve().parent / "ui"
#: ``dws-nb serve``: kernels kept pre-heated; seconds after a page took the pre-heated kernel
#: before the next one starts (Voila's default, 1 s, starts it while the page still loads: on
#: two cores that kernel's start and notebook run competed with the page, whose time from
#: websocket to drawn linkage was 1.23 s instead of 0.94 s, medians of 4 A/B cold loads);
#: seconds before an idle kernel of a closed page is shut down, and the longest time between
#: two culling checks (s).
SERVE_POOL_SIZE = 1
SERVE_FILL_DELAY_S = 3.0
SERVE_CULL_IDLE_S = 120.0
SERVE_CULL_INTERVAL_S = 30
#: Lab extensions the app's page does not need (Notebook 7's logs an error in Voila; the
#: Voila-preview button and code highlighting have nothing to do on it): fewer scripts to load.
SERVE_SKIP_EXTENSIONS = ("@jupyter-notebook/lab-extension", "@voila-dashboards/jupyterlab-preview",
                         "jupyterlab_pygments")
#: Scripts the app's page asks for (paths under the server's root), recorded from a cold page
#: of the installed front-end by ``python benchmarks/bench_app.py --record-preload``: the page
#: template has the browser fetch them all at once (preload links).
PRELOAD_LIST = UI_DIR / "jupyter" / "voila" / "templates" / "dws" / "preload.json"
#: The ipywidgets setting (environment) for a kernel to echo each value a page sends.
WIDGETS_ECHO = "JUPYTER_WIDGETS_ECHO"
#: The most rows one sweep may have.
MAX_SWEEP_ROWS = 1_000_000


class UsageError(ValueError):
    """A bad command-line value; the message names it."""


def parse_range(text: str, name: str) -> np.ndarray:
    """``START:STOP:STEP`` -> values from START to STOP inclusive (when STOP is on the grid)."""
    parts = text.split(":")
    if len(parts) != 3:
        raise UsageError(f"{name} must be START:STOP:STEP, got {text!r}")
    try:
        start, stop, step = (float(x) for x in parts)
    except ValueError:
        raise UsageError(f"{name} must be three numbers START:STOP:STEP, got {text!r}") from None
    if not all(math.isfinite(v) for v in (start, stop, step)):
        raise UsageError(f"{name} values must be finite, got {text!r}")
    if step == 0.0 or (stop - start) * step < 0.0:
        raise UsageError(f"{name} STEP must be non-zero and go from START towards STOP, got {text!r}")
    steps = (stop - start) / step
    if not math.isfinite(steps) or steps + 1 > MAX_SWEEP_ROWS:
        raise UsageError(f"{name} gives more than {MAX_SWEEP_ROWS} values ({text!r}); at most that many are allowed")
    count = math.floor(steps + 1e-9) + 1
    if count > MAX_SWEEP_ROWS:
        raise UsageError(f"{name} gives {count} values; at most {MAX_SWEEP_ROWS} are allowed")
    for v, part in ((start, "START"), (stop, "STOP")):  # before any arithmetic on them: no overflow warning
        as_finite(v, f"{name} {part}")
    return np.round(start + step * np.arange(count), 12)  # 0.1 steps print as 0.1, not 0.30000000000000004


def parse_sets(items: Sequence[str]) -> dict[str, float]:
    """``NAME=VALUE`` pairs -> a dict, checking each name against Table 2."""
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep:
            raise UsageError(f"--set takes NAME=VALUE, got {item!r}")
        if name not in paper.PARAMETER_BY_NAME:
            raise UsageError(f"unknown parameter {name!r} in --set; the Table 2 names are: "
                             + ", ".join(paper.PARAMETER_NAMES))
        try:
            v = float(value)
        except ValueError:
            raise UsageError(f"--set {name} needs a number, got {value!r}") from None
        if not math.isfinite(v):
            raise UsageError(f"--set {name} must be finite, got {value!r}")
        out[name] = v
    return out




def _point(v) -> list:
    return [_num(c) for c in np.asarray(v)]


def _assembly_json(a: paper.Assembly) -> dict:
    return {"unknowns": {n: _num(v) for n, v in a.unknowns.items()},
            "points": {n: _point(v) for n, v in a.points.items()},
            "residual": _num(a.residual), "in_domain": a.in_domain, "toggle": a.toggle, "gimbal_lock": a.gimbal}


def solve_json(result: paper.PaperSolution, all_solutions: bool, outside: bool) -> dict:
    """The JSON object ``dws-nb solve`` prints for a scalar result."""
    out = {
        "status": result.status,
        "message": result.message,
        "n_solutions": int(result.n_solutions),
        "rule": result.rule,
        "unknowns": {n: _num(v) for n, v in result.unknowns.items()},
        "points": {n: _point(v) for n, v in result.points.items()},
        "residual": _num(result.residual),
        "angles_unique": bool(result.angles_unique),
        "steering_axis": {k: _num(v) for k, v in steering_axis_from_paper(result).items()},
        "params": {n: float(v) for n, v in result.params.items()},
    }
    if all_solutions:
        out["solutions"] = [_assembly_json(a) for a in result.solutions]
        out["chosen_index"] = result.chosen_index
    if outside:
        out["outside"] = [_assembly_json(a) for a in result.outside()]
    return out


def solve_table(result: paper.PaperSolution, all_solutions: bool, outside: bool) -> str:
    lines = [f"status: {result.status}", f"message: {result.message}",
             f"residual: {result.residual:.3g} units"]
    axis = steering_axis_from_paper(result)
    lines.append("steering axis (ISO 8855, CONVENTIONS): " + ", ".join(f"{k} = {float(v) + 0.0:.4f}" for k, v in axis.items()))
    lines += ["", f"{'unknown':<10} {'rad':>12} {'deg':>10}"]
    for n, v in result.unknowns.items():
        lines.append(f"{n:<10} {v:>12.6f} {math.degrees(v):>10.4f}")
    lines += ["", f"{'point':<10} {'x':>10} {'y':>10} {'z':>10}"]
    for n, v in result.points.items():
        lines.append(f"{n:<10} " + " ".join(f"{c:>10.5f}" for c in v))
    listed = []
    if all_solutions:
        listed.append(("solutions in the domain", result.solutions))
    if outside:
        listed.append(("assemblies outside the domain", result.outside()))
    for title, items in listed:
        lines += ["", f"{title}: {len(items)}"]
        for k, a in enumerate(items):
            vals = " ".join(f"{n}={v:.6f}" for n, v in a.unknowns.items())
            lines.append(f"  [{k}] {vals}  residual={a.residual:.2g}")
    return "\n".join(lines)


SWEEP_COLUMNS = ("beta", "status", "n_solutions", *paper.UNKNOWNS, "residual")
#: Rows solved, formatted and written per block when a sweep streams to stdout: the memory
#: a sweep takes is bounded by one block (some 4 MB of text), whatever its length.  Measured
#: (benchmarks/bench_cli.py): 8192 keeps the peak near 200 MB for a million rows at the
#: same speed; 32768 let the allocator's peak creep from 260 to 450 MB.
STREAM_ROWS = 8192


def paper_sweep_blocks(beta: np.ndarray, params: dict[str, float]) -> Iterator[dict[str, np.ndarray]]:
    """The rows of ``dws-nb sweep --paper`` as blocks of columns (``SWEEP_COLUMNS``, then
    ``<point>_x`` ... per point): the branch is tracked by continuity across blocks, so
    the rows are those of ``paper.sweep_paper(beta, params)``."""
    last = None  # the last solution found: where the branch continues
    for lo in range(0, beta.size, STREAM_ROWS):
        b = beta[lo:lo + STREAM_ROWS]
        tracked, _ = paper.track_paper(b, params, previous=last)
        found = np.flatnonzero(~np.isnan(tracked[:, 0]))
        if found.size:
            last = tracked[found[-1]]
        r = paper.solve_paper(params, beta=b, previous=tracked)  # picks the tracked solution per row
        cols = {"beta": b, "status": r.status, "n_solutions": r.n_solutions}
        cols.update({n: r.unknowns[n] + 0.0 for n in paper.UNKNOWNS})  # + 0.0: no -0.0
        cols["residual"] = r.residual + 0.0
        cols.update({f"{n}_{c}": r.points[n][:, j] + 0.0 for n in paper.POINTS for j, c in enumerate("xyz")})
        yield cols


def _paper_rows(cols: dict[str, np.ndarray]) -> list[dict]:
    lists = {k: v.tolist() for k, v in cols.items()}
    rows = []
    for i in range(len(lists["beta"])):
        row = {k: lists[k][i] for k in ("beta", "status", "n_solutions")}
        row.update({n: _num(lists[n][i]) for n in (*paper.UNKNOWNS, "residual")})
        row["points"] = {n: [_num(lists[f"{n}_{c}"][i]) for c in "xyz"] for n in paper.POINTS}
        rows.append(row)
    return rows


def _json_list(blocks: Iterator[list[dict]]) -> Iterator[str]:
    """The text of ``json.dumps(rows)`` (one line, NaN refused) for rows given in blocks."""
    yield "["
    sep = ""
    for rows in blocks:
        if rows:
            yield sep + ", ".join(json.dumps(r, allow_nan=False) for r in rows)
            sep = ", "
    yield "]\n"


def _csv_blocks(blocks: Iterator[dict[str, np.ndarray]]) -> Iterator[str]:
    for k, cols in enumerate(blocks):
        yield csv_text(cols, header=k == 0)


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="dws-nb", description="Double wishbone suspension kinematics (dws_nb).")
    ap.add_argument("--version", action="version", version=f"dws-nb {__version__}")
    sub = ap.add_subparsers(dest="command", required=True)

    s = sub.add_parser("solve", help="solve the paper's model at one parameter set")
    s.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a Table 2 parameter (repeatable)")
    s.add_argument("--all", action="store_true", help="list every solution inside the domain")
    s.add_argument("--outside", action="store_true", help="also list assemblies outside the paper's domain")
    s.add_argument("--format", choices=("json", "table"), default="table")

    w = sub.add_parser("sweep", help="sweep the paper's model over beta, or a hardpoint design over travel and rack")
    source = w.add_mutually_exclusive_group(required=True)
    source.add_argument("--paper", action="store_true", help="sweep the paper's model (with --beta)")
    _design_source(source)
    w.add_argument("--beta", metavar="START:STOP:STEP", help="paper: beta values (rad), STOP included")
    w.add_argument("--travel", metavar="START:STOP:STEP",
                   help="design: wheel-centre travel (mm, + = bump), STOP included")
    w.add_argument("--rack", metavar="START:STOP:STEP",
                   help="design: tie_inner displacement along y (mm, + = left), STOP included; default 0. "
                        "With --travel: every combination, rack-major")
    w.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="paper: override a parameter")
    w.add_argument("--format", choices=("csv", "json"), default="csv")

    m = sub.add_parser("metrics", help="every output of CONVENTIONS.md at a design's design position")
    _design_source(m.add_mutually_exclusive_group(required=True))
    m.add_argument("--format", choices=("json", "table"), default="table")
    o = sub.add_parser("optimize", help="move hardpoints of a design towards output targets (least squares)")
    _design_source(o.add_mutually_exclusive_group(required=True))
    o.add_argument("--targets", required=True, metavar="FILE",
                   help="targets JSON: a list of {output, travel_mm, rack_mm, value, weight, tol} (USER_GUIDE.md)")
    o.add_argument("--free", action="append", required=True, metavar="POINT:AXES",
                   help="a hardpoint and the axes it may move along, e.g. tie_inner:xyz (repeatable)")
    o.add_argument("--bounds", type=float, default=None, metavar="MM",
                   help="box half-width around each free coordinate's start (mm, default 20)")
    o.add_argument("--out", required=True, metavar="FILE", help="where to write the moved design (JSON)")
    a = sub.add_parser("axle", help="sweep an axle (two corners) over heave, roll and rack: every output per side "
                                    "and the axle's (Ackermann, turning radius, roll centre, roll camber)")
    axle_source = a.add_mutually_exclusive_group(required=True)
    axle_source.add_argument("--axle", metavar="FILE", help="an axle file (JSON, see CONVENTIONS.md)")
    axle_source.add_argument("--preset", metavar="NAME", help="a shipped axle: " + ", ".join(axle_model.AXLE_PRESETS))
    a.add_argument("--heave", metavar="START:STOP:STEP", help="mean wheel travel (mm, + = bump), default 0")
    a.add_argument("--roll", metavar="START:STOP:STEP", help="body roll (deg, + = left side up), default 0")
    a.add_argument("--rack", metavar="START:STOP:STEP", help="rack travel (mm, + = towards +y), default 0")
    a.add_argument("--format", choices=("csv", "json"), default="csv")
    v = sub.add_parser("serve", help="serve the DWS Explorer with Voila and print its address")
    v.add_argument("--port", type=int, default=8866)
    v.add_argument("--host", default="127.0.0.1")
    v.add_argument("--notebook", default=None, help="the explorer notebook (default: the one shipped in dws_nb)")
    v.add_argument("--pool-size", type=int, default=SERVE_POOL_SIZE,
                   help="kernels kept pre-heated (the app already built) for the next pages; "
                        f"default {SERVE_POOL_SIZE}")
    v.add_argument("--fill-delay", type=float, default=SERVE_FILL_DELAY_S, metavar="SECONDS",
                   help="seconds after a page took the pre-heated kernel before the next one starts; "
                        f"default {SERVE_FILL_DELAY_S:g}")
    v.add_argument("--cull-idle", type=float, default=SERVE_CULL_IDLE_S, metavar="SECONDS",
                   help="shut down the kernel of a closed page after this many idle seconds; "
                        f"default {SERVE_CULL_IDLE_S:g}")
    return ap


def optimize_command(args) -> int:
    """``dws-nb optimize``: a progress line on stderr, the before/after table on stdout, the
    moved design written to ``--out``; 0 when every target is met, 1 for another outcome
    (conflict, bound, ...: the table says which), 2 on a usage error (raised)."""
    from .corner.optimize import DEFAULT_BOUND_MM, optimize

    design = load_source(args)
    out = Path(args.out)
    if not out.parent.is_dir():
        raise UsageError(f"--out {args.out!r}: the folder {str(out.parent)!r} does not exist")
    bounds = DEFAULT_BOUND_MM if args.bounds is None else args.bounds

    tty = sys.stderr.isatty()  # one line rewritten in place on a terminal, a line per iteration in a log

    def progress(k: int, cost: float) -> None:
        start, end = ("\r", "") if tty else ("", "\n")
        print(f"{start}optimize: iteration {k:3d}  cost {cost:.6g}", end=end, file=sys.stderr, flush=True)

    r = optimize(design, args.targets, args.free, bounds, progress=progress)
    if tty:
        print(file=sys.stderr)
    hp_design.save_design(r.design, out)
    sys.stdout.write(f"design: {design.name}\nstatus: {r.status}\nmessage: {r.message}\n\n{r.summary()}\n"
                     f"\nwritten: {out}\n")
    return 0 if r.status == "converged" else 1


def explorer_notebook(path: str | None = None) -> Path:
    """The explorer notebook: ``path``, else the one shipped inside the package
    (``dws_nb/ui/app/DWS_Explorer.ipynb``; the repository's ``notebooks/DWS_Explorer.ipynb`` is a
    link to it), so ``dws-nb serve`` works from any directory after ``pip install``."""
    candidate = Path(path) if path is not None else UI_DIR / "app" / "DWS_Explorer.ipynb"
    if not candidate.is_file():
        raise UsageError(f"explorer notebook not found at {candidate}; pass --notebook PATH")
    return candidate


def preload_scripts(listing: Path = PRELOAD_LIST) -> list[str]:
    """The recorded scripts this installation serves: each names one of Voila's own static
    files or a file of an installed lab extension; one of another version is left out, so a
    stale list costs speed, never a failed request."""
    from jupyter_core.paths import jupyter_path  # noqa: PLC0415  (the app's stack: only to serve)

    roots = {"voila/static/": [Path(d, "voila", "templates", "base", "static") for d in jupyter_path()],
             "voila/labextensions/": [Path(d, *sub) for d in jupyter_path()
                                      for sub in (("labextensions",), ("voila", "labextensions"))]}
    kept = []
    for src in json.loads(listing.read_text())["scripts"]:
        path = src.partition("?")[0]
        for prefix, dirs in roots.items():
            if path.startswith(prefix) and any((d / path[len(prefix):]).is_file() for d in dirs):
                kept.append(src)
                break
    return kept


def serve_command(nb: Path, args) -> tuple[list[str], dict[str, str]]:
    """The Voila command line and environment of ``dws-nb serve``.

    Pre-heated kernels (Voila's pool: the notebook already ran when a page arrives), the
    kernels of closed pages culled after ``--cull-idle`` seconds, kernels that do not echo a
    page's values back to it (one page per kernel), and the ``dws`` page
    template shipped in the package (Voila's lab page without its icon-font CDN links, so a
    page loads nothing from the internet, and with a preload link for each script the page
    will ask for: :func:`preload_scripts`).
    """
    if args.pool_size < 0:
        raise UsageError(f"--pool-size must be >= 0, got {args.pool_size}")
    if not (math.isfinite(args.fill_delay) and args.fill_delay >= 0):
        raise UsageError(f"--fill-delay must be a number of seconds >= 0, got {args.fill_delay}")
    if not (math.isfinite(args.cull_idle) and args.cull_idle > 0):
        raise UsageError(f"--cull-idle must be a positive number of seconds, got {args.cull_idle}")
    pools = json.dumps({"default": {"pool_size": args.pool_size}})
    interval = max(1, min(SERVE_CULL_INTERVAL_S, int(args.cull_idle)))
    cmd = [sys.executable, "-m", "voila", str(nb), "--no-browser", f"--port={args.port}",
           f"--Voila.ip={args.host}", "--template=dws",
           f"--VoilaConfiguration.preheat_kernel={args.pool_size > 0}",
           f"--VoilaKernelManager.kernel_pools_config={pools}",
           f"--VoilaKernelManager.fill_delay={args.fill_delay:g}",
           f"--MappingKernelManager.cull_idle_timeout={args.cull_idle:g}",
           f"--MappingKernelManager.cull_interval={interval}",
           "--MappingKernelManager.cull_connected=False",
           f"--VoilaConfiguration.resources={json.dumps({'preload': preload_scripts()})}",
           *(f"--VoilaConfiguration.extension_denylist={name}" for name in SERVE_SKIP_EXTENSIONS)]
    env = dict(os.environ)
    # one page per kernel: the kernel need not echo every value the page sends back to it
    # (ipywidgets 8 does that for several pages sharing a kernel), one message less per move
    env[WIDGETS_ECHO] = "0"
    env["JUPYTER_PATH"] = os.pathsep.join(p for p in (str(UI_DIR / "jupyter"), env.get("JUPYTER_PATH", "")) if p)
    return cmd, env


def serve(args) -> int:
    nb = explorer_notebook(args.notebook)
    cmd, env = serve_command(nb, args)
    print(f"DWS Explorer: http://{args.host}:{args.port}/  (Ctrl-C stops it)", flush=True)
    if os.name == "posix":  # Voila takes this process's place, so a signal to dws-nb stops it
        os.chdir(nb.parent)
        os.execve(cmd[0], cmd, env)
    return subprocess.call(cmd, cwd=nb.parent, env=env)


def _design_source(group) -> None:
    group.add_argument("--design", metavar="FILE", help="a hardpoint design file (JSON, see CONVENTIONS.md)")
    group.add_argument("--preset", metavar="NAME", help="a shipped design: " + ", ".join(hp_design.PRESETS))


def load_source(args) -> hp_design.Design:
    """The design named by ``--design FILE`` or ``--preset NAME``."""
    if args.preset is not None:
        return hp_design.load_preset(args.preset)
    try:
        return hp_design.load_design(args.design)
    except OSError as exc:
        raise UsageError(f"cannot read design file {args.design!r}: {exc.strerror or exc}") from None


def hardpoint_sweep_chunks(args) -> Iterator[str]:
    """``dws-nb sweep --design/--preset``: the sweep table as CSV or JSON text, in blocks of
    :data:`STREAM_ROWS` rows (rack-major, as ``dws_nb.sweep``'s grid); every argument is
    checked before the first block."""
    if args.beta is not None or args.set:
        raise UsageError("--beta and --set are for --paper; a design is swept with --travel and --rack")
    if args.travel is None:
        raise UsageError("--travel START:STOP:STEP is required with --design/--preset (use 0:0:1 for a rack sweep)")
    travel = parse_range(args.travel, "--travel")
    rack = parse_range(args.rack, "--rack") if args.rack is not None else np.zeros(1)
    n = travel.size * rack.size
    if n > MAX_SWEEP_ROWS:
        raise UsageError(f"--travel x --rack gives {n} rows; at most {MAX_SWEEP_ROWS} are allowed")
    design = load_source(args)

    def tables():
        for lo in range(0, n, STREAM_ROWS):
            i = np.arange(lo, min(lo + STREAM_ROWS, n))
            yield sweep_design(design, travel[i % travel.size], rack[i // travel.size], grid=False)

    if args.format == "json":
        return _json_list(t.rows() for t in tables())
    return (t.to_csv(header=k == 0) for k, t in enumerate(tables()))


def metrics_text(args) -> str:
    """``dws-nb metrics``: the outputs at the design position, as JSON or a table."""
    d = load_source(args)
    row = sweep_design(d, 0.0, 0.0).rows()[0]
    if args.format == "json":
        return json.dumps({"design": d.name, "corner": d.corner, **row}, indent=2, allow_nan=False)
    lines = [f"design: {d.name}", f"corner: {d.corner}", f"status: {row['status']}"]
    if row["message"]:
        lines.append(f"message: {row['message']}")
    lines += ["", f"{'output':<26} {'value':>12} {'unit':<7} definition"]
    for key in hp_metrics.output_keys(d):
        v = row[key]
        text = "undefined" if v is None else f"{0.0 if abs(v) < 1e-9 else v:.6g}"  # round-off shown as 0
        lines.append(f"{key:<26} {text:>12} {hp_metrics.UNITS[key]:<7} {hp_metrics.HELP[key]}")
    return "\n".join(lines)


def axle_text(args) -> str:
    """``dws-nb axle``: the axle sweep (rack-major, then roll, then heave) as CSV or JSON."""
    if args.preset is not None:
        ax = axle_model.load_axle_preset(args.preset)
    else:
        try:
            ax = axle_model.load_axle(args.axle)
        except OSError as exc:
            raise UsageError(f"cannot read axle file {args.axle!r}: {exc.strerror or exc}") from None
    values = [parse_range(v, f"--{n}") if v is not None else np.zeros(1)
              for v, n in ((args.heave, "heave"), (args.roll, "roll"), (args.rack, "rack"))]
    rows = math.prod(v.size for v in values)
    if rows > MAX_SWEEP_ROWS:
        raise UsageError(f"--heave x --roll x --rack gives {rows} rows; at most {MAX_SWEEP_ROWS} are allowed")
    table = axle_sweep(ax, *values)
    return table.to_json() if args.format == "json" else table.to_csv()


#: Options whose value may start with "-" (a negative START), which argparse would
#: otherwise take for an option.
RANGE_OPTIONS = ("--beta", "--travel", "--rack", "--heave", "--roll")


def _join_range_values(argv: Sequence[str]) -> list[str]:
    out, items = [], list(argv)
    for k, item in enumerate(items):
        if k and items[k - 1] in RANGE_OPTIONS and out and out[-1] in RANGE_OPTIONS:
            out[-1] = f"{out[-1]}={item}"
        else:
            out.append(item)
    return out


def _chunks(args) -> Iterator[str]:
    """The output of the command ``args`` names, as text chunks; arguments are checked
    before the first chunk (a generator's body would defer them: none is one here)."""
    if args.command == "solve":
        result = paper.solve_paper(parse_sets(args.set))
        if args.format == "json":
            return iter([json.dumps(solve_json(result, args.all, args.outside), indent=2, allow_nan=False) + "\n"])
        return iter([solve_table(result, args.all, args.outside) + "\n"])
    if args.command == "metrics":
        return iter([metrics_text(args) + "\n"])
    if args.command == "axle":
        text = axle_text(args)
        return iter([text if text.endswith("\n") else text + "\n"])
    if not args.paper:
        return hardpoint_sweep_chunks(args)
    if args.travel is not None or args.rack is not None:
        raise UsageError("--travel and --rack are for --design/--preset; the paper's model is swept with --beta")
    if args.beta is None:
        raise UsageError("--beta START:STOP:STEP is required with --paper")
    params = parse_sets(args.set)
    if "beta" in params:
        raise UsageError("beta is swept by --beta; do not also --set it")
    beta = parse_range(args.beta, "--beta")
    paper.resolve_params(params)  # a refused value is reported before the first row
    blocks = paper_sweep_blocks(beta, params)
    return _json_list(_paper_rows(c) for c in blocks) if args.format == "json" else _csv_blocks(blocks)


def _error(exc: Exception) -> int:
    text = " ".join(str(exc).split()) or type(exc).__name__  # one line, whatever the message holds
    print(f"dws-nb: error: {text}", file=sys.stderr)
    return 2


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(_join_range_values(sys.argv[1:] if argv is None else argv))
    try:
        if args.command == "serve":
            return serve(args)
        if args.command == "optimize":
            return optimize_command(args)
        out = sys.stdout
        with np.errstate(all="ignore"):  # undefined outputs are NaN by design; never a warning on stderr
            for chunk in _chunks(args):
                out.write(chunk)
        out.flush()
    except (ValueError, TypeError) as exc:  # UsageError, or the core's own check of a value
        return _error(exc)
    except BrokenPipeError:  # the reader (e.g. `| head`) stopped reading: not an error of ours
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit
        except (OSError, ValueError, AttributeError):
            pass
        return 1
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
