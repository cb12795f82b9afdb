"""The result type of the sphere remeshes, and the input check they share."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from spherical.mesh.validate import check_sphere_points, prepare

__all__ = ["Remesh", "check_map"]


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
    """Validate a closed genus-0 mesh and a spherical map of it.

    Parameters
    ----------
    V : (n, 3) array_like of float, or spherical.MeshCheck
        Vertices, or the mesh already validated (then not checked again).
    F : (m, 3) array_like of int, or None
        Faces; None when ``V`` is a ``MeshCheck``.
    S : (n, 3) array_like of float
        One unit vector per vertex.

    Returns
    -------
    check : spherical.MeshCheck
        The validated mesh (:func:`spherical.mesh.validate.prepare`).
    S : (n, 3) numpy float64 array
        A normalised copy of ``S``
        (:func:`spherical.mesh.validate.check_sphere_points`).

    Raises
    ------
    MeshError
        The mesh is not closed genus 0, or ``S`` is not ``n`` unit vectors.

    Examples
    --------
    >>> from spherical import icosphere
    >>> V, F = icosphere(1)
    >>> check, S = check_map(2.0 * V, F, V)
    >>> check_map(check, None, S)[0] is check
    True
    """
    check = prepare(V, F)
    return check, check_sphere_points(S, n=len(check.V))
