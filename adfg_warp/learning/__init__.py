"""ScaleADFG-Net: the CVAE that predicts functional grasps from an object point cloud, trained on our datasets.

Rooms: ``data`` (torch dataset over HDF5 grasp files, object splits), ``model`` (PointNet encoders, decoder, FK, loss
terms), ``checkpoint``, ``train`` (resumable, DDP), ``predict`` (inference → the synth schema), ``evaluate`` (the
paper's table), ``commands`` (``adfg-warp train|predict|evaluate``). See docs/learning.md.
"""
