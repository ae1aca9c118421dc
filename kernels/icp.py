"""Point-to-plane ICP rows against an object mesh (the executor's pose estimate): residuals, Jacobian rows and
closest-point distances per (start, scene point), from Warp mesh queries."""

import warp as wp


@wp.kernel
def icp_rows_kernel(
    # Model:
    mesh_id: wp.uint64,
    # In:
    max_dist: float,
    # Data in:
    points_in: wp.array(dtype=wp.vec3),
    world_to_model_in: wp.array(dtype=wp.mat44),
    # Data out:
    residual_out: wp.array2d(dtype=float),
    jacobian_out: wp.array2d(dtype=wp.spatial_vector),
    dist_out: wp.array2d(dtype=float),
):
    """Per (start s, point i): point-to-plane residual, its Jacobian row ``[x × n, n]`` and the closest-point
    distance (``max_dist`` + 1 where no model point is within ``max_dist``; residual and row are 0 there)."""
    s, i = wp.tid()
    M = world_to_model_in[s]
    p = points_in[i]
    x = wp.vec3(M[0, 0] * p[0] + M[0, 1] * p[1] + M[0, 2] * p[2] + M[0, 3],
                M[1, 0] * p[0] + M[1, 1] * p[1] + M[1, 2] * p[2] + M[1, 3],
                M[2, 0] * p[0] + M[2, 1] * p[1] + M[2, 2] * p[2] + M[2, 3])
    q = wp.mesh_query_point_no_sign(mesh_id, x, max_dist)
    if q.result:
        c = wp.mesh_eval_position(mesh_id, q.face, q.u, q.v)
        n = wp.mesh_eval_face_normal(mesh_id, q.face)
        residual_out[s, i] = wp.dot(n, x - c)
        jacobian_out[s, i] = wp.spatial_vector(wp.cross(x, n), n)
        dist_out[s, i] = wp.length(x - c)
    else:
        residual_out[s, i] = 0.0
        jacobian_out[s, i] = wp.spatial_vector()
        dist_out[s, i] = max_dist + 1.0
