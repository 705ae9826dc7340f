"""Synthetic room photos with exact ground truth.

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
blurs or z-fights its corners. Frames are supersampled 3x and box filtered.

Run ``python -m pipeline.synthroom --seed 3 --size 1280x960 --out examples/room.png``
to write one photo (plus ``--mask-out`` and ``--camera-out`` for its truth).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass, replace
from functools import lru_cache

import cv2
import numpy as np
import shapely
import shapely.affinity
import shapely.geometry as sg

from calibration.board_photometry import PAPER_ALBEDO, TONER_ALBEDO
from pipeline.errors import ArlayoutError
from pipeline.render import Renderer, SceneLights, Surface, render_surfaces
from pipeline.scene import Camera, board_object_points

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

FLOOR_KINDS = ("wood", "tiles", "carpet", "concrete", "photo")
WALL_KINDS = ("paint", "stripes", "photo", "tiles")
CLUTTER_KINDS = ("box", "cylinder", "table", "sofa")
PHOTO_TEXTURES = ("brick", "grass", "gravel", "camera", "coffee", "astronaut", "chelsea", "rocket", "coins",
                  "moon", "immunohistochemistry", "hubble_deep_field", "cell", "clock", "text", "page")
"""scikit-image bundled photographs usable as ``floor_kind``/``wall_kind`` ``"photo"`` textures."""
BOARD_Z_M = 0.0
"""Height of the printed board above the floor plane: 0, as the floor has a hole where the board lies (no z-fighting)."""
BENT_SHEET_LIFT_M = 5e-4
"""A bent sheet (``RoomSpec.board_bend_m``) lies on the floor without a hole, this much above it where it touches."""

_PAINTS = [
    (0.93, 0.92, 0.88), (0.90, 0.86, 0.78), (0.82, 0.84, 0.85), (0.75, 0.82, 0.88), (0.78, 0.84, 0.74),
    (0.92, 0.85, 0.80), (0.70, 0.70, 0.72), (0.95, 0.95, 0.95), (0.86, 0.80, 0.66), (0.66, 0.74, 0.78),
]
_FLOOR_BASE = {
    "wood": [(0.55, 0.36, 0.20), (0.70, 0.52, 0.34), (0.42, 0.27, 0.16), (0.78, 0.64, 0.46), (0.35, 0.24, 0.17)],
    "tiles": [(0.85, 0.84, 0.80), (0.60, 0.60, 0.60), (0.78, 0.70, 0.58), (0.68, 0.40, 0.28), (0.35, 0.35, 0.37)],
    "carpet": [(0.55, 0.53, 0.50), (0.45, 0.47, 0.55), (0.62, 0.56, 0.46), (0.40, 0.30, 0.28), (0.30, 0.38, 0.32)],
    "concrete": [(0.58, 0.58, 0.56), (0.50, 0.50, 0.52), (0.66, 0.64, 0.60)],
}


class SynthError(ArlayoutError):
    """A synthetic room that cannot be made as asked (bad spec, no camera pose fits)."""


@dataclass(frozen=True)
class CameraLook:
    """A known camera applied to a render: exposure, white balance, lens blur, tone curve, noise, JPEG.

    In this order, on the render's linear light (pyrender's output decoded with
    its ``x ** 2.2``): times ``gain * wb_rgb``; a Gaussian blur of
    ``blur_sigma_px``; ``y = offset + (255 - offset) * clip(x, 0, 1) ** (1 / gamma)``;
    Gaussian noise of ``noise_std`` levels; rounding to 8 bits; a JPEG round trip
    at ``jpeg_quality`` (None: none).
    """

    gamma: float = 2.2
    offset: float = 0.0
    gain: float = 1.0
    wb_rgb: tuple = (1.0, 1.0, 1.0)
    blur_sigma_px: float = 0.0
    noise_std: float = 0.0
    jpeg_quality: int | None = None

    def __post_init__(self):
        if not (1.0 <= self.gamma <= 3.2 and 0 <= self.offset < 128 and self.gain > 0 and self.blur_sigma_px >= 0
                and self.noise_std >= 0 and len(self.wb_rgb) == 3 and min(self.wb_rgb) > 0):
            raise SynthError(f"bad CameraLook {self}: gamma in [1, 3.2], offset in [0, 128), gain > 0, "
                             "blur and noise >= 0, three positive white-balance gains")
        if self.jpeg_quality is not None and not 1 <= int(self.jpeg_quality) <= 100:
            raise SynthError(f"`jpeg_quality` must be 1..100 or None, got {self.jpeg_quality}")

    def apply(self, rgb: np.ndarray, seed: int) -> np.ndarray:
        """The photo (H, W, 3) uint8 from pyrender's colour (H, W, 3) float in [0, 1]."""
        lin = np.power(np.clip(rgb, 0, 1).astype(np.float32), np.float32(2.2))
        lin *= (np.float32(self.gain) * np.asarray(self.wb_rgb, np.float32))
        if self.blur_sigma_px > 0:
            lin = cv2.GaussianBlur(lin, (0, 0), self.blur_sigma_px)
        y = self.offset + (255.0 - self.offset) * np.power(np.clip(lin, 0, 1), np.float32(1.0 / self.gamma))
        if self.noise_std > 0:
            y = y + np.random.default_rng(seed + 1).normal(0, self.noise_std, y.shape).astype(np.float32)
        img = np.clip(y + 0.5, 0, 255).astype(np.uint8)
        if self.jpeg_quality is not None:
            ok, buf = cv2.imencode(".jpg", img[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, int(self.jpeg_quality)])
            img = np.ascontiguousarray(cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1])
        return img

    def illuminant_rgb(self, light_rgb) -> tuple[float, float, float]:
        """The paper's colour in linear light as this camera records it under ``light_rgb``, mean 1."""
        c = np.asarray(self.wb_rgb, float) * np.asarray(light_rgb, float)
        return tuple(float(v) for v in c / c.mean())


@dataclass(frozen=True, eq=False)
class RoomSpec:
    """A synthetic room in the floor frame.

    Parameters
    ----------
    floor_polygon_m : tuple of (x, y)
        Floor outline, counter-clockwise, metres, floor frame. Must contain
        the board with its margin.
    wall_height_m : float
    baseboard_height_m : float
        Height of the baseboard strip at the bottom of every wall (0 for none).
    baseboard_rgb, wall_rgb, wall_rgb2 : (float, float, float)
        Colours in [0, 1]; ``wall_rgb2`` is the second stripe colour.
    wall_kind : str
        One of :data:`WALL_KINDS`. ``"tiles"``: square tiles of ``wall_tile_m``
        in ``wall_rgb`` with grout lines in ``wall_rgb2``, up to
        ``wall_tile_top_m`` (paint of ``wall_rgb2`` above it, when lower than
        the wall), as in bathrooms and kitchens.
    wall_tile_m : float
        Tile size for ``"tiles"``, metres.
    wall_tile_top_m : float or None
        Height the tiles reach (None: the whole wall).
    wall_roughness : float
        PBR roughness of the walls (glazed tiles are glossier than paint).
    stripe_m : float
        Stripe width for ``"stripes"``.
    floor_kind : str
        One of :data:`FLOOR_KINDS`.
    floor_rgb : (float, float, float)
        Base colour of the floor material.
    floor_scale_m : float
        Plank width (wood), tile size (tiles), or noise grain (carpet, concrete).
    floor_angle_rad : float
        Orientation of planks and tiles (aligned with the walls).
    texture_seed : int
        Seed of the procedural textures and sensor noise.
    door : (int, float, float, float) or None
        ``(edge_index, offset_m, width_m, height_m)``: an opening in wall
        ``edge_index`` (from vertex i to i + 1), starting ``offset_m`` along it.
    ambient, key_dir_floor, key_intensity, point_light_m, point_intensity
        Lighting: ambient grey level, a directional light, a point light
        (position in metres, floor frame, intensity in candela).
    light_rgb : (float, float, float)
        Tint of the lights (warm or cool white).
    board : (int, int, float)
        ``(cols, rows, square_m)`` of the printed board (inner corners).
    board_margin_squares : float
        White margin beyond the outer squares, in squares.
    board_sheet_m : (float, float, float, float) or None
        ``(x_min, y_min, x_max, y_max)`` of the paper sheet the board is
        printed on, floor frame; None: the white margin above is the paper.
        :func:`printed_sheet_m` gives the sheet ``arlayout board`` prints.
    noise_std : float
        Sensor noise, 8-bit levels.
    vignette : float
        Lens vignetting: brightness falls by this fraction at the image corners.
    floor_photo, wall_photo : str
        Name in :data:`PHOTO_TEXTURES` for the ``"photo"`` kinds (tiled,
        tinted by ``floor_rgb`` / ``wall_rgb``).
    floor_roughness : float or None
        PBR roughness of the floor; None for the kind's default. Low values
        (0.1 to 0.3) give a glossy floor with specular highlights of the lights.
    floor_reflectance : float
        Mirror image of the room in the floor (polished stone, lacquered
        wood, glazed tiles): its reflectance at normal incidence, rising
        towards 1 at grazing angles (Schlick's Fresnel term) and blurred in
        proportion to the floor's roughness. 0 (default) renders none.
    ceiling_lights : tuple of (float, float, float, float, float)
        ``(x_m, y_m, width_m, depth_m, yaw_rad)`` light panels on the
        ceiling, seen in the floor's mirror image (bright rectangles, the
        strongest reflections in a polished floor).
    windows : tuple of (int, float, float, float, float)
        ``(edge_index, offset_m, width_m, sill_m, top_m)``: openings in the
        walls onto a bright outside, each with a point light just inside it.
    window_intensity : float
        Intensity (candela) of the light inside each window.
    clutter : tuple of (str, float, float, float, float, float, float, (float, float, float))
        ``(kind, x_m, y_m, width_m, depth_m, height_m, yaw_rad, rgb)``
        objects standing on the floor (:data:`CLUTTER_KINDS`); they are not floor.
    board_visible : bool
        False renders the floor without the printed board.
    board_bend_m : float
        The printed sheet not lying flat: bent as a cylinder about the
        board's y axis, its middle this much above its two ends (a bow), or,
        when negative, its two ends this much above its middle (a curl).
        The paper does not stretch: the squares keep their size along the
        arc. 0 (default) lies flat in the floor's hole; a bent sheet lies on
        the floor, lifted by :data:`BENT_SHEET_LIFT_M`.
    texture_max_px : int
        Longest side of the floor texture (lower is faster to render).
    look : CameraLook or None
        A known camera response, white balance, blur and JPEG compression
        applied to the render (see :class:`CameraLook`); the board is then
        printed with :data:`calibration.board_photometry.PAPER_ALBEDO` and
        ``TONER_ALBEDO``. None (default): the render as pyrender writes it.
    """

    floor_polygon_m: tuple
    wall_height_m: float = 2.6
    baseboard_height_m: float = 0.1
    baseboard_rgb: tuple = (0.95, 0.95, 0.93)
    wall_kind: str = "paint"
    wall_rgb: tuple = (0.9, 0.88, 0.84)
    wall_rgb2: tuple = (0.8, 0.78, 0.74)
    stripe_m: float = 0.15
    wall_tile_m: float = 0.2
    wall_tile_top_m: float | None = None
    wall_roughness: float = 0.95
    floor_kind: str = "wood"
    floor_rgb: tuple = (0.55, 0.36, 0.2)
    floor_scale_m: float = 0.15
    floor_angle_rad: float = 0.0
    texture_seed: int = 0
    door: tuple | None = None
    ambient: float = 0.35
    key_dir_floor: tuple = (0.2, 0.3, -1.0)
    key_intensity: float = 2.0
    point_light_m: tuple | None = None
    point_intensity: float = 8.0
    light_rgb: tuple = (1.0, 1.0, 1.0)
    board: tuple = (9, 6, 0.04)
    board_margin_squares: float = 1.0
    board_sheet_m: tuple | None = None
    noise_std: float = 1.5
    vignette: float = 0.0
    floor_photo: str = "gravel"
    wall_photo: str = "brick"
    floor_roughness: float | None = None
    floor_reflectance: float = 0.0
    ceiling_lights: tuple = ()
    windows: tuple = ()
    window_intensity: float = 6.0
    clutter: tuple = ()
    board_visible: bool = True
    texture_max_px: int = 1024
    board_bend_m: float = 0.0
    look: "CameraLook | None" = None

    def __post_init__(self):
        poly = sg.Polygon(self.floor_polygon_m)
        if not poly.is_valid or poly.area <= 0:
            raise SynthError(f"`floor_polygon_m` must be a simple polygon with positive area, got {self.floor_polygon_m}")
        poly = shapely.geometry.polygon.orient(poly, 1.0)
        object.__setattr__(self, "floor_polygon_m", tuple(tuple(map(float, c)) for c in poly.exterior.coords[:-1]))
        cols, rows, sq = self.board
        if int(cols) < 2 or int(rows) < 2 or not sq > 0:
            raise SynthError(f"`board` must be (cols >= 2, rows >= 2, square_m > 0), got {self.board}")
        object.__setattr__(self, "board", (int(cols), int(rows), float(sq)))
        if self.board_sheet_m is not None:
            x0, y0, x1, y1 = (float(v) for v in self.board_sheet_m)
            if not (x0 < -sq and y0 < -sq and x1 > cols * sq and y1 > rows * sq):
                raise SynthError(f"`board_sheet_m` {self.board_sheet_m} must hold the board's squares with a white "
                                 f"border, ({-sq}, {-sq}) to ({cols * sq}, {rows * sq}) m")
            object.__setattr__(self, "board_sheet_m", (x0, y0, x1, y1))
        half_m = 0.5 * (self.board_footprint_m().bounds[2] - self.board_footprint_m().bounds[0])
        if not (math.isfinite(self.board_bend_m) and abs(self.board_bend_m) <= 0.2 * half_m):
            raise SynthError(f"`board_bend_m` must be a few millimetres, at most a fifth of the sheet's half length "
                             f"({0.2 * half_m:.3f} m), got {self.board_bend_m}")
        if not poly.contains(self.board_footprint_m()):
            raise SynthError("the board (with its margin) must lie inside `floor_polygon_m`; move the room or the board")
        if self.floor_kind not in FLOOR_KINDS:
            raise SynthError(f"`floor_kind` must be one of {FLOOR_KINDS}, got {self.floor_kind!r}")
        if self.wall_kind not in WALL_KINDS:
            raise SynthError(f"`wall_kind` must be one of {WALL_KINDS}, got {self.wall_kind!r}")
        if self.wall_kind == "tiles" and not self.wall_tile_m > 0:
            raise SynthError(f"`wall_tile_m` must be positive, got {self.wall_tile_m}")
        if not 0.0 <= self.floor_reflectance < 1.0:
            raise SynthError(f"`floor_reflectance` must be in [0, 1), got {self.floor_reflectance}")
        if not 0.0 <= self.vignette < 1.0:
            raise SynthError(f"`vignette` must be in [0, 1), got {self.vignette}")
        if not self.wall_height_m > 0:
            raise SynthError(f"`wall_height_m` must be positive, got {self.wall_height_m}")
        if self.door is not None:
            e, off, dw, dh = self.door
            n = len(self.floor_polygon_m)
            if not 0 <= int(e) < n:
                raise SynthError(f"`door` edge index must be 0..{n - 1}, got {e}")
            a, b = np.array(self.floor_polygon_m[int(e)]), np.array(self.floor_polygon_m[(int(e) + 1) % n])
            L = float(np.linalg.norm(b - a))
            if off < 0 or off + dw > L or dw <= 0 or not 0 < dh <= self.wall_height_m:
                raise SynthError(
                    f"`door` {self.door} does not fit wall {e} (length {L:.2f} m, height {self.wall_height_m} m)"
                )
        if self.floor_kind == "photo" and self.floor_photo not in PHOTO_TEXTURES:
            raise SynthError(f"`floor_photo` must be one of {PHOTO_TEXTURES}, got {self.floor_photo!r}")
        if self.wall_kind == "photo" and self.wall_photo not in PHOTO_TEXTURES:
            raise SynthError(f"`wall_photo` must be one of {PHOTO_TEXTURES}, got {self.wall_photo!r}")
        n = len(self.floor_polygon_m)
        spans = {}
        if self.door is not None:
            spans.setdefault(int(self.door[0]), []).append((self.door[1], self.door[1] + self.door[2]))
        for wdw in self.windows:
            e, off, ww, sill, top = wdw
            if not 0 <= int(e) < n:
                raise SynthError(f"window edge index must be 0..{n - 1}, got {e}")
            a, b = np.array(self.floor_polygon_m[int(e)]), np.array(self.floor_polygon_m[(int(e) + 1) % n])
            L = float(np.linalg.norm(b - a))
            if off < 0 or off + ww > L or ww <= 0 or not 0 < sill < top <= self.wall_height_m:
                raise SynthError(f"window {tuple(wdw)} does not fit wall {e} (length {L:.2f} m, "
                                 f"height {self.wall_height_m} m); need 0 <= offset, offset + width <= length, "
                                 "0 < sill < top <= wall height")
            spans.setdefault(int(e), []).append((off, off + ww))
        for e, sp in spans.items():
            sp = sorted(sp)
            if any(sp[i][1] > sp[i + 1][0] for i in range(len(sp) - 1)):
                raise SynthError(f"openings on wall {e} overlap ({sp}); move the door or the windows apart")
        for item in self.ceiling_lights:
            if len(item) != 5 or not (item[2] > 0 and item[3] > 0):
                raise SynthError(f"ceiling lights are (x, y, width > 0, depth > 0, yaw), got {item!r}")
        for item in self.clutter:
            if len(item) != 8 or item[0] not in CLUTTER_KINDS:
                raise SynthError(f"clutter items are (kind in {CLUTTER_KINDS}, x, y, w, d, h, yaw, rgb), got {item!r}")
            if not (item[3] > 0 and item[4] > 0 and item[5] > 0):
                raise SynthError(f"clutter sizes must be positive, got {item!r}")

    @property
    def polygon(self) -> sg.Polygon:
        """The floor outline as a shapely Polygon (counter-clockwise)."""
        return sg.Polygon(self.floor_polygon_m)

    def board_footprint_m(self) -> sg.Polygon:
        """The printed board's area with its white margin (the sheet, when given), floor frame."""
        if self.board_sheet_m is not None:
            return sg.box(*self.board_sheet_m)
        cols, rows, s = self.board
        m = (1.0 + self.board_margin_squares) * s
        return sg.box(-m, -m, (cols - 1) * s + m, (rows - 1) * s + m)


@dataclass(frozen=True, eq=False)
class SynthPhoto:
    """A rendered synthetic photo and its ground truth.

    Attributes
    ----------
    image : ndarray of shape (H, W, 3) and dtype uint8
        RGB photo.
    camera : Camera
        The exact camera (``intrinsics_source="synthetic"``).
    floor_mask : ndarray of shape (H, W) and dtype bool
        Visible floor of the room (board included): pixels at least half
        covered by it in a flat label render.
    floor_polygon_m : shapely Polygon
        The room's floor outline, floor frame.
    board_spec : (int, int, float)
        ``(cols, rows, square_m)``.
    spec : RoomSpec
    """

    image: np.ndarray
    camera: Camera
    floor_mask: np.ndarray
    floor_polygon_m: sg.Polygon
    board_spec: tuple
    spec: RoomSpec


# --- random specs and cameras ------------------------------------------------------


def _u(rng, lo_hi):
    lo, hi = lo_hi
    return float(lo) if lo == hi else float(rng.uniform(lo, hi))


def _jitter(rng, rgb, amount=0.04):
    return tuple(float(np.clip(c + rng.uniform(-amount, amount), 0, 1)) for c in rgb)


def random_room_spec(
    rng: np.random.Generator,
    *,
    board=(9, 6, 0.04),
    shape: str | None = None,
    size_m=(3.2, 6.5),
    paper: str | None = None,
) -> RoomSpec:
    """Draw a random room around the board.

    Parameters
    ----------
    rng : numpy Generator
    board : (int, int, float)
        ``(cols, rows, square_m)`` of the printed board.
    shape : {"rect", "L", "irregular", None}
        Room outline; None picks rect or L (rectangles twice as often).
        ``"irregular"`` cuts one or two corners of a rectangle diagonally
        and may add an alcove.
    size_m : (float, float)
        Range of the room's side lengths, metres.
    paper : {"a4", "letter", "a3"} or None
        The board lies on the sheet ``arlayout board --paper PAPER`` prints
        (:func:`printed_sheet_m`); None: a white margin of one square.

    Returns
    -------
    RoomSpec

    >>> spec = random_room_spec(np.random.default_rng(0), shape="L")
    >>> len(spec.floor_polygon_m)
    6
    """
    if shape is None:
        shape = "L" if rng.random() < 1 / 3 else "rect"
    if shape not in ("rect", "L", "irregular"):
        raise SynthError(f"`shape` must be 'rect', 'L', 'irregular' or None, got {shape!r}")
    cols, rows, sq = int(board[0]), int(board[1]), float(board[2])
    W, D = _u(rng, size_m), _u(rng, size_m)
    if shape == "rect":
        room = [(0, 0), (W, 0), (W, D), (0, D)]
    elif shape == "irregular":
        room = _irregular_outline(rng, W, D)
    else:
        W, D = max(W, 4.0), max(D, 4.0)
        a, b = W * rng.uniform(0.3, 0.5), D * rng.uniform(0.3, 0.5)
        room = [(0, 0), (W, 0), (W, D - b), (W - a, D - b), (W - a, D), (0, D)]
    room_poly = sg.Polygon(room)
    half_diag = 0.5 * math.hypot((cols + 3) * sq, (rows + 3) * sq)
    sheet = None if paper is None else printed_sheet_m(cols, rows, sq, paper)
    if sheet is not None:  # the sheet's farthest corner from the board's centre
        half_diag = max(math.hypot(x - (cols - 1) * sq / 2, y - (rows - 1) * sq / 2)
                        for x in sheet[::2] for y in sheet[1::2])
    inner = room_poly.buffer(-(half_diag + 0.4))
    if inner.is_empty:
        raise SynthError(f"a {W:.1f} x {D:.1f} m room is too small for the board; raise `size_m`")
    minx, miny, maxx, maxy = inner.bounds
    while True:  # board centre: a uniform random point far enough from the walls
        q = np.array([rng.uniform(minx, maxx), rng.uniform(miny, maxy)])
        if inner.contains(sg.Point(q)):
            break
    phi = rng.uniform(0, 2 * math.pi)
    c, s = math.cos(phi), math.sin(phi)
    Rz = np.array([[c, -s], [s, c]])
    b_centre = np.array([(cols - 1) * sq / 2, (rows - 1) * sq / 2])
    poly_floor = [tuple(Rz @ (np.array(p, float) - q) + b_centre) for p in room]
    # room axes in the floor frame: room x = Rz @ (1, 0)
    floor_angle = phi

    wall_h = _u(rng, (2.4, 3.0))
    n = len(poly_floor)
    door = None
    if rng.random() < 0.85:
        lengths = [math.dist(poly_floor[i], poly_floor[(i + 1) % n]) for i in range(n)]
        ok = [i for i, L in enumerate(lengths) if L >= 1.8]
        if ok:
            e = int(rng.choice(ok))
            dw = _u(rng, (0.75, 0.95))
            off = _u(rng, (0.3, lengths[e] - dw - 0.3))
            door = (e, off, dw, _u(rng, (1.95, min(2.15, wall_h - 0.15))))
    kind = str(rng.choice(FLOOR_KINDS[:4], p=[0.4, 0.3, 0.15, 0.15]))
    base = _FLOOR_BASE[kind][int(rng.integers(len(_FLOOR_BASE[kind])))]
    scale = {"wood": (0.09, 0.22), "tiles": (0.2, 0.6), "carpet": (0.01, 0.03), "concrete": (0.3, 1.0)}[kind]
    paint = _jitter(rng, _PAINTS[int(rng.integers(len(_PAINTS)))])
    wall_kind = "stripes" if rng.random() < 0.2 else "paint"
    paint2 = tuple(float(np.clip(c * rng.uniform(0.82, 0.95), 0, 1)) for c in paint)
    bb_rgb = _jitter(rng, [(0.95, 0.95, 0.93), (0.35, 0.25, 0.18), (0.6, 0.6, 0.6), paint2][int(rng.integers(4))])
    centroid = np.asarray(sg.Polygon(poly_floor).centroid.coords[0])
    warm = rng.uniform(-1, 1)  # > 0: warm (tungsten-like) light, < 0: cool (daylight-like)
    if warm >= 0:
        light_rgb = (1.0, 1.0 - 0.06 * warm, 1.0 - 0.18 * warm)
    else:
        light_rgb = (1.0 + 0.1 * warm, 1.0 + 0.03 * warm, 1.0)
    light_rgb = tuple(float(c) for c in light_rgb)
    return RoomSpec(
        floor_polygon_m=tuple(poly_floor),
        wall_height_m=wall_h,
        baseboard_height_m=_u(rng, (0.08, 0.12)),
        baseboard_rgb=bb_rgb,
        wall_kind=wall_kind,
        wall_rgb=paint,
        wall_rgb2=paint2,
        stripe_m=_u(rng, (0.08, 0.25)),
        floor_kind=kind,
        floor_rgb=_jitter(rng, base, 0.05),
        floor_scale_m=_u(rng, scale),
        floor_angle_rad=floor_angle + (math.pi / 2 if rng.random() < 0.5 else 0.0),
        texture_seed=int(rng.integers(2**31)),
        door=door,
        ambient=_u(rng, (0.25, 0.5)),
        key_dir_floor=(float(rng.uniform(-0.6, 0.6)), float(rng.uniform(-0.6, 0.6)), -1.0),
        key_intensity=_u(rng, (1.0, 2.5)),
        point_light_m=(float(centroid[0]), float(centroid[1]), wall_h - 0.3),
        point_intensity=_u(rng, (2.0, 10.0)),
        light_rgb=light_rgb,
        board=(cols, rows, sq),
        board_sheet_m=sheet,
        noise_std=_u(rng, (0.5, 3.0)),
        vignette=_u(rng, (0.0, 0.35)),
    )


def random_photo_spec(rng: np.random.Generator, *, board=(9, 6, 0.04)) -> RoomSpec:
    """A room lit by one ceiling lamp plus ambient light, photographed through a random known :class:`CameraLook`.

    The lamp hangs 5 cm under the ceiling, 0.6 to 2.5 m (horizontally) from
    the board's centre; the sun (directional key) is off, so the lamp is the
    main light (see :func:`light_truth`).
    """
    spec = random_room_spec(rng, board=board)
    cols, rows, sq = spec.board
    centre = np.array([(cols - 1) * sq / 2, (rows - 1) * sq / 2])
    inner = spec.polygon.buffer(-0.3)
    for _ in range(200):
        ang, r = rng.uniform(0, 2 * math.pi), rng.uniform(0.6, 2.5)
        lamp = centre + r * np.array([math.cos(ang), math.sin(ang)])
        if inner.contains(sg.Point(lamp)):
            break
    else:
        lamp = np.asarray(spec.polygon.centroid.coords[0])
    look = CameraLook(
        gamma=_u(rng, (1.8, 2.6)), offset=_u(rng, (0.0, 4.0)), gain=_u(rng, (1.0, 1.8)),
        wb_rgb=(_u(rng, (0.85, 1.15)), 1.0, _u(rng, (0.8, 1.2))), blur_sigma_px=_u(rng, (0.5, 1.8)),
        noise_std=_u(rng, (0.8, 3.0)), jpeg_quality=None if rng.random() < 0.4 else int(rng.integers(80, 96)),
    )
    return replace(spec, key_intensity=0.0, ambient=_u(rng, (0.08, 0.2)),
                   point_light_m=(float(lamp[0]), float(lamp[1]), spec.wall_height_m - 0.05),
                   point_intensity=_u(rng, (6.0, 12.0)), vignette=0.0, noise_std=0.0, look=look)


def light_truth(spec: RoomSpec) -> dict:
    """What the generator knows of a :func:`random_photo_spec` room's light at the board.

    Returns ``direction_floor`` (unit 3-vector the lamp's light travels at the
    board's centre), ``lamp_m`` (the lamp's position) and ``illuminant_rgb``
    (the paper's colour as the camera records it, mean 1; needs ``spec.look``).
    """
    cols, rows, sq = spec.board
    centre = np.array([(cols - 1) * sq / 2, (rows - 1) * sq / 2, 0.0])
    out = {}
    if spec.point_light_m is not None:
        d = centre - np.asarray(spec.point_light_m, float)
        out["direction_floor"] = tuple(float(v) for v in d / np.linalg.norm(d))
        out["lamp_m"] = tuple(float(v) for v in spec.point_light_m)
    if spec.look is not None:
        out["illuminant_rgb"] = spec.look.illuminant_rgb(spec.light_rgb)
    return out


def _irregular_outline(rng, W, D):
    """A rectangle W x D with one or two corners cut diagonally and maybe an alcove; CCW vertices."""
    W, D = max(W, 3.6), max(D, 3.6)
    corners = [(0.0, 0.0), (W, 0.0), (W, D), (0.0, D)]
    cut = set(rng.choice(4, size=int(rng.integers(1, 3)), replace=False).tolist())
    out = []
    for i, (x, y) in enumerate(corners):
        if i not in cut:
            out.append((x, y))
            continue
        c = rng.uniform(0.5, 1.3)
        prev, nxt = np.array(corners[i - 1]), np.array(corners[(i + 1) % 4])
        p = np.array([x, y])
        out.append(tuple(p + (prev - p) / np.linalg.norm(prev - p) * c))
        out.append(tuple(p + (nxt - p) / np.linalg.norm(nxt - p) * c))
    poly = sg.Polygon(out)
    aw, ad = rng.uniform(0.9, 1.6), rng.uniform(0.5, 1.0)
    if rng.random() < 0.5 and W - aw - 2.6 > 0:  # an alcove on the top wall, clear of cut corners
        x0 = rng.uniform(1.3, W - aw - 1.3)
        poly = poly.union(sg.box(x0, D - 0.01, x0 + aw, D + ad)).simplify(1e-6)
        if not isinstance(poly, sg.Polygon):
            poly = sg.Polygon(out)
    poly = shapely.geometry.polygon.orient(poly, 1.0)
    return [tuple(map(float, c)) for c in poly.exterior.coords[:-1]]


def randomize_room_spec(rng: np.random.Generator, spec: RoomSpec, *, p_photo_floor=0.2, p_photo_wall=0.2,
                        p_glossy=0.3, p_window=0.5, max_clutter=6, p_no_board=0.15,
                        texture_max_px: int = 512, p_tiled_wall: float = 0.0,
                        p_mirror_floor: float = 0.0, p_pale_floor: float = 0.0, p_dark_wall: float = 0.0) -> RoomSpec:
    """Widen a room for segmenter training: photo textures, gloss, windows, clutter, sometimes no board.

    Parameters
    ----------
    rng : numpy Generator
    spec : RoomSpec
        A room from :func:`random_room_spec`.
    p_photo_floor, p_photo_wall : float
        Probability of a floor / wall texture cut from :data:`PHOTO_TEXTURES`.
    p_glossy : float
        Probability of a glossy floor (roughness 0.1 to 0.3).
    p_window : float
        Probability of each of up to two windows.
    max_clutter : int
        Up to this many clutter objects, clear of the board.
    p_no_board : float
        Probability that the board is not rendered.
    p_tiled_wall : float
        Probability of tiled walls (glossy or matt, full height or up to
        1.0 to 2.2 m), drawn after everything else; 0 (default) draws nothing,
        so a seed gives the room it gave before tiled walls existed.
    p_mirror_floor : float
        Probability of a polished floor that mirrors the room (roughness
        0.05 to 0.3, ``floor_reflectance`` 0.05 to 0.4), drawn after the
        tiled walls; 0 (default) draws nothing, as for ``p_tiled_wall``.
    p_pale_floor : float
        Probability of a pale floor (white or light grey tiles, speckled
        vinyl or terrazzo, grey levels 0.72 to 0.97), drawn after the
        mirror: real floors are often as light as the walls, which the other
        draws rarely make.
    p_dark_wall : float
        Probability of walls painted darker than most floors (grey levels
        0.2 to 0.55), drawn last.
    texture_max_px : int
        Floor texture size (training renders are small).

    Returns
    -------
    RoomSpec

    >>> rng = np.random.default_rng(0)
    >>> spec = randomize_room_spec(rng, random_room_spec(rng), max_clutter=3, p_no_board=0.0)
    >>> spec.board_visible, len(spec.clutter) <= 3
    (True, True)
    """
    poly = spec.polygon
    pts = np.asarray(spec.floor_polygon_m)
    n = len(pts)
    kw = {"texture_max_px": int(texture_max_px)}
    if rng.random() < p_photo_floor:
        kw["floor_kind"] = "photo"
        kw["floor_photo"] = str(rng.choice(PHOTO_TEXTURES))
        kw["floor_scale_m"] = _u(rng, (0.5, 2.5))
    if rng.random() < p_photo_wall:
        kw["wall_kind"] = "photo"
        kw["wall_photo"] = str(rng.choice(PHOTO_TEXTURES))
    if rng.random() < p_glossy:
        kw["floor_roughness"] = _u(rng, (0.1, 0.3))
    # windows on walls without the door, or beside it
    windows = []
    used = {}
    if spec.door is not None:
        used[int(spec.door[0])] = [(spec.door[1] - 0.2, spec.door[1] + spec.door[2] + 0.2)]
    for _ in range(2):
        if rng.random() >= p_window:
            continue
        e = int(rng.integers(n))
        L = float(np.linalg.norm(pts[(e + 1) % n] - pts[e]))
        ww = _u(rng, (0.6, 1.8))
        if L < ww + 0.6:
            continue
        off = _u(rng, (0.3, L - ww - 0.3))
        if any(off < b and off + ww > a for a, b in used.get(e, [])):
            continue
        sill = _u(rng, (0.3, 1.0))
        top = _u(rng, (min(sill + 0.8, spec.wall_height_m - 0.1), spec.wall_height_m - 0.1))
        if top <= sill:
            continue
        windows.append((e, off, ww, sill, top))
        used.setdefault(e, []).append((off - 0.2, off + ww + 0.2))
    kw["windows"] = tuple(windows)
    kw["window_intensity"] = _u(rng, (3.0, 15.0))
    # clutter clear of the board and inside the room
    keep_out = spec.board_footprint_m().buffer(0.15)
    items = []
    for _ in range(int(rng.integers(0, max_clutter + 1))):
        kind = str(rng.choice(CLUTTER_KINDS, p=[0.4, 0.2, 0.25, 0.15]))
        if kind == "box":
            size = (_u(rng, (0.2, 1.2)), _u(rng, (0.2, 1.0)), _u(rng, (0.1, 1.2)))
        elif kind == "cylinder":
            r = _u(rng, (0.08, 0.4))
            size = (2 * r, 2 * r, _u(rng, (0.2, 1.1)))
        elif kind == "table":
            size = (_u(rng, (0.6, 1.6)), _u(rng, (0.5, 1.0)), _u(rng, (0.4, 0.8)))
        else:
            size = (_u(rng, (1.2, 2.2)), _u(rng, (0.7, 1.0)), _u(rng, (0.7, 0.95)))
        minx, miny, maxx, maxy = poly.bounds
        for _try in range(10):
            x, y = rng.uniform(minx, maxx), rng.uniform(miny, maxy)
            yaw = rng.uniform(0, 2 * math.pi)
            fp = shapely.affinity.rotate(sg.box(-size[0] / 2, -size[1] / 2, size[0] / 2, size[1] / 2), yaw,
                                         use_radians=True)
            fp = shapely.affinity.translate(fp, x, y)
            if poly.buffer(-0.02).contains(fp) and not fp.intersects(keep_out) and not any(
                    fp.intersects(o) for o in (it[1] for it in items)):
                rgb = tuple(float(c) for c in rng.uniform(0.05, 0.95, 3))
                items.append(((kind, float(x), float(y), *map(float, size), float(yaw), rgb), fp))
                break
    kw["clutter"] = tuple(it[0] for it in items)
    kw["board_visible"] = bool(rng.random() >= p_no_board)
    if p_tiled_wall > 0 and rng.random() < p_tiled_wall:
        kw["wall_kind"] = "tiles"
        kw["wall_rgb"] = _jitter(rng, [(0.95, 0.95, 0.95), (0.85, 0.88, 0.9), (0.7, 0.8, 0.85), (0.85, 0.82, 0.75),
                                       (0.45, 0.55, 0.6), (0.3, 0.3, 0.32)][int(rng.integers(6))])
        kw["wall_rgb2"] = _jitter(rng, [(0.9, 0.9, 0.88), (0.6, 0.6, 0.6), (0.35, 0.35, 0.35)][int(rng.integers(3))])
        kw["wall_tile_m"] = _u(rng, (0.1, 0.4))
        kw["wall_tile_top_m"] = None if rng.random() < 0.5 else _u(rng, (1.0, min(2.2, spec.wall_height_m)))
        kw["wall_roughness"] = _u(rng, (0.15, 0.6))
    if p_mirror_floor > 0 and rng.random() < p_mirror_floor:
        kw["floor_roughness"] = _u(rng, (0.05, 0.3))
        kw["floor_reflectance"] = _u(rng, (0.05, 0.4))
        minx, miny, maxx, maxy = poly.bounds
        lights = []
        for _ in range(int(rng.integers(0, 7))):
            x, y = rng.uniform(minx, maxx), rng.uniform(miny, maxy)
            if poly.contains(sg.Point(x, y)):
                lights.append((float(x), float(y), _u(rng, (0.3, 1.2)), _u(rng, (0.15, 0.6)),
                               float(rng.uniform(0, math.pi))))
        kw["ceiling_lights"] = tuple(lights)
    if p_pale_floor > 0 and rng.random() < p_pale_floor:
        v = _u(rng, (0.72, 0.97))
        tint = rng.uniform(-0.04, 0.04, 3)
        kw["floor_rgb"] = tuple(float(c) for c in np.clip(v * (1 + tint), 0, 1))
        if rng.random() < 0.5:
            kw["floor_kind"], kw["floor_scale_m"] = "tiles", _u(rng, (0.25, 0.6))
        else:
            kw["floor_kind"], kw["floor_scale_m"] = "concrete", _u(rng, (0.05, 0.4))
    if p_dark_wall > 0 and rng.random() < p_dark_wall:
        v = _u(rng, (0.2, 0.55))
        kw["wall_kind"] = "paint"
        kw["wall_rgb"] = tuple(float(c) for c in np.clip(v * (1 + rng.uniform(-0.25, 0.25, 3)), 0, 1))
    return replace(spec, **kw)


def _look_rotation(heading_rad: float, pitch_down_rad: float, roll_rad: float) -> np.ndarray:
    """``R`` of ``cam_from_floor`` for a camera looking along ``heading``, pitched down, rolled."""
    f = np.array([
        math.cos(heading_rad) * math.cos(pitch_down_rad),
        math.sin(heading_rad) * math.cos(pitch_down_rad),
        -math.sin(pitch_down_rad),
    ])
    x = np.cross(f, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(f, x)
    c, s = math.cos(roll_rad), math.sin(roll_rad)
    x, y = c * x + s * y, -s * x + c * y
    return np.stack([x, y, f])


def random_camera(
    rng: np.random.Generator,
    size_wh=(640, 480),
    *,
    room: RoomSpec | None = None,
    board=None,
    hfov_deg=(50, 75),
    height_m=(1.2, 1.7),
    pitch_down_deg=(25, 50),
    board_distance_m=(1.5, 3.5),
    roll_deg=(0, 0),
    border_frac: float = 0.04,
    min_square_px: float = 6.0,
    max_tries: int = 2000,
) -> Camera:
    """Draw a camera that sees the whole board (with its margin).

    Parameters
    ----------
    rng : numpy Generator
    size_wh : (int, int)
        Image size; the principal point is the image centre, square pixels.
    room : RoomSpec or None
        When given, the camera stands inside the room (0.25 m from walls,
        below the ceiling) with an unobstructed view of the board, and the
        board comes from ``room.board``.
    board : (int, int, float) or None
        Board when ``room`` is None; (9, 6, 0.04) by default.
    hfov_deg, height_m, pitch_down_deg, board_distance_m, roll_deg : (float, float)
        Ranges of the horizontal field of view, camera height, downward
        pitch, distance from the camera centre to the board centre, roll.
    border_frac : float
        The board's margin stays this fraction of the image size inside it.
    min_square_px : float
        Shortest projected edge of a board square, pixels: poses where the
        board is too small or too foreshortened for a corner detector are
        redrawn (0 disables the check).
    max_tries : int
        Poses drawn before giving up.

    Returns
    -------
    Camera

    Raises
    ------
    SynthError
        When no pose in the ranges satisfies the constraints.
    """
    w, h = (int(v) for v in size_wh)
    if w <= 0 or h <= 0:
        raise SynthError(f"`size_wh` must be positive, got {size_wh}")
    bd = room.board if room is not None else (board or (9, 6, 0.04))
    cols, rows, sq = int(bd[0]), int(bd[1]), float(bd[2])
    m = 2 * sq
    margin = np.array([[-m, -m, 0], [(cols - 1) * sq + m, -m, 0],
                       [(cols - 1) * sq + m, (rows - 1) * sq + m, 0], [-m, (rows - 1) * sq + m, 0]])
    if room is not None and room.board_sheet_m is not None:  # the whole sheet in view
        x0, y0, x1, y1 = room.board_sheet_m
        margin = np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]])
    centre = np.array([(cols - 1) * sq / 2, (rows - 1) * sq / 2, 0.0])
    grid = board_object_points(cols, rows, sq)
    poly = room.polygon if room is not None else None
    inner = _free_floor(room) if room is not None else None
    view_ok = poly.buffer(1e-6) if poly is not None else None
    for _ in range(max_tries):
        hfov = math.radians(_u(rng, hfov_deg))
        f = (w / 2) / math.tan(hfov / 2)
        K = np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1.0]])
        cam_h = _u(rng, height_m)
        dist = _u(rng, board_distance_m)
        if dist <= cam_h * 1.02:
            continue
        dh = math.sqrt(dist**2 - cam_h**2)
        if room is not None and cam_h > room.wall_height_m - 0.3:
            continue
        bearing = rng.uniform(0, 2 * math.pi)
        c_xy = centre[:2] - dh * np.array([math.cos(bearing), math.sin(bearing)])
        if inner is not None and not inner.contains(sg.Point(c_xy)):
            continue
        heading = bearing + math.radians(rng.uniform(-1, 1) * math.degrees(hfov) / 5)
        R = _look_rotation(heading, math.radians(_u(rng, pitch_down_deg)), math.radians(_u(rng, roll_deg)))
        C = np.array([c_xy[0], c_xy[1], cam_h])
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = -R @ C
        cam = Camera(K, np.zeros(5), (w, h), T, "synthetic")
        uv = cam.project(margin)
        if not np.all(np.isfinite(uv)):
            continue
        bx, by = border_frac * w, border_frac * h
        if uv[:, 0].min() < bx or uv[:, 0].max() > w - 1 - bx or uv[:, 1].min() < by or uv[:, 1].max() > h - 1 - by:
            continue
        if min_square_px > 0:
            g = cam.project(grid).reshape(rows, cols, 2)
            edge = min(np.linalg.norm(np.diff(g, axis=1), axis=2).min(), np.linalg.norm(np.diff(g, axis=0), axis=2).min())
            if edge < min_square_px:
                continue
        if view_ok is not None and not all(view_ok.contains(sg.LineString([c_xy, p[:2]])) for p in margin):
            continue
        return cam
    raise SynthError(
        f"no camera pose in the given ranges sees the whole {cols}x{rows} board after {max_tries} tries; "
        "widen `board_distance_m`, `pitch_down_deg` or `hfov_deg`, or use a bigger room"
    )


def _clutter_footprint(item) -> sg.Polygon:
    """Floor-frame footprint of a clutter item (its rotated bounding box)."""
    _, x, y, w, d, _, yaw, _ = item
    fp = shapely.affinity.rotate(sg.box(-w / 2, -d / 2, w / 2, d / 2), yaw, use_radians=True)
    return shapely.affinity.translate(fp, x, y)


def _free_floor(room: RoomSpec):
    """Where a camera may stand: 0.25 m from the walls, 0.3 m from clutter."""
    free = room.polygon.buffer(-0.25)
    for item in room.clutter:
        free = free.difference(_clutter_footprint(item).buffer(0.3))
    return free


def random_room_camera(
    rng: np.random.Generator,
    size_wh,
    room: RoomSpec,
    *,
    hfov_deg=(40, 90),
    height_m=(0.9, 1.9),
    pitch_down_deg=(0, 60),
    roll_deg=(-10, 10),
    max_tries: int = 200,
) -> Camera:
    """Draw a camera standing anywhere in ``room`` and looking anywhere (the board need not be in view).

    Parameters
    ----------
    rng : numpy Generator
    size_wh : (int, int)
    room : RoomSpec
    hfov_deg, height_m, pitch_down_deg, roll_deg : (float, float)
        Ranges of field of view, height, downward pitch and roll.
    max_tries : int

    Returns
    -------
    Camera

    Raises
    ------
    SynthError
        When no free spot for the camera is found.

    >>> rng = np.random.default_rng(0)
    >>> cam = random_room_camera(rng, (64, 48), random_room_spec(rng))
    >>> 0.9 <= cam.height_m <= 1.9
    True
    """
    w, h = (int(v) for v in size_wh)
    free = _free_floor(room)
    if free.is_empty:
        raise SynthError("the room has no free floor for a camera (0.25 m from walls, 0.3 m from clutter)")
    minx, miny, maxx, maxy = free.bounds
    for _ in range(max_tries):
        c_xy = np.array([rng.uniform(minx, maxx), rng.uniform(miny, maxy)])
        if not free.contains(sg.Point(c_xy)):
            continue
        cam_h = min(_u(rng, height_m), room.wall_height_m - 0.2)
        hfov = math.radians(_u(rng, hfov_deg))
        f = (w / 2) / math.tan(hfov / 2)
        K = np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1.0]])
        R = _look_rotation(rng.uniform(0, 2 * math.pi), math.radians(_u(rng, pitch_down_deg)),
                           math.radians(_u(rng, roll_deg)))
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = -R @ np.array([c_xy[0], c_xy[1], cam_h])
        return Camera(K, np.zeros(5), (w, h), T, "synthetic")
    raise SynthError(f"no free spot for a camera in the room after {max_tries} tries")


@lru_cache(maxsize=None)
def _photo_texture(name: str) -> np.ndarray:
    """A scikit-image bundled photograph as float32 (h, w, 3) in [0, 1], normalised to mean 1 per channel."""
    import skimage.data

    img = np.asarray(getattr(skimage.data, name)())
    if img.dtype == bool:
        img = img.astype(np.uint8) * 255
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    img = img[..., :3].astype(np.float32) / 255.0
    return img / np.maximum(img.reshape(-1, 3).mean(0), 1e-3)


def _tiled_photo(name: str, rng, tw: int, th: int, tile_px: int) -> np.ndarray:
    """``name`` tiled (with random mirror and crop) over (th, tw), each tile ``tile_px`` wide; float32 (th, tw, 3)."""
    src = _photo_texture(name)
    sh, sw = src.shape[:2]
    c = int(rng.integers(0, max(1, sw // 4)))
    r = int(rng.integers(0, max(1, sh // 4)))
    crop = src[r:, c:]
    if rng.random() < 0.5:
        crop = crop[:, ::-1]
    tile_px = max(8, int(tile_px))
    tile = cv2.resize(np.ascontiguousarray(crop), (tile_px, max(8, int(tile_px * crop.shape[0] / crop.shape[1]))),
                      interpolation=cv2.INTER_AREA)
    reps_y = th // tile.shape[0] + 1
    reps_x = tw // tile.shape[1] + 1
    return np.tile(tile, (reps_y, reps_x, 1))[:th, :tw]


# --- procedural textures -------------------------------------------------------------


def _noise(rng, shape_hw, cells):
    """Smooth value noise in about [-1, 1], (H, W) float32, with ``cells`` random knots across."""
    H, W = shape_hw
    cy, cx = max(2, int(round(cells * H / max(H, W)))), max(2, int(cells))
    g = rng.uniform(-1, 1, (cy + 1, cx + 1)).astype(np.float32)
    return cv2.resize(g, (W, H), interpolation=cv2.INTER_CUBIC)


def _floor_texture(spec: RoomSpec, rng, extent_m, px_per_m):
    """sRGB uint8 texture of the floor over ``extent_m`` (width, depth) in the material's frame."""
    tw = max(16, int(round(extent_m[0] * px_per_m)))
    th = max(16, int(round(extent_m[1] * px_per_m)))
    X = (np.arange(tw, dtype=np.float32) + 0.5)[None, :] / px_per_m
    Y = (np.arange(th, dtype=np.float32) + 0.5)[:, None] / px_per_m
    base = np.asarray(spec.floor_rgb, np.float32)
    s = spec.floor_scale_m
    k = spec.floor_kind
    if k == "wood":
        row = np.floor(Y / s).astype(np.int64)
        nrows = int(row.max()) + 2
        plank_len = s * rng.uniform(5, 10)
        offs = rng.uniform(0, plank_len, nrows).astype(np.float32)
        xo = X + offs[row]
        pid = np.floor(xo / plank_len).astype(np.int64)
        tint = rng.uniform(-0.12, 0.12, (nrows, int(pid.max()) + 2)).astype(np.float32)
        t = tint[np.broadcast_to(row, pid.shape), pid]
        grain = 0.06 * np.sin(2 * np.pi * (Y * rng.uniform(25, 45) + 1.5 * _noise(rng, (th, tw), 12))).astype(np.float32)
        fine = 0.04 * _noise(rng, (th, tw), max(8, tw // 6))
        shade = 1 + t + grain + fine
        seam_w = max(0.003, 1.2 / px_per_m)
        seam = (np.mod(Y, s) < seam_w) | (np.mod(xo, plank_len) < seam_w)
        shade = np.where(seam, 0.55, shade)
    elif k == "tiles":
        grout = max(0.004, 1.2 / px_per_m)
        tid_x, tid_y = np.floor(X / s).astype(np.int64), np.floor(Y / s).astype(np.int64)
        tint = rng.uniform(-0.05, 0.05, (int(tid_y.max()) + 2, int(tid_x.max()) + 2)).astype(np.float32)
        shade = 1 + tint[tid_y, tid_x] + 0.03 * _noise(rng, (th, tw), max(8, tw // 8))
        is_grout = (np.mod(X, s) < grout) | (np.mod(Y, s) < grout)
        grout_level = rng.choice([0.6, 0.75, 1.25])
        shade = np.where(is_grout, grout_level, shade)
    elif k == "carpet":
        shade = 1 + 0.10 * _noise(rng, (th, tw), max(8, tw // 3)) + 0.05 * _noise(rng, (th, tw), 10)
    elif k == "photo":
        tex = _tiled_photo(spec.floor_photo, rng, tw, th, s * px_per_m)
        grey = tex.mean(axis=2, keepdims=True)
        sat = rng.uniform(0.0, 1.0)
        img = np.clip(base[None, None, :] * (grey + sat * (tex - grey)), 0, 1)
        return (img * 255 + 0.5).astype(np.uint8)
    else:  # concrete
        shade = 1 + 0.08 * _noise(rng, (th, tw), 6) + 0.04 * _noise(rng, (th, tw), max(8, tw // 5))
        speck = rng.random((th, tw)) < 0.004
        shade = np.where(speck, shade * 0.7, shade)
    img = np.clip(base[None, None, :] * np.asarray(shade, np.float32)[..., None], 0, 1)
    return (img * 255 + 0.5).astype(np.uint8)


# --- geometry ----------------------------------------------------------------------


def board_cells(cols: int, rows: int, square_m: float, margin_squares: float = 1.0):
    """The printed board as a regular grid of cells, floor frame.

    Returns
    -------
    xs : ndarray of shape (cols + 4,)
        Cell boundaries along x, metres (margin, squares, margin).
    ys : ndarray of shape (rows + 4,)
        Cell boundaries along y.
    black : ndarray of shape (rows + 3, cols + 3) and dtype bool
        Whether cell (row j, column i) is printed black.

    The squares' first inner corner is at the origin; the square whose
    corner it is (just below and left of it) is black.

    >>> xs, ys, black = board_cells(3, 2, 0.5)
    >>> xs.tolist(), black.astype(int).tolist()[1]
    ([-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0], [0, 1, 0, 1, 0, 0])
    """
    s, m = float(square_m), float(margin_squares) * float(square_m)
    xs = np.concatenate([[-s - m], -s + s * np.arange(cols + 2), [cols * s + m]])
    ys = np.concatenate([[-s - m], -s + s * np.arange(rows + 2), [rows * s + m]])
    j, i = np.mgrid[0 : rows + 3, 0 : cols + 3]
    inside = (i >= 1) & (i <= cols + 1) & (j >= 1) & (j <= rows + 1)
    black = inside & ((i - 1 + j - 1) % 2 == 0)
    return xs, ys, black


def _quad_surface(corners, normal, **kw) -> Surface:
    """One quad (4, 3) as a Surface, vertices counter-clockwise seen from ``normal``."""
    P = np.asarray(corners, np.float64)
    N = np.tile(np.asarray(normal, np.float64), (4, 1))
    return Surface(P, N, np.array([[0, 1, 2], [0, 2, 3]]), **kw)


def _merge(quads, normal_list, uvs=None, **kw) -> Surface:
    """Many quads (k, 4, 3) sharing one material into one Surface."""
    P = np.asarray(quads, np.float64).reshape(-1, 3)
    N = np.repeat(np.asarray(normal_list, np.float64), 4, axis=0)
    k = len(quads)
    base = (np.arange(k) * 4)[:, None]
    idx = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]], 0)
    extra = {}
    if uvs is not None:
        extra["texcoord"] = np.asarray(uvs, np.float64).reshape(-1, 2)
    return Surface(P, N, idx, **extra, **kw)


def printed_sheet_m(cols: int, rows: int, square_m: float, paper: str = "a4") -> tuple:
    """The sheet ``arlayout board`` prints the board on, as ``(x_min, y_min, x_max, y_max)`` in the floor frame, metres.

    The page lies face up: its bottom-left inner corner (the black outer
    square's, as printed) is the floor origin, x to the page's right, y to
    its top, so the text strip below the board is at negative y.

    >>> [round(v, 3) for v in printed_sheet_m(9, 6, 0.02, "a4")]
    [-0.069, -0.07, 0.228, 0.14]
    """
    from calibration import BoardSpec
    from pipeline.boardprint import layout_board

    lay = layout_board(BoardSpec(int(cols), int(rows), float(square_m)), paper)
    W, H = (v / 1000.0 for v in lay.page_mm)
    bx, by = (v / 1000.0 for v in lay.board_origin_mm)
    s = float(square_m)
    bottom = by + (int(rows) + 1) * s  # page y (down) of the board's lower edge: floor y = -s
    return (-s - bx, -s - (H - bottom), -s - bx + W, -s + bottom)


def bent_sheet_xz(x_m: np.ndarray, x0_m: float, x1_m: float, bend_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Where points printed at ``x_m`` on a sheet spanning ``x0_m..x1_m`` lie when it is bent by ``bend_m``.

    The sheet is a circular arc about an axis parallel to y (``RoomSpec.board_bend_m``:
    positive raises the middle, negative the ends), of the same length as the
    flat sheet. Returns ``(x_m, z_m)``, each of the shape of ``x_m``; z is 0
    where the sheet touches the floor.

    >>> x, z = bent_sheet_xz(np.array([0.0, 0.5, 1.0]), 0.0, 1.0, 0.01)
    >>> np.round(z, 4).tolist(), round(float(x[2] - x[0]), 4)
    ([0.0, 0.01, 0.0], 0.9997)
    """
    x = np.asarray(x_m, np.float64)
    if bend_m == 0:
        return x.copy(), np.zeros_like(x)
    half, mid, sag = 0.5 * (x1_m - x0_m), 0.5 * (x0_m + x1_m), abs(float(bend_m))
    radius = half * half / (2 * sag)
    for _ in range(30):  # sag = radius (1 - cos(half / radius)), solved for the radius by Newton's method
        th = half / radius
        g = radius * (1 - math.cos(th)) - sag
        dg = (1 - math.cos(th)) - th * math.sin(th)
        radius -= g / dg
    th = (x - mid) / radius
    z = radius * (np.cos(th) - math.cos(half / radius)) if bend_m > 0 else radius * (1 - np.cos(th))
    return mid + radius * np.sin(th), z


def _spec_cells(spec: RoomSpec):
    """:func:`board_cells` of the spec's board, the outer cells stretched to its sheet when it has one."""
    cols, rows, sq = spec.board
    xs, ys, black = board_cells(cols, rows, sq, spec.board_margin_squares)
    if spec.board_sheet_m is not None:
        xs[0], ys[0], xs[-1], ys[-1] = spec.board_sheet_m
    return xs, ys, black


def _board_surface(spec: RoomSpec) -> Surface:
    xs, ys, black = _spec_cells(spec)
    ny, nx = black.shape
    quads = []
    colors = []
    paper, ink = 0.92, 0.004  # vertex colours multiply the lit colour (linear): 0.004 -> about 8 % grey
    bx, bz = bent_sheet_xz(xs, xs[0], xs[-1], spec.board_bend_m)
    if spec.board_bend_m != 0:
        bz = bz + BENT_SHEET_LIFT_M
    if spec.look is not None:  # a photometric render: the printed board's own reflectances
        paper, ink = PAPER_ALBEDO, TONER_ALBEDO
    for j in range(ny):
        for i in range(nx):
            a, b, c, d = bx[i], bx[i + 1], ys[j], ys[j + 1]
            za, zb = BOARD_Z_M + bz[i], BOARD_Z_M + bz[i + 1]
            quads.append([[a, c, za], [b, c, zb], [b, d, zb], [a, d, za]])
            colors.append(ink if black[j, i] else paper)
    quads = np.array(quads)
    e1, e2 = quads[:, 1] - quads[:, 0], quads[:, 3] - quads[:, 0]
    normals = np.cross(e1, e2)
    surf = _merge(quads, normals / np.linalg.norm(normals, axis=1, keepdims=True))
    vrgb = np.repeat(np.array(colors, np.float64), 4)[:, None] * np.ones(3)
    return Surface(surf.positions_m, surf.normals, surf.indices, vertex_rgb=vrgb, in_mask=True, roughness=0.95)


def _board_outline(spec: RoomSpec) -> list:
    """The board's outer boundary with every grid vertex on it, counter-clockwise."""
    xs, ys, _ = _spec_cells(spec)
    ring = [(x, ys[0]) for x in xs[:-1]] + [(xs[-1], y) for y in ys[:-1]]
    ring += [(x, ys[-1]) for x in xs[::-1][:-1]] + [(xs[0], y) for y in ys[::-1][:-1]]
    return [(float(x), float(y)) for x, y in ring]


def _floor_surface(spec: RoomSpec, rng) -> Surface:
    hole = spec.board_visible and spec.board_bend_m == 0  # a bent sheet lies on the floor, above it
    poly = sg.Polygon(spec.floor_polygon_m, [_board_outline(spec)] if hole else None)
    tris = shapely.constrained_delaunay_triangles(poly)
    P = []
    for t in tris.geoms:
        c = np.asarray(t.exterior.coords)[:3]
        if (c[1, 0] - c[0, 0]) * (c[2, 1] - c[0, 1]) - (c[1, 1] - c[0, 1]) * (c[2, 0] - c[0, 0]) < 0:
            c = c[[0, 2, 1]]
        P.append(c)
    P = np.concatenate(P, 0)
    pos = np.column_stack([P, np.zeros(len(P))])
    # texture in the material's frame (aligned with the walls)
    a = spec.floor_angle_rad
    ca, sa = math.cos(a), math.sin(a)
    local = P @ np.array([[ca, -sa], [sa, ca]])  # rotate by -a
    lo = local.min(0)
    ext = local.max(0) - lo
    px_per_m = min(200.0, float(spec.texture_max_px) / float(ext.max()))
    tex = _floor_texture(spec, rng, ext, px_per_m)
    uv = (local - lo) / ext
    uv[:, 1] = 1 - uv[:, 1]  # texture rows go down; our texture row 0 is at local y = lo
    rough = {"wood": 0.6, "tiles": 0.45, "carpet": 1.0, "concrete": 0.85, "photo": 0.8}[spec.floor_kind]
    if spec.floor_roughness is not None:
        rough = float(spec.floor_roughness)
    return Surface(
        pos, np.tile([0, 0, 1.0], (len(pos), 1)), np.arange(len(pos)).reshape(-1, 3),
        texcoord=uv, texture_rgb=tex, in_mask=True, roughness=rough,
    )


def _wall_surfaces(spec: RoomSpec, rng) -> list:
    pts = np.asarray(spec.floor_polygon_m, np.float64)
    n = len(pts)
    H, hb = spec.wall_height_m, spec.baseboard_height_m
    wall_q, wall_n, wall_uv, bb_q, bb_n, dark, outside, window_lights = [], [], [], [], [], [], [], []
    upper_q, upper_n = [], []  # painted wall above tiles that stop below the ceiling
    dist0 = 0.0
    for e in range(n):
        a, b = pts[e], pts[(e + 1) % n]
        L = float(np.linalg.norm(b - a))
        d = (b - a) / L
        inward = np.array([-d[1], d[0], 0.0])  # CCW polygon: interior on the left
        openings = []  # (s0, s1, z0, z1) holes in this wall
        if spec.door is not None and int(spec.door[0]) == e:
            _, off, dw, dh = spec.door
            openings.append((off, off + dw, 0.0, dh))
            dark.extend(_door_space(a, d, inward, off, dw, dh))
        for we, off, ww, sill, top in spec.windows:
            if int(we) == e:
                openings.append((off, off + ww, sill, top))
                outside.append(_window_pane(a, d, inward, off, ww, sill, top))
                c = a + d * (off + ww / 2) + inward[:2] * 0.35
                window_lights.append(((float(c[0]), float(c[1]), (sill + top) / 2), spec.window_intensity))
        pieces = _wall_pieces(L, H, openings)
        for s0, s1, z0, z1 in pieces:
            if s1 - s0 <= 1e-6:
                continue
            p0, p1 = a + d * s0, a + d * s1
            zb = max(z0, hb) if (z0 == 0.0 and hb > 0) else z0
            if z0 == 0.0 and hb > 0:
                bb_q.append([[*p0, 0.0], [*p0, hb], [*p1, hb], [*p1, 0.0]])
                bb_n.append(inward)
            if z1 - zb <= 1e-6:
                continue
            cuts = [zb, z1]
            top = spec.wall_tile_top_m
            if spec.wall_kind == "tiles" and top is not None and zb < top < z1:
                cuts = [zb, top, z1]
            for za, zc in zip(cuts[:-1], cuts[1:]):
                painted = spec.wall_kind == "tiles" and top is not None and za >= top
                q = [[*p0, za], [*p0, zc], [*p1, zc], [*p1, za]]
                if painted:
                    upper_q.append(q)
                    upper_n.append(inward)
                    continue
                wall_q.append(q)
                wall_n.append(inward)
                if spec.wall_kind == "tiles":
                    t = spec.wall_tile_m
                    u0, u1, v0, v1 = (dist0 + s0) / t, (dist0 + s1) / t, za / t, zc / t
                else:
                    u0, u1, v0, v1 = (dist0 + s0) / spec.stripe_m / 2, (dist0 + s1) / spec.stripe_m / 2, za, zc
                wall_uv.append([[u0, v0], [u0, v1], [u1, v1], [u1, v0]])
        dist0 += L
    if spec.wall_kind == "stripes":
        tex = np.zeros((2, 64, 3), np.uint8)
        tex[:, :32] = np.round(np.asarray(spec.wall_rgb) * 255)
        tex[:, 32:] = np.round(np.asarray(spec.wall_rgb2) * 255)
        walls = _merge(wall_q, wall_n, wall_uv, texture_rgb=tex, roughness=spec.wall_roughness)
    elif spec.wall_kind == "photo":
        src = _photo_texture(spec.wall_photo)
        tex = cv2.resize(src, (256, max(16, int(256 * src.shape[0] / src.shape[1]))), interpolation=cv2.INTER_AREA)
        tex = np.clip(tex * np.asarray(spec.wall_rgb, np.float32) * 255 + 0.5, 0, 255).astype(np.uint8)
        walls = _merge(wall_q, wall_n, wall_uv, texture_rgb=tex, roughness=spec.wall_roughness)
    elif spec.wall_kind == "tiles":
        px = 64
        g = max(2, int(round(px * rng.uniform(0.03, 0.07))))
        tile = np.ones((px, px), np.float32) + 0.02 * _noise(rng, (px, px), 6)
        tex = np.clip(tile[..., None] * np.asarray(spec.wall_rgb, np.float32), 0, 1)
        tex[:g], tex[:, :g] = np.asarray(spec.wall_rgb2, np.float32), np.asarray(spec.wall_rgb2, np.float32)
        walls = _merge(wall_q, wall_n, wall_uv, texture_rgb=(tex * 255 + 0.5).astype(np.uint8),
                       roughness=spec.wall_roughness)
    else:
        walls = _merge(wall_q, wall_n, wall_uv, base_rgb=spec.wall_rgb, roughness=spec.wall_roughness)
    out = [walls]
    if upper_q:
        out.append(_merge(upper_q, upper_n, base_rgb=spec.wall_rgb2, roughness=0.95))
    if bb_q:
        out.append(_merge(bb_q, bb_n, base_rgb=spec.baseboard_rgb, roughness=0.7))
    # ceiling
    poly = sg.Polygon(spec.floor_polygon_m)
    tris = shapely.constrained_delaunay_triangles(poly)
    P = np.concatenate([np.asarray(t.exterior.coords)[:3] for t in tris.geoms], 0)
    out.append(Surface(np.column_stack([P, np.full(len(P), H)]), np.tile([0, 0, -1.0], (len(P), 1)),
                       np.arange(len(P)).reshape(-1, 3), base_rgb=(0.96, 0.96, 0.95), roughness=1.0))
    if dark:
        q, nn, col = zip(*dark)
        for qq, nv, cc in zip(q, nn, col):
            out.append(_quad_surface(qq, nv, base_rgb=cc, roughness=1.0))
    for qq, nv in outside:
        out.append(_quad_surface(qq, nv, base_rgb=(1.0, 1.0, 1.0), roughness=1.0))
    return out, window_lights


def _wall_pieces(L, H, openings):
    """Split a wall of length L and height H into rectangles (s0, s1, z0, z1) around non-overlapping openings."""
    openings = sorted(openings)
    pieces, s = [], 0.0
    for o0, o1, z0, z1 in openings:
        pieces.append((s, o0, 0.0, H))
        if z0 > 0:
            pieces.append((o0, o1, 0.0, z0))
        if z1 < H:
            pieces.append((o0, o1, z1, H))
        s = o1
    pieces.append((s, L, 0.0, H))
    return pieces


def _window_pane(a, d, inward, off, ww, sill, top, depth=0.6):
    """The bright outside seen through a window: a quad ``depth`` behind the wall, facing the room."""
    out_dir = -inward[:2]
    p0, p1 = a + d * (off - 0.5) + out_dir * depth, a + d * (off + ww + 0.5) + out_dir * depth
    z0, z1 = max(0.0, sill - 0.5), top + 0.5
    return [[*p0, z0], [*p1, z0], [*p1, z1], [*p0, z1]], np.array([*inward[:2], 0.0])


def _clutter_surfaces(spec: RoomSpec) -> list:
    """Boxes, cylinders, tables and sofa-like blocks standing on the floor (not floor: ``in_mask=False``)."""
    out = []
    for kind, x, y, w, d, h, yaw, rgb in spec.clutter:
        c, s = math.cos(yaw), math.sin(yaw)
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
        t = np.array([x, y, 0.0])
        parts = []
        if kind == "box":
            parts.append(((0, 0, h / 2), (w, d, h)))
        elif kind == "table":
            top_t = 0.04
            parts.append(((0, 0, h - top_t / 2), (w, d, top_t)))
            lw = 0.05
            for sx in (-1, 1):
                for sy in (-1, 1):
                    parts.append(((sx * (w / 2 - lw), sy * (d / 2 - lw), (h - top_t) / 2), (lw, lw, h - top_t)))
        elif kind == "sofa":
            seat_h = 0.45
            parts.append(((0, 0.1 * d, seat_h / 2), (w, 0.8 * d, seat_h)))
            parts.append(((0, -0.4 * d, h / 2), (w, 0.2 * d, h)))
        if kind == "cylinder":
            import trimesh

            m = trimesh.creation.cylinder(radius=w / 2, height=h, sections=24)
            P = np.asarray(m.vertices) + [0, 0, h / 2]
            out.append(Surface(P @ R.T + t, np.asarray(m.vertex_normals) @ R.T, np.asarray(m.faces),
                               base_rgb=rgb, roughness=0.7))
            continue
        for centre, size in parts:
            P, N, I = _box_mesh(np.asarray(centre, float), np.asarray(size, float))
            out.append(Surface(P @ R.T + t, N @ R.T, I, base_rgb=rgb, roughness=0.7))
    return out


def _box_mesh(centre, size):
    """An axis-aligned box as 24 vertices (flat normals) and 12 triangles."""
    hx, hy, hz = size / 2
    faces = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u, v = [i for i in range(3) if i != axis]
            quad = []
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = np.zeros(3)
                p[axis] = sign
                p[u], p[v] = du, dv
                quad.append(p * [hx, hy, hz] + centre)
            quad = np.array(quad)
            if np.dot(np.cross(quad[1] - quad[0], quad[2] - quad[0]), n) < 0:
                quad = quad[::-1]
            faces.append((quad, n))
    P = np.concatenate([f[0] for f in faces])
    N = np.repeat(np.array([f[1] for f in faces]), 4, axis=0)
    base = (np.arange(6) * 4)[:, None]
    I = np.concatenate([base + [0, 1, 2], base + [0, 2, 3]])
    return P, N, I


def _door_space(a, d, inward, off, dw, dh, depth=1.3):
    """The darker space behind a door: floor, back wall, side walls, top (quads with colour)."""
    out_dir = -inward[:2]
    p0, p1 = a + d * (off - 0.4), a + d * (off + dw + 0.4)
    q0, q1 = p0 + out_dir * depth, p1 + out_dir * depth
    top = dh + 0.3
    fl, wl = (0.22, 0.2, 0.18), (0.32, 0.31, 0.3)
    return [
        ([[*p0, 0], [*p1, 0], [*q1, 0], [*q0, 0]], np.array([0, 0, 1.0]), fl),
        ([[*q0, 0], [*q1, 0], [*q1, top], [*q0, top]], np.array([*inward[:2], 0.0]), wl),
        ([[*p0, 0], [*q0, 0], [*q0, top], [*p0, top]], np.array([*d, 0.0]), wl),
        ([[*p1, 0], [*p1, top], [*q1, top], [*q1, 0]], np.array([*(-d), 0.0]), wl),
        ([[*p0, top], [*q0, top], [*q1, top], [*p1, top]], np.array([0, 0, -1.0]), wl),
    ]


# --- rendering ---------------------------------------------------------------------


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


# --- command line ------------------------------------------------------------------


def _parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--size must look like 1280x960, got {text!r}") from None
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"--size must be positive, got {text!r}")
    return w, h


def _parse_board(text: str) -> tuple[int, int, float]:
    try:
        c, r, s = text.lower().split("x")
        return int(c), int(r), float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--board must look like 9x6x0.04 (cols x rows x square_m), got {text!r}") from None


def main(argv=None) -> int:
    """``python -m pipeline.synthroom``: render one synthetic room photo."""
    from pipeline.imageio import write_image_atomic

    ap = argparse.ArgumentParser(prog="python -m pipeline.synthroom", description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0, help="random seed (same seed, same photo)")
    ap.add_argument("--size", type=_parse_size, default=(1280, 960), help="image size WxH (default 1280x960)")
    ap.add_argument("--out", required=True, help="output photo (.png or .jpg)")
    ap.add_argument("--board", type=_parse_board, default=(9, 6, 0.04), help="board cols x rows x square_m")
    ap.add_argument("--shape", choices=("rect", "L"), default=None, help="room outline (default: random)")
    ap.add_argument("--mask-out", default=None, help="also write the floor mask as a PNG")
    ap.add_argument("--camera-out", default=None, help="also write the true camera and room as JSON")
    a = ap.parse_args(argv)
    rng = np.random.default_rng(a.seed)
    try:
        spec = random_room_spec(rng, board=a.board, shape=a.shape)
        cam = random_camera(rng, a.size, room=spec)
        photo = render_room(spec, cam)
    except ArlayoutError as e:
        print(f"error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    write_image_atomic(a.out, photo.image)
    if a.mask_out:
        write_image_atomic(a.mask_out, photo.floor_mask.astype(np.uint8) * 255)
    if a.camera_out:
        info = {
            "K": cam.K.tolist(), "dist_coeffs": cam.dist_coeffs.tolist(), "size_wh": list(cam.size_wh),
            "cam_from_floor": cam.cam_from_floor.tolist(), "height_m": cam.height_m,
            "board": list(spec.board), "floor_polygon_m": [list(p) for p in spec.floor_polygon_m],
            "floor_kind": spec.floor_kind, "seed": a.seed,
        }
        with open(a.camera_out, "w", encoding="utf-8") as fh:
            json.dump(info, fh, indent=2)
    print(f"wrote {a.out} ({cam.size_wh[0]}x{cam.size_wh[1]}, {spec.floor_kind} floor, "
          f"camera {cam.height_m:.2f} m high, fx {cam.K[0, 0]:.1f} px)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
