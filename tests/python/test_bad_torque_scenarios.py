"""Bad torque scenario files, one table: every key of every section, given every wrong type.

A good file is written one key per line; each row replaces one key's value by a value of a
type (or range) the key does not take. Loading must raise ScenarioError with a problem at
that key (its dotted field, or an entry of it) and at its line. Nothing is built from a bad
file, and the robot is not loaded by the reader.
"""

from __future__ import annotations

import pytest

from smoothstack.exceptions import ScenarioError

pytest.importorskip("yaml")
from smoothstack.scenario import torque  # noqa: E402 - the torque scenario schema

GOOD = """\
formulation: torque
title: table
description: every key once
robot:
  name: talos
  armature: 0.1
rate: 1000
duration: 1.0
initial:
  configuration: half_sitting
simulator:
  timestep: 0.0005
stack:
  duration: 0.2
  profile: smoothstep
  damping: 1.0e-6
  strategy: sequential
  skip_compatible: true
  mode: smooth
contacts:
  left_foot: left_sole_link
  right_foot: right_sole_link
tasks:
  com:
    type: com
    kp: 40
    kd: 13
    damping: 0.001
    offset:
      position: [0.0, -0.02, 0.0]
      rpy_rad: [0.0, 0.0, 0.0]
  waist:
    type: frame
    frame: base_link
    mask: angular
    kp: 60
    kd: 16
  grip:
    type: relative_frame
    frame: gripper_left_base_link
    reference_frame: gripper_right_base_link
    mask: [true, true, true, false, false, false]
    kp: 10
  posture:
    type: posture
    kp: 10
    kd: 6
timeline:
  - t: 0.0
    op: push
    task: com
    duration: 0
  - t: 0.0
    op: insert
    task: waist
    level: 3
  - t: 0.1
    op: push
    task: posture
  - t: 0.2
    op: swap
    task: waist
    other: posture
  - t: 0.3
    op: target
    task: com
    offset: [0.0, -0.03, 0.0]
    over: 0.4
  - t: 0.4
    op: release
    contact: left_foot
  - t: 0.6
    op: make
    contact: left_foot
  - t: 0.7
    op: remove
    task: posture
report:
  joints: [leg_left_1_joint, leg_left_4_joint]
"""

# Wrong values by kind of key (YAML text): another type (a list, a string or a number, null, a
# boolean), then out of range.
NOT_NUMBERS = ["[1, 2]", "fast", "null", "true"]
NOT_STRINGS = ["[1, 2]", "3", "null", "true"]
BAD = {
    "number>0": [*NOT_NUMBERS, "0", ".nan"],
    "number>=0": [*NOT_NUMBERS, "-1"],
    "level": [*NOT_NUMBERS, "-1", "1.5"],
    "string": NOT_STRINGS,
    "choice": [*NOT_STRINGS, "zzz"],  # where the reader knows the names: an unknown one
    "flag": ["3", "yes_please", "null"],
    "vector3": ["[1, 2]", "3", "[a, b, c]", "[1, .nan, 2]"],
    "mask": ["[true]", "sideways", "[1, 0, 1, 0, 1, 0]"],
    "names": ["leg_left_1_joint", "[1, 2]"],
    "mapping": ["3", "[1, 2]"],
    "armature": ["fast", "null", "true", "-1", ".nan", "[0.1, -1]", "[0.1, x]", "{a: 1}"],
}
# The kind of every leaf key, by field (the timeline's entries by their key alone).
KINDS = {
    "formulation": "choice",
    "title": "string",
    "description": "string",
    "robot": "mapping",
    "robot.name": "string",
    "robot.armature": "armature",
    "rate": "number>0",
    "duration": "number>0",
    "initial.configuration": "string",
    "simulator.timestep": "number>0",
    "stack.duration": "number>=0",
    "stack.profile": "choice",
    "stack.damping": "number>=0",
    "stack.strategy": "choice",
    "stack.skip_compatible": "flag",
    "stack.mode": "choice",
    "contacts.*": "string",
    "tasks.*.type": "choice",
    "tasks.*.kp": "number>=0",
    "tasks.*.kd": "number>=0",
    "tasks.*.damping": "number>=0",
    "tasks.*.frame": "string",
    "tasks.*.reference_frame": "string",
    "tasks.*.mask": "mask",
    "tasks.*.offset.position": "vector3",
    "tasks.*.offset.rpy_rad": "vector3",
    "timeline.t": "number>=0",
    "timeline.op": "choice",
    "timeline.task": "choice",
    "timeline.other": "choice",
    "timeline.contact": "choice",
    "timeline.level": "level",
    "timeline.duration": "number>=0",
    "timeline.offset": "vector3",
    "timeline.over": "number>=0",
    "report.joints": "names",
    # sections
    "initial": "mapping",
    "simulator": "mapping",
    "stack": "mapping",
    "tasks.*.offset": "mapping",
    "report": "mapping",
}


def leaves():
    """(field, its KINDS key, line index, the line's text up to its value) of GOOD's keys."""
    out, stack, entry = [], [], -1
    for i, line in enumerate(GOOD.splitlines()):
        indent = len(line) - len(line.lstrip(" "))
        text = line.strip()
        if text.startswith("- "):
            entry += 1
            text, indent = text[2:], indent + 2
        key, _, value = text.partition(":")
        while stack and stack[-1][0] >= indent:
            stack.pop()
        names = [n for _, n in stack] + [key]
        stack.append((indent, key))
        if names[0] == "timeline":
            field, pattern = f"timeline[{entry}].{key}", f"timeline.{key}"
        else:
            field = ".".join(names)
            pattern = ".".join(
                "*" if (j == 1 and names[0] in ("tasks", "contacts")) else n
                for j, n in enumerate(names)
            )
        if pattern in KINDS:
            prefix = line[: len(line) - len(value.lstrip())] if value.strip() else line + " "
            out.append((field, pattern, i, prefix))
    return out


def rows():
    for field, pattern, i, prefix in leaves():
        kind = KINDS[pattern]
        for bad in BAD[kind]:
            if kind == "mapping":  # the whole section (its entries under it) as a scalar
                yield f"{field}={bad}", field, i, prefix, bad
            elif not (field == "formulation" and bad == "zzz"):
                yield f"{field}={bad}", field, i, prefix, bad


ROWS = list(rows())


def with_value(i, prefix, bad):
    lines = GOOD.splitlines()
    lines[i] = prefix + bad
    # A section replaced by a scalar: its entries are left out (they would be a mapping).
    if GOOD.splitlines()[i].rstrip().endswith(":"):
        depth = len(lines[i]) - len(lines[i].lstrip(" "))
        j = i + 1
        while j < len(lines) and len(lines[j]) - len(lines[j].lstrip(" ")) > depth:
            j += 1
        del lines[i + 1 : j]
    return "\n".join(lines) + "\n"


def test_the_good_file_loads(tmp_path):
    path = tmp_path / "good.yaml"
    path.write_text(GOOD)
    sc = torque.load_torque_scenario(path)
    assert set(sc.tasks) == {"com", "waist", "grip", "posture"} and len(sc.timeline) == 8


def test_the_table_has_every_key():
    # Every key a torque scenario takes (scenario/torque.py's tables) is in GOOD, so in the table.
    assert {pattern for _, pattern, *_ in leaves()} == set(KINDS)
    assert {k.split(".")[0] for k in KINDS} | {"tasks", "contacts", "timeline"} == set(
        torque._TOP_KEYS
    )
    used = {p.split(".")[2] for p in KINDS if p.startswith("tasks.")}
    assert used == {k for req, opt in torque._TASK_KEYS.values() for k in req + opt}
    assert {p.split(".")[1] for p in KINDS if p.startswith("timeline.")} == set(torque._EVENT_KEYS)
    assert len(ROWS) > 200


@pytest.mark.parametrize(("desc", "field", "i", "prefix", "bad"), ROWS, ids=[r[0] for r in ROWS])
def test_a_wrong_value_is_a_problem_at_its_key_and_line(tmp_path, desc, field, i, prefix, bad):
    path = tmp_path / "bad.yaml"
    path.write_text(with_value(i, prefix, bad))
    with pytest.raises(ScenarioError) as err:
        torque.load_torque_scenario(path)
    problems = err.value.problems
    at = [p for p in problems if p.field == field or p.field.startswith(field + "[")]
    assert at, (field, [(p.field, p.message) for p in problems])
    assert any(p.line == i + 1 for p in at), [(p.field, p.line, p.message) for p in at]
