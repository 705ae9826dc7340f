"""Reading photos and writing outputs.

Photos are read as 8-bit RGB with their EXIF orientation applied, so every
later stage (and every output picture) sees the photo the way a viewer shows
it. Outputs are written atomically: to a temporary name in the same folder,
then renamed, so an interrupted run never leaves a half-written file under a
final name.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from pipeline.errors import ImageReadError

__all__ = ["Photo", "read_photo", "write_bytes_atomic", "write_image_atomic", "encode_image", "DEFAULT_MAX_PIXELS"]

DEFAULT_MAX_PIXELS = 100_000_000
"""Photos with more pixels than this are refused before decoding (``--max-pixels`` overrides)."""


@dataclass(frozen=True, eq=False)
class Photo:
    """A decoded photo.

    Parameters
    ----------
    rgb : ndarray of shape (H, W, 3) and dtype uint8
        Pixels in RGB order, EXIF orientation applied.
    path : Path
        Where it was read from.
    sha256 : str
        Hex digest of the file's bytes.
    """

    rgb: np.ndarray
    path: Path
    sha256: str

    @property
    def size_wh(self) -> tuple[int, int]:
        return (int(self.rgb.shape[1]), int(self.rgb.shape[0]))

    def info(self) -> dict:
        """What ``scene.json`` records of the input photo."""
        return {"name": self.path.name, "sha256": self.sha256, "size_wh": list(self.size_wh)}


def _header_pixels(data: bytes) -> int | None:
    """Pixel count from the image header, without decoding; None when unknown."""
    try:
        from io import BytesIO

        from PIL import Image

        Image.MAX_IMAGE_PIXELS = None  # we apply our own limit below
        with Image.open(BytesIO(data)) as im:
            w, h = im.size
        return int(w) * int(h)
    except Exception:
        return None


def read_photo(path: str | os.PathLike, *, max_pixels: int = DEFAULT_MAX_PIXELS) -> Photo:
    """Read ``path`` as an RGB photo with its EXIF orientation applied.

    Grey, 16-bit and RGBA images are converted to 8-bit RGB.

    Raises
    ------
    ImageReadError
        When the path is missing, a folder, unreadable, empty, not an image,
        truncated, too small, or larger than ``max_pixels``.
    """
    p = Path(path)
    if not p.exists():
        raise ImageReadError(f"{p}: no such file; check the path")
    if p.is_dir():
        raise ImageReadError(f"{p}: is a folder, not a photo; to process a folder use `arlayout batch {p}`")
    try:
        data = p.read_bytes()
    except OSError as e:
        raise ImageReadError(f"{p}: cannot be read ({e.strerror}); check its permissions") from e
    if not data:
        raise ImageReadError(f"{p}: the file is empty; copy the photo again")
    n = _header_pixels(data)
    if n is not None and n > max_pixels:
        raise ImageReadError(
            f"{p}: {n / 1e6:.0f} megapixels is over the limit of {max_pixels / 1e6:.0f}; "
            "if the photo is genuine, raise the limit with --max-pixels"
        )
    buf = np.frombuffer(data, dtype=np.uint8)
    bgr = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    if bgr is None:
        raise ImageReadError(f"{p}: not a readable image (JPEG, PNG, WebP or TIFF expected); is it a photo?")
    if _looks_truncated(data):
        raise ImageReadError(f"{p}: the JPEG ends early (truncated file); copy the photo again")
    h, w = bgr.shape[:2]
    if min(h, w) < 16:
        raise ImageReadError(f"{p}: {w}x{h} pixels is too small to hold a checkerboard; use the full-size photo")
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    return Photo(rgb=rgb, path=p, sha256=hashlib.sha256(data).hexdigest())


def _looks_truncated(data: bytes) -> bool:
    """A JPEG without its end-of-image marker was cut short (OpenCV decodes it anyway, grey at the bottom)."""
    if data[:2] != b"\xff\xd8":
        return False
    tail = data[-64:].rstrip(b"\x00")
    return not tail.endswith(b"\xff\xd9")


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def encode_image(image: np.ndarray, ext: str = ".png", *, jpeg_quality: int = 92) -> bytes:
    """Encode an RGB (H, W, 3) or grey (H, W) uint8 image to PNG or JPEG bytes."""
    img = np.asarray(image)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    params = [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality] if ext.lower() in (".jpg", ".jpeg") else []
    ok, enc = cv2.imencode(ext, img, params)
    if not ok:
        raise ValueError(f"could not encode an image of shape {image.shape} as {ext}")
    return enc.tobytes()


def write_image_atomic(path: str | os.PathLike, image: np.ndarray) -> Path:
    """Write an RGB or grey uint8 image; the format follows the suffix."""
    path = Path(path)
    return write_bytes_atomic(path, encode_image(image, path.suffix or ".png"))
