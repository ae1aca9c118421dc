"""Settled-grasp refinement (issue 15): the grasp a closing comes to rest in, re-expressed as a dataset grasp.

``settle`` runs the six-axis test's settle phase alone and reads where the object and the fingers came to rest;
``regrasp`` turns that into grasp parameters (object fixed, wrist moved); ``metrics`` measures and filters them with
the synthesis code; ``pipeline`` is the resumable ``adfg-warp refine`` job and ``commands`` its CLI.
"""
