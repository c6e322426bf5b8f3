"""Helpers of the scenario tests: two small scenarios, and files with their problems."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from smoothstack.exceptions import ScenarioError
from smoothstack.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"

UR5 = """\
robot: ur5
initial:
  unit: deg
  joints: {shoulder_lift_joint: -90, elbow_joint: 90, wrist_1_joint: -90, wrist_2_joint: -90}
rate: 100
duration: 1.0
stack: {duration: 0.2, damping: 1.0e-3}
tasks:
  tool:
    type: frame
    frame: tool0
    mask: xyz
    error: decoupled
    gain: 1.0
    target:
      relative: {translation: [0.05, 0.0, 0.0]}
  posture:
    type: posture
    gain: 0.5
timeline:
  - {t: 0.0, op: push, task: tool}
  - {t: 0.2, op: push, task: posture}
"""

LINEAR = """\
nv: 3
rate: 100
duration: 1.0
tasks:
  e1: {type: linear, J: [[1, 0, 0], [0, 1, 0]], ref: [1, 1]}
  e2: {type: linear, J: [[1, 0, 0], [0, 0, 1]], ref: [2, 2]}
timeline:
  - {t: 0.0, op: push, task: e1}
  - {t: 0.0, op: push, task: e2}
  - {t: 0.5, op: swap, task: e1, other: e2}
"""


def write(tmp_path: Path, text: str, name: str = "scenario.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path


def line_of(path: Path, needle: str, nth: int = 1) -> int:
    """1-based line of the nth line of the file that contains ``needle``."""
    hits = [i + 1 for i, line in enumerate(path.read_text().splitlines()) if needle in line]
    return hits[nth - 1]


def problems(path: Path) -> list:
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    return info.value.problems


def one_problem(path: Path):
    found = problems(path)
    assert len(found) == 1, [str(p) for p in found]
    return found[0]
