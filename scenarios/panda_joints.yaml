# A Franka Panda: the hand holds a position while a joint task, given in degrees, is
# inserted above it and then moved below it. The 7-dof arm can do both (the swap is
# compatible, hence done at once); the classic insertion still makes q̇ jump.
title: Panda, hand position and an elbow target
robot: panda             # starts in its 'default' configuration

rate: 250        # Hz
duration: 4.0    # s

stack:
  duration: 0.3     # s
  damping: 1.0e-3     # m²

tasks:
  hand:                       # the hand 10 cm forward; its orientation is left free
    type: frame
    frame: panda_hand_tcp
    mask: xyz
    error: decoupled          # position rows in world axes
    gain: 2.0
    target:
      relative: {translation: [0.10, 0.0, 0.0], frame: world}
  elbow:                      # fold the elbow by 15 deg (from -135 deg);
    type: joint               # the other joints keep the hand in place
    unit: deg
    joints: {panda_joint4: -150}
    gain: 2.0
  posture:
    type: posture
    gain: 0.5

timeline:
  - {t: 0.0, op: push, task: hand}
  - {t: 0.0, op: push, task: posture}
  - {t: 1.0, op: insert, task: elbow, level: 0}
  - {t: 2.5, op: move, task: elbow, level: 1}

report:
  velocity_task: hand
