"""The high-level entry point: map a mesh onto the unit sphere by name.

:func:`parameterize` accepts arrays, a ``trimesh.Trimesh`` or a file path,
validates once, runs the chosen method and checks its result with the
functions of :mod:`spherical.sphere.metrics`: the report's flip count is computed
from the map itself, never taken from the method's word.
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..mesh import errors
from ..mesh.validate import MeshCheck, validate_mesh

__all__ = ["SphericalMap", "parameterize", "available_methods"]

@dataclass
class SphericalMap:
    """A mesh, its map onto the unit sphere and the report of the method.

    Attributes
    ----------
    V : (n, 3) numpy float64 array
        The mesh's vertices (a copy of the input).
    F : (m, 3) numpy int64 array
        The mesh's faces, as given (inward winding is kept).
    S : (n, 3) numpy float64 array
        Unit vectors, one per vertex of ``V``.
    method : str
        The method that produced ``S`` (for ``auto``, the one it chose).
    options : dict
        The options the method ran with.
    report : dict
        JSON-serialisable: ``method``, ``vertices``, ``faces``, ``seconds``,
        ``flips``, ``collapsed``, ``orientation``, ``distortion`` (the summary
        of :func:`spherical.sphere.metrics.distortion_summary`), ``warnings`` and,
        for ``auto``, ``reason``.
    """

    V: np.ndarray
    F: np.ndarray
    S: np.ndarray
    method: str
    options: dict = field(default_factory=dict)
    report: dict = field(default_factory=dict)

    @property
    def flips(self):
        """Number of flipped faces (0 for a bijective map)."""
        return int(self.report.get("flips", 0))

    @property
    def bijective(self):
        """True when no face is flipped or collapsed."""
        return self.flips == 0 and int(self.report.get("collapsed", 0)) == 0

    def save(self, path, *, overwrite=True):
        """Write the map: PLY/OBJ hold the sphere as positions, NPZ holds V, F, S."""
        from ..mesh.io import write_mesh

        suffix = Path(os.fspath(path)).suffix.lower()
        if suffix == ".npz":
            write_mesh(path, self.V, self.F, self.S, overwrite=overwrite)
        else:
            write_mesh(path, self.S, self.F, overwrite=overwrite)


# --- the methods --------------------------------------------------------------
#
# Each runner takes a MeshCheck and keyword options and returns
# ``(S, info)`` where info is a dict of method-specific report entries.


def _run_kernel(check, *, progress=False, **options):
    from .kernel import _kernel_map_checked

    S, kern = _kernel_map_checked(check, **options)
    if kern is None:  # a centre was given: no kernel was computed
        return S, {"kernel_center": [float(x) for x in options["center"]]}
    info = {
        "kernel_center": [float(x) for x in kern.center],
        "kernel_relative_inradius": float(kern.relative_inradius),
    }
    return S, info


def _run_progressive(check, *, progress=False, smooth=3):
    from .progressive import _progressive_map_checked

    S, info = _progressive_map_checked(check, smooth=smooth, progress=progress,
                                       return_info=True)
    keep = {k: info[k] for k in ("levels", "attempt", "failed_attempts")
            if k in info}
    return S, {"progressive": _jsonable(keep)}


def _run_tutte(check, *, progress=False, **options):
    from .tutte import _tutte_map_checked

    r = _tutte_map_checked(check, **options)
    info = {"chosen": r.method, "tutte": _jsonable({
        "removed_face": r.face, "weights": r.weights, "repaired": r.repaired,
        "reweighted": r.reweighted, "residual": r.residual,
        "flipped": r.flipped, "collapsed": r.collapsed,
    }), "method_warnings": list(r.warnings)}
    return r.S, info


def _run_conformal(check, *, progress=False, **options):
    from .conformal import _conformal_map_checked

    r = _conformal_map_checked(check, **options)
    info = {"chosen": r.method, "conformal": _jsonable({
        "used": r.method, "removed_face": r.face, "cap_angle": r.cap_angle,
        "south_pass": r.south_pass, "first_flipped": r.first_flipped,
        "repaired": r.repaired, "conformal_flipped": r.conformal_flipped,
        "conformal_collapsed": r.conformal_collapsed, "residual": r.residual,
    }), "method_warnings": list(r.warnings)}
    return r.S, info


def _run_hemispheres(check, *, progress=False, **options):
    from .hemispheres import _hemispheres_map_checked

    r = _hemispheres_map_checked(check, **options)
    info = {"chosen": r.method, "hemispheres": _jsonable({
        "weights": r.weights, "repaired": r.repaired, "resolved": r.resolved,
        "flipped": r.flipped, "collapsed": r.collapsed,
    }), "method_warnings": list(r.warnings)}
    return r.S, info


def _run_relax(check, *, progress=False, **options):
    from .relax import _relax_checked

    r = _relax_checked(check, progress=progress, **options)
    return r.S, {"relax": _jsonable(r.report())}


def _jsonable(x):
    """Plain Python values for the JSON report."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    return x


_METHODS = {
    "kernel": _run_kernel,
    "tutte": _run_tutte,
    "hemispheres": _run_hemispheres,
    "conformal": _run_conformal,
    "progressive": _run_progressive,
    "relax": _run_relax,
}

_DESCRIPTIONS = {
    "kernel": "radial projection from the centroid of the star-shaped kernel "
    "(bijective iff the kernel has interior)",
    "tutte": "remove one face, map the rest onto that triangle with mean-value "
    "(convex) weights, lift by inverse stereographic projection, Moebius-centre "
    "(bijective by Tutte's theorem in exact arithmetic; checked, with repair "
    "and reweighting against float64 collapse)",
    "conformal": "harmonic (cotangent) map through one triangle, then the caps "
    "around the removed face and its antipode re-solved in stereographic charts "
    "(after FLASH); checked, falls back to the Tutte then the progressive map "
    "if not bijective",
    "hemispheres": "split by an edge loop into two discs of equal area, map both "
    "to the unit disc with the same loop positions, lift to the two "
    "hemispheres (bijective in exact arithmetic; checked)",
    "relax": "centroid projection, then implicit Laplacian relaxation steps "
    "(one factorisation, one solve per step; or Jacobi sweeps) with Moebius "
    "re-centring (no guarantee: the report counts the flipped faces)",
    "progressive": "coarse to fine: collapse to a tetrahedron, re-insert "
    "vertices inside their one-ring kernels with flip-safe smoothing "
    "(bijective by construction, verified)",
}


def _register(name, runner, description):
    _METHODS[name] = runner
    _DESCRIPTIONS[name] = description


def available_methods():
    """Names and one-line descriptions of the methods, ``auto`` first."""
    out = {"auto": "the kernel map when the mesh is star-shaped with a safe "
           "margin, otherwise the best bijective method available"}
    out.update(_DESCRIPTIONS)
    return out


_REWEIGHT_SHARE = 0.05  # auto reweights the Tutte map below this collapsed share


def _run_auto(check, *, progress=False):
    """Pick a method: the kernel map if it applies, else a bijective method.

    Order: the kernel map when the mesh is star-shaped with a safe margin;
    otherwise the single-triangle Tutte map with clamped cotangent weights
    (positive, so an embedding by Tutte's theorem; symmetric, so one sparse
    Cholesky factorisation; harmonic where the cotangent weights are
    positive, so nearly conformal) when it comes out with no flipped and no
    collapsed face, or after area-stretch reweighting when only a few faces
    (at most 5%) collapsed; otherwise the two-hemisphere map when it is
    bijective (on shapes with many thin limbs, where the clamped cotangent
    map collapses, it usually is: conformal distortion 2 to 4 on generated
    creatures whose progressive maps have 200 to 360); otherwise the
    coarse-to-fine progressive map, which is bijective by construction on
    meshes where float64 Tutte maps collapse.
    """
    try:
        S, info = _run_kernel(check, decide=True)
    except errors.NotStarShaped as exc:
        why = f"not star-shaped ({exc})"
    else:
        info["chosen"] = "kernel"
        info["reason"] = ("star-shaped: kernel inradius "
                          f"{info['kernel_relative_inradius']:.3g} of the "
                          "bounding-box diagonal")
        return S, info
    # refine=1 only if the unrefined map is not bijective (lazy_refine)
    S, info = _run_tutte(check, weights="clamped_cotangent", reweight=0,
                         fallback=False, refine=1, lazy_refine=True)
    # the Tutte map counts its own flipped and collapsed faces with the
    # metrics functions; _finish counts them again, independently, for the report
    flips, collapsed = info["tutte"]["flipped"], info["tutte"]["collapsed"]
    if flips == 0 and collapsed == 0:
        info["chosen"] = "tutte"
        info["reason"] = f"{why}; the Tutte map is bijective"
        return S, info
    if flips == 0 and collapsed <= _REWEIGHT_SHARE * len(check.F):
        # a few collapsed faces: area-stretch reweighting usually spreads
        # them out in a few solves (the horse: 2% collapsed, clean in 3)
        S2, info2 = _run_tutte(check, weights="clamped_cotangent", reweight=8,
                               fallback=False)
        if info2["tutte"]["flipped"] == 0 and info2["tutte"]["collapsed"] == 0:
            info2["chosen"] = "tutte"
            info2["reason"] = (f"{why}; the Tutte map had {collapsed} collapsed "
                               f"faces, none after {info2['tutte']['reweighted']} "
                               "rounds of area-stretch reweighting")
            return S2, info2
    why = (f"{why}; the clamped cotangent Tutte map had {flips} flipped and "
           f"{collapsed} collapsed faces in float64")
    # the two-hemisphere map (with its retry in uniform weights, without its
    # progressive fallback): cheap, and on shapes with many thin limbs,
    # where the clamped cotangent map collapses, it is usually bijective and
    # far less distorted than the progressive map
    # (it counts its own flipped and collapsed faces with the metrics
    # functions, as the Tutte map does; _finish counts them again)
    try:
        S, info = _run_hemispheres(check, progressive=False)
    except errors.MethodError as exc:
        hemi = f"the two-hemisphere map failed ({exc})"
    else:
        h = info["hemispheres"]
        if h["flipped"] == 0 and h["collapsed"] == 0:
            info["chosen"] = "hemispheres"
            info["reason"] = f"{why}; the two-hemisphere map is bijective"
            return S, info
        hemi = (f"the two-hemisphere map had {h['flipped']} flipped and "
                f"{h['collapsed']} collapsed faces")
    S, info = _run_progressive(check, progress=progress)
    info["chosen"] = "progressive"
    info["reason"] = f"{why}, {hemi}, so the coarse-to-fine map was used"
    return S, info


def _as_arrays(mesh):
    """(V, F) from a path, a trimesh.Trimesh or a (V, F) pair."""
    if isinstance(mesh, (str, os.PathLike)):
        from ..mesh.io import read_mesh

        return read_mesh(mesh)
    if isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        return mesh[0], mesh[1]
    # a Trimesh exists only once trimesh is imported (importing it costs 0.2 s)
    trimesh = sys.modules.get("trimesh")
    if trimesh is not None and isinstance(mesh, trimesh.Trimesh):
        return np.asarray(mesh.vertices), np.asarray(mesh.faces)
    raise errors.ArrayShapeError(
        "mesh must be a file path, a trimesh.Trimesh or a (V, F) pair, "
        f"found {type(mesh).__name__}"
    )


def parameterize(mesh, F=None, *, method="auto", refine=None, progress=False,
                 **options):
    """Map a closed genus-0 mesh onto the unit sphere.

    Parameters
    ----------
    mesh : str, os.PathLike, trimesh.Trimesh, (V, F) pair or (n, 3) array
        The mesh: a file, a Trimesh, a pair of arrays, or ``V`` itself with
        ``F`` as the second argument.
    F : (m, 3) array_like of int, optional
        Faces, when ``mesh`` is the vertex array.
    method : str, default: "auto"
        One of :func:`available_methods`.
    refine : {None, "area", "isometric"}, default: None
        ``"area"``: after the method, move vertices towards equal area
        (:func:`spherical.maps.refine_area.refine_area`) with steps that keep every
        face's orientation; ``"isometric"``: towards an isometry, lowering
        the conformal and the area distortion together
        (:func:`spherical.maps.refine_isometric.refine_isometric`, flip-safe too).
        Both need a bijective map (and raise otherwise).
    progress : bool, default: False
        Show a progress bar for methods that iterate.
    **options
        Passed to the method.

    Returns
    -------
    SphericalMap
        The map and its report; ``report["flips"]`` is counted from ``S``.

    Raises
    ------
    MeshError
        The mesh is not a valid closed genus-0 surface (a subclass names the
        problem), or the method does not apply (e.g. NotStarShaped).
    MethodError
        The method failed numerically.

    Examples
    --------
    >>> from spherical import parameterize, bundled_mesh
    >>> result = parameterize(bundled_mesh(), method="kernel")
    >>> result.report["flips"], result.S.shape
    (0, (2562, 3))
    """
    if F is not None:
        V_in, F_in = mesh, F
    else:
        V_in, F_in = _as_arrays(mesh)
    if refine not in (None, "area", "isometric"):
        raise ValueError(
            f"unknown refinement {refine!r}; use None, 'area' or 'isometric'")
    if method != "auto" and method not in _METHODS:
        raise ValueError(
            f"unknown method {method!r}; choose one of "
            + ", ".join(available_methods())
        )
    t0 = time.perf_counter()
    check = validate_mesh(V_in, F_in)
    t_valid = time.perf_counter() - t0
    if method == "auto":
        if options:
            raise ValueError(
                f"method 'auto' takes no options, got {sorted(options)}; "
                "name a method to pass options"
            )
        S, info = _run_auto(check, progress=progress)
        chosen = info.pop("chosen")
    else:
        S, info = _METHODS[method](check, progress=progress, **options)
        # a method that fell back says which map it returned
        chosen = info.pop("chosen", method)
    if refine is not None:
        if refine == "area":
            from .refine_area import _refine_area_checked as run_refine
        else:
            from .refine_isometric import _refine_isometric_checked as run_refine
        ref = run_refine(check, np.asarray(S, dtype=np.float64), progress=progress)
        S = ref.S
        info = dict(info)
        info["refine_report"] = _jsonable(ref.report())
    seconds = time.perf_counter() - t0
    S = np.asarray(S, dtype=np.float64)
    result = _finish(check, S, chosen, method, options, info, seconds, t_valid)
    result.report["refine"] = refine
    return result


def _finish(check: MeshCheck, S, chosen, requested, options, info, seconds, t_valid):
    from ..sphere.metrics import _distortion_summary

    norms = np.linalg.norm(S, axis=1)
    if not np.all(np.isfinite(S)) or np.max(np.abs(norms - 1.0)) > 1e-9:
        raise errors.MethodError(
            f"method {chosen!r} returned points that are not unit vectors "
            f"(largest | |s| - 1 | = {np.nanmax(np.abs(norms - 1.0)):.3g})"
        )
    # the arrays are checked: V and F by the validation, S just above
    summary = _distortion_summary(check.V, check.F, S, check.orientation,
                                  double_areas=check.double_areas)
    warnings = list(check.warnings)
    flips = int(summary["flipped"])
    collapsed = int(summary["collapsed"])
    if flips or collapsed:
        warnings.append(
            f"the map is not bijective: {flips} flipped and {collapsed} "
            "collapsed faces"
        )
    report = {
        "method": chosen,
        "requested_method": requested,
        "vertices": int(len(check.V)),
        "faces": int(len(check.F)),
        "seconds": float(seconds),
        "validation_seconds": float(t_valid),
        "orientation": "outward" if check.orientation > 0 else "inward",
        "flips": flips,
        "collapsed": collapsed,
        "distortion": summary,
        "warnings": warnings,
    }
    if "reason" in info:
        report["reason"] = info.pop("reason")
    report.update(info)
    return SphericalMap(
        V=check.V, F=check.F, S=S, method=chosen, options=dict(options),
        report=report,
    )
