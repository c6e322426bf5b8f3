"""Run by `make test-package` with the Python of a fresh virtual environment into which the
wheel was installed WITHOUT extras: the library works from numpy and Pinocchio alone, it
imports none of the application's packages, and the application's entry points name the
extra they need."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import numpy as np

APP_PACKAGES = ("yaml", "matplotlib", "jinja2", "meshcat", "tqdm", "mujoco")
INSTALL = "pip install 'smoothstack[app]'"

# Otherwise the checks below would pass for the wrong reason.
installed = [m for m in APP_PACKAGES if importlib.util.find_spec(m) is not None]
assert not installed, f"this environment has the app's packages: {installed}"

import smoothstack as ss  # noqa: E402
from smoothstack.tasks import FrameTask  # noqa: E402
from smoothstack.torque import TorqueController  # noqa: E402, F401 - library code, importable

# Section III's example: e1 (x = 1, y = 1) above e2 (x = 2, z = 2): q̇[1|2] = [1, 1, 2].
identity = np.eye(3)
stack = ss.Stack(nv=3, duration=0.3, profile="smoothstep")
stack.push(ss.LinearTask("e1", identity[[0, 1]], np.array([1.0, 1.0])), duration=0)
stack.push(ss.LinearTask("e2", identity[[0, 2]], np.array([2.0, 2.0])), duration=0)
qdot = stack.step(0.002)
assert np.allclose(qdot, [1.0, 1.0, 2.0], atol=1e-9), qdot

# A robot cycle: UR5 from example-robot-data, its tool moved 5 cm along world x.
robot = ss.Robot.from_example("ur5")
q = robot.q0.copy()
robot.update(q)
start = robot.frame_placement("tool0")
target = start.homogeneous.copy()
target[0, 3] += 0.05
tool = FrameTask("tool", robot, "tool0", target, error="decoupled", mask="xyz", gain=5.0)
stack = ss.Stack(robot.nv)
stack.push(tool, duration=0)
for _ in range(500):  # 1 s at 500 Hz: e(t) = e(0) exp(-5 t), 0.05 m -> 0.3 mm
    qdot, q = stack.step_integrate(0.002, q, robot)
robot.update(q)
reached = robot.frame_placement("tool0").translation
assert np.linalg.norm(reached - target[:3, 3]) < 1e-3, (reached, target[:3, 3])

imported = [m for m in APP_PACKAGES if sys.modules.get(m) is not None]
assert not imported, f"the library imported the application's packages: {imported}"

# The application without its extra: one error, naming the extra, before anything runs.
scenario = Path(__file__).resolve().parents[2] / "scenarios" / "ur5_reach.yaml"
from smoothstack.scenario import load_scenario  # noqa: E402

try:
    load_scenario(scenario)
except ss.MissingExtraError as exc:
    assert INSTALL in str(exc) and "pyyaml" in str(exc), exc
else:
    raise AssertionError("load_scenario worked without pyyaml")
try:
    import smoothstack.physics  # noqa: F401
except ss.MissingExtraError as exc:
    assert "pip install 'smoothstack[physics]'" in str(exc), exc
else:
    raise AssertionError("smoothstack.physics imported without mujoco")

command = Path(sys.executable).with_name("smoothstack")
done = subprocess.run(
    [str(command), "validate", str(scenario)], capture_output=True, text=True, check=False
)
assert done.returncode == 1, (done.returncode, done.stdout, done.stderr)
assert INSTALL in done.stderr and "Traceback" not in done.stderr, done.stderr
needed = ("pyyaml", "matplotlib", "jinja2", "meshcat", "tqdm")
assert all(p in done.stderr for p in needed), done.stderr
version = subprocess.run([str(command), "--version"], capture_output=True, text=True, check=False)
assert version.returncode == 0 and ss.__version__ in version.stdout, version

error = np.linalg.norm(reached - target[:3, 3])
print(f"library without extras OK (tool error {error:.1e} m); the CLI says: {done.stderr.strip()}")
