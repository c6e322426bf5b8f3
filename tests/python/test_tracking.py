"""Section VI-B: PD-servoed forward dynamics of TALOS with the waist fixed."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from paper_runs import paper_runs

from smoothstack.tracking import ServoConfig, fixed_base_model, high_pass, residual, track

JOINT = "torso_1_joint"


@pytest.fixture(scope="module")
def runs():
    # Up to 1.5 s: the first insertion (0.5 s) and its aftermath.
    return paper_runs(duration=1.5)


@pytest.fixture(scope="module")
def tracks(runs):
    return {mode: track(run) for mode, run in runs.items()}


def test_fixed_base_model(runs):
    import example_robot_data

    model = example_robot_data.load("talos").model
    fixed, idx = fixed_base_model(model, runs["classic"].q[0])
    assert fixed.nq == model.nq - 7 and fixed.nv == model.nv - 6
    assert list(idx) == list(range(7, model.nq))
    assert list(fixed.names)[1:] == list(model.names)[2:]


def test_tracking_shapes_and_limits(runs, tracks):
    run, tr = runs["classic"], tracks["classic"]
    n = run.n_steps
    assert tr.q.shape == tr.q_ref.shape == tr.tau.shape == (n, len(run.joint_names))
    assert tr.joint_names == run.joint_names
    np.testing.assert_array_equal(tr.q_ref, run.joint_q)
    import example_robot_data

    limits = example_robot_data.load("talos").model.effortLimit[6:]
    assert np.all(np.abs(tr.tau) <= limits + 1e-9)
    assert np.all(np.isfinite(tr.q))
    # High-gain servos: the chest follows within a few mrad.
    assert np.abs(tr.error[:, tr.index(JOINT)]).max() < 0.02


def test_starts_at_equilibrium(tracks):
    # Before the first insertion the reference is constant: nothing must move.
    tr = tracks["smooth"]
    before = tr.t < 0.45
    assert np.abs(tr.qdot[before]).max() < 1e-6
    assert np.ptp(tr.q[before], axis=0).max() < 1e-7


def test_classic_vibrates_more_than_smooth(tracks):
    vib = {m: tr.residual_vibration(JOINT, start=0.5, window=0.5) for m, tr in tracks.items()}
    assert vib["classic"] > 1.5 * vib["smooth"]
    peak = {m: np.abs(tr.error[:, tr.index(JOINT)][tr.t < 1.0]).max() for m, tr in tracks.items()}
    assert peak["classic"] > peak["smooth"]


def test_rigid_joints_also_run(runs):
    tr = track(runs["classic"], ServoConfig(elastic=False, physics_rate=2000.0))
    assert np.all(np.isfinite(tr.q))
    assert tr.config["elastic"] is False


def test_high_pass_keeps_oscillation_and_removes_ramps():
    t = np.arange(0, 2, 0.002)
    ramp = 0.3 * t + 0.1
    assert np.abs(high_pass(ramp, 50)[100:-100]).max() < 1e-12
    wave = 0.01 * np.sin(2 * np.pi * 15 * t)
    assert residual(t, ramp + wave, 0.5, 1.0, 0.1) > 0.5 * 0.01 / np.sqrt(2)


def test_model_is_untouched(runs):
    import example_robot_data

    model = example_robot_data.load("talos").model
    armature = model.armature.copy()
    track(runs["smooth"], robot_model=model, physics_rate=1000.0, elastic=False)
    np.testing.assert_array_equal(model.armature, armature)
    assert model.gravity == pin.Motion(np.array([0, 0, -9.81, 0, 0, 0]))


def test_the_tracking_plant_in_the_loop_is_the_replay_of_the_run():
    # One servo model (ServoSimulation), two drivers: in the loop (TrackingPlant, through
    # run_scenario(servo=...)) and afterwards (track(run)): the same servo trajectory.
    from paper_runs import PAPER

    from smoothstack.scenario import load_scenario, run_scenario
    from smoothstack.tracking import Tracking

    scenario = load_scenario(PAPER)
    for elastic in (True, False):
        cfg = ServoConfig(elastic=elastic)
        run = run_scenario(scenario, "classic", duration=0.8, servo=cfg)
        plain = run_scenario(scenario, "classic", duration=0.8)
        np.testing.assert_array_equal(run.qdot, plain.qdot)  # the servo does not feed back
        looped, replayed = Tracking.from_run(run), track(plain, cfg)
        assert looped.joint_names == replayed.joint_names
        for field in ("q", "qdot", "q_ref", "qdot_ref"):
            np.testing.assert_array_equal(getattr(looped, field), getattr(replayed, field))
        # The last step's torques differ: the replay holds the last reference, the loop has
        # the next one.
        np.testing.assert_array_equal(looped.tau[:-1], replayed.tau[:-1])
        assert np.abs(looped.error).max() > 1e-4  # the servos do lag: the check is not empty
        assert looped.residual_vibration(JOINT, 0.5) == replayed.residual_vibration(JOINT, 0.5)
