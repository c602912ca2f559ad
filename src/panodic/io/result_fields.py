"""What the values of a results file mean: the per-point status codes and each field's unit.

:class:`PointStatus` is the reason a surface point of a state is or is not measured: the one
status of a point, from the runner's :class:`~panodic.pipelines.measurement.StateMeasurement` to
every file. Every results file and export carries it beside ``valid`` (HDF5 ``status`` with the
code table in the root's ``status_codes`` attribute, CSV / VTK / PLY ``status`` columns).
:func:`units_of` gives the unit of a field from its name (the house rule: names carry their
unit, ``displacement_mm``, ``angle_rad``, ``source_xy_px``; strains and other ratios are
dimensionless).
"""

from __future__ import annotations

import enum
import re

__all__ = ["PointStatus", "status_codes", "units_of"]


class PointStatus(enum.IntEnum):
    """Why a point of a state is (not) measured: ``StateMeasurement.status`` and
    ``StateResult.status`` (int8); 0 and only 0 is a valid point."""

    MEASURED = 0
    #: matched in fewer views than triangulation needs
    NOT_MATCHED = 1
    #: its rays miss each other by more than the limit (``max_ray_gap_mm``)
    RAY_GAP = 2
    #: lost when tracked from the reference into this state
    NOT_TRACKED = 3
    #: not valid, and no reason was recorded (a result made from a ``valid`` flag alone, or NaN
    #: coordinates)
    NOT_MEASURED = 4
    #: not valid in the reference state, so it has no displacement or strain
    REFERENCE_NOT_MEASURED = 5
    #: its position / displacement departs from its grid neighbours'
    NEIGHBOURS = 6
    #: its rays are (nearly) parallel: no depth
    DEGENERATE = 7


def status_codes() -> dict[str, str]:
    """``{"0": "MEASURED", ...}``: the code table files carry beside their ``status`` values."""
    return {str(int(c)): c.name for c in PointStatus}


#: unit suffixes of field names (``displacement_mm``, ``angle_rad``, ``source_xy_px``)
_SUFFIX_UNITS = {"mm": "mm", "rad": "rad", "deg": "deg", "px": "px", "s": "s", "seconds": "s"}
#: dimensionless quantities (strains, stretches, ratios, unit directions, ZNCC, conditioning,
#: counts); codes and flags have no unit ("")
_DIMENSIONLESS = re.compile(
    r"^(smoothed_)?(E\w*|stretch\d|area_ratio|dir\d\w*|trace|sigma_E\w*|zncc\w*|"
    r"conditioning|n_\w+|fit_order\w*|smoothed_fit_order)$"
)


def units_of(name: str) -> str:
    """The unit of a dataset named ``name`` (HDF5 ``attrs["units"]``): "mm", "rad", "px", "1"
    (dimensionless, counts) or "" (flags, codes, indices)."""
    if name == "points":
        return "mm"
    suffix = name.rsplit("_", 1)[-1]
    if suffix in _SUFFIX_UNITS:
        return _SUFFIX_UNITS[suffix]
    if _DIMENSIONLESS.match(name):
        return "1"
    return ""
