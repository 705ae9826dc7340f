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
supersampling on top. Frames whose furniture crop exceeds 4 Mpx (at
``ssaa=1``) are rendered split: coverage and depth from a full-resolution
depth-only pass without MSAA (coverage softened by a 3x3 tent), colour from a
half-resolution 4x MSAA pass upsampled inside the silhouettes (about 3x
less CPU than one full-resolution MSAA pass; see ``render_objects(split=)``).

Determinism: pyrender walks a scene's lights in set order, which followed
memory addresses, so the order the shader summed the lights in (and a few
pixels' rounding) changed from run to run; nodes are added through
:func:`_scene_add`, whose hashes are insertion indices. With that, renders
are byte-identical across processes at llvmpipe's default thread count.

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
import threading
import weakref
from dataclasses import dataclass

import cv2
import numba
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
    "linear_albedo_mesh",
]

EGL_INSTALL_HINT = "apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libopengl0"

ZNEAR_M = 0.05
ZFAR_M = 200.0
SPLIT_MIN_PX = 4_000_000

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
    parts : tuple of pipeline.meshes.Part or None
        The procedural piece's parts with their PBR materials
        (:func:`pipeline.meshes.furniture_parts`); when given (and
        ``color_rgb`` is None) they are drawn instead of ``mesh``, which is
        then their union (for the crop, the shadows and the export).
    """

    mesh: trimesh.Trimesh
    floor_from_object: np.ndarray
    color_rgb: tuple[float, float, float] | None = None
    parts: tuple | None = None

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
        (:func:`pipeline.meshes.load_user_mesh`, turned by the placement's
        ``mesh_front`` and ``mesh_up``, which default to glTF's axes for glTF
        files and to z up and front +y for other formats; bounding box fitted
        to ``size_m``); otherwise the procedural shape of its class.

    Returns
    -------
    list of RenderObject
        In the order given; procedural pieces carry their parts and materials (``parts``), user meshes their
        own colours.

    Raises
    ------
    pipeline.meshes.MeshLoadError
        (a RenderError) when a placement's mesh file cannot be read; the message names the file.
    """
    from pipeline.meshes import furniture_mesh, furniture_parts, load_user_mesh, turned_furniture_mesh, turned_furniture_parts

    out = []
    for p in placements:
        if p.mesh:  # a user mesh keeps its own visuals
            m = load_user_mesh(p.mesh, p.size_m, front_axis=p.mesh_front, up_axis=p.mesh_up, color_rgb=p.color_rgb)
            out.append(RenderObject(linear_albedo_mesh(m), p.floor_from_object()))
        elif p.mesh_front or p.mesh_up:  # a procedural shape turned (a book standing on a shelf)
            turn = dict(front_axis=p.mesh_front, up_axis=p.mesh_up)
            parts = turned_furniture_parts(p.cls, p.size_m, p.color_rgb, **turn)
            out.append(RenderObject(turned_furniture_mesh(p.cls, p.size_m, p.color_rgb, **turn), p.floor_from_object(),
                                    parts=parts))
        else:
            parts = furniture_parts(p.cls, p.size_m, p.color_rgb)
            out.append(RenderObject(furniture_mesh(p.cls, p.size_m, p.color_rgb), p.floor_from_object(), parts=parts))
    return out


def linear_albedo_mesh(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` with its face or vertex colours (sRGB, as meshes and files give them) as linear albedo.

    The render is in linear light: pyrender multiplies vertex colours into the
    light as they are. A mesh whose ``metadata["albedo"]`` is ``"linear"``, or
    whose visual is not colours (textured PBR materials are linear already),
    is returned as it is; otherwise a new mesh (the cached one is not touched).
    """
    from pipeline.look import srgb_to_linear_u8

    vis = mesh.visual
    if mesh.metadata.get("albedo") == "linear" or not isinstance(vis, trimesh.visual.ColorVisuals):
        return mesh
    kw = {}
    if vis.kind == "face":
        fc = np.array(vis.face_colors, np.uint8)
        fc[:, :3] = srgb_to_linear_u8(fc[:, :3])
        kw["face_colors"] = fc
    elif vis.kind == "vertex":
        vc = np.array(vis.vertex_colors, np.uint8)
        vc[:, :3] = srgb_to_linear_u8(vc[:, :3])
        kw["vertex_colors"] = vc
    else:
        return mesh
    out = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False, **kw)
    out.metadata.update(mesh.metadata, albedo="linear")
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
        self.msaa = 4
        # framebuffers kept per sample count, each as large as the largest request so far; a smaller
        # request renders into its lower-left corner, so alternating sizes never reallocates
        self._fbs: dict[int, list] = {}
        inner = self._r._renderer
        inner._configure_main_framebuffer = lambda: self._configure_main_framebuffer(inner)

    _FB_ATTRS = ("_main_fb", "_main_cb", "_main_db", "_main_fb_ms", "_main_cb_ms", "_main_db_ms")

    def _configure_main_framebuffer(self, inner):
        """Stands in for pyrender's framebuffer set-up: ``self.msaa`` samples (0: none) instead of its fixed 4,
        and buffers reused across sizes."""
        from OpenGL import GL

        w, h = inner.viewport_width, inner.viewport_height
        fb = self._fbs.get(self.msaa)
        if fb is None or fb[-2] < w or fb[-1] < h:
            if fb is not None:
                _delete_framebuffer_set(fb)
            W, H = (w, h) if fb is None else (max(w, fb[-2]), max(h, fb[-1]))
            cb, db, cb_ms, db_ms = (int(x) for x in GL.glGenRenderbuffers(4))
            for rb, fmt in ((cb, GL.GL_RGBA), (db, GL.GL_DEPTH_COMPONENT24)):
                GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb)
                GL.glRenderbufferStorage(GL.GL_RENDERBUFFER, fmt, W, H)
            for rb, fmt in ((cb_ms, GL.GL_RGBA), (db_ms, GL.GL_DEPTH_COMPONENT24)):
                GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb)
                GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, self.msaa, fmt, W, H)
            fbo, fbo_ms = (int(x) for x in GL.glGenFramebuffers(2))
            for f, c, d in ((fbo, cb, db), (fbo_ms, cb_ms, db_ms)):
                GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, f)
                GL.glFramebufferRenderbuffer(GL.GL_DRAW_FRAMEBUFFER, GL.GL_COLOR_ATTACHMENT0, GL.GL_RENDERBUFFER, c)
                GL.glFramebufferRenderbuffer(GL.GL_DRAW_FRAMEBUFFER, GL.GL_DEPTH_ATTACHMENT, GL.GL_RENDERBUFFER, d)
            fb = [fbo, cb, db, fbo_ms, cb_ms, db_ms, W, H]
            self._fbs[self.msaa] = fb
        for name, v in zip(self._FB_ATTRS, fb):
            setattr(inner, name, v)
        inner._main_fb_dims = (w, h)  # what pyrender reads back: the lower-left w x h

    @property
    def size_wh(self) -> tuple[int, int]:
        return (self._r.viewport_width, self._r.viewport_height)

    def resize(self, width: int, height: int) -> None:
        """Set the viewport to ``width x height`` (the framebuffer follows on the next render)."""
        w, h = _check_size(width, height)
        self._r.viewport_width = w
        self._r.viewport_height = h

    def render(self, scene, size_wh: tuple[int, int], flags: int = 0, seg_node_map=None):
        """Render a pyrender scene at ``size_wh`` with 4x MSAA; returns ``(color uint8 (H, W, 3|4), depth float32 (H, W))``."""
        if self._r is None:
            raise RenderError("this Renderer was closed; create a new one")
        if tuple(size_wh) != self.size_wh:
            self.resize(*size_wh)
        self.msaa = 4
        return self._r.render(scene, flags=flags, seg_node_map=seg_node_map)

    def render_raw(self, scene, size_wh: tuple[int, int], flags: int = 0, *, msaa: int = 4):
        """Like :meth:`render`, but returns the raw buffers without pyrender's per-pixel post-processing.

        ``msaa`` is the multisample count (0 renders without MSAA: no resolve pass).

        Returns
        -------
        color : ndarray of shape (H, W, 4) and dtype uint8, or None
            RGBA, rows top to bottom (a flipped view of the GL buffer); None
            with ``RenderFlags.DEPTH_ONLY``.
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
        if msaa not in (0, 2, 4, 8):
            raise ValueError(f"`msaa` must be 0, 2, 4 or 8 samples, got {msaa}")
        self.msaa = int(msaa)
        inner = self._r._renderer
        depth_only = bool(flags & self._pyrender.RenderFlags.DEPTH_ONLY)
        inner._read_main_framebuffer = lambda scene_, flags_: _read_framebuffer_raw(
            inner, resolve=self.msaa > 0, color=not depth_only)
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
        for fb in self._fbs.values():
            _delete_framebuffer_set(fb)
        self._fbs = {}
        for name in self._FB_ATTRS:
            setattr(r._renderer, name, None)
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


def _delete_framebuffer_set(fb) -> None:
    from OpenGL import GL

    GL.glDeleteFramebuffers(2, [fb[0], fb[3]])
    GL.glDeleteRenderbuffers(4, [fb[1], fb[2], fb[4], fb[5]])


def _read_framebuffer_raw(inner, resolve: bool = True, color: bool = True):
    """Resolve pyrender's MSAA framebuffer (when ``resolve``) and read colour (when ``color``) and window depth."""
    from OpenGL import GL

    width, height = inner._main_fb_dims[0], inner._main_fb_dims[1]
    if resolve:
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, inner._main_fb_ms)
        GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, inner._main_fb)
        GL.glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL.GL_COLOR_BUFFER_BIT, GL.GL_LINEAR)
        GL.glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL.GL_DEPTH_BUFFER_BIT, GL.GL_NEAREST)
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, inner._main_fb)
    else:  # the "multisample" buffers have one sample: read them directly
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, inner._main_fb_ms)
    depth = np.frombuffer(GL.glReadPixels(0, 0, width, height, GL.GL_DEPTH_COMPONENT, GL.GL_FLOAT), np.float32)
    if not color:
        return None, depth.reshape(height, width)[::-1]
    rgba = np.frombuffer(GL.glReadPixels(0, 0, width, height, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE), np.uint8)
    return rgba.reshape(height, width, 4)[::-1], depth.reshape(height, width)[::-1]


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


_SHARED = threading.local()  # an EGL context is current in the thread that made it: one shared renderer per thread
# every shared renderer stays referenced for the life of the process: when a thread ends, its thread-local
# renderer would otherwise be finalised by pyrender's __del__, whose eglTerminate kills every other context
_KEPT_ALIVE: list = []


def get_renderer() -> Renderer:
    """The calling thread's shared :class:`Renderer` (created on its first use in that thread)."""
    r = getattr(_SHARED, "renderer", None)
    if r is None or r._r is None:
        r = _SHARED.renderer = Renderer()
        _KEPT_ALIVE.append(r)
    return r


_NODE_CLASS = None


def _scene_add(scene, obj, pose=None):
    """``scene.add(obj, pose=pose)`` with a node whose hash is its insertion index in ``scene``.

    pyrender keeps a scene's lights and meshes in sets and walks them in
    hash order; a default hash is the node's memory address, so the order in
    which the shader sums the lights changed from run to run, and with it
    the rounding of a few pixels (up to 3 levels in rooms lit by several
    lights). Insertion-index hashes make the order a function of the scene.
    """
    global _NODE_CLASS
    pyrender = _pyrender()
    if _NODE_CLASS is None:

        class _OrderedNode(pyrender.Node):
            def __hash__(self):
                return self._arlayout_index

        _NODE_CLASS = _OrderedNode
    index = getattr(scene, "_arlayout_nodes", 0)
    scene._arlayout_nodes = index + 1
    kind = ("light" if isinstance(obj, pyrender.light.Light) else "mesh" if isinstance(obj, pyrender.Mesh)
            else "camera")
    node = _NODE_CLASS(matrix=np.eye(4) if pose is None else np.asarray(pose, np.float64), **{kind: obj})
    node._arlayout_index = index
    scene.add_node(node)
    return node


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


def _pbr_material(pyrender, mat, textures: dict):
    """A pyrender material for a :class:`pipeline.meshes.Material`, its textures shared through ``textures``.

    ``baseColorFactor`` is the part's albedo decoded from sRGB to **linear** (glTF's meaning, and what
    pyrender's shader multiplies in linear light before it writes ``pow(colour, 1 / 2.2)``); the texture is
    an sRGB-encoded modulation around 1 (see :mod:`pipeline.meshes.textures`).
    """
    base_tex = normal_tex = None
    if mat.texture is not None:
        if mat.texture not in textures:
            from pipeline.meshes.textures import texture_maps

            albedo, normal = texture_maps(mat.texture)
            # bilinear within the nearest mipmap level: half the texel reads of trilinear filtering, on a CPU renderer
            # a tenth of the frame's time, and the textures' detail is small anyway
            sampler = pyrender.Sampler(magFilter=0x2601, minFilter=0x2701)  # GL_LINEAR, GL_LINEAR_MIPMAP_NEAREST
            textures[mat.texture] = (pyrender.Texture(source=np.array(albedo), source_channels="RGBA", sampler=sampler),
                                     pyrender.Texture(source=np.array(normal), source_channels="RGBA", sampler=sampler))
        base_tex, normal_tex = textures[mat.texture]
    return pyrender.MetallicRoughnessMaterial(
        baseColorFactor=mat.base_color_factor(), metallicFactor=float(mat.metallic),
        roughnessFactor=float(mat.roughness), baseColorTexture=base_tex, normalTexture=normal_tex,
    )


def _pyrender_mesh(pyrender, obj: RenderObject, textures: dict | None = None):
    mesh = obj.mesh
    if obj.parts is not None and obj.color_rgb is None:  # procedural parts: one primitive per material
        from pipeline.meshes import primitive_arrays

        textures = {} if textures is None else textures
        prims = [pyrender.Primitive(positions=pos, normals=nrm, texcoord_0=uv, indices=idx,
                                    material=_pbr_material(pyrender, mat, textures))
                 for mat, pos, nrm, uv, idx in primitive_arrays(tuple(obj.parts))]
        return pyrender.Mesh(prims)
    if obj.color_rgb is not None:
        c = _as_unit_rgb(obj.color_rgb)
        mat = pyrender.MetallicRoughnessMaterial(
            baseColorFactor=[*c, 1.0], metallicFactor=0.0, roughnessFactor=0.8
        )
        return pyrender.Mesh.from_trimesh(mesh, material=mat, smooth=False)
    # keep the mesh's vertex / face colours
    return pyrender.Mesh.from_trimesh(mesh, smooth=False)


def _cached_pyrender_mesh(renderer, pyrender, obj: RenderObject, textures: dict | None = None):
    """:func:`_pyrender_mesh` of ``obj``, kept per renderer while ``obj.mesh`` (or its cached parts) lives.

    A mesh rendered again (the editor's previews: the same pieces, moved)
    keeps its pyrender mesh, whose buffers then stay in the GL context
    between frames instead of being converted and uploaded anew.
    """
    cache = renderer.__dict__.setdefault("_mesh_cache", {})
    color = None if obj.color_rgb is None else tuple(float(c) for c in obj.color_rgb)
    if obj.parts is not None and obj.color_rgb is None:  # procedural: its parts tuple is cached by pipeline.meshes
        key = ("parts", id(obj.parts))
        hit = cache.get(key)
        if hit is not None and hit[0] is obj.parts:
            return hit[1]
        if len(cache) > 1024:  # the parts are held here: bound what a long editing session keeps
            cache.clear()
        m = _pyrender_mesh(pyrender, obj, textures)
        cache[key] = (obj.parts, m)
        return m
    key = (id(obj.mesh), color)
    hit = cache.get(key)
    if hit is not None and hit[0]() is obj.mesh:
        return hit[1]
    m = _pyrender_mesh(pyrender, obj, textures)
    cache[key] = (weakref.ref(obj.mesh, lambda _, key=key: cache.pop(key, None)), m)
    return m


def _dielectric_colours(mesh, obj: RenderObject) -> None:
    """Colour-only meshes (face or vertex colours, no material of their own) render as the dielectric their
    albedo says: pyrender gives them a metallic factor of 0.2, which darkens the diffuse light by a fifth."""
    if getattr(obj, "parts", None) is None and isinstance(obj.mesh.visual, trimesh.visual.ColorVisuals):
        for prim in mesh.primitives:
            if prim.material is not None and prim.material.baseColorTexture is None:
                prim.material.metallicFactor = 0.0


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
        self.map_x, self.map_y, box = _raster_maps(xy, hits, float(x0), float(y0), float(res_m), self.nx, self.ny)
        # the image rows/columns that see the raster at all (lookups elsewhere give the border value)
        self.box = (slice(box[0], box[1]), slice(box[2], box[3])) if box[1] > box[0] else None

    def zeros(self) -> np.ndarray:
        return np.zeros((self.ny, self.nx), np.float32)

    def to_px(self, xy: np.ndarray) -> np.ndarray:
        """Floor points (n, 2) to raster coordinates, 4 fractional bits (for cv2's ``shift=4``)."""
        return np.round((np.asarray(xy) - [self.x0, self.y0]) / self.res_m * 16).astype(np.int32)

    def sample(self, raster: np.ndarray, border: float = 0.0) -> np.ndarray:
        """The raster seen through the camera, (H, W) float32 (``border`` off the raster)."""
        out = np.full(self.map_x.shape, border, np.float32)
        if self.box is not None:
            out[self.box] = cv2.remap(raster, self.map_x[self.box], self.map_y[self.box], cv2.INTER_LINEAR,
                                      borderMode=cv2.BORDER_CONSTANT, borderValue=float(border))
        return out


@numba.njit(cache=True)
def _raster_maps(xy, hits, x0, y0, res_m, nx, ny):
    """Raster lookup tables (H, W) float32 (-10 where the pixel's ray misses the floor) and the row/column
    box ``(r0, r1, c0, c1)`` of pixels that land on or next to the raster (``r1 <= r0`` when none do)."""
    H, W = hits.shape
    mx = np.empty((H, W), np.float32)
    my = np.empty((H, W), np.float32)
    r0, r1, c0, c1 = H, 0, W, 0
    for y in range(H):
        for x in range(W):
            if hits[y, x]:
                u = np.float32((np.float64(xy[y, x, 0]) - x0) / res_m)
                v = np.float32((np.float64(xy[y, x, 1]) - y0) / res_m)
                mx[y, x] = u
                my[y, x] = v
                if -2.0 <= u <= nx + 1.0 and -2.0 <= v <= ny + 1.0:
                    r0 = min(r0, y)
                    r1 = max(r1, y + 1)
                    c0 = min(c0, x)
                    c1 = max(c1, x + 1)
            else:
                mx[y, x] = -10.0
                my[y, x] = -10.0
    return mx, my, (r0, r1, c0, c1)


def _apply_piece_contact(camera: Camera, objects, world_verts, origin_px, depth_c, color_c, strength: float) -> None:
    """Darken, in place, the rendered colour of pieces where other pieces stand on them (see :mod:`pipeline.contact`).

    A piece stands on another when its lowest point is above the floor (on a table, a shelf), or when it
    stands on the floor inside a flat covering (a rug, under 5 cm thick) that its feet sink into.
    ``color_c`` is pyrender's gamma-encoded colour (``linear ** (1 / 2.2)``), so the linear-light occlusion
    factor is applied to it raised to 1 / 2.2.
    """
    from pipeline.contact import piece_occlusion

    flat = [(v[:, :2].min(0), v[:, :2].max(0), float(v[:, 2].max())) for v in world_verts
            if v[:, 2].max() < 0.05 and v[:, 2].min() < 0.005]
    pieces = []
    for o, v in zip(objects, world_verts):
        z0 = float(v[:, 2].min())
        base = None
        if z0 > 0.005:
            base = z0
        elif v[:, 2].max() >= 0.05:
            lo, hi = v[:, :2].min(0), v[:, :2].max(0)
            tops = [top for a, b, top in flat if np.all(lo < b) and np.all(hi > a)]
            base = max(tops) if tops else None
        if base is None:
            continue
        T = o.floor_from_object
        verts = (np.asarray(o.mesh.vertices, np.float64) if o.parts is None or o.color_rgb is not None else
                 [np.asarray(p.mesh.vertices, np.float64) for p in o.parts])
        pieces.append((verts, T, base - float(T[2, 3])))
    if not pieces:
        return
    f = piece_occlusion(camera.K, camera.cam_from_floor, origin_px, np.asarray(depth_c, np.float32), pieces,
                        strength=float(strength))
    if f is not None:
        color_c *= np.power(f, np.float32(1 / 2.2))[..., None]


def _shadow_raster(fr: _FloorRaster, world_tris, direction, *, penumbra_m: float, world_parts=None) -> np.ndarray:
    """Hard shadow of the triangles on the floor plane along ``direction``, softened; in [0, 1].

    ``world_parts`` (per object, a list of its parts' world vertices, or None) stands in for an object's
    triangles: a procedural part is (nearly) convex, so its shadow is the convex hull of its vertices slid
    down the light, one polygon instead of hundreds of triangles.
    """
    d = np.asarray(direction, np.float64)
    d = d / np.linalg.norm(d)
    occ = fr.zeros()
    if world_parts is None:
        world_parts = [None] * len(world_tris)
    for tris, parts in zip(world_tris, world_parts):  # (m, 3, 3)
        if parts is not None:
            for v in parts:
                proj = v[:, :2] - d[:2] * (np.maximum(v[:, 2], 0.0) / d[2])[:, None]
                cv2.fillConvexPoly(occ, cv2.convexHull(fr.to_px(proj).reshape(-1, 1, 2)), 1.0, lineType=cv2.LINE_8,
                                   shift=4)
            continue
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


@numba.njit(cache=True)
def _fill_straight(rgba):
    """Straight colour in [0, 1] from premultiplied RGBA uint8 (h, w, 4); empty pixels next to covered ones
    get their covered neighbours' alpha-weighted mean (so bilinear lookups at silhouettes stay on the object)."""
    h, w = rgba.shape[0], rgba.shape[1]
    out = np.zeros((h, w, 3), np.float32)
    for y in range(h):
        for x in range(w):
            a = np.float32(rgba[y, x, 3])
            if a > 0:
                for c in range(3):
                    out[y, x, c] = min(np.float32(rgba[y, x, c]) / a, np.float32(1.0))
                continue
            sa = np.float32(0.0)
            s0 = np.float32(0.0)
            s1 = np.float32(0.0)
            s2 = np.float32(0.0)
            for yy in range(max(y - 1, 0), min(y + 2, h)):
                for xx in range(max(x - 1, 0), min(x + 2, w)):
                    sa += np.float32(rgba[yy, xx, 3])
                    s0 += np.float32(rgba[yy, xx, 0])
                    s1 += np.float32(rgba[yy, xx, 1])
                    s2 += np.float32(rgba[yy, xx, 2])
            if sa > 0:
                out[y, x, 0] = min(s0 / sa, np.float32(1.0))
                out[y, x, 1] = min(s1 / sa, np.float32(1.0))
                out[y, x, 2] = min(s2 / sa, np.float32(1.0))
    return out


@numba.njit(cache=True)
def _compose_split(window_depth, straight_half, color, alpha, depth_m, znear, zfar):
    """Full-resolution colour, coverage and depth from a full-resolution depth pass and half-resolution colour.

    ``window_depth`` (H, W) float32 (1 = empty); ``straight_half`` (ceil(H/2), ceil(W/2), 3) from
    :func:`_fill_straight`; writes ``color`` (H, W, 3), ``alpha`` (H, W) (3x3 tent of the hard coverage)
    and ``depth_m`` (H, W) (camera z, 0 where empty). Full-resolution pixel ``x`` sits at half-resolution
    ``(x + 0.5) / 2 - 0.5`` (both are pixel-centre grids of the same camera).
    """
    H, W = window_depth.shape
    h2, w2 = straight_half.shape[0], straight_half.shape[1]
    nf = znear * zfar
    fn = zfar - znear
    for y in range(H):
        for x in range(W):
            acc = 0
            for dy in range(-1, 2):
                yy = y + dy
                if yy < 0 or yy >= H:
                    continue
                for dx in range(-1, 2):
                    xx = x + dx
                    if xx < 0 or xx >= W:
                        continue
                    if window_depth[yy, xx] < 1.0:
                        acc += (2 - abs(dy)) * (2 - abs(dx))
            a = np.float32(acc) * np.float32(1.0 / 16.0)
            alpha[y, x] = a
            d = window_depth[y, x]
            depth_m[y, x] = nf / (zfar - d * fn) if d < 1.0 else np.float32(0.0)
            if a <= 0:
                color[y, x, 0] = 0.0
                color[y, x, 1] = 0.0
                color[y, x, 2] = 0.0
                continue
            sx = min(max((x + 0.5) * 0.5 - 0.5, 0.0), w2 - 1.0)
            sy = min(max((y + 0.5) * 0.5 - 0.5, 0.0), h2 - 1.0)
            x0 = int(sx)
            y0 = int(sy)
            x1 = min(x0 + 1, w2 - 1)
            y1 = min(y0 + 1, h2 - 1)
            fx = np.float32(sx - x0)
            fy = np.float32(sy - y0)
            for c in range(3):
                top = straight_half[y0, x0, c] * (1 - fx) + straight_half[y0, x1, c] * fx
                bot = straight_half[y1, x0, c] * (1 - fx) + straight_half[y1, x1, c] * fx
                color[y, x, c] = top * (1 - fy) + bot * fy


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


FLAT_COVERING_M = 0.05
"""A piece lower than this (a rug) is a floor covering: it casts no shadow and takes the floor's shadows."""


def _shade_coverings(camera: Camera, dist, covering_verts, color, depth, shadow, contact) -> None:
    """Darken, in place, the rendered pixels of floor coverings (and what stands on the floor within a few cm)
    by the floor's shadow and contact ratios, as the composite darkens the floor (both are sRGB ratios).

    A pixel counts when its rendered depth is within a few centimetres of the floor plane's depth there.
    """
    h, w = depth.shape
    pts = np.concatenate([np.c_[v[:, :2], np.zeros(len(v))] for v in covering_verts])
    uv = camera.project(pts)
    uv = uv[np.all(np.isfinite(uv), axis=1)]
    if not len(uv):
        return
    c0, r0 = np.maximum(np.floor(uv.min(0)).astype(int) - 2, 0)
    c1, r1 = np.minimum(np.ceil(uv.max(0)).astype(int) + 3, [w, h])
    if c1 <= c0 or r1 <= r0:
        return
    xy, hits = _pixel_floor_xy(camera, dist)
    win = (slice(r0, r1), slice(c0, c1))
    R, t = camera.R, camera.t
    z_floor = R[2, 0] * xy[win][..., 0] + R[2, 1] * xy[win][..., 1] + np.float32(t[2])
    z = depth[win]
    on = hits[win] & (z > 0) & (z > z_floor - np.float32(0.06) * np.maximum(z_floor, 1.0) / 3.0)
    if not on.any():
        return
    f = (shadow[win] * contact[win]).astype(np.float32)
    color[win] *= np.where(on, f, np.float32(1.0))[..., None]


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
    split: bool | None = None,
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
    split : bool or None
        Render coverage and depth at full resolution in a depth-only pass
        without MSAA (coverage antialiased by a 3x3 tent on the hard
        silhouette), and colour in a half-resolution 4x MSAA pass that is
        upsampled inside the silhouettes (about 3x faster on a CPU
        renderer; colour edges inside an object are 2 px soft). None: on
        when ``ssaa`` is 1 and the rendered crop exceeds ``SPLIT_MIN_PX``
        (4 Mpx), where pixels are small.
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

    world_verts, world_tris, world_parts = [], [], []
    for o in objects:
        Rt = o.floor_from_object
        v = np.asarray(o.mesh.vertices, dtype=np.float64) @ Rt[:3, :3].T + Rt[:3, 3]
        world_verts.append(v)
        world_tris.append(v[np.asarray(o.mesh.faces)])
        world_parts.append(None if o.parts is None or o.color_rgb is not None else
                           [np.asarray(p.mesh.vertices, np.float64) @ Rt[:3, :3].T + Rt[:3, 3] for p in o.parts])
    # only the part of the pinhole canvas that the objects cover is rendered
    x0c, y0c, x1c, y1c = _canvas_crop(camera, world_verts, left, top, cw, ch)
    crop_w, crop_h = x1c - x0c, y1c - y0c

    color = np.zeros((h, w, 3), np.float32)
    alpha = np.zeros((h, w), np.float32)
    depth = np.zeros((h, w), np.float32)
    scene = pyrender.Scene(bg_color=[0.0, 0.0, 0.0, 0.0],
                           ambient_light=list(light.ambient * np.asarray(light.ambient_rgb, float)))
    cam_node = _scene_add(scene, intrinsics_camera(camera.K, scale=ssaa, offset_px=(left - x0c, top - y0c)),
                         pose=gl_camera_pose(camera.cam_from_floor))
    _scene_add(scene, pyrender.DirectionalLight(color=np.asarray(light.key_rgb, float), intensity=light.key_intensity),
              pose=_key_light_pose(light.key_dir_floor))
    meshes = []
    textures = r.__dict__.setdefault("_mesh_textures", {})  # pyrender Textures live in one GL context: per Renderer
    for o in objects:
        m = _cached_pyrender_mesh(r, pyrender, o, textures)
        _dielectric_colours(m, o)
        _scene_add(scene, m, pose=o.floor_from_object)
        meshes.append(m)

    if split is None:
        split = ssaa == 1 and crop_w * crop_h > SPLIT_MIN_PX
    if crop_w > 0 and crop_h > 0 and split:
        # big frames: coverage and depth at full resolution from a depth-only pass (no shading, no MSAA),
        # colour from a half-resolution 4x MSAA pass, upsampled inside the full-resolution silhouettes
        flags = pyrender.RenderFlags.RGBA | (pyrender.RenderFlags.SHADOWS_DIRECTIONAL if shadows and self_shadows else 0)
        _, wdep = r.render_raw(scene, (crop_w, crop_h), pyrender.RenderFlags.DEPTH_ONLY, msaa=0)
        cam_node.camera = intrinsics_camera(camera.K, scale=0.5, offset_px=(left - x0c, top - y0c))
        col, _ = r.render_raw(scene, ((crop_w + 1) // 2, (crop_h + 1) // 2), flags, msaa=4)
        cam_node.camera = intrinsics_camera(camera.K, scale=1, offset_px=(left - x0c, top - y0c))
        if dist is None:  # straight into the image (already in [0, 1])
            sl = (slice(y0c, y1c), slice(x0c, x1c))
            c_c, a_c, d_c = color[sl], alpha[sl], depth[sl]
        else:
            c_c = np.empty((crop_h, crop_w, 3), np.float32)
            a_c = np.empty((crop_h, crop_w), np.float32)
            d_c = np.empty((crop_h, crop_w), np.float32)
        _compose_split(wdep, _fill_straight(col), c_c, a_c, d_c, np.float32(ZNEAR_M), np.float32(ZFAR_M))
        del col, wdep
        pm_c = None
    elif crop_w > 0 and crop_h > 0:
        # colour, coverage and depth: furniture alone over a transparent background
        flags = pyrender.RenderFlags.RGBA | (pyrender.RenderFlags.SHADOWS_DIRECTIONAL if shadows and self_shadows else 0)
        col, wdep = r.render_raw(scene, (crop_w * ssaa, crop_h * ssaa), flags, msaa=4)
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
        c_c = None
    if crop_w > 0 and crop_h > 0 and contact_strength > 0:
        _apply_piece_contact(camera, objects, world_verts, (x0c - left, y0c - top), d_c,
                             pm_c if pm_c is not None else c_c, contact_strength)
    if crop_w > 0 and crop_h > 0:
        if dist is None and not split:  # the canvas is the image: paste the crop
            sl = (slice(y0c, y1c), slice(x0c, x1c))
            alpha[sl], depth[sl] = a_c, d_c
            color[sl] = _unpremultiply(pm_c, a_c)
        elif dist is not None:
            if pm_c is None:
                pm_c = c_c * a_c[..., None]  # warp the crop with the lens: premultiplied colour, so edges stay alpha-correct
            warped = _lens_warp(dist, x0c, y0c, crop_w, crop_h, (w, h), pm_c, a_c, d_c)
            if warped is not None:
                win, color[win], alpha[win], depth[win] = warped

    shadow = None
    if shadows and shadow_method == "pyrender":
        allv = np.concatenate(world_verts, 0)
        d = np.asarray(light.key_dir_floor, float)
        reach = allv[:, 2].max() * np.linalg.norm(d[:2]) / -d[2] + 0.5
        (x0, y0), (x1, y1) = allv[:, :2].min(0) - reach, allv[:, :2].max(0) + reach
        floor_node = _scene_add(scene, _floor_quad(pyrender, x0, y0, x1, y1))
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
    # flat coverings (rugs) lie on the floor: they cast nothing, and receive the floor's shadows (below)
    flat = [bool(v[:, 2].max() < FLAT_COVERING_M) for v in world_verts]
    casters = [k for k, f in enumerate(flat) if not f]
    if shadows and shadow is None:
        shadow = fr.sample(_lambert_ratio(light, _shadow_raster(fr, [world_tris[k] for k in casters], d,
                                                                penumbra_m=penumbra_m,
                                                                world_parts=[world_parts[k] for k in casters])),
                           border=1.0)
    if shadow is None:
        shadow = ones
    contact = ones
    if contact_strength > 0:
        from pipeline.contact import floor_occlusion

        occ = floor_occlusion(fr, [world_parts[k] if world_parts[k] is not None else [world_verts[k]] for k in casters],
                              blur_m=contact_blur_m)
        contact = fr.sample((1.0 - contact_strength * np.clip(occ, 0, 1)).astype(np.float32), border=1.0)
    if any(flat) and (shadow is not ones or contact is not ones):
        _shade_coverings(camera, dist, [v for v, f in zip(world_verts, flat) if f], color, depth, shadow, contact)
    in_range = split and dist is None  # _compose_split's output is already in [0, 1]
    return RenderResult(
        color=color if in_range else np.clip(color, 0, 1, out=color),
        alpha=alpha if in_range else np.clip(alpha, 0, 1, out=alpha),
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
    _scene_add(scene, intrinsics_camera(camera.K, scale=ssaa), pose=gl_camera_pose(camera.cam_from_floor))
    for d, inten, rgb in lights.directional:
        _scene_add(scene, pyrender.DirectionalLight(color=np.asarray(rgb, float), intensity=float(inten)), pose=_key_light_pose(d))
    for p, inten, rgb in lights.point:
        T = np.eye(4)
        T[:3, 3] = p
        _scene_add(scene, pyrender.PointLight(color=np.asarray(rgb, float), intensity=float(inten)), pose=T)
    nodes = []
    for s in surfaces:
        nodes.append((_scene_add(scene, _surface_mesh(pyrender, s)), s.in_mask))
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


_BOARD_LIGHT = Lighting(key_intensity=0.0, ambient=1.0)
"""The board's light: flat ambient, so the squares render at their printed black and white."""


def _board_gray(camera: Camera, board, *, ssaa: int, renderer: Renderer | None = None) -> np.ndarray:
    """Grey render (colour mean times coverage, (H, W) float32) of the virtual board, 0 off the board.

    The same pixels as ``render_objects(..., split=False)`` of :func:`board_mesh` under ``_BOARD_LIGHT``
    (bit for bit: the same pinhole crop is rendered, and the lens warp runs on the same remap tables),
    but only the window of output pixels the board can reach is computed; the rest of the frame is a
    zero page the measurement never reads. At 12 Mpx that is a few hundred thousand pixels instead of
    twelve million.
    """
    pyrender = _pyrender()
    r = renderer if renderer is not None else get_renderer()
    w, h = camera.size_wh
    obj = RenderObject(board_mesh(board.cols, board.rows, board.square_m), np.eye(4))
    verts = np.asarray(obj.mesh.vertices, dtype=np.float64) @ obj.floor_from_object[:3, :3].T + obj.floor_from_object[:3, 3]
    dist = _distortion_maps(camera)
    left, top, cw, ch = (0, 0, w, h) if dist is None else dist[2]
    x0c, y0c, x1c, y1c = _canvas_crop(camera, [verts], left, top, cw, ch)
    crop_w, crop_h = x1c - x0c, y1c - y0c
    gray = np.zeros((h, w), np.float32)
    if crop_w <= 0 or crop_h <= 0:
        return gray
    light = _BOARD_LIGHT
    scene = pyrender.Scene(bg_color=[0.0, 0.0, 0.0, 0.0],
                           ambient_light=list(light.ambient * np.asarray(light.ambient_rgb, float)))
    _scene_add(scene, intrinsics_camera(camera.K, scale=ssaa, offset_px=(left - x0c, top - y0c)),
               pose=gl_camera_pose(camera.cam_from_floor))
    _scene_add(scene, pyrender.DirectionalLight(color=np.asarray(light.key_rgb, float), intensity=light.key_intensity),
               pose=_key_light_pose(light.key_dir_floor))
    _scene_add(scene, _pyrender_mesh(pyrender, obj), pose=obj.floor_from_object)
    # flat shading: under an ambient light of 1 and no key light the lit shader's output is the print's own
    # black and white, which the flat shader writes at half the cost (the tests hold the two equal)
    col, _ = r.render_raw(scene, (crop_w * ssaa, crop_h * ssaa), pyrender.RenderFlags.RGBA | pyrender.RenderFlags.FLAT,
                          msaa=4)
    col = np.ascontiguousarray(col)
    a_c = downsample_box(col[..., 3], ssaa) * np.float32(1 / 255)
    pm_c = downsample_box(col[..., :3], ssaa) * np.float32(1 / 255)
    del col
    if dist is None:  # the canvas is the image: the crop is the window
        win = (slice(y0c, y1c), slice(x0c, x1c))
        color, alpha = _unpremultiply(pm_c, a_c), a_c
    else:
        warped = _lens_warp(dist, x0c, y0c, crop_w, crop_h, (w, h), pm_c, a_c)
        if warped is None:
            return gray
        win, color, alpha, _ = warped
    np.clip(color, 0, 1, out=color)
    np.clip(alpha, 0, 1, out=alpha)
    gray[win] = (color.mean(-1) * alpha).astype(np.float32)
    return gray


def _lens_warp(dist, x0c: int, y0c: int, crop_w: int, crop_h: int, size_wh, pm_c, a_c, d_c=None):
    """Warp a pinhole crop (premultiplied colour, coverage, optional depth) through the lens into the image.

    Only the output window that can read the crop (:func:`_warp_window`) is
    remapped; every pixel outside it would read the remap's zero border, so
    pasting the window into zero frames gives the whole-frame warp bit for bit.

    Returns
    -------
    (window, color, alpha, depth) or None
        ``window`` a (rows, cols) pair of slices; straight colour (h, w, 3),
        coverage (h, w) and depth (h, w, nearest-neighbour; None without
        ``d_c``) of that window, float32. None when no output pixel sees the crop.
    """
    win = _warp_window(dist, x0c, y0c, crop_w, crop_h, size_wh)
    if win is None:
        return None
    mx, my = dist[0][win] - np.float32(x0c), dist[1][win] - np.float32(y0c)

    def warp(a, interp=cv2.INTER_LINEAR):
        return cv2.remap(np.ascontiguousarray(a, dtype=np.float32), mx, my, interp,
                         borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)

    alpha = warp(a_c)
    color = _unpremultiply(warp(pm_c), alpha)
    return win, color, alpha, (None if d_c is None else warp(d_c, cv2.INTER_NEAREST))


def _warp_window(dist, x0c: int, y0c: int, crop_w: int, crop_h: int, size_wh) -> tuple[slice, slice] | None:
    """The output rows and columns whose lens remap can read the pinhole crop ``(x0c, y0c, crop_w, crop_h)``.

    A bilinear lookup at ``(mx, my)`` reads the crop only when ``-1 < mx < crop_w`` and ``-1 < my < crop_h``
    (the border is 0); a pixel outside the window returned stays 0 in the warp. The tables are scanned
    in a band around the crop's corners seen through the lens (every 8th pixel), widened to the whole
    frame when the window reaches the band's edge; None when no pixel reads the crop.
    """
    map_x, map_y = dist[0], dist[1]
    w, h = size_wh
    lo_x, hi_x = np.float32(x0c - 2), np.float32(x0c + crop_w + 1)
    lo_y, hi_y = np.float32(y0c - 2), np.float32(y0c + crop_h + 1)

    def scan(rs: slice, cs: slice):
        mx, my = map_x[rs, cs], map_y[rs, cs]
        hit = (mx > lo_x) & (mx < hi_x) & (my > lo_y) & (my < hi_y)
        rows, cols = np.flatnonzero(hit.any(1)), np.flatnonzero(hit.any(0))
        if not len(rows):
            return None
        return (rs.start + rows[0], rs.start + rows[-1] + 1, cs.start + cols[0], cs.start + cols[-1] + 1)

    # a coarse look (every 8th pixel, the crop widened by 64 canvas pixels) finds the band
    sub_x, sub_y = map_x[::8, ::8], map_y[::8, ::8]
    near = ((sub_x > lo_x - 64) & (sub_x < hi_x + 64) & (sub_y > lo_y - 64) & (sub_y < hi_y + 64))
    rows, cols = np.flatnonzero(near.any(1)), np.flatnonzero(near.any(0))
    box = None
    if len(rows):
        band = (slice(max(0, 8 * rows[0] - 16), min(h, 8 * rows[-1] + 24)),
                slice(max(0, 8 * cols[0] - 16), min(w, 8 * cols[-1] + 24)))
        box = scan(*band)
        if box is not None:
            r0, r1, c0, c1 = box
            touches = ((r0 == band[0].start and r0 > 0) or (r1 == band[0].stop and r1 < h)
                       or (c0 == band[1].start and c0 > 0) or (c1 == band[1].stop and c1 < w))
            if touches:
                box = None
    if box is None:  # the band missed some of it (or found nothing): the whole frame, exactly
        box = scan(slice(0, h), slice(0, w))
        if box is None:
            return None
    r0, r1, c0, c1 = box
    return slice(int(r0), int(r1)), slice(int(c0), int(c1))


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
    gray = _board_gray(camera, board, ssaa=ssaa, renderer=renderer)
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
