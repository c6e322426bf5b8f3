"""PD-servoed forward dynamics: how well the joints track a run's reference (Section VI-B).

On HRP-2 the stack's ``q̇`` is integrated into a reference posture ``q*`` that high-gain
PD position servos at 500 Hz track, without velocity feedforward and without integral
term. This module simulates that on the robot of a :class:`~smoothstack.runner.Run`
with its root (the waist) fixed:

* the fixed-base model is the run's model with the root joint locked
  (``pin.buildReducedModel``), under gravity;
* each joint's servo computes ``τ = Kp (q* − θ) − Kd θ̇`` at the control rate (zero-order
  hold), clipped to the URDF effort limits, where ``θ`` is the motor position;
* rigid joints: ``θ = q`` and the motor inertia is added to the model's armature;
* elastic joints (optional, on by default to expose vibrations, as the flexibility of
  a real robot's drives): a motor of inertia ``B`` drives the link through a spring
  ``K_s`` with a little damping ``D_s``::

      M(q) q̈ + h(q, q̇) = K_s (θ − q) + D_s (θ̇ − q̇)
      B θ̈ = τ − K_s (θ − q) − D_s (θ̇ − q̇)

* integration: semi-implicit Euler with ``substeps`` physics steps per control step
  (4 kHz at 500 Hz).

Gains are set per joint from the diagonal of the joint-space inertia at the initial
posture, so that each servo has the same bandwidth: ``Kp = (2π f)² (M_ii + B_i)``,
``Kd = 2 ζ (2π f) (M_ii + B_i)``, ``K_s = (2π f_s)² M_ii``. The simulation starts at
the static equilibrium of the initial reference under gravity (no start-up transient).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from .exceptions import InvalidInputError, NumericalError
from .runner import Run

__all__ = [
    "ServoConfig",
    "ServoSimulation",
    "Tracking",
    "fixed_base_model",
    "track",
    "high_pass",
    "residual",
]


@dataclass(frozen=True)
class ServoConfig:
    """Parameters of the servoed simulation.

    Args:
        rate: Servo rate (Hz); ``None`` uses the run's control rate.
        physics_rate: Target physics rate (Hz); the number of substeps per servo period
            is ``ceil(physics_rate / rate)``.
        pd_frequency: Servo bandwidth ``f`` (Hz).
        pd_damping: Servo damping ratio ``ζ``.
        motor_inertia: Motor inertia ``B_i`` as a fraction of ``M_ii`` (reflected rotor
            inertia of a geared drive).
        elastic: Model a spring between motor and link.
        spring_frequency: ``f_s`` (Hz) of each link on its spring.
        spring_damping: Damping ratio of the spring ``ζ_s``.
        gravity: Simulate gravity (not compensated by the servos).
        clip: Clip the torques to the model's effort limits.
    """

    rate: float | None = None
    physics_rate: float = 4000.0
    pd_frequency: float = 10.0
    pd_damping: float = 0.7
    motor_inertia: float = 1.0
    elastic: bool = True
    spring_frequency: float = 8.0
    spring_damping: float = 0.03
    gravity: bool = True
    clip: bool = True


@dataclass
class Tracking:
    """The servoed tracking of a run, sampled at the servo instants.

    Attributes:
        t: Servo instants (s), shape ``(N,)``.
        joint_names: The servoed joints (the run's actuated joints).
        q_ref: Reference positions ``q*`` (rad), shape ``(N, n)``.
        qdot_ref: Reference velocities (the run's ``q̇``), shape ``(N, n)``.
        q: Measured link positions (rad), shape ``(N, n)``.
        qdot: Measured link velocities (rad/s), shape ``(N, n)``.
        tau: Commanded torques after clipping (N·m), shape ``(N, n)``.
        saturated: Whether each torque was clipped, shape ``(N, n)``.
        config: The :class:`ServoConfig` used, as a dict.
        label: The run's label.
        wall_time: Time taken by the simulation (s).
    """

    t: np.ndarray
    joint_names: list[str]
    q_ref: np.ndarray
    qdot_ref: np.ndarray
    q: np.ndarray
    qdot: np.ndarray
    tau: np.ndarray
    saturated: np.ndarray
    config: dict[str, Any] = field(default_factory=dict)
    label: str = ""
    wall_time: float = 0.0

    @property
    def error(self) -> np.ndarray:
        """Tracking error ``q* − q`` (rad), shape ``(N, n)``."""
        return self.q_ref - self.q

    def index(self, joint: str) -> int:
        """Column of ``joint`` in the arrays."""
        try:
            return self.joint_names.index(joint)
        except ValueError:
            raise InvalidInputError(f"joint {joint!r} is not tracked") from None

    def residual_vibration(
        self, joint: str, start: float, window: float = 0.5, cutoff_window: float = 0.1
    ) -> float:
        """RMS of the high-passed tracking error of a joint over ``[start, start + window)``.

        See :func:`residual` (rad).
        """
        return residual(self.t, self.error[:, self.index(joint)], start, window, cutoff_window)

    @classmethod
    def from_run(cls, run: Run) -> Tracking:
        """The tracking a run recorded in the loop (``run_schedule`` with a TrackingPlant).

        Raises:
            InvalidInputError: The run has no servo signals.
        """
        if "servo_q" not in run.signals:
            raise InvalidInputError("the run has no servo signals (run it with a TrackingPlant)")
        nv = run.signals["servo_q"].shape[1]
        idx = np.asarray(run.meta.get("servo_indices", range(run.q.shape[1] - nv, run.q.shape[1])))
        qdot_ref = run.qdot[:, run.v_indices] if run.v_indices.size else run.qdot[:, -nv:]
        return cls(  # as track(run) gives it: q_ref the run's q (the servo aimed one step ahead)
            t=run.t.copy(),
            joint_names=list(run.meta.get("servo_joints") or run.joint_names),
            q_ref=run.q[:, idx],
            qdot_ref=qdot_ref,
            q=run.signals["servo_q"],
            qdot=run.signals["servo_v"],
            tau=run.signals["servo_tau"],
            saturated=run.signals["servo_saturated"].astype(bool),
            config=dict(run.meta.get("servo") or {}),
            label=str(run.meta.get("label", run.meta.get("mode", ""))),
            wall_time=float(run.meta.get("servo_wall_time", 0.0)),
        )

    def save_npz(self, path: str | Path) -> Path:
        """Write the tracking to a compressed ``.npz`` file."""
        path = Path(path)
        arrays = ("t", "q_ref", "qdot_ref", "q", "qdot", "tau", "saturated")
        np.savez_compressed(
            path,
            **{k: getattr(self, k) for k in arrays},
            joint_names=np.array(json.dumps(self.joint_names)),
            config=np.array(json.dumps(self.config)),
            label=np.array(self.label),
        )
        return path


def high_pass(x: np.ndarray, n: int) -> np.ndarray:
    """Remove the slow part of a signal: ``x`` minus a twice-applied centred moving average.

    A twice-applied moving average (a triangular window of ``2n − 1`` samples) keeps
    linear trends, so a lagging but smooth tracking error is mostly removed while
    oscillations faster than about ``rate / n`` pass.

    Args:
        x: Signal, shape ``(N,)``.
        n: Moving-average length in samples (``>= 1``; rounded up to an odd number).
    """
    x = np.asarray(x, dtype=np.float64)
    if n <= 1 or x.size < 2:
        return x - x.mean() if n > 1 else np.zeros_like(x)
    n += 1 - n % 2  # an odd length keeps the average centred (no half-sample lag)
    kernel = np.ones(n) / n
    pad = n
    xp = np.concatenate((np.full(pad, x[0]), x, np.full(pad, x[-1])))
    low = np.convolve(np.convolve(xp, kernel, mode="same"), kernel, mode="same")
    return x - low[pad:-pad]


def residual(
    t: np.ndarray, x: np.ndarray, start: float, window: float = 0.5, cutoff_window: float = 0.1
) -> float:
    """RMS of the high-passed signal over ``[start, start + window)``.

    Args:
        t: Sample times (s), uniformly spaced.
        x: Signal (e.g. a joint's tracking error, rad).
        start: Start of the window (s), e.g. the first insertion.
        window: Window length (s).
        cutoff_window: Moving-average length of :func:`high_pass` (s); 0.1 s keeps what
            oscillates faster than about 10 Hz.
    """
    t = np.asarray(t)
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    hp = high_pass(x, max(1, int(round(cutoff_window / dt))))
    sel = (t >= start - 1e-12) & (t < start + window - 1e-12)
    return float(np.sqrt(np.mean(hp[sel] ** 2))) if np.any(sel) else float("nan")


def fixed_base_model(model: pin.Model, q: np.ndarray) -> tuple[pin.Model, np.ndarray]:
    """The model with its root joint (e.g. a free flyer) locked at ``q``'s root placement.

    Args:
        model: A model whose first joint is the root.
        q: Full configuration, shape ``(nq,)``.

    Returns:
        The reduced model (a copy of ``model`` if it has no free flyer) and the indices in
        ``q`` of its coordinates.
    """
    if model.njoints < 2:
        raise InvalidInputError("the model has no joint")
    root = model.joints[1]
    if root.shortname() != "JointModelFreeFlyer":
        return pin.Model(model), np.arange(model.nq)  # a copy: the caller's stays untouched
    reduced = pin.buildReducedModel(model, [1], np.asarray(q, dtype=np.float64))
    return reduced, np.arange(root.nq, model.nq)


def _gains(model: pin.Model, q: np.ndarray, cfg: ServoConfig) -> tuple[np.ndarray, ...]:
    """``(B, Kp, Kd, K_s, D_s)`` per joint, from the diagonal of the inertia at ``q``."""
    m_diag = np.diag(pin.crba(model, model.createData(), q)).copy()
    b = cfg.motor_inertia * m_diag
    w = 2.0 * np.pi * cfg.pd_frequency
    ws = 2.0 * np.pi * cfg.spring_frequency
    inertia = m_diag + b
    kp, kd = w**2 * inertia, 2.0 * cfg.pd_damping * w * inertia
    return b, kp, kd, ws**2 * m_diag, 2.0 * cfg.spring_damping * ws * m_diag


class ServoSimulation:
    """The fixed-base robot under its joints' PD servos, stepped one servo period at a time.

    The one servo model of the package: :func:`track` drives it with a recorded run's
    reference, :class:`smoothstack.plants.TrackingPlant` with the stack's, step by step.

    Args:
        robot_model: The full model (its root, e.g. a free flyer, is locked at ``q0``).
        q0: The initial full configuration (nq,): the first reference, at whose static
            equilibrium under gravity the simulation starts.
        rate: Servo rate [Hz].
        config: Simulation parameters (its ``rate`` is not read: ``rate`` is).

    Raises:
        InvalidInputError: A model with a joint whose nq != nv (a continuous joint).
    """

    def __init__(self, robot_model: pin.Model, q0: np.ndarray, rate: float, config: ServoConfig):
        cfg = self.config = config
        model, self.indices = fixed_base_model(robot_model, q0)
        if not cfg.gravity:
            model.gravity = pin.Motion.Zero()
        if model.nq != model.nv:
            raise InvalidInputError(
                "the servo simulation supports joints with nq == nv only (no continuous joint)"
            )
        self.model = model
        self.joint_names = [str(n) for n in list(model.names)[1:]]
        self.substeps = max(1, int(np.ceil(cfg.physics_rate / rate)))
        self.h = 1.0 / (rate * self.substeps)
        q_ref0 = np.asarray(q0, dtype=np.float64)[self.indices]
        self.b, self.kp, self.kd, self.ks, self.ds = _gains(model, q_ref0, cfg)
        lim = np.asarray(model.effortLimit, dtype=np.float64).copy()
        lim[~np.isfinite(lim) | (lim <= 0)] = np.inf
        self.limit = lim
        self.data = model.createData()
        if not cfg.elastic:
            # Rigid drive: the motor inertia adds to the link's (on top of the model's own).
            model.armature = np.asarray(model.armature, dtype=np.float64) + self.b
        # Static equilibrium at the first reference: Kp (q* − θ) = g(q), θ − q = g(q) / K_s.
        compliance = 1.0 / self.kp + (1.0 / self.ks if cfg.elastic else 0.0)
        q = q_ref0.copy()
        for _ in range(50):
            grav = pin.computeGeneralizedGravity(model, self.data, q)
            q_new = q_ref0 - grav * compliance
            if np.max(np.abs(q_new - q)) < 1e-13:
                break
            q = q_new
        grav = pin.computeGeneralizedGravity(model, self.data, q)
        self.q = q
        self.theta = q + grav / self.ks if cfg.elastic else q.copy()
        self.v = np.zeros(model.nv)
        self.theta_dot = np.zeros(model.nv)
        self.time = 0.0

    def step(self, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One servo period towards the joint reference ``target`` [rad] (n,).

        Returns:
            The torques commanded over it (after clipping) [N·m] and which were clipped.

        Raises:
            NumericalError: The simulation diverged (gains too high for the substeps).
        """
        cfg, model, data, h = self.config, self.model, self.data, self.h
        q, v = self.q, self.v
        if cfg.elastic:
            raw = self.kp * (target - self.theta) - self.kd * self.theta_dot
        else:
            raw = self.kp * (target - q) - self.kd * v
        tau = np.clip(raw, -self.limit, self.limit) if cfg.clip else raw
        for _ in range(self.substeps):
            if cfg.elastic:
                spring = self.ks * (self.theta - q) + self.ds * (self.theta_dot - v)
                a = pin.aba(model, data, q, v, spring)
                self.theta_dot += h * (tau - spring) / self.b
                self.theta += h * self.theta_dot
            else:
                a = pin.aba(model, data, q, v, tau)
            v += h * a
            q += h * v
        if not np.all(np.isfinite(q)):
            raise NumericalError(f"the servo simulation diverged at t = {self.time:.3f} s")
        self.time += h * self.substeps
        return tau, tau != raw


def track(
    run: Run,
    config: ServoConfig | None = None,
    robot_model: pin.Model | None = None,
    **overrides: Any,
) -> Tracking:
    """Simulate the PD-servoed tracking of a run's joint reference.

    Args:
        run: The run; its ``q`` (joint part) is the reference ``q*`` and its ``q̇`` (joint
            part) the reference velocity. The robot model is rebuilt from
            ``run.meta["robot"]`` (an example-robot-data name) unless given.
        config: Simulation parameters; keyword ``overrides`` replace some of them.
        robot_model: The full model of the run's robot (same joint order).
        **overrides: Fields of :class:`ServoConfig`.

    Returns:
        The :class:`Tracking`.

    Raises:
        NumericalError: The simulation diverged (gains too high for the substeps).
    """
    import time

    cfg = dataclasses.replace(config or ServoConfig(), **overrides)
    if robot_model is None:
        import example_robot_data

        robot_model = example_robot_data.load(str(run.meta.get("robot", "talos"))).model
    rate = float(cfg.rate or run.rate)
    sim = ServoSimulation(robot_model, run.q[0], rate, cfg)
    idx = sim.indices
    q_ref = run.q[:, idx]
    qdot_ref = run.qdot[:, run.v_indices] if run.v_indices.size else run.qdot[:, -sim.model.nv :]
    if abs(rate - run.rate) > 1e-9:
        # Resample the reference (zero-order hold) to the servo instants.
        n = int(round(run.t[-1] * rate)) + 1
        t = np.arange(n) / rate
        k = np.minimum(np.searchsorted(run.t, t + 1e-12, side="right") - 1, run.n_steps - 1)
        q_ref, qdot_ref = q_ref[k], qdot_ref[k]
    else:
        t = run.t.copy()
    n = t.size
    nv = sim.model.nv
    q_log = np.empty((n, nv))
    v_log = np.empty((n, nv))
    tau_log = np.empty((n, nv))
    sat_log = np.zeros((n, nv), dtype=bool)
    start = time.perf_counter()
    for k in range(n):
        q_log[k] = sim.q
        v_log[k] = sim.v
        # The servo targets the reference of the next instant (the integrated q̇_k).
        tau_log[k], sat_log[k] = sim.step(q_ref[min(k + 1, n - 1)])
    wall = time.perf_counter() - start
    return Tracking(
        t=t,
        joint_names=sim.joint_names,
        q_ref=q_ref,
        qdot_ref=qdot_ref,
        q=q_log,
        qdot=v_log,
        tau=tau_log,
        saturated=sat_log,
        config=dataclasses.asdict(cfg),
        label=str(run.meta.get("label", run.meta.get("mode", ""))),
        wall_time=wall,
    )
