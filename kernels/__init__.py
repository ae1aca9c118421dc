"""Warp kernels and ``@wp.func`` helpers of adfg-warp, grouped by what they compute.

Installed as ``adfg_warp.kernels``. Nothing here imports torch or any pipeline stage; every module is plain Warp.
"""
