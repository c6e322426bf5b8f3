"""TALOS torque-controlled in MuJoCo: the library's torque loop, without a scenario file.

The CoM moves over the right sole, a task holds the left foot, then the left contact is
released: its force goes continuously to zero over the transition (smooth), and the robot
stands on one foot.

Run: python examples/torque_release_a_foot.py   (needs MuJoCo: pip install 'smoothstack[app]')
"""

import numpy as np

import smoothstack as ss
from smoothstack.physics import TorqueSimulation, place_on_floor
from smoothstack.runner import Operation
from smoothstack.torque import TorqueController, TorqueTaskSpec

robot = ss.Robot.from_example("talos")
feet = {"left_foot": "left_sole_link", "right_foot": "right_sole_link"}
q0 = place_on_floor(robot, robot.q0, feet=list(feet.values()))
sim = TorqueSimulation(robot, q0, timestep=5e-4, feet=list(feet.values()))  # 2 per control step
tasks = {
    "com": TorqueTaskSpec("com", "com", kp=40.0, kd=13.0),
    "waist": TorqueTaskSpec("waist", "frame", kp=60.0, kd=16.0, frame="base_link",
                            mask=(False, False, True, True, True, True)),
    "chest": TorqueTaskSpec("chest", "frame", kp=60.0, kd=16.0, frame="torso_2_link",
                            mask=(False, False, False, True, True, True)),
    "left_foot": TorqueTaskSpec("left_foot", "frame", kp=100.0, kd=20.0, damping=1e-3,
                                frame="left_sole_link"),
    "posture": TorqueTaskSpec("posture", "posture", kp=10.0, kd=6.0),
}  # fmt: skip
controller = TorqueController(robot, q0, feet, tasks, {"duration": 0.2})
schedule = [
    *(Operation(0.0, "push", task=name, duration=0.0) for name in ("com", "waist", "chest")),
    Operation(0.0, "push", task="posture", duration=0.0),
    Operation(0.2, "target", task="com", offset=(0.0, -0.05, 0.0), over=1.2),  # over the sole
    Operation(0.8, "insert", task="left_foot", level=3),  # holds the foot where it is
    Operation(1.5, "release", name="left_foot"),  # its force to zero over 0.2 s
]

dt, left_force, largest_change, tau_before = 1e-3, [], 0.0, None
for k in range(2000):
    t = k * dt
    while schedule and schedule[0].time <= t + 1e-9:
        controller.apply(schedule.pop(0), t)
    q, v = sim.state()
    x, tau = controller.step(t, dt, q, v)  # x = (v̇, f): accelerations and contact forces
    sim.step(tau, 2)
    left_force.append(x[robot.nv + 2])  # the left sole's commanded normal force [N]
    if tau_before is not None:
        largest_change = max(largest_change, float(np.abs(tau - tau_before).max()))
    tau_before = tau

q, _ = sim.state()
left_force = np.array(left_force)
print(f"left sole force: {left_force[1450]:.0f} N before the release, {left_force[-1]:.1e} N after")
print(f"largest per-step torque change {largest_change:.2f} N.m; base height {q[2]:.3f} m")
assert left_force[1450] > 50.0 and abs(left_force[-1]) < 1e-6  # released
assert np.abs(np.diff(left_force[1500:1750])).max() < 0.1 * left_force[1450]  # no step
assert q[2] > q0[2] - 0.05  # still standing, on one foot
