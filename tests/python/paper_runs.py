"""The paper's experiment for the tests: ``scenarios/paper_talos.yaml``, run in both modes."""

from __future__ import annotations

from pathlib import Path

from smoothstack.scenario import load_scenario, run_scenario

PAPER = Path(__file__).resolve().parents[2] / "scenarios" / "paper_talos.yaml"


def paper_runs(rate: float | None = None, duration: float | None = None) -> dict:
    """Run the paper's scenario in classic then smooth mode; returns mode -> run."""
    scenario = load_scenario(PAPER)
    return {
        mode: run_scenario(scenario, mode, rate=rate, duration=duration)
        for mode in ("classic", "smooth")
    }
