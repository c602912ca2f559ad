"""Ray optics: ray bundles, reflection, refraction, surfaces and the views built from them.

Every view has ``image_size``, ``rays(xy_px) -> RayBundle`` (rays travelling into the scene) and
``project(points_in_world) -> (xy_px, valid)``: :class:`CentralView` (a plain camera),
:class:`LayeredView` (flat refractive layers), :class:`PlanarMirrorView`, :class:`ConeMirrorView`
(the pDIC conical mirror) and the two :class:`BiprismHalfView` of :func:`biprism_views`.
"""

import lazy_loader

# the names below are imported on first use, so that importing one module of the package
# does not load all the others (start-up of the command line)
__getattr__, __dir__, __all__ = lazy_loader.attach(
    __name__,
    submod_attrs={
        "biprism": ["BiprismHalfView", "SquareBath", "biprism_views"],
        "cone_mirror": ["ConeMirrorView"],
        "flat": [
            "FlatInterface",
            "FlatLayer",
            "LayeredView",
            "flat_layers",
            "solve_invariant",
            "trace_interfaces",
        ],
        "interfaces": ["orient_along", "reflect", "refract"],
        "rays": ["RayBundle"],
        "surfaces": ["Cone", "Cylinder", "Plane", "solve_quadratic"],
        "view": ["View"],
        "views": [
            "CentralView",
            "MirroredCamera",
            "PlanarMirrorView",
            "camera_rays",
            "project_directions",
        ],
    },
)
