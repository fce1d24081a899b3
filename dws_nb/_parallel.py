"""Blocks of one array computation on several cores: forked worker processes, shared memory.

Threads do not pay for the paper solver's blocks: the Python between two numpy calls
holds the GIL, and on blocks of ``paper.solve.CHUNK`` elements the hand-offs cost more than a
second core gives (measured: two threads solve slower than one).  Processes do not share a GIL, so
:func:`run_blocks` forks ``workers - 1`` children and takes a share itself; each solves
its blocks (every ``workers``-th, so a sweep's cheap and dear stretches are shared out)
and writes its slices of the outputs, which :func:`shared_empty` placed in one anonymous
shared mapping before the fork: nothing is pickled or copied back, and the inputs are
the parent's own arrays, inherited by the fork.

Forking is used only where it is safe (:func:`can_fork`): on Linux, when this process
runs no other Python thread (a Jupyter kernel does: it then stays on one core) and
leaves SIGCHLD alone; the children run nothing but the numpy calls of the blocks and
leave by ``os._exit``.  A child that fails (an exception, a signal) has its blocks solved again by the parent,
so the error is raised here with its own traceback; on any exception in the parent
(KeyboardInterrupt included) the children are killed and reaped, so none is left behind.
"""

from __future__ import annotations

import mmap
import os
import signal
import sys
import threading
import warnings
from typing import Callable, Sequence

import numpy as np

#: Alignment of each array in a shared mapping (bytes, a cache line).
_ALIGN = 64


def can_fork() -> bool:
    """Whether :func:`run_blocks` may fork here: Linux, no other Python thread running, and
    SIGCHLD left at its default (a handler or SIG_IGN could reap the children first, and
    their exit status, which says whether their blocks were solved, would be lost)."""
    return (sys.platform.startswith("linux") and hasattr(os, "fork") and threading.active_count() == 1
            and signal.getsignal(signal.SIGCHLD) == signal.SIG_DFL)


def shared_empty(specs: Sequence[tuple[tuple, object]]) -> list[np.ndarray]:
    """Uninitialised arrays ``(shape, dtype)`` in one anonymous shared mapping.

    Writes made by a forked child are seen by the parent.  The mapping lives as long as
    any of the arrays does.
    """
    layout, size = [], 0
    for shape, dtype in specs:
        dtype = np.dtype(dtype)
        count = int(np.prod(shape, dtype=np.int64))
        layout.append((shape, dtype, count, size))
        size += -(-count * dtype.itemsize // _ALIGN) * _ALIGN
    buf = mmap.mmap(-1, max(size, 1))  # MAP_SHARED | MAP_ANONYMOUS
    return [np.frombuffer(buf, dtype, count, offset).reshape(shape) for shape, dtype, count, offset in layout]


def run_blocks(fn: Callable[[int], None], starts: Sequence[int], workers: int) -> None:
    """``fn(start)`` for every start, on ``workers`` processes (this one and forked children).

    ``fn`` must write its results only into arrays made by :func:`shared_empty` (a
    child's other effects are lost) and only to its own block of them.  Call only when
    :func:`can_fork` is True.
    """
    shares = [starts[w::workers] for w in range(workers)]
    children: dict[int, Sequence[int]] = {}
    redo: list[int] = []
    try:
        for share in shares[1:]:
            if not share:
                continue
            with warnings.catch_warnings():
                # Python 3.12+ warns of a fork while other threads exist; those are the BLAS
                # library's idle pool (no other Python thread runs: can_fork), and the child
                # runs only numpy's elementwise calls, then os._exit
                warnings.simplefilter("ignore", DeprecationWarning)
                pid = os.fork()
            if pid == 0:  # pragma: no cover - the child (its coverage is not collected)
                _child(fn, share)
            children[pid] = share
        for start in shares[0]:
            fn(start)
        for pid in list(children):
            _, status = os.waitpid(pid, 0)
            if os.waitstatus_to_exitcode(status) != 0:
                redo.extend(children[pid])
            del children[pid]
    finally:
        for pid in children:  # only on an exception: stop and reap every child still known
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except (ProcessLookupError, ChildProcessError):  # pragma: no cover - already reaped
                pass
    for start in redo:  # a child failed: solve its blocks here, raising its error if it recurs
        fn(start)


def _child(fn: Callable[[int], None], share: Sequence[int]) -> None:  # pragma: no cover - runs in the child
    """A forked child's life: its blocks, then ``os._exit`` (0 on success, 1 on any error)."""
    status = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_DFL)  # Ctrl-C ends it at once; the parent reaps it
        for start in share:
            fn(start)
        status = 0
    except BaseException:  # the parent solves these blocks again and raises the error there
        pass
    finally:
        os._exit(status)
