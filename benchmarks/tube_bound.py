"""A lower bound on the distortion of any bijective sphere map of a long tube.

    python benchmarks/tube_bound.py [--beads N] [--spacing S]

A body with one long protrusion, modelled as a ball (its share of the
surface mapped with one area ratio and no angle distortion, which favours
the map) and a surface of revolution given by its rings: segment ``i`` has
meridian length ``ds[i]`` and ring length ``c[i]``.  The image of a ring is a
closed curve around the image of the rest of the protrusion (area ``A``), so
it is at least ``sqrt(A (4 pi - A))`` long (the spherical isoperimetric
inequality), and by Cauchy-Schwarz along the ring the segment's mean
conformal distortion ``K`` is at least ``l^2 / (c^2 rho)`` (``l`` that
length, ``rho`` the segment's area ratio, the surface scaled to ``4 pi``).
For weights ``mu`` the script minimises, over the segments' sphere areas,
the area-weighted mean of ``(K + 1/K) / 2`` plus ``mu`` times the mean
``|log rho|``, and prints the trade-off: no bijective map of the shape does
better than these pairs.  The default shape is a chain of forty beads of
radius 0.3 with necks of radius 0.16, 0.85 apart, on a ball of radius 0.9
(:func:`spherical.mesh.shapes.spiral`).
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.optimize import minimize


def bead_chain(beads=40, bead=0.3, neck=0.16, spacing=0.85, ball=0.9, steps=24):
    """Rings of a chain of beads joined by necks; the last bead closes it."""
    cut = np.arcsin(neck / bead)
    ds, c = [], []
    for k in range(beads):
        phi = np.linspace(cut, np.pi - cut if k < beads - 1 else np.pi, steps + 1)
        mid = 0.5 * (phi[1:] + phi[:-1])
        ds += [bead * (phi[1] - phi[0])] * steps
        c += list(2 * np.pi * bead * np.sin(mid))
        if k < beads - 1:
            length = spacing - 2 * bead * np.cos(cut)
            ds += [length / 6] * 6
            c += [2 * np.pi * neck] * 6
    return np.array(ds), np.array(c), 4 * np.pi * ball**2


def trade_off(ds, c, ball_area, mu):
    """The bound's (conformal mean, mean |log area ratio|) for weight ``mu``."""
    a3 = c * ds
    s2 = 4 * np.pi / (a3.sum() + ball_area)
    c, a3, b3 = c * np.sqrt(s2), a3 * s2, ball_area * s2

    def measures(x, smooth=False):
        w = np.exp(x - x.max())
        w = 4 * np.pi * w / w.sum()
        seg, ball = w[:-1], w[-1]
        beyond = 4 * np.pi - ball - np.concatenate([[0], np.cumsum(seg)])
        A = np.maximum(0.5 * (beyond[:-1] + beyond[1:]), 0)
        rho = seg / a3
        K = np.maximum(A * (4 * np.pi - A) / (c * c * rho), 1e-300)
        absf = (lambda z: np.sqrt(z * z + 1e-4)) if smooth else np.abs
        conformal = (np.sum(0.5 * (K + 1 / K) * a3) + b3) / (4 * np.pi)
        lar = (np.sum(absf(np.log(rho)) * a3) + b3 * absf(np.log(ball / b3))) / (4 * np.pi)
        return conformal, lar

    def f(x):
        conformal, lar = measures(x, smooth=True)
        return conformal + mu * lar

    x0 = np.log(np.concatenate([a3, [b3]]))
    res = minimize(f, x0, method="L-BFGS-B", options=dict(maxiter=20000, maxfun=10**6))
    return measures(res.x)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--beads", type=int, default=40)
    ap.add_argument("--spacing", type=float, default=0.85)
    args = ap.parse_args()
    ds, c, ball = bead_chain(args.beads, spacing=args.spacing)
    print(f"ring-to-ring conformal modulus {np.sum(ds / c):.1f}, "
          f"ball share {ball / (ball + np.sum(c * ds)):.3f}")
    with np.errstate(all="ignore"):
        for mu in (1, 2, 3, 5, 10, 20):
            conformal, lar = trade_off(ds, c, ball, mu)
            print(f"mu {mu:3d}: conformal mean >= {conformal:6.2f} at mean |log area "
                  f"ratio| {lar:5.2f}")


if __name__ == "__main__":
    main()
