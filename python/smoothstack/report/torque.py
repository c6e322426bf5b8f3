"""The torque section of a report: torques, contact forces, CoM and the per-step torque change.

:func:`smoothstack.report.write_report` writes it for the runs of a torque scenario
(``run.formulation == "torque"``), in the same folder layout as a velocity report::

    index.html          the tables and figures below
    metrics.json        label -> :func:`smoothstack.report.metrics.torque_metrics`
    run_<label>.npz     each run (:meth:`smoothstack.runner.Run.save_npz`; torques and
                        forces under ``signals/``)
    torques.png         the torques of the report's joints
    forces.png          each contact's normal force, commanded and measured
    com.png             the centre of mass
    jumps.png           the per-step torque change (the one definition of a jump)
"""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..runner import Run
from .metrics import step_changes, torque_metrics

__all__ = ["write_torque_report"]

_COLORS = {"classic": "tab:red", "smooth": "tab:blue"}

_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>{{ title }}</title><style>{{ style }}</style></head><body>
<h1>{{ title }}</h1>
<p>Torque-level stack on the robot simulated in MuJoCo, {{ "%g" | format(rate) }} Hz control.
Classic applies every operation at once; smooth blends the laws (eq. 18/19), and releases or
makes a contact through a blend of the stacks with the rigid contact and with its force
zero.</p>
{% for p in problems %}<p class="note">Not in this report: {{ p }}</p>
{% endfor %}
{{ table(summary) }}
<h2>Per operation: the largest per-step |Δτ|∞, from its request to the next one's</h2>
{{ table(operations) }}
{% for name, caption in images %}
<h2>{{ caption }}</h2><figure><img src="{{ name }}" alt="{{ caption }}"></figure>
{% endfor %}
<h2>Raw data</h2><ul>
{% for f in data_files %}<li><a href="{{ f }}">{{ f }}</a></li>
{% endfor %}
</ul></body></html>
"""


def _color(label: str, run: Run) -> Any:
    return _COLORS.get(label) or _COLORS.get(str(run.meta.get("mode")))


def write_torque_report(
    outdir: str | Path,
    runs: Mapping[str, Run],
    title: str,
    slug: Callable[[str], str],
    problems: list[str],
) -> Path:
    """Writes the torque report of ``runs`` (label -> run) in ``outdir``; returns index.html.

    A figure that fails is left out and named in ``problems`` (and on the page).
    """
    from .figures import plt, save_figure

    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    metrics = {label: torque_metrics(run) for label, run in runs.items()}
    data_files = ["metrics.json"]
    for label, run in runs.items():
        data_files.append(f"run_{slug(label)}.npz")
        run.save_npz(out / data_files[-1])
    first = next(iter(runs.values()))
    ops = [float(op["time"]) for op in first.operations if op["op"] != "target"]
    images: list[tuple[str, str]] = []

    def figure(name: str, caption: str, ylabels: list[str], height: float, draw: Any) -> None:
        try:
            n = len(ylabels)
            fig, axes = plt.subplots(n, 1, figsize=(9, height * n), sharex=True, squeeze=False)
            axes = axes[:, 0]
            for ax, ylabel in zip(axes, ylabels, strict=True):
                ax.set_ylabel(ylabel, fontsize=8)
                for t in ops:
                    ax.axvline(t, color="0.8", lw=0.6, zorder=0)
            legend = draw(axes)
            axes[0].legend(**legend)
            axes[-1].set_xlabel("t [s]")
            fig.tight_layout()
            save_figure(fig, out / name)
        except Exception as exc:  # noqa: BLE001 - one figure must not stop the report
            problems.append(f"{name}: {type(exc).__name__}: {exc}")
            return
        images.append((name, caption))

    joints = list(first.meta.get("report_joints") or []) or first.joint_names[:3]

    def torques(axes: Any) -> dict:
        for ax, joint in zip(axes, joints, strict=True):
            column = first.joint_names.index(joint)
            for label, run in runs.items():
                ax.plot(
                    run.t,
                    run.signals["tau"][:, column],
                    color=_color(label, run),
                    lw=0.8,
                    label=label,
                )
        return {"fontsize": 8}

    figure("torques.png", "Torques", [f"τ {j} [N·m]" for j in joints], 2.2, torques)
    contacts = list(first.meta.get("contacts") or [])

    def forces(axes: Any) -> dict:
        for i, (ax, contact) in enumerate(zip(axes, contacts, strict=True)):
            for label, run in runs.items():
                c = _color(label, run)
                ax.plot(
                    run.t,
                    run.signals["force"][:, 6 * i + 2],
                    color=c,
                    lw=0.9,
                    label=f"{label}: commanded",
                )
                measured = run.signals[f"wrench:{contact}"][:, 2]
                ax.plot(run.t, measured, color=c, lw=0.6, ls=":", label=f"{label}: simulator")
        return {"fontsize": 7, "ncol": 2}

    figure("forces.png", "Contact forces", [f"f_z {c} [N]" for c in contacts], 2.6, forces)

    def com(axes: Any) -> dict:
        for a, ax in enumerate(axes):
            for label, run in runs.items():
                ax.plot(
                    run.t, run.signals["com"][:, a], color=_color(label, run), lw=0.9, label=label
                )
        return {"fontsize": 8}

    figure("com.png", "Centre of mass", [f"CoM {axis} [m]" for axis in "xyz"], 2.0, com)

    def jumps(axes: Any) -> dict:
        for label, run in runs.items():
            if run.n_steps > 1:
                axes[0].semilogy(
                    run.t[1:],
                    step_changes(run) + 1e-12,
                    color=_color(label, run),
                    lw=0.6,
                    label=label,
                )
        return {"fontsize": 8}

    figure("jumps.png", "Per-step torque change", ["max |Δτ| per step [N·m]"], 3.0, jumps)
    (out / "metrics.json").write_text(json.dumps(metrics, indent=2, default=str))

    from .html import Table, render

    summary = []
    for label, m in metrics.items():
        fell = f"fell at {m['fall_time']:.2f} s" if m["fell"] else "stands"
        numbers = (m["largest_jump"], m["typical_change"], m["effort_excess"])
        summary.append([label, fell, *("-" if x is None else f"{x:.3g}" for x in numbers)])
    head = ["run", "outcome", "largest per-step |Δτ|∞ [N·m]", "median per-step |Δτ|∞"]
    op_rows = []
    for i, op in enumerate(next(iter(metrics.values()))["operations"]):
        own = [m["operations"][i : i + 1] for m in metrics.values()]  # [] if that run ended first
        cells = [f"{o[0]['jump']:.3g}" if o else "-" for o in own]
        op_rows.append([f"{op['t']:.2f}", f"{op['op']} {op['name']}", *cells])
    page = render(
        _PAGE,
        title=title,
        rate=first.rate,
        problems=problems,
        summary=Table([*head, "effort excess [N·m]"], summary, left=2),
        operations=Table(
            ["t [s]", "operation", *(f"{label} jump [N·m]" for label in metrics)], op_rows, left=2
        ),
        images=images,
        data_files=data_files,
    )
    (out / "index.html").write_text(page, encoding="utf-8")
    return out / "index.html"
