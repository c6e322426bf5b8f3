"""Run make targets one after the other, then print how long each took.

``make test`` calls it with its stages: ``python3 .ci/stages.py make lint test-cpp ...``.
A stage ``a+b`` runs the targets a and b at the same time (for stages that leave a core idle
much of their time, as pip's downloads and installs do): each one's output goes to a file
and is printed, one after the other, when both have ended. It stops at the first stage that
fails and still prints the times so far. Each line has the wall time and the CPU time (user +
system, of the stage's processes): on a shared machine the wall time grows with the other
users' load, the CPU time much less, so CPU / cores is a fair estimate of the wall time on an
idle machine.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time


def run_group(make: str, targets: list[str]) -> list[tuple[str, float, float, int]]:
    """Runs ``targets`` at once; (target, wall s, CPU s, status) of each, in their order."""
    if len(targets) == 1:
        start = time.monotonic()
        pid = os.spawnvp(os.P_NOWAIT, make, [make, "--no-print-directory", targets[0]])
        _, status, usage = os.wait4(pid, 0)
        wall = time.monotonic() - start
        code = os.waitstatus_to_exitcode(status)
        return [(targets[0], wall, usage.ru_utime + usage.ru_stime, code)]
    names = " and ".join(targets)
    print(f"== running {names} at once; their output follows when all end", flush=True)
    logs: list = []
    procs: dict[int, subprocess.Popen] = {}
    start = time.monotonic()
    for target in targets:
        log = tempfile.TemporaryFile(mode="w+b")
        proc = subprocess.Popen([make, "--no-print-directory", target], stdout=log, stderr=log)
        logs.append(log)
        procs[proc.pid] = proc
    done: dict[str, tuple[float, float, int]] = {}
    while len(done) < len(targets):
        pid, status, usage = os.wait4(-1, 0)
        if pid in procs:
            # Reaped here (wait4 gives each its own CPU time): tell Popen its status.
            proc = procs[pid]
            proc.returncode = os.waitstatus_to_exitcode(status)
            target = proc.args[-1]
            cpu = usage.ru_utime + usage.ru_stime
            done[target] = (time.monotonic() - start, cpu, proc.returncode)
    rows = []
    for target, log in zip(targets, logs, strict=True):
        log.seek(0)
        print(f"== output of {target}", flush=True)
        sys.stdout.buffer.write(log.read())
        sys.stdout.flush()
        log.close()
        rows.append((target, *done[target]))
    return rows


def main(argv: list[str]) -> int:
    """Run ``argv[1:]`` with the make program ``argv[0]``; the first failing status, or 0."""
    make, *stages = argv
    rows = []
    status = 0
    for stage in stages:
        group = run_group(make, stage.split("+"))
        rows.extend(group)
        status = next((code for *_, code in group if code != 0), 0)
        if status != 0:
            break
    load = " ".join(f"{x:.1f}" for x in os.getloadavg())
    print(f"\nmake test, time of each stage (load average now {load}, {os.cpu_count()} cores):")
    print(f"  {'stage':<14} {'wall':>8} {'CPU':>8}")
    for stage, wall, cpu, code in rows:
        failed = "  FAILED" if code else ""
        print(f"  {stage:<14} {wall / 60:6.1f} min {cpu / 60:6.1f} min{failed}")
    # Stages run at once overlap: the total wall time is the time of the whole run.
    total_cpu = sum(r[2] for r in rows)
    print(f"  {'total':<14} {(time.monotonic() - START) / 60:6.1f} min {total_cpu / 60:6.1f} min")
    return status


START = time.monotonic()

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
