"""The soak script (``make soak``) in a few seconds: it runs, reports, and catches overflows.

The soak itself (10 minutes) is not part of ``make test``; this only keeps the script from
rotting and checks that its checks can fail.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

import smoothstack as ss

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "benchmarks"))
import soak  # noqa: E402


def _requested_events_bypass_the_bound() -> bool:
    """Issue 10 §2 (another part of that issue): "requested" events ignore max_events."""
    st = ss.Stack(3, max_events=10)
    st.push(ss.LinearTask("a", np.eye(3)[:1], np.ones(1)), duration=0)
    st.push(ss.LinearTask("b", np.eye(3)[1:2], np.ones(1)), duration=0)
    for _ in range(100):
        st.swap("a", "b")
        st.swap("a", "b")
        st.step(0.001)
    return len(st.events) > 10


def test_soak_runs_a_few_seconds_and_reports(tmp_path: Path) -> None:
    out = tmp_path / "soak.json"
    cmd = [sys.executable, str(ROOT / "benchmarks" / "soak.py"), "--steps", "40000"]
    proc = subprocess.run(
        [*cmd, "--json", str(out)], capture_output=True, text=True, timeout=120, check=False
    )
    figures = json.loads(out.read_text())
    assert figures["steps"] == 5 * 40000 and figures["requests"] > 0 and figures["refused"] > 0
    assert 0.0 < figures["rss_mb"]["start"] <= figures["rss_mb"]["max"]
    assert "steps/s" in proc.stdout and "RSS [MB]" in proc.stdout
    assert proc.returncode == (1 if figures["failures"] else 0), proc.stdout
    if _requested_events_bypass_the_bound():
        # While that bug is in the build, the soak finds it (an event log a few entries
        # beyond its bound) and nothing else; without it, the soak must find nothing.
        assert figures["failures"], proc.stdout
        assert all("events > max_events" in f for f in figures["failures"]), proc.stdout
    else:
        assert figures["failures"] == [], proc.stdout


def test_soak_flags_a_log_beyond_its_bound() -> None:
    st = ss.Stack(3, max_events=1000)
    for k in range(3):
        st.push(ss.LinearTask(f"t{k}", np.eye(3)[k : k + 1], np.ones(1)), duration=0.0)
        st.step(soak.DT)
    soaked = soak.Soaked(st, {}, 3, max_events=2, config={})
    logs = [log for log, _ in soak.check_bounds(soaked, "stack")]
    assert logs == ["events"]
    assert soaked.longest_events == len(st.events) > 2


def test_soak_refuses_an_invalid_request_that_is_accepted(monkeypatch) -> None:
    import random

    rng, nprng = random.Random(0), np.random.default_rng(0)
    s = soak.make_soaked(rng, nprng, soak.CONFIGS[0], 3, 100)

    class Accepting:  # a stack that accepts all removals
        def __getattr__(self, name):
            return getattr(stack, name)

        def remove(self, *args, **kwargs):
            return None

    stack = s.stack
    monkeypatch.setattr(s, "stack", Accepting())
    monkeypatch.setattr(rng, "choice", lambda seq: seq[0])  # the first invalid request: remove
    try:
        soak.invalid_request(s, rng, nprng)
    except AssertionError as err:
        assert "accepted" in str(err)
    else:
        raise AssertionError("the soak did not notice an accepted invalid request")


def test_the_torque_level_stack_soaks_and_its_checks_can_fail() -> None:
    # `make soak` adds a torque-level stack (issue 22): its requests are made and refused,
    # its floating-base rows hold, its logs stay bounded.
    fig = soak.soak(1.0, 3, 6, 100, 50.0, rounds=6000, torque=True)
    torque = fig.stacks[-1]
    assert torque.torque is not None and fig.failures == [], fig.failures
    assert fig.steps == 6 * 6000 and torque.most_names > 6  # contacts changed, tasks inserted
    assert torque.stack.time > 5.9
    # A step whose x breaks the floating-base rows is caught.
    torque.torque.weight = 0.0  # no tolerance left: round-off exceeds it
    try:
        soak.torque_step(torque)
    except AssertionError as err:
        assert "floating-base rows" in str(err)
    else:
        raise AssertionError("the floating-base check did not fire")
