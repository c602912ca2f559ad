"""Modified image morphing (MIM): SIFT matches, stiff spline disparity fields, morph + subset DIC.

Import :mod:`panodic.morph.mim` for the matcher (it needs the DIC engine); the field and matching
modules stand alone.
"""
