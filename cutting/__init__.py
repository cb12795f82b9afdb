"""Seams: cutting closed meshes open, seam layout, (u, v) atlases."""

from .atlas import (Atlas, boundary_crossings, crossing_pairs, flat_triangles, orient2d,
                    uv_distortion, uv_signed_area)
from .cut import Cut, CutError, cut, weld
from .cut_to_disk import angle_defect, cut_to_disk, seam_length
from .disk_atlas import disk_atlas
from .latlong_atlas import latlong_atlas
from .obj_uv import read_obj_with_uv, write_obj_with_uv
from .texture import checkerboard, corner_colors, sample_image, write_glb
from .untangle import untangle, within_rings

__all__ = [
    "Atlas",
    "Cut",
    "CutError",
    "angle_defect",
    "boundary_crossings",
    "checkerboard",
    "corner_colors",
    "crossing_pairs",
    "cut",
    "cut_to_disk",
    "disk_atlas",
    "flat_triangles",
    "latlong_atlas",
    "orient2d",
    "read_obj_with_uv",
    "sample_image",
    "seam_length",
    "untangle",
    "uv_distortion",
    "uv_signed_area",
    "weld",
    "within_rings",
    "write_glb",
    "write_obj_with_uv",
]
