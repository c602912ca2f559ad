"""Measure a known sub-pixel shift of a rendered speckle image with the DIC engine.

The current image is rendered from the analytic speckle at shifted positions (no interpolation of
the reference), so the true displacement is exactly the imposed one.
"""

import numpy as np

from panodic.dic import DICSettings, correlate, grid_points
from panodic.synth.texture import SpeckleTexture

SHIFT = (0.3, -0.45)  # px, imposed
tex = SpeckleTexture(dot_size_mm=4.0, density=0.6, seed=3)  # 1 "mm" = 1 px on this plate


def render(shift, shape=(256, 256), ss=3):
    off = (np.arange(ss) + 0.5) / ss - 0.5
    yy, xx = np.mgrid[0:shape[0], 0:shape[1]].astype(float)
    acc = sum(tex.value(np.column_stack([(xx + ox - shift[0]).ravel(), (yy + oy - shift[1]).ravel()]))
              for oy in off for ox in off)
    return 255 * acc.reshape(shape) / ss**2


ref, cur = render((0.0, 0.0)), render(SHIFT)
pts = grid_points(ref.shape, 31, 12)
res = correlate(ref, cur, pts, settings=DICSettings(subset_size_px=31))
ok = res.valid
print(f"imposed  u = {SHIFT[0]:+.4f} px, v = {SHIFT[1]:+.4f} px")
print(f"measured u = {res.u[ok].mean():+.4f} px, v = {res.v[ok].mean():+.4f} px "
      f"(SD {res.u[ok].std():.4f} / {res.v[ok].std():.4f} px, {ok.sum()} points)")
