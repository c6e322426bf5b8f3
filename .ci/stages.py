"""Run make targets one after the other, then print how long each took.

``make test`` calls it with its stages: ``python3 .ci/stages.py make lint test-cpp ...``.
It stops at the first stage that fails and still prints the times so far. Each line has
the wall time and the CPU time (user + system, of the stage's processes): on a shared
machine the wall time grows with the other users' load, the CPU time much less, so
CPU / cores is a fair estimate of the wall time on an idle machine.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time


def cpu_seconds() -> float:
    """User + system time of the finished children so far."""
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def main(argv: list[str]) -> int:
    """Run ``argv[1:]`` with the make program ``argv[0]``; the first failing status, or 0."""
    make, *stages = argv
    rows = []
    status = 0
    for stage in stages:
        wall, cpu = time.monotonic(), cpu_seconds()
        status = subprocess.call([make, "--no-print-directory", stage])
        rows.append((stage, time.monotonic() - wall, cpu_seconds() - cpu, status))
        if status != 0:
            break
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"\nmake test, time of each stage (load average now {load}, {os.cpu_count()} cores):")
    print(f"  {'stage':<14} {'wall':>8} {'CPU':>8}")
    for stage, wall, cpu, code in rows:
        failed = "  FAILED" if code else ""
        print(f"  {stage:<14} {wall / 60:6.1f} min {cpu / 60:6.1f} min{failed}")
    total_wall = sum(r[1] for r in rows)
    total_cpu = sum(r[2] for r in rows)
    print(f"  {'total':<14} {total_wall / 60:6.1f} min {total_cpu / 60:6.1f} min")
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
