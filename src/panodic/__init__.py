"""panodic: panoramic (360 degree) multi-camera digital image correlation.

Conventions (kept everywhere in the package):

* Units: millimetres, pixels and radians inside the code; degrees only at the configuration and CLI
  boundary. Names carry their unit where one applies (``subset_size_px``, ``thickness_mm``).
* Pixels: ``(x, y) = (column, row)``; the centre of the top-left pixel is ``(0, 0)``; images are
  indexed ``image[row, col]``.
* Frames: a transform named ``dst_from_src`` maps ``x_dst = R @ x_src + t``
  (``cam_from_world``). Point arrays are named ``<what>_in_<frame>`` where ambiguity is possible.
* World frame of a rig: right-handed, mm, z along the nominal sample axis.
* Per-element failures go into status / ``valid`` arrays; whole-call failures raise a subclass of
  :class:`panodic.errors.PanodicError` whose message says what was wrong and what to do.

Every view of a rig is a ray model: ``view.rays(xy_px) -> RayBundle`` and
``view.project(points_mm) -> (xy_px, valid)``. See ``README.md`` for the layer order.
"""

__version__ = "0.1.0"
