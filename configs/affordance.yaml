# Defaults of the affordance stage (adfg-warp affordance annotate / transfer / eval).
# The ablation behind these values is in docs/affordance.md.
sample:
  point_count: 2048          # surface samples per instance
  template_point_count: 4096 # surface samples on the template (denser: finer label resolution)
features:                    # GeometricFeatures (adfg_warp.affordance.features.GeometricConfig)
  alignment: icp             # none | moments | flips | icp
  hypotheses: dense          # dense | all | flips
  hypothesis_tilt_deg: 30.0
  symmetry_ratio: 1.15
  symmetry_step_deg: 20.0
  symmetry_fine_deg: 5.0
  emphasis: 8.0              # functional template points are this much likelier in the alignment subsample
  align_points: 512
  icp_iterations: 30
  icp_coarse_iterations: 8
  icp_coarse_points: 128
  icp_keep: 4
  icp_ridge: 0.05
  icp_normal_weight: 0.05
  nonrigid_iterations: 0
  nonrigid_smooth: 8
  nonrigid_step: 0.5
  neighbour_count: 16
  weight_xyz: 1.0
  weight_normal: 0.1
  weight_curvature: 0.0
  weight_fpfh: 0.3          # FPFH-like normal-angle histograms (ablation 4)
  weight_hks: 0.0
  hks_eigen_count: 32
  hks_times: 6
transfer:                    # TransferConfig
  mutual: false
  vote_k: 1
  vote_rounds: 1
  match_k: 1
  part_refine: true          # local rigid fit of the template's functional patch (multi-start ICP)
  part_margin: 0.1
  part_iterations: 15
  part_tilt_deg: 15.0
  part_spin_deg: 30.0
  part_shift: 0.15
  part_shift_steps: 7
  part_coarse_points: 96
  part_coarse_iterations: 6
  part_normal_weight: 0.02
  part_gate: 0.03
eval:
  count: 200
  batch_size: 8
  rotate: true
  torch_threads: 0           # 0 = torch's default; 1 is much faster on a busy CPU
