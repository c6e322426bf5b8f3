"""The report: files, metrics.json, npz, figures, index.html and the 3D replay."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from paper_runs import paper_runs

from smoothstack.report import write_report
from smoothstack.report.metrics import compute_metrics, phases
from smoothstack.runner import Run
from smoothstack.tracking import track


@pytest.fixture(scope="module")
def runs():
    # A short, low-rate version of the experiment: enough for the files to be checked.
    return paper_runs(rate=100.0, duration=2.2)


@pytest.fixture(scope="module")
def report(runs, tmp_path_factory):
    outdir = tmp_path_factory.mktemp("report")
    tracks = {m: track(r, physics_rate=2000.0) for m, r in runs.items()}
    index = write_report(outdir, runs, tracks, title="test report", replay=True, replay_fps=5)
    return outdir, index


def test_files_exist(report):
    outdir, index = report
    assert index == outdir / "index.html"
    for name in (
        "metrics.json",
        "run_classic.npz",
        "run_smooth.npz",
        "tracking_classic.npz",
        "control.png",
        "task_velocity.png",
        "chest.png",
        "errors.png",
        "replay.html",
    ):
        assert (outdir / name).stat().st_size > 0, name
    for png in outdir.glob("*.png"):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert png.stat().st_size > 10_000


def test_metrics_json(report, runs):
    outdir, _ = report
    m = json.loads((outdir / "metrics.json").read_text())
    assert m["labels"] == ["classic", "smooth"]
    assert m["joint"] == "torso_1_joint"
    for label in ("classic", "smooth"):
        r = m["runs"][label]
        assert {
            "jumps",
            "operation_jumps",
            "phase_errors",
            "step_time",
            "joint_limit_margin",
            "final_stack",
        } <= set(r)
        assert {"max_dqdot", "peak_acceleration"} <= set(r["jumps"])
        assert {"median_ms", "p99_ms"} <= set(r["step_time"])
        # The report's step times are the run's recorded ones, in ms.
        st = runs[label].step_time * 1e3
        assert r["step_time"]["median_ms"] == pytest.approx(np.median(st), rel=1e-12)
        assert r["step_time"]["p99_ms"] == pytest.approx(np.percentile(st, 99), rel=1e-12)
        assert r["step_time"]["median_ms"] <= r["step_time"]["p99_ms"] <= st.max()
        assert {"residual_vibration", "max_abs_error"} <= set(m["tracking"][label])
    ratios = m["ratios"]
    assert ratios["max_dqdot"] > 10.0
    assert ratios["peak_acceleration"] == pytest.approx(ratios["max_dqdot"])
    assert "residual_vibration" in ratios
    assert m["replay"]["frames"] >= 10


def test_npz_roundtrip(report, runs):
    outdir, _ = report
    with np.load(outdir / "run_classic.npz") as f:
        assert {"t", "q", "qdot"} <= set(f.files)
        assert f["qdot"].shape == runs["classic"].qdot.shape
    back = Run.load_npz(outdir / "run_smooth.npz")
    np.testing.assert_array_equal(back.q, runs["smooth"].q)


def test_index_references_everything(report):
    outdir, index = report
    text = index.read_text()
    assert text.startswith("<!DOCTYPE html>")
    for name in (
        "control.png",
        "task_velocity.png",
        "chest.png",
        "errors.png",
        "metrics.json",
        "run_classic.npz",
        "run_smooth.npz",
        "replay.html",
    ):
        assert name in text, name
    for ref in re.findall(r'(?:src|href)="([^"]+)"', text):
        assert (outdir / ref).exists(), ref  # relative links only, all present


def test_replay_is_self_contained(report):
    outdir, _ = report
    html = (outdir / "replay.html").read_text()
    assert "<script" in html and "animation" in html
    assert "http://127.0.0.1" not in html and "localhost:" not in html
    assert (outdir / "replay.html").stat().st_size < 40e6


def test_phases_and_phase_errors(runs):
    run = runs["classic"]
    assert phases(run)[:3] == [(0.0, 0.5), (0.5, 1.0), (1.0, 1.5)]
    m = compute_metrics(runs)
    first = m["runs"]["classic"]["phase_errors"][0]
    assert first["errors"]["head"] is None and first["errors"]["waist"] == 0.0
    head = m["runs"]["classic"]["phase_errors"][1]["errors"]["head"]
    assert head is not None and head > 0


def test_report_without_tracking_or_replay(runs, tmp_path):
    index = write_report(tmp_path, {"smooth": runs["smooth"]}, None, replay=False)
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["tracking"] == {} and "replay" not in m
    assert (tmp_path / "control.png").exists() and index.exists()
