"""The scene model: camera, board, floor, placements, and their ``scene.json``.

This module is the only place that reads or writes ``scene.json``.

Frames and units (see ``../shared/ARCHITECTURE.md``):

- Floor frame: origin at the board's first inner corner, x along the board's
  first row, y along its first column, z up, metres.
- Camera: OpenCV pinhole (x right, y down, z forward). ``cam_from_floor`` maps
  a floor point (homogeneous, metres) to a camera point.
- Yaw: ``yaw_rad`` counter-clockwise about floor z; 0 means the object's
  front faces +y.
- Sizes: ``size_m = (width, depth, height)``; width along the object's x.

Arrays held by these classes are float64 and read-only, so the frozen
dataclasses really are immutable. Equality compares array contents.
Floats are written with ``repr`` precision, so a write/read round trip gives
objects that compare equal, and writing them again gives identical bytes.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import shapely.geometry

from calibration.camera import Camera
from calibration.camera import arrays_equal as _arr_eq
from calibration.camera import readonly_array as _ro

SCHEMA_VERSION = 1
MESH_AXES = ("+x", "-x", "+y", "-y", "+z", "-z")
"""Axis names a placement's ``mesh_front`` and ``mesh_up`` take (those of :func:`pipeline.meshes.load_user_mesh`)."""

__all__ = [
    "SCHEMA_VERSION",
    "MESH_AXES",
    "Camera",
    "Board",
    "Floor",
    "Placement",
    "Scene",
    "scene_to_dict",
    "scene_from_dict",
    "write_scene",
    "read_scene",
    "SceneFileError",
]


class SceneFileError(ValueError):
    """A ``scene.json`` that cannot be read: wrong schema, missing field, bad value."""


def _tolist(a: np.ndarray) -> list:
    return np.asarray(a, dtype=np.float64).tolist()


@dataclass(frozen=True, eq=False)
class Board:
    """The detected checkerboard.

    Parameters
    ----------
    cols, rows : int
        Inner corners along the board's first row (x) and first column (y).
    square_m : float
        Side of one square in metres.
    corners_px : ndarray of shape (cols * rows, 2)
        Detected inner corners ``(u, v)`` in row-major order: corner ``i`` is
        at floor point ``((i % cols) * square_m, (i // cols) * square_m, 0)``.
    reprojection_rms_px : float
        RMS distance between detected corners and the board reprojected with
        the recovered camera.
    detector : str
        Which detector produced the corners (``"sb"``, ``"classic"``, ...).
    """

    cols: int
    rows: int
    square_m: float
    corners_px: np.ndarray
    reprojection_rms_px: float
    detector: str = "unknown"

    def __post_init__(self):
        object.__setattr__(self, "cols", int(self.cols))
        object.__setattr__(self, "rows", int(self.rows))
        object.__setattr__(self, "square_m", float(self.square_m))
        object.__setattr__(self, "corners_px", _ro(self.corners_px, (self.cols * self.rows, 2), "corners_px"))
        object.__setattr__(self, "reprojection_rms_px", float(self.reprojection_rms_px))

    def __eq__(self, other):
        if not isinstance(other, Board):
            return NotImplemented
        return (
            (self.cols, self.rows, self.square_m, self.reprojection_rms_px, self.detector)
            == (other.cols, other.rows, other.square_m, other.reprojection_rms_px, other.detector)
            and _arr_eq(self.corners_px, other.corners_px)
        )

    __hash__ = None

    def object_points_m(self) -> np.ndarray:
        """Floor-frame corner positions (cols * rows, 3), matching ``corners_px``."""
        return board_object_points(self.cols, self.rows, self.square_m)

    def footprint_m(self, margin_squares: float = 1.0) -> shapely.geometry.Polygon:
        """The board's printed area on the floor, with ``margin_squares`` of white border."""
        s = self.square_m
        m = (1.0 + margin_squares) * s
        return shapely.geometry.box(-m, -m, (self.cols - 1) * s + m, (self.rows - 1) * s + m)


def board_object_points(cols: int, rows: int, square_m: float) -> np.ndarray:
    """Floor-frame inner-corner positions, row-major, shape (cols * rows, 3).

    >>> board_object_points(3, 2, 0.5)[:, :2].tolist()
    [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [0.0, 0.5], [0.5, 0.5], [1.0, 0.5]]
    """
    j, i = np.mgrid[0:rows, 0:cols]
    pts = np.zeros((rows * cols, 3))
    pts[:, 0] = i.ravel() * square_m
    pts[:, 1] = j.ravel() * square_m
    return pts


EDGE_TYPES = ("wall", "image_border", "occluder", "door", "window")


@dataclass(frozen=True, eq=False)
class Floor:
    """The usable floor in metres, in the floor frame.

    Parameters
    ----------
    polygon : shapely Polygon
        Floor region; holes are obstacles on the floor.
    edge_types : tuple of str
        One type per edge of the exterior ring (edge ``i`` runs from vertex
        ``i`` to ``i + 1``), each one of ``"wall"``, ``"image_border"``,
        ``"occluder"``, ``"door"``, ``"window"`` (the last two from the scene
        parser, :mod:`pipeline.room`). Only ``wall`` edges count as walls for layout.
    segmenter : str
        Which segmenter made the mask, e.g. ``"grabcut"``.
    forbidden : tuple of shapely Polygon
        Hard no-go zones on the floor (door swings and the like).
    """

    polygon: shapely.geometry.Polygon
    edge_types: tuple[str, ...]
    segmenter: str = "unknown"
    forbidden: tuple = ()

    def __post_init__(self):
        poly = shapely.geometry.Polygon(self.polygon)
        et = tuple(str(e) for e in self.edge_types)
        if not poly.exterior.is_ccw:
            # reverse the ring; edge i (v_i -> v_i+1) becomes edge n-2-i of the reversed ring
            ext = list(poly.exterior.coords)[:-1][::-1]
            n = len(ext)
            if len(et) == n:
                et = tuple(et[(n - 2 - j) % n] for j in range(n))
            poly = shapely.geometry.polygon.orient(shapely.geometry.Polygon(ext, [r.coords for r in poly.interiors]), 1.0)
        object.__setattr__(self, "polygon", poly)
        n_edges = len(poly.exterior.coords) - 1 if not poly.is_empty else 0  # an empty floor has no edges
        if len(et) != n_edges:
            raise ValueError(f"`edge_types` must have one entry per exterior edge ({n_edges}), got {len(et)}")
        bad = [e for e in et if e not in EDGE_TYPES]
        if bad:
            raise ValueError(f"`edge_types` must be among {EDGE_TYPES}, got {bad}")
        object.__setattr__(self, "edge_types", et)
        object.__setattr__(self, "forbidden", tuple(shapely.geometry.Polygon(p) for p in self.forbidden))

    def __eq__(self, other):
        if not isinstance(other, Floor):
            return NotImplemented
        return (
            _poly_to_json(self.polygon) == _poly_to_json(other.polygon)
            and self.edge_types == other.edge_types
            and self.segmenter == other.segmenter
            and [_poly_to_json(p) for p in self.forbidden] == [_poly_to_json(p) for p in other.forbidden]
        )

    __hash__ = None

    def wall_segments_m(self) -> np.ndarray:
        """Exterior edges typed ``wall``, shape (k, 2, 2): ``[[x0, y0], [x1, y1]]``."""
        xy = np.asarray(self.polygon.exterior.coords)
        segs = [(xy[i], xy[i + 1]) for i, e in enumerate(self.edge_types) if e == "wall"]
        return np.array(segs, dtype=np.float64).reshape(-1, 2, 2)


@dataclass(frozen=True, eq=False)
class Placement:
    """One placed object.

    ``pos_m`` is the centre of the object's footprint at the height of its
    base (``z`` is 0 on the floor, the top of what supports it otherwise).
    ``mesh_front`` and ``mesh_up`` (one of :data:`MESH_AXES`, or None for
    the file type's default) say which of the ``mesh`` file's axes are the
    object's front and up; ``scene.json`` holds them only when set. Without
    a ``mesh`` they turn the class's procedural shape (a book standing on a
    shelf: front ``-x``, up ``+y``).
    ``mesh_sha256`` is the sha256 the ``mesh`` file had when ``scene.json``
    was written (set by :func:`read_scene`; not compared, as it only
    describes the file).
    """

    id: str
    cls: str
    size_m: np.ndarray
    pos_m: np.ndarray
    yaw_rad: float
    color_rgb: tuple[float, float, float] | None = None
    mesh: str | None = None
    support: str | None = None
    mesh_front: str | None = None
    mesh_up: str | None = None
    mesh_sha256: str | None = None

    def __post_init__(self):
        object.__setattr__(self, "size_m", _ro(self.size_m, (3,), "size_m"))
        object.__setattr__(self, "pos_m", _ro(self.pos_m, (3,), "pos_m"))
        object.__setattr__(self, "yaw_rad", float(self.yaw_rad))
        for name in ("mesh_front", "mesh_up"):
            v = getattr(self, name)
            if v is not None and v not in MESH_AXES:
                raise ValueError(f"`{name}` must be one of {', '.join(MESH_AXES)} or absent, got {v!r}")
        if self.mesh_front is not None and self.mesh_up is not None and self.mesh_front[1] == self.mesh_up[1]:
            raise ValueError(f"`mesh_front` {self.mesh_front} and `mesh_up` {self.mesh_up} are parallel; "
                             "the front must be perpendicular to the up")
        if self.color_rgb is not None:
            object.__setattr__(self, "color_rgb", tuple(float(c) for c in self.color_rgb))

    def __eq__(self, other):
        if not isinstance(other, Placement):
            return NotImplemented
        return (
            (self.id, self.cls, self.yaw_rad, self.color_rgb, self.mesh, self.support, self.mesh_front, self.mesh_up)
            == (other.id, other.cls, other.yaw_rad, other.color_rgb, other.mesh, other.support, other.mesh_front,
                other.mesh_up)
            and _arr_eq(self.size_m, other.size_m)
            and _arr_eq(self.pos_m, other.pos_m)
        )

    __hash__ = None

    def footprint_m(self) -> shapely.geometry.Polygon:
        """The oriented footprint rectangle on the floor."""
        w, d = self.size_m[0], self.size_m[1]
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        local = np.array([[-w / 2, -d / 2], [w / 2, -d / 2], [w / 2, d / 2], [-w / 2, d / 2]])
        rot = np.array([[c, -s], [s, c]])
        pts = local @ rot.T + self.pos_m[:2]
        return shapely.geometry.Polygon(pts)

    def floor_from_object(self) -> np.ndarray:
        """4x4 transform from the object's frame (origin at base centre, front +y) to the floor frame."""
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        T = np.eye(4)
        T[:2, :2] = [[c, -s], [s, c]]
        T[:3, 3] = self.pos_m
        return T


@dataclass(frozen=True, eq=False)
class Scene:
    """Everything one run produced, as written to ``scene.json``.

    ``report`` and ``config`` are plain JSON-able dicts (numbers, strings,
    lists, dicts); ``photo`` holds the input's name, ``sha256`` and ``size_wh``,
    and ``path``: in memory an absolute path, in ``scene.json`` relative to
    the file's folder (as are placements' ``mesh`` paths, with their
    ``mesh_sha256``), so an output folder moved together with the photo and
    meshes it names still finds them.
    """

    photo: dict
    camera: Camera
    board: Board | None
    floor: Floor | None
    placements: tuple[Placement, ...] = ()
    report: dict = field(default_factory=dict)
    config: dict = field(default_factory=dict)
    schema_version: int = SCHEMA_VERSION

    def __post_init__(self):
        object.__setattr__(self, "placements", tuple(self.placements))

    def __eq__(self, other):
        if not isinstance(other, Scene):
            return NotImplemented
        return scene_to_dict(self) == scene_to_dict(other)

    __hash__ = None


# --- JSON -------------------------------------------------------------------


def _poly_to_json(p: shapely.geometry.Polygon) -> dict:
    return {
        "exterior": [list(map(float, c)) for c in p.exterior.coords[:-1]],
        "holes": [[list(map(float, c)) for c in r.coords[:-1]] for r in p.interiors],
    }


def _poly_from_json(d: dict) -> shapely.geometry.Polygon:
    return shapely.geometry.Polygon(d["exterior"], d.get("holes", []))


def _jsonable(x: Any) -> Any:
    """Turn numpy scalars/arrays and tuples into plain JSON types."""
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.bool_, bool)):
        return bool(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        v = float(x)
        if not math.isfinite(v):
            return None
        return v
    return x


def _sha256_file(path: str | os.PathLike) -> str | None:
    """The file's sha256, None when it cannot be read."""
    from pipeline.filestamp import file_sha256

    try:
        return file_sha256(path)
    except OSError:
        return None


def _relative(path: str, base_dir: str | os.PathLike | None) -> str:
    """``path`` relative to ``base_dir`` with forward slashes (absolute paths on another drive stay absolute)."""
    if base_dir is None:
        return path
    try:
        return Path(os.path.relpath(Path(path).resolve(), Path(base_dir).resolve())).as_posix()
    except ValueError:  # Windows: another drive
        return path


def _absolute(path: str, base_dir: str | os.PathLike | None) -> str:
    """``path`` as recorded in ``scene.json``, resolved against its folder."""
    p = Path(path)
    if base_dir is None or p.is_absolute():
        return str(p)
    return str((Path(base_dir) / p).resolve())


def scene_to_dict(scene: Scene, *, base_dir: str | os.PathLike | None = None) -> dict:
    """The JSON-able dict of ``scene`` (what ``scene.json`` holds).

    With ``base_dir`` (the folder of the ``scene.json``), the photo's and the
    meshes' paths are written relative to it, and each mesh's sha256 beside it.
    """
    cam = scene.camera
    photo = _jsonable(scene.photo)
    if base_dir is not None and photo.get("path"):
        photo["path"] = _relative(photo["path"], base_dir)
    out: dict[str, Any] = {
        "schema_version": scene.schema_version,
        "photo": photo,
        "camera": {
            "K": _tolist(cam.K),
            "dist_coeffs": _tolist(cam.dist_coeffs),
            "size_wh": list(cam.size_wh),
            "cam_from_floor": _tolist(cam.cam_from_floor),
            "intrinsics_source": cam.intrinsics_source,
            "focal_std_px": cam.focal_std_px,
            "height_m": cam.height_m,
        },
        "board": None,
        "floor": None,
        "placements": [],
        "report": _jsonable(scene.report),
        "config": _jsonable(scene.config),
    }
    if scene.board is not None:
        b = scene.board
        out["board"] = {
            "cols": b.cols,
            "rows": b.rows,
            "square_m": b.square_m,
            "corners_px": _tolist(b.corners_px),
            "reprojection_rms_px": b.reprojection_rms_px,
            "detector": b.detector,
        }
    if scene.floor is not None:
        f = scene.floor
        out["floor"] = {
            "polygon_m": _poly_to_json(f.polygon),
            "edge_types": list(f.edge_types),
            "segmenter": f.segmenter,
            "forbidden_m": [_poly_to_json(p) for p in f.forbidden],
            "area_m2": float(f.polygon.area),
        }
    for p in scene.placements:
        d = {
            "id": p.id,
            "class": p.cls,
            "size_m": _tolist(p.size_m),
            "pos_m": _tolist(p.pos_m),
            "yaw_rad": p.yaw_rad,
            "color_rgb": None if p.color_rgb is None else list(p.color_rgb),
            "mesh": p.mesh if not p.mesh else _relative(p.mesh, base_dir),
        }
        for k in ("mesh_front", "mesh_up"):  # only when declared, so older scene.json bytes stay as they were
            if getattr(p, k) is not None:
                d[k] = getattr(p, k)
        if p.mesh and base_dir is not None:  # the bytes it was made with, so a re-render can tell another file
            sha = _sha256_file(p.mesh) or p.mesh_sha256
            if sha:
                d["mesh_sha256"] = sha
        d["support"] = p.support
        out["placements"].append(d)
    return out


def _need(d: dict, key: str, where: str):
    if not isinstance(d, dict) or key not in d:
        raise SceneFileError(f"{where}: missing field `{key}`")
    return d[key]


def scene_from_dict(d: dict, *, where: str = "scene.json", base_dir: str | os.PathLike | None = None) -> Scene:
    """Inverse of :func:`scene_to_dict`; raises :class:`SceneFileError` naming the bad field.

    With ``base_dir``, relative photo and mesh paths are resolved against it.
    """
    version = _need(d, "schema_version", where)
    if version != SCHEMA_VERSION:
        raise SceneFileError(
            f"{where}: schema_version {version} is not supported (this arlayout reads {SCHEMA_VERSION}); "
            "re-run arlayout on the photo to write a current scene.json"
        )
    try:
        c = _need(d, "camera", where)
        camera = Camera(
            K=_need(c, "K", f"{where}: camera"),
            dist_coeffs=_need(c, "dist_coeffs", f"{where}: camera"),
            size_wh=tuple(_need(c, "size_wh", f"{where}: camera")),
            cam_from_floor=_need(c, "cam_from_floor", f"{where}: camera"),
            intrinsics_source=_need(c, "intrinsics_source", f"{where}: camera"),
            focal_std_px=c.get("focal_std_px"),
        )
        if camera.cam_from_floor is None:
            raise ValueError("`camera` has no `cam_from_floor`: a scene's camera must be posed over the floor")
        board = None
        if d.get("board") is not None:
            b = d["board"]
            board = Board(
                cols=_need(b, "cols", f"{where}: board"),
                rows=_need(b, "rows", f"{where}: board"),
                square_m=_need(b, "square_m", f"{where}: board"),
                corners_px=_need(b, "corners_px", f"{where}: board"),
                reprojection_rms_px=_need(b, "reprojection_rms_px", f"{where}: board"),
                detector=b.get("detector", "unknown"),
            )
        floor = None
        if d.get("floor") is not None:
            f = d["floor"]
            floor = Floor(
                polygon=_poly_from_json(_need(f, "polygon_m", f"{where}: floor")),
                edge_types=tuple(_need(f, "edge_types", f"{where}: floor")),
                segmenter=f.get("segmenter", "unknown"),
                forbidden=tuple(_poly_from_json(p) for p in f.get("forbidden_m", [])),
            )
        placements = []
        for i, p in enumerate(_need(d, "placements", where)):
            w = f"{where}: placements[{i}]"
            col = p.get("color_rgb")
            placements.append(
                Placement(
                    id=str(_need(p, "id", w)),
                    cls=str(_need(p, "class", w)),
                    size_m=_need(p, "size_m", w),
                    pos_m=_need(p, "pos_m", w),
                    yaw_rad=_need(p, "yaw_rad", w),
                    color_rgb=None if col is None else tuple(col),
                    mesh=_absolute(p["mesh"], base_dir) if p.get("mesh") else p.get("mesh"),
                    support=p.get("support"),
                    mesh_front=p.get("mesh_front"),
                    mesh_up=p.get("mesh_up"),
                    mesh_sha256=p.get("mesh_sha256"),
                )
            )
    except (TypeError, ValueError) as e:
        if isinstance(e, SceneFileError):
            raise
        raise SceneFileError(f"{where}: {e}") from e
    photo = dict(d.get("photo", {}))
    if isinstance(photo.get("path"), str) and photo["path"]:
        photo["path"] = _absolute(photo["path"], base_dir)
    return Scene(
        photo=photo,
        camera=camera,
        board=board,
        floor=floor,
        placements=tuple(placements),
        report=d.get("report", {}),
        config=d.get("config", {}),
        schema_version=version,
    )


def dumps_scene(scene: Scene, *, base_dir: str | os.PathLike | None = None) -> str:
    """``scene.json`` text: stable key order, two-space indent, exact floats (paths relative to ``base_dir``)."""
    return json.dumps(scene_to_dict(scene, base_dir=base_dir), indent=2, allow_nan=False) + "\n"


def write_scene(scene: Scene, path: str | os.PathLike) -> Path:
    """Write ``scene`` to ``path`` atomically (temporary file, then rename); paths relative to its folder."""
    from pipeline.imageio import write_bytes_atomic

    return write_bytes_atomic(path, dumps_scene(scene, base_dir=Path(path).parent).encode("utf-8"))


def read_scene(path: str | os.PathLike) -> Scene:
    """Read a ``scene.json`` written by :func:`write_scene`."""
    path = Path(path)
    try:
        d = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise SceneFileError(f"{path}: not valid JSON (line {e.lineno}, column {e.colno}): {e.msg}") from e
    return scene_from_dict(d, where=str(path), base_dir=path.parent)


def replace(obj, **changes):
    """``dataclasses.replace`` re-exported for the scene classes."""
    return dataclasses.replace(obj, **changes)
