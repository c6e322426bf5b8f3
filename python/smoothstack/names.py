"""The one "did you mean" of the Python package: close matches of a name that was not found.

Every unknown name (a frame, a joint, a robot, a scenario key or value) is reported with the
candidates :func:`close_matches` picks, by :func:`close_matches_message` (the library's
``UnknownNameError``) or :func:`did_you_mean` (a scenario file's problems). The C++ core has
its own, ``smoothstack::closeMatchesMessage`` (``robot.hpp``).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = ["close_matches", "close_matches_message", "did_you_mean"]


def close_matches(name: object, candidates: Iterable[object], n: int = 5) -> list[str]:
    """Up to ``n`` candidates close to ``name``, the closest first.

    ``difflib``'s ratio ≥ 0.6, else the candidates that contain ``name`` or that it
    contains (case-insensitive), so that e.g. ``gripper`` still finds ``gripper_left_joint``.
    """
    names = [str(c) for c in candidates]
    matches = difflib.get_close_matches(str(name), names, n=n, cutoff=0.6)
    if not matches:
        needle = str(name).lower()
        matches = [c for c in names if needle and (needle in c.lower() or c.lower() in needle)]
    return matches[:n]


def close_matches_message(kind: str, name: object, candidates: Iterable[str]) -> str:
    """Return the message of an :class:`UnknownNameError` with the closest matches.

    Args:
        kind: What was looked up, e.g. ``"frame"``, ``"joint"`` or ``"robot"``.
        name: The name that was not found.
        candidates: The valid names.

    Returns:
        A message such as ``unknown frame 'tool' (closest matches: 'tool0', 'tool1')``.
    """
    names = list(candidates)
    matches = close_matches(name, names)
    if matches:
        hint = ", ".join(repr(m) for m in matches)
        return f"unknown {kind} {name!r} (closest matches: {hint})"
    return f"unknown {kind} {name!r} ({len(names)} {kind}s available, no close match)"


def did_you_mean(word: object, candidates: Iterable[object]) -> str:
    """`` (did you mean 'x'?)`` for the close matches of ``word`` (up to 3), or ``""``."""
    close = close_matches(word, candidates, n=3)
    return f" (did you mean {' or '.join(repr(c) for c in close)}?)" if close else ""
