"""Exception hierarchy.

Every whole-call failure raises a :class:`PanodicError` subclass whose message says what was wrong
and what to do about it. The CLI prints that message on one line and exits with status 2.
"""

from __future__ import annotations


class PanodicError(Exception):
    """Base class of every error panodic raises on purpose."""


class InputError(PanodicError, ValueError):
    """A parameter, array or option has a wrong value, shape or type."""


class DegenerateInputError(InputError):
    """Well-formed input that is geometrically degenerate (coplanar points, too few points...)."""


class ConvergenceError(PanodicError, RuntimeError):
    """An iterative solve did not converge."""


class ImageError(PanodicError, OSError):
    """An image file cannot be read, or images do not fit together."""


class CalibrationError(PanodicError):
    """A calibration cannot be computed or loaded (pattern not found, too few views...)."""


class ConfigError(PanodicError, ValueError):
    """A configuration file has an unknown key, a wrong type or a missing file."""


class OutputError(PanodicError, OSError):
    """An output file cannot be written (disk full, I/O error, no permission, read-only)."""
