"""Seams: cutting closed meshes open, seam layout, (u, v) atlases."""
