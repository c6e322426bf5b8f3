# Issue 21's UR5: the tool sent beyond reach while the elbow starts 0.05 rad below its upper
# limit, pi, which is also the arm's folded singularity. The elbow reaches its limit and is
# held there, where the tool level's rank is decided on round-off; the posture below moves
# along the direction the tool level lost. When the elbow leaves the limit the level
# recovers that direction: with eq. 8's exact null space (this file's setting), the posture's
# motion along it vanishes in one step (0.99 rad/s at 1 kHz, the same at any rate); with the
# fading null space (`null_space_fade: 1`) it fades out, and the largest per-step change
# halves with the period. The price: along the weak direction the posture (whose target is
# the folded start) now competes with the tool, whose damped authority there is tiny, and
# holds the arm folded: after 4 s the tool is 1.07 m from its target, against 0.36 m with
# the exact null space, which unfolds the elbow. Compare the two:
#
#   smoothstack compare scenarios/ur5_elbow_release.yaml --a null_space_fade=0 --b null_space_fade=1 --duration 4
title: UR5, the elbow released at its singular limit
robot: ur5
initial:
  joints: {elbow_joint: 3.0915926535897933}   # pi - 0.05 rad; the other joints at 0

rate: 1000       # Hz
duration: 1.0    # s

stack:
  damping: 1.0e-3
  null_space_fade: 0.0   # eq. 8 (the default); 1.0 for the fading null space

tasks:
  tool:
    type: frame
    frame: tool0
    gain: 3.0
    target:
      relative: {translation: [0.8, 0.6, 0.5], frame: world}   # beyond reach
  posture:
    type: posture
    gain: 1.0

timeline:
  - {t: 0.0, op: push, task: tool, duration: 0}
  - {t: 0.0, op: push, task: posture, duration: 0}

report:
  joint: shoulder_lift_joint
