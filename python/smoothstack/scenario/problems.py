"""What is wrong in a scenario and where: :class:`Problem`, and the :class:`Checker`.

The checker turns the package's converters (:mod:`smoothstack._convert`) into problems at a
file's line: a value that a converter refuses is one :class:`Problem` naming the file, the
line (from the YAML node marks), the field and what was expected, and checking goes on, so
that every problem of a file is reported at once.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _convert
from ..exceptions import InvalidInputError, ScenarioError
from ..names import did_you_mean

#: A field of the file: keys and list indices from the top, e.g. ``("tasks", "tool", "gain")``.
FieldPath = tuple[Any, ...]


@dataclass(frozen=True)
class Problem:
    """One thing wrong in a scenario.

    Attributes:
        file: The scenario file (as given), or ``"command line"`` for an override.
        line: 1-based line of the offending key or item, ``None`` if unknown.
        field: Dotted path of the field, e.g. ``tasks.left_hand.gain`` or ``timeline[2].t``.
        message: What is wrong and what was expected.
    """

    file: str
    line: int | None
    field: str
    message: str

    def __str__(self) -> str:
        where = self.file if self.line is None else f"{self.file}:{self.line}"
        return (
            f"{where}: {self.field}: {self.message}" if self.field else f"{where}: {self.message}"
        )


def scenario_error(problems: list[Problem]) -> ScenarioError:
    """One :class:`ScenarioError` for every problem (``err.problems`` lists them)."""
    if len(problems) == 1:
        text = str(problems[0])
    else:
        files = sorted({p.file for p in problems})
        head = files[0] if len(files) == 1 else "scenario"
        text = f"{head}: {len(problems)} problems:\n" + "\n".join(f"  {p}" for p in problems)
    err = ScenarioError(text)
    err.problems = list(problems)  # type: ignore[attr-defined]
    return err


def field_name(path: FieldPath) -> str:
    """``("timeline", 2, "t")`` as ``timeline[2].t``."""
    out = ""
    for part in path:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += f".{part}" if out else str(part)
    return out


def suggest(word: str, candidates: Any) -> str:
    """`` (did you mean 'x'?)`` for the close matches of ``word``, or ``""`` (:mod:`..names`)."""
    return did_you_mean(word, candidates)


def describe(value: Any) -> str:
    """What a value of the file is, in words (for "expected ..., got ...")."""
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if value is None:
        return "nothing (null)"
    return f"{type(value).__name__} {value!r}"


#: The default of a :class:`Key` whose absence is left out of what :meth:`Checker.section` reads.
LEFT_OUT: Any = object()


@dataclass(frozen=True)
class Key:
    """One key of a section's table (see :meth:`Checker.section`).

    Attributes:
        read: ``read(value, path)``: the value read, or ``None`` if refused (a problem is
            recorded); ``None`` keeps the file's value as it is.
        required: Whether the key must be given.
        default: The value of an absent key; :data:`LEFT_OUT` leaves an absent optional
            key out (an absent required one is ``None``).
        missing: The message of an absent required key, instead of ``'key' is required``.
    """

    read: Callable[[Any, FieldPath], Any] | None = None
    required: bool = False
    default: Any = LEFT_OUT
    missing: str = ""


_NEEDED = Key(required=True)


class Checker:
    """Collects problems, with the line of each field from the YAML node marks."""

    def __init__(self, file: str, marks: Mapping[FieldPath, int]) -> None:
        self.file = file
        self.marks = marks
        self.problems: list[Problem] = []
        self.warnings: list[Problem] = []

    def line(self, path: FieldPath) -> int | None:
        """The line of ``path``, or of its closest parent that has one."""
        while path not in self.marks and path:
            path = path[:-1]
        return self.marks.get(path)

    def add(self, path: FieldPath, message: str) -> None:
        """Record a problem at ``path``."""
        self.problems.append(Problem(self.file, self.line(path), field_name(path), message))

    def warn(self, path: FieldPath, message: str) -> None:
        """Record a warning (valid, but probably not what was meant) at ``path``."""
        self.warnings.append(Problem(self.file, self.line(path), field_name(path), message))

    def raise_problems(self) -> None:
        """Raise the problems found so far, if any, as one :class:`ScenarioError`."""
        if self.problems:
            raise scenario_error(self.problems)

    # -------------------------------------------------------------- shapes
    def mapping(self, value: Any, path: FieldPath, what: str) -> bool:
        """Whether ``value`` is a mapping (else a problem)."""
        if isinstance(value, Mapping):
            return True
        self.add(path, f"expected {what} (a mapping of keys), got {describe(value)}")
        return False

    def keys(
        self,
        value: Mapping[str, Any],
        path: FieldPath,
        required: Any = (),
        optional: Any = (),
        context: str = "",
    ) -> bool:
        """Check the keys of a mapping; return whether every required key is present."""
        table = dict.fromkeys(optional, Key()) | dict.fromkeys(required, _NEEDED)
        self.section(value, path, table, context)
        return all(k in value for k in required)

    def fields(self, value: Mapping[str, Any], path: FieldPath, readers: Mapping[str, Any]) -> dict:
        """Read the keys of ``value`` that ``readers`` names, in the readers' order.

        ``readers`` maps a key to ``read(item, path)`` (e.g. a :meth:`number` with its
        keywords bound); a key that is absent is left out, one that is refused is ``None``.
        """
        return {k: read(value[k], path + (k,)) for k, read in readers.items() if k in value}

    def section(
        self,
        value: Mapping[str, Any],
        path: FieldPath,
        table: Mapping[str, Key],
        context: str = "",
        out: dict[str, Any] | None = None,
    ) -> dict[str, Any]:
        """Check a mapping against its table (key -> :class:`Key`) and read it.

        Unknown and missing keys are problems (the expected keys listed required
        first); then every key is read in the table's order, into ``out`` if given (so
        that a reader may look at the keys read before it).

        Returns:
            key -> value read (``None`` if refused), or the default of an absent key.
        """
        out = {} if out is None else out
        required = [k for k, key in table.items() if key.required and not key.missing]
        allowed = required + [k for k in table if k not in required]
        where = f" {context}" if context else ""
        for name in value:
            if name not in allowed:
                self.add(
                    path + (name,),
                    f"unknown key{where}{suggest(name, allowed)}; expected one of: "
                    + ", ".join(allowed),
                )
        for name in required:
            if name not in value:
                self.add(path + (name,), f"missing field{where}: '{name}' is required")
        for name, key in table.items():
            if name in value:
                raw = value[name]
                out[name] = raw if key.read is None else key.read(raw, path + (name,))
                continue
            if key.required and key.missing:
                self.add(path + (name,), key.missing)
            if key.default is not LEFT_OUT or key.required:
                out[name] = None if key.default is LEFT_OUT else key.default
        return out

    # -------------------------------------------------------------- scalars
    def number(
        self,
        value: Any,
        path: FieldPath,
        *,
        minimum: float | None = None,
        positive: bool = False,
        unit: str = "",
        what: str = "a number",
        infinite: bool = False,
    ) -> float | None:
        """A finite number (``_convert.real``; ±inf if ``infinite``), ``> 0`` or ``>= minimum``."""
        units = f" [{unit}]" if unit else ""
        bound = " > 0" if positive else (f" >= {minimum:g}" if minimum is not None else "")
        expected = f"{what}{bound}{units}"
        number = value
        if isinstance(value, str):
            # YAML 1.1 reads 1e-6 (no dot) as a string; accept it as the number it means.
            with contextlib.suppress(ValueError):
                number = float(value)
        try:
            out = _convert.real(number, "")
        except InvalidInputError:
            self.add(path, f"expected {expected}, got {describe(value)}")
            return None
        # ±inf only as YAML's .inf (a float), as before; the text 'inf' stays refused.
        if not math.isfinite(out) and not (infinite and math.isinf(out) and number is value):
            noun = what.split(" ", 1)[1] if what.startswith(("a ", "an ")) else what
            self.add(path, f"expected a finite {noun}{bound}{units}, got {value!r}")
            return None
        if positive and out <= 0.0 or minimum is not None and out < minimum:
            self.add(path, f"expected {expected}, got {value!r}")
            return None
        return out

    def integer(
        self, value: Any, path: FieldPath, minimum: int = 0, what: str = "an integer"
    ) -> int:
        """An integer ``>= minimum`` (``_convert.integer``; a file's 1.0 is not one), or -1."""
        if isinstance(value, int):
            with contextlib.suppress(InvalidInputError):
                return _convert.integer(value, what, minimum=minimum)
        self.add(path, f"expected {what} >= {minimum}, got {describe(value)}")
        return -1

    def string(self, value: Any, path: FieldPath, choices: Any = None, what: str = "a name") -> Any:
        """A non-empty string (``_convert.name``), one of ``choices`` if given, or ``None``."""
        try:
            value = _convert.name(value, what)
        except InvalidInputError:
            expected = f"one of {', '.join(choices)}" if choices else what
            self.add(path, f"expected {expected}, got {describe(value)}")
            return None
        if choices is not None and value not in choices:
            self.add(
                path,
                f"unknown value {value!r}{suggest(value, choices)}; expected one of: "
                + ", ".join(choices),
            )
            return None
        return value

    def boolean(self, value: Any, path: FieldPath) -> bool | None:
        """``true`` or ``false`` (``_convert.boolean``), or ``None``."""
        try:
            return _convert.boolean(value, "")
        except InvalidInputError:
            self.add(path, f"expected true or false, got {describe(value)}")
            return None

    def vector(
        self,
        value: Any,
        path: FieldPath,
        size: int | None,
        unit: str = "",
        what: str = "numbers",
        infinite: bool = False,
    ) -> np.ndarray | None:
        """A list of ``size`` numbers (any length if ``None``), each checked by :meth:`number`."""
        units = f" [{unit}]" if unit else ""
        count = f"{size} " if size is not None else ""
        if not isinstance(value, list) or (size is not None and len(value) != size):
            self.add(path, f"expected a list of {count}{what}{units}, got {describe(value)}")
            return None
        before = len(self.problems)
        out = [
            self.number(v, path + (i,), unit=unit, infinite=infinite) for i, v in enumerate(value)
        ]
        if len(self.problems) > before:
            return None
        return np.array(out, dtype=np.float64)

    def matrix(self, value: Any, path: FieldPath, cols: int | None, what: str) -> np.ndarray | None:
        """A list of rows of ``cols`` numbers (rows of one length if ``None``)."""
        if not isinstance(value, list) or not value:
            self.add(path, f"expected {what} (a list of rows), got {describe(value)}")
            return None
        rows = []
        for i, row in enumerate(value):
            r = self.vector(row, path + (i,), cols, what="numbers (one row)")
            if r is None:
                return None
            rows.append(r)
        if cols is None and len({len(r) for r in rows}) > 1:
            self.add(path, f"expected {what} with rows of equal length")
            return None
        return np.array(rows, dtype=np.float64)
