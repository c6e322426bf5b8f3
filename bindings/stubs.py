"""Writes the typed stubs of smoothstack._core: nanobind's stubgen, then the strict arguments.

The bindings' strict arguments (bindings/arguments.hpp) accept None at nanobind's dispatch, so
that None is refused with the package's InvalidInputError rather than a TypeError; nanobind then
writes ``| None`` after each of them. Their stub names are spelt ``strict.<type>`` so that this
script can take that back: ``strict.float | None`` is a float, ``strict.float | None | None``
(an optional one) a ``float | None``.

Usage: ``python bindings/stubs.py OUTPUT`` (``make stubs``; tests/python/test_stubs.py).
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from pathlib import Path

# The stub name of each strict type, as the stubs write it.
_TYPES = {"Mask": "Sequence[bool]", "Names": "Sequence[str]"}
_STRICT = re.compile(r"strict\.(\w+)( \| None)?( \| None)?")


def _annotation(match: re.Match[str]) -> str:
    name = _TYPES.get(match[1], match[1])
    return name + (" | None" if match[3] else "")


def main(output: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        raw = Path(tmp) / "_core.pyi"
        cmd = [sys.executable, "-m", "nanobind.stubgen", "-q", "-m", "smoothstack._core"]
        subprocess.run([*cmd, "-o", str(raw)], check=True, timeout=120)
        text = raw.read_text()
    text = text.replace("import strict\n", "")
    text = text.replace("from numpy.typing import NDArray", "from numpy.typing import ArrayLike, NDArray")
    Path(output).write_text(_STRICT.sub(_annotation, text))


if __name__ == "__main__":
    main(sys.argv[1])
