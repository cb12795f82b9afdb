"""Floor 2, points of the unit sphere: Moebius maps, distortion metrics, point
location and barycentric pull-back.
"""

from ..mesh.lazy import exports as _exports

_EXPORTS = {
    "SphereLocator": ".locate",
    "Distortion": ".metrics",
    "triple_products": ".metrics",
    "collapsed_mask": ".metrics",
    "face_orientation": ".metrics",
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
    "mobius_center": ".mobius",
    "stereographic_lift": ".mobius",
    "MobiusInfo": ".mobius",
    "tangent_basis": ".tangent",
    "PullBack": ".pull_back",
    "interpolate": ".pull_back",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = _exports(__name__, _EXPORTS)

