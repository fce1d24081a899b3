"""The one timing helper of the benchmark scripts."""

import time

import numpy as np


def median_s(fn, repeat: int, warmup: int = 20, clock=time.perf_counter) -> float:
    """Median time of ``fn()`` over ``repeat`` calls, after ``warmup`` calls (s): wall time,
    or this process's CPU time with ``clock=time.process_time``."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeat):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    return float(np.median(times))
