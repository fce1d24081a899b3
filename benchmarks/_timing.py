"""The one timing helper of the benchmark scripts."""

import time

import numpy as np


def median_s(fn, repeat: int, warmup: int = 20) -> float:
    """Median wall time of ``fn()`` over ``repeat`` calls, after ``warmup`` calls (s)."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))
