"""panodic.surface: meshes of measured clouds and their strain (METHODS §10).

- :mod:`.mesh`: lattice triangles of one DIC grid, the periodic closed tube mesh, sliver removal.
- :mod:`.merge`: one merge of overlapping views carried over to every state.
- :mod:`.strain`: constant-strain triangles (E, principal, cylindrical components), nodal averages,
  and the smoothed strain over a gauge length (:mod:`.smoothing`).
- :mod:`.rigid`: Kabsch rigid motion and its removal; :mod:`.uncertainty`: linear noise propagation.
"""

import lazy_loader

# the names below are imported on first use, so that importing one module of the package
# does not load all the others (start-up of the command line)
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "merge": ["apply_merge"],
        "mesh": ["lattice_triangles", "remove_slivers", "triangle_quality", "tube_mesh"],
        "rigid": ["kabsch", "remove_rigid_motion"],
        "strain": [
            "SmoothedStrain",
            "TriangleStrain",
            "edge_length_strain",
            "nodal_average",
            "smoothed_strain",
            "triangle_strain",
        ],
        "uncertainty": ["position_sigma", "triangle_strain_sigma"],
    },
)
