"""The spherical methods by name: what each is, where it lives, what it promises,
and the map each job uses when the user names none.

The tables are plain data (no numerical import), so that the command line can
list and check method names without loading any method; a method's module is
imported the first time it runs.  What a method tries when it cannot deliver,
and in which order, is :mod:`spherical.maps.policy`.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass

__all__ = ["Method", "METHODS", "AUTO", "Job", "JOBS", "available_methods",
           "method_names", "get_method", "job_map"]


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
    Method("balanced", "spherical.maps.balanced:balanced_map",
           "coarse to fine over a hierarchy of half-edge collapses, lowering the "
           "symmetric Dirichlet energy (angles and areas together) at every "
           "level with flip-safe local sweeps: bounded distortion for "
           "remeshing, atlases and correspondence (bijective by construction, "
           "verified)"),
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


@dataclass(frozen=True)
class Job:
    """The map a job uses when the user names none.

    Attributes
    ----------
    method : str
        The method (a name of :data:`spherical.maps.registry.METHODS` or
        ``"auto"``).
    refine : str or None
        The refinement applied after it (``"area"``, ``"isometric"``).
    why : str
        One line: what the job needs of the map.
    """

    method: str
    refine: str | None = None
    why: str = ""


#: For each job, the map it uses by default (every job takes ``method=`` /
#: ``--method`` and ``refine=`` / ``--refine`` to override it).
JOBS = {
    "map": Job(AUTO, None, "the map itself: the kernel map of a star-shaped mesh, "
               "else the nearly conformal map, fastest; balanced on request"),
    "batch": Job(AUTO, None, "as map"),
    "remesh": Job("balanced", None, "pull-back remeshing samples the sphere "
                  "evenly: with crushed areas whole limbs get no sample"),
    "uv": Job("balanced", None, "a longitude/latitude atlas is as even as its "
              "sphere map: crushed areas become texture too small to see"),
    "correspond": Job("balanced", None, "points located through two maps: "
                      "bounded areas keep thin parts in correspondence, and the "
                      "map depends on the geometry only"),
    "morph": Job("balanced", None, "as correspond"),
}


def job_map(job):
    """The :class:`Job` of ``job`` (ValueError naming the known jobs)."""
    try:
        return JOBS[job]
    except KeyError:
        raise ValueError(
            f"unknown job {job!r}; choose one of {', '.join(JOBS)}") from None
