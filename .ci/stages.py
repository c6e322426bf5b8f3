"""Run make targets stage after stage, then print how long each took.

``make test`` calls it with its stages: ``python3 .ci/stages.py make lint test-cpp ...``.
A stage written ``a+b`` runs the targets ``a`` and ``b`` at once: ``a``'s output is shown as
it comes, ``b``'s is kept in ``build/stages/b.log`` and shown once both have ended (so that
the two never interleave). It stops after the first stage that fails and still prints the
times so far. Each line has the wall time and the CPU time (user + system, of the target's
processes): on a shared machine the wall time grows with the other users' load, the CPU time
much less, so CPU / cores is a fair estimate of the wall time on an idle machine.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

LOG_DIR = Path("build/stages")


def run_stage(make: str, targets: list[str]) -> list[tuple[str, float, float, int]]:
    """Run ``targets`` at once; (target, wall s, CPU s, exit status) of each, in order."""
    start = time.monotonic()
    running: dict[int, tuple[str, object, subprocess.Popen]] = {}
    for k, target in enumerate(targets):
        log = None
        if k > 0:
            LOG_DIR.mkdir(parents=True, exist_ok=True)
            log = open(LOG_DIR / f"{target}.log", "w")  # noqa: SIM115 (closed when it ends)
        proc = subprocess.Popen(
            [make, "--no-print-directory", target],
            stdout=log,
            stderr=subprocess.STDOUT if log else None,
        )
        running[proc.pid] = (target, log, proc)
    ended: dict[str, tuple[float, float, int]] = {}
    try:
        while running:
            # wait4: the CPU time of this target's processes alone, when several run at once.
            pid, status, usage = os.wait4(-1, 0)
            if pid not in running:
                continue
            target, log, proc = running.pop(pid)
            if log is not None:
                log.close()
            code = os.waitstatus_to_exitcode(status)
            proc.returncode = code  # reaped here, not by Popen
            ended[target] = (time.monotonic() - start, usage.ru_utime + usage.ru_stime, code)
    except BaseException:
        # Interrupted (Ctrl-C, a CI timeout): the targets still running go too.
        for _, _, proc in running.values():
            proc.terminate()
        raise
    for target in targets[1:]:
        print(f"\n== {target} (ran beside {targets[0]}): {LOG_DIR / (target + '.log')}")
        sys.stdout.write((LOG_DIR / f"{target}.log").read_text(errors="replace"))
        sys.stdout.flush()
    return [(t, *ended[t]) for t in targets]


def main(argv: list[str]) -> int:
    """Run the stages ``argv[1:]`` with the make program ``argv[0]``; the first failing status."""
    make, *stages = argv
    rows = []
    total_wall = 0.0
    status = 0
    for stage in stages:
        targets = stage.split("+")
        results = run_stage(make, targets)
        total_wall += max(wall for _, wall, _, _ in results)
        for k, (target, wall, cpu, code) in enumerate(results):
            beside = f"  (beside {targets[0]})" if k > 0 else ""
            rows.append((target, wall, cpu, code, beside))
            if code != 0 and status == 0:
                status = code
        if status != 0:
            break
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"\nmake test, time of each stage (load average now {load}, {os.cpu_count()} cores):")
    print(f"  {'stage':<14} {'wall':>8} {'CPU':>8}")
    for target, wall, cpu, code, beside in rows:
        failed = "  FAILED" if code else ""
        print(f"  {target:<14} {wall / 60:6.1f} min {cpu / 60:6.1f} min{beside}{failed}")
    total_cpu = sum(r[2] for r in rows)
    print(f"  {'total':<14} {total_wall / 60:6.1f} min {total_cpu / 60:6.1f} min")
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
