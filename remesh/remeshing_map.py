"""The spherical map to remesh through: bounded angles and bounded areas."""

from __future__ import annotations

__all__ = ["remeshing_map"]


def remeshing_map(mesh, *, method=None, refine=None, progress=False):
    """Map a mesh to the sphere for pull-back remeshing.

    Pull-back remeshing samples the sphere (an icosphere, a UV grid, Fibonacci
    or area-distributed points) and pulls the samples back through the map.
    A nearly conformal map of a shape with long thin limbs crushes the limbs'
    areas exponentially, so an even sampling of the sphere puts no sample on
    them and whole limbs go missing from the remesh; a strongly anisotropic
    map turns sphere triangles into surface triangles that fold over the
    surface.  The remesh job therefore uses the balanced map by default
    (:func:`spherical.balanced_map`: angle and area distortion bounded
    together; `spherical.maps.registry.JOBS` says which map each job
    uses), through :func:`spherical.maps.parameterize.map_for_job`.

    Parameters
    ----------
    mesh : path, trimesh.Trimesh, (V, F) or MeshCheck
    method : str, optional
        Any method of :func:`spherical.parameterize` instead of the job's
        default.
    refine : {None, "area", "isometric"}, optional
        Refine the map (:func:`spherical.parameterize`'s ``refine``).
    progress : bool, default: False

    Returns
    -------
    spherical.SphericalMap
        Its ``reason`` says which map the job used and why.
    """
    from spherical.maps.parameterize import map_for_job

    return map_for_job(mesh, "remesh", method=method, refine=refine, progress=progress)
