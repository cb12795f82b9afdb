"""Shared pieces of the remeshing functions: input checks and the result type."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from spherical.mesh.validate import check_sphere_points, validate_mesh


@dataclass
class Remesh:
    """A new triangulation of a surface, pulled back from the sphere.

    Attributes
    ----------
    V : (n', 3) numpy float64 array
        New vertices, on the original surface.
    F : (m', 3) numpy int64 array
        New faces, wound like the original mesh.
    sphere : (n', 3) numpy float64 array
        The new vertices on the unit sphere (a spherical map of the new mesh).
    face : (n',) numpy int64 array
        Face of the original mesh that holds each new vertex.
    bary : (n', 3) numpy float64 array
        Barycentric coordinates of each new vertex in that face.
    report : dict
        Quality report (:func:`remesh.quality.remesh_quality`).
    """

    V: np.ndarray
    F: np.ndarray
    sphere: np.ndarray
    face: np.ndarray
    bary: np.ndarray
    report: dict = field(default_factory=dict)


def check_map(V, F, S):
    """Validate a closed genus-0 mesh and its spherical map; return (check, S)."""
    check = validate_mesh(V, F)
    return check, check_sphere_points(S, n=len(check.V))
