"""panodic.calib: calibration of cameras and rigs (METHODS §3, §4, §6, §8; issue #5).

Modules (import them directly; nothing is re-exported here to keep imports light):

- ``patterns``: checkerboard / circle-grid detection (sub-pixel), sensor coverage.
- ``zhang``: Zhang intrinsics with view rejection and a report (RMS, per-view error, sensor
  coverage), stereo extrinsics.
- ``bath``: square-bath (biprism) calibration through the walls, exact Snell model.
- ``dots``: sub-pixel dot detection, planar-grid and cylinder-column ordering.
- ``multidic``: DLT (and refined pinhole) calibration of MultiDIC's camera pair from its real
  cylindrical target.
- ``bundle``: PnP initialisation and sparse bundle adjustment against a known 3-D target.
- ``refractive``: exact-Snell flat-interface calibration (water surface, bath wall).
- ``compare``: how far cameras moved between two calibrations (3-D error over a volume).
- ``cone``, ``prism_target``, ``warp``: the pDIC cone-dot calibration, the prismatic-target
  poses and the model-free refraction warp of the rig pipelines.
"""
