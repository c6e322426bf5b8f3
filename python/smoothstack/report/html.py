"""The report's ``index.html``: figures, metric tables, raw data links and the 3D replay.

The page is static and uses relative links only, so the report folder can be moved,
archived or opened offline.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..extras import require

__all__ = ["write_index", "render"]

jinja2 = require("jinja2", "writing the report's HTML page")
Markup = require("markupsafe", "writing the report's HTML page").Markup
# Autoescape: every value a template prints (titles, task and joint names, captions, file
# names: all from the user's scenario) is escaped; only the style sheet is marked safe.
_ENV = jinja2.Environment(autoescape=True, trim_blocks=True, lstrip_blocks=True)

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
    return str(x)


@dataclass(frozen=True)
class Table:
    """A table of the page: its header and rows (values formatted by the template)."""

    header: Sequence[str]
    rows: Sequence[Sequence[Any]]
    left: int = 1  # how many columns are left-aligned (the names)
    caption: str = ""  # a paragraph above it (bold label first, see _phase_tables)
    label: str = ""


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]], left: int = 1) -> Table:
    return Table(list(header), [[_fmt(v) for v in row] for row in rows], left)


# The one table layout of the reports (velocity and torque).
_MACROS = """
{% macro table(t) %}
{% if t.caption %}<p><b>{{ t.label }}</b>{{ t.caption }}</p>{% endif %}
<table>
<tr>{% for h in t.header %}<th class="{{ 'l' if loop.index0 < t.left }}">{{ h }}</th>
{%- endfor %}</tr>
{% for row in t.rows %}
<tr>{% for v in row %}<td class="{{ 'l' if loop.index0 < t.left }}">{{ v }}</td>
{%- endfor %}</tr>
{% endfor %}
</table>
{% endmacro %}
"""

_INDEX = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{{ title }}</title><style>{{ style }}</style></head><body>
<h1>{{ title }}</h1>
{% for note in notes %}<p class="note">{{ note }}</p>
{% endfor %}
<h2>Summary</h2>
{{ table(summary) }}
{% if ratios %}{{ table(ratios) }}{% endif %}
<h2>Figures</h2>
{% for name, caption in figures %}
<figure><img src="{{ name }}" alt="{{ caption }}"><figcaption>{{ caption }}</figcaption></figure>
{% endfor %}
<h2>Control jumps at the scheduled operations</h2>
{{ table(operations) }}
<h2>Task errors by phase</h2>
{% for t in phases %}{{ table(t) }}{% endfor %}
{% if replay %}
<h2>3D replay</h2>
<p class="note">Robots from left to right: {{ replay.labels | join(", ") }}; {{ replay.geometry }},
{{ replay.frames }} frames at {{ replay.fps }} fps, {{ "%.1f" | format(replay.bytes / 1e6) }} MB.
Open <a href="{{ replay.file }}">{{ replay.file }}</a> on its own for a larger view (the
animation controls are in the viewer's menu).</p>
<iframe src="{{ replay.file }}" loading="lazy"></iframe>
{% endif %}
<h2>Raw data</h2><ul>
{% for f in data_files %}<li><a href="{{ f }}">{{ f }}</a></li>
{% endfor %}
</ul></body></html>
"""


def render(template: str, **values: Any) -> str:
    """Renders a page of the reports: autoescaped, with the ``table`` macro and ``style``."""
    page = _ENV.from_string(_MACROS + template).render(style=Markup(_STYLE), **values)
    return page.strip() + "\n"


def _summary_table(metrics: Mapping[str, Any]) -> Table:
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


def _ratio_table(metrics: Mapping[str, Any]) -> Table | None:
    r = dict(metrics.get("ratios", {}))
    num, den = r.pop("numerator", "a"), r.pop("denominator", "b")
    if not r:
        return None
    return _table([f"ratio {num} / {den}", "value"], [(k, v) for k, v in r.items()])


def _operation_table(metrics: Mapping[str, Any]) -> Table:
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


def _phase_tables(metrics: Mapping[str, Any]) -> list[Table]:
    out = []
    for lb in metrics["labels"]:
        phases = metrics["runs"][lb]["phase_errors"]
        names = list(phases[0]["errors"]) if phases else []
        rows = [
            (f"{p['start']:.3g}–{p['end']:.3g}", *[p["errors"][n] for n in names]) for p in phases
        ]
        t = _table(["phase (s)", *names], rows)
        caption = ": ‖e‖ at the end of each phase (– = not in the stack)"
        out.append(Table(t.header, t.rows, t.left, caption=caption, label=lb))
    return out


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
    if replay:
        replay = {
            "labels": [], "geometry": "", "frames": None, "fps": None, "bytes": 0, **replay,
            "file": Path(replay["path"]).name,
        }  # fmt: skip
    page = render(
        _INDEX,
        title=title,
        notes=list(notes),
        summary=_summary_table(metrics),
        ratios=_ratio_table(metrics),
        figures=list(figures),
        operations=_operation_table(metrics),
        phases=_phase_tables(metrics),
        replay=replay,
        data_files=list(data_files),
    )
    path = outdir / "index.html"
    path.write_text(page, encoding="utf-8")
    return path
