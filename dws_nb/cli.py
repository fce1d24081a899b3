"""The ``dws-nb`` command line: solve and sweep the paper's model, sweep and measure hardpoint
designs (``sweep --design FILE|--preset NAME``, ``metrics``), serve the app.

Every command prints to stdout and returns 0 on success; a bad name or value prints one
line ``dws-nb: error: ...`` naming it on stderr and returns 2.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Sequence

import numpy as np

from . import __version__
from . import paper
from .corner import design as hp_design
from .corner import metrics as hp_metrics
from .corner.from_paper import steering_axis_from_paper
from .corner.sweep import json_number as _num
from .corner.sweep import sweep as sweep_design

#: The app's own directory: its notebook and its Voila page template ship there.
UI_DIR = Path(__file__).resolve().parent / "ui"
#: ``dws-nb serve``: kernels kept pre-heated, seconds before an idle kernel of a closed page
#: is shut down, and the longest time between two culling checks (s).
SERVE_POOL_SIZE = 1
SERVE_CULL_IDLE_S = 120.0
SERVE_CULL_INTERVAL_S = 30
#: Lab extensions the app's page does not need (Notebook 7's logs an error in Voila; the
#: Voila-preview button and code highlighting have nothing to do on it): fewer scripts to load.
SERVE_SKIP_EXTENSIONS = ("@jupyter-notebook/lab-extension", "@voila-dashboards/jupyterlab-preview",
                         "jupyterlab_pygments")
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


def sweep_rows(beta: np.ndarray, params: dict[str, float]) -> list[dict]:
    """One row per beta with the branch tracked by continuity (see ``paper.sweep_paper``)."""
    rows = []
    for r in paper.sweep_paper(beta, params):
        row = {"beta": float(r.params["beta"]), "status": r.status, "n_solutions": int(r.n_solutions)}
        row.update({n: _num(v) for n, v in r.unknowns.items()})
        row["residual"] = _num(r.residual)
        row["points"] = {n: _point(v) for n, v in r.points.items()}
        rows.append(row)
    return rows


def rows_csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    point_cols = [f"{n}_{c}" for n in paper.POINTS for c in "xyz"]
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*SWEEP_COLUMNS, *point_cols])
    for row in rows:
        flat = [row[c] for c in SWEEP_COLUMNS]
        flat += [c for n in paper.POINTS for c in row["points"][n]]
        w.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v) for v in flat])
    return buf.getvalue()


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
    v = sub.add_parser("serve", help="serve the DWS Explorer with Voila and print its address")
    v.add_argument("--port", type=int, default=8866)
    v.add_argument("--host", default="127.0.0.1")
    v.add_argument("--notebook", default=None, help="the explorer notebook (default: the one shipped in dws_nb)")
    v.add_argument("--pool-size", type=int, default=SERVE_POOL_SIZE,
                   help="kernels kept pre-heated (the app already built) for the next pages; "
                        f"default {SERVE_POOL_SIZE}")
    v.add_argument("--cull-idle", type=float, default=SERVE_CULL_IDLE_S, metavar="SECONDS",
                   help="shut down the kernel of a closed page after this many idle seconds; "
                        f"default {SERVE_CULL_IDLE_S:g}")
    return ap


def explorer_notebook(path: str | None = None) -> Path:
    """The explorer notebook: ``path``, else the one shipped inside the package
    (``dws_nb/ui/app/DWS_Explorer.ipynb``; the repository's ``notebooks/DWS_Explorer.ipynb`` is a
    link to it), so ``dws-nb serve`` works from any directory after ``pip install``."""
    candidate = Path(path) if path is not None else UI_DIR / "app" / "DWS_Explorer.ipynb"
    if not candidate.is_file():
        raise UsageError(f"explorer notebook not found at {candidate}; pass --notebook PATH")
    return candidate


def serve_command(nb: Path, args) -> tuple[list[str], dict[str, str]]:
    """The Voila command line and environment of ``dws-nb serve``.

    Pre-heated kernels (Voila's pool: the notebook already ran when a page arrives), the
    kernels of closed pages culled after ``--cull-idle`` seconds, and the ``dws`` page
    template shipped in the package (Voila's lab page without its icon-font CDN links, so a
    page loads nothing from the internet).
    """
    if args.pool_size < 0:
        raise UsageError(f"--pool-size must be >= 0, got {args.pool_size}")
    if not (math.isfinite(args.cull_idle) and args.cull_idle > 0):
        raise UsageError(f"--cull-idle must be a positive number of seconds, got {args.cull_idle}")
    pools = json.dumps({"default": {"pool_size": args.pool_size}})
    interval = max(1, min(SERVE_CULL_INTERVAL_S, int(args.cull_idle)))
    cmd = [sys.executable, "-m", "voila", str(nb), "--no-browser", f"--port={args.port}",
           f"--Voila.ip={args.host}", "--template=dws",
           f"--VoilaConfiguration.preheat_kernel={args.pool_size > 0}",
           f"--VoilaKernelManager.kernel_pools_config={pools}",
           f"--MappingKernelManager.cull_idle_timeout={args.cull_idle:g}",
           f"--MappingKernelManager.cull_interval={interval}",
           "--MappingKernelManager.cull_connected=False",
           *(f"--VoilaConfiguration.extension_denylist={name}" for name in SERVE_SKIP_EXTENSIONS)]
    env = dict(os.environ)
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


def hardpoint_sweep_text(args) -> str:
    """``dws-nb sweep --design/--preset``: the sweep table as CSV or JSON."""
    if args.beta is not None or args.set:
        raise UsageError("--beta and --set are for --paper; a design is swept with --travel and --rack")
    if args.travel is None:
        raise UsageError("--travel START:STOP:STEP is required with --design/--preset (use 0:0:1 for a rack sweep)")
    travel = parse_range(args.travel, "--travel")
    rack = parse_range(args.rack, "--rack") if args.rack is not None else np.zeros(1)
    if travel.size * rack.size > MAX_SWEEP_ROWS:
        raise UsageError(f"--travel x --rack gives {travel.size * rack.size} rows; "
                         f"at most {MAX_SWEEP_ROWS} are allowed")
    table = sweep_design(load_source(args), travel, rack)
    return table.to_json() if args.format == "json" else table.to_csv()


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


#: Options whose value may start with "-" (a negative START), which argparse would
#: otherwise take for an option.
RANGE_OPTIONS = ("--beta", "--travel", "--rack")


def _join_range_values(argv: Sequence[str]) -> list[str]:
    out, items = [], list(argv)
    for k, item in enumerate(items):
        if k and items[k - 1] in RANGE_OPTIONS and out and out[-1] in RANGE_OPTIONS:
            out[-1] = f"{out[-1]}={item}"
        else:
            out.append(item)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(_join_range_values(sys.argv[1:] if argv is None else argv))
    try:
        if args.command == "serve":
            return serve(args)
        if args.command == "solve":
            result = paper.solve_paper(parse_sets(args.set))
            if args.format == "json":
                text = json.dumps(solve_json(result, args.all, args.outside), indent=2, allow_nan=False)
            else:
                text = solve_table(result, args.all, args.outside)
        elif args.command == "metrics":
            text = metrics_text(args)
        elif not args.paper:
            text = hardpoint_sweep_text(args)
        else:
            if args.travel is not None or args.rack is not None:
                raise UsageError("--travel and --rack are for --design/--preset; "
                                 "the paper's model is swept with --beta")
            if args.beta is None:
                raise UsageError("--beta START:STOP:STEP is required with --paper")
            params = parse_sets(args.set)
            if "beta" in params:
                raise UsageError("beta is swept by --beta; do not also --set it")
            rows = sweep_rows(parse_range(args.beta, "--beta"), params)
            text = json.dumps(rows, allow_nan=False) if args.format == "json" else rows_csv(rows)
    except ValueError as exc:  # UsageError, or the core's own check of a value
        print(f"dws-nb: error: {exc}", file=sys.stderr)
        return 2
    sys.stdout.write(text if text.endswith("\n") else text + "\n")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
