"""The ``smoothstack`` command line: run, compare and validate scenario files.

::

    smoothstack validate scenarios/ur5_reach.yaml
    smoothstack run scenarios/ur5_reach.yaml --mode classic -o reports/ur5
    smoothstack compare scenarios/paper_talos.yaml --tracking
    smoothstack compare scenarios/ur5_reach.yaml --a damping=0 --b damping=1e-2

Exit codes: 0 success, 2 a usage or scenario error (the message is on stderr, nothing is
written), 1 a failure while running, or a part of the report (a figure, the 3D replay)
that could not be written (each on stderr; the rest of the report is written), or the
``app`` extra not installed (``pip install 'smoothstack[app]'``; nothing is run). See
``docs/scenarios.md`` for the file format.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import shutil
import sys
import traceback
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from .exceptions import MissingExtraError, ScenarioError
from .extras import check_installed, require

__all__ = ["main", "build_parser"]

EXIT_OK = 0
EXIT_FAILURE = 1
EXIT_USAGE = 2


class _UsageError(Exception):
    """A command-line problem that argparse cannot see (exit code 2)."""


def _override(text: str) -> tuple[str, Any]:
    from .scenario import parse_override

    try:
        return parse_override(text)
    except ScenarioError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("command line: ")) from None


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``smoothstack`` (subcommands ``run``, ``compare``, ``validate``)."""
    from . import __version__
    from .stack import MODES

    parser = argparse.ArgumentParser(
        prog="smoothstack",
        description="Prioritized task-space control with continuous task scheduling "
        "(Keith et al., IROS 2011): run scenario files and write reports.",
        epilog="File format: docs/scenarios.md. Exit codes: 0 success, 2 usage or scenario "
        "error, 1 failure while running.",
    )
    parser.add_argument("--version", action="version", version=f"smoothstack {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("scenario", metavar="SCENARIO", help="the scenario file (YAML)")
    running = argparse.ArgumentParser(add_help=False)
    # argparse's default is None: "not given", the file's value is kept.
    running.add_argument(
        "-o", "--outdir", help="report folder (default: reports/<scenario>-<mode or compare>/)"
    )
    running.add_argument(
        "--duration",
        type=float,
        metavar="S",
        help="run length in s (replaces the file's; later operations are left out)",
    )
    running.add_argument(
        "--rate", type=float, metavar="HZ", help="control rate in Hz (replaces the file's)"
    )
    running.add_argument(
        "--tracking",
        action="store_true",
        help="also simulate the PD-servoed tracking of each run (Section VI-B; needs a robot)",
    )
    running.add_argument(
        "--no-replay", action="store_true", help="do not write the meshcat 3D replay (faster)"
    )
    running.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    running.add_argument("--debug", action="store_true", help="show Python tracebacks of failures")

    p_run = sub.add_parser(
        "run",
        parents=[common, running],
        help="run a scenario and write its report",
        description="Run a scenario once and write its report: run_<mode>.npz (t, q, qdot, "
        "per-task errors...), events.json, the figures and index.html. Prints the report's "
        "path.",
    )
    p_run.add_argument("--mode", choices=MODES, help="stack mode (default: the file's stack.mode)")

    def settings_option(sub: argparse.ArgumentParser, flag: str, dest: str, what: str) -> None:
        """A repeatable ``KEY=VALUE`` option of stack settings."""
        sub.add_argument(
            flag,
            dest=dest,
            action="append",
            type=_override,
            default=[],
            metavar="KEY=VALUE",
            help=f"{what} (repeatable)",
        )

    settings_option(p_run, "--set", "sets", "replace a stack setting, e.g. --set damping=1e-2")

    p_cmp = sub.add_parser(
        "compare",
        parents=[common, running],
        help="run a scenario twice (classic vs smooth, or two settings) side by side",
        description="Run a scenario twice and write one report with both runs side by side, "
        "and print the metrics table. Without --a/--b: classic vs smooth. With them: the "
        "file's settings changed by --a for the first run and by --b for the second.",
    )
    settings_option(p_cmp, "--a", "a", "a stack setting of the first run")
    settings_option(p_cmp, "--b", "b", "a stack setting of the second run")

    p_val = sub.add_parser(
        "validate",
        parents=[common],
        help="check a scenario without running it",
        description="Check a scenario file (keys, types, names, the timeline) without "
        "running it; prints OK and a one-line summary.",
    )
    p_val.add_argument("--debug", action="store_true", help="show Python tracebacks")
    return parser


# ---------------------------------------------------------------------- helpers


def _check_options(scenario: Any, args: argparse.Namespace) -> None:
    if args.tracking and scenario.formulation == "torque":
        raise _UsageError(
            "--tracking: not for a torque scenario (its robot is already simulated, torque "
            "controlled, in MuJoCo)"
        )
    if args.tracking and scenario.robot is None:
        raise _UsageError("--tracking needs a robot; this scenario has none")
    if args.tracking and scenario.robot.nq - scenario.robot.nv > int(scenario.robot.free_flyer):
        raise _UsageError(
            "--tracking supports robots whose joints have one coordinate each; this one has "
            "continuous joints (cos, sin)"
        )


#: The list of the files the last run wrote in its report folder (the next run removes
#: them, and only them, before writing its own).
MANIFEST = ".smoothstack-report.json"


def _prepare_outdir(outdir: Path) -> bool:
    """Create the report folder and check it is writable, before anything is simulated.

    Returns:
        Whether the folder was created (a failed run removes it again if still empty).
    """
    if outdir.exists() and not outdir.is_dir():
        raise _UsageError(f"cannot write the report to {outdir}: it is a file, not a folder")
    created = not outdir.exists()
    try:
        outdir.mkdir(parents=True, exist_ok=True)
        probe = outdir / ".smoothstack-write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise _UsageError(f"cannot write the report to {outdir}: {reason}") from None
    return created


def _discard_outdir(outdir: Path, created: bool) -> None:
    """After a failed run: remove the folder made for it if nothing was written there."""
    if created:
        with contextlib.suppress(OSError):
            outdir.rmdir()  # only succeeds if empty


def _previous_outputs(outdir: Path) -> list[Path]:
    """The files that the previous run recorded in the folder's manifest.

    Only plain file names listed there (no folders, no paths) are returned, so that a
    damaged or edited manifest cannot point outside the folder.
    """
    manifest = outdir / MANIFEST
    try:
        names = json.loads(manifest.read_text(encoding="utf-8")).get("files", [])
    except (OSError, ValueError, AttributeError):
        return []
    out = []
    for name in names:
        if isinstance(name, str) and name and Path(name).name == name and name != MANIFEST:
            path = outdir / name
            if path.is_file() and not path.is_symlink():
                out.append(path)
    return out


def _snapshot(outdir: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in outdir.iterdir() if p.is_file()}


def _track(runs: Mapping[str, Any], quiet: bool) -> dict[str, Any]:
    """The servoed tracking each run simulated in its loop (``--tracking``: a TrackingPlant)."""
    from .tracking import Tracking

    out = {}
    for label, run in runs.items():
        out[label] = Tracking.from_run(run)
        if not quiet:
            sys.stderr.write(f"  {label:>10s} tracking {out[label].wall_time:5.1f} s\n")
    return out


def _write_outputs(
    outdir: Path,
    scenario: Any,
    runs: Mapping[str, Any],
    tracking: Mapping[str, Any] | None,
    replay: bool,
    title: str,
    failures: list[str],
) -> Path:
    """Write the report and the CLI's own files; list what failed in ``failures``."""
    from .report import write_report

    # The previous run's files go first, so that none is left beside the new ones; files
    # this command did not write (the user's) are never touched.
    for old in _previous_outputs(outdir):
        old.unlink()
    (outdir / MANIFEST).unlink(missing_ok=True)
    before = _snapshot(outdir)
    try:
        # A robot-free scenario has nothing to show in 3D.
        replay = replay and scenario.robot is not None
        index = write_report(
            outdir,
            runs,
            tracking,
            title=title,
            replay=replay,
            robot=scenario.robot,
            failures=failures,
        )
        events = {
            "scenario": str(scenario.path),
            "summary": scenario.summary(),
            "runs": {
                label: {
                    "mode": run.meta.get("mode"),
                    "settings": run.meta.get("settings"),
                    "rate": run.rate,
                    "duration": float(run.n_steps * run.dt),
                    "operations": run.operations,
                    "skipped_operations": run.meta.get("skipped_operations", []),
                    "events": run.events,
                    "final_stack": run.meta.get("final_stack"),
                    "unfinished": run.meta.get("unfinished", []),
                }
                for label, run in runs.items()
            },
        }
        (outdir / "events.json").write_text(
            json.dumps(events, indent=2, default=str) + "\n", encoding="utf-8"
        )
        shutil.copyfile(scenario.path, outdir / "scenario.yaml")
    finally:
        after = _snapshot(outdir)
        mine = sorted(n for n, m in after.items() if before.get(n) != m and n != MANIFEST)
        (outdir / MANIFEST).write_text(
            json.dumps({"written_by": "smoothstack", "files": mine}, indent=1) + "\n",
            encoding="utf-8",
        )
    return index


@contextlib.contextmanager
def _progress(label: str, enabled: bool) -> Iterator[Callable[[int, int], None] | None]:
    """A run's progress callback ``(k, n)``: a tqdm bar on stderr, None with ``--quiet``.

    The bar is closed when the run ends, also early (a torque run stops when the robot falls).
    """
    if not enabled:
        yield None
        return
    tqdm = require("tqdm", "the progress bar").tqdm
    bars = []  # made at the first step, when the number of steps is known

    def progress(k: int, n: int) -> None:
        if not bars:
            bars.append(tqdm(total=n, desc=f"{label:>10s}", unit=" steps", file=sys.stderr))
        bars[0].update(k + 1 - bars[0].n)

    try:
        yield progress
    finally:
        for bar in bars:
            bar.close()


def _fmt(value: Any, spec: str = ".4g") -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return format(value, spec)
    return str(value)


def _text_table(labels: Sequence[str], rows: Sequence[tuple[str, list[str]]]) -> str:
    width = max(len(r[0]) for r in rows)
    cols = [max(len(lbl), *(len(r[1][i]) for r in rows)) for i, lbl in enumerate(labels)]
    lines = [
        " " * width + "  " + "  ".join(f"{lbl:>{c}}" for lbl, c in zip(labels, cols, strict=True))
    ]
    for name, values in rows:
        lines.append(
            f"{name:<{width}}  " + "  ".join(f"{v:>{c}}" for v, c in zip(values, cols, strict=True))
        )
    return "\n".join(lines)


def _torque_table(runs: Mapping[str, Any]) -> str:
    """The comparison table of torque runs (report.metrics.torque_metrics)."""
    from .report.metrics import torque_metrics

    metrics = {label: torque_metrics(run) for label, run in runs.items()}
    labels = list(runs)

    def row(name: str, get: Any) -> tuple[str, list[str]]:
        return name, [_fmt(get(metrics[lbl])) for lbl in labels]

    rows = [
        row("outcome", lambda m: f"fell at {m['fall_time']:.2f} s" if m["fell"] else "stood"),
        row("max |Δτ| per step [N.m]", lambda m: m["largest_jump"]),
        row("median |Δτ| per step [N.m]", lambda m: m["typical_change"]),
        row("effort excess [N.m]", lambda m: m["effort_excess"]),
        row("median step time [ms]", lambda m: m["step_time"]["median_ms"]),
        row("final stack", lambda m: ", ".join(m["final_stack"] or []) or "(empty)"),
    ]
    return _text_table(labels, rows)


def _metrics_table(runs: Mapping[str, Any]) -> str:
    """The comparison table printed by ``compare`` (from report.metrics)."""
    from .report.metrics import compute_metrics

    if next(iter(runs.values())).formulation == "torque":
        return _torque_table(runs)
    metrics = compute_metrics(runs)
    labels = list(runs)
    rows: list[tuple[str, list[str]]] = []

    def row(name: str, get: Any) -> None:
        rows.append((name, [_fmt(get(metrics["runs"][lbl])) for lbl in labels]))

    u = metrics["units"]
    row(f"max |Δq̇| per step [{u['velocity']}]", lambda m: m["jumps"].get("max_dqdot"))
    row("  at t [s]", lambda m: m["jumps"].get("max_dqdot_time"))
    row("  joint", lambda m: m["jumps"].get("max_dqdot_joint"))
    row(f"peak acceleration [{u['acceleration']}]", lambda m: m["jumps"].get("peak_acceleration"))
    row("max / typical per-step change", lambda m: m["jumps"].get("max_over_typical"))
    row(f"max |q̇| [{u['velocity']}]", lambda m: m["jumps"].get("max_qdot"))
    row("median step time [ms]", lambda m: m["step_time"]["median_ms"])
    row(
        f"joint-limit margin [{u['position']}]",
        lambda m: (m["joint_limit_margin"] or {}).get("margin"),
    )
    first = runs[labels[0]]
    for name in first.clearance:
        row(f"smallest clearance {name} [m]", lambda m, n=name: (m.get("clearance") or {}).get(n))
    row("final stack", lambda m: ", ".join(m["final_stack"] or []) or "(empty)")
    final = {lbl: metrics["runs"][lbl]["phase_errors"][-1]["errors"] for lbl in labels}
    for name in first.task_names:
        rows.append((f"final ‖e‖ {name}", [_fmt(final[lbl].get(name)) for lbl in labels]))
    if len(labels) == 2:
        a, b = (metrics["runs"][lbl]["jumps"].get("max_dqdot") for lbl in labels)
        ratio = a / b if a is not None and b else None
        rows.append((f"max |Δq̇| ratio {labels[0]} / {labels[1]}", [_fmt(ratio), ""]))
    return _text_table(labels, rows)


def _label(changes: Mapping[str, Any]) -> str:
    return ",".join(f"{k}={v}" for k, v in changes.items())


# ---------------------------------------------------------------------- commands


def _warn(scenario: Any, running: bool = False) -> None:
    """Print the scenario's warnings; a run checks its own end instead of the estimate.

    The estimate of transitions that cannot finish (a ``timeline`` warning) is made with
    the file's settings; ``run`` and ``compare`` replace it by what each run did, with the
    command line's settings (:func:`_warn_unfinished`).
    """
    for warning in scenario.warnings:
        if running and warning.field.startswith("timeline"):
            continue
        sys.stderr.write(f"warning: {warning}\n")


def _warn_unfinished(label: str, run: Any) -> None:
    """A run that ended with transitions under way did not reach the stack asked for."""
    unfinished = run.meta.get("unfinished")
    if not unfinished:
        return
    what = ", ".join(f"{u['task']} {u['state']}" for u in unfinished)
    final = ", ".join(run.meta.get("final_stack") or []) or "empty"
    sys.stderr.write(
        f"warning: run {label!r}: transitions were still under way when it ended at "
        f"t = {run.n_steps * run.dt:g} s ({what}); final stack, top first: [{final}]\n"
    )


def _cmd_validate(args: argparse.Namespace, scenario: Any) -> int:
    print(f"OK {scenario.summary()}")
    return EXIT_OK


def _cmd_run(args: argparse.Namespace, scenario: Any) -> int:
    overrides = dict(args.sets)
    settings = scenario.settings(args.mode, **overrides)  # checked before anything runs
    scenario.run_length(args.rate, args.duration)
    mode = settings["mode"]
    plan = [(mode, args.mode, overrides)]
    return _run_and_report(args, scenario, plan, mode, f"{scenario.title} ({mode})", False)


def _cmd_compare(args: argparse.Namespace, scenario: Any) -> int:
    if args.a or args.b:
        changes = [dict(args.a), dict(args.b)]
        labels = [_label(c) or "file" for c in changes]
        if labels[0] == labels[1]:
            labels = ["a", "b"]
    else:
        changes = [{"mode": "classic"}, {"mode": "smooth"}]
        labels = ["classic", "smooth"]
    for change in changes:
        scenario.settings(**change)  # checked before anything runs
    scenario.run_length(args.rate, args.duration)
    plan = []
    for label, change in zip(labels, changes, strict=True):
        change = dict(change)
        plan.append((label, change.pop("mode", None), change))
    title = f"{scenario.title}: {labels[0]} vs {labels[1]}"
    return _run_and_report(args, scenario, plan, "compare", title, True)


def _run_and_report(
    args: argparse.Namespace,
    scenario: Any,
    plan: Sequence[tuple[str, str | None, Mapping[str, Any]]],
    suffix: str,
    title: str,
    table: bool,
) -> int:
    """Make the runs of ``plan`` (label, mode, settings), then write their report.

    Prints the metrics table (if ``table``) and the report's path; returns the exit code.
    """
    from .scenario import run_scenario
    from .tracking import ServoConfig

    _check_options(scenario, args)
    outdir = Path(args.outdir or Path("reports") / f"{scenario.path.stem}-{suffix}")
    created = _prepare_outdir(outdir)
    failures: list[str] = []
    runs: dict[str, Any] = {}  # the runs, as they are made (for the warnings)

    def work() -> tuple[Path, str | None]:
        for label, mode, settings in plan:
            with _progress(label[:10], not args.quiet) as progress:
                runs[label] = run_scenario(
                    scenario,
                    mode,
                    progress,
                    rate=args.rate,
                    duration=args.duration,
                    label=label,
                    settings=settings,
                    servo=ServoConfig() if args.tracking else None,
                )
            _warn_unfinished(label, runs[label])
        tracks = _track(runs, args.quiet) if args.tracking else None
        text = _metrics_table(runs) if table else None
        replay = not args.no_replay
        return _write_outputs(outdir, scenario, runs, tracks, replay, title, failures), text

    result = _running(args, work, runs)
    if isinstance(result, int):
        _discard_outdir(outdir, created)
        return result
    index, text = result
    if text is not None:
        print(text)
    print(index.resolve())
    return _report_failures(failures, outdir)


def _report_failures(failures: Sequence[str], outdir: Path) -> int:
    """Parts of the report that could not be written: on stderr, and exit code 1.

    The rest of the report is written (its path is printed on stdout); the page says
    what is missing too.
    """
    if not failures:
        return EXIT_OK
    for failure in failures:
        sys.stderr.write(f"smoothstack: part of the report failed: {failure}\n")
    hint = " (--no-replay skips the 3D replay)" if any("replay" in f for f in failures) else ""
    sys.stderr.write(f"smoothstack: the rest of the report is in {outdir}{hint}\n")
    return EXIT_FAILURE


def _running(args: argparse.Namespace, work: Any, runs: Mapping[str, Any]) -> Any:
    """Call ``work()``; a failure there is a run failure (exit 1), reported in one line.

    numpy's and matplotlib's floating-point warnings are not let through as such: they
    come from values beyond the float range (extreme references, gains or damping), which
    the report shows as missing metrics and clipped figures; one sentence says so, with
    the largest velocity of each run. Other warnings are printed once each.
    """
    import numpy as np

    with warnings.catch_warnings(record=True) as caught, np.errstate(all="ignore"):
        warnings.simplefilter("always")
        try:
            return work()
        except (KeyboardInterrupt, ScenarioError):
            raise
        except Exception as exc:  # noqa: BLE001 - reported to the user, with --debug for details
            if args.debug:
                traceback.print_exc()
            hint = "" if args.debug else " (run with --debug for the traceback)"
            sys.stderr.write(
                f"smoothstack: error while running {args.scenario}: "
                f"{type(exc).__name__}: {exc}{hint}\n"
            )
            return EXIT_FAILURE
        finally:
            _explain_warnings(caught, runs)


#: Beyond this |q̇| a run is reported as extreme (figures are clipped at 1e100).
_EXTREME = 1e100


def _explain_warnings(caught: Sequence[warnings.WarningMessage], runs: Mapping[str, Any]) -> None:
    import numpy as np

    extreme = []
    for label, run in runs.items():
        qd = np.abs(np.asarray(run.qdot))
        finite = qd[np.isfinite(qd)]
        peak = float(finite.max()) if finite.size else 0.0
        if finite.size < qd.size or peak > _EXTREME:
            what = "non-finite values" if finite.size < qd.size else f"|q̇| up to {peak:.3g}"
            extreme.append(f"{label}: {what}")
    numeric = [w for w in caught if issubclass(w.category, RuntimeWarning)]
    if extreme or numeric:
        where = f" ({'; '.join(extreme)})" if extreme else ""
        sys.stderr.write(
            f"warning: the run reached extreme values{where}: some numbers exceeded the "
            "floating-point range while running or writing the report. Metrics that "
            "overflowed are shown as missing and the figures are clipped at ±1e100; look "
            "for extreme task references, gains or damping.\n"
        )
    others = dict.fromkeys(
        f"{w.category.__name__}: {' '.join(str(w.message).split())}"
        for w in caught
        if not issubclass(w.category, (RuntimeWarning, DeprecationWarning))
    )
    for text in others:
        sys.stderr.write(f"warning: {text}\n")


def _is_torque_scenario(path: str) -> bool:
    """Whether the file says ``formulation: torque``.

    An unreadable file is not: the velocity scenario's loader then reports why.
    """
    from .scenario.reading import read_yaml

    try:
        data, _ = read_yaml(Path(path), str(path))
    except ScenarioError:
        return False
    return isinstance(data, dict) and data.get("formulation") == "torque"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``smoothstack`` command line.

    Args:
        argv: The arguments (without the program name); ``None`` reads ``sys.argv``.

    Returns:
        The exit code: 0 success, 2 usage or scenario error, 1 failure while running.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if args.command is not None:  # --help and --version work without the app extra
            check_installed("this command")
    except SystemExit as exc:  # --help (0) or a usage error (2, already printed)
        return int(exc.code) if isinstance(exc.code, int) else EXIT_USAGE
    except MissingExtraError as exc:  # also from parsing: --set/--a/--b values are YAML
        sys.stderr.write(f"smoothstack: {exc}\n")
        return EXIT_FAILURE
    if args.command is None:
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    from .scenario import load_scenario, load_torque_scenario

    command = {"run": _cmd_run, "compare": _cmd_compare, "validate": _cmd_validate}
    try:
        if _is_torque_scenario(args.scenario):
            scenario = load_torque_scenario(args.scenario)
        else:
            scenario = load_scenario(args.scenario)
        _warn(scenario, running=args.command != "validate")
        return command[args.command](args, scenario)
    except (ScenarioError, _UsageError) as exc:
        sys.stderr.write(f"smoothstack: {exc}\n")
        return EXIT_USAGE
    except MissingExtraError as exc:  # MuJoCo, for a torque scenario
        sys.stderr.write(f"smoothstack: {exc}\n")
        return EXIT_FAILURE
    except KeyboardInterrupt:
        sys.stderr.write("smoothstack: interrupted\n")
        return 130
    except Exception as exc:  # noqa: BLE001 - never a traceback for a user's command
        if getattr(args, "debug", False):
            traceback.print_exc()
        sys.stderr.write(f"smoothstack: error: {type(exc).__name__}: {exc}\n")
        return EXIT_FAILURE


if __name__ == "__main__":
    sys.exit(main())
