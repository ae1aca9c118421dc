# Defaults of the learning stage: ScaleADFG-Net, the CVAE of adfg-warp train / predict / evaluate (docs/learning.md).
data:
  object_points: 2048        # object surface points per item (canonical frame, at the grasp's scale)
  hand_points: 1024          # hand surface points (the hand's "surface" set, sampled to this count)
  features: labels           # per-point object features: labels (part one-hot) | affordance (3 feature PCs) | none
  accepted_only: true        # train on grasps that passed the synthesis filters only
  validated_only: false      # ... and, when true, only on those that held in the six-axis test
  val_fraction: 0.1          # fraction of the objects (not grasps) held out for validation
  test_fraction: 0.1         # fraction of the objects held out for testing (never seen in training)
  scales: []                 # train only on these scale indices (empty: all); the scale-generalisation study
  grasps_per_category: 0     # at most this many training grasps per category, seeded (0: all); data-volume study
model:
  latent: 64                 # N_z
  point_widths: [64, 128, 256]   # PointNet per-point MLP widths (the last is the global feature size)
  decoder_widths: [256, 256]     # decoder MLP hidden widths
  init_from_data: true       # start the decoder at the training grasps' mean (see ScaleADFGNet.init_output_bias)
  translation_scale: 0.1     # decoder translation output × this [m] (keeps early outputs near the object)
train:
  steps: 20000               # optimizer steps (global batches)
  batch_size: 64             # global batch (split over DDP processes)
  lr: 1.0e-3
  weight_decay: 0.0
  beta: 1.0e-3               # KLD weight
  chamfer_weight: 10000.0    # × squared Chamfer(predicted, ground-truth hand points) [m²] (i.e. the Chamfer in cm²)
  penetration_weight: 0.0    # option (× depth [m]): Warp grid-SDF penetration of predicted hand points (energy.torch_ops.grid_sdf)
  part_chamfer_weight: 0.0   # option (× [m²]): the synthesis energy's L_F + L_G of the prediction (TorchGraspEnergy)
  checkpoint_every: 200      # steps between checkpoints (resume point after a kill)
  log_every: 10              # steps between log rows
predict:
  grasps: 16                 # grasps per (object, scale)
  refine_steps: 0            # synthesis-optimizer steps from the prediction (0: the network's grasp as is)
  batch_size: 1024           # forward batch at inference
