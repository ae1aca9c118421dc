"""Affordance stage of adfg-warp: template part labels, per-point features, dense label transfer, accuracy.

Modules (imported explicitly, so that ``adfg-warp`` starts without loading torch):

* ``annotate`` — regions YAML → per-face labels, label files (``annotate_from_regions``, ``labels_from_asset``);
* ``sampling`` — area-weighted seeded surface samples (``sample_surface``);
* ``features`` — ``GeometricFeatures`` (default, template-relative) and ``FileFeatures`` (learned, from .npy/.h5);
* ``geometry`` — batched torch k-NN, PCA frames, hypothesis affine ICP, rigid patch ICP;
* ``transfer`` — ``AffordanceTransfer`` (template → instances, batched), ``TransferResult``;
* ``metrics`` / ``evaluate`` — the paper's accuracy, error ratio, and the procedural evaluation;
* ``commands`` — ``adfg-warp affordance annotate | transfer | eval``.
"""
