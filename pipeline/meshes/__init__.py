"""Procedural furniture: one mesh of its own proportions per catalogue class, made of parts with PBR materials.

Every mesh is in the object frame: origin at the centre of the base, z up,
front facing +y, width along x, and its axis-aligned bounding box is exactly
``[-w/2, w/2] x [-d/2, d/2] x [0, h]`` for ``size_m = (w, d, h)``.

- :func:`furniture_parts`: the piece as named :class:`Part` records (a seat
  cushion, a leg, a shade), each with a :class:`Material` (fabric, wood,
  metal, ceramic, glass, leather, plastic, paper...); the renderer draws
  these (:func:`primitive_arrays`).
- :func:`furniture_mesh`: the same parts as one trimesh whose face colours
  are the parts' albedos (sRGB), for tests, plots and plain exports.

The list's colour is the albedo of the piece's main part (in sRGB); other
parts (legs, handles, bedding, pots) have colours of their own.

Layout of the package: :mod:`~pipeline.meshes.primitives` (bevelled box,
cylinder, lathe, tube, blob), :mod:`~pipeline.meshes.textures` (procedural
textures), :mod:`~pipeline.meshes.materials` (materials, parts, vertex
arrays), :mod:`~pipeline.meshes.assembly` (fitting parts to a size), one
builder module per family (:mod:`~pipeline.meshes.seating`,
:mod:`~pipeline.meshes.tables`, :mod:`~pipeline.meshes.storage`,
:mod:`~pipeline.meshes.beds`, :mod:`~pipeline.meshes.decor`,
:mod:`~pipeline.meshes.tableware`) and :mod:`~pipeline.meshes.user` (user mesh files).

>>> m = furniture_mesh("chair", (0.45, 0.5, 0.9))
>>> np.round(m.bounds, 6).tolist()
[[-0.225, -0.25, 0.0], [0.225, 0.25, 0.9]]
"""

from __future__ import annotations

import dataclasses
import zlib
from functools import lru_cache

import numpy as np
import trimesh

from pipeline.meshes import beds, decor, seating, storage, tables, tableware
from pipeline.meshes.assembly import colored_mesh, fit_meshes, fit_parts
from pipeline.meshes.kit import box
from pipeline.meshes.materials import MATERIAL_KINDS, Material, Part, material, primitive_arrays
from pipeline.meshes.storage import bookshelf_shelf_spec, bookshelf_shelf_tops_m
from pipeline.meshes.user import AXES, MESH_SUFFIXES, MeshError, MeshLoadError, fit_to_size, load_user_mesh

__all__ = ["furniture_mesh", "furniture_parts", "turned_furniture_parts", "turned_furniture_mesh", "fit_to_size", "load_user_mesh", "MeshError", "MeshLoadError",
           "KNOWN_CLASSES", "SMALL_OBJECT_CLASSES", "DEFAULT_COLORS", "bookshelf_shelf_tops_m", "bookshelf_shelf_spec",
           "AXES", "MESH_SUFFIXES", "Material", "Part", "MATERIAL_KINDS", "material", "primitive_arrays", "BUILDERS"]

DEFAULT_COLORS = {
    "sofa": (0.45, 0.5, 0.58),
    "armchair": (0.6, 0.42, 0.3),
    "chair": (0.55, 0.38, 0.24),
    "table": (0.6, 0.45, 0.3),
    "dining_table": (0.55, 0.4, 0.26),
    "coffee_table": (0.4, 0.3, 0.22),
    "desk": (0.7, 0.62, 0.5),
    "bed": (0.85, 0.84, 0.8),
    "bookshelf": (0.5, 0.36, 0.24),
    "tv_stand": (0.25, 0.25, 0.27),
    "plant": (0.25, 0.5, 0.25),
    "floor_lamp": (0.91, 0.88, 0.81),
    "rug": (0.6, 0.3, 0.28),
    "single_bed": (0.85, 0.84, 0.8),
    "side_table": (0.5, 0.37, 0.25),
    "wardrobe": (0.85, 0.82, 0.76),
    "nightstand": (0.55, 0.4, 0.28),
    "dresser": (0.62, 0.48, 0.34),
    "bench": (0.5, 0.36, 0.24),
    "office_chair": (0.2, 0.22, 0.25),
    "sideboard": (0.45, 0.33, 0.24),
    "ottoman": (0.55, 0.45, 0.4),
    "console_table": (0.42, 0.3, 0.2),
}
SMALL_OBJECT_COLORS = {
    "book": (0.55, 0.15, 0.12),
    "plate": (0.95, 0.95, 0.93),
    "cup": (0.92, 0.92, 0.9),
    "mug": (0.2, 0.35, 0.55),
    "lamp": (0.96, 0.93, 0.84),
    "table_lamp": (0.96, 0.93, 0.84),
    "small_plant": (0.31, 0.49, 0.23),
    "vase": (0.35, 0.5, 0.6),
    "laptop": (0.62, 0.63, 0.66),
    "monitor": (0.08, 0.08, 0.09),
    "cushion": (0.75, 0.55, 0.3),
    "carafe": (0.8, 0.88, 0.9),
    "fork": (0.78, 0.78, 0.8),
    "knife": (0.78, 0.78, 0.8),
}
DEFAULT_COLORS.update(SMALL_OBJECT_COLORS)
KNOWN_CLASSES = tuple(DEFAULT_COLORS)
SMALL_OBJECT_CLASSES = tuple(SMALL_OBJECT_COLORS)

BUILDERS = {}
for _family in (seating, tables, storage, beds, decor, tableware):
    BUILDERS.update(_family.BUILDERS)
"""Class name -> builder ``(w, d, h, c, rng) -> list[Part]`` (see :mod:`pipeline.meshes.kit`)."""


def _check(size_m, color_rgb, cls) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    s = np.asarray(size_m, dtype=np.float64)
    if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise MeshError(f"`size_m` must be 3 positive numbers (width, depth, height) in metres, got {size_m}")
    if color_rgb is None:
        c = DEFAULT_COLORS.get(cls, (0.6, 0.6, 0.6))
    else:
        cc = np.asarray(color_rgb, dtype=np.float64)
        if cc.shape != (3,) or not np.all(np.isfinite(cc)) or np.any(cc < 0):
            raise MeshError(f"`color_rgb` must be 3 numbers in [0, 1] (or 0..255), got {color_rgb}")
        if cc.max() > 1.0:
            cc = cc / 255.0
        c = np.clip(cc, 0, 1)
    return tuple(float(v) for v in s), tuple(float(v) for v in c)


def furniture_parts(cls: str, size_m, color_rgb=None) -> tuple[Part, ...]:
    """The procedural piece of class ``cls`` as parts with materials, fitted to ``size_m``.

    Parameters
    ----------
    cls : str
        Furniture class: one of :data:`KNOWN_CLASSES` gives its own shape
        (``sofa``: legs, base, arms, back, seat and back cushions, back at
        -y; ``chair``: legs, apron, seat, rear posts, rail and slats; tables:
        top, apron, legs; ``bed``: frame on legs, headboard at -y, mattress,
        duvet, pillows; cabinets: carcass, doors or drawers with handles;
        ``bookshelf``: sides, back, boards where CAPS puts books;
        ``tv_stand``: cabinet and, when tall enough, a TV; lamps: base,
        pole, shade; plants: pot, soil, stems, foliage; ...); any other
        class gives a bevelled box.
    size_m : (float, float, float)
        ``(width, depth, height)``, metres, all positive.
    color_rgb : (float, float, float) or None
        The main part's albedo, **sRGB** in [0, 1] (values above 1 are read as 0..255); the class default when None.

    Returns
    -------
    tuple of Part
        Object frame (origin at base centre, z up, front +y); the parts'
        joint bounds are exactly ``[-w/2, -d/2, 0]`` to ``[w/2, d/2, h]``.
        The same tuple for the same arguments (cached): do not modify its meshes.

    Raises
    ------
    MeshError
        When a size is not positive or the colour is not 3 numbers.
    """
    s, c = _check(size_m, color_rgb, cls)
    return _parts_cached(str(cls), s, c)


@lru_cache(maxsize=512)
def _parts_cached(cls: str, s: tuple, c: tuple) -> tuple[Part, ...]:
    w, d, h = s
    rng = np.random.default_rng(zlib.crc32(f"{cls}:{w:.3f}:{d:.3f}:{h:.3f}".encode()))
    build = BUILDERS.get(cls)
    if build is None:  # unknown class: a bevelled box in its colour
        parts = [box("body", (-w / 2, -d / 2, 0), (w / 2, d / 2, h), material("plastic", c), r=0.01 * min(w, d, h) + 0.002,
                     seg=2)]
    else:
        parts = build(w, d, h, c, rng)
    return fit_parts(parts, s)


def furniture_mesh(cls: str, size_m, color_rgb=None) -> trimesh.Trimesh:
    """The piece of :func:`furniture_parts` as one mesh with face colours (each part's sRGB albedo).

    Returns
    -------
    trimesh.Trimesh
        A new mesh (safe to modify) in the object frame, bounds exactly
        ``[-w/2, -d/2, 0]`` to ``[w/2, d/2, h]``.

    Raises
    ------
    MeshError
        When a size is not positive or the colour is not 3 numbers.
    """
    return colored_mesh(furniture_parts(cls, size_m, color_rgb))


def _turn(front_axis, up_axis) -> np.ndarray:
    """Rows: the object's x, y (front) and z (up) in the mesh's own axes; :class:`MeshError` for bad axes."""
    front, up = front_axis or "+y", up_axis or "+z"
    for name, a in (("front_axis", front), ("up_axis", up)):
        if a not in AXES:
            raise MeshError(f"`{name}` must be one of {list(AXES)}, got {a!r}")
    f, u = np.array(AXES[front], float), np.array(AXES[up], float)
    if abs(f @ u) > 0:
        raise MeshError(f"`front_axis` {front} and `up_axis` {up} are parallel; the front must be perpendicular to the up")
    return np.stack([np.cross(f, u), f, u])


def turned_furniture_parts(cls: str, size_m, color_rgb=None, *, front_axis: str | None = None,
                           up_axis: str | None = None) -> tuple[Part, ...]:
    """The parts of ``cls`` turned so that its own ``front_axis`` faces the object's front and ``up_axis`` points up.

    The piece is modelled in its own axes (front +y, up +z) at the size those
    axes give it, then turned: a book standing on a shelf, spine (-x) out and
    head (+y) up, is ``front_axis="-x", up_axis="+y"`` with ``size_m`` its
    standing size.

    Parameters
    ----------
    cls, color_rgb
        As for :func:`furniture_parts`.
    size_m : (float, float, float)
        ``(width, depth, height)`` of the turned object, metres.
    front_axis, up_axis : str or None
        One of :data:`AXES` each, perpendicular (None: ``"+y"`` and ``"+z"``, not turned).

    Returns
    -------
    tuple of Part
        Object frame, joint bounds exactly ``[-w/2, -d/2, 0]`` to ``[w/2, d/2, h]``; cached like :func:`furniture_parts`.

    Raises
    ------
    MeshError
        When an axis is unknown, the two are parallel, or a size is not positive.
    """
    rows = _turn(front_axis, up_axis)
    s, c = _check(size_m, color_rgb, cls)
    if np.array_equal(rows, np.eye(3)):
        return furniture_parts(cls, s, c)
    return _turned_cached(str(cls), s, c, tuple(map(tuple, rows)))


@lru_cache(maxsize=256)
def _turned_cached(cls: str, s: tuple, c: tuple, rows: tuple) -> tuple[Part, ...]:
    R = np.eye(4)
    R[:3, :3] = rows
    own = furniture_parts(cls, np.abs(R[:3, :3]).T @ np.asarray(s), c)  # modelled at its own size
    parts = [dataclasses.replace(p, mesh=p.mesh.copy().apply_transform(R)) for p in own]
    fit_meshes([p.mesh for p in parts], s, separate=False)
    return tuple(parts)


def turned_furniture_mesh(cls: str, size_m, color_rgb=None, *, front_axis: str | None = None,
                          up_axis: str | None = None) -> trimesh.Trimesh:
    """:func:`turned_furniture_parts` as one mesh with face colours, like :func:`furniture_mesh`.

    >>> turned_furniture_mesh("book", (0.035, 0.15, 0.22), front_axis="-x", up_axis="+y").extents.round(3).tolist()
    [0.035, 0.15, 0.22]
    """
    return colored_mesh(turned_furniture_parts(cls, size_m, color_rgb, front_axis=front_axis, up_axis=up_axis))
