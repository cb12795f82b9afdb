"""Generated genus-0 shapes that are hard to map onto the sphere.

Unions of balls and capsules built with manifold3d (so every shape is a
closed, manifold, genus-0 triangle mesh, wound outward): a dumbbell (a long
thin bar between two balls), a hand (a flat palm with five fingers), a spiral
(a chain of balls winding around a centre), an octopus (a ball with long thin
straight legs) and random creatures (a ball with thin limbs, each bent once).
Long thin protrusions are what convex-combination sphere maps pack
exponentially densely, so these are the shapes the toolkit's tests,
benchmarks and notebooks use to show what a method does there.

Every function returns ``(V, F)``: ``(n, 3)`` float64 vertices and ``(m, 3)``
int64 faces.
"""

from __future__ import annotations

import numpy as np

__all__ = ["capsule", "dumbbell", "hand", "spiral", "octopus", "creature"]


def _m3d():
    try:
        import manifold3d
    except ImportError as exc:  # pragma: no cover - a dependency
        raise ImportError(
            "spherical.mesh.shapes needs manifold3d (pip install manifold3d)"
        ) from exc
    return manifold3d


def capsule(p, q, r, *, segments=12, cap=1.04):
    """A cylinder from ``p`` to ``q`` of radius ``r``, capped by balls.

    Parameters
    ----------
    p, q : (3,) array_like of float
        The ends.
    r : float
        The radius.
    segments : int, default: 12
        Segments around the cylinder.
    cap : float, default: 1.04
        Radius of the end balls relative to ``r`` (slightly fatter than the
        cylinder, so no two circles coincide and no sliver forms).

    Returns
    -------
    manifold3d.Manifold
        A solid, to combine with ``+``; ``Manifold.to_mesh()`` gives arrays.
    """
    m3d = _m3d()
    p, q = np.asarray(p, dtype=np.float64), np.asarray(q, dtype=np.float64)
    d = q - p
    length = float(np.linalg.norm(d))
    if not length > 0 or not r > 0:
        raise ValueError(f"a capsule needs p != q and r > 0, found length {length}, r {r}")
    z = d / length
    cyl = m3d.Manifold.cylinder(length, float(r), float(r), int(segments))
    cyl = cyl.rotate([0.0, float(np.degrees(np.arccos(np.clip(z[2], -1.0, 1.0)))), 0.0])
    cyl = cyl.rotate([0.0, 0.0, float(np.degrees(np.arctan2(z[1], z[0])))])
    cyl = cyl.translate(p.tolist())
    ball = m3d.Manifold.sphere(cap * float(r), int(segments) + 4)
    return cyl + ball.translate(p.tolist()) + ball.translate(q.tolist())


def _arrays(man, edge, simplify=1e-4):
    if simplify:
        man = man.simplify(simplify)
    if edge is not None:
        man = man.refine_to_length(float(edge))
    mesh = man.to_mesh()
    return (np.asarray(mesh.vert_properties[:, :3], dtype=np.float64),
            np.asarray(mesh.tri_verts, dtype=np.int64))


def dumbbell(*, edge=0.06):
    """Two balls of radius 1 joined by a bar of radius 0.25 and length 4
    (about 40k faces at the default ``edge``, the longest edge kept)."""
    m3d = _m3d()
    ball = m3d.Manifold.sphere(1.0, 64)
    man = (ball.translate([-2.5, 0.0, 0.0]) + ball.translate([2.5, 0.0, 0.0])
           + capsule([-2.0, 0, 0], [2.0, 0, 0], 0.25, segments=24))
    return _arrays(man, edge)


def hand(*, edge=0.06):
    """A flattened ball as the palm with five capsule fingers of different
    lengths (about 42k faces at the default ``edge``)."""
    m3d = _m3d()
    man = m3d.Manifold.sphere(1.0, 48).scale([1.0, 1.2, 0.45])
    for ang, length in [(-55.0, 1.5), (-18.0, 2.5), (0.0, 2.8), (16.0, 2.6),
                        (32.0, 2.1)]:
        a = np.radians(90.0 + ang)
        p = np.array([0.7 * np.cos(a), 0.95 * np.sin(a), 0.0])
        q = p + length * np.array([np.cos(a), np.sin(a), 0.0])
        man = man + capsule(p, q, 0.17, segments=16)
    return _arrays(man, edge)


def spiral(*, balls=40, edge=0.095):
    """A helix of ``balls`` overlapping balls joined by capsules around a
    central ball: one very long, coiled protrusion (about 52k faces)."""
    m3d = _m3d()
    t = np.linspace(0.0, 4.0 * np.pi, int(balls))
    rad = 1.0 + 0.25 * t
    pts = np.stack([rad * np.cos(t), rad * np.sin(t), 0.15 * t], axis=1)
    man = m3d.Manifold.sphere(0.9, 40)
    for p in pts:
        man = man + m3d.Manifold.sphere(0.3, 24).translate(p.tolist())
    for p, q in zip(pts[:-1], pts[1:]):
        man = man + capsule(p, q, 0.16, segments=14)
    return _arrays(man, edge)


def octopus(*, legs=6, length=3.0, r=0.12, edge=0.1):
    """A ball of radius 0.8 with ``legs`` straight thin legs of radius ``r``
    and length ``length`` (about 17k faces at the defaults; ``edge=None``
    keeps manifold3d's coarse triangulation)."""
    m3d = _m3d()
    man = m3d.Manifold.sphere(0.8, 24)
    for i in range(int(legs)):
        a = 2 * np.pi * i / legs
        p = np.array([0.5 * np.cos(a), 0.5 * np.sin(a), -0.2])
        q = p + length * np.array([np.cos(a), np.sin(a), -0.3 + 0.2 * i])
        man = man + capsule(p, q, r, segments=12, cap=1.0)
    return _arrays(man, edge, simplify=0)


def creature(seed=0, *, limbs=None, edge=0.15):
    """A ball with 4 to 7 thin limbs, each made of two capsules with a bend.

    Parameters
    ----------
    seed : int, default: 0
        Seed of the random limbs (directions, lengths, radii, bends).
    limbs : int, optional
        Number of limbs (default: 4 to 7, from the seed).
    edge : float, default: 0.15
        Refine to edges at most this long (every limb keeps its 12 segments
        around and gets many along: 13k to 20k faces).

    Returns
    -------
    V, F : numpy arrays

    Notes
    -----
    Limbs of radius 0.05 to 0.1 and length 0.8 to 1.6 per segment leave a
    unit ball in directions kept apart from each other; the second segment
    turns by 40 to 90 degrees.  The convex-combination maps crush such limbs
    far below float64 resolution, and a refinement that starts from such a
    map stays trapped near it.
    """
    m3d = _m3d()
    rng = np.random.default_rng(int(seed))
    k = int(limbs) if limbs is not None else int(rng.integers(4, 8))
    dirs = []
    while len(dirs) < k:
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        if all(d @ e < 0.6 for e in dirs):
            dirs.append(d)
    man = m3d.Manifold.sphere(1.0, 48)
    radii = rng.uniform(0.05, 0.1, size=k)
    for d, r in zip(dirs, radii):
        p0 = 0.9 * d
        p1 = p0 + rng.uniform(0.8, 1.6) * d
        # turn by 40 to 90 degrees about an axis perpendicular to the limb
        axis = np.cross(d, rng.normal(size=3))
        axis /= np.linalg.norm(axis)
        ang = np.radians(rng.uniform(40.0, 90.0))
        d2 = (d * np.cos(ang) + np.cross(axis, d) * np.sin(ang)
              + axis * (axis @ d) * (1 - np.cos(ang)))
        p2 = p1 + rng.uniform(0.8, 1.6) * d2
        man = man + capsule(p0, p1, r, segments=12) + capsule(p1, p2, r, segments=12)
    return _arrays(man, edge)
