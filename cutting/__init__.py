"""Seams: cutting closed meshes open, seam layout, (u, v) atlases.

Names are imported on first use (PEP 562, :func:`spherical.mesh.lazy.exports`),
so ``import cutting`` (and the ``spherical uv`` sub-parser) costs nothing.
"""

from spherical.mesh.lazy import exports as _exports

_EXPORTS = {
    "Atlas": ".atlas",
    "boundary_crossings": ".atlas",
    "crossing_pairs": ".atlas",
    "flat_triangles": ".atlas",
    "orient2d": ".atlas",
    "uv_distortion": ".atlas",
    "uv_face_distortion": ".atlas",
    "uv_picture": ".picture",
    "uv_signed_area": ".atlas",
    "Cut": ".cut",
    "CutError": ".cut",
    "cut": ".cut",
    "weld": ".cut",
    "angle_defect": ".cut_to_disk",
    "cut_to_disk": ".cut_to_disk",
    "seam_length": ".cut_to_disk",
    "disk_atlas": ".disk_atlas",
    "latlong_atlas": ".latlong_atlas",
    "read_obj_with_uv": ".obj_uv",
    "write_obj_with_uv": ".obj_uv",
    "checkerboard": ".texture",
    "check_image": ".texture",
    "corner_colors": ".texture",
    "sample_image": ".texture",
    "write_glb": ".texture",
    "untangle": ".untangle",
    "within_rings": ".untangle",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = _exports(__name__, _EXPORTS, bind=True)
