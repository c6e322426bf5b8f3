"""The report's ``index.html``: figures, metric tables, raw data links and the 3D replay.

The page is static and uses relative links only, so the report folder can be moved,
archived or opened offline.
"""

from __future__ import annotations

import html
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = ["write_index"]

_STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 1300px; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0 1em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: right; }
th { background: #f2f2f2; } td.l, th.l { text-align: left; }
img { max-width: 100%; border: 1px solid #eee; }
figure { margin: 1em 0; } figcaption { font-size: 0.9em; color: #555; }
iframe { width: 100%; height: 600px; border: 1px solid #ccc; }
.note { color: #555; font-size: 0.9em; }
"""


def _fmt(x: Any, digits: int = 4) -> str:
    if x is None:
        return "–"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, float):
        if x == 0.0:
            return "0"
        if abs(x) >= 1e4 or abs(x) < 1e-3:
            return f"{x:.{max(digits - 1, 1)}e}"
        return f"{x:.{digits}g}"
    if isinstance(x, (list, tuple)):
        return ", ".join(_fmt(v, digits) for v in x)
    return html.escape(str(x))


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]], left: int = 1) -> str:
    out = ["<table><tr>"]
    out += [
        f'<th class="{"l" if i < left else ""}">{html.escape(h)}</th>' for i, h in enumerate(header)
    ]
    out.append("</tr>")
    for row in rows:
        out.append(
            "<tr>"
            + "".join(
                f'<td class="{"l" if i < left else ""}">{_fmt(v)}</td>' for i, v in enumerate(row)
            )
            + "</tr>"
        )
    out.append("</table>")
    return "\n".join(out)


def _summary_table(metrics: Mapping[str, Any]) -> str:
    labels = metrics["labels"]
    runs = metrics["runs"]
    tr = metrics.get("tracking", {})
    u = metrics.get("units") or {"velocity": "rad/s", "acceleration": "rad/s²", "position": "rad"}
    v, acc, pos = u["velocity"], u["acceleration"], u["position"]

    def per_run(get: Any) -> list[Any]:
        return [get(runs[lb]) for lb in labels]

    def jumps(key: str) -> list[Any]:
        return per_run(lambda r: r["jumps"].get(key))

    def margin(key: str) -> list[Any]:
        return per_run(lambda r: (r["joint_limit_margin"] or {}).get(key))

    def held(r: Mapping[str, Any]) -> Mapping[str, Any]:
        return r.get("saturation") or {}

    rows = [
        (f"largest per-step |Δq̇| ({v}, ∞-norm)", jumps("max_dqdot")),
        ("  at t (s)", jumps("max_dqdot_time")),
        ("  joint", jumps("max_dqdot_joint")),
        (f"peak acceleration Δq̇/dt ({acc})", jumps("peak_acceleration")),
        (f"typical per-step |Δq̇| while moving ({v})", jumps("typical_dqdot")),
        ("largest / typical", jumps("max_over_typical")),
        (f"largest |q̇| ({v})", jumps("max_qdot")),
        ("time per control step, median (ms)", per_run(lambda r: r["step_time"]["median_ms"])),
        ("time per control step, p99 (ms)", per_run(lambda r: r["step_time"]["p99_ms"])),
        (f"joint-limit margin ({pos})", margin("margin")),
        ("  tightest joint", margin("joint")),
        *(
            (
                f"smallest clearance of {name} (m)",
                per_run(lambda r, n=name: (r.get("clearance") or {}).get(n)),
            )
            for name in sorted({n for lb in labels for n in (runs[lb].get("clearance") or {})})
        ),
        ("steps with a joint held at a bound", per_run(lambda r: held(r).get("steps_fraction"))),
        ("  joints held", per_run(lambda r: ", ".join(held(r).get("joints") or {}) or "none")),
        ("final stack", per_run(lambda r: ", ".join(r.get("final_stack") or []))),
    ]
    if tr:
        j = metrics["joint"]

        def tracked(key: str) -> list[Any]:
            return [tr.get(lb, {}).get(key) for lb in labels]

        rows += [
            (f"{j}: max |q* − q| (rad)", tracked("max_abs_error")),
            (f"{j}: max |q* − q| in the window (rad)", tracked("max_abs_error_window")),
            (f"{j}: residual vibration, RMS high-passed (rad)", tracked("residual_vibration")),
            (f"{j}: peak-to-peak high-passed after +0.1 s (rad)", tracked("peak_to_peak_after")),
            ("servo ticks with a clipped torque (fraction)", tracked("saturated_fraction")),
        ]
    return _table(["metric", *labels], [(name, *vals) for name, vals in rows])


def _ratio_table(metrics: Mapping[str, Any]) -> str:
    r = dict(metrics.get("ratios", {}))
    num, den = r.pop("numerator", "a"), r.pop("denominator", "b")
    if not r:
        return ""
    return _table([f"ratio {num} / {den}", "value"], [(k, v) for k, v in r.items()])


def _operation_table(metrics: Mapping[str, Any]) -> str:
    labels = metrics["labels"]
    v = (metrics.get("units") or {}).get("velocity", "rad/s")
    ops = metrics["runs"][labels[0]]["operation_jumps"]
    rows = []
    for i, op in enumerate(ops):
        row: list[Any] = [f"{op['op']} {op['task'] or ''}", op["time"]]
        for lb in labels:
            oj = metrics["runs"][lb]["operation_jumps"]
            row += [oj[i]["jump"], oj[i]["over_typical"]] if i < len(oj) else [None, None]
        rows.append(row)
    header = ["operation", "t (s)"]
    for lb in labels:
        header += [f"{lb} |Δq̇| ({v})", f"{lb} / typical"]
    return _table(header, rows)


def _phase_table(metrics: Mapping[str, Any]) -> str:
    out = []
    for lb in metrics["labels"]:
        phases = metrics["runs"][lb]["phase_errors"]
        names = list(phases[0]["errors"]) if phases else []
        rows = [
            (f"{p['start']:.3g}–{p['end']:.3g}", *[p["errors"][n] for n in names]) for p in phases
        ]
        out.append(
            f"<p><b>{html.escape(lb)}</b>: ‖e‖ at the end of each phase (– = not in the stack)</p>"
        )
        out.append(_table(["phase (s)", *names], rows))
    return "\n".join(out)


def write_index(
    outdir: str | Path,
    title: str,
    metrics: Mapping[str, Any],
    figures: Sequence[tuple[str, str]],
    data_files: Sequence[str],
    replay: Mapping[str, Any] | None = None,
    notes: Sequence[str] = (),
) -> Path:
    """Write ``index.html`` in ``outdir``.

    Args:
        outdir: The report folder.
        title: Page title.
        metrics: The output of :func:`smoothstack.report.metrics.compute_metrics`.
        figures: (file name relative to ``outdir``, caption) pairs.
        data_files: Raw data files (relative names) to link.
        replay: The summary returned by :func:`~smoothstack.report.replay.write_replay`
            (with ``path``), or ``None``.
        notes: Extra paragraphs (plain text).

    Returns:
        The path of ``index.html``.
    """
    outdir = Path(outdir)
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
    ]
    parts += [f'<p class="note">{html.escape(n)}</p>' for n in notes]
    parts.append("<h2>Summary</h2>")
    parts.append(_summary_table(metrics))
    parts.append(_ratio_table(metrics))
    parts.append("<h2>Figures</h2>")
    for name, caption in figures:
        parts.append(
            f'<figure><img src="{html.escape(name)}" alt="{html.escape(caption)}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>"
        )
    parts.append("<h2>Control jumps at the scheduled operations</h2>")
    parts.append(_operation_table(metrics))
    parts.append("<h2>Task errors by phase</h2>")
    parts.append(_phase_table(metrics))
    if replay:
        rel = Path(replay["path"]).name
        parts.append("<h2>3D replay</h2>")
        parts.append(
            f'<p class="note">Robots from left to right: '
            f"{html.escape(', '.join(replay.get('labels', [])))}; "
            f"{html.escape(str(replay.get('geometry', '')))}, {replay.get('frames')} frames at "
            f"{replay.get('fps')} fps, {replay.get('bytes', 0) / 1e6:.1f} MB. "
            f'Open <a href="{html.escape(rel)}">{html.escape(rel)}</a> on its own for a larger '
            "view (the animation controls are in the viewer's menu).</p>"
        )
        parts.append(f'<iframe src="{html.escape(rel)}" loading="lazy"></iframe>')
    parts.append("<h2>Raw data</h2><ul>")
    parts += [f'<li><a href="{html.escape(f)}">{html.escape(f)}</a></li>' for f in data_files]
    parts.append("</ul></body></html>")
    path = outdir / "index.html"
    path.write_text("\n".join(p for p in parts if p), encoding="utf-8")
    return path
