"""Exceptions raised by the toolkit.

Every problem with the *input* is a subclass of :class:`MeshError`, which is a
:class:`ValueError`, so ``except ValueError`` still catches it.  Each subclass
names one problem; its message says what was expected, what was found, where
(the first offending indices) and what to do about it.

Numerical failure of a method on a valid input is a :class:`RuntimeError`
(:class:`MethodError`) naming the step that failed.
"""

from __future__ import annotations

#: The exception classes (what ``from spherical import *`` takes from here).
EXCEPTIONS = (
    "MeshError",
    "MeshReadError",
    "MissingDependencyError",
    "EmptyMeshError",
    "ArrayShapeError",
    "FaceIndexError",
    "NonFiniteError",
    "CoordinateRangeError",
    "DegenerateFaceError",
    "DuplicateFaceError",
    "UnreferencedVertexError",
    "NonManifoldEdgeError",
    "NonManifoldVertexError",
    "OpenBoundaryError",
    "ComponentsError",
    "GenusError",
    "OrientationError",
    "NotStarShaped",
    "MethodError",
)

__all__ = ["SHOW", "first_indices", "EXCEPTIONS", *EXCEPTIONS]


#: How many offending indices an error message lists.
SHOW = 5


def first_indices(idx, k=SHOW):
    """The first ``k`` indices of ``idx`` as text for a message, ``", ..."``
    appended when there are more (``"3, 17, 40, ..."``)."""
    import numpy as np  # not at import: the command starts without numpy

    flat = [int(i) for i in np.asarray(idx).ravel()[: k + 1]]
    shown = ", ".join(str(i) for i in flat[:k])
    return shown + (", ..." if len(flat) > k else "")


class MeshError(ValueError):
    """Base class of every input error: the mesh is not what the method needs.

    Attributes
    ----------
    indices : numpy.ndarray or None
        The first offending indices (vertices, faces or edges, as the message
        says), when the problem has a location.
    """

    def __init__(self, message: str, indices=None):
        super().__init__(message)
        self.indices = indices


class MeshReadError(MeshError):
    """A file could not be read as a triangle mesh."""


class MissingDependencyError(MeshError, ImportError):
    """A file format or a mesh object needs an optional package that is not
    installed; the message names the package and the ``pip`` extra that
    brings it (``pip install 'spherical[neuro]'``).

    Both a :class:`MeshError` (the input cannot be used as it is) and an
    :class:`ImportError` (what is missing is a package)."""


class EmptyMeshError(MeshError):
    """The mesh has no vertices or no faces."""


class ArrayShapeError(MeshError):
    """``V`` is not an (n, 3) float array or ``F`` not an (m, 3) integer array."""


class FaceIndexError(MeshError):
    """A face refers to a vertex index outside ``0 .. n-1``."""


class NonFiniteError(MeshError):
    """A vertex coordinate is NaN or infinite."""


class CoordinateRangeError(NonFiniteError):
    """Coordinates so large or so small that float64 geometry is not finite.

    Areas and their squares (fourth powers of lengths) overflow above about
    ``1e77`` and underflow below ``1e-77``: such a mesh is refused before any
    squared quantity is formed, with the factor that brings it into range.
    """


class DegenerateFaceError(MeshError):
    """A face repeats a vertex index or has zero area."""


class DuplicateFaceError(MeshError):
    """Two faces use the same three vertices."""


class UnreferencedVertexError(MeshError):
    """A vertex is used by no face, so a map cannot place it."""


class NonManifoldEdgeError(MeshError):
    """An edge is shared by more than two faces."""


class NonManifoldVertexError(MeshError):
    """The faces around a vertex form more than one fan."""


class OpenBoundaryError(MeshError):
    """The mesh has boundary edges: it is not closed."""


class ComponentsError(MeshError):
    """The mesh has more than one connected component."""


class GenusError(MeshError):
    """The closed surface is not of genus 0 (not a topological sphere)."""


class OrientationError(MeshError):
    """Neighbouring faces are wound in opposite directions."""


class NotStarShaped(MeshError):
    """The mesh has no kernel (or one too thin) for a radial projection.

    Attributes
    ----------
    inradius : float or None
        Radius of the largest ball inside the kernel, relative to the mesh's
        bounding-box diagonal (negative when the kernel is empty: then it is
        the largest violation of the face planes).
    """

    def __init__(self, message: str, indices=None, inradius=None):
        super().__init__(message, indices)
        self.inradius = inradius


class MethodError(RuntimeError):
    """A method failed numerically on a valid mesh; the message names the step."""
