"""Seams: cutting closed meshes open, seam layout, (u, v) atlases.

Names are imported on first use (PEP 562, :func:`spherical.mesh.lazy.exports`),
so ``import cutting`` (and the ``spherical uv`` sub-parser) costs nothing.
"""

import sys as _sys

from spherical.mesh.lazy import exports as _exports

_EXPORTS = {
    "Atlas": ".atlas",
    "boundary_crossings": ".atlas",
    "uv_distortion": ".atlas",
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
    "corner_colors": ".texture",
    "sample_image": ".texture",
    "write_glb": ".texture",
}

__all__ = sorted(_EXPORTS)
__getattr__, __dir__ = _exports(__name__, _EXPORTS)


class _Package(type(_sys.modules[__name__])):
    """Keep ``cutting.cut`` the function when the module ``cutting.cut`` loads.

    Importing a submodule binds it as an attribute of the package, which would
    hide the function of the same name that the package exports; this binds
    the function instead.  (To move into :func:`spherical.mesh.lazy.exports`,
    where the floors of ``spherical`` need the same.)
    """

    def __setattr__(self, name, value):
        if _EXPORTS.get(name) == f".{name}" and getattr(value, "__name__", None) \
                == f"{__name__}.{name}":
            value = getattr(value, name)
        super().__setattr__(name, value)


_sys.modules[__name__].__class__ = _Package
