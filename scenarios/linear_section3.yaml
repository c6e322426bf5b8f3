# Section III of Keith et al. (IROS 2011): two incompatible tasks swapped, no robot.
#   e1: x = 1, y = 1      e2: x = 2, z = 2
# With e1 on top q̇ = [1 1 2]; with e2 on top q̇ = [2 1 2]. A classic swap jumps
# between the two at once; the smooth swap blends them over the transition.
title: Section III, swap of two incompatible tasks
nv: 3
variables: [x, y, z]
rate: 100        # Hz
duration: 2.0    # s

stack:
  duration: 0.5    # s

tasks:
  e1:
    type: linear
    J: [[1, 0, 0],
        [0, 1, 0]]
    ref: [1, 1]
  e2:
    type: linear
    J: [[1, 0, 0],
        [0, 0, 1]]
    ref: [2, 2]

timeline:
  - {t: 0.0, op: push, task: e1, duration: 0}   # both present from the start
  - {t: 0.0, op: push, task: e2, duration: 0}
  - {t: 0.5, op: swap, task: e1, other: e2}

report:
  velocity_task: e1
