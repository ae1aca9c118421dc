# Defaults of the executor stage (adfg-warp execute). docs/executor.md explains every value.
pipeline:
  flex_extra: 0.2           # added to every inward-flexion joint when grasping [rad] (ScaleADFG real robot)
  closing: flex_extra       # flex_extra: the above (the paper's robot); test: close as the six-axis test does (its squeeze)
  pregrasp_retreat: 0.08    # pregrasp: the wrist backed off from the grasp along the approach axis [m]
  lift_height: 0.10         # lift after grasping [m]
  hold_time: 10.0           # hold after lifting; success = object still held at the end [s]
  move_time: 1.0            # duration of each arm motion [s]
  close_time: 0.3           # fingers closing onto the object [s]
  table_clearance: 0.005    # candidate kept only if every hand surface point is this far above the table [m]
  held_min_rise: 0.05       # held: the object's perceived top rose by at least this after the hold [m]
  func_force_threshold: 0.5 # SR_func: the functional-part force sensor read more than this during the hold [N]
  max_candidates: 8         # candidates tried for reachability, best first
  symmetry_turns: 12        # a symmetric model's grasps also turned about its axis: this many turns (0: off)
perception:
  voxel: 0.003              # fused cloud downsampled to one point per voxel of this side [m]
  table_margin: 0.004       # points within this of the table top belong to the table [m]
  yaw_starts: 12            # ICP multi-start: yaws per resting pose
  rest_starts: 4            # ICP multi-start: resting poses of the model
  iterations: 30            # ICP iterations
  trim_start: 0.03          # correspondence trim distance at the first iteration [m]
  trim_end: 0.004           # and at the last [m]
  inlier_dist: 0.003        # fitness: share of points this close to the model at the final pose [m]
  min_fitness: 0.8          # below this the trial stops: pose not trusted
  roll_steps: 72            # a symmetric model's turn about its axis by render-and-compare: turns tried (0: off)
safety:
  workspace_lower: [-0.9, -0.9, 0.0]   # wrist must stay in this box [m], world frame
  workspace_upper: [0.9, 0.9, 1.0]
  watchdog: 3.0             # a motion may take its duration x this + 1 s of wall time
sim:
  physics_dt: 0.002         # contact physics step [s]
  ik_seeds: 16              # IK seeds per solve (newton.ik, Gaussian sampler)
  views: 4                  # depth cameras around the object region
  camera_distance: 0.45     # horizontal distance of each camera from the post's axis [m]
  camera_height: 0.35       # camera height above the post top + 5 cm [m]
  camera_azimuth0: 0.3      # azimuth of the first camera [rad]
  support: post             # what the object stands on: post (one, under its centre of mass), two_posts (under its
                            # ends, fitted to it) or vblock (a V-block under each end); docs/executor.md
  pedestal: [0.5, 0.0, 0.12, 0.012]  # the post the object stands on: x, y, top height, largest half-width [m]
  pedestal_share: 0.5       # post half-width: this share of the object's narrowest underside half-width ...
  pedestal_band: 0.005      # ... its underside: the vertices this close to its lowest point [m] ...
  pedestal_min: 0.004       # ... but at least this [m] (a stand it stays on); docs/executor.md
  object_offset: 0.01       # the object's centre of mass lands within this (and the post's half-width) of its axis [m]
  camera:
    width: 160
    height: 120
    fov_deg: 60.0
    max_range: 2.0
    depth_noise: 0.0005     # [m]
    dropout: 0.02
    min_cos: 0.15
  physics:                  # the validation stage's Newton contact model (configs/validation.yaml six_axis keys)
    object_mass: 1.0
    friction: 1.0
