"""hands stage of adfg-warp: hand specs as data, the flat ``HandModel``, Warp and torch forward kinematics.

Modules: ``spec`` (``HandSpec``, ``load_hand_spec``, ``list_builtin_hands``; the dataclasses in ``spec_types``, the
parsing and checks in ``spec_parse``), ``model`` (``HandModel``, ``build_host_arrays``), ``sampling`` (primitive
geometry and surface samples), ``fk`` (``HandFK``), ``torch_fk`` (``TorchHandFK``), ``layout`` (grasp-parameter
slices), ``importer`` (``import_hand`` from URDF/MJCF), ``export`` (URDF/MJCF writers), ``commands`` (CLI).
See docs/hands.md.
"""
