"""One result for every spherical map: :class:`SphericalMap`.

Every method (:func:`spherical.kernel_map`, :func:`spherical.tutte_map`, ...,
:func:`spherical.refine_area`) and :func:`spherical.parameterize` return a
:class:`SphericalMap`: the mesh, the map ``S``, the method that produced it
and the one asked for, the flipped and collapsed faces counted from ``S``
itself (never taken from the method's word), the orientation, warnings,
seconds, the attempts of the fallback policy and the method's own details in
one typed field.  :meth:`SphericalMap.report` gives the same keys for every
method.  :func:`finish` is how a method builds one.
"""

from __future__ import annotations

import os
import time
import warnings as _warnings
from dataclasses import dataclass, field, fields, is_dataclass
from pathlib import Path

import numpy as np

from ..mesh import errors
from ..mesh.io import jsonable
from ..mesh.validate import MeshCheck
from ..sphere.metrics import collapsed_mask, distortion_summary, triple_products

__all__ = ["SphericalMap", "Details", "Attempt", "Report", "REPORT_KEYS", "finish",
           "unit_check"]

#: The keys of :meth:`SphericalMap.report`, the same for every method.
REPORT_KEYS = (
    "method", "requested_method", "reason", "vertices", "faces", "seconds",
    "validation_seconds", "orientation", "flipped", "collapsed", "bijective",
    "distortion", "warnings", "attempts", "details", "refine", "options",
)

# report keys of earlier versions, still answered (with a DeprecationWarning)
_RENAMED = {"flips": "flipped", "refine_report": "refine"}


@dataclass
class Details:
    """Base of each method's own details (``SphericalMap.details``).

    Subclasses are dataclasses; :meth:`as_dict` gives their fields as plain
    JSON values, leaving out fields declared with ``metadata={"report":
    False}`` (per-vertex or per-face arrays).
    """

    def as_dict(self):
        """The report entries: every reported field, as JSON values."""
        out = {}
        for f in fields(self):
            if not f.metadata.get("report", True):
                continue
            v = getattr(self, f.name)
            out[f.name] = v.as_dict() if isinstance(v, Details) else jsonable(
                _plain(v))
        return out


def _plain(v):
    """Dataclasses (e.g. MobiusInfo) as dicts, recursively."""
    if is_dataclass(v) and not isinstance(v, type):
        return {f.name: _plain(getattr(v, f.name)) for f in fields(v)}
    return v


@dataclass
class Attempt:
    """One step of the fallback policy (:mod:`spherical.maps.policy`).

    Attributes
    ----------
    method : str
        The method that ran.
    label : str
        How the policy calls this step ("the clamped cotangent Tutte map").
    outcome : str
        ``"kept"`` (its map is the result), ``"gave way"`` (not bijective,
        the next step ran), ``"failed"`` (it raised; ``reason`` says what) or
        ``"skipped"`` (its condition did not hold).
    reason : str
        Why, in words.
    flipped, collapsed : int or None
        Counts of its map (None when it made none).
    seconds : float
        Time it took.
    options : dict
        The options it ran with.
    """

    method: str
    label: str
    outcome: str
    reason: str = ""
    flipped: int | None = None
    collapsed: int | None = None
    seconds: float = 0.0
    options: dict = field(default_factory=dict)

    def as_dict(self):
        """JSON-ready form."""
        return {"method": self.method, "label": self.label, "outcome": self.outcome,
                "reason": self.reason, "flipped": self.flipped,
                "collapsed": self.collapsed, "seconds": float(self.seconds),
                "options": jsonable(self.options)}


class Report(dict):
    """The JSON-ready report of a map: a dict that is also callable.

    ``result.report()`` and ``result.report`` are the same dict (the call
    form is the documented one).  Keys renamed since earlier versions
    (``"flips"`` is now ``"flipped"``) are still answered, with a
    :class:`DeprecationWarning`.
    """

    def __call__(self):
        return self

    def __missing__(self, key):
        if key in _RENAMED:
            _warnings.warn(
                f"report[{key!r}] is now report[{_RENAMED[key]!r}]",
                DeprecationWarning, stacklevel=2)
            return self[_RENAMED[key]]
        raise KeyError(key)


@dataclass(eq=False)
class SphericalMap:
    """A mesh, its map onto the unit sphere, and what was found about it.

    Attributes
    ----------
    V : (n, 3) numpy float64 array
        The mesh's vertices (a copy of the input).
    F : (m, 3) numpy int64 array
        The mesh's faces, as given (inward winding is kept).
    S : (n, 3) numpy float64 array
        Unit vectors, one per vertex of ``V``.
    method : str
        The method that produced ``S`` (for ``auto`` or after a fallback, the
        one the policy settled on).
    requested_method : str
        The method asked for.
    flipped : int
        Faces with ``orientation * det[a, b, c] <= 0`` on the sphere
        (:func:`spherical.flipped_faces`), counted from ``S``.
    collapsed : int
        Faces whose chordal area is at most 1e-12 of the mean
        (:func:`spherical.collapsed_faces`), counted from ``S``.
    orientation : int
        +1 when the faces are wound outward, -1 inward.
    warnings : list of str
        What a user should know (inward winding, fallbacks, flips found).
    seconds : float
        Time of the whole computation, validation included.
    details : Details or None
        The method's own details (a subclass of :class:`Details`, e.g.
        :class:`spherical.maps.tutte.TutteDetails`).
    reason : str
        Why this map: the kernel's margin, the fallbacks taken.
    attempts : list of Attempt
        The steps of the fallback policy that ran, in order.
    refinement : Details or None
        The details of a refinement applied after the method
        (``parameterize(..., refine=...)``), else None.
    options : dict
        The options the method was called with.
    validation_seconds : float
        Time of the validation alone.
    mesh : MeshCheck
        The validated mesh, which other functions accept in place of
        ``(V, F)`` so that nothing is validated twice.

    Notes
    -----
    A result converts to its array: ``np.asarray(result)`` is ``S``, so code
    written when the map functions returned arrays keeps working.
    """

    V: np.ndarray
    F: np.ndarray
    S: np.ndarray
    method: str
    requested_method: str
    flipped: int
    collapsed: int
    orientation: int
    warnings: list = field(default_factory=list)
    seconds: float = 0.0
    details: Details | None = None
    reason: str = ""
    attempts: list = field(default_factory=list)
    refinement: Details | None = None
    options: dict = field(default_factory=dict)
    validation_seconds: float = 0.0
    mesh: MeshCheck | None = field(default=None, repr=False)
    _report: Report | None = field(default=None, init=False, repr=False)

    @property
    def bijective(self):
        """True when no face is flipped or collapsed."""
        return self.flipped == 0 and self.collapsed == 0

    @property
    def ok(self):
        """The same as :attr:`bijective`."""
        return self.bijective

    @property
    def flips(self):
        """The number of flipped faces (the same as :attr:`flipped`)."""
        return self.flipped

    @property
    def report(self):
        """The JSON-ready :class:`Report`: call it (``result.report()``).

        Keys (:data:`REPORT_KEYS`, the same for every method): ``method``,
        ``requested_method``, ``reason``, ``vertices``, ``faces``,
        ``seconds``, ``validation_seconds``, ``orientation`` ("outward" or
        "inward"), ``flipped``, ``collapsed``, ``bijective``, ``distortion``
        (:func:`spherical.distortion_summary`), ``warnings``, ``attempts``,
        ``details`` (the method's own), ``refine`` (None, or the refinement's
        details with its ``method``) and ``options``.  The distortion summary
        is computed on first use.
        """
        if self._report is None:
            self._report = Report(self._make_report())
        return self._report

    def _make_report(self):
        mesh = self.mesh if self.mesh is not None else None
        if mesh is not None:
            summary = distortion_summary(mesh, S=self.S)
        else:
            summary = distortion_summary(self.V, self.F, self.S,
                                         orientation=self.orientation)
        refine = None
        if self.refinement is not None:
            refine = {"method": _refine_name(self.refinement),
                      **self.refinement.as_dict()}
        return {
            "method": self.method,
            "requested_method": self.requested_method,
            "reason": self.reason,
            "vertices": int(len(self.V)),
            "faces": int(len(self.F)),
            "seconds": float(self.seconds),
            "validation_seconds": float(self.validation_seconds),
            "orientation": "outward" if self.orientation > 0 else "inward",
            "flipped": int(self.flipped),
            "collapsed": int(self.collapsed),
            "bijective": bool(self.bijective),
            "distortion": summary,
            "warnings": list(self.warnings),
            "attempts": [a.as_dict() for a in self.attempts],
            "details": None if self.details is None else self.details.as_dict(),
            "refine": refine,
            "options": jsonable(self.options),
        }

    def save(self, path, *, overwrite=True, format=None):
        """Write the map: PLY/OBJ (and the other mesh formats) hold the sphere
        as positions, NPZ holds V, F, S.

        Parameters
        ----------
        path : str or os.PathLike
        overwrite : bool, default: True
        format : {None, "gifti", "freesurfer", "vtk", "meshio"}, default: None
            Write this format whatever the name says
            (:func:`spherical.mesh.io.write_mesh`); None: by the name.
        """
        from ..mesh.io import write_mesh

        suffix = Path(os.fspath(path)).suffix.lower()
        if suffix == ".npz" and format is None:
            write_mesh(path, self.V, self.F, self.S, overwrite=overwrite)
        else:
            write_mesh(path, self.S, self.F, overwrite=overwrite, format=format)

    def _mesh_data(self, which):
        """Positions of ``which`` mesh, and the per-face and per-vertex data
        that :meth:`to_trimesh` and :meth:`to_pyvista` attach."""
        if which not in ("sphere", "surface"):
            raise ValueError(f"which must be 'sphere' or 'surface', found {which!r}")
        from ..sphere.metrics import distortion

        d = distortion(self.V, self.F, self.S, orientation=self.orientation)
        faces = {"conformal": d.conformal, "log_area_ratio": d.log_area_ratio,
                 "flipped": d.flipped}
        if which == "sphere":
            return self.S, faces, {"surface": self.V}
        return self.V, faces, {"sphere": self.S}

    def to_trimesh(self, which="sphere"):
        """The map as a ``trimesh.Trimesh``, with its distortion per face.

        Parameters
        ----------
        which : {"sphere", "surface"}, default: "sphere"
            ``"sphere"``: the vertices are ``S`` (the sphere mesh, chordal
            triangles); ``"surface"``: the vertices are ``V``.  The faces are
            ``F`` either way, the vertex order that of ``V``.

        Returns
        -------
        trimesh.Trimesh
            Built with ``process=False`` (nothing merged or re-ordered).
            ``face_attributes``: ``"conformal"`` (``0.5 (s1/s2 + s2/s1)``),
            ``"log_area_ratio"`` (log of the normalised area ratio) and
            ``"flipped"`` (bool), as :func:`spherical.distortion` defines
            them; ``vertex_attributes``: the other mesh's positions
            (``"surface"`` on the sphere mesh, ``"sphere"`` on the surface).

        Examples
        --------
        >>> import spherical
        >>> m = spherical.parameterize(*spherical.icosphere(1)).to_trimesh()
        >>> m.vertices.shape, sorted(m.face_attributes)
        ((42, 3), ['conformal', 'flipped', 'log_area_ratio'])
        """
        import trimesh

        X, faces, points = self._mesh_data(which)
        return trimesh.Trimesh(vertices=np.array(X), faces=np.array(self.F),
                               process=False, face_attributes=faces,
                               vertex_attributes={k: np.array(v)
                                                  for k, v in points.items()})

    def to_pyvista(self, which="sphere"):
        """The map as a ``pyvista.PolyData``, with its distortion as cell data.

        Parameters
        ----------
        which : {"sphere", "surface"}, default: "sphere"
            ``"sphere"``: the points are ``S`` (the sphere mesh, chordal
            triangles); ``"surface"``: the points are ``V``.  The cells are
            the faces ``F`` either way, in order.

        Returns
        -------
        pyvista.PolyData
            ``cell_data``: ``"conformal"``, ``"log_area_ratio"`` and
            ``"flipped"`` (as in :meth:`to_trimesh`); ``point_data``: the
            other mesh's positions (``"surface"`` or ``"sphere"``), so
            ``mesh.warp_by_vector`` or a second ``PolyData`` shows both.

        Examples
        --------
        >>> import spherical
        >>> p = spherical.parameterize(*spherical.icosphere(1)).to_pyvista()
        >>> p.n_points, p.n_cells, sorted(p.cell_data.keys())
        (42, 80, ['conformal', 'flipped', 'log_area_ratio'])
        """
        from ..mesh.objects import to_polydata

        X, faces, points = self._mesh_data(which)
        mesh = to_polydata(X, self.F)
        for k, v in faces.items():
            mesh.cell_data[k] = np.asarray(v)
        for k, v in points.items():
            mesh.point_data[k] = np.array(v)
        return mesh

    # the array protocol: code that used the arrays the map functions
    # returned before they returned this result keeps working
    def __array__(self, dtype=None, copy=None):
        S = self.S if dtype is None else self.S.astype(dtype, copy=False)
        return S.copy() if copy else S

    def __len__(self):
        return len(self.S)

    def __getitem__(self, index):
        return self.S[index]

    @property
    def shape(self):
        """``S.shape``."""
        return self.S.shape


def _refine_name(details):
    name = type(details).__name__
    return {"RefineDetails": "area", "IsometricDetails": "isometric"}.get(name, name)


def unit_check(S, method):
    """``S`` as a float64 array, or a MethodError when it is not unit vectors."""
    S = np.asarray(S, dtype=np.float64)
    norms = np.linalg.norm(S, axis=1)
    if not np.all(np.isfinite(S)) or np.max(np.abs(norms - 1.0)) > 1e-9:
        raise errors.MethodError(
            f"method {method!r} returned points that are not unit vectors "
            f"(largest | |s| - 1 | = {np.nanmax(np.abs(norms - 1.0)):.3g})"
        )
    return S


def finish(check, S, *, method, details=None, warnings=(), started=None,
           options=None, requested=None):
    """The :class:`SphericalMap` of a method's map ``S`` of ``check``.

    Checks that ``S`` holds finite unit vectors and counts its flipped and
    collapsed faces with the metrics' own definitions.

    Parameters
    ----------
    check : MeshCheck
        The validated mesh.
    S : (n, 3) array_like of float
        The map.
    method : str
        The method that made it.
    details : Details, optional
    warnings : sequence of str
        The method's own notes; the mesh's warnings come first, and a note
        is added when the map is not bijective.
    started : float, optional
        ``time.perf_counter()`` when the method (with its validation) began.
    options : dict, optional
    requested : str, optional
        The method asked for (default: ``method``).

    Raises
    ------
    MethodError
        ``S`` is not made of finite unit vectors.
    """
    S = unit_check(S, method)
    det, cr = triple_products(S, check.F)
    with np.errstate(invalid="ignore"):
        flipped = int(np.count_nonzero(~(check.orientation * det > 0)))
    collapsed = int(np.count_nonzero(collapsed_mask(
        S, check.F, 1e-12, np.linalg.norm(cr, axis=1))))
    notes = list(check.warnings)
    notes += [w for w in warnings if w not in notes]
    if flipped or collapsed:
        notes.append(f"the map is not bijective: {flipped} flipped and "
                     f"{collapsed} collapsed faces")
    seconds = 0.0 if started is None else time.perf_counter() - started
    return SphericalMap(
        V=check.V, F=check.F, S=S, method=method,
        requested_method=method if requested is None else requested,
        flipped=flipped, collapsed=collapsed, orientation=int(check.orientation),
        warnings=notes, seconds=seconds, details=details,
        options=dict(options or {}), mesh=check,
    )
