"""Bad scenario files, one table: each must fail fast with a message at the right line.

Every row is a file (text, or bytes for encodings), a fragment of the expected message and
the expected line (``None`` when the problem has no line). The files are robot-free or
fail before the robot is loaded, so the whole table runs in a few seconds; each file is
read under a time bound so that a file that hangs the reader fails instead of hanging.
"""

from __future__ import annotations

import threading
import time

import pytest

from smoothstack.exceptions import ScenarioError
from smoothstack.scenario import MAX_ALIAS_VALUES, MAX_NESTING, load_scenario

HEAD = "nv: 2\nrate: 100\nduration: 1.0\n"
TASKS = "tasks:\n  e1: {type: linear, J: [[1, 0]], ref: [1]}\n"
TIMELINE = "timeline:\n  - {t: 0.0, op: push, task: e1}\n"
GOOD = HEAD + TASKS + TIMELINE


def laughs(levels: int) -> str:
    """The "billion laughs": each level an alias list of the level above, 9 times."""
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, levels):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    return GOOD + "\n".join(lines) + "\n"


UR5_TARGET = """\
robot: ur5
duration: 1.0
tasks:
  tool:
    type: frame
    frame: tool0
    target:
      relative: {translation: [0.1, 0, 0]}
      positon: [0, 0, 1]
timeline:
  - {t: 0.0, op: push, task: tool}
"""

CASES = [
    # (id, file content, expected fragment, expected line)
    ("billion-laughs", laughs(9), f"repeat more than {MAX_ALIAS_VALUES} values", 12),
    ("recursive-alias", GOOD + "x: &x [1, *x]\n", "refers to a value that contains it", 8),
    (
        "nested-brackets",
        GOOD + "x: " + "[" * 5000 + "]" * 5000 + "\n",
        f"nested more than {MAX_NESTING} levels",
        8,
    ),
    ("nested-mappings", GOOD + "x: " + "{a: " * 200 + "1" + "}" * 200 + "\n", "nested", 8),
    ("rate-1e12", GOOD.replace("rate: 100", "rate: 1e12"), "1e+12 control steps; at most", 3),
    ("rate-inf", GOOD.replace("rate: 100", "rate: .inf"), "expected a finite rate > 0 [Hz]", 2),
    ("duration-inf", GOOD.replace("duration: 1.0", "duration: .inf"), "a finite duration", 3),
    (
        "transition-nan",
        GOOD + "stack: {transition: .nan}\n",
        "expected a finite duration >= 0 [s], got nan",
        8,
    ),
    (
        "tasks-as-list",
        HEAD + "tasks:\n  - e1: {type: linear, J: [[1, 0]], ref: [1]}\n" + TIMELINE,
        "expected a mapping of tasks by name, got a list",
        4,
    ),
    ("typo-next-to-relative", UR5_TARGET, "did you mean 'position'?", 9),
    (
        "position-next-to-relative",
        UR5_TARGET.replace("positon", "position"),
        "'position' cannot be combined with 'relative'",
        9,
    ),
    ("binary", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(range(256)), "not a text file", None),
    ("latin-1", ("title: caf\xe9\n" + GOOD).encode("latin-1"), "not UTF-8 text", 1),
    ("utf-16-without-bom", GOOD.encode("utf-16-le"), "not a text file", None),
    ("empty", "", "the file is empty", 1),
    ("yaml-syntax", GOOD + "x: [1, 2\n", "YAML syntax error", 9),
    # A mapping missing a required key still has its other keys read and reported.
    (
        "robot-without-urdf",
        "robot: {free_flyer: 2}\nduration: 1\ntasks: {t: {type: com}}\n"
        "timeline: [{t: 0, op: push, task: t}]\n",
        "expected true or false, got int 2",
        1,
    ),
    (
        "operation-without-task",
        HEAD + TASKS + "timeline:\n  - {t: 0.0, op: push, duration: -1}\n",
        "expected a duration >= 0 [s], got -1",
        7,
    ),
]


def _load(path):
    """load_scenario under a time bound (the reader must never hang)."""
    result: dict = {}

    def target():
        try:
            load_scenario(path)
        except BaseException as exc:  # noqa: BLE001 - handed to the test
            result["exc"] = exc

    worker = threading.Thread(target=target, daemon=True)
    start = time.perf_counter()
    worker.start()
    worker.join(timeout=10.0)
    assert not worker.is_alive(), f"{path.name}: reading did not end within 10 s"
    return result.get("exc"), time.perf_counter() - start


@pytest.mark.parametrize(
    ("content", "fragment", "line"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_bad_file(tmp_path, content, fragment, line):
    path = tmp_path / "bad.yaml"
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    exc, _ = _load(path)
    assert isinstance(exc, ScenarioError), f"expected a ScenarioError, got {exc!r}"
    matching = [p for p in exc.problems if fragment in p.message]
    assert matching, [str(p) for p in exc.problems]
    assert matching[0].line == line, str(matching[0])
    assert matching[0].file == str(path)
    # No Python jargon in what the user reads.
    for jargon in ("codec", "RecursionError", "Traceback", "0x00 in position"):
        assert jargon not in str(exc)


def test_a_few_aliases_are_fine(tmp_path):
    # Merges of a shared mapping, the ordinary use of aliases, stay allowed.
    text = (
        HEAD
        + "tasks:\n  e1: &d {type: linear, J: [[1, 0]], ref: [1]}\n  e2: {<<: *d, ref: [2]}\n"
        + "timeline:\n  - {t: 0.0, op: push, task: e1}\n  - {t: 0.0, op: push, task: e2}\n"
    )
    path = tmp_path / "ok.yaml"
    path.write_text(text, encoding="utf-8")
    sc = load_scenario(path)
    assert list(sc.tasks) == ["e1", "e2"]
    assert sc.tasks["e2"].params["ref"].tolist() == [2.0]


@pytest.mark.parametrize(
    "encoding", ["utf-8", "utf-8-sig", "utf-16", "utf-16-le-bom", "utf-16-be-bom"]
)
def test_unicode_encodings_accepted(tmp_path, encoding):
    text = "title: café ✓\n" + GOOD
    if encoding == "utf-16-le-bom":
        raw = b"\xff\xfe" + text.encode("utf-16-le")
    elif encoding == "utf-16-be-bom":
        raw = b"\xfe\xff" + text.encode("utf-16-be")
    else:
        raw = text.encode(encoding)
    path = tmp_path / "enc.yaml"
    path.write_bytes(raw)
    assert load_scenario(path).title == "café ✓"


def test_laughs_fail_fast(tmp_path):
    path = tmp_path / "laughs.yaml"
    path.write_text(laughs(9), encoding="utf-8")
    exc, elapsed = _load(path)
    assert isinstance(exc, ScenarioError)
    assert elapsed < 2.0  # 9**9 values if expanded; refused after MAX_ALIAS_VALUES


def test_aliased_mapping_with_a_merge_read_twice(tmp_path):
    # e1 merges e0 and overrides ref; e2 is e1 again. Met the second time, e1's mapping is
    # already flattened: its own key must still override the merged one (it was reported
    # as a duplicate key).
    text = (
        HEAD
        + "tasks:\n  e0: &a {type: linear, J: [[1, 0]], ref: [1]}\n"
        + "  e1: &b {<<: *a, ref: [3]}\n  e2: *b\n"
        + "timeline:\n  - {t: 0.0, op: push, task: e0}\n  - {t: 0.0, op: push, task: e1}\n"
        + "  - {t: 0.0, op: push, task: e2}\n"
    )
    path = tmp_path / "merge.yaml"
    path.write_text(text, encoding="utf-8")
    sc = load_scenario(path)
    assert [sc.tasks[n].params["ref"].tolist() for n in ("e0", "e1", "e2")] == [[1], [3], [3]]
