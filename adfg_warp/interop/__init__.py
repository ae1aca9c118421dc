"""Exports to, and imports from, the formats other grasp tools read: DexGraspBench (``dexgraspbench.py``) and
DexGraspNet (``dexgraspnet.py``); ``importer.py`` reads both back into the HDF5 schema. The per-hand conversion
(root frame, joint names, order and signs) is data: the ``interop:`` section of the hand's YAML (``frames.py``)."""
