# A UR5 whose elbow is driven past its joint limit, while the tool task is swapped above
# and below a posture task. The limits are level 0, above every task: the elbow stops at
# its limit (braking at most `acceleration`), enters and leaves saturation continuously,
# and the tasks below do what the box leaves them.
title: UR5, elbow driven into its limit
robot: ur5
initial:
  unit: deg
  joints: {shoulder_lift_joint: -90, elbow_joint: 150, wrist_1_joint: -90, wrist_2_joint: -90}

rate: 250        # Hz
duration: 4.0    # s

stack:
  duration: 0.3       # s
  damping: 1.0e-2

limits:               # the robot's joint limits (here the elbow's +-pi)
  enabled: true
  margin: 0.02        # rad kept from each limit
  gain: 0.5           # of the distance left, per step
  acceleration: 8.0   # rad/s², braking towards a limit

tasks:
  elbow:              # a posture of the elbow beyond its upper limit (200 deg > 180 deg)
    type: joint
    unit: deg
    joints: {elbow_joint: 200}
    gain: 2.0
  tool:
    type: frame
    frame: tool0
    mask: xyz
    error: decoupled
    gain: 1.0
    target:
      relative: {translation: [0.05, 0.05, 0.0], frame: world}
  posture:
    type: posture
    gain: 0.5

timeline:
  - {t: 0.0, op: push, task: elbow, duration: 0}
  - {t: 0.0, op: push, task: tool, duration: 0}
  - {t: 0.0, op: push, task: posture, duration: 0}
  - {t: 1.5, op: swap, task: elbow, other: tool}
  - {t: 2.5, op: remove, task: elbow}

report:
  joint: elbow_joint
  velocity_task: tool
