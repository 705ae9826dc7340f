"""Synthetic room photos with exact ground truth (tooling for tests, benchmarks and training; not a runtime stage).

A :class:`RoomSpec` describes a room in the floor frame (origin at the
board's first inner corner, x along the board's first row, z up, metres):
floor polygon (rectangular, L-shaped or irregular), walls with baseboards,
a door opening onto a darker space, windows onto a bright outside with a
light just inside them, procedural floor and wall materials (or textures cut
from scikit-image's bundled photographs), glossy floors (polished ones
mirror the room and its ceiling lights), clutter (boxes,
cylinders, tables, sofa-like blocks) standing on the floor and hiding it,
lights, and the printed checkerboard lying on the floor (or no board).
:func:`random_room_spec` and :func:`random_camera` draw them from a seeded
generator; :func:`randomize_room_spec` and :func:`random_room_camera` widen
the draw for training a segmenter (domain randomisation);
:func:`render_room` renders a photo plus its exact floor mask (clutter is
not floor).

The board is geometry, not a texture: one flat-coloured quad per printed
cell (squares and a one-square white margin) on a regular grid, at
``BOARD_Z_M`` (0) in a hole cut out of the floor, so nothing
blurs or z-fights its corners. Frames are supersampled 2x by default
(``render_room(ssaa=2)``) on top of the renderer's 4x MSAA, and box filtered.

This package renders through :mod:`pipeline.render`, so like
:mod:`models.training` it may import ``pipeline`` (see tests/test_layering.py);
nothing in ``pipeline``, ``calibration``, ``synth`` or the rest of ``models``
imports it. Modules: :mod:`~models.synthroom.spec` (the spec, the camera look,
the photo), :mod:`~models.synthroom.draw` (random specs),
:mod:`~models.synthroom.cameras` (random cameras),
:mod:`~models.synthroom.textures`, :mod:`~models.synthroom.geometry` (the room
as surfaces), :mod:`~models.synthroom.photo` (the render),
:mod:`~models.synthroom.cli`.

Run ``arlayout synthroom --seed 3 --size 1280x960 --out examples/room.png``
to write one photo (plus ``--mask-out`` and ``--camera-out`` for its truth).
"""

from models.synthroom.cameras import random_camera, random_room_camera
from models.synthroom.cli import main
from models.synthroom.draw import light_truth, random_photo_spec, random_room_spec, randomize_room_spec
from models.synthroom.geometry import bent_sheet_xz, board_cells, printed_sheet_m
from models.synthroom.photo import render_room
from models.synthroom.spec import (
    BENT_SHEET_LIFT_M,
    BOARD_Z_M,
    CLUTTER_KINDS,
    FLOOR_KINDS,
    PHOTO_TEXTURES,
    WALL_KINDS,
    CameraLook,
    RoomSpec,
    SynthError,
    SynthPhoto,
)

__all__ = [
    "SynthError",
    "RoomSpec",
    "SynthPhoto",
    "random_room_spec",
    "random_camera",
    "random_room_camera",
    "randomize_room_spec",
    "CLUTTER_KINDS",
    "PHOTO_TEXTURES",
    "render_room",
    "board_cells",
    "printed_sheet_m",
    "FLOOR_KINDS",
    "WALL_KINDS",
    "BOARD_Z_M",
    "BENT_SHEET_LIFT_M",
    "bent_sheet_xz",
    "CameraLook",
    "random_photo_spec",
    "light_truth",
    "main",
]
