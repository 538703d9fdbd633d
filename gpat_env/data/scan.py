"""Targets as a depth camera sees them: an assembled object rendered by K depth cameras,
degraded by a sensor model, back-projected, fused and reduced to M points.

The cameras stand around and above the object, evenly spaced in azimuth (from ``azimuth``
degrees), at ``elevation`` degrees above the horizon of the object's upright frame and
``distance`` bounding radii from its centre, looking at it, with a vertical field of view
``fov``; each renders ``width`` x ``height`` pixels of depth and of segmentation (MuJoCo's
own rendering: which part each pixel sees). The sensor model, with lengths in bounding radii
``R`` of the object so that it means the same at any scale:

- depth noise ``d' = d + N(0, sigma(d))`` with ``sigma(d) = noise R (d / D)^2``, ``D`` the
  cameras' distance: it grows with the square of the depth, as structured light's and
  stereo's do;
- a pixel is lost where the surface is seen at more than ``grazing`` degrees from its
  normal (the normal from the neighbouring pixels' points), and at depth edges: where a
  neighbouring pixel's depth differs by more than ``edge`` times its own, or sees nothing
  (mixed pixels at silhouettes);
- optional quantisation of depth to steps of ``quantisation`` R (0: none).

The points of every view are fused in the meshes' frame, cropped to the object's box grown by
5 % of R, and reduced to M points by farthest point sampling (repeated cyclically if fewer
are seen). Each point keeps the index of the mesh its pixel saw, so the metrics and the oracle
work on scans as on complete targets. The same meshes, config and seed give the same cloud.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np

from gpat_env.data.geometry import Mesh, farthest_point_sample

CROP_MARGIN = 0.05  # of the bounding radius: the box a scanned point must lie in
_GL: dict[str, object] = {}  # one GL context per process, made at the first scan


@dataclass(frozen=True)
class ScanConfig:
    """Cameras and sensor model of a scan (angles in degrees, lengths in bounding radii)."""

    views: int = 3
    distance: float = 3.0
    elevation: float = 30.0
    azimuth: float = 30.0
    fov: float = 45.0
    width: int = 320
    height: int = 240
    noise: float = 0.003
    grazing: float = 80.0
    edge: float = 0.02
    quantisation: float = 0.0

    def __post_init__(self) -> None:
        for name in ("views", "width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
                raise ValueError(f"scan {name}={value!r}: expected an integer >= 1")
        for name in (
            "distance",
            "elevation",
            "azimuth",
            "fov",
            "noise",
            "grazing",
            "edge",
            "quantisation",
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int | float | np.number):
                raise ValueError(f"scan {name}={value!r}: expected a number")
            if not np.isfinite(value):
                raise ValueError(f"scan {name}={value!r}: expected a finite number")
        ranges = {"fov": (0.0, 180.0), "elevation": (-90.0, 90.0), "grazing": (0.0, 90.0)}
        for name, (low, high) in ranges.items():
            if not low < getattr(self, name) <= high:
                raise ValueError(f"scan {name}={getattr(self, name)!r}: expected ({low}, {high}]")
        for name in ("noise", "edge", "quantisation"):
            if getattr(self, name) < 0:
                raise ValueError(f"scan {name}={getattr(self, name)!r}: expected >= 0")
        reach = 1.0 / np.sin(np.radians(self.fov) / 2)
        if self.distance <= reach:
            raise ValueError(
                f"scan distance={self.distance!r}: the object's bounding sphere does not fit "
                f"a {self.fov:g} degree view closer than {reach:.2f} radii"
            )

    def to_dict(self) -> dict[str, float]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _camera_axes(position: np.ndarray, target: np.ndarray, up: np.ndarray) -> list[float]:
    """MuJoCo ``xyaxes`` of a camera at ``position`` looking at ``target``, ``up`` up."""
    forward = (target - position) / np.linalg.norm(target - position)
    right = np.cross(forward, up)
    if np.linalg.norm(right) < 1e-9:  # looking straight along up
        right = np.cross(forward, np.roll(up, 1))
    right /= np.linalg.norm(right)
    return [*right, *np.cross(right, forward)]


def camera_positions(
    centre: np.ndarray, radius: float, upright: np.ndarray, config: ScanConfig
) -> np.ndarray:
    """(K, 3) camera positions around ``centre``, in the frame where ``upright`` (3, 3) maps
    the object's upright frame (z up)."""
    azimuths = np.radians(config.azimuth) + 2 * np.pi * np.arange(config.views) / config.views
    elevation = np.radians(config.elevation)
    directions = np.stack(
        [
            np.cos(elevation) * np.cos(azimuths),
            np.cos(elevation) * np.sin(azimuths),
            np.full(config.views, np.sin(elevation)),
        ],
        axis=1,
    )
    return centre + config.distance * radius * directions @ np.asarray(upright, float).T


def _scene(
    meshes: Sequence[Mesh],
    cameras: np.ndarray,
    centre: np.ndarray,
    radius: float,
    upright: np.ndarray,
    config: ScanConfig,
):
    import mujoco

    spec = mujoco.MjSpec()
    spec.visual.global_.offwidth, spec.visual.global_.offheight = config.width, config.height
    spec.stat.center, spec.stat.extent = list(centre), float(radius)
    spec.visual.map.znear = 0.01  # of the extent: depth precision over the object's range
    spec.visual.map.zfar = 2.0 * (config.distance + 2.0)
    up = np.asarray(upright, float)[:, 2]
    for k, mesh in enumerate(meshes):
        spec.add_mesh(
            name=f"mesh{k}",
            uservert=np.asarray(mesh.vertices, float).ravel(),
            userface=np.asarray(mesh.faces, np.int32).ravel(),
        )
        spec.worldbody.add_geom(
            name=f"part{k}",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"mesh{k}",
            contype=0,
            conaffinity=0,
            density=0.0,
        )
    for v, position in enumerate(cameras):
        spec.worldbody.add_camera(
            name=f"view{v}",
            pos=list(position),
            fovy=config.fov,
            xyaxes=_camera_axes(position, centre, up),
        )
    return spec.compile()


def _view_points(
    depth: np.ndarray,
    seen: np.ndarray,
    position: np.ndarray,
    axes: np.ndarray,
    config: ScanConfig,
    radius: float,
    rng: np.random.Generator,
):
    """The points (K, 3) one camera keeps and the pixels (K,) they came from."""
    h, w = depth.shape
    focal = 0.5 * h / np.tan(np.radians(config.fov) / 2)
    u = (np.arange(w) + 0.5 - w / 2) / focal
    v = (np.arange(h) + 0.5 - h / 2) / focal
    right, up, back = axes[:, 0], axes[:, 1], axes[:, 2]
    rays = u[None, :, None] * right - v[:, None, None] * up - back  # (H, W, 3), z-depth 1

    def points_at(d: np.ndarray) -> np.ndarray:
        return position + d[..., None] * rays

    clean = points_at(depth)
    keep = seen.copy()
    # depth edges: a neighbour far in depth, or seeing nothing, makes a mixed pixel
    padded, padded_seen = np.pad(depth, 1, mode="edge"), np.pad(seen, 1)
    for dy, dx in ((0, 1), (2, 1), (1, 0), (1, 2)):
        other = padded[dy : dy + h, dx : dx + w]
        other_seen = padded_seen[dy : dy + h, dx : dx + w]
        keep &= other_seen & (np.abs(other - depth) <= config.edge * depth)
    # grazing angles: the surface normal from the neighbours' points against the ray
    grid = np.pad(clean, ((1, 1), (1, 1), (0, 0)), mode="edge")
    normal = np.cross(grid[1:-1, 2:] - grid[1:-1, :-2], grid[2:, 1:-1] - grid[:-2, 1:-1])
    cosine = np.abs(np.einsum("hwk,hwk->hw", normal, rays)) / (
        np.linalg.norm(normal, axis=2) * np.linalg.norm(rays, axis=2) + 1e-30
    )
    keep &= cosine >= np.cos(np.radians(config.grazing))
    nominal = config.distance * radius
    measured = depth + rng.normal(size=depth.shape) * config.noise * radius * (depth / nominal) ** 2
    if config.quantisation > 0:
        step = config.quantisation * radius
        measured = np.round(measured / step) * step
    pixels = np.flatnonzero(keep)
    return points_at(measured).reshape(-1, 3)[pixels], pixels


def _gl_context() -> None:
    """Make this process's GL context current (created at the first scan: creating one costs
    a fifth of a second, a scan's renders a few hundredths)."""
    import mujoco

    if "context" not in _GL:
        try:
            _GL["context"] = mujoco.GLContext(64, 64)  # its own buffer is unused: offscreen
        except Exception as error:
            raise RuntimeError(
                f"a scan renders with OpenGL and MuJoCo could not make a context "
                f"(MUJOCO_GL={os.environ.get('MUJOCO_GL')!r}: {error}); set MUJOCO_GL=egl or "
                f"osmesa before MuJoCo is first imported"
            ) from error
    _GL["context"].make_current()


def _render_views(model, data, config: ScanConfig) -> list[tuple[np.ndarray, np.ndarray]]:
    """Depth (H, W) and the geom each pixel sees (H, W; -1 for none) of every camera, from
    one render per camera (segmentation colours and the depth buffer of the same frame)."""
    import mujoco

    _gl_context()
    context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100.value)
    try:
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, context)
        context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        scene = mujoco.MjvScene(model, maxgeom=model.ngeom + 8)
        option, camera = mujoco.MjvOption(), mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        rect = mujoco.MjrRect(0, 0, config.width, config.height)
        near = np.float32(model.vis.map.znear * model.stat.extent)
        far = np.float32(model.vis.map.zfar * model.stat.extent)
        c_coef = np.float32(-0.5) * (-(far + near) / (far - near)) - np.float32(0.5)
        d_coef = np.float32(-0.5) * (-(np.float32(2) * far * near) / (far - near))
        views = []
        for v in range(config.views):
            camera.fixedcamid = v
            mujoco.mjv_updateScene(
                model, data, option, None, camera, mujoco.mjtCatBit.mjCAT_ALL.value, scene
            )
            scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = True
            scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = True
            mujoco.mjr_render(rect, scene, context)
            rgb = np.empty((config.height, config.width, 3), np.uint8)
            buffer = np.empty((config.height, config.width), np.float32)
            mujoco.mjr_readPixels(rgb, buffer, rect, context)
            segment = rgb.astype(np.int64) @ np.array([1, 256, 65536])  # 0: background
            geom_of = np.full(scene.ngeom + 2, -1)
            for g in scene.geoms[: scene.ngeom]:
                if g.segid >= 0 and g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                    geom_of[g.segid + 1] = g.objid
            depth = d_coef / (buffer.astype(np.float64) + c_coef)  # reversed z, as Renderer
            views.append(
                (np.flipud(depth), np.flipud(geom_of[np.minimum(segment, len(geom_of) - 1)]))
            )
        return views
    finally:
        context.free()


def _bounds(meshes: Sequence[Mesh]) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    """The meshes' box (low, high), its centre and the radius about it that holds them all."""
    vertices = np.concatenate([np.asarray(m.vertices, float) for m in meshes])
    low, high = vertices.min(axis=0), vertices.max(axis=0)
    centre = (low + high) / 2
    return low, high, centre, float(np.linalg.norm(vertices - centre, axis=1).max())


def scan_viewpoints(meshes: Sequence[Mesh], upright: np.ndarray, config: ScanConfig) -> np.ndarray:
    """(K, 3) positions of the cameras that scan ``meshes`` (:func:`scan_meshes`), in their
    frame."""
    _, _, centre, radius = _bounds(meshes)
    return camera_positions(centre, radius, upright, config)


def scan_meshes(
    meshes: Sequence[Mesh],
    upright: np.ndarray,
    config: ScanConfig,
    count: int,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """A scan of ``meshes`` (in one frame; ``upright`` (3, 3) maps the object's upright frame
    into it): ``count`` points (count, 3) and the index (count,) of the mesh each saw."""
    import mujoco

    low, high, centre, radius = _bounds(meshes)
    cameras = camera_positions(centre, radius, upright, config)  # as scan_viewpoints gives them
    model = _scene(meshes, cameras, centre, radius, upright, config)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    clouds, labels = [], []
    for v, (depth, geom) in enumerate(_render_views(model, data, config)):
        axes = data.cam_xmat[v].reshape(3, 3)
        points, pixels = _view_points(depth, geom >= 0, data.cam_xpos[v], axes, config, radius, rng)
        clouds.append(points)
        labels.append(geom.ravel()[pixels])
    points, labels = np.concatenate(clouds), np.concatenate(labels)
    inside = np.all(
        (points >= low - CROP_MARGIN * radius) & (points <= high + CROP_MARGIN * radius), axis=1
    )
    points, labels = points[inside], labels[inside]
    if len(points) == 0:
        raise ValueError(f"the scan saw no point of the object ({config.views} views)")
    if len(points) >= count:
        keep = farthest_point_sample(points, count)
    else:  # fewer seen than asked: every point, repeated cyclically
        keep = np.arange(count) % len(points)
    return points[keep], labels[keep].astype(np.int64)
