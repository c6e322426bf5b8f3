"""A UR5 reaching with its tool above an elbow task, then the elbow gets the priority.

Run: python examples/robot_reach.py
"""

import numpy as np
import pinocchio as pin

import smoothstack as ss

robot = ss.Robot.from_example("ur5")
q = np.array([0.0, -1.2, 1.5, -1.8, -1.6, 0.0])
robot.update(q)
tool = ss.tasks.FrameTask("tool", robot, "tool0", gain=4.0)
tool.set_target_from_current(pin.SE3(np.eye(3), np.array([0.05, -0.1, 0.1])), reference="world")
elbow = ss.tasks.JointTask("elbow", robot, ["elbow_joint"], target=[1.2], gain=2.0)

dt = 0.002
stack = ss.Stack(robot.nv, duration=0.3, damping=1e-6)
stack.push(tool)
stack.push(elbow)
peak = 0.0
previous = np.zeros(robot.nv)
for k in range(1500):
    if k == 750:
        robot.update(q)
        print(
            f"t = 1.5 s: tool error {np.linalg.norm(tool.compute_error()):.2e}, "
            f"elbow error {np.linalg.norm(elbow.compute_error()):.3f} rad"
        )
        stack.swap("tool", "elbow")  # the elbow now has priority: smoothly
    qdot = stack.step(dt, q)
    peak = max(peak, float(np.abs(qdot - previous).max()))
    previous = qdot
    q = robot.integrate(q, qdot, dt)
robot.update(q)
print(
    f"t = 3.0 s: tool error {np.linalg.norm(tool.compute_error()):.2e}, "
    f"elbow error {np.linalg.norm(elbow.compute_error()):.2e} rad"
)
print(f"largest per-step change of q̇: {peak:.4f} rad/s")
print("final order:", stack.order)
assert stack.order == ["elbow", "tool"] and not stack.busy
assert np.linalg.norm(elbow.compute_error()) < 1e-2
