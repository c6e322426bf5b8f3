"""Reading a scenario file: YAML to plain data, with the line of every key and item.

The reader is bounded, so that no file can hang or crash it (size, nesting, aliases), and
it refuses what YAML would silently accept but a scenario cannot mean: duplicate keys,
keys that are not plain names, text that is not UTF-8 or UTF-16 with a byte-order mark.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..exceptions import ScenarioError
from ..extras import require
from .problems import FieldPath, Problem, field_name, scenario_error

if TYPE_CHECKING:
    import yaml

#: Bounds on what a scenario file may make the parser do (far above any real scenario).
MAX_FILE_BYTES = 10_000_000
MAX_NESTING = 64
MAX_ALIAS_VALUES = 10_000


def _refuse(label: str, message: str, line: int | None = None) -> ScenarioError:
    """The error of a file that cannot be read at all (one problem, no field)."""
    return scenario_error([Problem(label, line, "", message)])


@functools.cache
def _yaml() -> Any:
    """The pyyaml module (the ``app`` extra), imported on the first file read."""
    return require("yaml", "reading a scenario file")


@functools.cache
def _bounded_loader() -> type:
    """The safe loader of pyyaml with the nesting depth bounded (its composer is recursive)."""

    class BoundedLoader(_yaml().SafeLoader):
        def __init__(self, stream: str, label: str) -> None:
            super().__init__(stream)
            self._depth = 0
            self._label = label

        def compose_node(self, parent: Any, index: Any) -> Any:
            self._depth += 1
            try:
                if self._depth > MAX_NESTING:
                    mark = self.peek_event().start_mark
                    raise _refuse(
                        self._label,
                        f"nested more than {MAX_NESTING} levels deep (lists or mappings "
                        "inside each other); a scenario needs a few",
                        mark.line + 1,
                    )
                return super().compose_node(parent, index)
            finally:
                self._depth -= 1

    return BoundedLoader


def _decode(raw: bytes, label: str) -> str:
    """The text of a scenario file: UTF-8 (with or without BOM) or UTF-16 with a BOM."""
    refuse = functools.partial(_refuse, label)
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        try:
            return raw.decode("utf-16")
        except UnicodeDecodeError:
            raise refuse(
                "not valid UTF-16 text (it starts with a UTF-16 byte-order mark)"
            ) from None
    if b"\x00" in raw:
        raise refuse(
            "this is not a text file (it contains NUL bytes): expected a YAML scenario, "
            "in UTF-8 or UTF-16 with a byte-order mark"
        )
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise refuse(
            f"not UTF-8 text (byte 0x{raw[exc.start]:02x} cannot be decoded): save the file "
            "as UTF-8 (or UTF-16 with a byte-order mark)",
            line,
        ) from None


def read_yaml(path: Path, label: str) -> tuple[Any, dict[FieldPath, int]]:
    """Parse ``path`` into plain data and the 1-based line of every key and item.

    The reader is bounded, so that no file can hang or crash it: at most
    :data:`MAX_FILE_BYTES`, :data:`MAX_NESTING` levels of nesting, and
    :data:`MAX_ALIAS_VALUES` values repeated through YAML aliases (``*name``), which
    would otherwise let a few hundred bytes expand to billions of values.

    Raises:
        ScenarioError: The file cannot be read or is not YAML a scenario can mean.
        MissingExtraError: pyyaml (the ``app`` extra) is not installed.
    """
    pyyaml = _yaml()  # before the file is read: a missing extra is not a scenario error
    refuse = functools.partial(_refuse, label)
    try:
        if path.is_file() and path.stat().st_size > MAX_FILE_BYTES:
            size = path.stat().st_size / 1e6
            limit = MAX_FILE_BYTES / 1e6
            raise refuse(f"the file is {size:.0f} MB; a scenario file is at most {limit:.0f} MB")
        raw = path.read_bytes()
    except FileNotFoundError:
        raise refuse("file not found") from None
    except IsADirectoryError:
        raise refuse("is a folder, not a file") from None
    except OSError as exc:
        raise refuse(f"cannot read the file: {exc.strerror or str(exc)}") from None
    text = _decode(raw, label)
    loader = _bounded_loader()(text, label)
    marks: dict[FieldPath, int] = {}
    try:
        node = loader.get_single_node()
        if node is None:
            raise refuse("the file is empty", 1)
        problems: list[Problem] = []
        walk = _Walk(loader, marks, problems, label)
        data = walk.data(node, ())
        if problems:
            raise scenario_error(problems)
        return data, marks
    except pyyaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        what = exc.problem or exc.context or "invalid YAML"
        raise refuse(f"YAML syntax error: {what}", line) from None
    except pyyaml.YAMLError as exc:
        raise refuse(f"YAML error: {exc}") from None
    except RecursionError:  # a last resort: the bounds above should make it unreachable
        raise refuse("too deeply nested to be read") from None
    finally:
        loader.dispose()


class _Walk:
    """Converts composed YAML nodes to plain data, recording lines, with aliases bounded.

    An alias is a reference to an earlier node: the node graph stays small, but its
    expansion into data can be exponential ("billion laughs"). Every node met a second
    time is counted, and a node that contains itself (``&a [*a]``) is refused.
    """

    def __init__(
        self, loader: Any, marks: dict[FieldPath, int], problems: list, label: str
    ) -> None:
        self.loader = loader
        self.marks = marks
        self.problems = problems
        self.label = label
        self.seen: set[int] = set()
        self.repeated = 0
        self.ancestors: set[int] = set()
        self.own: dict[int, set[int]] = {}

    def data(self, node: yaml.Node, path: FieldPath) -> Any:
        self.marks.setdefault(path, node.start_mark.line + 1)
        if id(node) in self.ancestors:
            raise _refuse(
                self.label, "a YAML alias refers to a value that contains it", self.marks.get(path)
            )
        if id(node) in self.seen:
            self.repeated += 1
            if self.repeated > MAX_ALIAS_VALUES:
                # An alias has no line of its own: the top-level key it is under.
                raise _refuse(
                    self.label,
                    f"YAML aliases (*name) repeat more than {MAX_ALIAS_VALUES} values: "
                    "refused (aliases that repeat each other can expand without end)",
                    self.marks.get(path[:1]),
                )
        self.seen.add(id(node))
        pyyaml = _yaml()
        if isinstance(node, (pyyaml.MappingNode, pyyaml.SequenceNode)):
            self.ancestors.add(id(node))
            try:
                if isinstance(node, pyyaml.MappingNode):
                    return self._mapping(node, path)
                return [self.data(item, path + (i,)) for i, item in enumerate(node.value)]
            finally:
                self.ancestors.discard(id(node))
        return self.loader.construct_object(node, deep=True)

    def _mapping(self, node: yaml.MappingNode, path: FieldPath) -> dict[str, Any]:
        loader, label = self.loader, self.label
        # A mapping's own keys, before its merges are flattened into it (kept: an aliased
        # mapping is met again, already flattened).
        own = self.own.setdefault(id(node), {id(k) for k, _ in node.value})
        loader.flatten_mapping(node)  # resolves "<<: *anchor" merges
        out: dict[str, Any] = {}
        merged: set[str] = set()  # keys from a merge, which the mapping's own keys override
        for key_node, value_node in node.value:
            line = key_node.start_mark.line + 1
            if not isinstance(key_node, _yaml().ScalarNode):
                self.problems.append(
                    Problem(label, line, field_name(path), "a key must be a plain name")
                )
                continue
            key = str(loader.construct_object(key_node))
            if id(key_node) not in own:
                merged.add(key)
            elif key in merged:
                merged.discard(key)
                out.pop(key)
            if key in out:
                self.problems.append(
                    Problem(label, line, field_name(path + (key,)), "duplicate key (given twice)")
                )
                continue
            self.marks[path + (key,)] = line
            out[key] = self.data(value_node, path + (key,))
        return out
