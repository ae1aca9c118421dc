# Defaults of `adfg-warp synth` (override with --config FILE.yaml or --set key=value).
optimize:
  steps: 200              # the paper converges in < 200
  lr_translation: 0.002   # Adam step size of the wrist translation [m]
  lr_rotation: 0.02       # of the 6-D rotation columns
  lr_joints: 0.03         # of the joint angles [rad]
  beta1: 0.9
  beta2: 0.999
init:
  flex: 0.3               # pre-grasp flexion of inward-flexion joints, fraction of their range
  retreat_max: 0.12       # approach search: farthest retreat from the aligned pose along the palm normal [m]
  retreat_steps: 25       # candidates of the approach search
  contact_margin: 0.002   # "first contact": max hand penetration accepted at the chosen approach distance [m]
  jitter_rotation: 0.25   # uniform jitter of the rotation about the GF axis [rad] (± this)
  jitter_tilt: 0.08       # jitter of the GF axis itself [rad]
  jitter_translation: 0.005  # uniform jitter of the wrist position [m] (± this, each axis)
filter:                   # keep grasps with every metric at or below its threshold [m]
  d_g: 0.02
  d_f: 0.002
  d_ip: 0.002
  d_sp: 0.002
weights:                  # λ of each loss term (see docs/kernels.md for what each term measures)
  functional: 100.0       # λF · CD(A_H_F, A_O_F)   [1/m²]
  grasp: 10.0             # λG · CD(A_H_G, A_O_G)
  force_closure: 0.1      # λFC · ‖G c‖
  hand_in_object: 100.0   # Σ relu(−SDF_object(hand surface points)) [1/m]
  object_in_hand: 100.0   # λIP · Σ −min(SDF_handpart(P_O), 0)
  self_penetration: 100.0 # λSP · Σ −min(SDF_part_i(P_part_j), 0)
  contact: 1.0            # mean |SDF| at contact candidates
batch:
  unit_grasps_cpu: 64     # grasps per work unit (the resume granularity) on the CPU
  unit_grasps_cuda: 16384 # and on a GPU
objects:
  point_count: 2048       # object surface samples
  affordance_points: 512  # extra samples on each of the functional / grasping parts (dense for d_F)
  sdf_res: 64             # dense SDF grid cells per axis
