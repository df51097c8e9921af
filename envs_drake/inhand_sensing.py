"""The in-hand world's haptic sensing (paper 000, Sec. IV-A): taxel images and their moments.

The hydroelastic pressure field of each pad's contact surfaces is binned into the taxels of
the pad face (:func:`bin_surface`); the observation is the second-order central moments of
each pad's image (:func:`image_moments`).
"""

import numpy as np

N_PADS = 2
MOMENT_NAMES = ("mu20", "mu02", "mu11")


def image_moments(images, pad_size):
    """Second-order central moments of each pad's pressure image (paper 000, Sec. IV-A).

    Parameters
    ----------
    images : ndarray of shape (n_pads, n_rows, n_columns)
        Taxel normal forces, N; rows run along z_G (the pad's short side), columns along x_G.
    pad_size : ndarray of shape (3,)
        Pad box size (x, y, z), m.

    Returns
    -------
    ndarray of shape (n_pads * 3,)
        Per pad ``mu20, mu02, mu11`` in mm^2, normalised by the pad's total force: the spread
        of pressure along x_G ("horizontal"), along z_G ("vertical") and their covariance.
    """
    n_rows, n_columns = images.shape[1:]
    u = (np.arange(n_columns) + 0.5) / n_columns * pad_size[0] * 1e3  # taxel centres, mm
    v = (np.arange(n_rows) + 0.5) / n_rows * pad_size[2] * 1e3
    moments = []
    for image in images:
        total = image.sum()
        if total <= 0:
            moments.extend([0.0, 0.0, 0.0])
            continue
        weights = image / total
        u_mean, v_mean = weights.sum(axis=0) @ u, weights.sum(axis=1) @ v
        du, dv = u - u_mean, v - v_mean
        moments.extend(
            [
                weights.sum(axis=0) @ du**2,  # mu20
                weights.sum(axis=1) @ dv**2,  # mu02
                dv @ weights @ du,  # mu11
            ]
        )
    return np.array(moments)


def bin_surface(surface, X_WP, pad_size, image):
    """Add one contact surface's normal force to a pad image (taxels of paper 000, Sec. IV-A).

    ``X_WP`` is the pad box's pose in the world, ``pad_size`` its (x, y, z) size in m, ``image``
    the pad's (n_rows, n_columns) taxel forces, N, added to in place (rows along z_P, columns
    along x_P).

        Each polygon is split into the triangles of a fan around its centroid; a triangle adds
        ``p(triangle centroid) * area * |n . y_P|`` to the taxel under its centroid, so the
        image is not aliased by polygons that straddle two taxels.
    """
    if surface.is_triangle():
        mesh, field = surface.tri_mesh_W(), surface.tri_e_MN()
    else:
        mesh, field = surface.poly_mesh_W(), surface.poly_e_MN()
    y_W = X_WP.rotation().matrix()[:, 1]
    centroids_W, forces = [], []
    for face in range(mesh.num_elements()):
        centroid_W = mesh.element_centroid(face)
        element = mesh.element(face)
        corners_W = np.array(
            [mesh.vertex(element.vertex(i)) for i in range(element.num_vertices())]
        )
        next_corners_W = np.roll(corners_W, -1, axis=0)
        triangle_centroids_W = (centroid_W + corners_W + next_corners_W) / 3
        areas = 0.5 * np.linalg.norm(
            np.cross(corners_W - centroid_W, next_corners_W - centroid_W), axis=1
        )
        # the pressure is linear over a polygon: p(x) = p(c) + grad p . (x - c)
        pressures = field.EvaluateCartesian(face, centroid_W) + (
            triangle_centroids_W - centroid_W
        ) @ field.EvaluateGradient(face)
        centroids_W.append(triangle_centroids_W)
        forces.append(pressures * areas * abs(mesh.face_normal(face) @ y_W))
    if not forces:
        return
    p_PC = X_WP.inverse().multiply(np.concatenate(centroids_W).T)
    fraction = p_PC[[2, 0]] / pad_size[[2, 0], None] + 0.5
    grid_shape = np.array(image.shape)[:, None]
    rows, columns = np.clip((fraction * grid_shape).astype(int), 0, grid_shape - 1)
    np.add.at(image, (rows, columns), np.concatenate(forces))
