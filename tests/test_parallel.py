"""Worker processes for array solves: the same result as one process, failures redone, no child left."""

import os
import sys

import numpy as np
import pytest

import dws_nb
from dws_nb import _parallel, paper
from dws_nb.paper import solve as paper_solve

needs_fork = pytest.mark.skipif(not _parallel.can_fork(), reason="forks only on Linux without other threads")


def _children() -> list[int]:
    """Processes (zombies included) whose parent is this one."""
    me, found = os.getpid(), []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:  # gone meanwhile
                continue
            if int(fields[1]) == me:
                found.append(int(entry))
    return found


def _fill(arr, lo, width=10):
    arr[lo:lo + width] = np.arange(lo, lo + width) ** 2


@needs_fork
def test_blocks_written_by_children_are_seen_by_the_parent():
    (arr,) = _parallel.shared_empty([((1000,), np.float64)])
    _parallel.run_blocks(lambda lo: _fill(arr, lo), range(0, 1000, 10), 3)
    assert np.array_equal(arr, np.arange(1000.0) ** 2)
    assert _children() == []


@needs_fork
def test_a_failing_child_has_its_blocks_solved_again_by_the_parent():
    parent = os.getpid()
    (arr,) = _parallel.shared_empty([((1000,), np.float64)])

    def flaky(lo):
        if os.getpid() != parent and lo == 510:
            raise RuntimeError("only in the child")
        _fill(arr, lo)

    _parallel.run_blocks(flaky, range(0, 1000, 10), 2)
    assert np.array_equal(arr, np.arange(1000.0) ** 2)
    assert _children() == []


@needs_fork
def test_an_error_is_raised_in_the_parent_and_no_child_is_left():
    (arr,) = _parallel.shared_empty([((1000,), np.float64)])

    def bad(lo):
        if lo == 990:  # a child's block: raised again when the parent redoes it
            raise ValueError("block 990")
        _fill(arr, lo)

    with pytest.raises(ValueError, match="block 990"):
        _parallel.run_blocks(bad, range(0, 1000, 10), 2)
    assert _children() == []


@needs_fork
def test_an_interrupt_in_the_parent_kills_and_reaps_the_children():
    parent = os.getpid()

    def slow(lo):
        if os.getpid() == parent:
            raise KeyboardInterrupt
        import time
        time.sleep(30)  # a child still busy when the parent is interrupted

    with pytest.raises(KeyboardInterrupt):
        _parallel.run_blocks(slow, range(0, 40, 10), 4)
    assert _children() == []


@needs_fork
def test_processes_give_the_result_of_one_process_bit_for_bit(monkeypatch):
    rng = np.random.default_rng(11)
    n = 40_000
    random = {p.name: np.clip(p.baseline + rng.uniform(-1, 1, n) * (p.high - p.low) * 0.1, p.low, p.high)
              for p in paper.PARAMETERS}
    previous = np.where(np.arange(n)[:, None] % 3 == 0, rng.uniform(-0.5, 0.5, (n, 6)), np.nan)
    monkeypatch.setattr(paper_solve, "CHUNK", 1024)
    for kwargs in ({"beta": np.linspace(-1.2, 0.6, n)}, random, {**random, "previous": previous}):
        monkeypatch.setattr(paper_solve, "WORKERS", 1)
        one = dws_nb.solve_paper(**kwargs)
        monkeypatch.setattr(paper_solve, "WORKERS", 2)
        monkeypatch.setattr(paper_solve, "PARALLEL_MIN", 0)
        calls = []
        monkeypatch.setattr(paper_solve, "run_blocks", lambda *a: calls.append(1) or _parallel.run_blocks(*a))
        many = dws_nb.solve_paper(**kwargs)
        assert calls == [1]  # the forked path did run
        for attr in ("status_code", "n_solutions", "_chosen", "residual", "angles_unique"):
            np.testing.assert_array_equal(getattr(many, attr), getattr(one, attr), err_msg=attr)
        for name in paper.UNKNOWNS:
            np.testing.assert_array_equal(many.unknowns[name], one.unknowns[name], err_msg=name)
        for name in paper.POINTS:
            np.testing.assert_array_equal(many.points[name], one.points[name], err_msg=name)
    assert _children() == []


def test_small_arrays_and_one_worker_stay_in_this_process(monkeypatch):
    monkeypatch.setattr(paper_solve, "run_blocks", lambda *a: pytest.fail("forked"))
    dws_nb.solve_paper(beta=np.linspace(-1, 0, paper_solve.PARALLEL_MIN - 1))
    monkeypatch.setattr(paper_solve, "WORKERS", 1)
    dws_nb.solve_paper(beta=np.linspace(-1, 0, paper_solve.PARALLEL_MIN + 1))


def test_no_fork_while_another_thread_runs():
    import threading

    stop = threading.Event()
    t = threading.Thread(target=stop.wait)
    t.start()
    try:
        assert not _parallel.can_fork()
    finally:
        stop.set()
        t.join()


def test_no_fork_when_someone_else_may_reap_the_children():
    import signal

    old = signal.signal(signal.SIGCHLD, signal.SIG_IGN)
    try:
        assert not _parallel.can_fork()
    finally:
        signal.signal(signal.SIGCHLD, old)
    assert _parallel.can_fork() == sys.platform.startswith("linux")
