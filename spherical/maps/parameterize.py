"""The high-level entry point: map a mesh onto the unit sphere by name.

:func:`parameterize` accepts arrays, a ``trimesh.Trimesh`` or a file path,
validates once, runs the chosen method through the fallback policy of
:mod:`spherical.maps.policy` and returns a
:class:`~spherical.maps.result.SphericalMap`, whose flip and collapse counts
are computed from the map itself, never taken from the method's word.
"""

from __future__ import annotations

import inspect
import time

from ..mesh.clean import prepare_clean
from ..mesh.validate import prepare
from .registry import AUTO, available_methods, get_method, job_map
from .result import SphericalMap

__all__ = ["SphericalMap", "parameterize", "map_for_job", "available_methods",
           "REFINEMENTS", "check_refinement"]

#: The refinements :func:`parameterize` can apply after the method.
REFINEMENTS = {
    "area": "spherical.maps.refine_area:refine_area",
    "isometric": "spherical.maps.refine_isometric:refine_isometric",
}


def _method_options(method):
    """The keyword options the function of ``method`` takes."""
    fn = get_method(method).load()
    return [p.name for p in inspect.signature(fn).parameters.values()
            if p.kind is p.KEYWORD_ONLY and p.name not in ("fallback", "progress")]


def _refiner(name):
    import importlib

    module, _, func = REFINEMENTS[name].partition(":")
    return getattr(importlib.import_module(module), func)


def check_refinement(refine):
    """``refine`` if it is None or names a refinement of :data:`REFINEMENTS`.

    Raises
    ------
    ValueError
        Any other value (the message lists the valid ones).
    """
    if refine not in (None, *REFINEMENTS):
        raise ValueError(
            f"unknown refinement {refine!r}; use None, "
            + ", ".join(repr(name) for name in REFINEMENTS))
    return refine


def parameterize(mesh, F=None, *, method="auto", refine=None, progress=False,
                 clean=False, **options):
    """Map a closed genus-0 mesh onto the unit sphere.

    Parameters
    ----------
    mesh : str, os.PathLike, trimesh.Trimesh, (V, F) pair, (n, 3) array or MeshCheck
        The mesh: a file, a Trimesh, a pair of arrays, ``V`` itself with
        ``F`` as the second argument, or a validated mesh.
    F : (m, 3) array_like of int, optional
        Faces, when ``mesh`` is the vertex array.
    method : str, default: "auto"
        One of :func:`available_methods`.  What each tries when it cannot
        deliver a bijective map is :data:`spherical.maps.policy.POLICY`.
    refine : {None, "area", "isometric"}, default: None
        ``"area"``: after the method, move vertices towards equal area
        (:func:`spherical.refine_area`) with steps that keep every face's
        orientation; ``"isometric"``: towards an isometry, lowering the
        conformal and the area distortion together
        (:func:`spherical.refine_isometric`, flip-safe too).  Both need a
        bijective map (and raise otherwise); from a map whose parts are
        crushed (largest area ratio above
        :data:`spherical.maps.policy.CRUSHED`) both start from the balanced
        map instead, as the reason says.
    progress : bool, default: False
        Show a progress bar for methods that iterate.
    clean : bool, default: False
        First drop the vertices that belong to no face and merge exactly
        coincident vertices (:func:`spherical.mesh.clean.clean_mesh`), and
        nothing else; the result's ``V``, ``F`` and ``S`` are then those of
        the cleaned mesh, ``result.options["clean"]`` holds the counts
        (``dropped``, ``merged``) and the ``index`` from input to output
        vertices (-1 for dropped), and a warning says what was done.
    **options
        Passed to the method (see its function, e.g.
        :func:`spherical.tutte_map`); ``auto`` takes none.

    Returns
    -------
    SphericalMap
        The map and its report (``result.report()``); ``result.flipped`` is
        counted from ``S``.

    Raises
    ------
    MeshError
        The mesh is not a valid closed genus-0 surface (a subclass names the
        problem), or the method does not apply (e.g. NotStarShaped).
    MethodError
        The method failed numerically.
    ValueError
        An unknown method, refinement or option (the message lists the valid
        ones).

    Examples
    --------
    >>> from spherical import parameterize, bundled_mesh
    >>> result = parameterize(bundled_mesh(), method="kernel")
    >>> result.flipped, result.S.shape, result.report()["method"]
    (0, (2562, 3), 'kernel')
    """
    check_refinement(refine)
    if method != AUTO and method not in available_methods():
        raise ValueError(
            f"unknown method {method!r}; choose one of "
            + ", ".join(available_methods())
        )
    own = "method, refine, progress, clean"
    if method == AUTO:
        if options:
            raise ValueError(
                f"parameterize() got an unknown keyword "
                f"{', '.join(map(repr, sorted(options)))}: its keywords are "
                f"{own}, and method 'auto' takes no options; name a method "
                "to pass its options (e.g. method='tutte')"
            )
    else:
        known = _method_options(method)
        unknown = sorted(set(options) - set(known))
        if unknown:
            raise ValueError(
                f"parameterize() got an unknown keyword "
                f"{', '.join(map(repr, unknown))}: method {method!r} takes no "
                f"option {', '.join(map(repr, unknown))}; its keywords are "
                f"{own} and the method's options {', '.join(known)}")
    from .policy import refinement_start, run

    t0 = time.perf_counter()
    if clean:
        check, cleaning = prepare_clean(mesh, F)
    else:
        check, cleaning = prepare(mesh, F), None
    t_valid = time.perf_counter() - t0
    result = run(method, check, options, progress=progress, started=t0)
    if refine is not None:
        # a map with crushed parts gives way to the balanced map first
        result = refinement_start(result, check, refine, progress=progress)
        ref = _refiner(refine)(check, S=result.S, progress=progress)
        result.S = ref.S
        result.flipped, result.collapsed = ref.flipped, ref.collapsed
        result.refinement = ref.details
        result.warnings = result.warnings + [w for w in ref.warnings
                                             if w not in result.warnings]
    if cleaning is not None:
        result.options["clean"] = cleaning.as_dict()
        if cleaning.changed:
            result.warnings = [cleaning.summary()] + result.warnings
    result.validation_seconds = t_valid
    result.seconds = time.perf_counter() - t0
    result._report = None  # the fields changed: report anew
    return result


def map_for_job(mesh, job, F=None, *, method=None, refine=None, progress=False,
                **options):
    """The map a job uses: the job's default (:data:`spherical.maps.registry.JOBS`)
    unless ``method`` (and ``refine``) name another.

    Parameters
    ----------
    mesh, F
        As :func:`parameterize`.
    job : str
        ``"map"``, ``"batch"``, ``"remesh"``, ``"uv"``, ``"correspond"`` or
        ``"morph"``.
    method : str, optional
        Override the job's method (then ``refine`` is taken as given, None
        meaning none).
    refine : {None, "none", "area", "isometric"}, optional
        Override the job's refinement; ``"none"`` asks for none even where
        the job has a default refinement (None takes the job's).
    progress : bool, default: False
    **options
        Passed to the method.

    Returns
    -------
    SphericalMap
        Its ``reason`` starts with why the job uses that map.

    Examples
    --------
    >>> from spherical import icosphere
    >>> from spherical.maps.parameterize import map_for_job
    >>> r = map_for_job(icosphere(2), "remesh")
    >>> r.method, r.reason.split(":")[0]
    ('balanced', 'remesh uses the balanced map by default')
    """
    spec = job_map(job)
    explicit_none = refine == "none"
    if explicit_none:
        refine = None
    if method is None:
        method = spec.method
        if refine is None and not explicit_none:
            refine = spec.refine
        why = f"{job} uses the {method} map by default: {spec.why}"
    else:
        why = f"{job} uses the {method} map, as asked"
    result = parameterize(mesh, F, method=method, refine=refine, progress=progress,
                          **options)
    result.reason = f"{why}; {result.reason}" if result.reason else why
    result._report = None
    return result
