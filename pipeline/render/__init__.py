"""Offscreen rendering with the photo's camera (pyrender through EGL).

This package is the only part of arlayout that touches OpenGL. Its modules:

- :mod:`~pipeline.render.gl`: pyrender's import for EGL, the reusable offscreen
  :class:`Renderer` (its framebuffer patches), one shared renderer per thread,
  scene nodes added in a fixed order;
- :mod:`~pipeline.render.camera`: OpenCV camera to OpenGL camera, depth
  buffer to metres, each pixel's floor point;
- :mod:`~pipeline.render.lens`: the lens distortion warp of a pinhole render;
- :mod:`~pipeline.render.compose`: supersampling, premultiplied to straight
  colour, split (full-resolution depth, half-resolution colour) frames;
- :mod:`~pipeline.render.objects`: lights, render objects, the render result;
- :mod:`~pipeline.render.materials`: render objects as pyrender meshes;
- :mod:`~pipeline.render.shadows`: floor shadows and contact darkening;
- :mod:`~pipeline.render.furniture`: :func:`render_objects`, the furniture render;
- :mod:`~pipeline.render.surfaces`: textured surfaces (the synthetic room generator's render);
- :mod:`~pipeline.render.board`: the virtual board's alignment with the detected corners.
"""

from pipeline.render.board import BoardAlignmentError, board_alignment_px, board_mesh
from pipeline.render.camera import ZFAR_M, ZNEAR_M, floor_xy_from_pixels, gl_camera_pose, intrinsics_camera, linear_depth
from pipeline.render.compose import downsample_box
from pipeline.render.furniture import render_objects
from pipeline.render.gl import EGL_INSTALL_HINT, Renderer, get_renderer
from pipeline.render.objects import (
    DEFAULT_LIGHTING,
    Lighting,
    RenderObject,
    RenderResult,
    linear_albedo_mesh,
    objects_from_placements,
)
from pipeline.render.surfaces import SceneLights, Surface, render_surfaces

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
    "linear_depth",
    "ZNEAR_M",
    "ZFAR_M",
]
