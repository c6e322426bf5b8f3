# The paper's future work (Keith et al. 2011, Section VII): the same continuous scheduling on a
# torque-level stack. TALOS stands on both feet, torque-controlled in MuJoCo: the CoM and the
# chest's orientation are held; head and hand tasks are inserted, swapped and removed as in the
# paper's experiment; then the CoM moves over the right foot, the left foot's contact is
# released, the foot is lifted 5 cm and put back, and the contact made again.
# Run: smoothstack compare scenarios/talos_torque.yaml -o reports/torque (both modes).
formulation: torque
title: Torque-level stack on TALOS in MuJoCo, classic vs smooth
robot: talos
initial:
  configuration: half_sitting

rate: 1000         # Hz, the control loop
duration: 14.0     # s
simulator:
  timestep: 0.001  # s, MuJoCo's step

stack:
  duration: 0.3    # s, each elementary transition (the paper's value)
  profile: smoothstep
  damping: 1.0e-6  # the weight is carried by N-sized forces in x: the stack's is tiny

contacts:          # rigid 6D contacts of the soles, below the floating-base rows
  left_foot: left_sole_link
  right_foot: right_sole_link

tasks:             # acceleration tasks: kp [1/s^2], kd [1/s]; targets from the initial pose
  com: {type: com, kp: 40, kd: 13}
  waist:           # the pelvis's height and orientation (the paper holds the waist)
    type: frame
    frame: base_link
    mask: [false, false, true, true, true, true]
    kp: 60
    kd: 16
  chest: {type: frame, frame: torso_2_link, mask: angular, kp: 60, kd: 16}
  head:
    type: frame
    frame: rgbd_link
    kp: 30
    kd: 11
    damping: 1.0e-3   # near-singular arms and wrists (the levels above are exact)
    offset: {position: [0.0, 0.03, 0.0], rpy_rad: [0.0, 0.1, 0.2]}   # infeasible: residual
  right_hand:
    type: frame
    frame: gripper_right_base_link
    kp: 30
    kd: 11
    damping: 1.0e-3   # near-singular arms and wrists (the levels above are exact)
    offset: {position: [0.08, 0.0, 0.04]}
  left_hand:
    type: frame
    frame: gripper_left_base_link
    kp: 30
    kd: 11
    damping: 1.0e-3   # near-singular arms and wrists (the levels above are exact)
    offset: {position: [0.08, 0.0, 0.04]}
  left_foot: {type: frame, frame: left_sole_link, kp: 100, kd: 20, damping: 1.0e-3}
  posture: {type: posture, kp: 10, kd: 6}

# An insertion is an activation at the bottom, then swaps upward (0.3 s each), a removal swaps
# downward then deactivates; a release starts once no other transition runs. The operations are
# spaced so that each one has finished before the next (the report measures each on its own).
timeline:
  - {t: 0.0, op: push, task: com, duration: 0}
  - {t: 0.0, op: push, task: waist, duration: 0}
  - {t: 0.0, op: push, task: chest, duration: 0}
  - {t: 0.0, op: push, task: posture, duration: 0}
  - {t: 0.5, op: insert, task: head, level: 3}          # above the posture: 0.9 s
  - {t: 1.5, op: insert, task: right_hand, level: 4}
  - {t: 2.5, op: insert, task: left_hand, level: 5}
  - {t: 3.5, op: swap, task: right_hand, other: left_hand}
  - {t: 4.0, op: remove, task: head}                    # four swaps down, then out: 1.5 s
  - {t: 5.6, op: remove, task: right_hand}
  - {t: 6.6, op: remove, task: left_hand}
  - {t: 7.5, op: target, task: com, offset: [0.0, -0.05, 0.0], over: 1.5}   # inside the right sole
  - {t: 8.0, op: insert, task: left_foot, level: 3}     # holds the foot where it is
  - {t: 9.2, op: release, contact: left_foot}           # its force goes to zero over 0.3 s
  - {t: 9.6, op: target, task: left_foot, offset: [0.0, 0.0, 0.05], over: 0.6}
  - {t: 10.6, op: target, task: left_foot, offset: [0.0, 0.0, -0.05], over: 0.6}
  - {t: 11.4, op: make, contact: left_foot}
  - {t: 11.8, op: remove, task: left_foot}
  - {t: 12.8, op: target, task: com, offset: [0.0, 0.05, 0.0], over: 1.0}

report:
  joints: [leg_left_4_joint, leg_right_4_joint, torso_1_joint, arm_left_2_joint]
