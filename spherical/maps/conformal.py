"""Nearly conformal sphere map: harmonic map through one triangle, refined at the pole.

:func:`conformal_map` follows the two steps of Choi, Lam and Lui's FLASH
("FLASH: Fast landmark aligned spherical harmonic parameterization for genus-0
closed brain surfaces", SIAM J. Imaging Sciences 2015): a harmonic
(cotangent-weight) map of the mesh minus one face onto a triangle similar to
that face, lifted by inverse stereographic projection, then a second harmonic
solve of the region around the removed face in the stereographic chart
centred on it, where that region is well resolved.  The result is
Möbius-centred with 3D areas as masses.

Cotangent weights can be negative, so unlike the convex-combination map of
:mod:`spherical.maps.tutte` this map is not an embedding by construction.  It is
therefore checked face by face (:func:`spherical.sphere.metrics.flipped_faces`,
:func:`spherical.sphere.metrics.collapsed_faces`); bad faces are first re-solved
locally with convex weights, and if any remain the method falls back to the
convex-weight Tutte map, then to the coarse-to-fine progressive map, and says
so in its result.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..mesh import errors
from ..mesh.disc import solve_disc
from ..mesh.geometry import vertex_areas
from ..mesh.validate import prepare
from ..mesh.weights import cotangent_weights, mean_value_weights
from ..sphere.metrics import collapsed_faces, flipped_faces
from ..sphere.mobius import MobiusInfo, mobius_center, stereographic_lift
from .repair import repair_map, resolve_cap
from .result import Details, finish
from .tutte import choose_face

__all__ = ["conformal_map", "ConformalDetails", "CAP_ANGLES"]

#: Angular radii (degrees) of the caps around the removed face tried by the
#: second (south-pole) step, largest first.
CAP_ANGLES = (150.0, 120.0, 90.0, 60.0, 30.0)


@dataclass
class ConformalDetails(Details):
    """What :func:`conformal_map` did (``SphericalMap.details``).

    Attributes
    ----------
    face : int
        The removed face (index into ``F``).
    cap_angle : float or None
        Angular radius (degrees) of the cap re-solved by the second step, or
        None when no cap re-solve improved the map.
    south_pass : bool
        True when the second pass (the region around the opposite pole) was
        re-solved and kept.
    first_flipped : int
        Flipped faces of the harmonic map before the second step.
    repaired : int
        Bad faces removed by the local convex-weight repair.
    mobius : MobiusInfo or None
        What the Möbius normalisation did.
    residual : float
        Largest residual of the planar solve (relative to the triangle).
    """

    face: int
    cap_angle: float | None = None
    south_pass: bool = False
    first_flipped: int = 0
    repaired: int = 0
    mobius: MobiusInfo | None = None
    residual: float = 0.0


def conformal_map(V, F=None, *, face=None, normalize=True, refine=3,
                  cap_angles=CAP_ANGLES, passes=2, fallback=True):
    """Map a closed genus-0 mesh to the unit sphere, nearly conformally.

    Parameters
    ----------
    V : (n, 3) array_like of float, or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None).
    F : (m, 3) array_like of int
        Faces of a closed, manifold, genus-0 mesh (outward or inward wound).
    face : int, optional
        The face to remove.  Default: :func:`spherical.maps.tutte.choose_face`.
    normalize : bool, default: True
        Möbius-centre the result (3D vertex areas as masses).
    refine : int, default: 3
        Iterative-refinement steps of the planar solve.
    cap_angles : sequence of float, default: CAP_ANGLES
        Angular radii (degrees, in (0, 180)) of the caps around the removed
        face tried by the second step; the first that leaves no bad face and
        lowers the conformal distortion of the cap is kept.
    passes : {1, 2}, default: 2
        Cap re-solves: 1 re-solves the cap around the removed face; 2 then
        also re-solves the rest of the sphere (the region around the opposite
        pole) with the cap fixed, which costs one more sparse factorisation.
    fallback : bool, default: True
        When the refined map has a flipped or collapsed face, return the
        convex-weight Tutte map instead (and the progressive map if that is
        not bijective either), as :data:`spherical.maps.policy.POLICY` says.
        With ``False`` the refined map is returned as it is, with its counts.

    Returns
    -------
    SphericalMap
        Unit vectors ``.S``; its ``method`` says whether a fallback was used,
        its ``attempts`` what each step found; :class:`ConformalDetails`
        when the conformal map itself was kept.

    Raises
    ------
    MeshError
        The mesh is not a valid closed genus-0 mesh, ``face`` is not a face
        index, ``cap_angles`` is not a sequence of angles in (0, 180),
        ``passes`` is not 1 or 2, or a
        face has zero area (its cotangent weights are undefined).
    MethodError
        The sparse factorisation failed.

    Notes
    -----
    Step 1 (Choi, Lam and Lui, FLASH, SIAM J. Imaging Sci. 2015, and
    Angenent et al., "On the Laplace-Beltrami operator and brain surface
    flattening", IEEE TMI 1999): the face chosen by
    :func:`spherical.maps.tutte.choose_face` is removed, its vertices are fixed at
    a triangle similar to it, and the open disc is mapped by the harmonic map
    of the cotangent Laplacian (Pinkall and Polthier 1993), one sparse LU
    factorisation for both coordinates, refined by residual correction.  The
    plane is scaled so that half of the 3D area lies inside the unit circle
    and lifted by inverse stereographic projection; the removed face lands
    around the north pole.

    Step 2: near the removed face the first map is poor (its three corners are
    singular points of a harmonic map onto a triangle), but the rest of the
    sphere is accurate.  The cap of the sphere around the removed face is
    projected to the plane stereographically from the opposite pole, where it
    is well resolved, and its interior vertices are solved again by the
    cotangent Laplacian with the vertices around the cap fixed (FLASH
    recomputes the same region with a quasi-conformal solve).  Several cap
    sizes are tried, largest first; the first whose re-solve lowers the cap's
    conformal distortion and flips none of its faces is kept.  With
    ``passes=2`` the region outside the cap is then solved again the same way
    in the chart centred on the opposite pole, with the (now accurate) cap
    fixed: one step of the alternating Schwarz method, kept if it lowers the
    distortion there.  On a smooth, finely sampled head (134k vertices) the
    two passes give 1.00008 where one gives 1.00075 and the first map alone
    1.016.

    The map is then Möbius-centred (Baden, Crane and Kazhdan, "Möbius
    registration", SGP 2018), a conformal bijection of the sphere.

    Check and fallback: faces that come out flipped or collapsed are re-solved
    locally with (positive) mean-value weights in a gnomonic chart (as the
    repair of :func:`spherical.tutte_map`).  If any bad face remains and
    ``fallback`` is True, the convex-weight Tutte map is returned instead,
    and if that is not bijective, the progressive map
    (:func:`spherical.progressive_map`, bijective by construction); the
    result's ``method`` and ``warnings`` say which.  Flips are counted with
    :func:`spherical.sphere.metrics.flipped_faces`, never with the cancellation-prone
    ``a . (b x c)``.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> ico = trimesh.creation.icosphere(2)
    >>> r = conformal_map(ico.vertices, ico.faces)
    >>> r.method, r.flipped, r.collapsed
    ('conformal', 0, 0)
    >>> bool(np.allclose(np.linalg.norm(r.S, axis=1), 1))
    True
    """
    t0 = time.perf_counter()
    check = prepare(V, F)
    options = dict(face=face, normalize=normalize, refine=refine,
                   cap_angles=cap_angles, passes=passes)
    if fallback:
        from .policy import run

        return run("conformal", check, options, started=t0)
    V = check.V
    F = check.F_outward
    f = choose_face(check) if face is None else _check_face(face, len(F))
    angles = _check_angles(cap_angles)
    if isinstance(passes, (bool, np.bool_)) or passes not in (1, 2):
        raise errors.MeshError(f"passes must be 1 or 2, found {passes!r}")
    mass = vertex_areas(V, F, check.double_areas)
    W = cotangent_weights(V, F)
    S, res, first, chosen, south = _harmonic(V, F, f, mass, refine=refine, W=W,
                                             cap_angles=angles, passes=int(passes))
    info = None
    m = mass / mass.sum()
    if normalize:
        S, info = mobius_center(S, m)
    n_bad = len(flipped_faces(S, F)) + len(collapsed_faces(S, F))
    repaired = 0
    if n_bad:
        S2, _ = repair_map(S, F, mean_value_weights(V, F))
        n_bad2 = len(flipped_faces(S2, F)) + len(collapsed_faces(S2, F))
        if n_bad2 < n_bad:
            S, repaired = S2, n_bad - n_bad2
            if normalize:
                # the repair moved the centre a little: centre again if that
                # keeps the repaired map as good as it is
                S3, again = mobius_center(S, m)
                if len(flipped_faces(S3, F)) + len(collapsed_faces(S3, F)) <= n_bad2:
                    S = S3
                    info = MobiusInfo(iterations=info.iterations + again.iterations,
                                      center_norm=again.center_norm,
                                      initial_center_norm=info.initial_center_norm)
                else:
                    info = MobiusInfo(
                        iterations=info.iterations,
                        center_norm=float(np.linalg.norm(m @ S)),
                        initial_center_norm=info.initial_center_norm)
    details = ConformalDetails(
        face=int(f), cap_angle=chosen, south_pass=bool(south),
        first_flipped=int(first), repaired=int(repaired), mobius=info,
        residual=float(res))
    return finish(check, S, method="conformal", details=details, started=t0,
                  options=options)


def _check_face(face, m):
    if isinstance(face, (bool, np.bool_)) or not isinstance(face, (int, np.integer)):
        raise errors.MeshError(f"face must be an integer face index, found {face!r}")
    f = int(face)
    if not 0 <= f < m:
        raise errors.MeshError(
            f"face {f} is out of range: the mesh has {m} faces (0..{m - 1})"
        )
    return f


def _check_angles(cap_angles):
    try:
        ang = np.asarray(cap_angles, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        ang = None
    if ang is None or not np.all(np.isfinite(ang)) or np.any((ang <= 0) | (ang >= 180)):
        raise errors.MeshError(
            "cap_angles must be a sequence of angles in degrees strictly between 0 "
            f"and 180, found {cap_angles!r}"
        )
    return [float(a) for a in ang]


def _cap_conformal(V, F, S, faces):
    """Area-weighted mean conformal distortion of ``faces`` (chordal map)."""
    from ..sphere.metrics import distortion

    d = distortion(V, F[faces], S)
    ok = d.valid
    if not ok.any() or d.flipped.any():
        return np.inf
    w = d.area3d[ok]
    return float(np.dot(w, d.conformal[ok]) / w.sum())


def _harmonic(V, F, f, mass, *, refine, W, cap_angles, passes=2):
    """Steps 1 and 2 on outward faces.

    Returns ``(S, residual, first_flipped, cap_angle, south)``.
    """
    a, b, c = (int(i) for i in F[f])
    # the open disc's boundary runs a -> c -> b; counter-clockwise corners
    ang = np.pi / 2 + 2.0 * np.pi * np.arange(3) / 3.0
    corner = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    sol = solve_disc(W, np.array([a, c, b]), corner, mass, refine=refine,
                     step="conformal_map", symmetric=True)
    res = sol.residual
    S = stereographic_lift(sol.D, mass)
    del sol
    first = len(flipped_faces(S, F))
    # step 2: the cap around the removed face, in the chart centred on it
    p = S[F[f]].sum(axis=0)
    p = p / np.linalg.norm(p)
    A = sp.csr_matrix((np.ones(W.nnz), W.indices, W.indptr), shape=W.shape)
    A = ((A + A.T) > 0).astype(np.float64).tocsr()
    VF = sp.csr_matrix((np.ones(F.size), (F.ravel(), np.repeat(np.arange(len(F)), 3))),
                       shape=(len(V), len(F)))

    def better(S2, R):
        touched = np.unique(VF[R].indices)
        if len(collapsed_faces(S2, F[touched])) > len(collapsed_faces(S, F[touched])):
            return False
        return _cap_conformal(V, F, S2, touched) < _cap_conformal(V, F, S, touched)

    for deg in cap_angles:
        out = resolve_cap(S, W, A, p, np.radians(deg), [a])
        if out is None or not better(*out):
            continue
        S = out[0]
        south = False
        if passes > 1:
            # the region left out of the cap (around the opposite pole), solved
            # again with the vertices around it fixed (alternating, as in
            # Schwarz's method)
            out = resolve_cap(S, W, A, -p, np.radians(deg), [int(np.argmin(S @ p))])
            if out is not None and better(*out):
                S, south = out[0], True
        return S, res, first, deg, south
    return S, res, first, None, False
