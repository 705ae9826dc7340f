"""What a synthetic room is: its spec (floor, walls, openings, materials, lights, clutter, board), the
camera look applied to its render, and the photo with its truth."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import shapely
import shapely.geometry as sg

from pipeline.errors import ArlayoutError
from pipeline.scene import Camera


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
