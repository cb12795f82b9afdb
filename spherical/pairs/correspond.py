"""Correspondence between two genus-0 meshes by overlaying their spherical maps.

Once A's spherical map is aligned to B's (by landmark pairs, see
:mod:`spherical.pairs.align`), every vertex of A is located in B's spherical
triangulation: the face of B that contains it and its barycentric
coordinates there give the corresponding point on B's surface.  The same is
done the other way round (each vertex of B in A's aligned map).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..mesh import errors

__all__ = ["Correspondence", "correspond", "read_landmarks", "ALIGNMENTS"]


def _as_map(mesh, name, method=None, refine=None):
    """A SphericalMap for ``mesh`` (mapped with the correspond job's map, or
    ``method`` and ``refine``, if it has none)."""
    from ..maps.parameterize import map_for_job
    from ..maps.result import SphericalMap, finish
    from ..mesh.validate import validate_mesh

    if isinstance(mesh, SphericalMap):
        return mesh
    if isinstance(mesh, (tuple, list)) and len(mesh) == 3:
        check = validate_mesh(mesh[0], mesh[1])
        S = np.asarray(mesh[2], dtype=np.float64)
        if S.shape != check.V.shape:
            raise errors.ArrayShapeError(
                f"mesh {name}: S must have one row per vertex, shape "
                f"{check.V.shape}, found {S.shape}"
            )
        r = np.linalg.norm(S, axis=1)
        if not np.isfinite(S).all() or np.any(r == 0):
            raise errors.NonFiniteError(
                f"mesh {name}: S has non-finite or zero rows; give unit vectors"
            )
        return finish(check, S / r[:, None], method="given")
    return map_for_job(mesh, "correspond", method=method, refine=refine)


@dataclass
class Correspondence:
    """Point-to-point correspondence between meshes A and B.

    Attributes
    ----------
    face : (nA,) numpy int64 array
        For each vertex of A, the face of B that contains its image.
    bary : (nA, 3) numpy float64 array
        Its barycentric coordinates in ``B.F[face]`` (non-negative, sum 1).
    points : (nA, 3) numpy float64 array
        The corresponding points on B's surface,
        ``sum_j bary[:, j] * B.V[B.F[face, j]]``.
    reverse_face, reverse_bary, reverse_points : arrays
        The same for each vertex of B, located in A's aligned map: shapes
        (nB,), (nB, 3) and (nB, 3), points on A's surface.
    residuals : (k,) numpy float64 array
        Landmark residuals (radians) of the alignment.
    S_a : (nA, 3) numpy float64 array
        A's aligned spherical map.
    S_b : (nB, 3) numpy float64 array
        B's spherical map (Möbius-centred when aligned without landmarks).
    alignment : spherical.pairs.align.Alignment
        The alignment that was used.
    report : dict
        JSON-serialisable summary: alignment report, flipped faces of both
        maps, queries that fell outside every face (0 on bijective maps).
    orientation_a, orientation_b : int
        The winding of A's and B's faces (+1 outward, -1 inward).
    """

    face: np.ndarray
    bary: np.ndarray
    points: np.ndarray
    reverse_face: np.ndarray
    reverse_bary: np.ndarray
    reverse_points: np.ndarray
    residuals: np.ndarray
    S_a: np.ndarray
    S_b: np.ndarray
    alignment: object = None
    report: dict = field(default_factory=dict)
    orientation_a: int = 1
    orientation_b: int = 1

    def save(self, path):
        """Write the arrays to an ``.npz`` file (``face``, ``bary``, ``points``,
        ``reverse_*``, ``residuals``, ``S_a``, ``S_b``)."""
        from ..mesh.io import atomic_output

        path = Path(path)
        with atomic_output(path) as tmp, open(tmp, "wb") as fh:
            np.savez(fh, face=self.face, bary=self.bary, points=self.points,
                     reverse_face=self.reverse_face,
                     reverse_bary=self.reverse_bary,
                     reverse_points=self.reverse_points,
                     residuals=self.residuals, S_a=self.S_a, S_b=self.S_b)
        return path


#: The alignments :func:`correspond` takes (``None``: the default).
ALIGNMENTS = ("rotation", "mobius", "warp", "principal", "none")

#: The keyword options of each alignment function (what ``**options`` may hold).
_ALIGN_OPTIONS = {"rotation": ("weights",), "mobius": ("n_starts", "seed"),
                  "warp": ("init", "sigma", "tol", "max_steps", "min_fraction"), "principal": (), "none": ()}


def correspond(A, B, *, landmarks=None, align=None, method=None, refine=None,
               **options):
    """Correspondence between two genus-0 meshes through their spherical maps.

    Parameters
    ----------
    A, B : SphericalMap, (V, F) pair, (V, F, S) triple, path or trimesh.Trimesh
        The two meshes.  Anything but a :class:`spherical.SphericalMap` or a
        triple with a map ``S`` is mapped with the correspond job's map
        (:func:`spherical.maps.parameterize.map_for_job`), or ``method``.
    landmarks : pair of (k,) array_like of int, optional
        ``(la, lb)``: vertex ``la[i]`` of A corresponds to vertex ``lb[i]``
        of B.  Without landmarks the maps are aligned by Möbius centring and
        a rotation fitted to the shapes' principal axes
        (:func:`spherical.pairs.align.align_principal`), with a warning that
        landmarks give a better result.
    align : {None, "rotation", "mobius", "warp", "principal", "none"}, default: None
        How A's map is aligned to B's: with landmarks, by
        :func:`spherical.pairs.align.align_maps` (None: ``"rotation"``);
        without, ``"principal"`` (None and ``"rotation"`` mean it too) or
        ``"none"`` (the maps overlaid as they are).
    method : str, optional
        The sphere map for meshes given without one.  Default: the balanced
        map (``spherical.maps.registry.JOBS["correspond"]``): bounded areas
        keep thin parts in correspondence, and it depends on the geometry
        only, so a renumbered, rotated copy gets the same map up to a
        rotation.  ``"conformal"``: conformal maps of two triangulations of
        one surface differ only by a Möbius map, which ``align="mobius"``
        takes out (``tutte`` maps depend on the triangulation).
    refine : {None, "area", "isometric"}, optional
        Refine the maps made for meshes given without one (as
        :func:`spherical.parameterize`'s ``refine``).
    **options
        Passed to the alignment function (``weights`` for the rotation,
        ``n_starts`` and ``seed`` for the Möbius fit, ``init``, ``sigma``,
        ``tol``, ``max_steps`` and ``min_fraction`` for the warp); an unknown one is a ``TypeError`` naming
        the valid ones.

    Returns
    -------
    Correspondence

    Raises
    ------
    MeshError
        A mesh is invalid, the landmarks are bad (lengths differ, indices out
        of range or repeated, too few for the method), or the alignment is
        unknown.
    MethodError
        A map or the alignment failed numerically.
    TypeError
        A keyword the alignment does not take (the message lists the
        valid keywords).

    Warns
    -----
    UserWarning
        Without landmarks (unless ``align="none"``): the alignment is a
        fallback, and landmarks give a better result.

    Notes
    -----
    Correspondence by overlaying spherical parameterizations, as in Alexa,
    "Merging polyhedral shapes with scattered features", The Visual Computer
    16, 2000, and Praun and Hoppe, "Spherical parametrization and
    remeshing", SIGGRAPH 2003.  Points are located with
    :class:`spherical.sphere.locate.SphereLocator`.  The correspondence is a
    bijection between the surfaces only when both maps (A's after the
    alignment) have no flipped faces; ``report`` says how many each has.

    Examples
    --------
    >>> import numpy as np
    >>> from spherical.mesh.icosphere import icosphere
    >>> V, F = icosphere(2)
    >>> c = correspond((V, F, V), (2 * V, F, V), align="none")
    >>> bool(np.allclose(c.points, 2 * V))
    True
    """
    import warnings

    from ..sphere.locate import SphereLocator
    from .align import PRINCIPAL_WARNING, align_principal
    from .align import align_maps as _align

    if align is not None and align not in ALIGNMENTS:
        raise errors.MeshError(
            f"unknown alignment {align!r}; choose one of {', '.join(ALIGNMENTS)}")
    if landmarks is None:
        if align not in (None, "rotation", "principal", "none"):
            raise errors.MeshError(
                f"alignment {align!r} needs landmarks: give landmarks=(la, lb)"
            )
        la = lb = None
        how = "none" if align == "none" else "principal"
    else:
        if align == "principal":
            raise errors.MeshError(
                "alignment 'principal' is for meshes without landmarks; with "
                "landmarks use align='rotation', 'mobius' or 'warp'")
        how = align or "rotation"
    valid = _ALIGN_OPTIONS[how]
    unknown = sorted(set(options) - set(valid))
    if unknown:
        raise TypeError(
            f"correspond() got an unknown keyword {', '.join(map(repr, unknown))}; "
            f"its keywords are landmarks, align, method, refine"
            + (f" and, for align={how!r}, {', '.join(valid)}" if valid else
               f" (align={how!r} takes no options)"))
    mA = _as_map(A, "A", method, refine)
    mB = _as_map(B, "B", method, refine)
    if landmarks is not None:
        if not isinstance(landmarks, (tuple, list)) or len(landmarks) != 2:
            raise errors.ArrayShapeError(
                "landmarks must be a pair (la, lb) of vertex index lists, found "
                f"{type(landmarks).__name__}"
                + (f" of length {len(landmarks)}" if hasattr(landmarks, "__len__")
                   else "")
            )
        la, lb = landmarks
    oa, ob = mA.orientation, mB.orientation
    SB = mB.S
    if how == "principal":
        al, SB = align_principal(mA.S, mA.F, mA.V, mB.S, mB.F, mB.V,
                                 orientation=oa)
        warnings.warn(PRINCIPAL_WARNING, UserWarning, stacklevel=2)
    else:
        al = _align(mA.S, mA.F, mB.S, la, lb, method=how, orientation=oa,
                    **options)
    SA = al.S
    locB = SphereLocator(SB, mB.F, orientation=ob)
    face, bary, inside = locB.locate(SA, return_inside=True)
    points = np.einsum("qi,qij->qj", bary, mB.V[mB.F[face]])
    locA = SphereLocator(SA, mA.F, orientation=oa)
    rface, rbary, rinside = locA.locate(SB, return_inside=True)
    rpoints = np.einsum("qi,qij->qj", rbary, mA.V[mA.F[rface]])
    report = {
        "alignment": al.report,
        "flipped_a": int(locA.n_flipped),
        "flipped_b": int(locB.n_flipped),
        "outside_a_to_b": int(np.count_nonzero(~inside)),
        "outside_b_to_a": int(np.count_nonzero(~rinside)),
        "vertices_a": int(len(mA.V)),
        "vertices_b": int(len(mB.V)),
        "bijective": bool(locA.n_flipped == 0 and locB.n_flipped == 0),
        "orientation_a": "outward" if oa > 0 else "inward",
        "orientation_b": "outward" if ob > 0 else "inward",
        "method_a": mA.method,
        "method_b": mB.method,
        "warnings": [PRINCIPAL_WARNING] if how == "principal" else [],
    }
    return Correspondence(face=face, bary=bary, points=points, reverse_face=rface,
                          reverse_bary=rbary, reverse_points=rpoints,
                          residuals=al.residuals, S_a=SA, S_b=SB,
                          alignment=al, report=report, orientation_a=int(oa),
                          orientation_b=int(ob))


def read_landmarks(path):
    """Read a landmark file: one vertex index per line.

    Blank lines and lines starting with ``#`` are skipped.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    idx : (k,) numpy int64 array

    Raises
    ------
    MeshError
        The file is missing, empty, or a line is not a non-negative integer
        (the message gives the line number).
    """
    path = Path(path)
    if path.is_dir():
        raise errors.MeshError(f"cannot read landmarks {path}: it is a folder, not "
                               "a file")
    if not path.is_file():
        raise errors.MeshError(f"cannot read landmarks {path}: no such file")
    try:
        text = path.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise errors.MeshError(f"cannot read landmarks {path}: not a text file "
                               f"({exc})") from None
    out = []
    for no, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        try:
            v = int(s)
        except ValueError:
            raise errors.MeshError(
                f"landmarks {path}, line {no}: expected one vertex index, found "
                f"{s[:40]!r}"
            ) from None
        if v < 0:
            raise errors.MeshError(
                f"landmarks {path}, line {no}: vertex index {v} is negative"
            )
        if v >= 2**63:
            raise errors.MeshError(
                f"landmarks {path}, line {no}: vertex index {s[:40]} is past any "
                "vertex list (larger than 2**63 - 1)"
            )
        out.append(v)
    if not out:
        raise errors.MeshError(f"landmarks {path}: the file lists no vertex")
    return np.asarray(out, dtype=np.int64)
