# A UR5 whose tool and elbow want incompatible things; their priorities are swapped.
title: UR5, tool and elbow swapped
robot: ur5
initial:                      # a usual home pose (the zero pose is singular)
  unit: deg
  joints: {shoulder_lift_joint: -90, elbow_joint: 90, wrist_1_joint: -90, wrist_2_joint: -90}

rate: 250        # Hz
duration: 4.5    # s: the removal at 3 s takes 1.2 s (two swaps down, then the deactivation)

stack:
  duration: 0.4     # s
  damping: 1.0e-3     # m²

tasks:
  tool:                       # the tool's position, 10 cm forward and 5 cm down
    type: frame
    frame: tool0
    mask: xyz
    error: decoupled          # position rows in world axes
    gain: 1.0
    target:
      relative: {translation: [0.10, 0.0, -0.05], frame: world}
  elbow:                      # the wrist up by 4 cm: too far for the tool's target
    type: frame
    frame: wrist_1_link
    mask: z
    error: decoupled          # z is the world's vertical
    gain: 1.0
    target:
      relative: {translation: [0.0, 0.0, 0.04]}
  posture:                    # uses what is left of the redundancy
    type: posture
    gain: 0.5

timeline:
  - {t: 0.0, op: push, task: tool, duration: 0}      # the stack at the start:
  - {t: 0.0, op: push, task: elbow, duration: 0}     # tool > elbow > posture
  - {t: 0.0, op: push, task: posture, duration: 0}
  - {t: 1.5, op: swap, task: tool, other: elbow}
  - {t: 3.0, op: remove, task: elbow}

report:
  velocity_task: tool
