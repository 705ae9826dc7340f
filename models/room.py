"""A room parse: what an ADE20K scene-parsing network sees in a photo, class by class.

The network (MOSAIC R3, installed by ``arlayout models install ade20k-mosaic-r3``)
scores 32 classes per pixel: ADE20K's 31 most frequent and 0 = other
(:data:`CLASSES`). This module does not run it; it turns its per-class scores
into a :class:`RoomParse` (:func:`parse_scores`) and says where the photo went
in the network's square input (:func:`letterbox`):

- The photo is **padded, not squashed and not tiled**: it is resized so that
  its long side is the network's side (512) and put on a grey square,
  centred across and standing on its bottom edge (a landscape photo gets its
  padding above, where a ceiling would be: grey under the floor is where the
  network would have to guess where the floor ends). A 4:3 photo keeps
  512x384 of the input's pixels; a portrait photo 384x512.
  One forward pass (two with the mirror image) sees the whole room, so the
  network's context (a floor is below walls, a window is in a wall) works as
  it was trained, and the segment stage stays within its time budget; tiles
  would each see half a room, cost two or more passes, and disagree at the
  seams.
- The scores of the photo and of its mirror image (mirrored back) are
  averaged as probabilities (softmax over the 32 classes when the scores are
  logits), then the padding is cropped away.

A :class:`RoomParse` holds the class probabilities over the photo's own frame
at the network's resolution (h, w, long side <= 512) and answers: the floor
probability (floor and rug: a rug is walkable floor for a layout), the
outdoor ground probability, and each class's pixel share (by argmax).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from models.errors import SegmenterError

__all__ = ["CLASSES", "FLOOR_CLASSES", "GROUND_CLASSES", "SKY_CLASS", "WALL_CLASSES", "DOOR_CLASSES",
           "WINDOW_CLASSES", "STANDING_CLASSES", "NOT_UNDER_A_BOARD", "Letterbox", "letterbox", "RoomParse", "parse_scores",
           "parse_from_labels", "describe_shares"]

CLASSES = ("other", "wall", "building", "sky", "floor", "tree", "ceiling", "road", "bed", "windowpane", "grass",
           "cabinet", "sidewalk", "person", "earth", "door", "table", "mountain", "plant", "curtain", "chair", "car",
           "water", "painting", "sofa", "shelf", "house", "sea", "mirror", "rug", "field", "armchair")
"""Class names by index (0 = other), as in ``../shared/models/ade20k-mosaic-r3/README.md``."""

_IDX = {n: i for i, n in enumerate(CLASSES)}

FLOOR_CLASSES = (_IDX["floor"], _IDX["rug"])
"""Walkable floor indoors: floor (4) and rug (29)."""
GROUND_CLASSES = (_IDX["road"], _IDX["grass"], _IDX["sidewalk"], _IDX["earth"], _IDX["field"])
"""Outdoor ground: road (7), grass (10), sidewalk (12), earth (14), field (30)."""
SKY_CLASS = _IDX["sky"]
WALL_CLASSES = (_IDX["wall"], _IDX["painting"], _IDX["mirror"])
"""What a wall edge of the floor meets (a painting or a mirror hangs on a wall)."""
DOOR_CLASSES = (_IDX["door"],)
WINDOW_CLASSES = (_IDX["windowpane"], _IDX["curtain"])
"""A window, or the curtain in front of one."""
STANDING_CLASSES = (_IDX["bed"], _IDX["cabinet"], _IDX["table"], _IDX["chair"], _IDX["sofa"], _IDX["shelf"],
                    _IDX["armchair"], _IDX["plant"], _IDX["person"], _IDX["other"])
"""Things that stand on the floor (``other`` counts only where it touches the floor)."""

NOT_UNDER_A_BOARD = tuple(_IDX[n] for n in ("wall", "building", "sky", "tree", "ceiling", "windowpane", "door",
                                             "mountain", "curtain", "painting", "house", "sea", "mirror", "water"))
"""Classes a board lying flat cannot rest on: a parse that puts one there is wrong about this photo."""

PAD_VALUE = 128
"""Grey of the padding around the photo in the network's input."""


@dataclass(frozen=True)
class Letterbox:
    """Where the photo lies in the network's square input.

    Parameters
    ----------
    side_px : int
        The input's side (512).
    content_xywh : tuple of 4 int
        The photo's resized pixels in the input: left, top, width, height.
    photo_size_wh : tuple of 2 int
        The photo's own size.
    """

    side_px: int
    content_xywh: tuple
    photo_size_wh: tuple

    def crop(self, maps: np.ndarray) -> np.ndarray:
        """The photo's part of maps (..., s, s) over the input square at any resolution s; (..., h, w)."""
        s = maps.shape[-1]
        f = s / self.side_px
        x, y, w, h = self.content_xywh
        x0, y0 = int(round(x * f)), int(round(y * f))
        x1, y1 = max(x0 + 1, int(round((x + w) * f))), max(y0 + 1, int(round((y + h) * f)))
        return maps[..., y0:y1, x0:x1]


FITS = ("pad", "squash")


def letterbox(image_rgb: np.ndarray, side_px: int = 512, pad_value: int = PAD_VALUE, *,
              fit: str = "pad") -> tuple[np.ndarray, Letterbox]:
    """The photo resized to fit a square of ``side_px`` (aspect ratio kept) and padded with grey.

    Parameters
    ----------
    image_rgb : ndarray of shape (H, W, 3), uint8
    side_px : int
    pad_value : int
    fit : {"pad", "squash"}
        ``"squash"`` resizes the photo to the whole square instead (aspect
        ratio not kept; for comparison, see ``bench/segment.py``).

    Returns
    -------
    square : ndarray of shape (side_px, side_px, 3), uint8
    box : Letterbox

    Examples
    --------
    >>> sq, box = letterbox(np.zeros((1600, 1200, 3), np.uint8))
    >>> sq.shape, box.content_xywh
    ((512, 512, 3), (64, 0, 384, 512))
    >>> letterbox(np.zeros((300, 400, 3), np.uint8))[1].content_xywh
    (0, 128, 512, 384)
    """
    if fit not in FITS:
        raise SegmenterError(f"`fit` must be one of {', '.join(FITS)}, got {fit!r}")
    H, W = image_rgb.shape[:2]
    if fit == "squash":
        sq = cv2.resize(image_rgb, (side_px, side_px), interpolation=cv2.INTER_AREA)
        return sq, Letterbox(side_px, (0, 0, side_px, side_px), (W, H))
    scale = side_px / max(H, W)
    w, h = max(1, int(round(W * scale))), max(1, int(round(H * scale)))
    small = cv2.resize(image_rgb, (w, h), interpolation=cv2.INTER_AREA) if (w, h) != (W, H) else image_rgb
    x, y = (side_px - w) // 2, side_px - h  # centred across, standing on the square's bottom edge
    sq = np.full((side_px, side_px, 3), pad_value, np.uint8)
    sq[y:y + h, x:x + w] = small
    return sq, Letterbox(side_px, (x, y, w, h), (W, H))


def _softmax(x: np.ndarray, axis: int) -> np.ndarray:
    e = np.exp(x - x.max(axis=axis, keepdims=True))
    return e / e.sum(axis=axis, keepdims=True)


@dataclass(frozen=True, eq=False)
class RoomParse:
    """Class probabilities over the photo's frame.

    Parameters
    ----------
    probabilities : ndarray of shape (32, h, w), float32
        Per-class probability at the network's resolution over the photo
        (padding cropped away; a squashed input gives h == w whatever the
        photo's aspect); sums to 1 over classes.
    photo_size_wh : tuple of 2 int
        The photo's size, for scaling to it.
    model : str
        Which network made it.
    """

    probabilities: np.ndarray
    photo_size_wh: tuple
    model: str = "ade20k-mosaic-r3"

    def __post_init__(self):
        p = np.asarray(self.probabilities, np.float32)
        if p.ndim != 3 or p.shape[0] != len(CLASSES):
            raise SegmenterError(f"a room parse needs ({len(CLASSES)}, h, w) class probabilities, got {p.shape}")
        p.setflags(write=False)
        object.__setattr__(self, "probabilities", p)

    @property
    def shape_hw(self) -> tuple[int, int]:
        return self.probabilities.shape[1:]

    @property
    def labels(self) -> np.ndarray:
        """Most probable class per pixel, (h, w) uint8."""
        return np.argmax(self.probabilities, axis=0).astype(np.uint8)

    def probability(self, classes) -> np.ndarray:
        """Summed probability of ``classes`` (indices), (h, w) float32 in [0, 1]."""
        return np.clip(self.probabilities[list(classes)].sum(axis=0), 0.0, 1.0).astype(np.float32)

    def floor_probability(self) -> np.ndarray:
        """Floor or rug, (h, w) float32."""
        return self.probability(FLOOR_CLASSES)

    def ground_probability(self) -> np.ndarray:
        """Outdoor ground (road, grass, sidewalk, earth, field), (h, w) float32."""
        return self.probability(GROUND_CLASSES)

    def shares(self) -> dict[str, float]:
        """Pixel share of each class seen (argmax), by name, largest first; classes with no pixel left out."""
        n = np.bincount(self.labels.ravel(), minlength=len(CLASSES)) / float(self.labels.size)
        return {CLASSES[i]: float(n[i]) for i in np.argsort(-n, kind="stable") if n[i] > 0}

    def share(self, classes) -> float:
        """Pixel share of the argmax falling in ``classes``."""
        return float(np.isin(self.labels, list(classes)).mean())

    def is_outdoor(self, *, min_ground: float = 0.02, min_sky: float = 0.02, max_floor: float = 0.01) -> bool:
        """Ground and sky in view but (almost) no floor: an outdoor photo."""
        return (self.share(GROUND_CLASSES) >= min_ground and self.share((SKY_CLASS,)) >= min_sky
                and self.share(FLOOR_CLASSES) < max_floor)

    def at_size(self, classes, size_wh: tuple[int, int]) -> np.ndarray:
        """``probability(classes)`` resized bilinearly to ``size_wh``; (H, W) float32."""
        return cv2.resize(self.probability(classes), tuple(int(v) for v in size_wh), interpolation=cv2.INTER_LINEAR)

    def labels_at_size(self, size_wh: tuple[int, int]) -> np.ndarray:
        """``labels`` resized (nearest) to ``size_wh``; (H, W) uint8."""
        return cv2.resize(self.labels, tuple(int(v) for v in size_wh), interpolation=cv2.INTER_NEAREST)


def parse_scores(scores: np.ndarray, box: Letterbox, *, kind: str = "logits", layout: str = "NCHW",
                 model: str = "ade20k-mosaic-r3") -> RoomParse:
    """Turn the network's per-class scores into a :class:`RoomParse`.

    Parameters
    ----------
    scores : ndarray of shape (N, 32, s, s) (``layout="NCHW"``) or (N, s, s, 32) (``"NHWC"``)
        Scores over the square input, any resolution s; N = 1 (the photo) or
        2 (the photo and its mirror image, whose scores are mirrored back and
        averaged with the first).
    box : Letterbox
        Where the photo lies in the input (:func:`letterbox`).
    kind : {"logits", "probabilities"}
        Logits get a softmax over the classes; probabilities are used as they are.
    layout : {"NCHW", "NHWC"}
    model : str

    Returns
    -------
    RoomParse

    Examples
    --------
    >>> _, box = letterbox(np.zeros((300, 400, 3), np.uint8), 64)
    >>> s = np.zeros((1, 32, 64, 64), np.float32); s[0, 4, 40:] = 9.0
    >>> rp = parse_scores(s, box)
    >>> rp.shape_hw, round(float(rp.floor_probability()[-1, 0]), 3)
    ((48, 64), 0.996)
    """
    if kind not in ("logits", "probabilities"):
        raise SegmenterError(f"`kind` must be logits or probabilities, got {kind!r}")
    if layout not in ("NCHW", "NHWC"):
        raise SegmenterError(f"`layout` must be NCHW or NHWC, got {layout!r}")
    y = np.asarray(scores, np.float32)
    if layout == "NHWC" and y.ndim == 4:
        y = np.moveaxis(y, -1, 1)
    if y.ndim != 4 or y.shape[1] != len(CLASSES) or y.shape[0] not in (1, 2):
        raise SegmenterError(f"scores must be (1 or 2, {len(CLASSES)}, s, s), got {np.shape(scores)} ({layout})")
    p = _softmax(y, axis=1) if kind == "logits" else y
    prob = p[0] if p.shape[0] == 1 else 0.5 * (p[0] + p[1][:, :, ::-1])
    return RoomParse(np.ascontiguousarray(box.crop(prob)), box.photo_size_wh, model)


def parse_from_labels(labels: np.ndarray, photo_size_wh=None, *, model: str = "reference") -> RoomParse:
    """A room parse that is certain of a class map (h, w) of indices: for reference outputs and tests.

    >>> rp = parse_from_labels(np.array([[1, 1], [4, 29]], np.uint8))
    >>> rp.shares()
    {'wall': 0.5, 'floor': 0.25, 'rug': 0.25}
    """
    lab = np.asarray(labels)
    if lab.ndim != 2 or lab.size == 0 or lab.min() < 0 or lab.max() >= len(CLASSES):
        raise SegmenterError(f"`labels` must be an (h, w) map of class indices 0..{len(CLASSES) - 1}")
    prob = (np.arange(len(CLASSES))[:, None, None] == lab[None]).astype(np.float32)
    size = photo_size_wh if photo_size_wh is not None else (lab.shape[1], lab.shape[0])
    return RoomParse(prob, tuple(size), model)


def describe_shares(shares: dict[str, float], *, top: int = 3, min_share: float = 0.01) -> str:
    """``"wall 61 %, building 30 %"``: the largest classes seen, in words.

    >>> describe_shares({"wall": 0.612, "building": 0.301, "sky": 0.004})
    'wall 61 %, building 30 %'
    """
    parts = [f"{name} {100 * v:.0f} %" for name, v in list(shares.items())[:top] if v >= min_share]
    return ", ".join(parts) if parts else "nothing the network knows"
