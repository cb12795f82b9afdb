"""Floor 1, meshes as arrays: errors, validation (the prepared
:class:`MeshCheck`), topology, weights, boundary loops and disc maps, sparse
solvers, file I/O, generated spheres.
"""

from .lazy import exports as _exports

_EXPORTS = {
    "boundary_loop": ".boundary",
    "map_to_circle": ".boundary",
    "map_to_polygon": ".boundary",
    "mesh_arrays": ".convert",
    "DiscSolution": ".disc",
    "solve_disc": ".disc",
    "tutte_disc": ".disc",
    "SHOW": ".errors",
    "first_indices": ".errors",
    "EXCEPTIONS": ".errors",
    "cross": ".geometry",
    "norms": ".geometry",
    "face_normals": ".geometry",
    "double_areas": ".geometry",
    "vertex_masses": ".geometry",
    "vertex_areas": ".geometry",
    "MAX_SUBDIVISIONS": ".icosphere",
    "BASES": ".icosphere",
    "read_mesh": ".io",
    "write_mesh": ".io",
    "read_map": ".io",
    "bundled_mesh": ".io",
    "jsonable": ".io",
    "MESH_SUFFIXES": ".io",
    "exports": ".lazy",
    "spd_solver": ".sparse",
    "lu_solver": ".sparse",
    "SPDSequence": ".sparse",
    "directed_edges": ".topology",
    "unique_edges": ".topology",
    "unique_pairs": ".topology",
    "face_components": ".topology",
    "vertex_fans": ".topology",
    "boundary_edges": ".topology",
    "edge_loops": ".topology",
    "check_arrays": ".validate",
    "check_sphere_points": ".validate",
    "check_orientation": ".validate",
    "mesh_info": ".validate",
    "validate_mesh": ".validate",
    "prepare": ".validate",
    "MeshCheck": ".validate",
    "HalfEdges": ".validate",
    "WEIGHTS": ".weights",
    "edge_weights": ".weights",
    "halfedge_cotangents": ".weights",
    "uniform_weights": ".weights",
    "cotangent_weights": ".weights",
    "clamped_cotangent_weights": ".weights",
    "mean_value_weights": ".weights",
    "laplacian": ".weights",
    "errors": ".errors",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = _exports(__name__, _EXPORTS)
