"""panodic.surface: meshes of measured clouds and their strain (METHODS §10).

- :mod:`.mesh`: lattice triangles of one DIC grid, the periodic closed tube mesh, sliver removal.
- :mod:`.merge`: one merge of overlapping views carried over to every state.
- :mod:`.strain`: constant-strain triangles (E, principal, cylindrical components), nodal averages,
  and the smoothed strain over a gauge length (:mod:`.smoothing`).
- :mod:`.rigid`: Kabsch rigid motion and its removal; :mod:`.uncertainty`: linear noise propagation.
"""

from panodic.surface.merge import apply_merge
from panodic.surface.mesh import lattice_triangles, remove_slivers, triangle_quality, tube_mesh
from panodic.surface.rigid import kabsch, remove_rigid_motion
from panodic.surface.strain import (
    SmoothedStrain,
    TriangleStrain,
    edge_length_strain,
    nodal_average,
    smoothed_strain,
    triangle_strain,
)
from panodic.surface.uncertainty import position_sigma, triangle_strain_sigma

__all__ = [
    "apply_merge",
    "lattice_triangles",
    "remove_slivers",
    "triangle_quality",
    "tube_mesh",
    "kabsch",
    "remove_rigid_motion",
    "SmoothedStrain",
    "TriangleStrain",
    "edge_length_strain",
    "nodal_average",
    "smoothed_strain",
    "triangle_strain",
    "position_sigma",
    "triangle_strain_sigma",
]
