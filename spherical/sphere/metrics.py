"""Distortion, flips and overlap of a spherical map.

One module, one set of definitions, used by every method report, test and
benchmark of the toolkit.  A spherical map is ``S`` (n, 3), one point (a unit
vector) per vertex of the mesh ``(V, F)``; each face is mapped affinely onto its
*chordal* triangle, the flat triangle through its three sphere points.

Definitions (per face, ``m`` faces)
-----------------------------------
Jacobian
    ``J`` is the 2x2 matrix of the affine map from the 3D triangle to the
    chordal triangle, written in orthonormal frames of the two planes: the
    source frame has the normal of the face winding times ``orientation``
    (+1 for outward-wound meshes, -1 for inward-wound ones), the target frame
    the normal of the chordal plane that points away from the origin (the
    side of the outward radial direction ``a + b + c``).  Both frames take the
    first edge (vertex 0 to vertex 1) as x axis, so ``J`` is upper triangular.
    ``s1 >= s2 >= 0`` are its singular values; ``det J < 0`` exactly for a
    flipped face.
flipped
    ``orientation * det[a, b, c] <= 0`` for the sphere points ``a, b, c`` of the
    face (computed as ``a . ((b - a) x (c - a))``, the same number, with less
    cancellation).  Independent of ``V``.
collapsed
    chordal area ``<= tol * 4 pi / m`` (or, in :func:`collapsed_faces` only, a
    non-finite sphere point).
area normalisation
    ``scale = sqrt(sum A_sphere / sum A_3d)`` (chordal areas, all faces); the
    area-normalised Jacobian is ``J / scale``, i.e. the 3D mesh is scaled to
    the total chordal area.  ``s1``, ``s2`` and ``det`` of :class:`Distortion`
    are those of the normalised Jacobian.
conformal
    ``0.5 (s1/s2 + s2/s1)`` (>= 1, = 1 for a similarity; scale free).
log_area_ratio
    ``log((A_sphere / sum A_sphere) / (A_3d / sum A_3d)) = log |det J / scale^2|``.
area_symmetric
    ``0.5 (|det| + 1/|det|)`` of the normalised Jacobian (Fu, Liu and Guo 2015),
    ``= cosh(log_area_ratio)``.
isometric
    ``max(s1, 1/s2)`` of the normalised Jacobian (>= 1, = 1 for an isometry up
    to the global scale).
stretch (Sander, Snyder, Gortler and Hoppe 2001)
    Sander's stretch is the stretch of the map from the parameter domain (the
    chordal triangle) to the surface, whose singular values are
    ``Gamma = 1/s2`` and ``gamma = 1/s1`` of the normalised Jacobian.  Per face
    ``stretch_l2 = sqrt((Gamma^2 + gamma^2) / 2)`` and
    ``stretch_linf = Gamma``.  The mesh value is
    ``L2 = sqrt(sum A_sphere (Gamma^2 + gamma^2) / 2 / sum A_sphere)``; because the
    Jacobian is area-normalised, this is Sander's normalised stretch, ``>= 1``
    with equality iff the map is an isometry up to a global scale.
solid angle (Van Oosterom and Strackee 1983)
    signed solid angle ``Omega`` of the spherical triangle of each face,
    ``tan(Omega / 2) = det[a, b, c] / (|a||b||c| + (a.b)|c| + (a.c)|b| + (b.c)|a|)``.
    ``degree = orientation * sum Omega / (4 pi)`` (1 for a bijection) and
    ``overlap = (sum |Omega| - 4 pi) / (4 pi)`` (0 for a bijection; for a map of
    degree 1 it is twice the solid angle of the flipped faces over 4 pi).

The sphere points are used as given (they are not renormalised).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mesh import errors
from ..mesh.errors import SHOW, first_indices
from ..mesh.geometry import cross, norms
from ..mesh.validate import MeshCheck, check_arrays, check_orientation

__all__ = [
    "Distortion",
    "triple_products",
    "collapsed_mask",
    "face_orientation",
    "face_jacobians",
    "singular_values",
    "flipped_faces",
    "collapsed_faces",
    "solid_angles",
    "distortion",
    "distortion_summary",
    "distortion_and_summary",
]

_FOUR_PI = 4.0 * np.pi


# --------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------




def _check_tol(tol):
    try:
        t = float(tol)
    except (TypeError, ValueError) as exc:
        raise errors.MeshError(
            f"tol must be a non-negative number, found {tol!r}"
        ) from exc
    if not np.isfinite(t) or t < 0:
        raise errors.MeshError(f"tol must be a non-negative number, found {tol!r}")
    return t


def _check_S_form(S, n=None):
    """Shape and dtype of ``S``; returns a float64 copy (finite or not)."""
    try:
        Sa = np.asarray(S)
    except Exception as exc:  # ragged lists and the like
        raise errors.ArrayShapeError(
            f"S must be an (n, 3) array of points: could not convert it ({exc})"
        ) from exc
    if Sa.dtype.kind not in "fiu" or Sa.dtype == bool:
        raise errors.ArrayShapeError(
            f"S must hold real numbers, found dtype {Sa.dtype}; pass an (n, 3) "
            "float64 array of unit vectors"
        )
    if Sa.ndim != 2 or Sa.shape[1] != 3:
        raise errors.ArrayShapeError(
            f"S must have shape (n, 3) (one unit vector per vertex), found "
            f"{Sa.shape}"
        )
    if n is not None and len(Sa) != n:
        raise errors.ArrayShapeError(
            f"S must have one point per vertex of V: V has {n} vertices, S has "
            f"{len(Sa)} rows"
        )
    return np.array(Sa, dtype=np.float64, order="C", copy=True)


def _check_S_finite(S):
    bad = np.flatnonzero(~np.isfinite(S).all(axis=1))
    if len(bad):
        raise errors.NonFiniteError(
            f"non-finite sphere points: {len(bad)} rows of S have NaN or "
            f"infinite coordinates, first at vertices {first_indices(bad)}; the "
            "spherical map is broken (check the method that produced it)",
            indices=bad[:SHOW],
        )


def _check_VFS(V, F, S):
    V, F = check_arrays(V, F)
    S = _check_S_form(S, len(V))
    _check_S_finite(S)
    return V, F, S


def _inputs(V, F, S, orientation):
    """Checked ``(V, F, S, orientation, double_areas)`` from arrays or a
    MeshCheck (whose arrays are checked already)."""
    if isinstance(V, MeshCheck):
        if F is not None:
            raise errors.ArrayShapeError(
                "a MeshCheck already holds its faces: pass it alone, without F")
        if S is None:
            raise errors.ArrayShapeError("S is missing: pass the spherical map S=")
        if orientation is not None and check_orientation(orientation) != V.orientation:
            raise errors.MeshError(
                f"orientation={orientation} contradicts the mesh's winding "
                f"({V.orientation}); leave it out")
        S = _check_S_form(S, len(V.V))
        _check_S_finite(S)
        return V.V, V.F, S, V.orientation, V.double_areas
    if F is None or S is None:
        raise errors.ArrayShapeError(
            "pass V, F and S (or a MeshCheck and S=)")
    orientation = 1 if orientation is None else check_orientation(orientation)
    V, F, S = _check_VFS(V, F, S)
    return V, F, S, orientation, None


def _check_SF(S, F, *, finite=True):
    S = _check_S_form(S)
    if finite:
        _check_S_finite(S)
        _, F = check_arrays(S, F)
    else:
        # check F against the number of sphere points; non-finite rows of S
        # are allowed here (they mark collapsed faces)
        _, F = check_arrays(np.where(np.isfinite(S), S, 0.0), F)
    return S, F


# --------------------------------------------------------------------------
# per-face geometry (no checks)
# --------------------------------------------------------------------------


def triple_products(S, F, corners=None):
    """``det[a, b, c]`` and ``(b - a) x (c - a)`` of every face.

    A building block on checked arrays (no input checks).

    Parameters
    ----------
    S : (n, 3) numpy float64 array
        Points (a spherical map).
    F : (m, 3) numpy int64 array
        Faces.
    corners : tuple of three (m, 3) arrays, optional
        ``(S[F[:, 0]], S[F[:, 1]], S[F[:, 2]])`` when the caller has gathered
        them already.

    Returns
    -------
    det : (m,) numpy float64 array
        ``a . ((b - a) x (c - a))``: the value of ``det[a, b, c]`` with less
        cancellation, so its sign is reliable down to faces a few units in
        the last place across.  This is the determinant every flip count of
        the toolkit uses.
    normals : (m, 3) numpy float64 array
        ``(b - a) x (c - a)``: twice the chordal area long.
    """
    a, b, c = (S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]) if corners is None else corners
    cr = cross(b - a, c - a)
    return np.einsum("ij,ij->i", a, cr), cr


def _upper_jacobians(V, F, S, orientation, c3=None):
    """Entries of the upper-triangular J = [[j11, j12], [0, j22]] and areas.

    Returns j11, j12, j22, A3 (3D areas), As (chordal areas), t (orientation
    times det[a, b, c]).
    """
    p0 = V[F[:, 0]]
    e1 = V[F[:, 1]] - p0
    e2 = V[F[:, 2]] - p0
    q0 = S[F[:, 0]]
    f1 = S[F[:, 1]] - q0
    f2 = S[F[:, 2]] - q0
    L1 = np.sqrt(np.einsum("ij,ij->i", e1, e1))
    M1 = np.sqrt(np.einsum("ij,ij->i", f1, f1))
    if c3 is None:
        c3 = norms(cross(e1, e2))  # 2 * 3D area
    crs = cross(f1, f2)
    cs = norms(crs)  # 2 * chordal area
    t = orientation * np.einsum("ij,ij->i", q0, crs)
    with np.errstate(divide="ignore", invalid="ignore"):
        # source frame: x along e1, normal = orientation * winding normal
        p12 = np.einsum("ij,ij->i", e1, e2) / L1
        p22 = orientation * c3 / L1
        # target frame: x along f1, normal pointing away from the origin; the
        # second coordinate is signed so that det J > 0 iff t > 0
        q12 = np.einsum("ij,ij->i", f1, f2) / M1
        q22 = orientation * np.where(t > 0, 1.0, -1.0) * cs / M1
        j11 = M1 / L1
        j12 = (q12 - j11 * p12) / p22
        j22 = q22 / p22
    return j11, j12, j22, 0.5 * c3, 0.5 * cs, t


def _svd_upper(j11, j12, j22):
    """Closed-form singular values and determinant of [[j11, j12], [0, j22]]."""
    E = 0.5 * (j11 + j22)
    Fm = 0.5 * (j11 - j22)
    G = 0.5 * j12
    det = j11 * j22
    with np.errstate(invalid="ignore", divide="ignore"):
        s1 = np.hypot(E, G) + np.hypot(Fm, G)
        s2 = np.where(s1 > 0, np.abs(det) / np.where(s1 > 0, s1, 1.0), 0.0)
    return s1, s2, det


# --------------------------------------------------------------------------
# public functions
# --------------------------------------------------------------------------


def face_jacobians(V, F, S, *, orientation=1):
    """Jacobian of the affine map from each 3D triangle to its chordal triangle.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions.
    F : (m, 3) array_like of int
        Triangles.
    S : (n, 3) array_like of float
        The spherical map: one unit vector per vertex.
    orientation : {1, -1}, default: 1
        +1 when ``F`` is wound counter-clockwise seen from outside, -1 when it
        is wound inward (see :func:`spherical.validate_mesh`).

    Returns
    -------
    J : (m, 2, 2) numpy float64 array
        ``J[f]`` maps the 2D coordinates of face ``f`` (frame: x along the
        edge from vertex 0 to vertex 1, normal = winding normal times
        ``orientation``) to those of its chordal triangle (x along the same
        edge, normal pointing away from the origin).  Upper triangular;
        ``det J < 0`` exactly for flipped faces.  Not area-normalised.  A face
        of zero 3D area gives non-finite entries.

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError, NonFiniteError
        Bad ``V``, ``F`` or ``S`` (shape, count, index range, NaN or inf).
    MeshError
        ``orientation`` is not +1 or -1.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0., 0, 0], [2, 0, 0], [0, 1, 0]])
    >>> S = np.array([[0., 0, 1], [6, 0, 1], [0, 0.5, 1]])
    >>> face_jacobians(V, [[0, 1, 2]], S)[0]
    array([[3. , 0. ],
           [0. , 0.5]])
    """
    orientation = check_orientation(orientation)
    V, F, S = _check_VFS(V, F, S)
    j11, j12, j22, *_ = _upper_jacobians(V, F, S, orientation)
    J = np.zeros((len(F), 2, 2))
    J[:, 0, 0] = j11
    J[:, 0, 1] = j12
    J[:, 1, 1] = j22
    return J


def singular_values(V, F, S, *, orientation=1):
    """Singular values of the face Jacobians (closed form, not area-normalised).

    Parameters
    ----------
    V : (n, 3) array_like of float
    F : (m, 3) array_like of int
    S : (n, 3) array_like of float
    orientation : {1, -1}, default: 1

    Returns
    -------
    sigma : (m, 2) numpy float64 array
        ``s1 >= s2 >= 0`` of :func:`face_jacobians` per face.  The signed
        determinant is ``Distortion.det`` of :func:`distortion` (normalised).

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError, NonFiniteError, MeshError
        As :func:`face_jacobians`.

    Notes
    -----
    For ``J = [[a, b], [0, d]]``: ``s1 = hypot((a+d)/2, b/2) +
    hypot((a-d)/2, b/2)`` and ``s2 = |a d| / s1``, no iterative SVD.
    """
    orientation = check_orientation(orientation)
    V, F, S = _check_VFS(V, F, S)
    j11, j12, j22, *_ = _upper_jacobians(V, F, S, orientation)
    s1, s2, _ = _svd_upper(j11, j12, j22)
    return np.stack([s1, s2], axis=1)


def flipped_faces(S, F, *, orientation=1):
    """Faces whose orientation on the sphere disagrees with the mesh winding.

    Parameters
    ----------
    S : (n, 3) array_like of float
        Sphere points.  Rows with NaN or inf are allowed: their faces count as
        flipped (and as collapsed, see :func:`collapsed_faces`).
    F : (m, 3) array_like of int
    orientation : {1, -1}, default: 1

    Returns
    -------
    idx : (k,) numpy int64 array
        Faces with ``orientation * det[a, b, c] <= 0`` (or not finite), in
        increasing order.  A collapsed face with ``det = 0`` is also flipped.

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError
        Bad ``S`` or ``F``.
    MeshError
        ``orientation`` is not +1 or -1.

    Examples
    --------
    >>> import numpy as np
    >>> S = np.eye(3)
    >>> flipped_faces(S, [[0, 1, 2]]), flipped_faces(S, [[0, 2, 1]])
    (array([], dtype=int64), array([0]))
    """
    orientation = check_orientation(orientation)
    S, F = _check_SF(S, F, finite=False)
    with np.errstate(invalid="ignore"):
        t = orientation * triple_products(S, F)[0]
        return np.flatnonzero(~(t > 0)).astype(np.int64)


def collapsed_faces(S, F, *, tol=1e-12):
    """Faces whose chordal triangle has (almost) no area.

    Parameters
    ----------
    S : (n, 3) array_like of float
        Sphere points; rows with NaN or inf are allowed and collapse their
        faces.
    F : (m, 3) array_like of int
    tol : float, default: 1e-12
        A face is collapsed when its chordal area is ``<= tol * 4 pi / m``
        (``4 pi / m`` is the mean area of a face of an even map).

    Returns
    -------
    idx : (k,) numpy int64 array
        Collapsed faces, in increasing order.

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError
        Bad ``S`` or ``F``.
    MeshError
        ``tol`` is negative or not a number.
    """
    tol = _check_tol(tol)
    S, F = _check_SF(S, F, finite=False)
    return np.flatnonzero(collapsed_mask(S, F, tol)).astype(np.int64)


def collapsed_mask(S, F, tol=1e-12, double_areas=None):
    """True for each face whose chordal area is at most ``tol * 4 pi / m``.

    The building block of :func:`collapsed_faces`, on checked arrays (no
    input checks); NaN coordinates collapse their faces.

    Parameters
    ----------
    S : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array
    tol : float, default: 1e-12
    double_areas : (m,) numpy float64 array, optional
        ``|(b - a) x (c - a)|`` per face, when the caller has it.

    Returns
    -------
    mask : (m,) numpy bool array
    """
    cs = double_areas
    if cs is None:
        _, cr = triple_products(S, F)
        cs = np.linalg.norm(cr, axis=1)
    with np.errstate(invalid="ignore"):
        return ~(0.5 * cs > tol * _FOUR_PI / len(F))


def face_orientation(S, F):
    """Orientation determinant and smallest chordal height of every face.

    A building block on checked arrays (no input checks).

    Parameters
    ----------
    S : (n, 3) numpy float64 array
        Points on the sphere.
    F : (m, 3) numpy int64 array
        Faces.

    Returns
    -------
    det : (m,) numpy float64 array
        ``det[a, b, c]`` as :func:`triple_products` computes it; positive for
        a face wound counter-clockwise seen from outside.
    height : (m,) numpy float64 array
        Twice the chordal triangle's area divided by its longest edge (its
        smallest height); 0 when two points coincide.
    double_area : (m,) numpy float64 array
        Twice the chordal triangle's area.

    Notes
    -----
    For points that are close together, ``b - a`` is exact in floating
    point, so the sign of ``det`` is reliable down to faces a few units in
    the last place across; the textbook ``a . (b x c)`` loses it below about
    1e-16 of area.
    """
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]  # one gather of the corners
    det, n = triple_products(S, F, corners=(a, b, c))
    dbl = np.linalg.norm(n, axis=1)
    ab, ac, cb = b - a, c - a, c - b
    longest = np.sqrt(np.maximum(np.maximum(
        np.einsum("ij,ij->i", ab, ab), np.einsum("ij,ij->i", cb, cb)),
        np.einsum("ij,ij->i", ac, ac)))
    height = np.divide(dbl, longest, out=np.zeros_like(dbl), where=longest > 0)
    return det, height, dbl


def solid_angles(S, F):
    """Signed solid angle of the spherical triangle of each face.

    Parameters
    ----------
    S : (n, 3) array_like of float
        Sphere points (need not be unit: the solid angle is that of the cone
        from the origin over the triangle).
    F : (m, 3) array_like of int

    Returns
    -------
    omega : (m,) numpy float64 array
        In ``(-2 pi, 2 pi]``; positive when ``a, b, c`` turn counter-clockwise
        seen from outside.  For a closed mesh, ``sum(omega) / (4 pi)`` is the
        degree of the map (times the winding): 1 for an outward mesh mapped
        bijectively.

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError, NonFiniteError
        Bad ``S`` or ``F``.

    Notes
    -----
    Van Oosterom and Strackee (1983), "The solid angle of a plane triangle",
    IEEE Trans. Biomed. Eng. 30(2): ``tan(Omega/2) = det[a, b, c] /
    (|a||b||c| + (a.b)|c| + (a.c)|b| + (b.c)|a|)``, evaluated with ``arctan2``.

    Examples
    --------
    >>> import numpy as np
    >>> float(solid_angles(np.eye(3), [[0, 1, 2]])[0] / np.pi)  # one octant
    0.5
    """
    S, F = _check_SF(S, F, finite=True)
    return _solid_angles(S, F)


def _solid_angles(S, F, num=None):
    # by hand: igl.solid_angle takes one triangle per call (10 times slower
    # through a Python loop over the faces) for the same values
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    # each point's norm once (the same numbers as per corner)
    length = np.linalg.norm(S, axis=1)
    la, lb, lc = length[F[:, 0]], length[F[:, 1]], length[F[:, 2]]
    if num is None:
        num = triple_products(S, F)[0]
    den = (
        la * lb * lc
        + np.einsum("ij,ij->i", a, b) * lc
        + np.einsum("ij,ij->i", a, c) * lb
        + np.einsum("ij,ij->i", b, c) * la
    )
    return 2.0 * np.arctan2(num, den)


@dataclass
class Distortion:
    """Per-face distortion of a spherical map (see the module docstring).

    Attributes
    ----------
    area3d : (m,) float64
        Area of each 3D triangle (not normalised).
    area_sphere : (m,) float64
        Area of each chordal triangle.
    s1, s2 : (m,) float64
        Singular values ``s1 >= s2 >= 0`` of the area-normalised Jacobian.
    det : (m,) float64
        Signed determinant of the area-normalised Jacobian (< 0 on flipped
        faces).
    conformal : (m,) float64
        ``0.5 (s1/s2 + s2/s1)``.
    log_area_ratio : (m,) float64
        ``log`` of the normalised area ratio (``-inf`` on collapsed faces).
    area_symmetric : (m,) float64
        ``0.5 (|det| + 1/|det|)``.
    isometric : (m,) float64
        ``max(s1, 1/s2)``.
    stretch_l2, stretch_linf : (m,) float64
        Sander's per-face stretch ``sqrt((1/s1^2 + 1/s2^2)/2)`` and ``1/s2``.
    flipped : (m,) bool
        ``orientation * det[a, b, c] <= 0``.
    collapsed : (m,) bool
        Chordal area ``<= tol * 4 pi / m``.
    degenerate : (m,) bool
        3D area ``<= tol * (sum of 3D areas) / m`` (the Jacobian is undefined).
    scale : float
        ``sqrt(sum area_sphere / sum area3d)``: raw singular values are
        ``s * scale``.

    On collapsed or degenerate faces every distortion measure is ``inf``
    (``log_area_ratio`` is ``-inf`` when collapsed, ``+inf`` when only
    degenerate; ``s1``, ``s2``, ``det`` are left as computed, ``s2`` and
    ``det`` near 0 when collapsed, non-finite when degenerate);
    :attr:`valid` excludes them.
    """

    area3d: np.ndarray
    area_sphere: np.ndarray
    s1: np.ndarray
    s2: np.ndarray
    det: np.ndarray
    conformal: np.ndarray
    log_area_ratio: np.ndarray
    area_symmetric: np.ndarray
    isometric: np.ndarray
    stretch_l2: np.ndarray
    stretch_linf: np.ndarray
    flipped: np.ndarray
    collapsed: np.ndarray
    degenerate: np.ndarray
    scale: float

    @property
    def valid(self):
        """(m,) bool: faces neither collapsed on the sphere nor degenerate in 3D."""
        return ~(self.collapsed | self.degenerate)


def distortion(V, F=None, S=None, *, orientation=None, tol=1e-12):
    """Per-face distortion measures of a spherical map.

    Parameters
    ----------
    V : (n, 3) array_like of float or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None, the
        orientation is the mesh's and its face areas are reused).
    F : (m, 3) array_like of int
        Triangles.
    S : (n, 3) array_like of float
        The spherical map (unit vectors, finite).
    orientation : {1, -1}, optional
        Winding of ``F``: +1 outward (the default for arrays), -1 inward.
    tol : float, default: 1e-12
        Relative area below which a face counts as collapsed (chordal area
        ``<= tol * 4 pi / m``) or degenerate (3D area ``<= tol * mean 3D
        area``).

    Returns
    -------
    d : Distortion
        Per-face arrays; see :class:`Distortion` and the module docstring for
        the exact definitions.

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError, NonFiniteError
        Bad ``V``, ``F`` or ``S``.
    MeshError
        ``orientation`` is not +1 or -1, or ``tol`` is negative.

    Notes
    -----
    Area normalisation and the stretch follow Sander, Snyder, Gortler and
    Hoppe (2001), "Texture mapping progressive meshes", SIGGRAPH; the
    symmetric area measure follows Fu, Liu and Guo (2015), "Computing locally
    injective mappings by advanced MIPS", SIGGRAPH.

    Examples
    --------
    >>> import numpy as np
    >>> S = np.array([[1., 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0],
    ...               [0, 0, 1], [0, 0, -1]])
    >>> F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
    ...               [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    >>> d = distortion(3 * S, F, S)  # a scaled copy: isometric after scaling
    >>> bool(np.allclose(d.conformal, 1) and np.allclose(d.isometric, 1))
    True
    """
    V, F, S, orientation, dbl = _inputs(V, F, S, orientation)
    return _distortion(V, F, S, orientation, _check_tol(tol), dbl)[0]


def _distortion(V, F, S, orientation, tol, double_areas=None):
    """:func:`distortion` on checked arrays; also returns orientation * det[a, b, c]
    (``double_areas``: ``|(b - a) x (c - a)|`` of the 3D faces, if known)."""
    m = len(F)
    j11, j12, j22, A3, As, t = _upper_jacobians(V, F, S, orientation, double_areas)
    s1, s2, det = _svd_upper(j11, j12, j22)
    sum3, sums = float(A3.sum()), float(As.sum())
    collapsed = collapsed_mask(S, F, tol, 2.0 * As)
    degenerate = ~(A3 > tol * sum3 / m)
    bad = collapsed | degenerate
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        scale = float(np.sqrt(sums / sum3)) if sum3 > 0 else float("inf")
        s1 = s1 / scale
        s2 = s2 / scale
        det = det / (scale * scale)
        conformal = 0.5 * (s1 / s2 + s2 / s1)
        lar = np.log(As / sums) - np.log(A3 / sum3)
        area_sym = np.cosh(lar)
        isometric = np.maximum(s1, 1.0 / s2)
        G, g = 1.0 / s2, 1.0 / s1
        st_l2 = np.sqrt(0.5 * (G * G + g * g))
        st_linf = G
    inf = np.inf
    for arr in (conformal, area_sym, isometric, st_l2, st_linf):
        arr[bad] = inf
    lar[bad] = np.where(collapsed[bad], -inf, inf)
    return Distortion(
        area3d=A3,
        area_sphere=As,
        s1=s1,
        s2=s2,
        det=det,
        conformal=conformal,
        log_area_ratio=lar,
        area_symmetric=area_sym,
        isometric=isometric,
        stretch_l2=st_l2,
        stretch_linf=st_linf,
        flipped=~(t > 0),
        collapsed=collapsed,
        degenerate=degenerate,
        scale=scale,
    ), t


def _stats(x, w):
    """Area-weighted mean, max and (unweighted) 99th percentile, as floats."""
    if len(x) == 0:
        return {"mean": None, "max": None, "p99": None}
    return {
        "mean": float(np.dot(w, x) / w.sum()) if w.sum() > 0 else float(x.mean()),
        "max": float(x.max()),
        "p99": float(np.percentile(x, 99)),
    }


def distortion_summary(V, F=None, S=None, *, orientation=None, tol=1e-12):
    """Mesh-level distortion numbers of a spherical map, ready for JSON.

    Parameters
    ----------
    V : (n, 3) array_like of float or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None).
    F : (m, 3) array_like of int
    S : (n, 3) array_like of float
    orientation : {1, -1}, optional
        As in :func:`distortion`.
    tol : float, default: 1e-12
        As in :func:`distortion`.

    Returns
    -------
    summary : dict
        Plain Python ints, floats (and None when no face is valid):

        - ``n_faces``; ``flipped``, ``collapsed``, ``degenerate``: face counts
          (a collapsed face with ``det[a, b, c] = 0`` is also flipped);
        - ``degree`` = ``orientation * sum(solid angles) / (4 pi)`` (1 for a
          bijection) and ``overlap`` = ``(sum |solid angles| - 4 pi) / (4 pi)``
          (0 for a bijection), over all faces;
        - for ``conformal``, ``area_symmetric``, ``isometric`` and
          ``abs_log_area_ratio``: ``{"mean", "max", "p99"}``, the mean
          weighted by 3D area, the 99th percentile unweighted;
        - ``mean_abs_log_area_ratio`` (the same mean again) and
          ``max_area_ratio`` = ``exp(max |log_area_ratio|)``;
        - ``stretch_l2`` (Sander's mesh L2 stretch, weighted by chordal area)
          and ``stretch_linf`` (its maximum over faces).

        All distortion statistics are taken over the *valid* faces only:
        collapsed faces (chordal area ``<= tol * 4 pi / m``) and degenerate
        faces (zero 3D area), whose values are infinite, are left out and
        reported as counts.  Flipped faces are included, with ``|det|``.

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError, NonFiniteError, MeshError
        As :func:`distortion`.

    Examples
    --------
    >>> import numpy as np
    >>> S = np.array([[1., 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0],
    ...               [0, 0, 1], [0, 0, -1]])
    >>> F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
    ...               [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    >>> s = distortion_summary(S, F, S)
    >>> s["flipped"], s["degree"], s["conformal"]["max"]
    (0, 1.0, 1.0)
    """
    V, F, S, orientation, dbl = _inputs(V, F, S, orientation)
    return _distortion_summary(V, F, S, orientation, _check_tol(tol), dbl)[1]


def distortion_and_summary(V, F=None, S=None, *, orientation=None, tol=1e-12):
    """:func:`distortion` and :func:`distortion_summary` of one map, computed once.

    Parameters and errors as :func:`distortion_summary`.

    Returns
    -------
    d : Distortion
        The per-face measures.
    summary : dict
        The mesh-level numbers made from them.
    """
    V, F, S, orientation, dbl = _inputs(V, F, S, orientation)
    return _distortion_summary(V, F, S, orientation, _check_tol(tol), dbl)


def _distortion_summary(V, F, S, orientation, tol=1e-12, double_areas=None):
    """:func:`distortion_and_summary` on arrays already checked (float64 and
    int64, indices in range, finite); ``double_areas`` as in :func:`_distortion`."""
    d, t = _distortion(V, F, S, orientation, tol, double_areas)
    omega = _solid_angles(S, F, num=orientation * t)
    ok = d.valid
    w = d.area3d[ok]
    out = {
        "n_faces": int(len(F)),
        "flipped": int(d.flipped.sum()),
        "collapsed": int(d.collapsed.sum()),
        "degenerate": int(d.degenerate.sum()),
        "degree": float(orientation * omega.sum() / _FOUR_PI),
        "overlap": float((np.abs(omega).sum() - _FOUR_PI) / _FOUR_PI),
    }
    alar = np.abs(d.log_area_ratio[ok])
    out["conformal"] = _stats(d.conformal[ok], w)
    out["area_symmetric"] = _stats(d.area_symmetric[ok], w)
    out["isometric"] = _stats(d.isometric[ok], w)
    out["abs_log_area_ratio"] = _stats(alar, w)
    out["mean_abs_log_area_ratio"] = out["abs_log_area_ratio"]["mean"]
    out["max_area_ratio"] = float(np.exp(alar.max())) if len(alar) else None
    if ok.any():
        Ap = d.area_sphere[ok]
        l2sq = d.stretch_l2[ok] ** 2
        out["stretch_l2"] = float(np.sqrt(np.dot(Ap, l2sq) / Ap.sum()))
        out["stretch_linf"] = float(d.stretch_linf[ok].max())
    else:
        out["stretch_l2"] = None
        out["stretch_linf"] = None
    return d, out
