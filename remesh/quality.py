"""Quality report of a remeshed surface against the original."""

from __future__ import annotations

import numpy as np

from spherical.mesh.geometry import bbox_diagonal
from spherical.mesh.validate import check_arrays, mesh_info

from .sample_sphere import sample_faces

__all__ = ["remesh_quality", "triangle_angles", "surface_distances"]


def triangle_angles(V, F):
    """Interior angles of every triangle, in degrees, shape (m, 3).

    ``igl.internal_angles`` (1.6 times faster than the dot products written
    out, the same angles to 1e-12 degrees); the angles at the ends of a
    zero-length edge, which have no value, are given as 0 (the face is a
    sliver: its smallest angle is 0).

    Raises
    ------
    MeshError
        Bad arrays (:func:`spherical.mesh.validate.check_arrays`), checked
        before libigl sees them.
    """
    import igl

    V, F = check_arrays(V, F)
    ang = np.degrees(np.asarray(igl.internal_angles(V, F), dtype=np.float64))
    return np.nan_to_num(ang, nan=0.0)


def surface_distances(VA, FA, VB, FB, *, samples=20000, seed=0):
    """Sampled distances between two surfaces, both ways.

    Points are the vertices of each mesh plus ``samples`` points spread by
    area; distances are to the other mesh's triangles
    (``igl.point_mesh_squared_distance``, an AABB tree).

    Returns
    -------
    hausdorff : float
        The symmetric Hausdorff distance (largest of both directions).
    mean : float
        Mean of all sampled distances, both directions.

    Raises
    ------
    MeshError
        Bad arrays (:func:`spherical.mesh.validate.check_arrays`), checked
        before libigl sees them.
    """
    import igl

    VA, FA = check_arrays(VA, FA)
    VB, FB = check_arrays(VB, FB)

    rng = np.random.default_rng(seed)
    dists = []
    for (Vs, Fs, Vt, Ft) in ((VA, FA, VB, FB), (VB, FB, VA, FA)):
        faces, bary = sample_faces(Vs, Fs, samples, rng)
        pts = np.vstack([Vs, np.einsum("qc,qcj->qj", bary, Vs[Fs[faces]])])
        d2, _, _ = igl.point_mesh_squared_distance(
            np.ascontiguousarray(pts, dtype=np.float64),
            np.ascontiguousarray(Vt, dtype=np.float64),
            np.ascontiguousarray(Ft, dtype=np.int64))
        dists.append(np.sqrt(np.maximum(d2, 0.0)))
    allv = np.concatenate(dists)
    return float(max(d.max() for d in dists)), float(allv.mean())


def remesh_quality(V0, F0, V1, F1, *, normal_flips=None, samples=20000, seed=0):
    """Measure a remeshed surface ``(V1, F1)`` against the original ``(V0, F0)``.

    Parameters
    ----------
    V0, F0 : numpy arrays
        The original mesh.
    V1, F1 : numpy arrays
        The new mesh.
    normal_flips : int, optional
        Faces of the new mesh whose normal opposes the original surface's
        normal where they lie, when the caller computed it.
    samples : int, default: 20000
        Area samples per surface for the distances.
    seed : int, default: 0

    Returns
    -------
    dict
        ``vertices``, ``faces``, ``hausdorff`` and ``mean_distance`` (both
        relative to the original's bounding-box diagonal), ``min_angle`` (smallest
        angle of any triangle) and ``mean_min_angle`` (mean over triangles of
        their smallest angle; 60 for equilateral triangles), in degrees, ``closed``, ``manifold``, ``genus``,
        ``components`` and, when given, ``normal_flips``.

    Raises
    ------
    MeshError
        Bad arrays (:func:`spherical.mesh.validate.check_arrays`).
    """
    V0, F0 = check_arrays(V0, F0)
    V1, F1 = check_arrays(V1, F1)
    diag = bbox_diagonal(V0)
    haus, mean = surface_distances(V0, F0, V1, F1, samples=samples, seed=seed)
    ang = triangle_angles(V1, F1)
    info = mesh_info(V1, F1)
    out = {
        "vertices": int(len(V1)),
        "faces": int(len(F1)),
        "hausdorff": haus / diag,
        "mean_distance": mean / diag,
        "min_angle": float(ang.min()),
        "mean_min_angle": float(ang.min(axis=1).mean()),
        "closed": bool(info["closed"]),
        "manifold": bool(info["manifold"]),
        "genus": info["genus"],
        "components": int(info["components"]),
        "problems": [p["message"] for p in info["problems"]],
    }
    if normal_flips is not None:
        out["normal_flips"] = int(normal_flips)
    return out
