"""Textured matte surfaces in the floor frame rendered with the camera, with a mask pass (the synthetic
room generator's renderer, :mod:`models.synthroom`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.render.camera import _key_light_pose, gl_camera_pose, intrinsics_camera
from pipeline.render.compose import downsample_box
from pipeline.render.gl import Renderer, _pyrender, _scene_add, get_renderer
from pipeline.scene import Camera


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
