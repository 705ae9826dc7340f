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
    """

    key_dir_floor: tuple[float, float, float] = (0.3, 0.5, -1.0)
    key_intensity: float = 2.5
    ambient: float = 0.5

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
        A placement whose ``mesh`` names a mesh file gets that mesh (loaded
        with trimesh, its bounding box fitted to ``size_m``; it must already
        be z up with its front towards +y); otherwise the procedural shape
        of its class.

    Returns
    -------
    list of RenderObject
        In the order given; colours baked into the meshes.

    Raises
    ------
    RenderError
        When a placement's mesh file cannot be read.
    """
    from pipeline.meshes import fit_to_size, furniture_mesh

    out = []
    for p in placements:
        if p.mesh:
            try:
                m = trimesh.load(p.mesh, force="mesh")
            except Exception as e:
                raise RenderError(f"placement {p.id!r}: cannot read mesh {p.mesh!r} ({e}); check the path in the furniture list") from e
            m = fit_to_size(m, p.size_m)
            if p.color_rgb is not None:
                m.visual.face_colors = np.array([*(_as_unit_rgb(p.color_rgb) * 255), 255]).astype(np.uint8)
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
        if dist is None:
            xy, hits = floor_xy_from_pixels(camera)
        else:  # distorted camera: floor points of the pinhole canvas, warped like the colour
            map_x, map_y, (left, top, cw, ch) = dist
            K = camera.K.copy()
            K[0, 2] += left
            K[1, 2] += top
            canvas = Camera(K, np.zeros(5), (cw, ch), camera.cam_from_floor, camera.intrinsics_source)
            xy_c, _ = floor_xy_from_pixels(canvas)
            xy = cv2.remap(xy_c, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=np.nan)
            hits = np.isfinite(xy).all(-1)
        self.map_x = np.where(hits, (xy[..., 0] - x0) / res_m, -10).astype(np.float32)
        self.map_y = np.where(hits, (xy[..., 1] - y0) / res_m, -10).astype(np.float32)

    def zeros(self) -> np.ndarray:
        return np.zeros((self.ny, self.nx), np.float32)

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        """Floor points (n, 2) to raster coordinates, 4 fractional bits (for cv2's ``shift=4``)."""
        return np.round((np.asarray(xy) - [self.x0, self.y0]) / self.res_m * 16).astype(np.int32)

    def sample(self, raster: np.ndarray) -> np.ndarray:
        """The raster seen through the camera, (H, W) float32 (0 off the raster)."""
        return cv2.remap(raster, self.map_x, self.map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                         borderValue=0)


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
        Compute the key light's shadow on the floor (``shadow``) and let the
        furniture shadow itself. When False, ``shadow`` is all ones.
    shadow_method : {"raster", "pyrender"}
        ``"raster"``: every furniture triangle is projected along the light
        onto the floor plane and rasterised in a 1 cm floor raster, which is
        softened by ``penumbra_m`` and looked up per pixel; the ratio is the
        floor's Lambert shade with and without the key light there (fast and
        exact for a floor receiver). ``"pyrender"``: the floor plane is
        rendered with pyrender's directional shadow map with and without the
        furniture (made invisible, so both passes share one shadow frustum)
        and the ratio of the two taken (slow on a CPU renderer).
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

    scene = pyrender.Scene(bg_color=[0.0, 0.0, 0.0, 0.0], ambient_light=[light.ambient] * 3)
    cam_node = scene.add(intrinsics_camera(camera.K, scale=ssaa, offset_px=(left, top)),
                         pose=gl_camera_pose(camera.cam_from_floor))
    scene.add(pyrender.DirectionalLight(color=np.ones(3), intensity=light.key_intensity),
              pose=_key_light_pose(light.key_dir_floor))
    meshes, world_verts, world_tris = [], [], []
    for o in objects:
        m = _pyrender_mesh(pyrender, o)
        scene.add(m, pose=o.floor_from_object)
        meshes.append(m)
        v = np.asarray(o.mesh.vertices, dtype=np.float64) @ o.floor_from_object[:3, :3].T + o.floor_from_object[:3, 3]
        world_verts.append(v)
        world_tris.append(v[np.asarray(o.mesh.faces)])

    # colour, coverage and depth: furniture alone over a transparent background
    flags = pyrender.RenderFlags.RGBA | (pyrender.RenderFlags.SHADOWS_DIRECTIONAL if shadows else 0)
    col, dep = r.render(scene, (cw * ssaa, ch * ssaa), flags)
    # pyrender resolves 4x MSAA over a (0, 0, 0, 0) background: rgb comes premultiplied
    alpha = downsample_box(col[..., 3], ssaa) * np.float32(1 / 255)
    premult = downsample_box(col[..., :3], ssaa) * np.float32(1 / 255)
    safe_a = np.maximum(alpha, 1e-6)
    color = np.where(alpha[..., None] > 0, premult / safe_a[..., None], 0.0)
    hit = (dep > 0).astype(np.float32)
    depth = downsample_box(dep, ssaa) / np.maximum(downsample_box(hit, ssaa), 1e-6)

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
        mx, my = dist[0], dist[1]

        def warp(a, interp=cv2.INTER_LINEAR, border=0.0):
            return cv2.remap(np.ascontiguousarray(a, dtype=np.float32), mx, my, interp,
                             borderMode=cv2.BORDER_CONSTANT, borderValue=border)

        premult_d = warp(color * alpha[..., None])
        alpha = warp(alpha)
        color = np.where(alpha[..., None] > 0, premult_d / np.maximum(alpha[..., None], 1e-6), 0.0)
        depth = warp(depth, cv2.INTER_NEAREST)
        if shadow is not None:
            shadow = warp(shadow, border=1.0)

    allxy = np.concatenate([v[:, :2] for v in world_verts], 0)
    d = np.asarray(light.key_dir_floor, float)
    reach = float(max(v[:, 2].max() for v in world_verts)) * np.linalg.norm(d[:2]) / -d[2]
    fr = _FloorRaster(camera, allxy, pad_m=max(4 * contact_blur_m, 3 * penumbra_m) + reach + 0.05, dist=dist)
    if shadows and shadow is None:
        shadow = _lambert_ratio(light, fr.sample(_shadow_raster(fr, world_tris, d, penumbra_m=penumbra_m)))
    if shadow is None:
        shadow = ones
    contact = ones
    if contact_strength > 0:
        contact = 1.0 - contact_strength * np.clip(fr.sample(_contact_raster(fr, world_verts, blur_m=contact_blur_m)), 0, 1)
    return RenderResult(
        color=np.clip(color, 0, 1).astype(np.float32),
        alpha=np.clip(alpha, 0, 1).astype(np.float32),
        depth_m=depth.astype(np.float32),
        shadow=np.clip(shadow, 0, 1).astype(np.float32),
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
