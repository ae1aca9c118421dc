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
  fa_first: []            # functional fingers whose grasps align FA exactly, GF in the plane orthogonal to it
                          # (the others: GF exactly, as ScaleADFG; docs/hands.md "Knobs that matter")
  jitter_rotation: 0.25   # uniform jitter of the rotation about the GF axis [rad] (± this)
  jitter_tilt: 0.08       # jitter of the GF axis itself [rad]
  jitter_translation: 0.005  # uniform jitter of the wrist position [m] (± this, each axis)
release:                  # after Adam: take the hand out of the object (issue 15; off by default; synthesis/release.py)
  enabled: false
  target: 0.0005          # deepest collision-primitive penetration allowed after the release [m]
  open_max: 0.3           # a finger opens its inward-flexion joints by at most this [rad] (steps of 0.02)
  back_max: 0.01          # a penetrating palm backs the wrist off by at most this [m]
  back_step: 0.0005       # in steps of this [m]
  points: 65536           # object surface samples the penetration is measured at
  near: 0.01              # of which each grasp keeps those this close to a collision primitive [m]
filter:                   # keep grasps with every metric at or below its threshold [m]
  d_g: 0.02
  d_f: 0.002
  d_ip: 0.002
  d_sp: 0.002
weights:                  # loss configuration, part 1: λ of each energy term (docs/synthesis.md, "Loss configuration")
  lambda_f: 30000.0
  lambda_g: 3000.0
  lambda_fc: 0.05
  lambda_contact: 100.0
  lambda_ip: 300.0
  lambda_pen: 300.0
  lambda_sp: 10.0
loss_options:             # loss configuration, part 2: numerical options of the energy (docs/synthesis.md)
  fc_eps: 1.0e-6
  contact_max_dist: 1.0
  contact_query: grid
  contact_grid_fd_cells: 0.5
  contact_grid_max_depth_cells: 1.0
  exact_max_dist_scale: 2.0
  opposition_palm_weight: 0.0   # opposition contact (issue 15; 0 = off): pulls the palm of power grasps onto
  opposition_pinch_weight: 0.0  # the object / the partner pad of pinch grasps [1/m] (docs/synthesis.md)
  opposition_target: 0.0        # opposition contact: the gap [m] below which it pulls no further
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
