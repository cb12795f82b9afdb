"""The spherical methods by name: what each is, where it lives, what it promises.

The table is plain data (no numerical import), so that the command line can
list and check method names without loading any method; a method's module is
imported the first time it runs.  What a method tries when it cannot deliver,
and in which order, is :mod:`spherical.maps.policy`.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

__all__ = ["Method", "METHODS", "AUTO", "available_methods", "method_names",
           "get_method"]


@dataclass(frozen=True)
class Method:
    """One spherical method.

    Attributes
    ----------
    name : str
        Its name (``parameterize(method=name)``, ``--method name``).
    target : str
        ``"module:function"`` of the function that runs it; the function takes
        a prepared mesh (:class:`spherical.mesh.validate.MeshCheck`) and
        keyword options and returns a :class:`spherical.maps.result.SphericalMap`.
    description : str
        One line: the idea and the guarantee.
    bijective : bool
        Whether the method guarantees a bijection (by construction or by a
        checked fallback); False for ``relax``, whose report counts flips.
    """

    name: str
    target: str
    description: str
    bijective: bool = True

    def load(self):
        """The function that runs the method (imports its module)."""
        module, _, func = self.target.partition(":")
        return getattr(importlib.import_module(module), func)


#: The name of the automatic choice (see :data:`spherical.maps.policy.POLICY`).
AUTO = "auto"

_AUTO_DESCRIPTION = (
    "the kernel map when the mesh is star-shaped with a safe margin, otherwise "
    "the first bijective map of the clamped cotangent Tutte map, the "
    "two-hemisphere map and the progressive map")

METHODS = {m.name: m for m in (
    Method("kernel", "spherical.maps.kernel:kernel_map",
           "radial projection from the centroid of the star-shaped kernel "
           "(bijective iff the kernel has interior)"),
    Method("tutte", "spherical.maps.tutte:tutte_map",
           "remove one face, map the rest onto that triangle with mean-value "
           "(convex) weights, lift by inverse stereographic projection, "
           "Moebius-centre (bijective by Tutte's theorem in exact arithmetic; "
           "checked, with repair and reweighting against float64 collapse)"),
    Method("hemispheres", "spherical.maps.hemispheres:hemispheres_map",
           "split by an edge loop into two discs of equal area, map both to the "
           "unit disc with the same loop positions, lift to the two hemispheres "
           "(bijective in exact arithmetic; checked)"),
    Method("conformal", "spherical.maps.conformal:conformal_map",
           "harmonic (cotangent) map through one triangle, then the caps around "
           "the removed face and its antipode re-solved in stereographic charts "
           "(after FLASH); checked, falls back to the Tutte then the progressive "
           "map if not bijective"),
    Method("progressive", "spherical.maps.progressive:progressive_map",
           "coarse to fine: collapse to a tetrahedron, re-insert vertices inside "
           "their one-ring kernels with flip-safe smoothing (bijective by "
           "construction, verified)"),
    Method("relax", "spherical.maps.relax:relax_map",
           "centroid projection, then implicit Laplacian relaxation steps (one "
           "factorisation, one solve per step; or Jacobi sweeps) with Moebius "
           "re-centring (no guarantee: the report counts the flipped faces)",
           bijective=False),
)}


def available_methods():
    """Names and one-line descriptions of the methods, ``auto`` first."""
    out = {AUTO: _AUTO_DESCRIPTION}
    out.update({name: m.description for name, m in METHODS.items()})
    return out


def method_names():
    """The names :func:`spherical.parameterize` accepts, ``auto`` first."""
    return (AUTO, *METHODS)


def get_method(name):
    """The :class:`Method` called ``name``.

    Raises
    ------
    ValueError
        Unknown name; the message lists the known ones.
    """
    try:
        return METHODS[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown method {name!r}; choose one of {', '.join(method_names())}"
        ) from None
