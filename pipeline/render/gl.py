"""pyrender through EGL: its import, the offscreen renderer with its framebuffer patches, the shared
renderer of each thread, and scene nodes added in a fixed order.

Determinism: pyrender walks a scene's lights in set order, which followed
memory addresses, so the order the shader summed the lights in (and a few
pixels' rounding) changed from run to run; nodes are added through
:func:`_scene_add`, whose hashes are insertion indices. With that, renders
are byte-identical across processes at llvmpipe's default thread count.
"""

from __future__ import annotations

import os
import threading

import numpy as np

from pipeline.errors import RenderError


EGL_INSTALL_HINT = "apt-get install -y libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libopengl0"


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

    def render_raw(self, scene, size_wh: tuple[int, int], flags: int = 0, *, msaa: int = 4, depth: bool = True):
        """Like :meth:`render`, but returns the raw buffers without pyrender's per-pixel post-processing.

        ``msaa`` is the multisample count (0 renders without MSAA: no resolve pass). ``depth=False``
        neither resolves nor reads the depth buffer (for a caller that needs the colour only).

        Returns
        -------
        color : ndarray of shape (H, W, 4) and dtype uint8, or None
            RGBA, rows top to bottom (a flipped view of the GL buffer); None
            with ``RenderFlags.DEPTH_ONLY``.
        window_depth : ndarray of shape (H, W) and dtype float32, or None
            Depth-buffer values in [0, 1] (1 = nothing; see :func:`linear_depth`); None with ``depth=False``.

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
            inner, resolve=self.msaa > 0, color=not depth_only, depth=depth or depth_only)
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


def _read_framebuffer_raw(inner, resolve: bool = True, color: bool = True, depth: bool = True):
    """Resolve pyrender's MSAA framebuffer (when ``resolve``) and read colour (when ``color``) and window depth
    (when ``depth``); what is not asked for is neither resolved nor read (None)."""
    from OpenGL import GL

    width, height = inner._main_fb_dims[0], inner._main_fb_dims[1]
    if resolve:
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, inner._main_fb_ms)
        GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, inner._main_fb)
        if color:
            GL.glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL.GL_COLOR_BUFFER_BIT, GL.GL_LINEAR)
        if depth:
            GL.glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL.GL_DEPTH_BUFFER_BIT, GL.GL_NEAREST)
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, inner._main_fb)
    else:  # the "multisample" buffers have one sample: read them directly
        GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, inner._main_fb_ms)
    wdep = rgba = None
    if depth:
        wdep = np.frombuffer(GL.glReadPixels(0, 0, width, height, GL.GL_DEPTH_COMPONENT, GL.GL_FLOAT),
                             np.float32).reshape(height, width)[::-1]
    if color:
        rgba = np.frombuffer(GL.glReadPixels(0, 0, width, height, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE),
                             np.uint8).reshape(height, width, 4)[::-1]
    return rgba, wdep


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
