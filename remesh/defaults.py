"""Defaults shared by the remeshing functions and the command line (a module
without numpy, so that building the command's parser stays fast)."""

#: Default largest deviation of a remesh from the surface, as a fraction of
#: the bounding-box diagonal (half the remesh command's warning threshold).
TOLERANCE = 0.005
