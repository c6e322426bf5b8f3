"""A UR5 reaching with its tool while a posture task fills the null space, then a swap.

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
posture = ss.tasks.PostureTask("posture", robot, gain=1.0)

dt = 0.002
stack = ss.Stack(robot.nv, duration=0.3, damping=1e-6)
stack.push(tool)
stack.push(posture)
peak = 0.0
previous = np.zeros(robot.nv)
for k in range(1500):
    if k == 750:
        stack.swap("tool", "posture")  # the posture now has priority: smoothly
    qdot = stack.step(dt, q)
    peak = max(peak, float(np.abs(qdot - previous).max()))
    previous = qdot
    q = robot.integrate(q, qdot, dt)
robot.update(q)
print("tool error after 3 s:", np.linalg.norm(tool.compute_error(robot)).round(6))
print("largest per-step change of q̇:", round(peak, 6), "rad/s")
print("final order:", stack.order)
assert stack.order == ["posture", "tool"] and not stack.busy
