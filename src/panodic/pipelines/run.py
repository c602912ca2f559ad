"""``panodic run``: a configured measurement from images to files and report.

One configuration file (``panodic.io.config``) names the rig, its calibration inputs, the images
per camera and state, and the options. Each state is measured independently from the reference
images (MIM correspondences from the reference camera's reference image straight into that
state's images, then triangulation), so states run in parallel (locally or on a Dask cluster) and
a re-run resumes: finished states are stored atomically by :mod:`panodic.pipelines.sequence`.
The mesh and strains are computed at the end on the reference connectivity, and
:func:`panodic.report.outputs.write_outputs` writes the files and the report.

Rig runners: ``conical`` (the four-camera pDIC). The biprism and surround rigs are measured by
``panodic demo biprism`` / ``panodic.pipelines.biprism`` on the digital twin; a configured run of
them raises a clear :class:`ConfigError` until their runner lands.
"""

from __future__ import annotations

import json
import pathlib
import time
from dataclasses import dataclass

import numpy as np

from panodic.errors import ConfigError, ImageError
from panodic.io.config import Config, load_config
from panodic.io.images import read_image
from panodic.io.results import Provenance, StateResult, SurfaceResults
from panodic.pipelines.sequence import run_states
from panodic.recon.cylinder import cylindrical_coordinates, fit_cylinder
from panodic.report.outputs import write_outputs
from panodic.surface.mesh import lattice_triangles
from panodic.surface.smoothing import smoothed_strain
from panodic.surface.strain import triangle_strain


def _read_images(cfg: Config, state: str) -> list[np.ndarray]:
    """The images of one state in camera order; same size per camera, errors name the file."""
    out = []
    for cam in cfg["images"]["cameras"]:
        path = cfg.image_path(cam, state)
        try:
            out.append(read_image(path))
        except ImageError as exc:
            raise ImageError(f"state {state!r}, camera {cam!r}: {exc}") from None
    return out


@dataclass(eq=False)
class ConicalRunner:
    """Measures states of the four-camera conical rig from a configuration."""

    cfg: Config

    def __post_init__(self):
        from panodic.pipelines.conical import ConicalSettings, calibrate_cameras

        c = self.cfg
        if len(c["images"]["cameras"]) != 4:
            raise ConfigError(
                f"images.cameras: the conical rig has 4 cameras; got {len(c['images']['cameras'])}"
            )
        rig = _load_rig(c)
        pattern = c["calibration"]["images_pattern"]
        if not pattern:
            raise ConfigError(
                "calibration.images_pattern is required for the conical rig: one "
                "image per camera of the dot pattern on the cone, e.g. "
                '"calibration/cone_dots_water/{camera}.tif"'
            )
        paths = []
        for cam in c["images"]["cameras"]:
            p = c.resolve(pattern.format(camera=cam))
            if not p.is_file():
                raise ConfigError(
                    f"calibration.images_pattern: camera {cam!r}: file not found: {p}"
                )
            paths.append(p)
        radius, zr = c["rig"]["sample_radius_mm"], c["rig"]["sample_z_range_mm"]
        if radius <= 0 or not zr:
            raise ConfigError(
                "rig.sample_radius_mm and rig.sample_z_range_mm are required for "
                "the conical rig (they bound the panoramic annulus ROI)"
            )
        self.calibrations = calibrate_cameras(
            [str(p) for p in paths],
            rig,
            sources=[str(p) for p in paths],
            exact=c["calibration"]["method"] == "exact",
        )
        width = read_image(c.image_path(c["images"]["cameras"][0], self.reference)).shape[1]
        d = c["dic"]
        self.settings = ConicalSettings.for_scale(
            width / 3264.0,
            sample_z_range_mm=tuple(float(v) for v in zr),
            sample_radius_mm=float(radius),
            subset_size_px=d["subset_size_px"],
            step_px=d["step_px"],
            dic_order=d["order"],
            zncc_min=d["zncc_min"],
            reverse_check_px=d["reverse_check_px"],
            control_points=tuple(c["morph"]["control_points"]),
            mim_iterations=c["morph"]["max_iterations"],
            model="exact" if c["calibration"]["method"] == "exact" else "dlt",
            gauge_length_mm=c["strain"]["gauge_length_mm"] or 0.3,
        )

    @property
    def reference(self) -> str:
        return self.cfg["images"]["reference_state"] or self.cfg["images"]["states"][0]

    def measure(self, state: str) -> dict:
        """One state's cloud: the reference grid matched into this state's four images."""
        from panodic.pipelines.conical import run_conical

        images = {self.reference: _read_images(self.cfg, self.reference)}
        if state != self.reference:
            images[state] = _read_images(self.cfg, state)
        res = run_conical(
            images, self.calibrations, settings=self.settings, reference=self.reference
        )
        cloud = res.states[state]
        return {
            "points": cloud.points,
            "valid": cloud.valid,
            "ray_gap_mm": cloud.ray_gap_mm,
            "conditioning": cloud.conditioning,
            "n_rays": cloud.n_rays,
            "grid_xy": res.grid_xy,
            "grid_shape": np.asarray(res.grid_shape),
            "grid_index": res.grid_index,
            "rejected_json": np.array(json.dumps(res.rejected)),
            "seconds": np.array(res.timings.get("total_s", np.nan)),
        }

    def assemble(self, measured: dict) -> SurfaceResults:
        states = [self.reference] + [s for s in self.cfg["images"]["states"] if s != self.reference]
        ref = measured[self.reference]
        rows, cols = (int(v) for v in ref["grid_shape"])
        valid_all = np.logical_and.reduce([measured[s]["valid"] for s in states])
        full = np.zeros(rows * cols, bool)
        full[ref["grid_index"]] = valid_all
        lookup = np.full(full.size, -1, np.int64)
        lookup[ref["grid_index"]] = np.arange(len(ref["points"]))
        triangles = lookup[lattice_triangles((rows, cols), full)]
        return _surface_results(self.cfg, states, measured, triangles, self.calibrations)


def _image_shape(path: pathlib.Path) -> tuple[int, ...]:
    """Image size from the file header where possible (TIFF), else by reading the image."""
    if path.suffix.lower() in (".tif", ".tiff"):
        import tifffile

        try:
            with tifffile.TiffFile(path) as tf:
                return tuple(tf.pages[0].shape[:2])
        except Exception as exc:  # tifffile raises several types for damaged files
            raise ImageError(
                f"{path}: not a readable TIFF image ({exc}); re-export the image"
            ) from None
    return tuple(read_image(path).shape[:2])


def check_images(cfg: Config) -> None:
    """Every configured image exists and is readable, and each camera's images share one size.

    Runs before any computation, so a bad sequence fails at once instead of after hours.
    """
    for cam in cfg["images"]["cameras"]:
        first = None
        for state in cfg["images"]["states"]:
            path = cfg.image_path(cam, state)
            shape = _image_shape(path)
            if first is None:
                first = (state, shape)
            elif shape != first[1]:
                raise ImageError(
                    f"camera {cam!r}: image {path} is {shape[1]} x {shape[0]} px but state "
                    f"{first[0]!r} is {first[1][1]} x {first[1][0]} px; one camera's images must "
                    "all have the same size"
                )


def _load_rig(cfg: Config):
    from panodic.rigs import rig_from_dict

    name = cfg["rig"]["description_file"]
    if not name:
        raise ConfigError(
            "rig.description_file is required: the rig geometry as JSON "
            "(written by `panodic synth`)"
        )
    path = cfg.resolve(name)
    try:
        desc = json.loads(path.read_text())
        # a data-set description (`panodic synth`) holds the rig under "rig"; a bare rig is accepted
        return rig_from_dict(desc["rig"] if "rig" in desc and "kind" not in desc else desc)
    except FileNotFoundError:
        raise ConfigError(f"rig.description_file not found: {path}") from None
    except (ValueError, KeyError, TypeError) as exc:
        raise ConfigError(
            f"rig.description_file {path} is not a panodic rig description: {exc}"
        ) from None


def _surface_results(cfg: Config, states, measured, triangles, calibrations) -> SurfaceResults:
    """Mesh, displacements, strains and quality of every state on the reference connectivity."""
    ref_pts = measured[states[0]]["points"]
    ok_ref = measured[states[0]]["valid"]
    axis = fit_cylinder(ref_pts[ok_ref])
    gauge = cfg["strain"]["gauge_length_mm"]
    out = []
    for s in states:
        m = measured[s]
        r, psi, z = cylindrical_coordinates(m["points"], axis.point, axis.axis)
        pf = {
            "displacement_mm": m["points"] - ref_pts,
            "radius_mm": r,
            "angle_rad": psi,
            "axial_mm": z,
        }
        cf = {}
        if s != states[0]:
            ts = triangle_strain(ref_pts, m["points"], triangles, axis=(axis.point, axis.axis))
            cf = {k: v for k, v in ts.fields().items() if np.ndim(v) == 1}
            if gauge > 0:
                sm = smoothed_strain(
                    ref_pts,
                    m["points"],
                    gauge,
                    axis=(axis.point, axis.axis),
                    valid=ok_ref & m["valid"],
                )
                for name in ("E1", "E2", "E_cc", "E_aa", "E_ca"):
                    v = getattr(sm, name, None)
                    if v is not None:
                        pf[f"smoothed_{name}"] = v
        quality = {k: m[k] for k in ("ray_gap_mm", "conditioning", "n_rays")}
        out.append(StateResult(s, m["points"], m["valid"], pf, cf, quality))
    cal_json = json.dumps(
        [c.to_dict() if hasattr(c, "to_dict") else repr(c) for c in calibrations], default=str
    )
    prov = Provenance(config_text=cfg.text, calibration_json=cal_json)
    return SurfaceResults(
        np.asarray(triangles, np.int64),
        tuple(out),
        prov,
        {
            "rig": cfg["rig"]["type"],
            "axis_point": axis.point.tolist(),
            "axis_dir": axis.axis.tolist(),
        },
    )


RUNNERS = {"conical": ConicalRunner}


def run_config(
    path, *, scheduler: str = "", workers: int | None = None, progress: bool = True
) -> dict:
    """Run the measurement configured in ``path``; returns paths and summary figures."""
    t0 = time.perf_counter()
    cfg = load_config(path)
    kind = cfg["rig"]["type"]
    if kind not in RUNNERS:
        raise ConfigError(
            f"rig.type {kind!r}: `panodic run` measures the conical rig from a "
            f"configuration so far; run `panodic demo {kind}` for the {kind} rig"
        )
    out_dir = cfg.resolve(cfg["output"]["directory"])
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"output.directory {out_dir} cannot be created: {exc.strerror}") from None
    check_images(cfg)  # every image exists, is readable and has its camera's size
    runner = RUNNERS[kind](cfg)
    measured = run_states(
        list(dict.fromkeys([runner.reference, *cfg["images"]["states"]])),
        runner.measure,
        out_dir,
        workers=workers or cfg["run"]["workers"],
        scheduler=scheduler or cfg["run"]["scheduler"],
        progress=progress,
    )
    results = runner.assemble(measured)
    files = write_outputs(
        results,
        out_dir,
        formats=cfg["output"]["formats"],
        report=cfg["output"]["report"],
        title=f"panodic {kind} measurement",
    )
    summary = {
        "states": [s.name for s in results.states],
        "valid_points": {s.name: int(s.valid.sum()) for s in results.states},
        "triangles": int(len(results.triangles)),
        "seconds": time.perf_counter() - t0,
        "files": {k: str(v) for k, v in files.items() if not k.startswith("figure:")},
    }
    for s in results.states[1:]:
        e1 = s.cell_fields.get("E1")
        if e1 is not None and np.isfinite(e1).any():
            summary.setdefault("E1_mean", {})[s.name] = float(np.nanmean(e1))
    return summary
