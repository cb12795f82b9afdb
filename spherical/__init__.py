"""Spherical parameterization of closed genus-0 triangle meshes.

The package is built in floors, each importing only the floors below it:

- :mod:`spherical.mesh`: errors, validation, topology, weights, disc maps,
  sparse solvers, file I/O, generated spheres;
- :mod:`spherical.sphere`: what acts on points of the sphere: Moebius maps,
  metrics, point location, barycentric pull-back;
- :mod:`spherical.maps`: the map result, the method registry and its fallback
  policy, the methods and :func:`parameterize`;
- :mod:`spherical.pairs`: landmark alignment, correspondence, morphing;
- :mod:`spherical.cli`: the ``spherical`` command.

Every public name is re-exported here and imported on first use, so
``import spherical`` is cheap and a command loads only what it needs.
"""

from .mesh import errors as _errors
from .mesh.lazy import exports as _exports

# the exception classes, imported at once: ``except spherical.MeshError``
globals().update({name: getattr(_errors, name) for name in _errors.EXCEPTIONS})

_EXPORTS = {
    "errors": "spherical.mesh.errors",
    "shapes": "spherical.mesh.shapes",
    # mesh
    "MeshCheck": "spherical.mesh.validate",
    "prepare": "spherical.mesh.validate",
    "check_arrays": "spherical.mesh.validate",
    "mesh_info": "spherical.mesh.validate",
    "validate_mesh": "spherical.mesh.validate",
    "clean_mesh": "spherical.mesh.clean",
    "CleanResult": "spherical.mesh.clean",
    "boundary_loop": "spherical.mesh.boundary",
    "map_to_circle": "spherical.mesh.boundary",
    "map_to_polygon": "spherical.mesh.boundary",
    "tutte_disc": "spherical.mesh.disc",
    "clamped_cotangent_weights": "spherical.mesh.weights",
    "cotangent_weights": "spherical.mesh.weights",
    "laplacian": "spherical.mesh.weights",
    "mean_value_weights": "spherical.mesh.weights",
    "uniform_weights": "spherical.mesh.weights",
    "icosphere": "spherical.mesh.icosphere",
    "uv_sphere": "spherical.mesh.uv_sphere",
    "read_mesh": "spherical.mesh.io",
    "write_mesh": "spherical.mesh.io",
    "read_map": "spherical.mesh.io",
    "bundled_mesh": "spherical.mesh.io",
    # sphere
    "inverse_stereographic": "spherical.sphere.mobius",
    "mobius_normalize": "spherical.sphere.mobius",
    "mobius_transform": "spherical.sphere.mobius",
    "stereographic": "spherical.sphere.mobius",
    "Distortion": "spherical.sphere.metrics",
    "collapsed_faces": "spherical.sphere.metrics",
    "distortion": "spherical.sphere.metrics",
    "distortion_summary": "spherical.sphere.metrics",
    "face_jacobians": "spherical.sphere.metrics",
    "flipped_faces": "spherical.sphere.metrics",
    "singular_values": "spherical.sphere.metrics",
    "solid_angles": "spherical.sphere.metrics",
    "SphereLocator": "spherical.sphere.locate",
    "locate": "spherical.sphere.locate",
    "PullBack": "spherical.sphere.pull_back",
    "pull_back": "spherical.sphere.pull_back",
    "interpolate": "spherical.sphere.pull_back",
    # maps
    "SphericalMap": "spherical.maps.result",
    "available_methods": "spherical.maps.registry",
    "parameterize": "spherical.maps.parameterize",
    "map_for_job": "spherical.maps.parameterize",
    "Kernel": "spherical.maps.kernel",
    "is_star_shaped": "spherical.maps.kernel",
    "kernel": "spherical.maps.kernel",
    "kernel_map": "spherical.maps.kernel",
    "choose_face": "spherical.maps.tutte",
    "tutte_map": "spherical.maps.tutte",
    "hemispheres_map": "spherical.maps.hemispheres",
    "split_hemispheres": "spherical.maps.hemispheres",
    "conformal_map": "spherical.maps.conformal",
    "progressive_map": "spherical.maps.progressive",
    "balanced_map": "spherical.maps.balanced",
    "SCHEDULES": "spherical.maps.relax",
    "relax_map": "spherical.maps.relax",
    "refine_area": "spherical.maps.refine_area",
    "refine_isometric": "spherical.maps.refine_isometric",
    # pairs
    "Alignment": "spherical.pairs.align",
    "MobiusMap": "spherical.pairs.align",
    "Warp": "spherical.pairs.align",
    "align_maps": "spherical.pairs.align",
    "align_mobius": "spherical.pairs.align",
    "align_rotation": "spherical.pairs.align",
    "align_warp": "spherical.pairs.align",
    "landmark_residuals": "spherical.pairs.align",
    "Correspondence": "spherical.pairs.correspond",
    "correspond": "spherical.pairs.correspond",
    "read_landmarks": "spherical.pairs.correspond",
    "Morph": "spherical.pairs.morph",
    "morph_frames": "spherical.pairs.morph",
    # the command's Python entry
    "batch": "spherical.cli.batch",
}

__all__ = list(_errors.EXCEPTIONS) + list(_EXPORTS)
__getattr__, __dir__ = _exports(__name__, _EXPORTS)
