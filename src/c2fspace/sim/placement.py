"""Placement pose search: where and how to put an object down inside a grounded region.

The paper places the picked object where its footprint overlaps the refined
probability map most. The search itself (:func:`placement_pose`,
:func:`rotated_footprint`, :func:`footprint_at`, :class:`PlacementPose`) lives in
:mod:`c2fspace.core.placement`, where the Grounder uses it for
``Region.placement``; it is re-exported here beside what lifts a pixel pose to the
world (:class:`CameraModel`, :func:`lift_to_world`, :func:`placement_report`).

Frames:

* Image pixels: ``(x, y)``, origin at the top-left, x right, y down; arrays are
  indexed ``[y, x]``; an integer pixel coordinate is the pixel's centre.
  ``PlacementPose.theta`` is the footprint's rotation in degrees from +x toward
  +y (the :class:`~c2fspace.core.geometry.Ellipse` convention: clockwise on screen),
  about the footprint's centroid, relative to the footprint as given.
* Camera (OpenCV): x right, y down, z forward along the optical axis, metres.
  ``CameraModel.extrinsics`` is the 4x4 camera-to-world transform.
* World: the simulator's / robot's frame, metres, z up; ``WorldPose.yaw`` is the
  rotation about world +z (radians, counter-clockwise seen from above) that turns
  the object as ``theta`` turns its footprint in the image.

This module needs no simulator: a user with a real RGB-D camera gets a pose from a
region, a footprint mask, a depth image and a camera file.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from c2fspace.core.errors import GeometryError, SceneError
from c2fspace.core.io import write_text_atomic
from c2fspace.core.placement import (
    PlacementPose,
    footprint_at,
    placement_pose,
    rotated_footprint,
)
from c2fspace.core.region import Region

__all__ = [
    "PlacementPose",
    "WorldPose",
    "CameraModel",
    "placement_pose",
    "rotated_footprint",
    "footprint_at",
    "lift_to_world",
    "placement_report",
]


@dataclass(frozen=True)
class WorldPose:
    """A placement on the support surface in world coordinates.

    Attributes:
        x, y, z: the footprint centroid on the support surface, metres, world frame (z up).
        yaw: rotation about world +z to apply to the object, radians, counter-clockwise
            seen from above, in (-pi, pi].
    """

    x: float
    y: float
    z: float
    yaw: float

    def to_dict(self) -> dict[str, float]:
        return {"x": self.x, "y": self.y, "z": self.z, "yaw": self.yaw}


@dataclass(frozen=True)
class CameraModel:
    """A pinhole camera: intrinsics and the camera-to-world extrinsics.

    Attributes:
        fx, fy: focal lengths in pixels.
        cx, cy: principal point in pixels, in the frame where integer ``(x, y)`` is a
            pixel centre (so a centred principal point of a 640-wide image is 319.5).
        width, height: image size in pixels.
        extrinsics: 4x4 float camera-to-world transform; the camera frame is OpenCV's
            (x right, y down, z forward).
    """

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    extrinsics: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.extrinsics, dtype=np.float64)
        if t.shape != (4, 4) or not np.isfinite(t).all():
            raise GeometryError(f"camera extrinsics must be a finite 4x4 matrix, got {t.shape}")
        if not np.allclose(t[3], [0, 0, 0, 1]):
            raise GeometryError("camera extrinsics' last row must be [0, 0, 0, 1]")
        if self.fx <= 0 or self.fy <= 0 or self.width <= 0 or self.height <= 0:
            raise GeometryError(
                f"camera focal lengths and size must be positive, got fx={self.fx}, "
                f"fy={self.fy}, size={self.width}x{self.height}"
            )
        object.__setattr__(self, "extrinsics", t)

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_pybullet(
        cls,
        view: Iterable[float],
        projection: Iterable[float],
        width: int,
        height: int,
    ) -> CameraModel:
        """Build from PyBullet's column-major 16-float view and projection matrices.

        PyBullet (OpenGL) cameras look down their -z with y up; the extrinsics are
        converted to the OpenCV camera frame.
        """
        v = np.asarray(list(view), dtype=np.float64)
        pr = np.asarray(list(projection), dtype=np.float64)
        if v.size != 16 or pr.size != 16:
            raise GeometryError("view and projection must have 16 entries each (column-major)")
        world_to_gl = v.reshape(4, 4, order="F")
        proj = pr.reshape(4, 4, order="F")
        gl_to_cv = np.diag([1.0, -1.0, -1.0, 1.0])
        cam_to_world = np.linalg.inv(world_to_gl) @ gl_to_cv
        fx = 0.5 * width * proj[0, 0]
        fy = 0.5 * height * proj[1, 1]
        cx = 0.5 * width * (1.0 - proj[0, 2]) - 0.5
        cy = 0.5 * height * (1.0 + proj[1, 2]) - 0.5
        return cls(
            float(fx), float(fy), float(cx), float(cy), int(width), int(height), cam_to_world
        )

    @classmethod
    def from_json(cls, path: str | os.PathLike) -> CameraModel:
        """Read a camera file written by :meth:`to_json`.

        Format: ``{"fx", "fy", "cx", "cy", "width", "height", "extrinsics": 4x4 rows}``
        (camera-to-world, OpenCV camera frame). Also read: a PyBullet camera record
        ``{"view_matrix", "projection_matrix", "width", "height"}`` (the benchmark's
        ``TopDownCamera.to_json``), or a benchmark scene JSON holding one under
        ``"camera"``.
        """
        path = Path(path)
        if not path.is_file():
            raise SceneError(f"camera file not found: {path}")
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
            if isinstance(doc, dict) and isinstance(doc.get("camera"), dict):
                doc = doc["camera"]
            if isinstance(doc, dict) and "view_matrix" in doc and "extrinsics" not in doc:
                return cls.from_pybullet(
                    doc["view_matrix"], doc["projection_matrix"], doc["width"], doc["height"]
                )
            return cls(
                fx=float(doc["fx"]),
                fy=float(doc["fy"]),
                cx=float(doc["cx"]),
                cy=float(doc["cy"]),
                width=int(doc["width"]),
                height=int(doc["height"]),
                extrinsics=np.asarray(doc["extrinsics"], dtype=np.float64),
            )
        except json.JSONDecodeError as exc:
            raise SceneError(f"{path}: not valid JSON ({exc.msg}, line {exc.lineno})") from exc
        except (KeyError, TypeError, ValueError) as exc:
            raise SceneError(
                f"{path}: expected fx, fy, cx, cy, width, height and a 4x4 'extrinsics' "
                f"(camera-to-world, OpenCV frame); problem: {exc}"
            ) from exc

    def to_json(self, path: str | os.PathLike) -> Path:
        """Write the camera as JSON (see :meth:`from_json`) and return the path."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        doc = {
            "fx": self.fx,
            "fy": self.fy,
            "cx": self.cx,
            "cy": self.cy,
            "width": self.width,
            "height": self.height,
            "extrinsics": self.extrinsics.tolist(),
            "frame": "camera-to-world; camera axes x right, y down, z forward (OpenCV)",
        }
        return write_text_atomic(path, json.dumps(doc, indent=1) + "\n")

    # ------------------------------------------------------------------ geometry

    def rays(self, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World-frame ray origin (3,) and unit directions (N, 3) through pixels ``xy`` (N, 2)."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        d_cam = np.stack(
            [(xy[:, 0] - self.cx) / self.fx, (xy[:, 1] - self.cy) / self.fy, np.ones(len(xy))],
            axis=1,
        )
        d = d_cam @ self.extrinsics[:3, :3].T
        return self.extrinsics[:3, 3].copy(), d / np.linalg.norm(d, axis=1, keepdims=True)

    def backproject(self, xy: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """World points (N, 3) of pixels ``xy`` (N, 2) at z-depths ``depth`` (N,) metres."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        z = np.asarray(depth, dtype=np.float64).reshape(-1)
        p_cam = np.stack(
            [(xy[:, 0] - self.cx) / self.fx * z, (xy[:, 1] - self.cy) / self.fy * z, z], axis=1
        )
        return p_cam @ self.extrinsics[:3, :3].T + self.extrinsics[:3, 3]

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixels (N, 2) ``(x, y)`` of world points (N, 3)."""
        pts = np.atleast_2d(np.asarray(points, dtype=np.float64))
        inv = np.linalg.inv(self.extrinsics)
        p_cam = pts @ inv[:3, :3].T + inv[:3, 3]
        z = p_cam[:, 2]
        if (z <= 0).any():
            raise GeometryError("a point to project lies behind the camera")
        return np.stack(
            [self.fx * p_cam[:, 0] / z + self.cx, self.fy * p_cam[:, 1] / z + self.cy], 1
        )

    def intersect_plane(self, xy: np.ndarray, z_plane: float) -> np.ndarray:
        """World points (N, 3) where the rays through pixels ``xy`` (N, 2) meet ``z = z_plane``."""
        origin, d = self.rays(xy)
        dz = d[:, 2]
        if (np.abs(dz) < 1e-9).any():
            raise GeometryError("a camera ray is parallel to the support plane")
        t = (z_plane - origin[2]) / dz
        if (t <= 0).any():
            raise GeometryError(
                f"the support plane z={z_plane:.3f} m lies behind the camera for these pixels"
            )
        return origin + t[:, None] * d


# ----------------------------------------------------------------------------- lifting


def lift_to_world(
    pose: PlacementPose,
    depth: np.ndarray,
    camera: CameraModel,
    *,
    radius: int = 12,
    support_quantile: float = 0.25,
) -> WorldPose:
    """Lift a pixel placement onto the support surface in world coordinates.

    The support height is read from the depth image around the pose: the pixels
    within ``radius`` of ``(pose.x, pose.y)`` are back-projected and the
    ``support_quantile`` of their world z is taken (low, so that an object edge
    in the window does not lift the table). The pose is the point where the ray
    through ``(pose.x, pose.y)`` meets that plane; ``yaw`` is the world rotation
    that corresponds to turning the footprint by ``theta`` in the image.

    Args:
        pose: a pixel placement (see :func:`placement_pose`).
        depth: float (H, W) z-depth along the optical axis, metres; non-finite or
            non-positive values are ignored.
        camera: the camera that took ``depth`` (its width/height must match).
        radius: window radius in pixels for the support height.
        support_quantile: which quantile of the window's world heights is the surface.
    """
    depth = np.asarray(depth, dtype=np.float64)
    if depth.ndim != 2:
        raise GeometryError(f"depth must be a 2-D (H, W) array of metres, got {depth.shape}")
    if depth.shape != (camera.height, camera.width):
        raise GeometryError(
            f"depth has size {depth.shape}, the camera expects "
            f"{(camera.height, camera.width)} (H, W)"
        )
    h, w = depth.shape
    if not (0 <= pose.x < w and 0 <= pose.y < h):
        raise GeometryError(f"pose ({pose.x:.1f}, {pose.y:.1f}) lies outside the {w}x{h} image")
    x0, x1 = max(0, int(pose.x) - radius), min(w, int(pose.x) + radius + 1)
    y0, y1 = max(0, int(pose.y) - radius), min(h, int(pose.y) + radius + 1)
    yy, xx = np.mgrid[y0:y1, x0:x1]
    keep = (xx - pose.x) ** 2 + (yy - pose.y) ** 2 <= radius**2
    d = depth[y0:y1, x0:x1][keep]
    xy = np.stack([xx[keep], yy[keep]], axis=1)
    valid = np.isfinite(d) & (d > 0)
    if not valid.any():
        raise GeometryError(
            f"no valid depth within {radius} px of ({pose.x:.0f}, {pose.y:.0f}); "
            "check the depth image (metres, z along the optical axis)"
        )
    z_support = float(np.quantile(camera.backproject(xy[valid], d[valid])[:, 2], support_quantile))
    theta = math.radians(pose.theta)
    step = 10.0
    pix = np.array(
        [
            [pose.x, pose.y],
            [pose.x + step, pose.y],
            [pose.x + step * math.cos(theta), pose.y + step * math.sin(theta)],
        ]
    )
    pts = camera.intersect_plane(pix, z_support)
    a0 = math.atan2(pts[1, 1] - pts[0, 1], pts[1, 0] - pts[0, 0])
    a1 = math.atan2(pts[2, 1] - pts[0, 1], pts[2, 0] - pts[0, 0])
    yaw = math.atan2(math.sin(a1 - a0), math.cos(a1 - a0))
    return WorldPose(float(pts[0, 0]), float(pts[0, 1]), z_support, float(yaw))


def placement_report(
    region: Region | np.ndarray,
    footprint_path: str | os.PathLike,
    depth_path: str | os.PathLike | None = None,
    camera_path: str | os.PathLike | None = None,
    angles: Iterable[float] = range(0, 180, 15),
) -> dict[str, Any]:
    """The placement for a region and a footprint file, as a JSON-ready dict.

    Args:
        region: the grounded region (or a probability map / mask, see :func:`placement_pose`).
        footprint_path: PNG mask of the object's footprint (0 / 255), any size up to the
            image's; only its shape matters.
        depth_path: optional ``.npy`` float (H, W) z-depth in metres.
        camera_path: optional camera JSON (see :meth:`CameraModel.from_json`); needed
            together with ``depth_path``.

    Returns:
        ``{"pixel": {x, y, theta, score, inside_fraction}, "world": {x, y, z, yaw} | None,
        "frames": {...}}``.
    """
    from c2fspace.core.scene import load_mask

    if (depth_path is None) != (camera_path is None):
        raise SceneError("a world pose needs both --depth D.npy and --camera CAM.json")
    footprint = load_mask(footprint_path)
    if not footprint.any():
        raise SceneError(f"footprint mask {footprint_path} is empty (no pixels above 0)")
    pose = placement_pose(region, footprint, angles=angles)
    world = None
    if depth_path is not None and camera_path is not None:
        from c2fspace.core.io import load_npy

        depth = load_npy(depth_path, "depth")
        world = lift_to_world(pose, depth, CameraModel.from_json(camera_path)).to_dict()
    return {
        "pixel": pose.to_dict(),
        "world": world,
        "frames": {
            "pixel": "x right, y down, origin top-left; theta degrees from +x toward +y",
            "world": "camera file's world frame, metres, z up; yaw radians about +z",
        },
    }
