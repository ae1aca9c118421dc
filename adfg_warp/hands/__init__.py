"""hands stage of adfg-warp: hand specs as data, the flat ``HandModel``, Warp and torch forward kinematics.

Modules: ``spec`` (``HandSpec``, ``load_hand_spec``, ``list_builtin_hands``), ``model`` (``HandModel``),
``fk`` (``HandFK``), ``torch_fk`` (``TorchHandFK``), ``layout`` (grasp-parameter slices and 6-D rotations),
``importer`` (``import_hand`` from URDF/MJCF), ``export`` (URDF/MJCF writers), ``commands`` (CLI). See docs/hands.md.
"""
