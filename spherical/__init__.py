"""Spherical parameterization of closed genus-0 triangle meshes."""

from . import errors
from .errors import *  # noqa: F401,F403
from .icosphere import icosphere
from .metrics import (
    Distortion,
    collapsed_faces,
    distortion,
    distortion_summary,
    face_jacobians,
    flipped_faces,
    singular_values,
    solid_angles,
)
from .uv_sphere import uv_sphere
from .validate import MeshCheck, check_arrays, mesh_info, validate_mesh

__all__ = list(errors.__all__) + [
    "icosphere",
    "Distortion",
    "collapsed_faces",
    "distortion",
    "distortion_summary",
    "face_jacobians",
    "flipped_faces",
    "singular_values",
    "solid_angles",
    "uv_sphere",
    "MeshCheck",
    "check_arrays",
    "mesh_info",
    "validate_mesh",
]
