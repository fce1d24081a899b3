"""``solve_paper``: the paper's six constraint equations solved exactly inside ``cons``.

One parameter set runs :mod:`.scalar` (the kernel written out in :mod:`math`); arrays run
the kernel in cache-sized blocks on every core (worker processes, see
:mod:`dws_nb._parallel`).  :func:`track_paper` and :func:`sweep_paper` follow one branch
over a sequence of ``beta`` by continuity.
"""

from __future__ import annotations

from operator import itemgetter
import os
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import _ops as V
from .._parallel import can_fork, run_blocks, shared_empty
from .kernel import _FIXED, _candidates, _kernel, _solve
from ..geometry import MAX_MAGNITUDE, MIN_MAGNITUDE, as_finite
from .model import POINTS, UNKNOWNS, _mapping, resolve_params
from .scalar import solve_flat
from .result import RULE_CONTINUITY, RULE_NEUTRAL, PaperSolution, _made

Array = NDArray[np.float64]

def solve_paper(params: Mapping[str, ArrayLike] | None = None, *, previous: ArrayLike | Mapping | None = None,
                **overrides: ArrayLike) -> PaperSolution:
    """Solve the paper's six constraint equations exactly, inside the domain ``cons``.

    Parameters
    ----------
    params : mapping of Table 2 names to values, optional
        Starts from the Table 2 baseline; ``params`` then ``overrides`` replace values.
        Any value may be an array; all broadcast together to one shape ``S``.
    previous : mapping of the six unknowns, or array ``(..., 6)`` in ``UNKNOWNS`` order
        A previous solution (a slider being dragged, a sweep): the in-domain solution
        closest to it is chosen (rule ``"continuity"``).  Without it the one closest to
        the paper's all-zero neutral angles is chosen (rule ``"neutral"``).  Equal
        distances go to the first candidate in enumeration order.
    **overrides : Table 2 names with scalar or array values.

    Returns
    -------
    PaperSolution
        ``status`` (ok / infeasible / singular), ``unknowns``, ``points``,
        ``solutions`` (every in-domain assembly, scalar input), ``residual``, ``message``.

    Raises
    ------
    TypeError
        ``params`` is not a mapping (or None).
    ValueError
        An unknown parameter name, a value the number door refuses (not a real number, not
        finite, beyond ``MAX_MAGNITUDE``: see :func:`dws_nb.geometry.as_finite`), shapes
        that do not broadcast or broadcast beyond ``MAX_ELEMENTS``, or a malformed
        ``previous``.  A NaN in ``previous`` means no preference.
    """
    p = resolve_params(params, **overrides)
    rule = RULE_NEUTRAL if previous is None else RULE_CONTINUITY
    if not isinstance(p["beta"], np.ndarray):
        ref = _reference(previous, ())
        # the points as 33 floats, packed into arrays when they are first read
        status, unknowns, n_solutions, chosen, flat, residual, unique, found = solve_flat(p, ref)
        return _made(PaperSolution, params=p, status_code=status, unknowns=unknowns, _points=None,
                     residual=residual, n_solutions=n_solutions, angles_unique=unique, rule=rule, _ref=ref,
                     _chosen=chosen, _found=tuple(found), _chosen_points=flat)
    shape = p["beta"].shape
    ref = _reference(previous, shape)
    out, points = _solve_chunks(p, ref, shape)
    return _made(  # per-solution listings (_found, _chosen_points) are for scalar input
        PaperSolution, params=p, status_code=out["status"], unknowns=out["unknowns"], _points=points,
        residual=out["residual"], n_solutions=out["n_solutions"], angles_unique=out["angles_unique"],
        rule=rule, _ref=ref, _chosen=out["chosen"], _found=None, _chosen_points=None,
    )


#: Processes that solve blocks in parallel in array mode: one per core this process may
#: use; 1 stays on one core (as ``benchmarks/bench_paper.py --workers`` does).  See
#: :mod:`dws_nb._parallel` for where and how it forks (elsewhere: one core).
WORKERS = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
#: Elements solved per block in array mode: blocks whose temporaries stay in the core's
#: cache run several times faster than whole million-element arrays (16384 measured best
#: here, 5-10% ahead of 8192 and of 32768; smaller blocks pay numpy's per-call overhead).
CHUNK = 16384
#: Arrays of fewer elements are solved in this process alone: forking a child and reaping
#: it cost about 3 ms here (4 ms with 400 MB resident), the time of some 7,000 solves.
PARALLEL_MIN = 65536

#: The per-element outputs besides the unknowns and points, with their dtypes (``chosen``, the
#: internal candidate number 0-15, in one byte: fewer bytes per solve to write; ``n_solutions``,
#: public, stays int64 although it is 0-4: ``r.n_solutions * 100`` must not wrap around).
_OUTPUTS = (("status", np.int8), ("n_solutions", np.int64), ("chosen", np.int8), ("residual", np.float64),
            ("angles_unique", np.bool_))


def _solve_chunks(p: Mapping[str, Array], ref: tuple, shape: tuple) -> tuple[dict, dict]:
    """:func:`_solve` over arrays of shape ``shape``, block by block on ``WORKERS`` processes.

    A parameter (or reference angle) that is one value broadcast to the shape (stride 0, as
    ``resolve_params`` makes every scalar) enters the kernel as a Python float, so what
    depends on such values only is computed once, not per element; a point that depends on
    such values only (a chassis point, ``LCAinF``) is returned as that one value broadcast to
    ``shape + (3,)`` (read-only), not written out per element.  The blocks are the same
    however many processes solve them, so the result does not depend on ``WORKERS``.
    """
    size = int(np.prod(shape))

    def flat(a: Array):
        return float(a.flat[0]) if size and not any(a.strides) else a.reshape(-1)

    def block(a, sl: slice):
        return a[sl] if isinstance(a, np.ndarray) else a

    flat_p = {n: flat(a) for n, a in p.items()}
    flat_ref = tuple(flat(np.asarray(r)) for r in ref)

    def solve(lo: int) -> dict:
        sl = slice(lo, min(lo + CHUNK, size))
        return _solve(V.ARRAY, {n: block(a, sl) for n, a in flat_p.items()}, tuple(block(r, sl) for r in flat_ref))

    starts = range(0, size, CHUNK)
    first = solve(0) if size else None
    # the fixed points (of the parameters alone) that are one value for every element
    constant = {} if first is None else {n: v for n, v in first["points"].items()
                                         if n in _FIXED and not any(isinstance(x, np.ndarray) for x in v)}
    per_element = [n for n in POINTS if n not in constant]
    workers = min(WORKERS, len(starts))
    parallel = workers > 1 and size >= PARALLEL_MIN and can_fork()
    specs = ([((size,), dtype) for _, dtype in _OUTPUTS] + [((size,), np.float64)] * len(UNKNOWNS)
             + [((3, size), np.float64)] * len(per_element))
    arrays = shared_empty(specs) if parallel else [np.empty(shape_, dtype) for shape_, dtype in specs]
    out = dict(zip((key for key, _ in _OUTPUTS), arrays))
    out["unknowns"] = dict(zip(UNKNOWNS, arrays[len(_OUTPUTS):]))
    points = dict(zip(per_element, arrays[len(_OUTPUTS) + len(UNKNOWNS):]))

    def write(lo: int, got: dict) -> None:  # writes only its own block of the outputs
        sl = slice(lo, min(lo + CHUNK, size))
        for key, _ in _OUTPUTS:
            out[key][sl] = got[key]
        for n in UNKNOWNS:
            out["unknowns"][n][sl] = got["unknowns"][n]
        for n in per_element:
            v = got["points"][n]
            for j in range(3):
                points[n][j, sl] = v[j]

    if first is not None:
        write(0, first)
    rest, solve_block = starts[1:], lambda lo: write(lo, solve(lo))
    if parallel:
        run_blocks(solve_block, rest, workers)
    else:
        for lo in rest:
            solve_block(lo)
    for key, _ in _OUTPUTS:
        out[key] = out[key].reshape(shape)
    out["unknowns"] = {n: v.reshape(shape) for n, v in out["unknowns"].items()}
    points = {n: v.T.reshape(shape + (3,)) for n, v in points.items()}
    points.update((n, np.broadcast_to(np.array(v, dtype=np.float64), shape + (3,))) for n, v in constant.items())
    return out, {n: points[n] for n in POINTS}


def _reference(previous, shape: tuple) -> tuple:
    """The six reference angles for the choice, broadcast to ``shape`` (floats for ``()``).

    ``previous`` is a preference, never a cause: every value passes the number door
    (a real number within ``MAX_MAGNITUDE`` rad, else ``ValueError`` naming it), and a NaN
    (a failed solve's unknowns) means no preference: the neutral angle 0.  A finite
    ``previous`` can then only change which in-domain solution is chosen.
    """
    if previous is None:
        return (0.0,) * 6 if shape == () else (np.broadcast_to(0.0, shape),) * 6
    if type(previous) is dict and shape == ():  # the common case (a result's unknowns), kept fast
        plain = _plain_angles(previous)
        if plain is not None:
            return plain
    if isinstance(previous, Mapping):
        missing = [n for n in UNKNOWNS if n not in previous]
        if missing:
            raise ValueError(f"previous must name all six unknowns; missing {missing}")
        return tuple([_preference(previous[n], shape, n) for n in UNKNOWNS])
    arr = as_finite(previous, "previous", allow_nan=True)
    if arr.shape[-1:] != (6,):
        raise ValueError(f"previous must have shape (..., 6) in the order {UNKNOWNS}, got shape {arr.shape}")
    return tuple(_preference(arr[..., j], shape, given=arr.shape) for j in range(6))


def _plain_angles(previous: dict) -> tuple | None:
    """The six angles of a dict of plain floats that :func:`_preference` takes as they are
    (NaN -> 0), or None if any is missing or needs its checks (:func:`_preference` and the
    number door are the definition; the two loops here are its fast spelling for six
    floats, held to it by test_the_fast_check_of_a_previous_dict_takes_what_the_full_check_takes)."""
    try:
        angles = _get_unknowns(previous)
    except KeyError:
        return None
    low, high = MIN_MAGNITUDE, MAX_MAGNITUDE
    for v in angles:  # the common case, kept fast: six floats the door takes as they are
        if type(v) is not float or not (low <= v <= high or -high <= v <= -low or v == 0.0):
            break
    else:
        return angles
    out = []  # a NaN (fails every comparison above), or a value to refuse
    for v in angles:
        if type(v) is not float or abs(v) > high or 0 < abs(v) < low:
            return None  # NaN passes both tests
        out.append(0.0 if v != v else v)
    return tuple(out)


_get_unknowns = itemgetter(*UNKNOWNS)


def _preference(value, shape: tuple, key: str | None = None, given: tuple | None = None):
    """One reference angle: NaN -> 0, broadcast to ``shape``; a Python float for ``()``.

    ``key``: the unknown's name for a mapping's value (None for an array ``previous``).
    """
    if type(value) is float and not abs(value) > MAX_MAGNITUDE and not 0 < abs(value) < MIN_MAGNITUDE and shape == ():
        return 0.0 if value != value else value  # the common case, kept fast (NaN passes both tests)
    label = "previous" if key is None else f"previous[{key!r}]"
    a = as_finite(value, label, allow_nan=True)
    try:
        a = np.broadcast_to(np.where(np.isnan(a), 0.0, a), shape)
    except ValueError:  # ``given``: the shape of an array ``previous`` (..., 6); None for a mapping's value
        if shape:
            want = f"broadcast to the parameters' shape {shape}" + (" (with a last axis of 6)" if given else "")
        else:
            want = ("be six values (shape (6,))" if given else "be one number") + " for scalar parameters"
        raise ValueError(f"{label} must {want}, got shape {given or a.shape}") from None
    return float(a) if shape == () else a


def track_paper(beta: ArrayLike, params: Mapping[str, ArrayLike] | None = None, *,
                previous: ArrayLike | Mapping | None = None, **overrides) -> tuple[Array, NDArray[np.int64]]:
    """Follow one branch over a 1-D sequence of ``beta``: unknowns ``(N, 6)``, counts ``(N,)``.

    Every point is enumerated in one vectorised call; then each point takes the in-domain
    solution closest to the one before (the first: closest to ``previous``, else to the
    neutral zero angles).  A point with no solution (NaN row) passes on the last solution
    found, so the branch is picked up again where the linkage re-assembles.
    """
    values = _betas(beta)
    fixed = resolve_params(_swept(params, overrides))
    if isinstance(fixed["beta"], np.ndarray):  # one array among them makes every value an array
        raise ValueError(f"only beta is swept: the other parameters must be scalars, got arrays of shape "
                         f"{fixed['beta'].shape}")
    cands, valid = _candidates(_kernel(V.ARRAY, resolve_params(fixed, beta=values), (0.0,) * 6))
    ref = np.asarray(_reference(previous, ()), dtype=np.float64)
    out = np.full((values.size, 6), np.nan)
    for k in range(values.size):
        if valid[k].any():
            options = cands[k][valid[k]]
            out[k] = ref = options[np.argmin(np.sum((options - ref) ** 2, axis=1))]
    return out, np.count_nonzero(valid, axis=-1)


def sweep_paper(beta: ArrayLike, params: Mapping[str, ArrayLike] | None = None, *,
                previous: ArrayLike | Mapping | None = None, **overrides) -> list[PaperSolution]:
    """One scalar :class:`PaperSolution` per ``beta``, on the branch :func:`track_paper` follows."""
    tracked, _ = track_paper(beta, params, previous=previous, **overrides)
    merged = _swept(params, overrides)
    return [solve_paper(merged, beta=float(b), previous=None if np.isnan(row[0]) else row)
            for b, row in zip(_betas(beta), tracked)]


def _betas(beta: ArrayLike) -> Array:
    """The swept ``beta``: a 1-D sequence of angles through the number door."""
    values = as_finite(beta, "beta")
    if values.ndim != 1:
        raise ValueError(f"beta must be a 1-D sequence of angles, got shape {values.shape}")
    return values


def _swept(params, overrides: dict) -> dict:
    """``params`` then ``overrides`` without ``beta``, which the sweep sets."""
    merged = dict(_mapping(params, "params"), **overrides)
    merged.pop("beta", None)
    return merged
