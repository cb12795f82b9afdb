"""Floor 4, pairs of maps: landmark alignment, correspondence and morphing.
"""

from ..mesh.lazy import exports as _exports

_EXPORTS = {
    "Alignment": ".align",
    "MobiusMap": ".align",
    "Warp": ".align",
    "align_maps": ".align",
    "align_mobius": ".align",
    "align_rotation": ".align",
    "align_warp": ".align",
    "landmark_residuals": ".align",
    "Correspondence": ".correspond",
    "read_landmarks": ".correspond",
    "Morph": ".morph",
    "morph_frames": ".morph",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = _exports(__name__, _EXPORTS)
