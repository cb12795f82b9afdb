"""Morphing between two genus-0 meshes along the paths of a correspondence.

:func:`morph_frames` interpolates linearly between A and the points of B that
correspond to A's vertices (frames with A's connectivity), or between the
pull-backs of one common sphere triangulation through both aligned maps
(frames with that connectivity, :func:`common_triangulation`).  :class:`Morph`
writes the frames as PLY files and an animated GIF rendered off screen with
pyvista, each frame scaled to the same size.

Why the common triangulation holds every vertex of both meshes: a spherical
map shrinks long protrusions (a cow's head and horns, an animal's legs) to
tiny patches of the sphere (by factors of 1e-4 on a conformal map), so an
icosphere alone, which samples the sphere evenly, puts few or no points there
and the pulled-back frame loses the head.  With both meshes' vertices in it,
each end passes through every vertex of its mesh.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..mesh import errors
from ..sphere.pull_back import pull_back

__all__ = ["Morph", "morph_frames", "common_triangulation", "normalized_frames"]

CONNECTIVITIES = ("source", "common")


def _vf(mesh, name):
    """(V, F) arrays of a SphericalMap or a (V, F[, S]) sequence."""
    from ..maps.result import SphericalMap

    if isinstance(mesh, SphericalMap):
        return mesh.V, mesh.F
    if isinstance(mesh, (tuple, list)) and len(mesh) in (2, 3):
        from ..mesh.validate import check_arrays

        return check_arrays(mesh[0], mesh[1])
    raise errors.ArrayShapeError(
        f"mesh {name} must be a SphericalMap or a (V, F) pair, found "
        f"{type(mesh).__name__}"
    )


@dataclass
class Morph:
    """Frames of a morph from A to B.

    Attributes
    ----------
    frames : (k, n, 3) numpy float64 array
        Vertex positions of each frame.
    F : (m, 3) numpy int64 array
        Faces shared by all frames.
    t : (k,) numpy float64 array
        Interpolation parameter of each frame, from 0 (A) to 1 (B).
    connectivity : str
        ``"source"`` (A's faces) or ``"common"`` (a triangulation of the
        sphere through both maps' vertices, pulled back through both).
    report : dict
        Frame count, vertices, faces, and for ``"common"`` the icosphere
        level that fills it in.
    """

    frames: np.ndarray
    F: np.ndarray
    t: np.ndarray
    connectivity: str
    report: dict = field(default_factory=dict)

    def save_ply(self, folder, *, stem="frame"):
        """Write ``folder/stem_000.ply`` ... one binary PLY per frame.

        Returns the list of paths.  The folder is created if missing.
        """
        from ..mesh.io import write_mesh

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        width = max(3, len(str(len(self.frames) - 1)))
        paths = []
        for i, X in enumerate(self.frames):
            p = folder / f"{stem}_{i:0{width}d}.ply"
            write_mesh(p, X, self.F)
            paths.append(p)
        return paths

    def save_gif(self, path, *, window_size=(480, 480), duration=0.08, loop=True,
                 scalars=None, color="#d9c7a0", cmap=None, show_edges=False):
        """Render the frames off screen with pyvista and write an animated GIF.

        Each frame is drawn centred on its centroid and scaled to the same
        size (root-mean-square distance of its vertices from the centroid),
        so a small shape and a large one both fill the picture and the
        animation shows the change of shape, not of size (the PLY frames of
        :meth:`save_ply` keep the true positions).  The camera is fixed
        (isometric direction, distance fitted to the bounding sphere of all
        normalised frames) so every frame is seen from the same place.
        Frames are rendered off screen
        (:func:`spherical.mesh.render.offscreen_plotter`) and written with
        Pillow (a dependency of the project), which ``Plotter.open_gif``
        would need ``imageio`` for.

        Parameters
        ----------
        path : str or os.PathLike
            Output ``.gif``.
        window_size : (int, int), default: (480, 480)
        duration : float, default: 0.08
            Seconds per frame.
        loop : bool, default: True
            Play back and forth forever (A to B to A).
        scalars : (n, 3) or (n,) array_like, optional
            Per-vertex colours (RGB in [0, 1]) or values, the same in every
            frame.
        color : str, default: "#d9c7a0"
            Surface colour without ``scalars``.
        cmap : str, optional
            Colour map for scalar values.
        show_edges : bool, default: False

        Returns
        -------
        path : pathlib.Path
        """
        from PIL import Image

        from ..mesh.convert import to_polydata
        from ..mesh.io import atomic_output
        from ..mesh.render import offscreen_plotter

        path = Path(path)
        if path.suffix.lower() != ".gif":
            raise errors.MeshError(f"GIF output {path} must end in .gif")
        frames = normalized_frames(self.frames)
        lo = frames.reshape(-1, 3).min(axis=0)
        hi = frames.reshape(-1, 3).max(axis=0)
        mesh = to_polydata(frames[0], self.F)
        kw = {}
        if scalars is not None:
            sc = np.asarray(scalars, dtype=np.float64)
            if sc.ndim == 2:
                mesh.point_data["rgb"] = (np.clip(sc, 0, 1) * 255).astype(np.uint8)
                kw = {"scalars": "rgb", "rgb": True}
            else:
                mesh.point_data["value"] = sc
                kw = {"scalars": "value", "cmap": cmap, "show_scalar_bar": False}
        else:
            kw = {"color": color}
        plotter = offscreen_plotter(window_size=list(window_size))
        plotter.add_mesh(mesh, smooth_shading=True, show_edges=show_edges, **kw)
        # one camera for all frames: isometric direction, distance fitted to
        # the bounding sphere of every frame (set explicitly, so pyvista does
        # not refit it to the first frame)
        centre = 0.5 * (lo + hi)
        radius = 0.5 * float(np.linalg.norm(hi - lo)) or 1.0
        view_angle = 30.0
        dist = 1.1 * radius / np.sin(np.radians(view_angle / 2))
        direction = np.array([1.0, 1.0, 1.0]) / np.sqrt(3.0)
        plotter.camera_position = [tuple(centre + dist * direction), tuple(centre),
                                   (0.0, 1.0, 0.0)]
        plotter.camera.view_angle = view_angle
        plotter.camera.clipping_range = (max(dist - 2 * radius, 1e-3 * dist),
                                         dist + 2 * radius)
        images = []
        try:
            for X in frames:
                mesh.points = X
                plotter.render()
                images.append(Image.fromarray(plotter.screenshot(return_img=True)))
        finally:
            plotter.close()
        if loop and len(images) > 2:
            images = images + images[-2:0:-1]
        with atomic_output(path) as tmp:
            images[0].save(tmp, format="GIF", save_all=True,
                           append_images=images[1:],
                           duration=int(round(1000 * duration)), loop=0)
        return path


def normalized_frames(frames):
    """Frames centred on their centroids and scaled to unit RMS radius.

    Parameters
    ----------
    frames : (k, n, 3) array_like of float

    Returns
    -------
    (k, n, 3) numpy float64 array
        ``(X - mean(X)) / sqrt(mean |X - mean(X)|^2)`` for each frame ``X``
        (a frame of one point, or of coincident points, is only centred).
    """
    X = np.asarray(frames, dtype=np.float64)
    X = X - X.mean(axis=1, keepdims=True)
    rms = np.sqrt((X ** 2).sum(axis=2).mean(axis=1))
    return X / np.where(rms > 0, rms, 1.0)[:, None, None]


def common_triangulation(S_a, S_b, level=4, *, tol=1e-10):
    """One triangulation of the sphere through both maps' vertices.

    The spherical Delaunay triangulation (the convex hull) of the points of
    A's aligned map, of B's map and of an icosphere of ``level``
    subdivisions, points closer than ``tol`` (radians) taken as one.

    Parameters
    ----------
    S_a, S_b : (nA, 3), (nB, 3) array_like of float
        Unit vectors: A's map aligned to B's, and B's map.
    level : int, default: 4
        Icosphere subdivisions (4: 2,562 points) that fill in where neither
        map has vertices; ``None`` or ``-1``: none.
    tol : float, default: 1e-10

    Returns
    -------
    Q : (q, 3) numpy float64 array
        The points (A's first, in order, then those of B and of the
        icosphere that are not already there).
    F : (f, 3) numpy int64 array
        Faces wound outward (counter-clockwise seen from outside).
    index_a, index_b : (nA,), (nB,) numpy int64 arrays
        The point of ``Q`` each vertex of A and of B is.

    Examples
    --------
    >>> from spherical.mesh.icosphere import icosphere
    >>> S, _ = icosphere(1)
    >>> Q, F, ia, ib = common_triangulation(S, S, None)
    >>> len(Q), len(F), bool((ia == ib).all())
    (42, 80, True)
    """
    from scipy.spatial import ConvexHull, cKDTree

    if level is not None and (isinstance(level, bool) or not isinstance(
            level, (int, np.integer)) or level < -1):
        raise errors.MeshError(
            f"level must be an integer >= -1 (icosphere subdivisions that fill "
            f"in the common triangulation; -1: none), found {level!r}")
    S_a = np.asarray(S_a, dtype=np.float64)
    S_b = np.asarray(S_b, dtype=np.float64)
    parts = [S_a, S_b]
    if level is not None and level >= 0:
        from ..mesh.icosphere import icosphere

        parts.append(icosphere(level)[0])
    P = np.concatenate(parts)
    # keep the first of every group of points within tol (A before B before
    # the icosphere): a point's representative is the lowest index near it
    rep = np.arange(len(P))
    for i, j in sorted(cKDTree(P).query_pairs(tol)):
        rep[j] = min(rep[j], rep[i])
    while True:  # chains of near points: follow to the root
        nxt = rep[rep]
        if np.array_equal(nxt, rep):
            break
        rep = nxt
    keep = np.flatnonzero(rep == np.arange(len(P)))
    new = np.full(len(P), -1, dtype=np.int64)
    new[keep] = np.arange(len(keep))
    index = new[rep]
    Q = P[keep]
    F = ConvexHull(Q).simplices.astype(np.int64)
    a, b, c = Q[F[:, 0]], Q[F[:, 1]], Q[F[:, 2]]
    inward = np.einsum("ij,ij->i", a, np.cross(b - a, c - a)) < 0
    F[inward] = F[inward][:, ::-1]
    return Q, F, index[:len(S_a)], index[len(S_a):len(S_a) + len(S_b)]


def morph_frames(A, B, corr, n_frames, *, connectivity="source", level=4):
    """Frames of a morph from A to B by linear vertex paths.

    Parameters
    ----------
    A, B : SphericalMap or (V, F) pair
        The meshes that ``corr`` relates (the same vertex counts).
    corr : Correspondence
        From :func:`spherical.pairs.correspond.correspond` (A to B).
    n_frames : int
        Number of frames, ``>= 2`` (the first is A, the last B).
    connectivity : {"source", "common"}, default: "source"
        ``"source"``: frames have A's faces; vertex ``i`` moves on a straight
        line from ``A.V[i]`` to ``corr.points[i]`` on B (the last frame is B
        resampled at A's vertices, so it is B only up to that resolution).
        ``"common"``: one triangulation of the sphere through every vertex
        of A's aligned map and of B's map, filled in with an icosphere of
        ``level`` subdivisions (:func:`common_triangulation`), is pulled back
        through both maps; its vertices move on straight lines between the
        two pull-backs.  Both ends are exact at the vertices: the first
        frame passes through every vertex of A (at exactly its position) and
        the last through every vertex of B, the other points of each lie on
        that surface, so no feature of either is lost.  The faces are the
        common triangulation's, not A's or B's: each end is its surface
        re-triangulated through (at least) all its own vertices.
    level : int, default: 4
        Icosphere subdivisions for ``"common"`` (4: 2,562 points; ``-1``:
        none, only the two meshes' vertices).

    Returns
    -------
    Morph

    Raises
    ------
    MeshError
        ``n_frames`` below 2, unknown ``connectivity``, a bad ``level``, or
        meshes that do not match ``corr``.

    Notes
    -----
    Vertex paths between overlaid spherical parameterizations: Kent, Carlson
    and Parent, "Shape transformation for polyhedral objects", SIGGRAPH 1992;
    Alexa, "Recent advances in mesh morphing", Computer Graphics Forum 21(2),
    2002.  Straight-line paths may self-intersect midway for very different
    shapes.

    Examples
    --------
    >>> import numpy as np
    >>> from spherical.mesh.icosphere import icosphere
    >>> from spherical.pairs.correspond import correspond
    >>> V, F = icosphere(2)
    >>> c = correspond((V, F, V), (2 * V, F, V), align="none")
    >>> m = morph_frames((V, F), (2 * V, F), c, 3)
    >>> m.frames.shape, bool(np.allclose(m.frames[1], 1.5 * V))
    ((3, 162, 3), True)
    """
    if (isinstance(n_frames, bool) or not isinstance(n_frames, (int, np.integer))
            or n_frames < 2):
        raise errors.MeshError(
            f"n_frames must be an integer >= 2 (first frame A, last B), found "
            f"{n_frames!r}"
        )
    if connectivity not in CONNECTIVITIES:
        raise errors.MeshError(
            f"connectivity must be one of {', '.join(CONNECTIVITIES)}, found "
            f"{connectivity!r}"
        )
    VA, FA = _vf(A, "A")
    VB, FB = _vf(B, "B")
    if len(VA) != len(corr.S_a) or len(VB) != len(corr.S_b):
        raise errors.ArrayShapeError(
            f"the meshes do not match the correspondence: A has {len(VA)} and B "
            f"{len(VB)} vertices, the correspondence was made for "
            f"{len(corr.S_a)} and {len(corr.S_b)}"
        )
    t = np.linspace(0.0, 1.0, int(n_frames))
    report = {"frames": int(n_frames), "connectivity": connectivity}
    if connectivity == "source":
        P0, P1, F = VA, corr.points, FA
    else:
        Q, F, ia, ib = common_triangulation(corr.S_a, corr.S_b, level)
        P0 = pull_back(VA, FA, corr.S_a, Q, orientation=corr.orientation_a).points
        P1 = pull_back(VB, FB, corr.S_b, Q, orientation=corr.orientation_b).points
        P0[ia] = VA  # the ends are exact at the vertices
        P1[ib] = VB
        report["level"] = int(level)
    frames = (1.0 - t)[:, None, None] * P0[None] + t[:, None, None] * P1[None]
    report.update(vertices=int(frames.shape[1]), faces=int(len(F)))
    return Morph(frames=frames, F=np.asarray(F, dtype=np.int64), t=t,
                 connectivity=connectivity, report=report)

