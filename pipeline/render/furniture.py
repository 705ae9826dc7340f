"""Furniture rendered with the photo's camera: colour, coverage, depth, floor shadow and contact maps.

Antialiasing: pyrender renders into a 4x MSAA framebuffer; ``ssaa`` adds
supersampling on top. Frames whose furniture crop exceeds ``SPLIT_MIN_PX``
(4 Mpx, at ``ssaa=1``) are rendered split (see :mod:`pipeline.render.compose`).
Floor shadows come from the floor raster (:mod:`pipeline.render.shadows`), or,
with ``shadow_method="pyrender"``, from the ratio of two shadow-mapped
renders of a floor plane.
"""

from __future__ import annotations

import cv2
import numpy as np

from pipeline.render.camera import ZFAR_M, ZNEAR_M, _canvas_crop, _key_light_pose, gl_camera_pose, intrinsics_camera, linear_depth
from pipeline.render.compose import _compose_split, _fill_straight, _unpremultiply, downsample_box
from pipeline.render.gl import Renderer, _pyrender, _scene_add, get_renderer
from pipeline.render.lens import _distortion_maps, _lens_warp
from pipeline.render.materials import _cached_pyrender_mesh, _dielectric_colours, _floor_quad
from pipeline.render.objects import DEFAULT_LIGHTING, Lighting, RenderObject, RenderResult
from pipeline.render.shadows import (
    FLAT_COVERING_M,
    _apply_piece_contact,
    _FloorRaster,
    _lambert_ratio,
    _shade_coverings,
    _shadow_raster,
)
from pipeline.scene import Camera


SPLIT_MIN_PX = 4_000_000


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
    objects, ssaa = _checked_request(objects, ssaa, shadow_method)
    pyrender = _pyrender()
    r = renderer if renderer is not None else get_renderer()
    w, h = camera.size_wh
    ones = np.ones((h, w), np.float32)
    if not objects:
        z = np.zeros((h, w), np.float32)
        return RenderResult(np.zeros((h, w, 3), np.float32), z, z.copy(), ones, ones.copy())
    dist = _distortion_maps(camera)
    left, top, cw, ch = (0, 0, w, h) if dist is None else dist[2]
    world_verts, world_tris, world_parts = _world_geometry(objects)
    # only the part of the pinhole canvas that the objects cover is rendered
    x0c, y0c, x1c, y1c = _canvas_crop(camera, world_verts, left, top, cw, ch)
    crop_w, crop_h = x1c - x0c, y1c - y0c

    color = np.zeros((h, w, 3), np.float32)
    alpha = np.zeros((h, w), np.float32)
    depth = np.zeros((h, w), np.float32)
    scene, cam_node, meshes = _furniture_scene(pyrender, r, camera, objects, light, ssaa, (left - x0c, top - y0c))

    if split is None:
        split = ssaa == 1 and crop_w * crop_h > SPLIT_MIN_PX
    if crop_w > 0 and crop_h > 0:
        flags = pyrender.RenderFlags.RGBA | (pyrender.RenderFlags.SHADOWS_DIRECTIONAL if shadows and self_shadows else 0)
        if split:
            into = (color, alpha, depth, (slice(y0c, y1c), slice(x0c, x1c))) if dist is None else None
            pm_c, c_c, a_c, d_c = _render_split(pyrender, r, scene, cam_node, camera, (crop_w, crop_h),
                                                (left - x0c, top - y0c), flags, into)
        else:
            pm_c, c_c, a_c, d_c = _render_msaa(r, scene, (crop_w, crop_h), ssaa, flags)
        if contact_strength > 0:
            _apply_piece_contact(camera, objects, world_verts, (x0c - left, y0c - top), d_c,
                                 pm_c if pm_c is not None else c_c, contact_strength)
        _paste_crop(dist, split, (x0c, y0c, crop_w, crop_h), pm_c, c_c, a_c, d_c, color, alpha, depth)

    shadow = None
    if shadows and shadow_method == "pyrender":
        shadow = _pyrender_floor_shadow(pyrender, r, scene, cam_node, meshes, camera, world_verts, light, dist,
                                        (left, top, cw, ch))
    shadow, contact = _floor_maps(camera, dist, light, world_verts, world_tris, world_parts, shadows, shadow,
                                  contact_strength, contact_blur_m, penumbra_m, color, depth, ones)
    in_range = split and dist is None  # _compose_split's output is already in [0, 1]
    return RenderResult(
        color=color if in_range else np.clip(color, 0, 1, out=color),
        alpha=alpha if in_range else np.clip(alpha, 0, 1, out=alpha),
        depth_m=depth.astype(np.float32, copy=False),
        shadow=np.clip(shadow, 0, 1, out=shadow) if shadow is not ones else shadow,
        contact=np.asarray(contact, np.float32),
    )


def _checked_request(objects, ssaa, shadow_method: str):
    """``(list of objects, int ssaa)``, or ValueError naming the bad argument."""
    if int(ssaa) != ssaa or not 1 <= ssaa <= 4:
        raise ValueError(f"`ssaa` must be an integer from 1 to 4, got {ssaa}")
    if shadow_method not in ("raster", "pyrender"):
        raise ValueError(f"`shadow_method` must be 'raster' or 'pyrender', got {shadow_method!r}")
    ssaa = int(ssaa)
    objects = list(objects)
    for i, o in enumerate(objects):
        if not isinstance(o, RenderObject):
            raise ValueError(f"objects[{i}] must be a RenderObject, got {type(o).__name__}")
    return objects, ssaa


def _world_geometry(objects):
    """Per object: floor-frame vertices (n, 3), triangles (m, 3, 3), and its parts' vertices (or None)."""
    world_verts, world_tris, world_parts = [], [], []
    for o in objects:
        Rt = o.floor_from_object
        v = np.asarray(o.mesh.vertices, dtype=np.float64) @ Rt[:3, :3].T + Rt[:3, 3]
        world_verts.append(v)
        world_tris.append(v[np.asarray(o.mesh.faces)])
        world_parts.append(None if o.parts is None or o.color_rgb is not None else
                           [np.asarray(p.mesh.vertices, np.float64) @ Rt[:3, :3].T + Rt[:3, 3] for p in o.parts])
    return world_verts, world_tris, world_parts


def _furniture_scene(pyrender, r, camera: Camera, objects, light: Lighting, ssaa: int, offset_px):
    """The pyrender scene of ``objects`` (their meshes cached in ``r``), the key light and the camera of the crop
    that starts ``offset_px`` into the canvas; returns ``(scene, camera node, meshes)``."""
    scene = pyrender.Scene(bg_color=[0.0, 0.0, 0.0, 0.0],
                           ambient_light=list(light.ambient * np.asarray(light.ambient_rgb, float)))
    cam_node = _scene_add(scene, intrinsics_camera(camera.K, scale=ssaa, offset_px=offset_px),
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
    return scene, cam_node, meshes


def _render_split(pyrender, r, scene, cam_node, camera: Camera, crop_wh, offset_px, flags, into):
    """Big frames: coverage and depth at full resolution from a depth-only pass (no shading, no MSAA), colour
    from a half-resolution 4x MSAA pass, upsampled inside the full-resolution silhouettes.

    ``into``: ``(color, alpha, depth, window)`` to write straight into (no lens), or None for new crop arrays.
    Returns ``(None, color, alpha, depth)`` of the crop (straight colour, in [0, 1]).
    """
    crop_w, crop_h = crop_wh
    _, wdep = r.render_raw(scene, (crop_w, crop_h), pyrender.RenderFlags.DEPTH_ONLY, msaa=0)
    cam_node.camera = intrinsics_camera(camera.K, scale=0.5, offset_px=offset_px)
    col, _ = r.render_raw(scene, ((crop_w + 1) // 2, (crop_h + 1) // 2), flags, msaa=4, depth=False)
    cam_node.camera = intrinsics_camera(camera.K, scale=1, offset_px=offset_px)
    if into is not None:  # straight into the image (already in [0, 1])
        color, alpha, depth, sl = into
        c_c, a_c, d_c = color[sl], alpha[sl], depth[sl]
    else:
        c_c = np.empty((crop_h, crop_w, 3), np.float32)
        a_c = np.empty((crop_h, crop_w), np.float32)
        d_c = np.empty((crop_h, crop_w), np.float32)
    _compose_split(wdep, _fill_straight(col), c_c, a_c, d_c, np.float32(ZNEAR_M), np.float32(ZFAR_M))
    return None, c_c, a_c, d_c


def _render_msaa(r, scene, crop_wh, ssaa: int, flags):
    """Colour, coverage and depth of the crop: furniture alone over a transparent background, 4x MSAA and
    ``ssaa`` supersampling; returns ``(premultiplied colour, None, alpha, depth)``."""
    crop_w, crop_h = crop_wh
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
    return pm_c, None, a_c, d_c


def _paste_crop(dist, split: bool, crop, pm_c, c_c, a_c, d_c, color, alpha, depth) -> None:
    """Put the crop ``(x0c, y0c, crop_w, crop_h)`` of the pinhole canvas into the image maps, in place (through
    the lens when ``dist`` is given; a split render without lens is there already)."""
    x0c, y0c, crop_w, crop_h = crop
    h, w = alpha.shape
    if dist is None and not split:  # the canvas is the image: paste the crop
        sl = (slice(y0c, y0c + crop_h), slice(x0c, x0c + crop_w))
        alpha[sl], depth[sl] = a_c, d_c
        color[sl] = _unpremultiply(pm_c, a_c)
    elif dist is not None:
        if pm_c is None:
            pm_c = c_c * a_c[..., None]  # warp the crop with the lens: premultiplied colour, so edges stay alpha-correct
        warped = _lens_warp(dist, x0c, y0c, crop_w, crop_h, (w, h), pm_c, a_c, d_c)
        if warped is not None:
            win, color[win], alpha[win], depth[win] = warped


def _pyrender_floor_shadow(pyrender, r, scene, cam_node, meshes, camera: Camera, world_verts, light: Lighting, dist,
                           canvas) -> np.ndarray:
    """``shadow_method="pyrender"``: the ratio of the floor plane rendered with pyrender's directional shadow map
    with and without the furniture (made invisible, so both passes share one shadow frustum); (H, W) float32."""
    left, top, cw, ch = canvas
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
    return shadow


def _floor_maps(camera: Camera, dist, light: Lighting, world_verts, world_tris, world_parts, shadows: bool, shadow,
                contact_strength: float, contact_blur_m: float, penumbra_m: float, color, depth, ones):
    """The floor's shadow ratio (unless ``shadow`` came from pyrender already) and contact ratio, (H, W) float32
    (``ones`` when off), worked out on a small floor raster and looked up per pixel; floor coverings in
    ``color`` take both, in place."""
    allxy = np.concatenate([v[:, :2] for v in world_verts], 0)
    d = np.asarray(light.key_dir_floor, float)
    reach = float(max(v[:, 2].max() for v in world_verts)) * np.linalg.norm(d[:2]) / -d[2]
    fr = _FloorRaster(camera, allxy, pad_m=max(4 * contact_blur_m, 3 * penumbra_m) + reach + 0.05, dist=dist)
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
    return shadow, contact
