"""Validation on the real stack: the timeline is a dry run of a ``_core.Stack``.

The C++ stack is the one model of what an operation does. The timeline is replayed on one,
with robot-free stand-in tasks (a request's checks depend on the names and the requested
order only), and every operation it refuses is a problem at that entry, with the time and
the order then. Stepped along the run, the same replay says whether the transitions end
before the run does. Here too: the bound on the size of a run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .. import _core
from ..exceptions import DuplicateTaskError, InvalidInputError, UnknownTaskError
from ..runner import MAX_RECORD_BYTES, TIME_TOLERANCE, apply_operation, record_bytes
from .problems import Checker, FieldPath, suggest
from .schema import TimelineEntry

#: Most control steps (rate × duration) of one run; see also runner.MAX_RECORD_BYTES.
MAX_STEPS = 10_000_000

# The stepped replay takes at most this many steps (coarser than the run's for long runs).
_COMPLETION_STEPS = 5000

# The settings that shape the transitions in time (the rest only change q̇).
_TIMING = ("duration", "profile", "mode", "strategy", "method")


def replay_timeline(
    ck: Checker,
    timeline: Sequence[TimelineEntry],
    names: Sequence[str],
    settings: Mapping[str, Any],
    rate: float | None = None,
    length: float | None = None,
) -> None:
    """Replay the timeline on a real stack; record what it refuses, and what cannot finish.

    Every operation is requested, in time order, from a ``_core.Stack`` of stand-in tasks
    (one per name of the file); one it refuses is a problem at its entry (the stack is
    unchanged by a refused request, so the replay goes on). Given the run's ``rate`` and
    ``length`` (smooth mode), the stack is stepped along the run with compatible swaps
    *not* skipped, so that its transitions are those of the worst case; if some are
    still under way at the end, a warning names the first operation requested since the
    stack was last at rest.

    Args:
        ck: Where problems and the warning go.
        timeline: The checked entries, in time order.
        names: The task names of the file.
        settings: The stack settings (the transitions' duration, profile, mode, strategy
            and method are used).
        rate: Control rate [Hz] of the run, or ``None`` not to step.
        length: Length of the run [s], or ``None`` not to step.
    """
    stack = _core.Stack(
        1,
        **{key: settings[key] for key in _TIMING},
        skip_compatible=False,
        max_events=16,
    )
    tasks = {n: _core.LinearTask(n, np.ones((1, 1)), np.ones(1)) for n in names}
    gone: dict[str, float] = {}  # task -> when it left the stack
    before = len(ck.problems)
    i = 0
    culprit = None  # the first operation applied since the stack was last at rest
    stepping = rate is not None and length is not None and settings["mode"] != _core.Mode.CLASSIC
    if stepping:
        dt = max(1.0 / rate, length / _COMPLETION_STEPS)
        for k in range(max(1, math.ceil(length / dt - 1e-9))):
            t = k * dt
            if not stack.busy:
                culprit = None
            while i < len(timeline) and timeline[i].t <= t + TIME_TOLERANCE:
                if _request(ck, stack, timeline[i], tasks, gone) and culprit is None:
                    culprit = timeline[i]
                i += 1
            stack.step(min(dt, length - t))
    unfinished = stepping and stack.busy and culprit is not None
    active = _core.EntryState.ACTIVE
    states = [f"{a.name} {a.state.value}" for a in stack.active if a.state != active]
    for entry in timeline[i:]:  # left out of the run (or not stepped): still checked
        _request(ck, stack, entry, tasks, gone)
    if unfinished and len(ck.problems) == before:
        ck.warn(
            ("timeline", culprit.index),
            f"the transitions requested from t = {culprit.t:g} s may not finish before the "
            f"run ends at t = {length:g} s (still under way then: {', '.join(states)}); the "
            "final stack may differ from the one asked: leave more time after the "
            "operation, or shorten the transitions ('duration' of the operation, or "
            "stack.duration)",
        )


def _request(
    ck: Checker, stack: Any, e: TimelineEntry, tasks: Mapping[str, Any], gone: dict[str, float]
) -> bool:
    """Request one entry from the stack; return whether it accepted it."""
    path: FieldPath = ("timeline", e.index)
    unknown = [k for k in ("task", "other") if getattr(e, k) not in (None, *tasks)]
    for key in unknown:
        name = getattr(e, key)
        ck.add(
            path + (key,),
            f"unknown task {name!r}{suggest(name, tasks)}; the tasks are: " + ", ".join(tasks),
        )
    if unknown:
        return False
    order = stack.order
    try:
        apply_operation(stack, e.operation(), tasks)
    except InvalidInputError as exc:
        key = _refused_field(e, exc, order)
        name = getattr(e, key) if isinstance(exc, UnknownTaskError) else None
        left = f"; it left the stack at t = {gone[name]:g} s" if name in gone else ""
        ck.add(
            path + ((key,) if key else ()),
            f"{exc} at t = {e.t:g} s{left} (stack then, top first: [{', '.join(order)}])",
        )
        return False
    now = stack.order
    for name in order:
        if name not in now:
            gone[name] = e.t
    return True


def _refused_field(e: TimelineEntry, exc: Exception, order: Sequence[str]) -> str | None:
    """The field of an entry that the stack's refusal is about, from the error's type."""
    if isinstance(exc, UnknownTaskError):
        return "other" if e.op == "swap" and e.task in order else "task"
    if isinstance(exc, DuplicateTaskError):
        return "task"
    return {"insert": "level", "move": "level", "swap": "other"}.get(e.op)


def check_steps(
    ck: Checker,
    rate: float,
    duration: float,
    width: tuple[int, int, tuple[int, ...]],
    path: FieldPath,
) -> None:
    """Refuse runs of more than :data:`MAX_STEPS` steps or too large a record.

    ``width`` is ``(nq, nv, task dims)``, what one step records.
    """
    steps = rate * duration
    if steps > MAX_STEPS:
        ck.add(
            path,
            f"duration {duration:g} s at rate {rate:g} Hz is {steps:.3g} control steps; at "
            f"most {MAX_STEPS:,} per run: lower the rate or the duration",
        )
        return
    nq, nv, dims = width
    size = record_bytes(max(1, round(steps)), nq, nv, dims)
    if size > MAX_RECORD_BYTES:
        ck.add(
            path,
            f"{round(steps):,} control steps of {nq + nv} variables and {len(dims)} tasks "
            f"would record {size / 1e9:.1f} GB; at most {MAX_RECORD_BYTES / 1e9:g} GB: lower "
            "the rate or the duration",
        )
