"""The spherical map to remesh through: the most conformal bijective one at hand."""

from __future__ import annotations

__all__ = ["remeshing_map"]


def remeshing_map(mesh, *, method="auto", refine=None, progress=False):
    """Map a mesh to the sphere for pull-back remeshing.

    Pull-back remeshing wants a map that is close to conformal: a sphere
    triangle pulled back through a nearly conformal map is a well-shaped
    surface triangle, and the backward-face repair
    (:mod:`remesh.fix_normals`) then has little to do, while the slivers of
    a strongly anisotropic map turn into triangles that fold over the
    surface.  This is :func:`spherical.parameterize` with ``method``, except
    that when ``auto`` ends with the coarse-to-fine progressive map (meshes
    with long thin protrusions, where every convex-combination map collapses
    in float64) the two-hemisphere map with its collapsed faces grown by
    flip-safe area refinement (``hemispheres`` with ``resolve=True``) is
    computed too and used when it is bijective and more conformal.

    On a body with several long thin legs, measured, that map has
    area-weighted conformal distortion 4.95 where the progressive map has
    60, and remeshing through it leaves no backward face where the
    progressive map left 5 (icosphere:5), 8 (Delaunay of 10,000 Fibonacci
    points) and 111 (10,000 area samples).  Its area distortion is larger
    (mean |log area ratio| 6.2 against 1.6): the thin parts get little of
    the sphere, so grid and Fibonacci remeshes undersample them; sample by
    area (``delaunay_remesh(..., sampling="area")``) on such meshes.

    Parameters
    ----------
    mesh : path, trimesh.Trimesh or (V, F)
    method : str, default: "auto"
        Any method of :func:`spherical.parameterize`; only ``auto`` is ever
        replaced.
    refine : {None, "area", "isometric"}, default: None
        Refine the map (:func:`spherical.parameterize`'s ``refine``); the
        refined map of ``method`` is then used as it is, never replaced.
        ``"isometric"`` bounds the area distortion as well as the angles: on
        the same long-legged body (whose ``auto`` map is the progressive one)
        it brings the Hausdorff distance of an icosphere:5 grid from about
        26% to about 2% of the diagonal, at the cost of a backward face that
        the repair does not remove (the report lists it) and about 100 s.
    progress : bool, default: False

    Returns
    -------
    spherical.SphericalMap
        Its report has ``remeshing_map`` when the map was replaced: the
        method and conformal distortion of both maps and why.
    """
    from spherical.maps.parameterize import parameterize

    m = parameterize(mesh, method=method, refine=refine, progress=progress)
    if method != "auto" or m.method != "progressive" or refine is not None:
        return m
    alt = parameterize((m.V, m.F), method="hemispheres", resolve=True,
                       progress=progress)
    c0 = m.report["distortion"]["conformal"]["mean"]
    c1 = alt.report["distortion"]["conformal"]["mean"]
    if alt.method != "hemispheres" or not alt.bijective or not c1 < c0:
        return m
    alt.report["remeshing_map"] = {
        "replaced": "progressive", "replaced_conformal": c0,
        "used": "hemispheres (resolve=True)", "used_conformal": c1,
        "reason": ("auto returned the progressive map; pull-back remeshing "
                   "keeps normals right through a near-conformal map, so the "
                   "two-hemisphere map with its collapsed faces grown by "
                   "flip-safe area refinement is used (conformal distortion "
                   f"{c1:.4g} against {c0:.4g})"),
    }
    return alt
