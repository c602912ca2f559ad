"""Ray optics: ray bundles, reflection, refraction, surfaces and the views built from them."""

from panodic.optics.rays import RayBundle
from panodic.optics.view import View

__all__ = ["RayBundle", "View"]
