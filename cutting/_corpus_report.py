"""Measure the cutting package on every good corpus mesh (a script, not API).

Run ``python -m cutting._corpus_report [MESH_DIR] [--skip-disk] [NAME ...]``;
prints one line per mesh and map: seam length of :func:`cutting.cut_to_disk`
relative to the edge-length sum, and for both layouts the flipped faces, the
largest u range within a face, boundary crossings, distortion and seconds.  Spherical
maps for ``latlong``: the kernel map (star-shaped meshes), and the
single-triangle Tutte map when it has no flipped or collapsed face.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from spherical.io import read_mesh

from . import cut_to_disk, disk_atlas, latlong_atlas, uv_signed_area, weld


def _maps(V, F):
    out = []
    try:
        from spherical.kernel import kernel_map

        out.append(("kernel", kernel_map(V, F)))
    except Exception as exc:  # not star-shaped, or not available
        out.append(("kernel", f"{type(exc).__name__}"))
    try:
        from spherical.tutte import tutte_map

        res = tutte_map(V, F, return_info=True)
        S = res.S if hasattr(res, "S") else res[0]
        a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
        det = np.einsum("ij,ij->i", a, np.cross(b - a, c - a))
        sign = 1.0 if det.sum() > 0 else -1.0
        bad = int((sign * det <= 0).sum())
        out.append(("tutte", S if bad == 0 else f"{bad} flipped/collapsed on sphere"))
    except Exception as exc:
        out.append(("tutte", f"{type(exc).__name__}: {str(exc)[:60]}"))
    return out


def _line(name, tag, at, V, F):
    r = at.report
    Vw, Fw = weld(at.V_cut, at.F_cut, at.parent)
    du = at.uv[:, :, 0].max(axis=1) - at.uv[:, :, 0].min(axis=1)
    d = r["distortion"]
    extra = (f"init={r['init']} lscm_flips={r['lscm_flipped']} "
             f"crossings={r['boundary_crossings']}" if at.layout == "disk"
             else f"unsnapped={r['unsnapped']} untangled={r['untangled']} "
             f"monotone_seam={r['monotone_seam']}")
    print(
        f"{name:22s} {tag:16s} flips={int((uv_signed_area(at.uv) <= 0).sum())} "
        f"in01={bool(at.uv.min() >= 0 and at.uv.max() <= 1)} "
        f"max_du={du.max():.3f} weld={np.array_equal(Vw, V) and np.array_equal(Fw, F)} "
        f"{extra} conf={d['conformal']:.3f} area={d['area']:.3f} "
        f"seam={r['relative_seam_length']:.4f} t={r['seconds']:.2f}s",
        flush=True,
    )


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    skip_disk = "--skip-disk" in argv
    argv = [a for a in argv if a != "--skip-disk"]
    root = Path(argv.pop(0)) if argv and Path(argv[0]).is_dir() else (
        Path(__file__).resolve().parents[2] / "shared" / "meshes" / "good")
    names = argv or sorted(p.name for p in root.iterdir())
    for name in names:
        V, F = read_mesh(root / name)
        t = time.perf_counter()
        c = cut_to_disk(V, F)
        print(f"{name:22s} cut_to_disk      edges={len(c.edges)} "
              f"relative_seam_length={c.info['relative_seam_length']:.4f} "
              f"t={time.perf_counter() - t:.2f}s", flush=True)
        if not skip_disk:
            _line(name, "disk", disk_atlas(V, F), V, F)
        for tag, S in _maps(V, F):
            if isinstance(S, str):
                print(f"{name:22s} latlong/{tag:8s} no map: {S}", flush=True)
                continue
            for rotate in (False, True):
                try:
                    at = latlong_atlas(V, F, S, rotate=rotate)
                except Exception as exc:
                    print(f"{name:22s} latlong/{tag} rotate={rotate}: "
                          f"{type(exc).__name__}: {exc}", flush=True)
                    continue
                _line(name, f"latlong/{tag}{'/rot' if rotate else ''}", at, V, F)


if __name__ == "__main__":
    main()
