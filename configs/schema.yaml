# Allowed values of every stage config (configs/<stage>.yaml) and of the command-line values that are no config key.
# adfg_warp.config checks each layer (defaults, --config FILE, every --set) against this file before any work starts;
# a bad value is one line naming the key, the value and what is allowed (the CLI exits 2 and writes nothing).
#
# A key's type is the type of its default in configs/<stage>.yaml (integer, number, string, true/false); a number
# key takes integers too. Rules, all optional:
#   min / max     inclusive bounds          gt / lt    exclusive bounds          choices: [a, b]   allowed values
#   type          int | float | str | bool, only where there is no default to derive it from (the flags section)
# A key may be a pattern (fnmatch: "weight_*", "*"); an exact key wins over a pattern. A key without an entry is
# checked for its type only. Section-level entries:
#   checked_by    the section is checked by the named class when the stage reads it (not here, so not twice)
#   overlay       every entry of the section is a partial copy of this stage's config, checked key by key
synth:
  optimize:
    steps: {min: 1}
    "lr_*": {gt: 0}
    lr_final: {min: 0, max: 1}
    "beta*": {min: 0, lt: 1}
  init:
    flex: {min: 0, max: 1}
    axes_flex: {min: 0, max: 1}
    retreat_max: {min: 0}
    retreat_steps: {min: 1}
    search_point_stride: {min: 1}
    search_chunk: {min: 1}
    roll_candidates: {min: 1}
    contact_margin: {min: 0}
    "jitter_*": {min: 0}
  release:
    target: {min: 0}
    "*_max": {gt: 0}
    back_step: {gt: 0}
    points: {min: 64}
    near: {gt: 0}
  filter:
    "*": {gt: 0}
  weights:
    "*": {min: 0}
  loss_options:
    fc_eps: {gt: 0}
    contact_max_dist: {gt: 0}
    contact_query: {choices: [grid, mesh]}
    contact_grid_fd_cells: {gt: 0}
    contact_grid_max_depth_cells: {min: 0}
    exact_max_dist_scale: {gt: 0}
    "opposition_*": {min: 0}
  batch:
    "*": {min: 1}
  objects:
    point_count: {min: 8}
    affordance_points: {min: 0}
    sdf_res: {min: 4}
  hand_overrides: {overlay: true}
affordance:
  sample:
    "*": {min: 8}
  features:
    alignment: {choices: [none, moments, flips, icp]}
    hypotheses: {choices: [dense, all, flips]}
    hypothesis_tilt_deg: {min: 0, max: 90}
    symmetry_ratio: {min: 1}
    symmetry_step_deg: {gt: 0, max: 360}
    symmetry_fine_deg: {min: 0, max: 360}
    emphasis: {min: 0}
    align_points: {min: 4}
    icp_iterations: {min: 0}
    icp_coarse_iterations: {min: 0}
    icp_coarse_points: {min: 4}
    icp_keep: {min: 1}
    icp_ridge: {min: 0}
    icp_normal_weight: {min: 0}
    nonrigid_iterations: {min: 0}
    nonrigid_smooth: {min: 0}
    nonrigid_step: {min: 0, max: 1}
    neighbour_count: {min: 4}
    "weight_*": {min: 0}
    hks_eigen_count: {min: 1}
    hks_times: {min: 1}
  transfer:
    vote_k: {min: 1}
    vote_rounds: {min: 1}
    match_k: {min: 1}
    part_margin: {min: 0}
    part_iterations: {min: 1}
    part_tilt_deg: {min: 0, max: 180}
    part_spin_deg: {min: 0, max: 180}
    part_shift: {min: 0}
    part_shift_steps: {min: 1}
    part_coarse_points: {min: 4}
    part_coarse_iterations: {min: 0}
    part_normal_weight: {min: 0}
    part_gate: {min: 0}
  eval:
    count: {min: 1}
    batch_size: {min: 1}
    torch_threads: {min: 0}
validation:
  six_axis: {checked_by: adfg_warp.validation.six_axis.SixAxisConfig}
  record:
    fps: {min: 1}
learning:
  data:
    "*_points": {min: 8}
    features: {choices: [labels, affordance, none]}
    "*_fraction": {min: 0, lt: 1}
    grasps_per_category: {min: 0}
  model:
    latent: {min: 1}
    translation_scale: {gt: 0}
  train:
    steps: {min: 0}
    batch_size: {min: 1}
    lr: {gt: 0}
    weight_decay: {min: 0}
    beta: {min: 0}
    "*_weight": {min: 0}
    "*_every": {min: 1}
  predict:
    grasps: {min: 1}
    refine_steps: {min: 0}
    batch_size: {min: 1}
executor:
  pipeline:
    flex_extra: {min: 0, max: 1}
    closing: {choices: [flex_extra, test]}
    "*_time": {gt: 0}
    pregrasp_retreat: {min: 0}
    lift_height: {min: 0}
    table_clearance: {min: 0}
    held_min_rise: {gt: 0}
    max_candidates: {min: 1}
    func_force_threshold: {min: 0}
  perception:
    voxel: {gt: 0}
    table_margin: {min: 0}
    "*_starts": {min: 1}
    iterations: {min: 1}
    trim_start: {gt: 0}
    trim_end: {gt: 0}
    inlier_dist: {gt: 0}
    min_fitness: {min: 0, max: 1}
  safety:
    watchdog: {gt: 1}
  sim:
    physics_dt: {gt: 0, max: 0.01}
    ik_seeds: {min: 1}
    views: {min: 1}
    camera_distance: {gt: 0}
    camera_height: {min: 0}
    object_offset: {min: 0}
    support: {choices: [post, two_posts, vblock]}
    pedestal_share: {gt: 0, max: 1}
    pedestal_band: {gt: 0}
    pedestal_min: {gt: 0}
    camera:
      width: {min: 8}
      height: {min: 8}
      fov_deg: {gt: 0, lt: 180}
      max_range: {gt: 0}
      depth_noise: {min: 0}
      dropout: {min: 0, lt: 1}
      min_cos: {min: 0, lt: 1}
    physics: {checked_by: adfg_warp.validation.six_axis.SixAxisConfig}
flags:                       # command-line values that are no config key: command → flag (without --) → rule
  synth:
    objects: {type: int, min: 1}
    scales: {type: int, min: 1}
    grasps: {type: int, min: 1}
  assets generate:
    count: {type: int, min: 1}
  assets preview:
    max-count: {type: int, min: 1}
    columns: {type: int, min: 1}
