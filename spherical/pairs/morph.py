"""Morphing between two genus-0 meshes along the paths of a correspondence.

:func:`morph_frames` interpolates linearly between A and the points of B that
correspond to A's vertices (frames with A's connectivity), or between the
pull-backs of one common sphere triangulation through both aligned maps
(frames with that connectivity, exact at both ends up to the resolution of the
common mesh).  :class:`Morph` writes the frames as PLY files and an animated
GIF rendered off screen with pyvista.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..mesh import errors
from ..sphere.pull_back import pull_back

__all__ = ["Morph", "morph_frames"]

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
        ``"source"`` (A's faces) or ``"common"`` (an icosphere pulled back).
    report : dict
        Frame count, vertices, faces, and for ``"common"`` the icosphere
        level.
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

        The camera is fixed (isometric direction, distance fitted to the
        bounding sphere of all frames) so every frame is seen from the same
        place.  Frames are
        rendered with ``Plotter(off_screen=True)`` and written with Pillow
        (a dependency of the project), which ``Plotter.open_gif`` would need
        ``imageio`` for.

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
        import pyvista as pv
        from PIL import Image

        from ..mesh.convert import to_polydata
        from ..mesh.io import atomic_output

        path = Path(path)
        if path.suffix.lower() != ".gif":
            raise errors.MeshError(f"GIF output {path} must end in .gif")
        lo = self.frames.reshape(-1, 3).min(axis=0)
        hi = self.frames.reshape(-1, 3).max(axis=0)
        mesh = to_polydata(self.frames[0], self.F)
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
        plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
        plotter.set_background("white")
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
            for X in self.frames:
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
        ``"common"``: an icosphere of ``level`` subdivisions is pulled back
        through A's aligned map and through B's map; its vertices move on
        straight lines between the two pull-backs, so both ends are
        resamplings of the two surfaces with the same connectivity.
    level : int, default: 4
        Icosphere subdivisions for ``"common"`` (4: 2,562 vertices).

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
        from ..mesh.icosphere import icosphere

        Q, F = icosphere(level)
        P0 = pull_back(VA, FA, corr.S_a, Q, orientation=corr.orientation_a).points
        P1 = pull_back(VB, FB, corr.S_b, Q, orientation=corr.orientation_b).points
        report["level"] = int(level)
    frames = (1.0 - t)[:, None, None] * P0[None] + t[:, None, None] * P1[None]
    report.update(vertices=int(frames.shape[1]), faces=int(len(F)))
    return Morph(frames=frames, F=np.asarray(F, dtype=np.int64), t=t,
                 connectivity=connectivity, report=report)

