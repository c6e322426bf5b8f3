"""`.ci/stages.py`, which runs `make test`'s stages and prints their times: with a fake make."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

STAGES = Path(__file__).resolve().parents[2] / ".ci" / "stages.py"

# A make that prints its target, burns a little CPU, and fails for a target named "fail*".
FAKE_MAKE = """#!/usr/bin/env python3
import sys, time
target = sys.argv[-1]
print(f"start {target}", flush=True)
end = time.process_time() + (0.3 if target == "slow" else 0.05)
while time.process_time() < end:
    pass
print(f"end {target}", flush=True)
sys.exit(3 if target.startswith("fail") else 0)
"""


def run(tmp_path: Path, *stages: str) -> subprocess.CompletedProcess:
    make = tmp_path / "make"
    make.write_text(FAKE_MAKE)
    make.chmod(0o755)
    return subprocess.run(
        [sys.executable, str(STAGES), str(make), *stages],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )


def table(out: str) -> dict[str, tuple[float, float, str]]:
    """The final table: target -> (wall min, CPU min, the rest of the line)."""
    rows = {}
    for line in out.split("time of each stage", 1)[1].splitlines()[2:]:
        m = re.match(r"\s+(\S+)\s+([\d.]+) min\s+([\d.]+) min(.*)", line)
        if m:
            rows[m[1]] = (float(m[2]), float(m[3]), m[4])
    return rows


def test_stages_run_in_order_and_a_joined_stage_runs_at_once(tmp_path: Path) -> None:
    r = run(tmp_path, "first", "slow+beside", "last")
    assert r.returncode == 0, r.stderr
    out = r.stdout
    # The background target's output is kept apart and shown after the foreground one's end.
    assert (
        out.index("end slow") < out.index("== beside (ran beside slow)") < out.index("start beside")
    )
    assert out.index("end beside") < out.index("start last")
    assert (tmp_path / "build" / "stages" / "beside.log").read_text().startswith("start beside")
    rows = table(out)
    assert list(rows) == ["first", "slow", "beside", "last", "total"]
    assert "beside slow" in rows["beside"][2]


def test_each_target_of_a_joined_stage_has_its_own_cpu_time(tmp_path: Path, monkeypatch) -> None:
    spec = importlib.util.spec_from_file_location("stages", STAGES)
    stages = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(stages)
    make = tmp_path / "make"
    make.write_text(FAKE_MAKE)
    make.chmod(0o755)
    monkeypatch.chdir(tmp_path)
    (slow, wall_slow, cpu_slow, code_slow), (quick, _, cpu_quick, _) = stages.run_stage(
        str(make), ["slow", "quick"]
    )
    assert (slow, quick, code_slow) == ("slow", "quick", 0)
    # wait4's usage is that process's alone: the slow one burnt 0.3 s of CPU, the other 0.05.
    assert cpu_slow >= 0.3 > cpu_quick
    assert wall_slow >= 0.3


def test_a_failing_stage_stops_the_run_and_its_status_is_returned(tmp_path: Path) -> None:
    r = run(tmp_path, "first", "slow+fail_beside", "never")
    assert r.returncode == 3
    assert "start never" not in r.stdout
    rows = table(r.stdout)
    assert "FAILED" in rows["fail_beside"][2]
    assert "FAILED" not in rows["slow"][2]
    assert "never" not in rows
