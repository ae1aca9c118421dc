# Weights and numerical options of the grasp energy (adfg_warp.losses). Energy per grasp:
#   E = lambda_f·L_F + lambda_g·L_G + lambda_fc·L_FC + lambda_contact·L_contact + lambda_ip·L_IP + lambda_pen·L_pen
#       + lambda_sp·L_SP
# Units: L_F, L_G squared Chamfer [m²]; L_FC = ‖G c‖ (unit normals, arms [m]); L_contact mean distance [m];
# L_IP, L_pen, L_SP sums of penetration depths [m]. These are starting values; tune them in the synthesis stage.
weights:
  lambda_f: 1000.0       # functional Chamfer, hand functional anchors ↔ object functional part
  lambda_g: 100.0        # grasp Chamfer, hand grasp anchors ↔ object grasping part
  lambda_fc: 1.0         # force closure ‖G c‖
  lambda_contact: 10.0   # mean |distance| of contact candidates to the object surface
  lambda_ip: 100.0       # hand-primitive SDF at object surface points (the paper's L_IP)
  lambda_pen: 100.0      # object grid SDF at hand surface points (inner-loop penetration)
  lambda_sp: 10.0        # self-penetration between hand parts
options:
  fc_eps: 1.0e-6               # ‖G c‖ smoothed as sqrt(‖G c‖² + eps²)
  contact_max_dist: 1.0        # BVH search radius [m] of exact contact queries (mesh mode; grid mode off the grid box)
  contact_query: grid          # contact nearest point + normal: grid (SDF grid value + gradient) | mesh (exact BVH)
  contact_grid_fd_cells: 0.5   # grid mode: central-difference step of the normal, in grid cells
  contact_grid_max_depth_cells: 1.0  # grid mode: contacts deeper inside than this (cells) use the exact query
  exact_max_dist_scale: 2.0    # exact-SDF metric search radius = scale × largest object extent
