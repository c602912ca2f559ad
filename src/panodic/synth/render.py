"""Ray-traced rendering of a scene through any view, with per-pixel ground truth.

For each pixel, ``supersample x supersample`` rays on a regular sub-pixel grid are traced through
the view(s) (``view.rays(xy_px)``) to the first surface hit among the scene objects. A sample's
radiance is ``reflectance(material) x lighting``; misses see the background. The pixel value is the
mean of its samples (a box filter over the pixel area). Then, in order: defocus blur (Gaussian,
σ from the thin-lens circle of confusion at each pixel's depth), MTF blur, Gaussian sensor noise,
quantisation. Ground truth (3-D hit, material coordinates, object and view ids) is traced for the
ray through each pixel *centre*, so ``view.project(result.points[y, x]) == (x, y)``.

Several views may be given for one image (the two halves of a biprism camera, or the cone-mirror
view + the direct view of the cone rig): each ray comes from the first view whose ray is valid.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import cv2
import numpy as np

from panodic._util import require_positive
from panodic.errors import InputError

OBJECT_NONE = -1


@dataclass(frozen=True)
class Lighting:
    """Illumination model: ``ambient + (1 - ambient) * |n . d|^exponent`` times vignetting.

    ``vignetting`` k gives the radial fall-off ``1 - k (r / r_corner)^2`` over the image.
    """

    ambient: float = 0.35
    exponent: float = 1.0
    vignetting: float = 0.0

    def factor(self, normals, directions):
        cos = np.abs(np.einsum("ij,ij->i", normals, directions))
        return self.ambient + (1.0 - self.ambient) * cos**self.exponent


FLAT_LIGHT = Lighting(ambient=1.0)


@dataclass(frozen=True)
class Defocus:
    """Thin-lens depth of field: blur-circle diameter ``f^2 |s - s_f| / (N (s_f - f) s)`` (mm).

    ``camera_center`` (3,) world mm: the object distance s is the path length from it to the hit
    (last interface point + distance along the final ray). σ = diameter / 2 (px).
    """

    focal_length_mm: float
    f_number: float
    focus_distance_mm: float
    pixel_pitch_mm: float
    camera_center: tuple[float, float, float]

    def sigma_px(self, path_mm: np.ndarray) -> np.ndarray:
        f, s_f = self.focal_length_mm, self.focus_distance_mm
        with np.errstate(invalid="ignore", divide="ignore"):
            c = f * f * np.abs(path_mm - s_f) / (self.f_number * (s_f - f) * path_mm)
        return np.nan_to_num(0.5 * c / self.pixel_pitch_mm, nan=0.0)


@dataclass(frozen=True)
class Scene:
    """Objects (samples, targets) and the background radiance (0..1)."""

    objects: tuple
    background: float = 0.05
    lighting: Lighting = Lighting()

    def __post_init__(self):
        object.__setattr__(self, "objects", tuple(self.objects))
        if not self.objects:
            raise InputError("Scene needs at least one object")


@dataclass(frozen=True, eq=False)
class RenderResult:
    """A rendered image and its per-pixel ground truth (pixel-centre rays).

    image : (H, W) uint8 / uint16 (float64 in [0, 1] when bit_depth is None)
    radiance : (H, W) float64, noise-free value before quantisation
    points : (H, W, 3) world hit point mm (NaN: no hit)
    material : (H, W, 2) material coordinates mm (NaN: no hit)
    object_id : (H, W) int16 index into scene.objects (-1: background)
    view_id : (H, W) int8 index of the view that produced the pixel's ray (-1: none valid)
    path_mm : (H, W) distance from the last interface to the hit
    n_rays : int, rays traced (pixel centres + supersamples)
    """

    image: np.ndarray
    radiance: np.ndarray
    points: np.ndarray
    material: np.ndarray
    object_id: np.ndarray
    view_id: np.ndarray
    path_mm: np.ndarray
    n_rays: int = 0

    @property
    def mask(self) -> np.ndarray:
        return self.object_id >= 0


def _sub_offsets(n: int) -> np.ndarray:
    g = (np.arange(n) + 0.5) / n - 0.5
    ox, oy = np.meshgrid(g, g)
    return np.column_stack([ox.ravel(), oy.ravel()])


def trace(views, scene: Scene, xy_px: np.ndarray, prefer: np.ndarray | None = None):
    """Trace pixel positions (N, 2) through the views into the scene.

    Each ray comes from the first view (in order) whose ray is valid. ``prefer`` (N,) int, only
    for *exclusive* views (at most one valid per pixel, e.g. the two biprism halves): the view to
    try first for each ray (-1: none), which saves evaluating the other views.

    Returns ``(radiance (N,), hit_points (N,3), material (N,2), object_id (N,), view_id (N,),
    distance (N,), origins (N,3))``.
    """
    n = len(xy_px)
    origins = np.full((n, 3), np.nan)
    directions = np.full((n, 3), np.nan)
    view_id = np.full(n, -1, np.int8)

    def take(k, idx):
        bundle = views[k].rays(xy_px[idx])
        ok = np.asarray(bundle.valid, bool)
        got = idx[ok]
        origins[got] = bundle.origins[ok]
        directions[got] = bundle.directions[ok]
        view_id[got] = k

    if prefer is not None and len(views) > 1:
        for k in range(len(views)):
            idx = np.flatnonzero(prefer == k)
            if len(idx):
                take(k, idx)
    for k in range(len(views)):
        todo = np.flatnonzero(view_id < 0)
        if not len(todo):
            break
        take(k, todo)
    valid = view_id >= 0
    best = np.full(n, np.inf)
    obj_id = np.full(n, OBJECT_NONE, np.int16)
    hits = []
    for k, obj in enumerate(scene.objects):
        hit = obj.intersect(origins, directions, valid)
        closer = hit.valid & (hit.distance < best)
        best = np.where(closer, hit.distance, best)
        obj_id[closer] = k
        hits.append(hit)
    radiance = np.full(n, float(scene.background))
    points = np.full((n, 3), np.nan)
    material = np.full((n, 2), np.nan)
    for k, (obj, hit) in enumerate(zip(scene.objects, hits, strict=True)):
        sel = np.flatnonzero(obj_id == k)
        if not len(sel):
            continue
        refl = obj.shade_texture(hit.material[sel], hit.part[sel])
        radiance[sel] = refl * scene.lighting.factor(hit.normals[sel], directions[sel])
        points[sel] = hit.points[sel]
        material[sel] = hit.material[sel]
    distance = np.where(np.isfinite(best), best, np.nan)
    return radiance, points, material, obj_id, view_id, distance, origins


def _vignetting(lighting: Lighting, width: int, height: int):
    if lighting.vignetting == 0:
        return None
    x = np.arange(width) - 0.5 * (width - 1)
    y = np.arange(height) - 0.5 * (height - 1)
    r2 = (x[None, :] ** 2 + y[:, None] ** 2) / (0.25 * (width**2 + height**2))
    return 1.0 - lighting.vignetting * r2


def _variable_blur(image, sigma_map):
    """Spatially varying Gaussian blur by blending a stack of uniformly blurred images."""
    smax = float(np.nanmax(sigma_map)) if sigma_map.size else 0.0
    if smax < 0.1:
        return image
    levels = np.concatenate([[0.0], np.geomspace(0.25, max(smax, 0.26), 6)])
    stack = [image] + [cv2.GaussianBlur(image, (0, 0), s) for s in levels[1:]]
    pos = np.interp(sigma_map, levels, np.arange(len(levels)))
    lo = np.floor(pos).astype(int)
    hi = np.minimum(lo + 1, len(levels) - 1)
    w = pos - lo
    stack = np.stack(stack)
    rows, cols = np.indices(image.shape)
    return (1 - w) * stack[lo, rows, cols] + w * stack[hi, rows, cols]


def _run_chunks(func, starts, n_threads: int) -> None:
    """Run ``func(start)`` for every chunk; in ``n_threads`` threads (numpy releases the GIL in its
    array loops, numba kernels run their own thread team), the chunks write disjoint rows."""
    starts = list(starts)
    if not starts:
        return
    func(starts[0])  # serially first: this also starts numba's threading layer
    if n_threads <= 1 or len(starts) == 1 or _threading_layer() == "workqueue":
        for a in starts[1:]:  # workqueue cannot run parallel kernels from several threads
            func(a)
        return
    with ThreadPoolExecutor(max_workers=n_threads) as pool:
        for fut in [pool.submit(func, a) for a in starts[1:]]:
            fut.result()


def _threading_layer() -> str:
    import numba

    try:
        return numba.threading_layer()
    except ValueError:  # no parallel kernel has run yet
        return "workqueue"


def check_sampling(scene: Scene, material: np.ndarray, object_id: np.ndarray) -> None:
    """Raise InputError when a texture's smallest feature is below one pixel on the image.

    The pixel footprint (mm on the surface) is the median, over the pixels of the object, of the
    larger of the material-coordinate steps to the right and downward neighbours (the coarser
    image direction decides, e.g. the axial direction of the pDIC annulus).
    """
    same_x = (object_id[:-1, 1:] == object_id[:-1, :-1]) & (object_id[:-1, :-1] >= 0)
    same_y = (object_id[1:, :-1] == object_id[:-1, :-1]) & (object_id[:-1, :-1] >= 0)
    step_x = np.linalg.norm(material[:-1, 1:] - material[:-1, :-1], axis=2)
    step_y = np.linalg.norm(material[1:, :-1] - material[:-1, :-1], axis=2)
    same = same_x & same_y
    with np.errstate(invalid="ignore"):
        step = np.fmax(step_x, step_y)
    for k, obj in enumerate(scene.objects):
        sel = same & (object_id[:-1, :-1] == k) & np.isfinite(step)
        tex = getattr(obj, "texture", None)
        if sel.sum() < 4 or tex is None or not hasattr(tex, "min_feature_mm"):
            continue
        footprint = float(np.median(step[sel]))
        feature = tex.min_feature_mm()
        if feature < footprint:
            name = {"SpeckleTexture": "dot_size_mm", "DotGridTexture": "dot_diameter_mm",
                    "CheckerboardTexture": "square_mm"}.get(type(tex).__name__, "texture size")
            raise InputError(
                f"{type(tex).__name__}.{name} of object '{getattr(obj, 'name', k)}' images to "
                f"{feature / footprint:.2f} px (< 1 px; one pixel covers {footprint:.4g} mm): "
                "increase it (see panodic.synth.texture.speckle_size_mm) or render at higher scale")


def render(view, scene: Scene, *, supersample: int = 2, noise_sigma: float = 0.0,
           bit_depth: int | None = 8, blur_sigma_px: float = 0.0, defocus: Defocus | None = None,
           background: float | None = None, rng=None, chunk_rays: int = 1 << 19,
           check_texture: bool = True, adaptive: bool = True,
           n_threads: int | None = None, exclusive_views: bool = False) -> RenderResult:
    """Render ``scene`` through ``view`` (a view or a sequence of views of one image).

    Parameters
    ----------
    view : view or sequence of views
        Objects with ``image_size`` (width, height) and ``rays(xy_px) -> RayBundle``.
    supersample : int
        n: n x n rays per pixel on a regular sub-pixel grid (box filter).
    noise_sigma : float
        Sensor Gaussian noise, fraction of the full range (0.01 = 1 %).
    bit_depth : 8, 16 or None (float64 output in [0, 1]).
    blur_sigma_px : float
        Gaussian MTF blur applied to the whole image (px).
    defocus : Defocus or None
        Depth-dependent defocus blur (thin lens).
    background : float or None
        Overrides ``scene.background``.
    rng : numpy Generator, int seed or None (seed 0) for the noise.
    chunk_rays : int
        Rays per batch (bounds memory: about 400 bytes per ray in flight).
    check_texture : bool
        Raise when a texture feature images below one pixel (see :func:`check_sampling`).
    adaptive : bool
        Supersample only pixels with an object hit among their 3 x 3 centre rays (exact for a
        uniform background and objects wider than a pixel); False supersamples every pixel.
    n_threads : int or None
        Chunks traced concurrently (None: the CPU count, at most 4; results do not depend on it).
    exclusive_views : bool
        The views partition the image (at most one valid per pixel, e.g. the biprism halves):
        each ray then tries the view of its neighbourhood first (same result, less work).
    """
    views = tuple(view) if isinstance(view, (list, tuple)) else (view,)
    width, height = (int(v) for v in views[0].image_size)
    for v in views[1:]:
        if tuple(int(a) for a in v.image_size) != (width, height):
            raise InputError("all views of one image must have the same image_size")
    if int(supersample) < 1:
        raise InputError(f"supersample must be >= 1; got {supersample}")
    if bit_depth not in (8, 16, None):
        raise InputError(f"bit_depth must be 8, 16 or None; got {bit_depth}")
    if background is not None:
        scene = Scene(scene.objects, float(background), scene.lighting)
    ss = int(supersample)
    offsets = _sub_offsets(ss)
    n_threads = min(4, os.cpu_count() or 1) if n_threads is None else max(1, int(n_threads))
    rad = np.full((height, width), float(scene.background))
    points = np.full((height, width, 3), np.nan)
    material = np.full((height, width, 2), np.nan)
    obj_id = np.full((height, width), OBJECT_NONE, np.int16)
    view_id = np.full((height, width), -1, np.int8)
    path = np.full((height, width), np.nan)
    total = np.full((height, width), np.nan)
    # pass 1: the ray through every pixel centre (ground truth, and where objects are)
    gx, gy = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    centres = np.column_stack([gx.ravel(), gy.ravel()])
    del gx, gy
    step = max(1, int(chunk_rays))
    n_rays = len(centres)
    flat = (rad.reshape(-1), points.reshape(-1, 3), material.reshape(-1, 2), obj_id.reshape(-1),
            view_id.reshape(-1), path.reshape(-1))
    prefer = None
    if exclusive_views and len(views) > 1:  # coarse pre-pass: which view serves which region
        cs = 8
        gy0, gx0 = np.mgrid[0:height:cs, 0:width:cs]
        coarse = trace(views, scene, np.column_stack([gx0.ravel(), gy0.ravel()]).astype(float))[4]
        coarse = coarse.reshape(gy0.shape)
        prefer = coarse[np.arange(height)[:, None] // cs, np.arange(width)[None, :] // cs]
        prefer = prefer.reshape(-1)
        n_rays += coarse.size

    def centre_chunk(a):
        b = min(len(centres), a + step)
        c_rad, c_pts, c_mat, c_obj, c_view, c_dist, c_org = trace(
            views, scene, centres[a:b], None if prefer is None else prefer[a:b])
        for dst, src in zip(flat, (c_rad, c_pts, c_mat, c_obj, c_view, c_dist), strict=True):
            dst[a:b] = src
        if defocus is not None:
            centre = np.asarray(defocus.camera_center, float)
            total.reshape(-1)[a:b] = np.linalg.norm(c_org - centre, axis=1) + c_dist

    _run_chunks(centre_chunk, range(0, len(centres), step), n_threads)
    # pass 2: supersample the pixels that have an object within one pixel (adaptive: a pixel
    # whose 3x3 neighbourhood of centre rays all miss sees only the uniform background)
    if ss > 1:
        hit = (obj_id >= 0).astype(np.uint8)
        need = hit if not adaptive else cv2.dilate(hit, np.ones((3, 3), np.uint8))
        need_idx = np.flatnonzero(need.reshape(-1) if adaptive else np.ones(need.size, bool))
        per = max(1, step // (ss * ss))
        rad_flat = rad.reshape(-1)
        view_flat = view_id.reshape(-1)
        n_rays += len(need_idx) * ss * ss

        def sub_chunk(a):
            idx = need_idx[a:a + per]
            sub = (centres[idx][:, None, :] + offsets[None, :, :]).reshape(-1, 2)
            pref = None if not exclusive_views else np.repeat(view_flat[idx], ss * ss)
            rad_flat[idx] = trace(views, scene, sub, pref)[0].reshape(-1, ss * ss).mean(axis=1)

        _run_chunks(sub_chunk, range(0, len(need_idx), per), n_threads)
    if check_texture:
        check_sampling(scene, material, obj_id)
    vig = _vignetting(scene.lighting, width, height)
    if vig is not None:
        rad = rad * vig
    if defocus is not None:
        sigma = np.where(obj_id >= 0, defocus.sigma_px(total), 0.0)
        rad = _variable_blur(rad, sigma)
    if blur_sigma_px > 0:
        rad = cv2.GaussianBlur(rad, (0, 0), require_positive(blur_sigma_px, "blur_sigma_px"))
    image = rad
    if noise_sigma > 0:
        gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng or 0)
        image = rad + gen.normal(0.0, float(noise_sigma), rad.shape)
    image = np.clip(image, 0.0, 1.0)
    if bit_depth is not None:
        top = float(2**bit_depth - 1)
        image = np.rint(image * top).astype(np.uint8 if bit_depth == 8 else np.uint16)
    return RenderResult(image, rad, points, material, obj_id, view_id, path, int(n_rays))


def footprint_mm(view, obj, xy_px) -> float:
    """Median surface distance (mm) spanned by one pixel step at pixels ``xy_px`` on ``obj``."""
    xy = np.asarray(xy_px, float).reshape(-1, 2)
    a = trace((view,), Scene((obj,)), xy)[2]
    b = trace((view,), Scene((obj,)), xy + [1.0, 0.0])[2]
    d = np.linalg.norm(a - b, axis=1)
    d = d[np.isfinite(d)]
    return float(np.median(d)) if len(d) else math.nan
