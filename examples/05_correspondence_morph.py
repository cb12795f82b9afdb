"""Correspondence and morphing between two different genus-0 shapes.

Both meshes are mapped onto the unit sphere, A's map is aligned to B's by six
hand-picked landmark pairs (a Möbius fit, then a flip-checked landmark warp),
and every vertex of each mesh is located in the other's spherical
triangulation.  The correspondence is shown by colour transfer: A is coloured
by position, and B receives A's colours through the correspondence
(``output/05_correspondence.png``).  The vertex paths from A to its
correspondence on B give a morph (``output/05_morph.gif`` and PLY frames in
``output/05_morph_frames/``).

A is Keenan Crane's Spot cow (``spot.obj``) and B the rounded cube
``bumpy.off`` when the corpus is beside the project (``../shared/meshes``);
otherwise the blob bundled with the package and a generated ellipsoid, with
landmarks picked the same way by code.
"""

# %%
from pathlib import Path

import numpy as np

import spherical
from spherical.mesh.convert import to_polydata
from spherical.mesh.icosphere import icosphere
from spherical.mesh.io import read_mesh
from spherical.mesh.render import offscreen_plotter
from spherical.pairs.correspond import correspond
from spherical.pairs.morph import morph_frames
from spherical.sphere.metrics import flipped_faces

out = Path("output")
out.mkdir(exist_ok=True)

corpus = Path(__file__).resolve().parents[2] / "shared" / "meshes" / "good"
if (corpus / "spot.obj").exists() and (corpus / "bumpy.off").exists():
    VA, FA = read_mesh(corpus / "spot.obj")
    VB, FB = read_mesh(corpus / "bumpy.off")
    names = ("spot", "bumpy")
    # Landmarks, picked from the coordinates: the cow's long axis is z (snout
    # at +z), up is +y; the sides, back and belly are the extreme vertices of
    # the body's cross-section |z| < 0.12 (for the belly and back also |x| < 0.05)
    #   spot 1855 (+z, tip of the snout)   <-> bumpy 240 (+z bump)
    #   spot 1453 (-z, end of the tail)    <-> bumpy 258 (-z bump)
    #   spot 1601 (+y, middle of the back) <-> bumpy 249 (+y bump)
    #   spot 1708 (-y, middle of the belly)<-> bumpy 267 (-y bump)
    #   spot 1150 (+x, right flank)        <-> bumpy 276 (+x bump)
    #   spot 2276 (-x, left flank)         <-> bumpy 285 (-x bump)
    la = np.array([1855, 1453, 1601, 1708, 1150, 2276])
    lb = np.array([240, 258, 249, 267, 276, 285])
else:
    VA, FA = read_mesh(spherical.bundled_mesh())
    S, FB = icosphere(4)
    VB = S * np.array([1.6, 1.0, 0.7])
    names = ("blob", "ellipsoid")
    # the same rule by code: the extreme vertices along +x, -x, +y, -y, +z, -z
    la = np.ravel(np.column_stack([np.argmax(VA, 0), np.argmin(VA, 0)]))
    lb = np.ravel(np.column_stack([np.argmax(VB, 0), np.argmin(VB, 0)]))

# the coarse-to-fine progressive map spreads the cow's area more evenly over the
# sphere than a Tutte map (whose faces crowd in a small region), which makes the
# overlay finer; the bundled blob is star-shaped and takes the kernel map
METHOD_A = "progressive" if names[0] == "spot" else "auto"
# centre both shapes and scale them to a bounding-box diagonal of 1 (the morph
# then changes the shape, not the size; the correspondence does not depend on it)
VA = (VA - 0.5 * (VA.min(0) + VA.max(0))) / np.linalg.norm(np.ptp(VA, axis=0))
VB = (VB - 0.5 * (VB.min(0) + VB.max(0))) / np.linalg.norm(np.ptp(VB, axis=0))
A = spherical.parameterize((VA, FA), method=METHOD_A)
B = spherical.parameterize((VB, FB))
print(f"A = {names[0]}: {len(VA)} vertices, {A.method} map, {A.flipped} flipped faces")
print(f"B = {names[1]}: {len(VB)} vertices, {B.method} map, {B.flipped} flipped faces")

# %% Align and correspond
for method in ("rotation", "mobius"):
    c = correspond(A, B, landmarks=(la, lb), align=method)
    print(f"align {method:8s}: landmark residuals (rad) {np.round(c.residuals, 3)}")
corr = correspond(A, B, landmarks=(la, lb), align="warp", init="auto")
rep = corr.report["alignment"]
print(f"align warp    : landmark residuals (rad) {np.round(corr.residuals, 4)}, "
      f"{rep['warp_steps']} steps, flipped faces of A's warped map: "
      f"{len(flipped_faces(corr.S_a, A.F))}")

# %% Colour transfer: A coloured by position, B through the correspondence
colA = (VA - VA.min(axis=0)) / np.ptp(VA, axis=0)
colB = np.einsum("qi,qij->qj", corr.reverse_bary, colA[FA[corr.reverse_face]])

p = offscreen_plotter(shape=(1, 4), window_size=(1800, 460))
panels = [
    (f"A: {names[0]}", VA, FA, colA, VA[la]),
    ("A's aligned map", corr.S_a, FA, colA, corr.S_a[la]),
    ("B's map", B.S, FB, colB, B.S[lb]),
    (f"B: {names[1]}, colours from A", VB, FB, colB, VB[lb]),
]
for col, (title, P, G, C, L) in enumerate(panels):
    p.subplot(0, col)
    mesh = to_polydata(P, G)
    mesh.point_data["rgb"] = (np.clip(C, 0, 1) * 255).astype(np.uint8)
    p.add_mesh(mesh, scalars="rgb", rgb=True, smooth_shading=True)
    p.add_points(L, color="black", point_size=12, render_points_as_spheres=True)
    p.add_text(title, font_size=10, color="black")
    p.view_isometric()
    p.reset_camera()
p.screenshot(str(out / "05_correspondence.png"))
p.close()
print("wrote", out / "05_correspondence.png")

# %% Morph: straight vertex paths from A to its correspondence on B
morph = morph_frames(A, B, corr, 12)
paths = morph.save_ply(out / "05_morph_frames")
gif = morph.save_gif(out / "05_morph.gif", window_size=(400, 400), scalars=colA)
print(f"wrote {len(paths)} PLY frames to {out / '05_morph_frames'} and {gif}")
