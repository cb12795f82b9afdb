"""Floor 2, points of the unit sphere: Moebius maps, distortion metrics, point
location and barycentric pull-back.
"""

from ..mesh.lazy import exports as _exports

_EXPORTS = {
    "SphereLocator": ".locate",
    "locate": ".locate",
    "Distortion": ".metrics",
    "face_jacobians": ".metrics",
    "singular_values": ".metrics",
    "flipped_faces": ".metrics",
    "collapsed_faces": ".metrics",
    "solid_angles": ".metrics",
    "distortion": ".metrics",
    "distortion_summary": ".metrics",
    "stereographic": ".mobius",
    "inverse_stereographic": ".mobius",
    "mobius_transform": ".mobius",
    "mobius_normalize": ".mobius",
    "MobiusInfo": ".mobius",
    "PullBack": ".pull_back",
    "pull_back": ".pull_back",
    "interpolate": ".pull_back",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = _exports(__name__, _EXPORTS)

# imported now, not on first use: the module has the function's name, and
# once anything imports the module the import system would leave the module
# object at ``spherical.sphere.pull_back`` (the module itself only needs numpy)
from .pull_back import PullBack, interpolate, pull_back  # noqa: E402, F401
