# Defaults of `adfg-warp synth` (override with --config FILE.yaml or --set key=value).
optimize:
  steps: 200              # the paper converges in < 200
  lr_translation: 0.005   # Adam step size of the wrist translation [m]
  lr_rotation: 0.02       # of the 6-D rotation columns
  lr_joints: 0.05         # of the joint angles [rad]
  lr_final: 1.0           # cosine learning-rate decay to this fraction of the initial rates at the last step
  beta1: 0.9
  beta2: 0.999
  cuda_graph: true        # replay one captured optimization step as a CUDA graph (CUDA devices only)
init:
  flex: 0.3               # pre-grasp flexion of inward-flexion joints, fraction of their range
  axes_flex: 0.65         # flexion of the closed posture the hand GF/FA axes are measured in
  retreat_max: 0.15       # approach search: farthest retreat from the aligned pose along the palm normal [m]
  retreat_steps: 25       # candidates of the approach search
  search_point_stride: 3  # the approach search checks every 3rd hand surface point against the SDF grid
  search_chunk: 262144    # (candidate x distance) rows per launch of the approach search
  roll_candidates: 8      # rolls about GF searched when placing the hand (the FA-aligned roll is the first)
  contact_margin: 0.004   # "first contact": max hand penetration accepted at the chosen approach distance [m]
  jitter_rotation: 0.25   # uniform jitter of the rotation about the GF axis [rad] (± this)
  jitter_tilt: 0.08       # jitter of the GF axis itself [rad]
  jitter_translation: 0.005  # uniform jitter of the wrist position [m] (± this, each axis)
filter:                   # keep grasps with every metric at or below its threshold [m]
  d_g: 0.02
  d_f: 0.002
  d_ip: 0.002
  d_sp: 0.002
weights:                  # λ of each loss term; names and units as in configs/losses.yaml (adfg_warp.losses)
  lambda_f: 30000.0       # functional Chamfer CD(A_H_F, A_O_F) [m²]
  lambda_g: 3000.0        # grasp Chamfer CD(A_H_G, A_O_G) [m²]
  lambda_fc: 0.05         # force closure ‖G c‖
  lambda_contact: 100.0   # mean |SDF| of contact candidates [m]
  lambda_ip: 300.0        # hand-primitive SDF at object points, Σ −min(SDF, 0) [m] (the paper's L_IP)
  lambda_pen: 300.0       # object grid SDF at hand surface points, Σ relu(−SDF) [m]
  lambda_sp: 10.0         # self-penetration between hand parts [m]
batch:
  unit_grasps_cpu: 64     # grasps per work unit (the resume granularity) on the CPU
  unit_grasps_cuda: 16384 # and on a GPU
objects:
  point_count: 2048       # object surface samples
  affordance_points: 512  # extra samples on each of the functional / grasping parts (dense for d_F)
  sdf_res: 64             # dense SDF grid cells per axis
hand_overrides:           # merged over the sections above when synthesizing for the named hand
  allegro:
    init:
      axes_flex: 0.5      # the Allegro's longer fingers close further for the same fraction of their range
