# A UR5 sent through a table: a bound keeps the tool above a plane 15 cm under its start,
# then is removed, and the collision task above the reach keeps the arm 2 cm from the table
# top; then the reach is removed and the posture takes the arm back up.
title: UR5, reaching through a table
robot: ur5
initial:
  unit: deg
  joints: {shoulder_lift_joint: -90, elbow_joint: 90, wrist_1_joint: -90, wrist_2_joint: -90}

rate: 250        # Hz
duration: 3.0    # s

stack:
  duration: 0.3     # s
  damping: 5.0e-2   # damped: the law stays continuous when rows activate

obstacles:
  table:                      # its top 0.2 m under the tool's start
    shape: box
    size: [0.8, 0.8, 0.1]     # m
    position: [0.49, 0.11, 0.18] # m, world
    links: [forearm_link, wrist_1_link, wrist_2_link, wrist_3_link]

tasks:
  avoid:                      # the arm against the table: one row per pair within 10 cm
    type: collision
    pairs: obstacles
    capacity: 8
    safety: 0.02              # m
    influence: 0.10           # m
    gain: 0.6                 # m/s
  above:                      # the tool above a plane 15 cm under its start
    type: frame_bound
    frame: tool0
    region: {relative: {translation: [0.0, 0.0, -0.15]}}
    lower: [-.inf, -.inf, 0.0]
    gain: 5.0
  reach:                      # 0.5 m down: through the table
    type: frame
    frame: tool0
    mask: xyz
    error: decoupled
    gain: 2.0
    target:
      relative: {translation: [0.0, 0.0, -0.5], frame: world}
  posture:
    type: posture
    gain: 1.0

timeline:
  - {t: 0.0, op: push, task: avoid, duration: 0}
  - {t: 0.0, op: push, task: above, duration: 0}
  - {t: 0.0, op: push, task: reach, duration: 0}
  - {t: 0.0, op: push, task: posture, duration: 0}
  - {t: 1.2, op: remove, task: above}
  - {t: 2.2, op: remove, task: reach}

report:
  velocity_task: reach
