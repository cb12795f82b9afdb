"""Spherical parameterization of closed genus-0 triangle meshes."""

from . import errors
from .errors import *  # noqa: F401,F403
from .align import (
    Alignment,
    MobiusMap,
    Warp,
    align_maps,
    align_mobius,
    align_rotation,
    align_warp,
    landmark_residuals,
)
from .batch import batch
from .boundary import boundary_loop, map_to_circle, map_to_polygon
from .hemispheres import hemispheres_map, split_hemispheres
from .conformal import ConformalResult, conformal_map
from .correspond import Correspondence, correspond, read_landmarks
from .icosphere import icosphere
from .kernel import Kernel, is_star_shaped, kernel, kernel_map
from .locate import SphereLocator, locate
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
from .morph import Morph, morph_frames
from .mobius import (
    inverse_stereographic,
    mobius_normalize,
    mobius_transform,
    stereographic,
)
from .progressive import progressive_map
from .tutte import choose_face, tutte_map
from .refine_area import RefineResult, refine_area
from .refine_isometric import IsometricResult, refine_isometric
from .relax import SCHEDULES, RelaxResult, relax_map
from .uv_sphere import uv_sphere
from .weights import (
    clamped_cotangent_weights,
    cotangent_weights,
    laplacian,
    mean_value_weights,
    uniform_weights,
)
from .parameterize import SphericalMap, available_methods, bundled_mesh, parameterize
from .validate import MeshCheck, check_arrays, mesh_info, validate_mesh

__all__ = list(errors.__all__) + [
    "Alignment",
    "MobiusMap",
    "Warp",
    "align_maps",
    "align_mobius",
    "align_rotation",
    "align_warp",
    "landmark_residuals",
    "ConformalResult",
    "conformal_map",
    "Correspondence",
    "correspond",
    "read_landmarks",
    "Morph",
    "morph_frames",
    "batch",
    "boundary_loop",
    "map_to_circle",
    "map_to_polygon",
    "hemispheres_map",
    "split_hemispheres",
    "inverse_stereographic",
    "mobius_normalize",
    "mobius_transform",
    "stereographic",
    "choose_face",
    "tutte_map",
    "clamped_cotangent_weights",
    "cotangent_weights",
    "laplacian",
    "mean_value_weights",
    "uniform_weights",
    "icosphere",
    "Kernel",
    "is_star_shaped",
    "kernel",
    "kernel_map",
    "SphereLocator",
    "locate",
    "Distortion",
    "collapsed_faces",
    "distortion",
    "distortion_summary",
    "face_jacobians",
    "flipped_faces",
    "singular_values",
    "solid_angles",
    "progressive_map",
    "RefineResult",
    "refine_area",
    "IsometricResult",
    "refine_isometric",
    "RelaxResult",
    "relax_map",
    "SCHEDULES",
    "uv_sphere",
    "SphericalMap",
    "available_methods",
    "bundled_mesh",
    "parameterize",
    "MeshCheck",
    "check_arrays",
    "mesh_info",
    "validate_mesh",
]
