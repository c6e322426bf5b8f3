"""A UR5 reaches for a point under a table; a collision task above the reach keeps the arm
2 cm from the table top, and the hand stops there, as close as the table allows.

The collision task's rows are inequalities: n^T (J2 - J1) q̇ >= -gain (d - d_s) / (d_i - d_s)
for each pair of the arm and the table within d_i (CollisionModel, on Pinocchio and coal).

Run: python examples/collision_avoidance.py
"""

import numpy as np

import smoothstack as ss

robot = ss.Robot.from_example("ur5")
robot.update(robot.q0)
tool = robot.frame_placement("tool0")

# The table: a box whose top is 0.2 m under the tool, paired with the forearm and the wrist.
collision = ss.CollisionModel(robot, robot.urdf_path, robot.srdf_path or "", robot.package_dirs)
table = np.eye(4)
table[:3, 3] = tool.translation - [0.0, 0.0, 0.25]
collision.add_box(
    "table",
    [0.8, 0.8, 0.1],
    table,
    ["forearm_link", "wrist_1_link", "wrist_2_link", "wrist_3_link"],
)

target = tool.copy()
target.translation = tool.translation - [0.0, 0.0, 0.5]  # through the table
avoid = ss.CollisionTask(
    "table", robot, collision, capacity=8, safety=0.02, influence=0.1, gain=0.6, pairs="obstacles"
)
reach = ss.tasks.FrameTask("reach", robot, "tool0", target=target, mask="position", gain=2.0)
posture = ss.tasks.PostureTask("posture", robot, gain=1.0)

stack = ss.Stack(robot.nv, damping=5e-2)  # damped: continuous when rows activate
for task in (avoid, reach, posture):
    stack.push(task, 0.0)
q, dt = robot.q0.copy(), 0.01
smallest = np.inf
for _ in range(200):
    qdot, q = stack.step_integrate(dt, q, robot)
    smallest = min(smallest, avoid.smallest_distance)
robot.update(q)
height = robot.frame_placement("tool0").translation[2] - tool.translation[2]
print(f"smallest arm-table distance: {smallest * 100:.2f} cm (safety 2 cm)")
print(f"the tool went {-height:.3f} m down of the 0.5 m asked; pairs in reach: {avoid.row_pairs}")
assert smallest > 0.02 - 5e-4
