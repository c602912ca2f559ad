"""panodic.rigs: the measurement rigs with the paper's defaults (all overridable).

* :class:`ConicalRig` — 4-camera conical-mirror pDIC for murine arteries;
* :class:`BiprismRig` — 4 cameras on the diagonals of a square water bath (8 virtual views);
* :class:`SurroundRig` — n cameras in air on a circle (Fig. 2b / 3 settings).

Each rig builds its views from :mod:`panodic.optics` (``views()``), checks a sample
(``check_sample(points)``), describes itself (``to_dict()``) and offers ``scaled(factor)`` for
reduced-resolution fast tests. What a lab writes about its rig (the ``[rig]`` tables of a
configuration) is each rig type's description model (:mod:`panodic.rigs.description`). The
registry of rig types (:mod:`panodic.rigs.registry`) is the one list of them, and its docstring
the recipe for adding one.
"""

from panodic.rigs._common import Lens
from panodic.rigs.biprism import BiprismRig
from panodic.rigs.conical import ConicalRig
from panodic.rigs.description import RigDescription
from panodic.rigs.registry import REGISTRY, rig_from_dict, rig_names, rig_type
from panodic.rigs.rig_type import Rig, RigType
from panodic.rigs.surround import SurroundRig

__all__ = ["REGISTRY", "rig_from_dict", "rig_names", "rig_type", "Rig", "RigType", "BiprismRig",
           "ConicalRig", "Lens", "RigDescription", "SurroundRig"]
