"""Reading photos and writing outputs.

Photos are read as 8-bit RGB with their EXIF orientation applied, so every
later stage (and every output picture) sees the photo the way a viewer shows
it. Outputs are written atomically: to a temporary name in the same folder,
then renamed, so an interrupted run never leaves a half-written file under a
final name.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from pipeline.errors import ImageReadError

__all__ = ["Photo", "ExifInfo", "read_exif", "read_photo", "write_bytes_atomic", "write_image_atomic", "encode_image", "encode_mask", "DEFAULT_MAX_PIXELS"]

DEFAULT_MAX_PIXELS = 100_000_000
"""Photos with more pixels than this are refused before decoding (``--max-pixels`` overrides)."""


@dataclass(frozen=True)
class ExifInfo:
    """The few EXIF tags calibration uses; None where the photo does not have them.

    Parameters
    ----------
    focal_35mm : float or None
        ``FocalLengthIn35mmFilm`` (0xA405), millimetres: the focal length a
        36 x 24 mm frame would need for the same field of view.
    focal_mm : float or None
        ``FocalLength`` (0x920A), the lens's true focal length in millimetres
        (needs the sensor size to mean anything in pixels).
    make, model : str or None
        Camera maker and model (0x010F, 0x0110).
    orientation : int or None
        EXIF orientation (0x0112, 1 to 8), already applied to ``Photo.rgb``.

    >>> ExifInfo().focal_35mm is None
    True
    """

    focal_35mm: float | None = None
    focal_mm: float | None = None
    make: str | None = None
    model: str | None = None
    orientation: int | None = None

    def info(self) -> dict:
        """The tags present, for ``scene.json``."""
        return {k: v for k, v in dataclasses.asdict(self).items() if v is not None}


_EXIF_IFD = 0x8769
_TAG_FOCAL_35MM, _TAG_FOCAL_MM = 0xA405, 0x920A
_TAG_MAKE, _TAG_MODEL, _TAG_ORIENTATION = 0x010F, 0x0110, 0x0112


def _positive(v) -> float | None:
    try:
        f = float(v)  # Pillow gives IFDRational for rational tags; 0/0 becomes nan
    except (TypeError, ValueError, ZeroDivisionError):
        return None
    return f if math.isfinite(f) and f > 0 else None


def _text(v) -> str | None:
    if isinstance(v, bytes):
        v = v.decode("utf-8", "replace")
    if not isinstance(v, str):
        return None
    v = v.replace("\x00", "").strip()
    return v or None


def read_exif(data: bytes) -> ExifInfo:
    """The focal length, make, model and orientation tags of an encoded image.

    Tags are looked for in the EXIF sub-IFD (0x8769) first, then in the main
    IFD. A photo without EXIF, or whose EXIF cannot be parsed, gives an
    empty :class:`ExifInfo` (never an error: EXIF is optional).

    Parameters
    ----------
    data : bytes
        The file's bytes (JPEG, TIFF, PNG or WebP).

    Returns
    -------
    ExifInfo
    """
    try:
        from io import BytesIO

        from PIL import Image

        with Image.open(BytesIO(data)) as im:
            exif = im.getexif()
            sub = exif.get_ifd(_EXIF_IFD)
    except Exception:
        return ExifInfo()

    def tag(t):
        v = sub.get(t)
        return exif.get(t) if v is None else v

    f35 = _positive(tag(_TAG_FOCAL_35MM))
    orient = exif.get(_TAG_ORIENTATION)
    return ExifInfo(
        focal_35mm=f35,
        focal_mm=_positive(tag(_TAG_FOCAL_MM)),
        make=_text(exif.get(_TAG_MAKE)),
        model=_text(exif.get(_TAG_MODEL)),
        orientation=int(orient) if isinstance(orient, int) and 1 <= orient <= 8 else None,
    )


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
    exif : ExifInfo
        Focal length and camera tags from the file's EXIF (empty without).
    """

    rgb: np.ndarray
    path: Path
    sha256: str
    exif: ExifInfo = ExifInfo()

    @property
    def size_wh(self) -> tuple[int, int]:
        return (int(self.rgb.shape[1]), int(self.rgb.shape[0]))

    def info(self) -> dict:
        """What ``scene.json`` records of the input photo."""
        return {"name": self.path.name, "sha256": self.sha256, "size_wh": list(self.size_wh)}


def _header_pixels(data: bytes) -> int | None:
    """Pixel count from the image header, without decoding; None when unknown."""
    from io import BytesIO

    from PIL import Image

    limit = Image.MAX_IMAGE_PIXELS
    Image.MAX_IMAGE_PIXELS = None  # the caller applies its own limit; Pillow's is restored below
    try:
        with Image.open(BytesIO(data)) as im:
            w, h = im.size
        return int(w) * int(h)
    except Exception:
        return None
    finally:
        Image.MAX_IMAGE_PIXELS = limit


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
        hint = ("check its permissions" if isinstance(e, PermissionError)
                else "is the disk or network share all right? copy the photo to a local folder and retry")
        raise ImageReadError(f"{p}: cannot be read ({e.strerror}); {hint}") from e
    if not data:
        raise ImageReadError(f"{p}: the file is empty; copy the photo again")
    n = _header_pixels(data)
    if n is not None and n > max_pixels:
        raise ImageReadError(
            f"{p}: {n / 1e6:.1f} megapixels ({n} pixels) is over the limit of {max_pixels} pixels; "
            f"if the photo is genuine, raise the limit with --max-pixels {n}"
        )
    buf = np.frombuffer(data, dtype=np.uint8)
    # a JPEG cut short may decode (grey at the bottom) or not at all: either way say it is truncated
    if _looks_truncated(data):
        raise ImageReadError(f"{p}: the JPEG ends early (truncated file); copy the photo again")
    bgr = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    if bgr is None:
        raise ImageReadError(f"{p}: not a readable image (JPEG, PNG, WebP or TIFF expected); is it a photo?")
    h, w = bgr.shape[:2]
    if min(h, w) < 16:
        raise ImageReadError(f"{p}: {w}x{h} pixels is too small to hold a checkerboard; use the full-size photo")
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    return Photo(rgb=rgb, path=p, sha256=hashlib.sha256(data).hexdigest(), exif=read_exif(data))


def _looks_truncated(data: bytes) -> bool:
    """A JPEG without its end-of-image marker was cut short (OpenCV decodes it anyway, grey at the bottom)."""
    if data[:2] != b"\xff\xd8":
        return False
    tail = data[-64:].rstrip(b"\x00")
    return not tail.endswith(b"\xff\xd9")


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    The file gets the permissions a plain ``open(path, "w")`` would give it
    (``mkstemp`` alone would leave it readable by its owner only).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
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


# PNG at zlib level 1 with the Sub filter on every row and run-length matching: on 12 MP photos about
# 40 % faster than libpng's adaptive choice of filter per row at the same level, and their files 5-10 %
# smaller (flat drawings such as the plan come out up to 30 % larger; they are small and quick either way)
_PNG_PARAMS = [cv2.IMWRITE_PNG_COMPRESSION, 1, cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_SUB,
               cv2.IMWRITE_PNG_STRATEGY, cv2.IMWRITE_PNG_STRATEGY_RLE]


def encode_image(image: np.ndarray, ext: str = ".png", *, jpeg_quality: int = 92) -> bytes:
    """Encode an RGB (H, W, 3) or grey (H, W) uint8 image to PNG or JPEG bytes.

    The encoder releases the GIL, so pictures encoded in threads use every core.
    """
    img = np.asarray(image)
    if ext.lower() == ".png" and img.dtype == np.uint8 and (img.ndim == 2 or (img.ndim == 3 and img.shape[2] == 3)):
        try:
            from isal import isal_zlib
        except ImportError:  # optional: OpenCV's libpng then encodes it
            isal_zlib = None
        if isal_zlib is not None:
            return _png_sub_bytes(img, isal_zlib.compress)
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_RGB2BGR)
    params = [cv2.IMWRITE_JPEG_QUALITY, jpeg_quality] if ext.lower() in (".jpg", ".jpeg") else _PNG_PARAMS
    ok, enc = cv2.imencode(ext, img, params)
    if not ok:
        raise ValueError(f"could not encode an image of shape {image.shape} as {ext}")
    return enc.tobytes()


def _png_sub_bytes(img: np.ndarray, compress) -> bytes:
    """An 8-bit RGB (H, W, 3) or grey (H, W) PNG, every row Sub-filtered, its pixels deflated by ``compress`` (a
    zlib-compatible ``compress(data, level)``: ISA-L's at level 1, about four times zlib's speed at 12 MP)."""
    import struct
    import zlib

    h, w = img.shape[:2]
    c = 1 if img.ndim == 2 else 3
    row = np.ascontiguousarray(img).reshape(h, w * c)
    data = np.empty((h, w * c + 1), np.uint8)
    data[:, 0] = 1  # filter type Sub: each byte less the one of the pixel to its left
    data[:, 1:c + 1] = row[:, :c]
    np.subtract(row[:, c:], row[:, :-c], out=data[:, c + 1:])

    def chunk(kind: bytes, body) -> bytes:
        return struct.pack(">I", len(body)) + kind + bytes(body) + struct.pack(">I", zlib.crc32(body, zlib.crc32(kind)))

    ihdr = struct.pack(">IIBBBBB", w, h, 8, 0 if c == 1 else 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", compress(memoryview(data.reshape(-1)), 1)) \
        + chunk(b"IEND", b"")


def encode_mask(mask: np.ndarray) -> bytes:
    """A (H, W) bool mask as a 1-bit grey PNG; readers see 0 and 255 (``cv2.imread`` and Pillow's ``L``).

    >>> m = np.zeros((4, 9), bool); m[1:3, 2:7] = True
    >>> png = encode_mask(m)
    >>> (cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_GRAYSCALE) == np.where(m, 255, 0)).all()
    np.True_
    """
    m = np.asarray(mask)
    if m.ndim != 2 or m.dtype != bool:
        raise ValueError(f"`mask` must be a (H, W) bool array, got {m.shape} {m.dtype}")
    ok, enc = cv2.imencode(".png", m.view(np.uint8) * np.uint8(255), [cv2.IMWRITE_PNG_BILEVEL, 1, *_PNG_PARAMS])
    if not ok:
        raise ValueError(f"could not encode a mask of shape {m.shape} as PNG")
    return enc.tobytes()


def write_image_atomic(path: str | os.PathLike, image: np.ndarray) -> Path:
    """Write an RGB or grey uint8 image; the format follows the suffix."""
    path = Path(path)
    return write_bytes_atomic(path, encode_image(image, path.suffix or ".png"))
