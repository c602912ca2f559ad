"""panodic.dic — 2-D subset digital image correlation.

ZNSSD inverse-compositional Gauss–Newton with first- and second-order shape functions, quintic
(default) or cubic prefiltered B-spline interpolation, FFT / feature start values,
reliability-guided propagation, a forward–backward consistency check and per-point status
reasons. Entry point: :func:`correlate`.
"""

from panodic.dic.api import correlate
from panodic.dic.grid import grid_points
from panodic.dic.result import SubsetResult
from panodic.dic.settings import DICSettings
from panodic.dic.status import Status

__all__ = ["DICSettings", "Status", "SubsetResult", "correlate", "grid_points"]
