"""Depth images by ray casting a scene mesh (the executor's simulated camera): first hit per pixel, its incidence
cosine and face, with ``wp.mesh_query_ray``."""

import warp as wp


@wp.kernel
def raycast_depth_kernel(
    # Model:
    mesh_id: wp.uint64,
    # In:
    origin: wp.vec3,
    rot: wp.mat33,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    width: int,
    max_range: float,
    # Data out:
    depth_out: wp.array(dtype=float),
    cos_out: wp.array(dtype=float),
    face_out: wp.array(dtype=int),
):
    """Per pixel: depth along the optical axis of the first hit [m] (0: no return), the cosine between the ray and
    the hit face's normal, and the hit face (−1: none)."""
    tid = wp.tid()
    u = float(tid % width) + 0.5
    v = float(tid // width) + 0.5
    d_cam = wp.vec3((u - cx) / fx, (v - cy) / fy, 1.0)
    d = rot @ wp.normalize(d_cam)
    q = wp.mesh_query_ray(mesh_id, origin, d, max_range)
    if q.result:
        depth_out[tid] = q.t * wp.normalize(d_cam)[2]
        cos_out[tid] = wp.abs(wp.dot(q.normal, d))
        face_out[tid] = q.face
    else:
        depth_out[tid] = 0.0
        cos_out[tid] = 0.0
        face_out[tid] = -1
