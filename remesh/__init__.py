"""Remeshing by pull-back from the sphere or a (u, v) chart."""
