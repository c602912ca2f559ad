"""panodic.dic — 2-D subset digital image correlation.

ZNSSD inverse-compositional Gauss–Newton with first- and second-order shape functions, quintic
(default) or cubic prefiltered B-spline interpolation, FFT / feature start values,
reliability-guided propagation, a forward–backward consistency check and per-point status
reasons. Entry point: :func:`correlate`.
"""

import lazy_loader

# the names below are imported on first use, so that importing one module of the package
# does not load all the others (start-up of the command line)
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "api": ["correlate"],
        "grid": ["grid_points"],
        "result": ["SubsetResult"],
        "settings": ["DICSettings"],
        "status": ["Status"],
    },
)
