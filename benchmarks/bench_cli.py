"""Speed and memory of the command line's large sweeps: prints figures, asserts nothing.

    python benchmarks/bench_cli.py [--quick]

Each sweep runs ``python -m dws_nb.cli ...`` in a child process writing to a temporary
file; printed: rows, wall time, rows per second, output size, the child's peak resident
memory, each next to its target.  The CPU time (user + system) of the child is printed
too: on a shared machine it is the steadier figure.  The sweeps stream in blocks of ``cli.STREAM_ROWS``
rows, so the peak memory must not grow with the row count (compare the small and the
large run of each).  ``--quick`` runs the small ones only.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time

import numpy as np

import dws_nb

#: Targets: a 1e6-row sweep written in seconds, in bounded memory.
TARGET_S_PER_MILLION_ROWS = 30.0
TARGET_PEAK_MB = 1024.0

SWEEPS = [  # (what, argv of a small run, argv of a large run)
    ("paper sweep over beta (Table 2)",
     ["sweep", "--paper", "--beta", "0:0.29999:3e-6"],
     ["sweep", "--paper", "--beta", "0:2.999997:3e-6"]),
    ("hardpoint sweep, every row assembles (fs_front)",
     ["sweep", "--preset", "fs_front", "--travel=-30:30:0.06", "--rack=-25:25:0.5"],
     ["sweep", "--preset", "fs_front", "--travel=-30:30:0.06", "--rack=-24.95:24.95:0.05"]),
    ("hardpoint sweep of the issue, most rows out of reach (paper_baseline)",
     ["sweep", "--preset", "paper_baseline", "--travel", "0:99:0.1", "--rack=-5:5:0.1"],
     ["sweep", "--preset", "paper_baseline", "--travel", "0:99:0.1", "--rack=-50:50:0.1"]),
]


def run(argv: list[str]) -> tuple[int, float, float, int, float]:
    """Rows, wall and CPU seconds, bytes written and the child's own peak RSS (MB) of one CLI run."""
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-m", "dws_nb.cli", *argv], stdout=out, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)  # this child's own resource usage
        wall = time.perf_counter() - t0
        proc.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        message = err.read().decode().strip()
        if proc.returncode != 0 or message:
            raise SystemExit(f"dws-nb {' '.join(argv)}: exit {proc.returncode}, stderr: {message}")
        size = out.tell()
        out.seek(0)
        rows = sum(block.count(b"\n") for block in iter(lambda: out.read(1 << 24), b"")) - 1  # minus the header
    return rows, wall, usage.ru_utime + usage.ru_stime, size, usage.ru_maxrss / 1024.0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="the small runs only")
    args = ap.parse_args()
    print(f"dws_nb {dws_nb.__version__}, numpy {np.__version__}, Python {platform.python_version()}, "
          f"{platform.machine()}, {os.cpu_count()} cores")
    print(f"targets: <= {TARGET_S_PER_MILLION_ROWS:.0f} s per million rows, peak memory <= {TARGET_PEAK_MB:.0f} MB "
          "and not growing with the rows")
    for what, small, large in SWEEPS:
        for argv in ([small] if args.quick else [small, large]):
            rows, wall, cpu, size, peak = run(argv)
            per_million = wall / rows * 1e6
            print(f"{what}: dws-nb {' '.join(argv)}\n"
                  f"    {rows:>9,} rows in {wall:6.2f} s = {rows / wall:>9,.0f} rows/s "
                  f"({per_million:5.1f} s per million, target <= {TARGET_S_PER_MILLION_ROWS:.0f}; CPU {cpu:6.2f} s); "
                  f"{size / 1e6:7.1f} MB written; peak RSS {peak:6.0f} MB "
                  f"(target <= {TARGET_PEAK_MB:.0f})")


if __name__ == "__main__":
    main()
