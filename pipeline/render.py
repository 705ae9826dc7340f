"""Offscreen rendering with the photo's camera (pyrender through EGL).

This is the only module of arlayout that touches OpenGL, and the one place
where OpenCV camera axes (x right, y down, z forward) become OpenGL camera
axes (x right, y up, z backward): see :func:`gl_camera_pose` and
:func:`intrinsics_camera`.

Pixel convention: OpenCV puts the centre of pixel ``(u, v) = (0, 0)`` at
``(0, 0)``; OpenGL puts it at window coordinate ``(0.5, 0.5)``. The
intrinsics camera therefore shifts the principal point by half a pixel, so a
floor point rendered here lands where :meth:`pipeline.scene.Camera.project`
says.

Supersampling: a frame is rendered at ``ssaa`` times the resolution and box
filtered down; every output pixel is the mean of an ``ssaa x ssaa`` block
whose centre is the output pixel's centre.

Antialiasing: pyrender renders into a 4x MSAA framebuffer; ``ssaa`` adds
supersampling on top.

Distortion: the scene is rendered with the pinhole ``K`` on a canvas large
enough for the distorted view, then warped with ``cv2.remap``
(:func:`_distortion_maps`); with zero distortion the warp is skipped.

Floor shadows: by default the furniture's triangles are projected along the
key light onto the floor plane in a metric floor raster, which is then seen
through the camera (exact for a floor receiver, and fast on a CPU renderer);
``shadow_method="pyrender"`` takes the ratio of two shadow-mapped renders of
a floor plane instead. The contact shadow is a blurred footprint in the same
raster.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import cv2
import numpy as np
import trimesh

from pipeline.errors import RenderError
from pipeline.scene import Camera

__all__ = [
    "Lighting",
    "DEFAULT_LIGHTING",
    "RenderObject",
    "objects_from_placements",
    "RenderResult",
    "Renderer",
    "get_renderer",
    "gl_camera_pose",
    "intrinsics_camera",
    "render_objects",
    "downsample_box",
    "floor_xy_from_pixels",
    "EGL_INSTALL_HINT",
    "Surface",
    "SceneLights",
    "render_surfaces",
    "board_mesh",
    "board_alignment_px",
    "BoardAlignmentError",
]

EGL_INSTALL_HINT = "apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libopengl0"

ZNEAR_M = 0.05
ZFAR_M = 200.0

# OpenCV camera (x right, y down, z forward) -> OpenGL camera (x right, y up, z backward).
_CV_FROM_GL = np.diag([1.0, -1.0, -1.0, 1.0])


def _pyrender():
    """Import pyrender for EGL, or raise :class:`RenderError` saying what to install."""
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    if not hasattr(np, "infty"):
        np.infty = np.inf  # pyrender 0.1.45 still uses the alias numpy 2 removed
    try:
        import pyrender
    except Exception as e:  # ImportError, or OpenGL failing to load libEGL / libGL
        raise RenderError(
            f"pyrender could not be imported ({type(e).__name__}: {e}); install Mesa's EGL with `{EGL_INSTALL_HINT}`"
        ) from e
    return pyrender


@dataclass(frozen=True)
class Lighting:
    """Lights of a furniture render.

    Parameters
    ----------
    key_dir_floor : (float, float, float)
        Direction the key (directional) light travels, floor frame; need not
        be normalised. The default comes from above, slightly behind the
        board origin.
    key_intensity : float
        Key light intensity (pyrender lux).
    ambient : float
        Ambient light, grey level multiplied by the albedo.
    ambient_rgb, key_rgb : (float, float, float)
        Colour (tint) of the ambient and key light, each channel in [0, 2];
        white by default.
    source : str
        Where the values came from (``"default"``, ``"estimated"``,
        ``"override"``), recorded in ``scene.json``.
    """

    key_dir_floor: tuple[float, float, float] = (0.3, 0.5, -1.0)
    key_intensity: float = 2.5
    ambient: float = 0.5
    ambient_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    key_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    source: str = "default"

    def __post_init__(self):
        d = np.asarray(self.key_dir_floor, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) == 0:
            raise ValueError(f"`key_dir_floor` must be a finite non-zero 3-vector, got {self.key_dir_floor}")
        if d[2] >= 0:
            raise ValueError(f"`key_dir_floor` must point down (negative z) to light the floor, got {self.key_dir_floor}")
        if self.key_intensity < 0 or self.ambient < 0:
            raise ValueError(
                f"light intensities must be >= 0, got key_intensity={self.key_intensity}, ambient={self.ambient}"
            )
        for name in ("ambient_rgb", "key_rgb"):
            c = np.asarray(getattr(self, name), dtype=float)
            if c.shape != (3,) or not np.all(np.isfinite(c)) or np.any(c < 0) or np.any(c > 2):
                raise ValueError(f"`{name}` must be 3 numbers in [0, 2], got {getattr(self, name)}")

    def to_dict(self) -> dict:
        """JSON-ready values (for ``scene.json``'s report)."""
        return {
            "key_dir_floor": [round(float(v), 4) for v in self.key_dir_floor],
            "key_intensity": round(float(self.key_intensity), 4),
            "ambient": round(float(self.ambient), 4),
            "ambient_rgb": [round(float(v), 4) for v in self.ambient_rgb],
            "key_rgb": [round(float(v), 4) for v in self.key_rgb],
            "source": self.source,
        }


DEFAULT_LIGHTING = Lighting()


@dataclass(frozen=True, eq=False)
class RenderObject:
    """One object to render.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        In the object frame: origin at the centre of the base, z up, front +y.
    floor_from_object : ndarray of shape (4, 4)
        Object frame to floor frame (see ``Placement.floor_from_object``).
    color_rgb : (float, float, float) or None
        Base colour in [0, 1] (values over 1 are read as 0..255). None keeps
        the mesh's own vertex or face colours.
    """

    mesh: trimesh.Trimesh
    floor_from_object: np.ndarray
    color_rgb: tuple[float, float, float] | None = None

    def __post_init__(self):
        T = np.asarray(self.floor_from_object, dtype=np.float64)
        if T.shape != (4, 4):
            raise ValueError(f"`floor_from_object` must have shape (4, 4), got {T.shape}")
        object.__setattr__(self, "floor_from_object", T)


@dataclass(frozen=True, eq=False)
class RenderResult:
    """A furniture render at the camera's resolution.

    Attributes
    ----------
    color : ndarray of shape (H, W, 3) and dtype float32
        Furniture colour in [0, 1], sRGB as rendered, *not* premultiplied
        (0 where ``alpha`` is 0).
    alpha : ndarray of shape (H, W) and dtype float32
        Furniture coverage in [0, 1].
    depth_m : ndarray of shape (H, W) and dtype float32
        Camera z of the furniture, metres (mean over the covered
        supersamples of the pixel); 0 where empty.
    shadow : ndarray of shape (H, W) and dtype float32
        Shadow-catcher ratio on the floor plane: 1 unshadowed, < 1 in the
        key light's shadow of the furniture. 1 where no floor was rendered.
    contact : ndarray of shape (H, W) and dtype float32
        Soft contact (ambient-occlusion-like) darkening of the floor under
        and around each object: 1 none, < 1 darker. Already perspective
        correct; it covers the floor plane only.

    All five maps follow the camera's distortion (see the module notes).
    """

    color: np.ndarray
    alpha: np.ndarray
    depth_m: np.ndarray
    shadow: np.ndarray
    contact: np.ndarray


def objects_from_placements(placements) -> list[RenderObject]:
    """Render objects for scene placements, with :func:`pipeline.meshes.furniture_mesh` shapes.

    Parameters
    ----------
    placements : sequence of pipeline.scene.Placement
        A placement whose ``mesh`` names a mesh file gets that mesh
        (:func:`pipeline.meshes.load_user_mesh`: glTF files in glTF's axes,
        other formats z up and front +y; bounding box fitted to
        ``size_m``); otherwise the procedural shape of its class.

    Returns
    -------
    list of RenderObject
        In the order given; colours baked into the meshes.

    Raises
    ------
    pipeline.meshes.MeshLoadError
        (a RenderError) when a placement's mesh file cannot be read; the message names the file.
    """
    from pipeline.meshes import furniture_mesh, load_user_mesh

    out = []
    for p in placements:
        if p.mesh:
            m = load_user_mesh(p.mesh, p.size_m, color_rgb=p.color_rgb)
        else:
            m = furniture_mesh(p.cls, p.size_m, p.color_rgb)
        out.append(RenderObject(m, p.floor_from_object()))
    return out


class Renderer:
    """A reusable offscreen EGL renderer; it resizes itself to each request.

    Creating the GL context is slow (hundreds of ms); keep one and call
    :meth:`render` many times, or use :func:`get_renderer`.

    Parameters
    ----------
    width, height : int
        Initial viewport size in pixels.

    Raises
    ------
    RenderError
        When EGL cannot start (Mesa's EGL libraries missing, bad device).
    """

    def __init__(self, width: int = 640, height: int = 480):
        pyrender = _pyrender()
        self._pyrender = pyrender
        w, h = _check_size(width, height)
        try:
            self._r = pyrender.OffscreenRenderer(w, h)
        except Exception as e:
            raise RenderError(
                f"could not start an offscreen EGL context ({type(e).__name__}: {e}); install Mesa's EGL with "
                f"`{EGL_INSTALL_HINT}`, and check PYOPENGL_PLATFORM=egl and EGL_DEVICE_ID "
                f"(now {os.environ.get('EGL_DEVICE_ID', 'unset')})"
            ) from e

    @property
    def size_wh(self) -> tuple[int, int]:
        return (self._r.viewport_width, self._r.viewport_height)

    def resize(self, width: int, height: int) -> None:
        """Set the viewport to ``width x height`` (the framebuffer follows on the next render)."""
        w, h = _check_size(width, height)
        self._r.viewport_width = w
        self._r.viewport_height = h

    def render(self, scene, size_wh: tuple[int, int], flags: int = 0, seg_node_map=None):
        """Render a pyrender scene at ``size_wh``; returns ``(color uint8 (H, W, 3|4), depth float32 (H, W))``."""
        if self._r is None:
            raise RenderError("this Renderer was closed; create a new one")
        if tuple(size_wh) != self.size_wh:
            self.resize(*size_wh)
        return self._r.render(scene, flags=flags, seg_node_map=seg_node_map)

    def render_raw(self, scene, size_wh: tuple[int, int], flags: int = 0):
        """Like :meth:`render`, but returns the raw buffers without pyrender's per-pixel post-processing.

        Returns
        -------
        color : ndarray of shape (H, W, 4) and dtype uint8
            RGBA, rows top to bottom (a flipped view of the GL buffer).
        window_depth : ndarray of shape (H, W) and dtype float32
            Depth-buffer values in [0, 1] (1 = nothing); see :func:`linear_depth`.

        pyrender's own read converts the whole depth buffer with boolean
        indexing in float64 and flips both buffers (seconds at 12 Mpx on a
        CPU); this reads them and leaves the conversion to the caller.
        """
        if self._r is None:
            raise RenderError("this Renderer was closed; create a new one")
        if tuple(size_wh) != self.size_wh:
            self.resize(*size_wh)
        inner = self._r._renderer
        inner._read_main_framebuffer = lambda scene_, flags_: _read_framebuffer_raw(inner)
        try:
            return self._r.render(scene, flags=flags | self._pyrender.RenderFlags.RGBA)
        finally:
            del inner._read_main_framebuffer

    def close(self) -> None:
        """Release this renderer's GL context and resources.

        The EGL display is left initialised: pyrender's own ``delete`` calls
        ``eglTerminate``, which would also kill every other renderer's
        context on the same display.
        """
        if self._r is None:
            return
        r, self._r = self._r, None
        plat = r._platform
        plat.make_current()
        r._renderer.delete()
        from OpenGL.EGL import EGL_NO_CONTEXT, EGL_NO_SURFACE, eglDestroyContext, eglMakeCurrent

        if plat._egl_display is not None and plat._egl_context is not None:
            eglMakeCurrent(plat._egl_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT)
            eglDestroyContext(plat._egl_display, plat._egl_context)
        plat._egl_context = None
        plat._egl_display = None
        r._renderer = None
        r._platform = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _read_framebuffer_raw(inner):
    """Resolve pyrender's MSAA framebuffer and read colour and window depth as they are."""
    from OpenGL import GL

    width, height = inner._main_fb_dims[0], inner._main_fb_dims[1]
    GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, inner._main_fb_ms)
    GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, inner._main_fb)
    GL.glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL.GL_COLOR_BUFFER_BIT, GL.GL_LINEAR)
    GL.glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL.GL_DEPTH_BUFFER_BIT, GL.GL_NEAREST)
    GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, inner._main_fb)
    depth = np.frombuffer(GL.glReadPixels(0, 0, width, height, GL.GL_DEPTH_COMPONENT, GL.GL_FLOAT), np.float32)
    color = np.frombuffer(GL.glReadPixels(0, 0, width, height, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE), np.uint8)
    return color.reshape(height, width, 4)[::-1], depth.reshape(height, width)[::-1]


def linear_depth(window_depth: np.ndarray, znear: float = ZNEAR_M, zfar: float = ZFAR_M) -> np.ndarray:
    """Camera z in metres from OpenGL window depth in [0, 1] (0 where the depth is 1: nothing drawn).

    >>> [round(float(z), 4) for z in linear_depth(np.array([0.0, 1.0], np.float32))]
    [0.05, 0.0]
    """
    d = np.asarray(window_depth, np.float32)
    n, f = np.float32(znear), np.float32(zfar)
    ndc = d * np.float32(2) - np.float32(1)
    z = (np.float32(2) * n * f) / (f + n - ndc * (f - n))
    return np.where(d < 1.0, z, np.float32(0)).astype(np.float32, copy=False)


_SHARED: Renderer | None = None


def get_renderer() -> Renderer:
    """The module's shared :class:`Renderer` (created on first use)."""
    global _SHARED
    if _SHARED is None or _SHARED._r is None:
        _SHARED = Renderer()
    return _SHARED


def _check_size(width, height) -> tuple[int, int]:
    w, h = int(width), int(height)
    if w <= 0 or h <= 0 or w > 16384 or h > 16384:
        raise ValueError(f"render size must be 1..16384 pixels each way, got {width}x{height}")
    return w, h


def gl_camera_pose(cam_from_floor: np.ndarray) -> np.ndarray:
    """The OpenGL camera pose in the floor frame (pyrender's camera node pose).

    Parameters
    ----------
    cam_from_floor : ndarray of shape (4, 4)
        Floor frame to OpenCV camera frame.

    Returns
    -------
    ndarray of shape (4, 4) and dtype float64
        ``floor_from_glcam``: maps OpenGL camera points (x right, y up,
        z backward) to floor points.

    >>> pose = gl_camera_pose(np.eye(4))
    >>> (pose @ [0, 0, -1, 1]).tolist()   # GL looks down -z = OpenCV +z
    [0.0, 0.0, 1.0, 1.0]
    """
    T = np.asarray(cam_from_floor, dtype=np.float64)
    if T.shape != (4, 4):
        raise ValueError(f"`cam_from_floor` must have shape (4, 4), got {T.shape}")
    floor_from_cv = np.linalg.inv(T)
    return floor_from_cv @ _CV_FROM_GL


def intrinsics_camera(K: np.ndarray, *, scale: float = 1.0, offset_px=(0.0, 0.0), znear: float = ZNEAR_M,
                      zfar: float = ZFAR_M):
    """A pyrender IntrinsicsCamera equivalent to OpenCV's ``K``.

    Parameters
    ----------
    K : ndarray of shape (3, 3)
        OpenCV intrinsics for the output image (skew is ignored).
    scale : float
        Render resolution over output resolution (supersampling factor).
    offset_px : (float, float)
        Output pixels of extra canvas left and above the image (the principal
        point moves by this much).

    The half-pixel shift maps OpenCV pixel centres (integers) onto OpenGL
    pixel centres (integers + 0.5), before and after scaling.
    """
    pyrender = _pyrender()
    K = np.asarray(K, dtype=np.float64)
    fx, fy = K[0, 0] * scale, K[1, 1] * scale
    cx = (K[0, 2] + offset_px[0] + 0.5) * scale
    cy = (K[1, 2] + offset_px[1] + 0.5) * scale
    return pyrender.IntrinsicsCamera(fx, fy, cx, cy, znear=znear, zfar=zfar)


def downsample_box(img: np.ndarray, s: int) -> np.ndarray:
    """Mean over ``s x s`` blocks: (H*s, W*s[, C]) -> (H, W[, C]) float32.

    >>> downsample_box(np.arange(16, dtype=np.float32).reshape(4, 4), 2).tolist()
    [[2.5, 4.5], [10.5, 12.5]]
    """
    x = np.ascontiguousarray(img, dtype=np.float32)
    if s == 1:
        return x
    H, W = x.shape[0] // s, x.shape[1] // s
    # INTER_AREA with an integer factor is exactly the block mean (and much faster than numpy)
    return cv2.resize(x[: H * s, : W * s], (W, H), interpolation=cv2.INTER_AREA)


def floor_xy_from_pixels(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    """Where each pixel's ray (pinhole, pixel centre) meets the floor plane z = 0.

    Returns
    -------
    floor_xy_m : ndarray of shape (H, W, 2) and dtype float32
        Floor point per pixel (NaN where the ray misses the floor).
    hits : ndarray of shape (H, W) and dtype bool
        Whether the ray meets the floor in front of the camera.
    """
    w, h = camera.size_wh
    # the ray direction in the floor frame is affine in (u, v): M @ (u, v, 1) with M = R^T K^-1
    M = camera.R.T @ np.linalg.inv(camera.K)
    c = camera.center_floor_m
    u = np.arange(w, dtype=np.float64)[None, :]
    v = np.arange(h, dtype=np.float64)[:, None]
    dz = M[2, 0] * u + M[2, 1] * v + M[2, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (-c[2] / dz).astype(np.float32)
    hits = np.isfinite(t) & (t > 0)
    t[~hits] = np.nan
    x = ((M[0, 0] * u + M[0, 1] * v + M[0, 2]).astype(np.float32) * t) + np.float32(c[0])
    y = ((M[1, 0] * u + M[1, 1] * v + M[1, 2]).astype(np.float32) * t) + np.float32(c[1])
    return np.stack([x, y], axis=-1), hits


def _distortion_maps(camera: Camera):
    """Remap tables from the pinhole render to the distorted image, plus the canvas it needs.

    Returns ``None`` when the camera has no distortion; otherwise
    ``(map_x, map_y, (left, top, width, height))`` where the pinhole canvas
    has ``left``/``top`` extra output pixels before the image.
    """
    if not np.any(camera.dist_coeffs != 0):
        return None
    key = (np.asarray(camera.K, np.float64).tobytes(), np.asarray(camera.dist_coeffs, np.float64).tobytes(),
           tuple(camera.size_wh))
    if _DIST_CACHE.get("key") == key:
        return _DIST_CACHE["maps"]
    maps = _compute_distortion_maps(camera)
    _DIST_CACHE.update(key=key, maps=maps)
    return maps


_DIST_CACHE: dict = {}


def _compute_distortion_maps(camera: Camera):
    w, h = camera.size_wh
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    pts = np.stack([u.ravel(), v.ravel()], 1).reshape(-1, 1, 2)
    und = cv2.undistortPoints(
        pts, camera.K, camera.dist_coeffs, R=None, P=camera.K,
        criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 40, 1e-7),
    ).reshape(h, w, 2)
    lo = np.floor(np.nanmin(und.reshape(-1, 2), axis=0)) - 2
    hi = np.ceil(np.nanmax(und.reshape(-1, 2), axis=0)) + 2
    left, top = int(max(0.0, -lo[0])), int(max(0.0, -lo[1]))
    cw = int(min(max(hi[0] + 1, w), 3 * w)) + left
    ch = int(min(max(hi[1] + 1, h), 3 * h)) + top
    map_x = (und[..., 0] + left).astype(np.float32)
    map_y = (und[..., 1] + top).astype(np.float32)
    return map_x, map_y, (left, top, cw, ch)


# --- furniture renders --------------------------------------------------------------


def _as_unit_rgb(color) -> np.ndarray:
    c = np.asarray(color, dtype=np.float64)
    if c.shape != (3,):
        raise ValueError(f"`color_rgb` must be 3 numbers, got {color}")
    if c.max() > 1.0:
        c = c / 255.0
    return np.clip(c, 0.0, 1.0)


def _pyrender_mesh(pyrender, obj: RenderObject):
    mesh = obj.mesh
    if obj.color_rgb is not None:
        c = _as_unit_rgb(obj.color_rgb)
        mat = pyrender.MetallicRoughnessMaterial(
            baseColorFactor=[*c, 1.0], metallicFactor=0.0, roughnessFactor=0.8
        )
        return pyrender.Mesh.from_trimesh(mesh, material=mat, smooth=False)
    # keep the mesh's vertex / face colours
    return pyrender.Mesh.from_trimesh(mesh, smooth=False)


def _floor_quad(pyrender, x0, y0, x1, y1, albedo=0.5, texture=None):
    """A pyrender floor rectangle at z = 0, normal +z, uv spanning [0, 1]."""
    pos = np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]], dtype=np.float32)
    nrm = np.tile(np.array([0, 0, 1], np.float32), (4, 1))
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float32)
    idx = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)
    mat = pyrender.MetallicRoughnessMaterial(
        baseColorFactor=[albedo, albedo, albedo, 1.0], metallicFactor=0.0, roughnessFactor=1.0,
        baseColorTexture=texture,
    )
    prim = pyrender.Primitive(positions=pos, normals=nrm, texcoord_0=uv, indices=idx, material=mat)
    return pyrender.Mesh([prim])


def _key_light_pose(direction_floor) -> np.ndarray:
    """Node pose whose -z axis is ``direction_floor``."""
    d = np.asarray(direction_floor, dtype=np.float64)
    z = -d / np.linalg.norm(d)
    a = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, 0], T[:3, 1], T[:3, 2] = x, y, z
    return T


_FLOOR_XY_CACHE: dict = {}


def _pixel_floor_xy(camera: Camera, dist):
    """Floor point of every output pixel (through the lens when ``dist`` is given), cached for the last camera."""
    key = (np.asarray(camera.K, np.float64).tobytes(), np.asarray(camera.dist_coeffs, np.float64).tobytes(),
           np.asarray(camera.cam_from_floor, np.float64).tobytes(), tuple(camera.size_wh))
    if _FLOOR_XY_CACHE.get("key") == key:
        return _FLOOR_XY_CACHE["value"]
    if dist is None:
        xy, hits = floor_xy_from_pixels(camera)
    else:  # the undistorted (pinhole) position of each pixel is the remap table minus the canvas offset
        map_x, map_y, (left, top, _, _) = dist
        u = map_x.astype(np.float64) - left
        v = map_y.astype(np.float64) - top
        M = camera.R.T @ np.linalg.inv(camera.K)
        c = camera.center_floor_m
        rays = [M[i, 0] * u + M[i, 1] * v + M[i, 2] for i in range(3)]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = -c[2] / rays[2]
        hits = np.isfinite(t) & (t > 0)
        t = np.where(hits, t, np.nan)
        xy = np.stack([(rays[0] * t + c[0]), (rays[1] * t + c[1])], axis=-1).astype(np.float32)
    _FLOOR_XY_CACHE.update(key=key, value=(xy, hits))
    return xy, hits


class _FloorRaster:
    """A metric raster on the floor plane and its lookup from image pixels."""

    def __init__(self, camera: Camera, xy_all: np.ndarray, pad_m: float, res_m: float = 0.01, dist=None):
        x0, y0 = xy_all.min(0) - pad_m
        x1, y1 = xy_all.max(0) + pad_m
        n = ((x1 - x0) / res_m + 1) * ((y1 - y0) / res_m + 1)
        if n > 4_000_000:  # keep the raster small for huge layouts
            res_m *= float(np.sqrt(n / 4_000_000))
        self.x0, self.y0, self.res_m = float(x0), float(y0), float(res_m)
        self.nx = int(np.ceil((x1 - x0) / res_m)) + 1
        self.ny = int(np.ceil((y1 - y0) / res_m)) + 1
        xy, hits = _pixel_floor_xy(camera, dist)
        self.map_x = np.where(hits, (xy[..., 0] - x0) / res_m, -10).astype(np.float32)
        self.map_y = np.where(hits, (xy[..., 1] - y0) / res_m, -10).astype(np.float32)

    def zeros(self) -> np.ndarray:
        return np.zeros((self.ny, self.nx), np.float32)

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        """Floor points (n, 2) to raster coordinates, 4 fractional bits (for cv2's ``shift=4``)."""
        return np.round((np.asarray(xy) - [self.x0, self.y0]) / self.res_m * 16).astype(np.int32)

    def sample(self, raster: np.ndarray, border: float = 0.0) -> np.ndarray:
        """The raster seen through the camera, (H, W) float32 (``border`` off the raster)."""
        return cv2.remap(raster, self.map_x, self.map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                         borderValue=float(border))


def _contact_raster(fr: _FloorRaster, world_verts, *, blur_m: float) -> np.ndarray:
    """Occlusion of the floor by what stands on it: blurred footprints near the floor, in [0, 1]."""
    occ = fr.zeros()
    for v in world_verts:
        if v[:, 2].min() > 0.3:  # floating (stacked) objects make no contact shadow on the floor
            continue
        low = v[v[:, 2] < max(0.5, v[:, 2].min() + 0.05)]
        if len(low) < 3:
            continue
        hull = cv2.convexHull(fr.to_px(low[:, :2]).reshape(-1, 1, 2))
        layer = fr.zeros()
        cv2.fillConvexPoly(layer, hull, 1.0, lineType=cv2.LINE_AA, shift=4)
        occ = np.maximum(occ, layer)
    sigma = blur_m / fr.res_m
    return cv2.GaussianBlur(occ, (0, 0), sigmaX=sigma, sigmaY=sigma, borderType=cv2.BORDER_CONSTANT)


def _shadow_raster(fr: _FloorRaster, world_tris, direction, *, penumbra_m: float) -> np.ndarray:
    """Hard shadow of the triangles on the floor plane along ``direction``, softened; in [0, 1]."""
    d = np.asarray(direction, np.float64)
    d = d / np.linalg.norm(d)
    occ = fr.zeros()
    for tris in world_tris:  # (m, 3, 3)
        z = np.maximum(tris[..., 2], 0.0)
        proj = tris[..., :2] - d[:2] * (z / d[2])[..., None]  # slide each vertex down the light ray to z = 0
        pts = fr.to_px(proj.reshape(-1, 2)).reshape(-1, 3, 2)
        for tri in pts:
            cv2.fillConvexPoly(occ, tri, 1.0, lineType=cv2.LINE_8, shift=4)
    if penumbra_m > 0:
        sigma = penumbra_m / fr.res_m
        occ = cv2.GaussianBlur(occ, (0, 0), sigmaX=sigma, sigmaY=sigma, borderType=cv2.BORDER_CONSTANT)
    return occ


def _unpremultiply(premult: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """Straight colour from premultiplied colour (0 where alpha is 0), float32."""
    inv = np.zeros_like(alpha, dtype=np.float32)
    np.divide(np.float32(1), alpha, out=inv, where=alpha > 0)
    return (premult * inv[..., None]).astype(np.float32, copy=False)


def _canvas_crop(camera: Camera, world_verts, left: int, top: int, cw: int, ch: int):
    """Pixel box ``(x0, y0, x1, y1)`` of the pinhole canvas the objects can cover (the whole canvas when
    some vertex is behind the camera; an empty box when they are all off the canvas)."""
    v = np.concatenate(world_verts, 0)
    pc = v @ camera.R.T + camera.t
    if np.any(pc[:, 2] <= ZNEAR_M):
        return 0, 0, cw, ch
    K = camera.K
    u = K[0, 0] * pc[:, 0] / pc[:, 2] + K[0, 1] * pc[:, 1] / pc[:, 2] + K[0, 2] + left
    vv = K[1, 1] * pc[:, 1] / pc[:, 2] + K[1, 2] + top
    x0 = int(np.clip(np.floor(u.min()) - 3, 0, cw))
    x1 = int(np.clip(np.ceil(u.max()) + 4, 0, cw))
    y0 = int(np.clip(np.floor(vv.min()) - 3, 0, ch))
    y1 = int(np.clip(np.ceil(vv.max()) + 4, 0, ch))
    return x0, y0, x1, y1


def _lambert_ratio(light: "Lighting", occ: np.ndarray) -> np.ndarray:
    """sRGB ratio of a matte floor's shade with the key light blocked by ``occ`` over unblocked."""
    d = np.asarray(light.key_dir_floor, np.float64)
    cos = -d[2] / np.linalg.norm(d)
    direct = light.key_intensity * cos / np.pi  # pyrender's Lambert term: albedo / pi * E * cos
    amb = light.ambient
    lin = (amb + direct * (1.0 - occ)) / max(amb + direct, 1e-9)
    return np.power(np.clip(lin, 0, 1), 1 / 2.2).astype(np.float32)  # pyrender outputs x ** (1 / 2.2)


def render_objects(
    camera: Camera,
    objects,
    *,
    light: Lighting = DEFAULT_LIGHTING,
    shadows: bool = True,
    shadow_method: str = "raster",
    self_shadows: bool = False,
    ssaa: int = 1,
    contact_strength: float = 0.45,
    contact_blur_m: float = 0.05,
    penumbra_m: float = 0.015,
    renderer: Renderer | None = None,
) -> RenderResult:
    """Render furniture with the photo's camera.

    Parameters
    ----------
    camera : Camera
        The photo's camera; the result has ``camera.size_wh``.
    objects : sequence of RenderObject
        What to render (may be empty).
    light : Lighting
        Key (directional) light plus ambient.
    shadows : bool
        Compute the key light's shadow on the floor (``shadow``). When
        False, ``shadow`` is all ones.
    shadow_method : {"raster", "pyrender"}
        ``"raster"``: every furniture triangle is projected along the light
        onto the floor plane and rasterised in a 1 cm floor raster, which is
        softened by ``penumbra_m`` and looked up per pixel; the ratio is the
        floor's Lambert shade with and without the key light there (fast and
        exact for a floor receiver). ``"pyrender"``: the floor plane is
        rendered with pyrender's directional shadow map with and without the
        furniture (made invisible, so both passes share one shadow frustum)
        and the ratio of the two taken (slow on a CPU renderer).
    self_shadows : bool
        Let the furniture shadow itself through pyrender's directional
        shadow map. Off by default: pyrender's fixed depth bias gives shadow
        acne (large blotchy semi-transparent rectangles on faces that are
        nearly parallel to the light), which looks worse than no self-shadow.
    ssaa : int
        Supersampling factor (1 to 4), on top of pyrender's 4x MSAA (which
        alone already antialiases edges; 2 for stills, about 2.5x slower).
    contact_strength, contact_blur_m : float
        Darkness (0..1) and blur radius (metres) of the contact shadow.
    penumbra_m : float
        Blur of the raster shadow's edge, metres.
    renderer : Renderer or None
        Renderer to use; the module's shared one by default.

    Returns
    -------
    RenderResult

    Raises
    ------
    RenderError
        When EGL cannot start.
    ValueError
        For a bad ``ssaa``, ``shadow_method`` or object.
    """
    if int(ssaa) != ssaa or not 1 <= ssaa <= 4:
        raise ValueError(f"`ssaa` must be an integer from 1 to 4, got {ssaa}")
    if shadow_method not in ("raster", "pyrender"):
        raise ValueError(f"`shadow_method` must be 'raster' or 'pyrender', got {shadow_method!r}")
    ssaa = int(ssaa)
    objects = list(objects)
    for i, o in enumerate(objects):
        if not isinstance(o, RenderObject):
            raise ValueError(f"objects[{i}] must be a RenderObject, got {type(o).__name__}")
    pyrender = _pyrender()
    r = renderer if renderer is not None else get_renderer()
    w, h = camera.size_wh
    ones = np.ones((h, w), np.float32)
    if not objects:
        z = np.zeros((h, w), np.float32)
        return RenderResult(np.zeros((h, w, 3), np.float32), z, z.copy(), ones, ones.copy())

    dist = _distortion_maps(camera)
    left, top, cw, ch = (0, 0, w, h) if dist is None else dist[2]

    world_verts, world_tris = [], []
    for o in objects:
        v = np.asarray(o.mesh.vertices, dtype=np.float64) @ o.floor_from_object[:3, :3].T + o.floor_from_object[:3, 3]
        world_verts.append(v)
        world_tris.append(v[np.asarray(o.mesh.faces)])
    # only the part of the pinhole canvas that the objects cover is rendered
    x0c, y0c, x1c, y1c = _canvas_crop(camera, world_verts, left, top, cw, ch)
    crop_w, crop_h = x1c - x0c, y1c - y0c

    color = np.zeros((h, w, 3), np.float32)
    alpha = np.zeros((h, w), np.float32)
    depth = np.zeros((h, w), np.float32)
    scene = pyrender.Scene(bg_color=[0.0, 0.0, 0.0, 0.0],
                           ambient_light=list(light.ambient * np.asarray(light.ambient_rgb, float)))
    cam_node = scene.add(intrinsics_camera(camera.K, scale=ssaa, offset_px=(left - x0c, top - y0c)),
                         pose=gl_camera_pose(camera.cam_from_floor))
    scene.add(pyrender.DirectionalLight(color=np.asarray(light.key_rgb, float), intensity=light.key_intensity),
              pose=_key_light_pose(light.key_dir_floor))
    meshes = []
    for o in objects:
        m = _pyrender_mesh(pyrender, o)
        scene.add(m, pose=o.floor_from_object)
        meshes.append(m)

    if crop_w > 0 and crop_h > 0:
        # colour, coverage and depth: furniture alone over a transparent background
        flags = pyrender.RenderFlags.RGBA | (pyrender.RenderFlags.SHADOWS_DIRECTIONAL if shadows and self_shadows else 0)
        col, wdep = r.render_raw(scene, (crop_w * ssaa, crop_h * ssaa), flags)
        # pyrender resolves 4x MSAA over a (0, 0, 0, 0) background: rgb comes premultiplied
        col = np.ascontiguousarray(col)
        a_c = downsample_box(col[..., 3], ssaa) * np.float32(1 / 255)
        pm_c = downsample_box(col[..., :3], ssaa) * np.float32(1 / 255)
        dep = linear_depth(np.ascontiguousarray(wdep))
        if ssaa > 1:
            hit = (dep > 0).astype(np.float32)
            d_c = downsample_box(dep, ssaa) / np.maximum(downsample_box(hit, ssaa), 1e-6)
            del hit
        else:
            d_c = dep
        del col, wdep, dep
        if dist is None:  # the canvas is the image: paste the crop
            sl = (slice(y0c, y1c), slice(x0c, x1c))
            alpha[sl], depth[sl] = a_c, d_c
            color[sl] = _unpremultiply(pm_c, a_c)
        else:  # warp the crop with the lens: premultiplied colour, so edges stay alpha-correct
            mx, my = dist[0] - np.float32(x0c), dist[1] - np.float32(y0c)

            def warp(a, interp=cv2.INTER_LINEAR):
                return cv2.remap(np.ascontiguousarray(a, dtype=np.float32), mx, my, interp,
                                 borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)

            pm_d = warp(pm_c)
            alpha = warp(a_c)
            color = _unpremultiply(pm_d, alpha)
            depth = warp(d_c, cv2.INTER_NEAREST)

    shadow = None
    if shadows and shadow_method == "pyrender":
        allv = np.concatenate(world_verts, 0)
        d = np.asarray(light.key_dir_floor, float)
        reach = allv[:, 2].max() * np.linalg.norm(d[:2]) / -d[2] + 0.5
        (x0, y0), (x1, y1) = allv[:, :2].min(0) - reach, allv[:, :2].max(0) + reach
        floor_node = scene.add(_floor_quad(pyrender, x0, y0, x1, y1))
        cam_node.camera = intrinsics_camera(camera.K, offset_px=(left, top))  # soft anyway: output resolution
        fl = pyrender.RenderFlags.SHADOWS_DIRECTIONAL
        col_b, dep_b = r.render(scene, (cw, ch), fl)  # floor + furniture
        for m in meshes:
            m.is_visible = False
        col_a, dep_a = r.render(scene, (cw, ch), fl)  # floor alone, same shadow frustum
        for m in meshes:
            m.is_visible = True
        scene.remove_node(floor_node)
        furn = (dep_b > 0) & ((dep_a <= 0) | (dep_b < dep_a * (1 - 1e-5) - 1e-5))
        ia = col_a.sum(-1, dtype=np.float32)
        ib = col_b.sum(-1, dtype=np.float32)
        shadow = np.where((dep_a > 0) & ~furn, np.minimum(ib / np.maximum(ia, 1.0), 1.0), 1.0).astype(np.float32)
        if dist is not None:
            shadow = cv2.remap(shadow, dist[0], dist[1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=1.0)

    allxy = np.concatenate([v[:, :2] for v in world_verts], 0)
    d = np.asarray(light.key_dir_floor, float)
    reach = float(max(v[:, 2].max() for v in world_verts)) * np.linalg.norm(d[:2]) / -d[2]
    fr = _FloorRaster(camera, allxy, pad_m=max(4 * contact_blur_m, 3 * penumbra_m) + reach + 0.05, dist=dist)
    # both ratios are worked out on the (small) floor raster, then looked up per pixel
    if shadows and shadow is None:
        shadow = fr.sample(_lambert_ratio(light, _shadow_raster(fr, world_tris, d, penumbra_m=penumbra_m)), border=1.0)
    if shadow is None:
        shadow = ones
    contact = ones
    if contact_strength > 0:
        occ = _contact_raster(fr, world_verts, blur_m=contact_blur_m)
        contact = fr.sample((1.0 - contact_strength * np.clip(occ, 0, 1)).astype(np.float32), border=1.0)
    return RenderResult(
        color=np.clip(color, 0, 1, out=color) if color.dtype == np.float32 else np.clip(color, 0, 1).astype(np.float32),
        alpha=np.clip(alpha, 0, 1, out=alpha),
        depth_m=depth.astype(np.float32, copy=False),
        shadow=np.clip(shadow, 0, 1, out=shadow) if shadow is not ones else shadow,
        contact=np.asarray(contact, np.float32),
    )


# --- generic textured surfaces (used by the synthetic room generator) --------------


@dataclass(frozen=True, eq=False)
class Surface:
    """A triangle mesh in the floor frame with a simple matte material.

    Parameters
    ----------
    positions_m : ndarray of shape (n, 3)
        Vertices in the floor frame, metres.
    normals : ndarray of shape (n, 3)
        Unit vertex normals (the lit side).
    indices : ndarray of shape (m, 3)
        Triangles, counter-clockwise seen from the lit side.
    base_rgb : (float, float, float)
        Base colour factor in [0, 1] (multiplies texture and vertex colours).
    vertex_rgb : ndarray of shape (n, 3) or None
        Per-vertex colour in [0, 1] (a linear multiplier after lighting).
    texcoord : ndarray of shape (n, 2) or None
        Texture coordinates (texture repeats outside [0, 1]).
    texture_rgb : ndarray of shape (th, tw, 3) and dtype uint8, or None
        sRGB texture.
    in_mask : bool
        Whether the surface counts in the mask pass of :func:`render_surfaces`.
    roughness : float
        PBR roughness (1 = fully matte).
    """

    positions_m: np.ndarray
    normals: np.ndarray
    indices: np.ndarray
    base_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    vertex_rgb: np.ndarray | None = None
    texcoord: np.ndarray | None = None
    texture_rgb: np.ndarray | None = None
    in_mask: bool = False
    roughness: float = 0.9

    def __post_init__(self):
        n = np.asarray(self.positions_m).shape
        if len(n) != 2 or n[1] != 3:
            raise ValueError(f"`positions_m` must have shape (n, 3), got {n}")
        if np.asarray(self.normals).shape != n:
            raise ValueError(f"`normals` must have shape {n}, got {np.asarray(self.normals).shape}")
        if self.texture_rgb is not None and self.texcoord is None:
            raise ValueError("a Surface with `texture_rgb` needs `texcoord`")


@dataclass(frozen=True)
class SceneLights:
    """Lights for :func:`render_surfaces`.

    ``directional`` holds ``(direction_floor (3,), intensity, rgb)`` tuples,
    ``point`` holds ``(position_floor_m (3,), intensity_cd, rgb)`` tuples.
    """

    ambient_rgb: tuple[float, float, float] = (0.3, 0.3, 0.3)
    directional: tuple = ()
    point: tuple = ()


def _surface_mesh(pyrender, s: Surface):
    tex = None
    if s.texture_rgb is not None:
        img = np.asarray(s.texture_rgb, dtype=np.uint8)
        rgba = np.full(img.shape[:2] + (4,), 255, np.uint8)  # RGBA rows are 4-byte aligned whatever the width
        rgba[..., :3] = img
        tex = pyrender.Texture(source=rgba, source_channels="RGBA")
    mat = pyrender.MetallicRoughnessMaterial(
        baseColorFactor=[*np.clip(np.asarray(s.base_rgb, float), 0, 1), 1.0],
        metallicFactor=0.0, roughnessFactor=float(s.roughness), baseColorTexture=tex, doubleSided=True,
    )
    kw = {}
    if s.vertex_rgb is not None:
        vc = np.ones((len(s.positions_m), 4), np.float32)
        vc[:, :3] = s.vertex_rgb
        kw["color_0"] = vc
    if s.texcoord is not None:
        kw["texcoord_0"] = np.asarray(s.texcoord, np.float32)
    prim = pyrender.Primitive(
        positions=np.asarray(s.positions_m, np.float32), normals=np.asarray(s.normals, np.float32),
        indices=np.asarray(s.indices, np.uint32), material=mat, **kw,
    )
    return pyrender.Mesh([prim])


def render_surfaces(camera: Camera, surfaces, *, lights: SceneLights = SceneLights(), ssaa: int = 2,
                    mask: bool = True, renderer: Renderer | None = None):
    """Render textured surfaces with the camera (pinhole; distortion is not applied here).

    Parameters
    ----------
    camera : Camera
        Output size is ``camera.size_wh``.
    surfaces : sequence of Surface
    lights : SceneLights
    ssaa : int
        Supersampling factor (1 to 4); the frame is box filtered down.
    mask : bool
        Also render the coverage of the surfaces with ``in_mask`` (a flat
        label pass, occlusion included).

    Returns
    -------
    rgb : ndarray of shape (H, W, 3) and dtype float32
        sRGB colour in [0, 1].
    mask_coverage : ndarray of shape (H, W) and dtype float32, or None
        Fraction of each pixel covered by visible ``in_mask`` surfaces
        (from a flat label pass, supersampled like the colour, with 4x MSAA).
    """
    if int(ssaa) != ssaa or not 1 <= ssaa <= 4:
        raise ValueError(f"`ssaa` must be an integer from 1 to 4, got {ssaa}")
    ssaa = int(ssaa)
    pyrender = _pyrender()
    r = renderer if renderer is not None else get_renderer()
    w, h = camera.size_wh
    scene = pyrender.Scene(bg_color=[0.0, 0.0, 0.0, 1.0], ambient_light=list(lights.ambient_rgb))
    scene.add(intrinsics_camera(camera.K, scale=ssaa), pose=gl_camera_pose(camera.cam_from_floor))
    for d, inten, rgb in lights.directional:
        scene.add(pyrender.DirectionalLight(color=np.asarray(rgb, float), intensity=float(inten)), pose=_key_light_pose(d))
    for p, inten, rgb in lights.point:
        T = np.eye(4)
        T[:3, 3] = p
        scene.add(pyrender.PointLight(color=np.asarray(rgb, float), intensity=float(inten)), pose=T)
    nodes = []
    for s in surfaces:
        nodes.append((scene.add(_surface_mesh(pyrender, s)), s.in_mask))
    size_ss = (w * ssaa, h * ssaa)
    col, _ = r.render(scene, size_ss, 0)
    rgb = downsample_box(col, ssaa) * np.float32(1 / 255)
    cov = None
    if mask:
        # the label pass at the same size (no framebuffer reallocation), box filtered like the colour
        seg_map = {n: ((255, 255, 255) if m else (0, 0, 0)) for n, m in nodes}
        seg, _ = r.render(scene, size_ss, pyrender.RenderFlags.SEG, seg_map)
        cov = downsample_box(seg[..., 0], ssaa) * np.float32(1 / 255)
    return rgb, cov


# --- board alignment ----------------------------------------------------------------


class BoardAlignmentError(RenderError):
    """The virtual board cannot be measured in the render (corners off the image)."""


def board_mesh(cols: int, rows: int, square_m: float, margin_squares: float = 1.0) -> trimesh.Trimesh:
    """The printed checkerboard as flat coloured quads in the floor frame (z = 0, normal +z).

    The first inner corner is at the origin, x along the first row; the
    square just below and left of the origin is black; a white margin of
    ``margin_squares`` squares surrounds the squares.

    Returns
    -------
    trimesh.Trimesh
        ``(cols + 3) * (rows + 3)`` quads, face colours black or white.

    >>> m = board_mesh(3, 2, 0.5)
    >>> np.round(m.bounds, 6).tolist()
    [[-1.0, -1.0, 0.0], [2.0, 1.5, 0.0]]
    """
    s, mg = float(square_m), float(margin_squares) * float(square_m)
    xs = np.concatenate([[-s - mg], -s + s * np.arange(cols + 2), [cols * s + mg]])
    ys = np.concatenate([[-s - mg], -s + s * np.arange(rows + 2), [rows * s + mg]])
    verts, faces, cols_rgba = [], [], []
    for j in range(len(ys) - 1):
        for i in range(len(xs) - 1):
            inside = 1 <= i <= cols + 1 and 1 <= j <= rows + 1
            black = inside and (i - 1 + j - 1) % 2 == 0
            k = len(verts)
            verts += [(xs[i], ys[j], 0), (xs[i + 1], ys[j], 0), (xs[i + 1], ys[j + 1], 0), (xs[i], ys[j + 1], 0)]
            faces += [(k, k + 1, k + 2), (k, k + 2, k + 3)]
            c = (0, 0, 0, 255) if black else (255, 255, 255, 255)
            cols_rgba += [c, c]
    return trimesh.Trimesh(np.array(verts, float), np.array(faces), face_colors=np.array(cols_rgba, np.uint8),
                           process=False)


def board_alignment_px(camera: Camera, board, *, ssaa: int | None = None, renderer: Renderer | None = None,
                       return_errors: bool = False):
    """How well a virtual copy of the board, rendered with ``camera``, lines up with the detected corners.

    The board is rendered (through the same path as the furniture: pinhole
    render, supersampling, warp with the camera's distortion) as flat black
    and white squares at the recovered pose; its inner corners are measured
    in the render with ``cv2.cornerSubPix`` (started from the camera's own
    projection of the corners, not from the detection) and compared with
    ``board.corners_px``.

    Parameters
    ----------
    camera : Camera
        The recovered camera (distortion included).
    board : pipeline.scene.Board
        The detected board (``corners_px`` row-major, see ``Board``).
    ssaa : int or None
        Supersampling of the render; None picks 2 up to 4 Mpx, else 1.
    return_errors : bool
        Also return the per-corner error vectors.

    Returns
    -------
    float
        RMS distance in pixels between the corners measured in the render
        and the detected corners. With ``return_errors``:
        ``(rms_px, errors_px)`` with ``errors_px`` of shape (n, 2).

    Raises
    ------
    BoardAlignmentError
        When some board corner projects outside the image or behind the camera.
    """
    w, h = camera.size_wh
    obj = board.object_points_m()
    start = camera.project(obj)
    if not np.all(np.isfinite(start)) or np.any(start < 2) or np.any(start[:, 0] > w - 3) or np.any(start[:, 1] > h - 3):
        raise BoardAlignmentError(
            "the board's corners project outside the image with this camera; the camera does not fit the board "
            "(check the camera file and --board)"
        )
    if ssaa is None:
        ssaa = 2 if w * h <= 4_000_000 else 1
    rr = render_objects(camera, [RenderObject(board_mesh(board.cols, board.rows, board.square_m), np.eye(4))],
                        light=Lighting(key_intensity=0.0, ambient=1.0), shadows=False, contact_strength=0.0,
                        ssaa=ssaa, renderer=renderer)
    gray = (rr.color.mean(-1) * rr.alpha).astype(np.float32)
    # the smallest projected square edge bounds the search window
    g = start.reshape(board.rows, board.cols, 2)
    edge = min(np.linalg.norm(np.diff(g, axis=0), axis=-1).min() if board.rows > 1 else np.inf,
               np.linalg.norm(np.diff(g, axis=1), axis=-1).min() if board.cols > 1 else np.inf)
    win = int(np.clip(0.35 * edge, 2, 12))
    pts = np.ascontiguousarray(start, np.float32).reshape(-1, 1, 2)
    measured = cv2.cornerSubPix(gray, pts.copy(), (win, win), (-1, -1),
                                (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 60, 1e-4)).reshape(-1, 2)
    err = measured.astype(np.float64) - np.asarray(board.corners_px, np.float64)
    rms = float(np.sqrt(np.mean(np.sum(err**2, axis=1))))
    return (rms, err) if return_errors else rms
