"""One entry of the list's ``items:``, read and checked before its items get ids."""

from __future__ import annotations

import difflib
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

from yaml.nodes import Node, ScalarNode

from pipeline.furniture.catalogue import _CLASS_RE, CatalogueEntry, _resolve_class, normalize_class
from pipeline.furniture.colors import _color
from pipeline.furniture.model import FurnitureItem
from pipeline.furniture.nodes import _YAML_FLOAT, _YAML_INT, _YAML_STR, _bool, _Doc, _string, _sub
from pipeline.furniture.units import _number, _size
from pipeline.scene import MESH_AXES  # values of `mesh_front` and `mesh_up`

MAX_ITEMS = 1000
"""Most items (counts expanded) one list may hold."""
MESH_SUFFIXES = (".glb", ".gltf", ".obj", ".ply", ".stl", ".off")
_ID_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")

_SHORTCUTS = ("near", "face", "away")
_ITEM_KEYS = (("class", "id", "count", "size", "color", "mesh", "mesh_front", "mesh_up", "against_wall") + _SHORTCUTS
              + ("at", "on", "priority"))


@dataclass
class _Entry:
    """One item entry as read, before ids are given."""

    index: int
    node: Node
    cls: str
    user_id: str | None
    id_node: Node | None
    count: int
    proto: FurnitureItem
    shortcuts: list[tuple[str, Node, str]]  # (type, value node, path)
    at: tuple[Node, str] | None
    wall_node: Node | None  # the explicit `against_wall` value, if any
    ids: list[str] = field(default_factory=list)
    on: tuple[Node, str] | None = None  # the `on` value and its path



def _mesh(doc: _Doc, node: Node, path: str, base_dir: Path) -> str:
    text = _string(doc, node, path, "a path to a mesh file")
    base = base_dir.resolve()
    p = Path(text).expanduser()
    full = (p if p.is_absolute() else base / p).resolve()
    if not full.is_relative_to(base):
        raise doc.error(
            node, path, f"`{text}` leads outside the list's folder {base}; mesh paths are relative to the list "
            "file and must stay in its folder: copy the mesh next to the list"
        )
    if full.suffix.lower() not in MESH_SUFFIXES:
        raise doc.error(node, path, f"`{text}` is not a mesh file; use one of {', '.join(MESH_SUFFIXES)}")
    if not full.is_file():
        raise doc.error(node, path, f"mesh file `{text}` does not exist (looked for {full})")
    return str(full)



def _mesh_axes(doc: _Doc, m: Mapping[str, tuple[Node, Node]], path: str, mesh: str | None
               ) -> tuple[str | None, str | None]:
    """The entry's ``mesh_front`` and ``mesh_up`` (None where not given), checked against each other and the
    file type's defaults."""
    got: dict[str, str | None] = {"mesh_front": None, "mesh_up": None}
    for key in got:
        if key not in m:
            continue
        node, sub = m[key][1], _sub(path, key)
        doc.tick(node, sub)
        text = node.value.strip().lower() if isinstance(node, ScalarNode) and node.tag == _YAML_STR else None
        if text in ("x", "y", "z"):
            text = "+" + text
        if text not in MESH_AXES:
            raise doc.error(node, sub, f"must be one of {', '.join(MESH_AXES)} (the mesh file's axis that is the "
                            f"item's {key[5:]}), got {doc.show(node)}")
        if mesh is None:
            raise doc.error(m[key][0], sub, f"`{key}` says how a `mesh` file is turned, but this entry has no "
                            "`mesh`; add `mesh: FILE` or drop it")
        got[key] = text
    front, up = got["mesh_front"], got["mesh_up"]
    if front is None and up is None:
        return None, None
    suffix = Path(str(mesh)).suffix.lower()
    gltf = suffix in (".glb", ".gltf")
    f = front or ("+z" if gltf else "+y")  # the defaults of pipeline.meshes.load_user_mesh
    u = up or ("+y" if gltf else "+z")
    if f[1] == u[1]:
        key = "mesh_front" if front is not None else "mesh_up"
        said = " and ".join(f"`{k}: {v}`" for k, v in got.items() if v is not None)
        default = "" if front is not None and up is not None else (
            f" (the default {'front' if front is None else 'up'} of a {suffix} file is "
            f"{f if front is None else u}; give both keys)")
        raise doc.error(m[key][1], _sub(path, key), f"{said}: front {f} and up {u} are parallel{default}; the front "
                        f"must be perpendicular to the up, each one of {', '.join(MESH_AXES)}")
    return front, up



def _read_entry(
    doc: _Doc, node: Node, index: int, catalogue: Mapping[str, CatalogueEntry], base_dir: Path
) -> _Entry:
    path = f"items[{index}]"
    if isinstance(node, ScalarNode) and node.tag == _YAML_STR:
        m: dict[str, tuple[Node, Node]] = {"class": (node, node)}
    else:
        m = doc.mapping(node, path, _ITEM_KEYS, "a class name or a mapping with `class:`")
        if "class" not in m:
            raise doc.error(node, path, "missing `class` (what the item is: sofa, chair, ...)")
    cls_node = m["class"][1]
    cls_path = _sub(path, "class")
    raw = _string(doc, cls_node, cls_path, "a class name")
    cls = _resolve_class(normalize_class(raw), catalogue)
    if not _CLASS_RE.match(cls):
        raise doc.error(
            cls_node, cls_path, f"`{raw}` is not a class name; use letters, digits, spaces or `_`, starting with a letter"
        )
    entry = catalogue.get(cls)
    if entry is None and "size" not in m:
        names = list(catalogue) + [a for e in catalogue.values() for a in e.aliases]
        near = difflib.get_close_matches(cls, names, n=1, cutoff=0.6)
        hint = f"did you mean `{_resolve_class(near[0], catalogue)}`? " if near else ""
        raise doc.error(
            cls_node, cls_path, f"unknown class `{raw}`; {hint}To add a custom class, give its size: "
            f"`size: [width, depth, height]` in metres. Known classes: {', '.join(sorted(catalogue))}"
        )
    size = _size(doc, m["size"][1], _sub(path, "size")) if "size" in m else entry.size_m  # type: ignore[union-attr]
    if "color" in m:
        color = _color(doc, m["color"][1], _sub(path, "color"))
    else:
        color = entry.color_rgb if entry is not None else None
    against_wall = entry.against_wall if entry is not None else False
    wall_node = None
    if "against_wall" in m:
        wall_node = m["against_wall"][1]
        against_wall = _bool(doc, wall_node, _sub(path, "against_wall"))
    count = 1
    if "count" in m:
        cnode = m["count"][1]
        doc.tick(cnode, _sub(path, "count"))
        got = doc.value(cnode, _sub(path, "count")) if isinstance(cnode, ScalarNode) and cnode.tag == _YAML_INT else None
        if not isinstance(got, int) or isinstance(got, bool) or got < 1:
            raise doc.error(cnode, _sub(path, "count"), f"must be a positive whole number, got {doc.show(cnode)}")
        if got > MAX_ITEMS:
            raise doc.error(
                cnode, _sub(path, "count"), f"{got} is more than a list may hold ({MAX_ITEMS} items); "
                "a room photo has space for far fewer: lower the count"
            )
        count = got
    user_id = None
    id_node = None
    if "id" in m:
        id_node = m["id"][1]
        doc.tick(id_node, _sub(path, "id"))
        if isinstance(id_node, ScalarNode) and id_node.tag in (_YAML_INT, _YAML_FLOAT):
            user_id = id_node.value  # `id: 7` reads as the text "7"
        else:
            user_id = _string(doc, id_node, _sub(path, "id"), "a name")
        if not _ID_RE.match(user_id):
            raise doc.error(
                id_node, _sub(path, "id"), f"`{user_id}` is not a valid id; use letters, digits, `_`, `-` and `.` "
                "(up to 64), starting with a letter or digit"
            )
        if count != 1:
            raise doc.error(
                id_node, _sub(path, "id"), f"an `id` names one item, but this entry has count {count}; drop `id` "
                f"(the items get ids {cls}-1, {cls}-2, ...) or split the entry"
            )
    mesh = _mesh(doc, m["mesh"][1], _sub(path, "mesh"), base_dir) if "mesh" in m else None
    mesh_front, mesh_up = _mesh_axes(doc, m, path, mesh)
    shortcuts = [(k, m[k][1], _sub(path, k)) for k in _SHORTCUTS if k in m]
    at = None
    if "at" in m:
        at = (m["at"][1], _sub(path, "at"))
        if count != 1:
            raise doc.error(m["at"][0], at[1], f"`at` pins one item, but this entry has count {count}; split the entry")
    priority = 0.0
    if "priority" in m:
        pnode = m["priority"][1]
        got_p = _number(doc, pnode, _sub(path, "priority"), units=False)
        if got_p is None or not math.isfinite(got_p[0]):
            raise doc.error(pnode, _sub(path, "priority"), f"must be a number (higher is more important), "
                            f"got {doc.show(pnode)}")
        priority = got_p[0]
    proto = FurnitureItem(
        id="",
        cls=cls,
        size_m=tuple(float(v) for v in size),  # type: ignore[arg-type]
        color_rgb=None if color is None else tuple(float(c) for c in color),  # type: ignore[arg-type]
        mesh=mesh,
        against_wall=against_wall,
        large=entry.large if entry else False,
        surface=entry.surface if entry else False,
        floor_covering=entry.floor_covering if entry else False,
        min_clearance_front_m=entry.min_clearance_front_m if entry else 0.0,
        min_clearance_back_m=entry.min_clearance_back_m if entry else 0.0,
        custom=entry is None,
        small=entry.small if entry else False,
        where=doc.where(node, path),
        mesh_front=mesh_front,
        mesh_up=mesh_up,
        priority=priority,
        entry=index,
        wall_from_list=wall_node is not None,
    )
    on = (m["on"][1], _sub(path, "on")) if "on" in m else None
    return _Entry(index, node, cls, user_id, id_node, count, proto, shortcuts, at, wall_node, on=on)

