# Section VI of Keith, Wieber, Mansard, Kheddar (IROS 2011), on TALOS: the paper's
# experiment. `make demo` runs it in both modes, with the PD-servoed tracking of Section
# VI-B, and writes the report (smoothstack compare scenarios/paper_talos.yaml --tracking).
#
# Why the tasks conflict. The head task has 6 rows but only four joints move the head
# (torso_1/2 and head_1/2): its target (a pose reached by tilting and turning the head,
# then shifted 5 cm sideways and 4 cm up) is infeasible, so the head keeps a residual
# error and uses all four joints, the two torso joints included, for as long as it is in
# the stack. Each hand target is the pose of a configuration with the torso bent forward
# (0.49 rad) and turned (+-0.17 rad, opposite for the two hands) and the arm reaching
# forward: with the torso held, the arm alone cannot reach it (a residual of about 0.2 in
# log6 units, m and rad, for any torso pose near the initial one), so the hands need the
# torso that the head also wants, and they want it turned in opposite directions. While
# the head is in the stack, the arms stretch towards their targets without reaching them
# (near a singularity of the arm alone); removing the head gives them the torso back (the
# "double discontinuity" of Fig. 3). The targets (found offline, rounded to 0.1 mm and
# 1e-4 rad) and the gains keep every joint inside its limits (the report gives the margin).
title: Keith et al. 2011, Section VI on TALOS
description: >
  The waist is held at its initial pose by the top task. A head task and two hand
  tasks (6D, conflicting over the torso) are pushed and removed in the order of the paper.

robot: talos
initial:
  configuration: half_sitting

rate: 500        # Hz, as HRP-2's control loop
duration: 5.0    # s: long enough for the smooth removals to finish

stack:
  mode: smooth
  duration: 0.3        # s, each elementary transition (the paper's value)
  profile: smoothstep
  damping: 1.0e-2        # delta of eq. 7-8 on every level; the stretched arms need it
  strategy: sequential

tasks:
  waist:                       # holds the waist at its initial pose (no target given)
    type: frame
    frame: base_link
    gain: 2.0
  head:                        # infeasible with the four joints that move the head
    type: frame
    frame: rgbd_link
    gain: 2.0
    target:
      position: [0.1220, -0.0178, 1.6155]      # m, world
      rpy_rad: [0.1693, 0.2925, 0.5350]
  right_hand:
    type: frame
    frame: gripper_right_base_link
    gain: 2.0
    target:
      position: [0.5113, -0.3177, 0.7203]
      rpy_rad: [0.4259, 0.1897, 3.1294]
  left_hand:
    type: frame
    frame: gripper_left_base_link
    gain: 2.0
    target:
      position: [0.5113, 0.3177, 0.7203]
      rpy_rad: [0.4259, -0.1897, 0.0122]

timeline:
  - {t: 0.0, op: push, task: waist, duration: 0}   # held from the start: nothing to blend from
  - {t: 0.5, op: push, task: head}
  - {t: 1.0, op: push, task: right_hand}
  - {t: 1.5, op: push, task: left_hand}
  - {t: 2.0, op: remove, task: head}
  - {t: 3.0, op: remove, task: right_hand}
  - {t: 3.5, op: remove, task: left_hand}

report:
  joint: torso_1_joint         # the chest joint of Figs. 7-8
  velocity_task: left_hand     # the task of Figs. 3 and 5
