"""Ray optics: ray bundles, reflection, refraction, surfaces and the views built from them.

Every view has ``image_size``, ``rays(xy_px) -> RayBundle`` (rays travelling into the scene) and
``project(points_in_world) -> (xy_px, valid)``: :class:`CentralView` (a plain camera),
:class:`LayeredView` (flat refractive layers), :class:`PlanarMirrorView`, :class:`ConeMirrorView`
(the pDIC conical mirror) and the two :class:`BiprismHalfView` of :func:`biprism_views`.
"""

from panodic.optics.biprism import BiprismHalfView, SquareBath, biprism_views
from panodic.optics.cone_mirror import ConeMirrorView
from panodic.optics.flat import (
    FlatInterface,
    FlatLayer,
    LayeredView,
    flat_layers,
    solve_invariant,
    trace_interfaces,
)
from panodic.optics.interfaces import orient_along, reflect, refract
from panodic.optics.rays import RayBundle
from panodic.optics.surfaces import Cone, Cylinder, Plane, solve_quadratic
from panodic.optics.view import View
from panodic.optics.views import (
    CentralView,
    MirroredCamera,
    PlanarMirrorView,
    camera_rays,
    project_directions,
)

__all__ = [
    "RayBundle",
    "View",
    "reflect",
    "refract",
    "orient_along",
    "Plane",
    "Cylinder",
    "Cone",
    "solve_quadratic",
    "CentralView",
    "PlanarMirrorView",
    "MirroredCamera",
    "camera_rays",
    "project_directions",
    "FlatInterface",
    "FlatLayer",
    "LayeredView",
    "flat_layers",
    "solve_invariant",
    "trace_interfaces",
    "ConeMirrorView",
    "SquareBath",
    "BiprismHalfView",
    "biprism_views",
]
