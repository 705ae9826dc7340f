"""A synthetic room rendered: the photo with its exact floor mask, and the mirror image of a polished floor."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import shapely.geometry as sg

from models.synthroom.geometry import _board_surface, _clutter_surfaces, _floor_surface, _wall_surfaces
from models.synthroom.spec import RoomSpec, SynthError, SynthPhoto
from pipeline.render import Renderer, SceneLights, Surface, render_surfaces
from pipeline.scene import Camera


def render_room(spec: RoomSpec, camera: Camera, *, renderer: Renderer | None = None, ssaa: int = 2) -> SynthPhoto:
    """Render a synthetic photo of ``spec`` seen by ``camera``.

    Parameters
    ----------
    spec : RoomSpec
    camera : Camera
        Pinhole camera (distortion is not rendered: give zero ``dist_coeffs``).
    renderer : Renderer or None
        Renderer to use; the module's shared one by default.
    ssaa : int
        Supersampling factor, on top of the renderer's 4x MSAA.

    Returns
    -------
    SynthPhoto

    Raises
    ------
    SynthError
        When the camera has distortion or stands outside the room.
    """
    if np.any(camera.dist_coeffs != 0):
        raise SynthError("render_room renders pinhole photos; give the camera zero `dist_coeffs`")
    c = camera.center_floor_m
    if not spec.polygon.contains(sg.Point(c[:2])) or not 0 < c[2] < spec.wall_height_m:
        raise SynthError(
            f"the camera at ({c[0]:.2f}, {c[1]:.2f}, {c[2]:.2f}) m is outside the room, so walls would hide the "
            "board; draw it with random_camera(rng, size_wh, room=spec)"
        )
    rng = np.random.default_rng(spec.texture_seed)
    walls, window_lights = _wall_surfaces(spec, rng)
    clutter = _clutter_surfaces(spec)
    floor = _floor_surface(spec, rng)
    surfaces = [floor, *([_board_surface(spec)] if spec.board_visible else []), *walls, *clutter]
    lr = tuple(spec.light_rgb)
    points = () if spec.point_light_m is None else ((spec.point_light_m, spec.point_intensity, lr),)
    points = points + tuple((p, inten, (1.0, 0.98, 0.95)) for p, inten in window_lights)
    lights = SceneLights(
        ambient_rgb=tuple(spec.ambient * c for c in lr),
        directional=((spec.key_dir_floor, spec.key_intensity, lr),),
        point=points,
    )
    rgb, cov = render_surfaces(camera, surfaces, lights=lights, ssaa=ssaa, mask=True, renderer=renderer)
    if spec.floor_reflectance > 0:
        mirror, weight = _floor_reflection(spec, camera, [*walls, *clutter], lights, cov, floor.roughness, ssaa,
                                           renderer)
        rgb = rgb * (1.0 - weight)[..., None] + mirror * weight[..., None]
    if spec.look is not None:
        img = spec.look.apply(rgb, spec.texture_seed)
        return SynthPhoto(image=img, camera=camera, floor_mask=cov >= 0.5, floor_polygon_m=spec.polygon,
                          board_spec=spec.board, spec=spec)
    img = rgb * 255.0
    if spec.vignette > 0:
        h, w = img.shape[:2]
        yy, xx = np.ogrid[0:h, 0:w]
        r2 = ((xx - (w - 1) / 2) ** 2 + (yy - (h - 1) / 2) ** 2) / (((w - 1) / 2) ** 2 + ((h - 1) / 2) ** 2)
        img = img * (1.0 - spec.vignette * r2.astype(np.float32))[..., None]
    if spec.noise_std > 0:
        nrng = np.random.default_rng(spec.texture_seed + 1)
        img = img + nrng.normal(0, spec.noise_std, img.shape).astype(np.float32)
    image = np.clip(img + 0.5, 0, 255).astype(np.uint8)
    return SynthPhoto(
        image=image,
        camera=camera,
        floor_mask=cov >= 0.5,
        floor_polygon_m=spec.polygon,
        board_spec=spec.board,
        spec=spec,
    )


def _mirrored(s: Surface, in_mask: bool = False) -> Surface:
    """``s`` reflected in the floor plane z = 0 (winding reversed, so its lit side stays lit)."""
    flip = np.array([1.0, 1.0, -1.0])
    return replace(s, positions_m=np.asarray(s.positions_m) * flip, normals=np.asarray(s.normals) * flip,
                   indices=np.asarray(s.indices)[:, ::-1].copy(), in_mask=in_mask)


def _floor_reflection(spec: RoomSpec, camera: Camera, surfaces, lights: SceneLights, cov, roughness: float,
                      ssaa: int, renderer):
    """The room mirrored in a polished floor: ``(mirror (H, W, 3) float32, weight (H, W) float32)``.

    The mirrored room, lit by the mirrored lights, is rendered from the
    same camera; the floor plane is a window onto it, blurred with a
    Gaussian that widens with the floor's roughness. ``weight`` is the
    share of each pixel's colour that comes from the mirror: Schlick's
    Fresnel term for the pixel's viewing angle (``floor_reflectance`` at
    normal incidence, 1 at grazing) on floor pixels, 0 elsewhere and on the
    printed board (matte paper). The photo is ``rgb (1 - weight) + mirror weight``.
    """
    flip = np.array([1.0, 1.0, -1.0])
    mlights = SceneLights(
        ambient_rgb=lights.ambient_rgb,
        directional=tuple((np.asarray(d, float) * flip, i, c) for d, i, c in lights.directional),
        point=tuple((np.asarray(p, float) * flip, i, c) for p, i, c in lights.point),
    )
    # with ceiling lights, the ceiling (the surface facing straight down) is the mask, for the panels on it
    mirrored = [_mirrored(x, in_mask=bool(spec.ceiling_lights) and bool(np.allclose(x.normals, [0.0, 0.0, -1.0])))
                for x in surfaces]
    mirror, ceiling = render_surfaces(camera, mirrored, lights=mlights, ssaa=ssaa, mask=bool(spec.ceiling_lights),
                                      renderer=renderer)
    w, h = camera.size_wh
    if spec.ceiling_lights:
        panels = np.zeros((h, w), np.uint8)
        for x, y, pw, pd, yaw in spec.ceiling_lights:
            c, s_ = math.cos(yaw), math.sin(yaw)
            corners = np.array([[-pw, -pd], [pw, -pd], [pw, pd], [-pw, pd]]) / 2 @ np.array([[c, s_], [-s_, c]])
            uv = camera.project(np.c_[corners + (x, y), np.full(4, -spec.wall_height_m)], distort=False)
            if np.all(np.isfinite(uv)) and np.abs(uv).max() < 1e5:
                cv2.fillPoly(panels, [np.round(uv * 16).astype(np.int32)], 255, lineType=cv2.LINE_AA, shift=4)
        lit = (panels.astype(np.float32) / 255.0) * np.clip(ceiling, 0.0, 1.0)
        mirror = mirror * (1.0 - lit)[..., None] + lit[..., None]
    sigma = 60.0 * float(roughness) ** 2 * w / 256.0
    if sigma > 0.3:
        mirror = cv2.GaussianBlur(mirror, (0, 0), sigma)
    floor = np.clip(cov, 0.0, 1.0).astype(np.float32)
    if spec.board_visible:
        ring = np.asarray(spec.board_footprint_m().exterior.coords)[:-1]
        uv = camera.project(np.c_[ring, np.zeros(len(ring))], distort=False)
        if np.all(np.isfinite(uv)):
            paper = np.zeros((h, w), np.uint8)
            cv2.fillPoly(paper, [np.round(uv * 16).astype(np.int32)], 1, lineType=cv2.LINE_AA, shift=4)
            floor *= 1.0 - paper.astype(np.float32)
    # viewing angle of each pixel's ray against the floor's normal
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    rays = np.stack([u, v, np.ones_like(u)], -1) @ np.linalg.inv(camera.K).T @ camera.R
    cos = np.abs(rays[..., 2]) / np.linalg.norm(rays, axis=-1)
    r0 = float(spec.floor_reflectance)
    fresnel = (r0 + (1.0 - r0) * (1.0 - cos) ** 5).astype(np.float32)
    return mirror, floor * fresnel
