"""A seeded fuzz suite: hostile values for every public entry, mutated design files, hostile
command lines (issue 9).

The invariant, every time: either a result whose every element has a status and a message,
or a ``ValueError``/``TypeError`` whose message names the input; never another exception,
never a numpy warning (pytest turns warnings into errors).  Every "ok" corner row keeps
every link length and the requested travel within :data:`LENGTH_TOL_MM` (checked here from
the points, independently of the solver) and has a tiny ``residual_mm``; every solved paper
row closes its six equations.

The default run takes a few seconds.  ``DWS_FUZZ_N=<cases per test>`` (default
:data:`DEFAULT_N`) runs longer, ``DWS_FUZZ_SEED=<int>`` draws other cases, e.g.
``DWS_FUZZ_N=5000 python -m pytest tests/test_fuzz.py``.
"""

from __future__ import annotations

import contextlib
import decimal
import fractions
import json
import os

import numpy as np
import pytest

import dws_nb
from dws_nb import cli, paper
from dws_nb.corner import design as D
from dws_nb.corner.solve import solve_lca_angle

DEFAULT_N = 60
N = int(os.environ.get("DWS_FUZZ_N", DEFAULT_N))
SEED = int(os.environ.get("DWS_FUZZ_SEED", 20261215))
#: The largest change of a link length or of the requested travel on an "ok" row (mm).
LENGTH_TOL_MM = 1e-6
#: The largest residual_mm on an "ok" row (mm).
RESIDUAL_TOL_MM = 1e-6
STATUSES = {"ok", "infeasible", "singular"}


def rng_for(name: str) -> np.random.Generator:
    return np.random.default_rng([SEED, *name.encode()])


# ----------------------------------------------------------------------------- value generators


def hostile_values() -> list:
    """Values no entry should take as a number (or only with a clear refusal)."""
    return [
        True, False, np.bool_(True), np.array([True, False]), "1.0", "abc", "", b"1", bytearray(b"2"), np.str_("3"),
        None, {}, {"a": 1}, [], [[]], [[1], [1, 2]], [1, "2"], [1, None], object(), 1 + 2j, np.complex128(1j),
        np.array([0.1 + 5j]), np.datetime64("2020-01-01"), np.timedelta64(3, "s"), fractions.Fraction(1, 3),
        decimal.Decimal("1.5"), float("nan"), float("inf"), -float("inf"), np.float32("nan"), 10**400, -10**400,
        [10**400], 1e308, -1e308, 1e154, 1e7, -2e6, 5e-324, -5e-324, np.array([1e-310]),
        np.array([np.iinfo(np.int64).min]), np.zeros((1,) * 33), np.zeros((1,) * 17), np.array([1.0, np.nan]),
        np.array([1, 2], dtype=object), np.array(["1.0"]), range(3), (x for x in (1.0, 2.0)),
    ]


def plausible_value(rng, low: float, high: float, scalar_only: bool = False):
    """A number or an array of numbers the door accepts, some at its edges."""
    kind = rng.integers(8)
    if kind == 0:
        return float(rng.choice([0.0, -0.0, dws_nb.geometry.MIN_MAGNITUDE, 1e6, -1e6, 1e-12]))
    if kind == 1:
        return int(rng.integers(-5, 6))
    if kind in (2, 3) or scalar_only:
        return float(rng.uniform(low, high))
    if kind == 4:
        return np.float32(rng.uniform(low, high))
    shape = tuple(int(s) for s in rng.integers(0, 4, size=rng.integers(1, 3)))
    return rng.uniform(low, high, size=shape)


def pick(rng, seq):
    return seq[int(rng.integers(len(seq)))]


def refusal_names(exc: BaseException, *names: str) -> None:
    """``exc`` is a ValueError/TypeError whose message names one of ``names``."""
    assert isinstance(exc, (ValueError, TypeError)), repr(exc)
    msg = str(exc)
    assert msg and any(n in msg for n in names), (names, msg)


@contextlib.contextmanager
def refused_or_done(*names: str):
    """Run the body; a ValueError/TypeError must name one of ``names``, any other error fails."""
    try:
        yield
    except (ValueError, TypeError) as exc:
        refusal_names(exc, *names)


# ----------------------------------------------------------------------------- invariants of results


def check_paper(r: paper.PaperSolution) -> None:
    status = np.atleast_1d(r.status).reshape(-1)
    assert set(status.tolist()) <= STATUSES
    messages = r.message if isinstance(r.message, list) else [r.message]
    assert len(messages) == status.size and all(isinstance(m, str) and m for m in messages)
    ok = np.atleast_1d(r.ok).reshape(-1)
    if ok.any():
        scale = max(1.0, *(float(np.max(np.abs(v))) for v in r.params.values()))
        res = np.abs(paper.deqs(r.params, r.unknowns)).max(axis=-1).reshape(-1)
        assert np.all(res[ok] <= 1e-9 * scale), res[ok].max()
        assert np.all(np.reshape(r.n_solutions, -1)[ok] >= 1)


_LINKS = [("lca_outer", "lca_front"), ("lca_outer", "lca_rear"), ("uca_outer", "uca_front"),
          ("uca_outer", "uca_rear"), ("tie_outer", "tie_inner"), ("uca_outer", "lca_outer"),
          ("tie_outer", "lca_outer"), ("tie_outer", "uca_outer"), ("wheel_center", "lca_outer")]


def check_corner(pose, design: D.Design, travel=None) -> None:
    """Statuses and messages per element; on ok rows every link length, the travel (when it
    was requested) and the rack kept, and a tiny residual."""
    status = np.atleast_1d(pose.status).reshape(-1)
    assert set(status.tolist()) <= STATUSES
    messages = pose.message if isinstance(pose.message, list) else [pose.message]
    assert len(messages) == status.size and all(isinstance(m, str) for m in messages)
    assert all(m for m, s in zip(messages, status) if s != "ok"), "a non-ok row needs its reason"
    ok = status == "ok"
    if not ok.any():
        return
    p = {n: v.reshape(-1, 3) for n, v in pose.points.items()}
    fixed = {n: getattr(design, n) for n in ("lca_front", "lca_rear", "uca_front", "uca_rear")}
    for a, b in _LINKS:
        pa = p[a][ok]
        pb = fixed[b][None] if b in fixed else p[b][ok]
        want = np.linalg.norm(getattr(design, a) - getattr(design, b))
        err = np.abs(np.linalg.norm(pa - pb, axis=-1) - want)
        assert np.all(err <= LENGTH_TOL_MM), (a, b, err.max())
    if travel is not None:
        got = p["wheel_center"][ok][:, 2] - design.wheel_center[2]
        want = np.broadcast_to(np.asarray(travel, dtype=float), np.shape(pose.status)).reshape(-1)[ok]
        assert np.all(np.abs(got - want) <= LENGTH_TOL_MM), np.abs(got - want).max()
    rack = np.broadcast_to(np.asarray(pose.rack_mm, dtype=float), np.shape(pose.status)).reshape(-1)[ok]
    assert np.all(np.abs(p["tie_inner"][ok][:, 1] - design.tie_inner[1] - rack) <= LENGTH_TOL_MM)
    assert np.all(np.reshape(pose.residual_mm, -1)[ok] <= RESIDUAL_TOL_MM)


# ----------------------------------------------------------------------------- the paper's entries


def test_fuzz_solve_paper():
    rng = rng_for("solve_paper")
    bad = hostile_values()
    names = paper.PARAMETER_NAMES
    for _ in range(N * 3):
        name = pick(rng, names)
        p = paper.PARAMETER_BY_NAME[name]
        value = pick(rng, bad) if rng.random() < 0.5 else plausible_value(rng, 1.5 * p.low, 1.5 * p.high)
        how = rng.integers(3)
        with refused_or_done(name, "params", "broadcast"):
            if how == 0:
                r = dws_nb.solve_paper(**{name: value})
            elif how == 1:
                r = dws_nb.solve_paper({name: value})
            else:  # two parameters at once, perhaps arrays of different shapes
                other = pick(rng, names)
                r = dws_nb.solve_paper({name: value}, **{other: plausible_value(rng, -3.0, 3.0)})
            check_paper(r)


def test_fuzz_previous_is_a_preference_never_a_cause():
    rng = rng_for("previous")
    bad = hostile_values()
    for _ in range(N):
        beta = float(rng.uniform(-1.3, 0.7))
        ref = dws_nb.solve_paper(beta=beta)
        kind = rng.integers(4)
        if kind == 0:
            previous = pick(rng, bad)
        elif kind == 1:
            previous = dict(zip(paper.UNKNOWNS, [pick(rng, bad) if rng.random() < 0.3 else 0.1 for _ in range(6)]))
        elif kind == 2:
            previous = rng.choice([1.0, 1e3, 1e6]) * rng.uniform(-1, 1, size=6)
            previous[rng.random(6) < 0.2] = np.nan
        else:
            previous = rng.uniform(-1, 1, size=tuple(int(s) for s in rng.integers(1, 4, size=2)) + (6,))
        with refused_or_done("previous"):
            r = dws_nb.solve_paper(beta=beta, previous=previous)
            check_paper(r)
            assert (r.status, r.n_solutions) == (ref.status, ref.n_solutions)  # only the choice may change


def test_fuzz_track_and_sweep_paper():
    rng = rng_for("track")
    bad = hostile_values()
    for _ in range(N):
        if rng.random() < 0.5:
            beta = pick(rng, bad)
        else:
            beta = rng.uniform(-1.5, 1.0, size=int(rng.integers(0, 6)))
        params = pick(rng, [None, {}, {"xRodout": pick(rng, bad)}, {"xRodout": float(rng.uniform(1.0, 2.5))},
                            "abc", [("beta", 0.1)], 5])
        previous = pick(rng, [None, np.zeros(6), np.full(6, 1e308), np.full(6, np.nan), pick(rng, bad)])
        with refused_or_done("beta", "params", "xRodout", "previous"):
            tracked, counts = dws_nb.track_paper(beta, params, previous=previous)
            assert tracked.shape == (np.size(beta), 6) and counts.shape == (np.size(beta),)
            rows = dws_nb.sweep_paper(beta, params, previous=previous)
            for row, count in zip(rows, counts):
                check_paper(row)
                assert row.n_solutions == count


# ----------------------------------------------------------------------------- the corner's entries


def moved_design(rng) -> D.Design:
    """A preset with every hardpoint moved by up to 30 mm (the issue's random designs),
    redrawn until it validates."""
    for _ in range(100):
        base = dws_nb.load_preset(pick(rng, D.PRESETS))
        moved = {n: p + rng.uniform(-30.0, 30.0, 3) for n, p in base.hardpoints.items()}
        try:
            return D.dataclasses.replace(base, **moved)
        except ValueError:
            continue
    raise AssertionError("no valid moved design in 100 draws")


def test_fuzz_solve_corner_and_lca_angle():
    rng = rng_for("corner")
    bad = hostile_values()
    for _ in range(N):
        d = moved_design(rng)
        travel = pick(rng, bad) if rng.random() < 0.3 else plausible_value(rng, -150.0, 150.0)
        rack = pick(rng, bad) if rng.random() < 0.3 else plausible_value(rng, -60.0, 60.0)
        with refused_or_done("travel_mm", "rack_mm"):
            check_corner(dws_nb.solve_corner(d, travel, rack), d, travel)
        angle = pick(rng, bad) if rng.random() < 0.3 else plausible_value(rng, -1.0, 1.0)
        with refused_or_done("lca_angle_rad", "rack_mm"):
            check_corner(solve_lca_angle(d, angle, rack), d)


def test_fuzz_sweep_and_design_metrics():
    rng = rng_for("sweep")
    bad = hostile_values()
    for _ in range(N // 2 + 1):
        d = moved_design(rng)
        travel = pick(rng, bad) if rng.random() < 0.3 else rng.uniform(-120.0, 120.0, size=int(rng.integers(1, 9)))
        rack = pick(rng, bad) if rng.random() < 0.3 else rng.uniform(-50.0, 50.0, size=int(rng.integers(1, 4)))
        grid = bool(rng.integers(2))
        with refused_or_done("travel_mm", "rack_mm"):
            table = dws_nb.sweep(d, travel, rack, grid=grid, include_points=True)
            assert set(table["status"].tolist()) <= STATUSES
            bad_rows = table["status"] != "ok"
            assert all(m for m in table["message"][bad_rows])
            json.loads(table.to_json())  # NaN is null: strict JSON
            assert table.to_csv().count("\n") == table.n_rows + 1
        metrics = dws_nb.design_metrics(d)
        assert np.isfinite(metrics["camber_deg"])


def test_fuzz_design_values():
    """Hostile values for every field of a Design (``dataclasses.replace`` validates like a file)."""
    rng = rng_for("design values")
    bad = hostile_values()
    fields = [*D.POINT_NAMES, *D.DAMPER_POINT_NAMES, "loaded_radius", "corner", "name", "damper_outer_on", "vehicle"]
    for _ in range(N):
        d = moved_design(rng)
        key = pick(rng, fields)
        value = pick(rng, bad) if rng.random() < 0.6 else [pick(rng, bad), 0.0, 0.0]
        try:
            changed = D.dataclasses.replace(d, **{key: value})
        except ValueError as exc:
            refusal_names(exc, key)
            continue
        check_corner(dws_nb.solve_corner(changed, 10.0, 0.0), changed, 10.0)
    for entry in (dws_nb.design_metrics, dws_nb.sweep, dws_nb.solve_corner):
        for design in (None, "fs_front", {}, D.design_to_dict(dws_nb.load_preset("fs_front"))):
            with pytest.raises(ValueError, match="design must be a dws_nb Design"):
                entry(design)


# ----------------------------------------------------------------------------- design files


_HOSTILE_JSON = ["[]", "{}", '"text"', "true", "null", "1e400", "NaN", "Infinity", "-Infinity", "1" + "0" * 400,
                 "[1, 2]", "[1, 2, 3, 4]", '["1", "2", "3"]', "[[1, 2, 3]]", "[true, 0, 0]", "[1e20, 0, 0]",
                 "[0, 0, 1e5]", "-0.0", "1e-320", '{"x": [1, 2, 3]}']


def mutated_design_text(rng) -> str | bytes:
    d = moved_design(rng)
    data = D.design_to_dict(d)
    kind = rng.integers(12)
    if kind == 0:  # a deletion
        section = pick(rng, [data, data["hardpoints"], data["tire"]])
        section.pop(pick(rng, list(section)))
    elif kind == 1:  # a hostile value for a key, as JSON text
        path = pick(rng, [("corner",), ("units",), ("axes",), ("name",), ("tire",), ("hardpoints",),
                          ("damper_outer_on",), ("vehicle",), ("tire", "loaded_radius"),
                          ("hardpoints", pick(rng, list(data["hardpoints"]))),
                          ("hardpoints", pick(rng, list(data["hardpoints"])), int(rng.integers(3)))])
        marker = "__HOSTILE__"
        target = data
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = marker
        return json.dumps(data).replace(json.dumps(marker), pick(rng, _HOSTILE_JSON))
    elif kind == 2:  # coincident points
        a, b = rng.choice(list(data["hardpoints"]), size=2, replace=False)
        data["hardpoints"][a] = list(data["hardpoints"][b])
    elif kind == 3:  # collinear: an outer joint on its arm's pivot axis, or tie_outer on the steering axis
        hp = {k: np.array(v) for k, v in data["hardpoints"].items()}
        t = float(rng.uniform(-2, 3))
        if rng.random() < 0.5:
            arm = pick(rng, ["uca", "lca"])
            hp[f"{arm}_outer"] = hp[f"{arm}_front"] + t * (hp[f"{arm}_rear"] - hp[f"{arm}_front"])
        else:
            hp["tie_outer"] = hp["lca_outer"] + t * (hp["uca_outer"] - hp["lca_outer"])
        data["hardpoints"] = {k: v.tolist() for k, v in hp.items()}
    elif kind == 4:  # a huge or far coordinate
        data["hardpoints"][pick(rng, list(data["hardpoints"]))][int(rng.integers(3))] = float(
            pick(rng, [1e20, 1e17, -1e6, 6000.0, 1e5 + 1.0]))
    text = json.dumps(data, indent=int(rng.integers(0, 3)))
    if kind == 5:  # a duplicate key
        return text.replace('"units": "mm"', '"units": "mm", "units": "mm"', 1)
    if kind == 6:  # truncation
        return text[: int(rng.integers(0, len(text)))]
    if kind == 7:  # garbage bytes somewhere
        raw = bytearray(text.encode())
        at = int(rng.integers(0, len(raw)))
        raw[at:at] = rng.integers(0, 256, size=int(rng.integers(1, 8)), dtype=np.uint8).tobytes()
        return bytes(raw)
    if kind == 8:
        return "\ufeff" + text
    if kind == 9:  # deep nesting, in a value or as the whole file
        depth = int(rng.choice([9, 50, 100_000]))
        return pick(rng, ["[" * depth, text.replace('"mm"', "[" * depth + "]" * depth, 1)])
    if kind == 10:  # NaN and Infinity literals
        return text.replace(str(data["tire"]["loaded_radius"]), pick(rng, ["NaN", "Infinity", "-Infinity"]), 1)
    return text


def test_fuzz_design_files(tmp_path):
    rng = rng_for("design files")
    loaded = 0
    for k in range(N * 2):
        text = mutated_design_text(rng)
        path = tmp_path / f"d{k}.json"
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text, encoding="utf-8")
        try:
            d = dws_nb.load_design(path)
        except ValueError as exc:
            msg = str(exc)
            assert msg.startswith(str(path)) and "\n" not in msg, msg
            continue
        loaded += 1
        travel = rng.uniform(-100.0, 100.0, size=5)
        check_corner(dws_nb.solve_corner(d, travel, float(rng.uniform(-30, 30))), d, travel)
        if isinstance(text, str):  # the text API agrees with the file API
            assert D.design_json(D.design_from_json(text, source="t")) == D.design_json(d)
    assert loaded, "no mutation left a loadable design: the generator is broken"


# ----------------------------------------------------------------------------- the command line


_RANGE_TOKENS = ["0", "1", "-1", "0.5", "-0.5", "10", "1e308", "-1e308", "1e400", "nan", "inf", "-inf", "", "abc",
                 "1e-320", "0x10", "1_0", "\u0661", " 2 ", "-0", "9" * 400, "1e6", "2e6"]
_SET_VALUES = ["0.1", "nan", "inf", "1e400", "1e308", "", "abc", "5e-324", "-0", "1e6", "1e7", "True"]


def hostile_range(rng) -> str:
    parts = [pick(rng, _RANGE_TOKENS) for _ in range(int(pick(rng, [3, 3, 3, 2, 4])))]
    return ":".join(parts)


def small_enough(text: str) -> bool:
    """Keep the fuzz fast: ranges the CLI would accept with more than 50 values are redrawn."""
    try:
        return cli.parse_range(text, "x").size <= 50
    except ValueError:
        return True


def hostile_argv(rng) -> list[str]:
    def rng_range():
        while True:
            r = hostile_range(rng)
            if small_enough(r):
                return r

    cmd = rng.integers(4)
    fmt = ["--format", pick(rng, ["csv", "json", "table", "xml"])] if rng.random() < 0.5 else []
    sets = []
    for _ in range(int(rng.integers(0, 3))):
        name = pick(rng, [*paper.PARAMETER_NAMES, "nosuch", "", "beta"])
        sets += ["--set", f"{name}={pick(rng, _SET_VALUES)}" if rng.random() < 0.9 else name]
    if cmd == 0:
        return ["solve", *sets, *fmt] + (["--all"] if rng.random() < 0.3 else [])
    if cmd == 1:
        return ["sweep", "--paper", f"--beta={rng_range()}", *sets, *fmt]
    source = pick(rng, [["--preset", pick(rng, [*D.PRESETS, "nope", ""])], ["--design", "/dev/zero"],
                        ["--design", "/nonexistent.json"], ["--design", "/"]])
    if cmd == 2:
        return ["sweep", *source, f"--travel={rng_range()}"] + (
            [f"--rack={rng_range()}"] if rng.random() < 0.5 else []) + fmt
    return ["metrics", *source, *fmt]


def test_fuzz_cli(capsys):
    rng = rng_for("cli")
    for _ in range(N * 2):
        argv = hostile_argv(rng)
        try:
            code = cli.main(argv)
        except SystemExit as exc:  # argparse's own usage error: usage line(s) then one error line
            out, err = capsys.readouterr()
            last = err.strip().splitlines()[-1]
            assert exc.code == 2 and out == "" and last.startswith("dws-nb") and ": error: " in last, (argv, err)
            continue
        out, err = capsys.readouterr()
        if code == 2:
            assert out == "" and err.count("\n") == 1 and err.startswith("dws-nb: error:"), (argv, err)
            continue
        assert code == 0 and err == "", (argv, code, err)
        if "json" in argv:
            json.loads(out)
        elif argv[0] == "sweep":
            assert out.count("\n") >= 2 and "status" in out.splitlines()[0]
        else:
            assert "status" in out


def test_fuzz_cli_design_files(tmp_path, capsys):
    """Mutated design files through ``dws-nb metrics`` and ``sweep``: exit 0, or 2 with one line."""
    rng = rng_for("cli design files")
    for k in range(N):
        text = mutated_design_text(rng)
        path = tmp_path / f"c{k}.json"
        path.write_bytes(text if isinstance(text, bytes) else text.encode())
        argv = pick(rng, [["metrics", "--design", str(path)],
                          ["sweep", "--design", str(path), "--travel=-50:50:25", "--format", "json"]])
        code = cli.main(argv)
        out, err = capsys.readouterr()
        if code == 2:
            assert out == "" and err.count("\n") == 1 and str(path) in err, err
        else:
            assert code == 0 and err == "" and out
            if "json" in argv:
                assert all(r["status"] in STATUSES for r in json.loads(out))
