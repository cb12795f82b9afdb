"""Floor 3, spherical maps: the result type, the method registry and its
fallback policy, the methods and :func:`parameterize`.
"""

from ..mesh.lazy import exports as _exports

_EXPORTS = {
    "conformal_map": ".conformal",
    "ConformalResult": ".conformal",
    "hemispheres_map": ".hemispheres",
    "HemispheresResult": ".hemispheres",
    "split_hemispheres": ".hemispheres",
    "Kernel": ".kernel",
    "kernel": ".kernel",
    "kernel_map": ".kernel",
    "is_star_shaped": ".kernel",
    "SphericalMap": ".parameterize",
    "parameterize": ".parameterize",
    "available_methods": ".parameterize",
    "render_map": ".picture",
    "progressive_map": ".progressive",
    "RefineResult": ".refine_area",
    "refine_area": ".refine_area",
    "IsometricResult": ".refine_isometric",
    "refine_isometric": ".refine_isometric",
    "RelaxResult": ".relax",
    "relax_map": ".relax",
    "WEIGHTS": ".relax",
    "SCHEDULES": ".relax",
    "tutte_map": ".tutte",
    "tutte_disc": ".tutte",
    "TutteResult": ".tutte",
    "choose_face": ".tutte",
    "face_orientation": ".tutte",
    "COLLAPSE_TOL": ".tutte",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = _exports(__name__, _EXPORTS)
