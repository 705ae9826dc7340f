"""The furniture list: what to place, in a YAML file the user writes.

``arlayout photo.jpg --furniture list.yaml`` reads a list like this one::

    # living room, about 4 x 5 m
    version: 1                       # optional; this reader knows version 1
    items:
      - sofa                         # a bare class name is a one-item entry
      - class: armchair
        count: 2                     # two items, ids armchair-1 and armchair-2
        color: "#8a6f5a"             # quote hex colours: YAML reads # as a comment
        near: sofa                   # shortcut for a `near` constraint
      - class: coffee_table
        size: [1.1, 0.6, 0.45]       # metres: width, depth, height
      - class: tv_stand
        id: tv                       # name it, to refer to it below
      - class: plant
        mesh: meshes/fern.glb        # relative to this file's folder
      - class: piano                 # not in the catalogue: give its size
        size: [150cm, 60cm, 110cm]
    constraints:
      - {type: face, subject: sofa, target: tv}
      - {type: distance, a: sofa, b: coffee_table, min: 0.4, max: 0.6}

Top level
---------
``items`` (required)
    A non-empty list of entries. An entry is a class name, or a mapping with
    the keys below.
``constraints`` (optional)
    A list of constraint mappings, each with a ``type`` and that type's
    fields (see *Constraints*).
``version`` (optional)
    The schema version; only ``1`` is known.
``semantics`` (optional)
    Additions to the CAPS semantic database (``pipeline/semantics.yaml``),
    same layout: ``classes:`` (new classes, or fields overriding a class's)
    and ``scenarios:``. A new class with ``size_m`` that is not furniture is a
    small object usable in ``items`` without a ``size``::

        semantics:
          classes:
            teapot: {is_a: small_object, size_m: [0.2, 0.15, 0.18], parents: {table: 1}}
          scenarios:
            tea time: {teapot: {coffee_table: 1}}

Item keys
---------
``class`` (required)
    A catalogue class (``pipeline/catalogue.yaml``: sofa, armchair, chair,
    dining_table, coffee_table, desk, bed, bookshelf, tv_stand, plant,
    floor_lamp, rug, side_table, wardrobe, nightstand, dresser, bench,
    office_chair, ...) or one of its aliases (``couch``, ``bookcase``, ...).
    Case, spaces and hyphens do not matter: ``Coffee table`` is
    ``coffee_table``. Any other name is a *custom class* and then ``size`` is
    required.
``id``
    The item's name, for constraints and for ``scene.json``. Only for an
    entry of count 1. Without it, a class that occurs once gets its class
    name as id (``sofa``), and a class that occurs several times gets
    numbered ids in list order (``chair-1``, ``chair-2``, ...). Ids are
    unique, start with a letter or digit and hold letters, digits, ``_``,
    ``-`` and ``.``; an id may not be the class name of other items.
``count``
    How many of this entry, a positive integer (default 1, at most
    :data:`MAX_ITEMS` items in the whole list).
``size``
    ``[width, depth, height]``: three positive lengths; a plain number is
    metres, a string may carry a unit (``"90 cm"``, ``900mm``, ``3ft``,
    ``35in``). Default: the catalogue's.
``color``
    ``"#rrggbb"`` or ``"#rgb"`` (quoted), a CSS colour name (``navy``), or
    ``[r, g, b]``: in 0..1 when every value is at most 1, else in 0..255.
    Default: the catalogue's; none (the renderer's choice) for a custom
    class.
``mesh``
    A mesh file (.glb, .gltf, .obj, .ply, .stl, .off) to draw instead of the
    built-in shape, relative to the list's folder, which it may not leave.
``mesh_front``, ``mesh_up``
    Which of the mesh file's axes is the item's front and which its up:
    ``+x``, ``-x``, ``+y``, ``-y``, ``+z`` or ``-z`` (only with ``mesh``; the
    two may not be parallel). Defaults: glTF's own axes for ``.glb`` and
    ``.gltf`` (front ``+z``, up ``+y``), else front ``+y``, up ``+z``. A
    mesh exported with y up and its front along +x says
    ``{mesh: chair.obj, mesh_front: +x, mesh_up: +y}``.
``against_wall``
    ``true`` to put the item's back against a wall. Default: the
    catalogue's (false for a custom class). The catalogue's default gives
    way where it keeps the list's own constraints from being met (the
    report says so); what the list says never does.
``priority``
    A number (default 0): the entry's importance when not everything fits
    on the floor. Higher goes first; entries of equal priority count in
    list order. Extra copies of a ``count`` are given up (the last first)
    before the first copy of any entry, so ``{class: chair, count: 6}``
    that does not fit becomes five chairs before another class is dropped.
``near``, ``face``, ``away``
    A reference (or a list of them): shortcuts for a constraint of that type
    with this entry's items as ``subject`` and the reference as ``target``,
    with that type's default parameters.
``at``
    ``[x, y]`` or ``[x, y, yaw_deg]`` in the floor frame (metres; degrees
    counter-clockwise, 0 = front faces +y): pins the item, shortcut for an
    ``at`` constraint. Only for an entry of count 1.
``on``
    What the entry's items rest on: a reference (or a list of them) to
    furniture in the list, or ``floor``: "put N objects of class C on
    surface S", e.g. ``{class: book, count: 100, on: bookshelf}``. Small
    classes (catalogue ``small: true``: book, plate, cup, ...) without ``on``
    go wherever the semantic database and the run's scenario send them.
    Items that are small or ``on`` furniture are placed by CAPS on the
    surfaces of the placed furniture, not by the floor solver; ``on`` may
    not name such an item (objects pile on each other by themselves).

References
----------
A reference names an item id (``tv``, ``chair-2``) or a class
(``chair``, or an alias like ``couch``), which means every item of that
class. An id is looked up first. A reference field takes one reference or
a list of them.

Constraints
-----------
Every constraint has ``type`` plus the fields of its type. The soft ones
(``distance``, ``near``, ``away``, ``face``, ``heat_point``, ``focal_point``,
``traffic_lane``, ``symmetry``, ``visual_balance``) take an optional
``weight`` (a positive number, default 1: how much the solver cares; it
multiplies the constraint's share of the layout's energy, where walls weigh
20 and overlaps 150, and strengthens its projection); the rules (walls,
pins, stacks and groups) take none.
Lengths take units like sizes do; angles are degrees. The types known are
listed by :func:`describe_constraint_types` (the registry
:data:`CONSTRAINT_TYPES`; :func:`register_constraint_type` adds one):

``distance``: ``a``, ``b``, ``min``, ``max``
    Footprints of ``a`` and ``b`` between ``min`` and ``max`` metres apart
    (at least one of the two; ``min <= max``).
``near``: ``subject``, ``target``, ``max`` (default 1.0)
    ``subject`` within ``max`` metres of ``target``.
``away``: ``subject``, ``target``, ``min`` (default 1.5)
    ``subject`` at least ``min`` metres from ``target``.
``face``: ``subject``, ``target``, ``tolerance`` (degrees, default 15)
    ``subject``'s front turned towards ``target``.
``against_wall``: ``subject``, ``gap`` (default 0.05)
    ``subject``'s back within ``gap`` metres of a wall; this also sets the
    items' ``against_wall`` (an item that says ``against_wall: false`` is a
    contradiction, refused).
``at``: ``subject`` (one item), ``xy`` ``[x, y]``, ``yaw`` (degrees, optional)
    Pins the item at a floor position and, if given, a yaw.

Parsed values
-------------
:class:`FurnitureList` holds one :class:`FurnitureItem` per instance
(counts expanded), sizes in metres, colours as 0..1 floats, meshes as
absolute paths, and one :class:`ConstraintSpec` per constraint whose
references are resolved to tuples of item ids and whose parameters are in
SI units with the unit in the key (``min_m``, ``tolerance_rad``).

Every mistake raises :class:`pipeline.errors.FurnitureListError` whose
message names the file, the 1-based line and the field, for example
``living.yaml, line 7, items[2].size: must be 3 positive lengths in metres
(width, depth, height), got [1.2, -0.5, 0.4]``. The file is read with
``yaml.SafeLoader`` (no Python objects are ever built), duplicate keys are
refused, and unknown keys are named with the nearest valid key.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
import os
import re
import types
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from pipeline.errors import FurnitureListError
from pipeline.scene import MESH_AXES  # values of `mesh_front` and `mesh_up`

__all__ = [
    "FurnitureItem",
    "ConstraintSpec",
    "FurnitureList",
    "FrozenDict",
    "CatalogueEntry",
    "RefField",
    "ParamField",
    "ConstraintType",
    "CONSTRAINT_TYPES",
    "PARAM_KINDS",
    "register_constraint_type",
    "describe_constraint_types",
    "load_catalogue",
    "load_furniture_list",
    "parse_furniture_list",
    "parse_color",
    "normalize_class",
    "CSS_COLORS",
    "MAX_ITEMS",
    "MAX_SIZE_M",
    "MAX_FILE_BYTES",
    "MESH_SUFFIXES",
    "MESH_AXES",
    "CATALOGUE_PATH",
]

SCHEMA_VERSIONS = (1,)
MAX_ITEMS = 1000
"""Most items (counts expanded) one list may hold."""
MAX_SIZE_M = 10.0
"""Largest width, depth or height accepted, metres (larger means a unit slip)."""
MAX_FILE_BYTES = 1 << 20
"""Largest furniture list file read, bytes."""
MAX_NODES = 200_000
"""Most YAML values examined in one document (guards against alias bombs)."""
MAX_LENGTH_M = 1000.0
"""Largest distance or coordinate accepted in a constraint, metres."""
MESH_SUFFIXES = (".glb", ".gltf", ".obj", ".ply", ".stl", ".off")
CATALOGUE_PATH = Path(__file__).resolve().with_name("catalogue.yaml")

_ID_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.\-]{0,63}$")
_CLASS_RE = re.compile(r"^[a-z][a-z0-9_]{0,63}$")
_HEX_RE = re.compile(r"^#?([0-9a-fA-F]{3}|[0-9a-fA-F]{6})$")
_NUMBER_RE = re.compile(r"^\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*([A-Za-z]*)\s*$")
_UNITS_M = {"": 1.0, "m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "ft": 0.3048}
_YAML_STR = "tag:yaml.org,2002:str"
_YAML_INT = "tag:yaml.org,2002:int"
_YAML_FLOAT = "tag:yaml.org,2002:float"
_YAML_BOOL = "tag:yaml.org,2002:bool"
_YAML_NULL = "tag:yaml.org,2002:null"
_SAFE_TAGS = frozenset(
    "tag:yaml.org,2002:" + t
    for t in ("str", "int", "float", "bool", "null", "seq", "map", "merge", "timestamp", "binary", "set", "omap", "pairs")
)


# --- data -------------------------------------------------------------------


class FrozenDict(dict):
    """A read-only dict: hashable (when its values are), picklable, JSON-able as a dict.

    >>> d = FrozenDict(a=1)
    >>> d["a"] = 2
    Traceback (most recent call last):
    ...
    TypeError: FrozenDict is read-only
    """

    def _refuse(self, *args, **kwargs):
        raise TypeError("FrozenDict is read-only")

    __setitem__ = __delitem__ = clear = pop = popitem = setdefault = update = _refuse  # type: ignore[assignment]
    __ior__ = _refuse  # type: ignore[assignment]

    def __hash__(self):  # type: ignore[override]
        return hash(frozenset(self.items()))

    def __reduce__(self):
        return (FrozenDict, (dict(self),))

    def __repr__(self):
        return f"FrozenDict({dict.__repr__(self)})"


@dataclass(frozen=True)
class FurnitureItem:
    """One object to place (an entry with ``count: n`` gives n of these).

    Attributes
    ----------
    id : str
        Unique within the list (``"sofa"``, ``"armchair-2"``, or the user's).
    cls : str
        Canonical class name (catalogue name, or the custom class's name).
    size_m : (float, float, float)
        ``(width, depth, height)`` in metres; width along the object's x.
    color_rgb : (float, float, float) or None
        sRGB in 0..1; None leaves it to the renderer.
    mesh : str or None
        Absolute path of a user mesh, None for the built-in shape.
    mesh_front, mesh_up : str or None
        The mesh file's axes (``"+x"`` ... ``"-z"``) that are the item's
        front and up, as the list declared them; None for the file type's
        default (see ``mesh_front`` above).
    against_wall : bool
        Whether the item's back goes against a wall.
    large, surface, floor_covering : bool
        Catalogue semantics: a big piece placed first; a top that holds small
        objects; lies flat on the floor so others may stand on it (a rug).
    min_clearance_front_m : float
        Free floor wanted in front of the item, metres.
    min_clearance_back_m : float
        Free floor wanted behind the item, metres (a dining chair's room to be pulled out).
    custom : bool
        True for a class that is not in the catalogue.
    small : bool
        A small object (book, plate, ...): placed on surfaces by CAPS, not by
        the floor-level solver.
    on : tuple of str, or None
        What the item rests on (the ``on:`` key): item ids (any of their
        surfaces), ``("floor",)``, or None (small objects: wherever the
        semantic database and the scenario send them; furniture: the floor).
    where : str
        ``"file, line N, items[i]"``: where the entry is, for messages.
    priority : float
        The entry's ``priority:`` (importance when not everything fits).
    entry, copy : int
        The entry's index in ``items`` and this item's 0-based copy within its ``count``.
    wall_from_list : bool
        Whether ``against_wall`` is the list's word (its key or an ``against_wall``
        constraint) rather than the catalogue's default.
    """

    id: str
    cls: str
    size_m: tuple[float, float, float]
    color_rgb: tuple[float, float, float] | None
    mesh: str | None
    against_wall: bool
    large: bool = False
    surface: bool = False
    floor_covering: bool = False
    min_clearance_front_m: float = 0.0
    min_clearance_back_m: float = 0.0
    custom: bool = False
    small: bool = False
    on: tuple[str, ...] | None = None
    where: str = field(default="", compare=False)
    mesh_front: str | None = None
    mesh_up: str | None = None
    priority: float = 0.0
    entry: int = field(default=0, compare=False)
    copy: int = field(default=0, compare=False)
    wall_from_list: bool = field(default=False, compare=False)

    @property
    def on_surface(self) -> bool:
        """Whether CAPS places it (a small object, or anything put ``on`` another item), not the floor solver."""
        return self.small or (self.on is not None and self.on != ("floor",))


@dataclass(frozen=True)
class ConstraintSpec:
    """One constraint between items, validated and resolved.

    Attributes
    ----------
    type : str
        A key of :data:`CONSTRAINT_TYPES` (``"distance"``, ``"face"``, ...).
    refs : Mapping[str, tuple[str, ...]]
        Each reference field of the type (``"subject"``, ``"a"``, ...) mapped
        to the ids of the items it names, in list order. Read-only.
    params : Mapping[str, Any]
        Parameters in SI units, the unit in the key (``"min_m"``,
        ``"tolerance_rad"``, ``"xy_m"``), defaults filled in, always with
        ``"weight"``. Read-only.
    where : str
        ``"file, line N, constraints[i]"`` (or the item shortcut's place).
    """

    type: str
    refs: Mapping[str, tuple[str, ...]]
    params: Mapping[str, Any]
    where: str = field(default="", compare=False)

    def __post_init__(self):
        object.__setattr__(self, "refs", FrozenDict({str(k): tuple(v) for k, v in self.refs.items()}))
        object.__setattr__(self, "params", FrozenDict(self.params))


@dataclass(frozen=True)
class FurnitureList:
    """A parsed furniture list.

    Attributes
    ----------
    items : tuple of FurnitureItem
        One per instance, in list order.
    constraints : tuple of ConstraintSpec
        Item shortcuts first (in item order), then the ``constraints`` list.
    source : str
        The file path, or the ``source`` name given to the parser.
    semantics : dict or None
        The ``semantics:`` section (``classes:``, ``scenarios:``), validated
        against the shipped semantic database, as plain Python values.
    """

    items: tuple[FurnitureItem, ...]
    constraints: tuple[ConstraintSpec, ...]
    source: str
    semantics: Mapping[str, Any] | None = field(default=None, hash=False)

    @property
    def ids(self) -> tuple[str, ...]:
        """The item ids in list order."""
        return tuple(it.id for it in self.items)

    def item(self, item_id: str) -> FurnitureItem:
        """The item with id ``item_id``; KeyError names the ids there are."""
        for it in self.items:
            if it.id == item_id:
                return it
        raise KeyError(f"no item `{item_id}` in {self.source}; ids are {', '.join(self.ids)}")


@dataclass(frozen=True)
class CatalogueEntry:
    """A built-in furniture class with its defaults.

    Attributes
    ----------
    cls : str
        The class name (``"sofa"``).
    size_m : (float, float, float)
        Default ``(width, depth, height)`` in metres.
    color_rgb : (float, float, float)
        Default colour, 0..1.
    against_wall : bool
        Default for items of this class.
    large, surface, floor_covering, small : bool
        See :class:`FurnitureItem`.
    min_clearance_front_m, min_clearance_back_m : float
        Free floor wanted in front and behind, metres.
    aliases : tuple of str
        Other names that mean this class.
    description : str
        One line for people.
    """

    cls: str
    size_m: tuple[float, float, float]
    color_rgb: tuple[float, float, float]
    against_wall: bool
    large: bool = False
    surface: bool = False
    floor_covering: bool = False
    min_clearance_front_m: float = 0.0
    min_clearance_back_m: float = 0.0
    aliases: tuple[str, ...] = ()
    small: bool = False
    description: str = ""


# --- the node walker ----------------------------------------------------------


class _Doc:
    """Validation context of one YAML document: its source name and a node budget."""

    def __init__(self, source: str):
        self.source = source
        self.budget = MAX_NODES
        self.constructor = yaml.constructor.SafeConstructor()
        self._flat: dict[int, tuple[Node, list[tuple[Node, Node]]]] = {}

    def where(self, node: Node | None, path: str = "") -> str:
        parts = [self.source]
        if node is not None:
            parts.append(f"line {node.start_mark.line + 1}")
        if path:
            parts.append(path)
        return ", ".join(parts)

    def error(self, node: Node | None, path: str, msg: str) -> FurnitureListError:
        return FurnitureListError(f"{self.where(node, path)}: {msg}")

    def tick(self, node: Node, path: str = "") -> None:
        """Count one value against the budget and refuse tags outside YAML's safe set."""
        if node.tag not in _SAFE_TAGS:
            raise self.error(
                node, path, f"the YAML tag `{node.tag}` is not allowed; a furniture list holds plain values only "
                "(remove the `!`-tag)"
            )
        self.budget -= 1
        if self.budget < 0:
            raise self.error(
                node, "", f"the document holds more than {MAX_NODES} values (through YAML aliases?); "
                "write the list out plainly"
            )

    def value(self, node: Node, path: str) -> Any:
        """Build the plain Python value of ``node`` (safe types only)."""
        self.tick(node)
        try:
            return self.constructor.construct_object(node, deep=True)
        except (yaml.YAMLError, ValueError, TypeError, OverflowError) as e:
            raise self.error(node, path, f"cannot read {self.show(node)} as YAML {node.tag.rsplit(':', 1)[-1]} ({e})") from None

    def show(self, node: Node, limit: int = 80) -> str:
        """A short text of what ``node`` holds, for messages (never expands more than ``limit`` characters)."""
        parts: list[str] = []
        size = 0

        def put(text: str) -> bool:
            nonlocal size
            parts.append(text)
            size += len(text)
            return size <= limit

        def walk(n: Node) -> bool:
            if isinstance(n, ScalarNode):
                if n.tag == _YAML_STR:
                    return put(repr(n.value))
                return put("null" if n.tag == _YAML_NULL else n.value)
            if isinstance(n, SequenceNode):
                put("[")
                for i, sub in enumerate(n.value):
                    if (i and not put(", ")) or not walk(sub):
                        return False
                return put("]")
            put("{")
            for i, (k, v) in enumerate(n.value):
                if (i and not put(", ")) or not walk(k) or not put(": ") or not walk(v):
                    return False
            return put("}")

        text = "".join(parts) if walk(node) else "".join(parts)[: limit - 3] + "..."
        return text

    def mapping(self, node: Node, path: str, allowed: Sequence[str], what: str) -> dict[str, tuple[Node, Node]]:
        """Check ``node`` is a mapping of known string keys; return ``{key: (key_node, value_node)}``."""
        self.tick(node, path)
        if not isinstance(node, MappingNode) or node.tag != "tag:yaml.org,2002:map":
            raise self.error(node, path, f"must be {what}, got {self.show(node)}")
        out: dict[str, tuple[Node, Node]] = {}
        for key_node, value_node in self.pairs(node, path):
            self.tick(key_node)
            # YAML 1.1 reads a bare `on:` as the boolean true; as a key it is the word
            named = isinstance(key_node, ScalarNode) and (
                key_node.tag == _YAML_STR or (key_node.tag == _YAML_BOOL and key_node.value in allowed)
            )
            if not named:
                raise self.error(key_node, path, f"keys must be names, got {self.show(key_node)}")
            key = key_node.value
            sub = f"{path}.{key}" if path else key
            if key in out:
                raise self.error(
                    key_node, sub,
                    f"duplicate key `{key}` (first on line {out[key][0].start_mark.line + 1}); keep one",
                )
            if key not in allowed:
                near = difflib.get_close_matches(key, allowed, n=1, cutoff=0.5)
                hint = f"did you mean `{near[0]}`?" if near else "valid keys are " + ", ".join(f"`{k}`" for k in allowed)
                raise self.error(key_node, sub, f"unknown key `{key}`; {hint}")
            out[key] = (key_node, value_node)
        return out

    def pairs(self, node: MappingNode, path: str, depth: int = 0) -> list[tuple[Node, Node]]:
        """The (key, value) node pairs of ``node`` with YAML merge keys (``<<``) applied.

        Written here rather than using PyYAML's ``flatten_mapping``, which
        copies merged pairs without removing repeats, so nested merges grow
        exponentially. Each mapping is flattened once (memoised).
        """
        memo = self._flat.get(id(node))
        if memo is not None:
            return memo[1]
        if depth > 64:
            raise self.error(node, path, "YAML merges (`<<`) nested too deeply")
        explicit: list[tuple[Node, Node]] = []
        merged: dict[Any, tuple[Node, Node]] = {}
        for key_node, value_node in node.value:
            self.tick(key_node, path)
            if key_node.tag != "tag:yaml.org,2002:merge":
                explicit.append((key_node, value_node))
                continue
            if isinstance(value_node, MappingNode):
                sources = [value_node]
            elif isinstance(value_node, SequenceNode) and all(isinstance(v, MappingNode) for v in value_node.value):
                sources = list(value_node.value)
            else:
                raise self.error(key_node, path, "a YAML merge (`<<`) takes a mapping or a list of mappings")
            for src in sources:  # the first source wins, as YAML says
                for k, v in self.pairs(src, path, depth + 1):
                    merged.setdefault(k.value if isinstance(k, ScalarNode) else id(k), (k, v))
        own = {k.value for k, _ in explicit if isinstance(k, ScalarNode)}
        result = [p for key, p in merged.items() if key not in own] + explicit
        self._flat[id(node)] = (node, result)
        return result

    def sequence(self, node: Node, path: str, what: str) -> list[Node]:
        self.tick(node, path)
        if not isinstance(node, SequenceNode) or node.tag != "tag:yaml.org,2002:seq":
            raise self.error(node, path, f"must be {what}, got {self.show(node)}")
        return list(node.value)


def _sub(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _number(doc: _Doc, node: Node, path: str, *, units: bool) -> tuple[float, str] | None:
    """The number in ``node`` (and the unit it was written with), or None if it is none."""
    doc.tick(node, path)
    if not isinstance(node, ScalarNode):
        return None
    if node.tag in (_YAML_INT, _YAML_FLOAT):
        v = doc.value(node, path)
        try:
            return float(v), ""
        except OverflowError:
            return math.inf, ""
    if node.tag == _YAML_STR:
        m = _NUMBER_RE.match(node.value)
        if m is None:
            return None
        unit = m.group(2).lower()
        if unit and (not units or unit not in _UNITS_M):
            return None
        if not unit and node.style is not None:
            return None  # a quoted "1.5" is text
        return float(m.group(1)), unit
    return None


def _length(doc: _Doc, node: Node, path: str) -> float | None:
    got = _number(doc, node, path, units=True)
    if got is None:
        return None
    v, unit = got
    return v * _UNITS_M[unit]


def _bool(doc: _Doc, node: Node, path: str) -> bool:
    doc.tick(node, path)
    if isinstance(node, ScalarNode) and node.tag == _YAML_BOOL:
        return bool(doc.value(node, path))
    raise doc.error(node, path, f"must be true or false, got {doc.show(node)}")


def _string(doc: _Doc, node: Node, path: str, what: str = "a name") -> str:
    doc.tick(node, path)
    if isinstance(node, ScalarNode) and node.tag == _YAML_STR and node.value.strip():
        return node.value.strip()
    raise doc.error(node, path, f"must be {what}, got {doc.show(node)}")


# --- parameter kinds and the constraint registry ------------------------------


def _kind_length(doc: _Doc, node: Node, path: str) -> float:
    v = _length(doc, node, path)
    if v is None or not math.isfinite(v) or v < 0 or v > MAX_LENGTH_M:
        raise doc.error(
            node, path, f"must be a length in metres from 0 to {MAX_LENGTH_M:g} (or with a unit: \"40 cm\"), "
            f"got {doc.show(node)}"
        )
    return v


def _kind_angle(doc: _Doc, node: Node, path: str) -> float:
    got = _number(doc, node, path, units=False)
    if got is None or not math.isfinite(got[0]):
        raise doc.error(node, path, f"must be an angle in degrees, got {doc.show(node)}")
    return math.radians(got[0])


def _kind_positive(doc: _Doc, node: Node, path: str) -> float:
    got = _number(doc, node, path, units=False)
    if got is None or not math.isfinite(got[0]) or got[0] <= 0:
        raise doc.error(node, path, f"must be a positive number, got {doc.show(node)}")
    return got[0]


def _kind_xy(doc: _Doc, node: Node, path: str) -> tuple[float, float]:
    vals = None
    if isinstance(node, SequenceNode) and len(node.value) == 2:
        vals = [_length_signed(doc, n, path) for n in node.value]
    if vals is None or any(v is None for v in vals):
        raise doc.error(node, path, f"must be [x, y] in metres on the floor, got {doc.show(node)}")
    return (vals[0], vals[1])


def _length_signed(doc: _Doc, node: Node, path: str) -> float | None:
    v = _length(doc, node, path)
    if v is None or not math.isfinite(v) or abs(v) > MAX_LENGTH_M:
        return None
    return v


_SIDES = {"left": 1, "right": -1, "either": 0}


def _kind_side(doc: _Doc, node: Node, path: str) -> int:
    name = _string(doc, node, path, what="left, right or either")
    if name.lower() not in _SIDES:
        raise doc.error(node, path, f"must be left, right or either, got {doc.show(node)}")
    return _SIDES[name.lower()]


PARAM_KINDS: dict[str, tuple[str, Callable[[_Doc, Node, str], Any]]] = {
    "length": ("_m", _kind_length),
    "angle": ("_rad", _kind_angle),
    "positive": ("", _kind_positive),
    "xy": ("_m", _kind_xy),
    "bool": ("", lambda doc, node, path: _bool(doc, node, path)),
    "side": ("", _kind_side),
}
"""Parameter kinds: ``kind -> (suffix added to the params key, parser)``.

A parser takes ``(doc, node, path)`` and returns the value in SI units or
raises through ``doc.error``.
"""


@dataclass(frozen=True)
class RefField:
    """A constraint field that names items (an id, a class, or a list of them).

    ``single`` requires the reference to name exactly one item.
    """

    name: str
    required: bool = True
    single: bool = False
    doc: str = ""


@dataclass(frozen=True)
class ParamField:
    """A constraint parameter: YAML key ``name`` of kind ``kind`` (a key of :data:`PARAM_KINDS`).

    The parsed value is stored under ``name`` plus the kind's unit suffix
    (``min`` -> ``min_m``); ``default`` is in the YAML's units (metres,
    degrees) and None means "absent unless given".
    """

    name: str
    kind: str
    required: bool = False
    default: Any = None
    doc: str = ""

    @property
    def key(self) -> str:
        return self.name + PARAM_KINDS[self.kind][0]


@dataclass(frozen=True)
class ConstraintType:
    """The field schema of one constraint type.

    Attributes
    ----------
    name : str
        The ``type`` value.
    refs : tuple of RefField
    params : tuple of ParamField
        ``weight`` is added to every type; do not list it.
    check : callable or None
        ``check(params) -> str | None``: a cross-field rule; returns the
        message of what is wrong (with the fix), or None.
    distinct : tuple of (str, str)
        Pairs of ref fields that may not both name the same single item.
    doc : str
        One line for the reference.
    weighted : bool
        Whether it takes ``weight`` (soft constraints do; rules the layout
        always keeps, such as walls, pins and groups, do not).
    """

    name: str
    refs: tuple[RefField, ...]
    params: tuple[ParamField, ...] = ()
    check: Callable[[Mapping[str, Any]], str | None] | None = None
    distinct: tuple[tuple[str, str], ...] = ()
    doc: str = ""
    weighted: bool = True

    @property
    def fields(self) -> tuple[str, ...]:
        """Every YAML key a constraint of this type may hold."""
        return ("type",) + tuple(r.name for r in self.refs) + tuple(p.name for p in self.all_params)

    @property
    def all_params(self) -> tuple[ParamField, ...]:
        """Its parameters, with ``weight`` for a weighted type."""
        return self.params + ((_WEIGHT,) if self.weighted else ())


CONSTRAINT_TYPES: dict[str, ConstraintType] = {}
"""The registry of constraint types, by name."""

_WEIGHT = ParamField("weight", "positive", default=1.0, doc="how much the solver cares (default 1)")


def register_constraint_type(ctype: ConstraintType, *, replace: bool = False) -> ConstraintType:
    """Add ``ctype`` to :data:`CONSTRAINT_TYPES` (a later constraint type plugs in here).

    Raises ValueError if the name is taken (unless ``replace``), or if a
    field name repeats or a parameter kind is unknown.

    >>> register_constraint_type(CONSTRAINT_TYPES["near"])
    Traceback (most recent call last):
    ...
    ValueError: constraint type `near` is already registered; pass replace=True to redefine it
    """
    if ctype.name in CONSTRAINT_TYPES and not replace:
        raise ValueError(f"constraint type `{ctype.name}` is already registered; pass replace=True to redefine it")
    names = [r.name for r in ctype.refs] + [p.name for p in ctype.params]
    dup = sorted({n for n in names if names.count(n) > 1} | ({"type", "weight"} & set(names)))
    if dup:
        raise ValueError(f"constraint type `{ctype.name}` repeats or reuses the field(s) {dup}")
    for p in ctype.params:
        if p.kind not in PARAM_KINDS:
            raise ValueError(f"parameter `{p.name}` of `{ctype.name}` has unknown kind `{p.kind}`; kinds: {sorted(PARAM_KINDS)}")
    for a, b in ctype.distinct:
        if a not in names or b not in names:
            raise ValueError(f"`distinct` of `{ctype.name}` names a field it does not have: ({a}, {b})")
    CONSTRAINT_TYPES[ctype.name] = ctype
    return ctype


def _check_min_max(params: Mapping[str, Any]) -> str | None:
    lo, hi = params.get("min_m"), params.get("max_m")
    if lo is None and hi is None:
        return "give `min`, `max` or both (metres between the two footprints)"
    if lo is not None and hi is not None and lo > hi:
        return f"`min` ({lo:g} m) is more than `max` ({hi:g} m); swap them"
    return None


register_constraint_type(ConstraintType(
    "distance",
    refs=(RefField("a"), RefField("b")),
    params=(ParamField("min", "length", doc="least gap, metres"), ParamField("max", "length", doc="largest gap, metres")),
    check=_check_min_max,
    distinct=(("a", "b"),),
    doc="the footprints of `a` and `b` between `min` and `max` metres apart",
))
register_constraint_type(ConstraintType(
    "near",
    refs=(RefField("subject"), RefField("target")),
    params=(ParamField("max", "length", default=1.0, doc="largest gap, metres (default 1)"),),
    distinct=(("subject", "target"),),
    doc="`subject` within `max` metres of `target`",
))
register_constraint_type(ConstraintType(
    "away",
    refs=(RefField("subject"), RefField("target")),
    params=(ParamField("min", "length", default=1.5, doc="least gap, metres (default 1.5)"),),
    distinct=(("subject", "target"),),
    doc="`subject` at least `min` metres from `target`",
))
register_constraint_type(ConstraintType(
    "face",
    refs=(RefField("subject"), RefField("target")),
    params=(ParamField("tolerance", "angle", default=15.0, doc="allowed error, degrees (default 15)"),),
    distinct=(("subject", "target"),),
    doc="`subject`'s front turned towards `target`",
))
register_constraint_type(ConstraintType(
    "against_wall",
    refs=(RefField("subject"),),
    params=(ParamField("gap", "length", default=0.05, doc="largest gap to the wall, metres (default 0.05)"),),
    doc="`subject`'s back within `gap` metres of a wall",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "at",
    refs=(RefField("subject", single=True),),
    params=(ParamField("xy", "xy", required=True, doc="[x, y] on the floor, metres"),
            ParamField("yaw", "angle", doc="degrees counter-clockwise, 0 = front faces +y (optional)")),
    doc="pins `subject` at `xy` (and `yaw`, if given)",
    weighted=False,
))

# --- the layout solver's further constraint types and group forms (issue 5) ---


def _check_wall_distance(params: Mapping[str, Any]) -> str | None:
    if params.get("min_m", 0.0) > params["max_m"]:
        return f"`min` ({params['min_m']} m) is more than `max` ({params['max_m']} m); swap them"
    return None


register_constraint_type(ConstraintType(
    "heat_point",
    refs=(RefField("subject"), RefField("relative_to", required=False, single=True)),
    params=(ParamField("xy", "xy", required=True, doc="[x, y] target of the centre of mass, metres"),),
    doc="the centre of mass of `subject` at `xy` (floor frame, or an offset in `relative_to`'s frame)",
))
register_constraint_type(ConstraintType(
    "focal_point",
    refs=(RefField("subject"), RefField("focus", single=True)),
    params=(ParamField("distance", "length", required=True, doc="distance of the centres from the focus, metres"),
            ParamField("tolerance", "length", default=0.1, doc="allowed error, metres (default 0.1)"),
            ParamField("face", "bool", default=True, doc="also turn to face the focus (default true)")),
    distinct=(("subject", "focus"),),
    doc="`subject` gathers at `distance` around `focus` (which stays put) and faces it",
))
register_constraint_type(ConstraintType(
    "traffic_lane",
    refs=(RefField("subject"), RefField("origin", single=True)),
    params=(ParamField("vector", "xy", required=True, doc="[x, y] of the lane in `origin`'s frame (y = its front), metres"),
            ParamField("width", "length", default=1.0, doc="width of the free lane, metres (default 1)"),
            ParamField("side", "side", default="either",
                       doc="left or right: `subject` in the lane leaves it by that side (looking along it "
                           "from `origin`), crossing it if need be; either (default): by the nearer side")),
    distinct=(("subject", "origin"),),
    doc="`subject` keeps out of a lane of `width` along `vector` from `origin`",
))
register_constraint_type(ConstraintType(
    "symmetry",
    refs=(RefField("subject"), RefField("focus", single=True)),
    distinct=(("subject", "focus"),),
    doc="the centre of mass of `subject` on the axis straight in front of `focus`",
))
register_constraint_type(ConstraintType(
    "visual_balance",
    refs=(),
    doc="the area-weighted centre of all furniture near the centre of the floor",
))
register_constraint_type(ConstraintType(
    "parallel_to_wall",
    refs=(RefField("subject"),),
    doc="`subject`'s sides parallel to the nearest wall, its back or a side to it (never its front)",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "wall_distance",
    refs=(RefField("subject"),),
    params=(ParamField("min", "length", default=0.0, doc="least gap of the back to a wall, metres (default 0)"),
            ParamField("max", "length", required=True, doc="largest gap, metres")),
    check=_check_wall_distance,
    doc="`subject`'s back between `min` and `max` metres from a wall, facing away from it",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "stack",
    refs=(RefField("subject", single=True), RefField("target", single=True)),
    distinct=(("subject", "target"),),
    doc="`subject` stands on top of `target` (same floor position)",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "row",
    refs=(RefField("subject"),),
    params=(ParamField("gap", "length", default=0.05, doc="gap between neighbours, metres (default 0.05)"),
            ParamField("rigid", "bool", default=False,
                       doc="a rigid row instead of members sliding along it: side by side, `gap` between them, "
                           "backs on one line")),
    doc="group: `subject` in a row (a line segment), in list order",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "arc",
    refs=(RefField("subject"),),
    params=(ParamField("radius", "length", required=True, doc="radius of the arc, metres"),
            ParamField("gap", "length", default=0.05, doc="gap between neighbours, metres (default 0.05)")),
    doc="group: `subject` along a circular arc, in list order, bulging away from its centre",
    weighted=False,
))
register_constraint_type(ConstraintType(
    "around",
    refs=(RefField("subject"), RefField("target", single=True)),
    params=(ParamField("gap", "length", default=0.1, doc="gap to the target's sides, metres (default 0.1)"),),
    distinct=(("subject", "target"),),
    doc="rigid group: `subject` evenly around `target`, facing it (chairs round a table)",
    weighted=False,
))


def describe_constraint_types() -> str:
    """A Markdown reference of the registered constraint types, for the README.

    >>> "`distance`" in describe_constraint_types()
    True
    """
    lines = []
    for ct in CONSTRAINT_TYPES.values():
        lines.append(f"- `{ct.name}`: {ct.doc}.")
        for r in ct.refs:
            req = "required" if r.required else "optional"
            one = ", exactly one item" if r.single else ""
            lines.append(f"  - `{r.name}` (reference, {req}{one}){': ' + r.doc if r.doc else ''}")
        for p in ct.all_params:
            req = "required" if p.required else "optional"
            lines.append(f"  - `{p.name}` ({p.kind}, {req}){': ' + p.doc if p.doc else ''}")
    return "\n".join(lines)


# --- colours ------------------------------------------------------------------

# CSS Color Module Level 4 named colours.
_CSS_HEX = """
aliceblue f0f8ff antiquewhite faebd7 aqua 00ffff aquamarine 7fffd4 azure f0ffff beige f5f5dc
bisque ffe4c4 black 000000 blanchedalmond ffebcd blue 0000ff blueviolet 8a2be2 brown a52a2a
burlywood deb887 cadetblue 5f9ea0 chartreuse 7fff00 chocolate d2691e coral ff7f50
cornflowerblue 6495ed cornsilk fff8dc crimson dc143c cyan 00ffff darkblue 00008b darkcyan 008b8b
darkgoldenrod b8860b darkgray a9a9a9 darkgreen 006400 darkgrey a9a9a9 darkkhaki bdb76b
darkmagenta 8b008b darkolivegreen 556b2f darkorange ff8c00 darkorchid 9932cc darkred 8b0000
darksalmon e9967a darkseagreen 8fbc8f darkslateblue 483d8b darkslategray 2f4f4f
darkslategrey 2f4f4f darkturquoise 00ced1 darkviolet 9400d3 deeppink ff1493 deepskyblue 00bfff
dimgray 696969 dimgrey 696969 dodgerblue 1e90ff firebrick b22222 floralwhite fffaf0
forestgreen 228b22 fuchsia ff00ff gainsboro dcdcdc ghostwhite f8f8ff gold ffd700 goldenrod daa520
gray 808080 grey 808080 green 008000 greenyellow adff2f honeydew f0fff0 hotpink ff69b4
indianred cd5c5c indigo 4b0082 ivory fffff0 khaki f0e68c lavender e6e6fa lavenderblush fff0f5
lawngreen 7cfc00 lemonchiffon fffacd lightblue add8e6 lightcoral f08080 lightcyan e0ffff
lightgoldenrodyellow fafad2 lightgray d3d3d3 lightgreen 90ee90 lightgrey d3d3d3 lightpink ffb6c1
lightsalmon ffa07a lightseagreen 20b2aa lightskyblue 87cefa lightslategray 778899
lightslategrey 778899 lightsteelblue b0c4de lightyellow ffffe0 lime 00ff00 limegreen 32cd32
linen faf0e6 magenta ff00ff maroon 800000 mediumaquamarine 66cdaa mediumblue 0000cd
mediumorchid ba55d3 mediumpurple 9370db mediumseagreen 3cb371 mediumslateblue 7b68ee
mediumspringgreen 00fa9a mediumturquoise 48d1cc mediumvioletred c71585 midnightblue 191970
mintcream f5fffa mistyrose ffe4e1 moccasin ffe4b5 navajowhite ffdead navy 000080 oldlace fdf5e6
olive 808000 olivedrab 6b8e23 orange ffa500 orangered ff4500 orchid da70d6 palegoldenrod eee8aa
palegreen 98fb98 paleturquoise afeeee palevioletred db7093 papayawhip ffefd5 peachpuff ffdab9
peru cd853f pink ffc0cb plum dda0dd powderblue b0e0e6 purple 800080 rebeccapurple 663399
red ff0000 rosybrown bc8f8f royalblue 4169e1 saddlebrown 8b4513 salmon fa8072 sandybrown f4a460
seagreen 2e8b57 seashell fff5ee sienna a0522d silver c0c0c0 skyblue 87ceeb slateblue 6a5acd
slategray 708090 slategrey 708090 snow fffafa springgreen 00ff7f steelblue 4682b4 tan d2b48c
teal 008080 thistle d8bfd8 tomato ff6347 turquoise 40e0d0 violet ee82ee wheat f5deb3
white ffffff whitesmoke f5f5f5 yellow ffff00 yellowgreen 9acd32
""".split()
CSS_COLORS: Mapping[str, str] = types.MappingProxyType(dict(zip(_CSS_HEX[0::2], _CSS_HEX[1::2])))
"""CSS colour names to ``rrggbb`` hex."""


def _hex_rgb(h: str) -> tuple[float, float, float]:
    h = h.lstrip("#")
    if len(h) == 3:
        h = "".join(c * 2 for c in h)
    return tuple(int(h[i : i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore[return-value]


def _color(doc: _Doc, node: Node, path: str) -> tuple[float, float, float]:
    doc.tick(node, path)
    if isinstance(node, ScalarNode) and node.tag == _YAML_NULL:
        raise doc.error(
            node, path, "is empty; a hex colour must be quoted (`color: \"#8a6f5a\"`), "
            "because YAML reads an unquoted # as the start of a comment"
        )
    if isinstance(node, ScalarNode) and node.tag == _YAML_STR:
        text = node.value.strip()
        if _HEX_RE.match(text):
            return _hex_rgb(text)
        name = re.sub(r"[\s_\-]", "", text.lower())
        if name in CSS_COLORS:
            return _hex_rgb(CSS_COLORS[name])
        near = difflib.get_close_matches(name, list(CSS_COLORS), n=1, cutoff=0.6)
        hint = f"did you mean `{near[0]}`? " if near else ""
        raise doc.error(
            node, path, f"`{text}` is not a colour; {hint}give \"#rrggbb\" (quoted), a CSS name like navy, "
            "or [r, g, b]"
        )
    if isinstance(node, SequenceNode) and len(node.value) == 3:
        vals = [_number(doc, n, path, units=False) for n in node.value]
        if all(v is not None and math.isfinite(v[0]) and v[0] >= 0 for v in vals):
            rgb = [v[0] for v in vals]  # type: ignore[index]
            if max(rgb) <= 1.0:
                return tuple(rgb)  # type: ignore[return-value]
            if max(rgb) <= 255.0:
                return tuple(c / 255.0 for c in rgb)  # type: ignore[return-value]
    raise doc.error(
        node, path, f"must be \"#rrggbb\", a CSS colour name, or [r, g, b] in 0..1 or 0..255, got {doc.show(node)}"
    )


def parse_color(value: str | Sequence[float]) -> tuple[float, float, float]:
    """A colour as the list reads it: hex, CSS name, or ``[r, g, b]`` (0..1, or 0..255 if any is above 1).

    Returns
    -------
    (float, float, float)
        In 0..1. Raises :class:`FurnitureListError` if ``value`` is no colour.

    >>> parse_color("navy")
    (0.0, 0.0, 0.5019607843137255)
    >>> parse_color([255, 128, 0])[1]
    0.5019607843137255
    """
    doc = _Doc("<color>")
    try:
        plain = value if isinstance(value, str) else [float(v) for v in value]
    except (TypeError, ValueError):
        raise doc.error(None, "color", f"must be a colour name, \"#rrggbb\" or [r, g, b], got {value!r}") from None
    return _color(doc, yaml.compose(yaml.safe_dump(plain), Loader=yaml.SafeLoader), "color")


# --- size ---------------------------------------------------------------------


def _size(doc: _Doc, node: Node, path: str) -> tuple[float, float, float]:
    vals = None
    if isinstance(node, SequenceNode) and len(node.value) == 3:
        vals = [_length(doc, n, path) for n in node.value]
    if vals is None or any(v is None or not math.isfinite(v) or v <= 0 for v in vals):
        raise doc.error(
            node, path, f"must be 3 positive lengths in metres (width, depth, height), got {doc.show(node)}"
        )
    if max(vals) > MAX_SIZE_M:  # type: ignore[type-var]
        metres = [round(v / 100.0, 4) for v in vals]  # type: ignore[operator]
        raise doc.error(
            node, path, f"{doc.show(node)} is larger than {MAX_SIZE_M:g} m; sizes are in metres "
            f"(if you meant centimetres, write {metres} or add the unit: [200cm, 90cm, 80cm])"
        )
    return tuple(vals)  # type: ignore[return-value]


# --- catalogue ----------------------------------------------------------------

_CATALOGUE_KEYS = (
    "size", "color", "against_wall", "large", "surface", "floor_covering",
    "min_clearance_front", "min_clearance_back", "aliases", "description", "small",
)


def normalize_class(name: str) -> str:
    """``"Coffee table"`` -> ``"coffee_table"``: lower case, spaces and hyphens to ``_``.

    >>> normalize_class(" Coffee-Table ")
    'coffee_table'
    """
    return re.sub(r"[\s\-]+", "_", name.strip().lower())


def _broken_token(text: str, e: yaml.MarkedYAMLError):
    """Where the token that broken YAML ``text`` starts, what is wrong, and the fix: ``(mark, what, fix)``.

    PyYAML marks where it gave up, which for an unclosed quote or bracket is
    the end of the file; the token that broke starts earlier: at the opening
    quote or bracket (the error's context mark), or, when a later quote closed
    an unclosed one, at the start of the first quoted text that runs over a
    line end (a furniture list never needs one).
    """
    what = " ".join(t for t in (e.context, e.problem) if t) or "bad YAML"
    if "'\\t'" in what:
        return e.problem_mark or e.context_mark, what, "indent with spaces, not tabs"
    fix = "check the indentation, the `-` of list entries, and quote text holding `:` or `#`"
    mark = e.problem_mark or e.context_mark
    at_end = e.problem_mark is not None and not text[e.problem_mark.index:].strip()
    if at_end and e.context_mark is not None:
        opener = text[e.context_mark.index:e.context_mark.index + 1]
        closer = {"'": "'", '"': '"', "[": "]", "{": "}"}.get(opener)
        if closer:
            return e.context_mark, f"the {opener} here is never closed ({e.problem})", f"close it with {closer}"
        return e.context_mark, what, fix
    for tok in _tokens_before_error(text):
        if isinstance(tok, yaml.ScalarToken) and tok.style in ("'", '"') and tok.start_mark.line != tok.end_mark.line:
            q = tok.style
            return tok.start_mark, f"the text quoted with {q} here runs on to line {tok.end_mark.line + 1} ({what})", (
                f"close the {q} on this line; {fix}")
    return mark, what, fix


def _tokens_before_error(text: str) -> list:
    """The YAML tokens of ``text`` up to where scanning fails."""
    out = []
    try:
        for tok in yaml.scan(text, Loader=yaml.SafeLoader):
            out.append(tok)
    except yaml.YAMLError:
        pass
    return out


def _compose(text: str, source: str) -> Node | None:
    try:
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as e:
        mark, what, fix = _broken_token(text, e)
        where = f"{source}, line {mark.line + 1}, column {mark.column + 1}" if mark else source
        raise FurnitureListError(f"{where}: YAML syntax error: {what}; {fix}") from None
    except yaml.YAMLError as e:  # ReaderError: bad characters
        raise FurnitureListError(f"{source}: not readable as YAML: {e}") from None
    except RecursionError:
        raise FurnitureListError(f"{source}: YAML nested too deeply; a furniture list is at most a few levels deep") from None


def _parse_catalogue(text: str, source: str) -> dict[str, CatalogueEntry]:
    doc = _Doc(source)
    root = _compose(text, source)
    if root is None:
        raise doc.error(None, "", "the catalogue is empty")
    doc.tick(root)
    if not isinstance(root, MappingNode):
        raise doc.error(root, "", f"must be a mapping of class names to their defaults, got {doc.show(root)}")
    out: dict[str, CatalogueEntry] = {}
    alias_of: dict[str, str] = {}
    for key_node, value_node in doc.pairs(root, ""):
        cls = _string(doc, key_node, "", "a class name")
        if not _CLASS_RE.match(cls):
            raise doc.error(key_node, cls, "class names are lower case letters, digits and `_`, starting with a letter")
        if cls in out:
            raise doc.error(key_node, cls, f"duplicate class `{cls}`")
        m = doc.mapping(value_node, cls, _CATALOGUE_KEYS, "a mapping of defaults")
        for need in ("size", "color"):
            if need not in m:
                raise doc.error(value_node, cls, f"missing `{need}`")

        def opt_bool(k, default=False):
            return _bool(doc, m[k][1], _sub(cls, k)) if k in m else default

        aliases: list[str] = []
        if "aliases" in m:
            for i, n in enumerate(doc.sequence(m["aliases"][1], _sub(cls, "aliases"), "a list of names")):
                a = normalize_class(_string(doc, n, f"{cls}.aliases[{i}]"))
                if not _CLASS_RE.match(a) or a in alias_of or a in out:
                    raise doc.error(n, f"{cls}.aliases[{i}]", f"alias `{a}` is not a valid, unused name")
                alias_of[a] = cls
                aliases.append(a)
        out[cls] = CatalogueEntry(
            cls=cls,
            size_m=_size(doc, m["size"][1], _sub(cls, "size")),
            color_rgb=_color(doc, m["color"][1], _sub(cls, "color")),
            against_wall=opt_bool("against_wall"),
            large=opt_bool("large"),
            surface=opt_bool("surface"),
            floor_covering=opt_bool("floor_covering"),
            min_clearance_front_m=(
                _kind_length(doc, m["min_clearance_front"][1], _sub(cls, "min_clearance_front"))
                if "min_clearance_front" in m else 0.0
            ),
            min_clearance_back_m=(
                _kind_length(doc, m["min_clearance_back"][1], _sub(cls, "min_clearance_back"))
                if "min_clearance_back" in m else 0.0
            ),
            aliases=tuple(aliases),
            description=_string(doc, m["description"][1], _sub(cls, "description"), "text") if "description" in m else "",
            small=opt_bool("small"),
        )
    clash = sorted(set(alias_of) & set(out))
    if clash:
        raise doc.error(root, "", f"alias(es) {clash} are also class names")
    return out


@functools.lru_cache(maxsize=8)
def _load_catalogue_cached(path: str) -> types.MappingProxyType:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise FurnitureListError(f"{p}: cannot read the catalogue ({e.strerror})") from None
    return types.MappingProxyType(_parse_catalogue(text, str(p)))


def load_catalogue(path: str | os.PathLike | None = None) -> dict[str, CatalogueEntry]:
    """The furniture catalogue: class name -> :class:`CatalogueEntry` (parsed once, cached).

    Parameters
    ----------
    path : path-like, optional
        A catalogue YAML file; default the built-in ``pipeline/catalogue.yaml``.

    Returns
    -------
    dict
        A fresh dict each call (the entries themselves are frozen).

    >>> load_catalogue()["sofa"].against_wall
    True
    """
    p = CATALOGUE_PATH if path is None else Path(path).resolve()
    return dict(_load_catalogue_cached(str(p)))


# --- the list -----------------------------------------------------------------

_TOP_KEYS = ("items", "constraints", "version", "semantics")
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


def _resolve_class(cls: str, catalogue: Mapping[str, CatalogueEntry]) -> str:
    if cls in catalogue:
        return cls
    for entry in catalogue.values():
        if cls in entry.aliases:
            return entry.cls
    return cls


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


class _Resolver:
    """Turns references (ids, classes, aliases) into item ids."""

    def __init__(self, doc: _Doc, items: Sequence[FurnitureItem], catalogue: Mapping[str, CatalogueEntry]):
        self.doc = doc
        self.catalogue = catalogue
        self.ids = [it.id for it in items]
        self.by_class: dict[str, list[str]] = {}
        for it in items:
            self.by_class.setdefault(it.cls, []).append(it.id)

    def one(self, ref: str, node: Node, path: str) -> list[str]:
        if ref in self.ids:
            return [ref]
        cls = _resolve_class(normalize_class(ref), self.catalogue)
        if cls in self.by_class:
            return list(self.by_class[cls])
        names = self.ids + list(self.by_class)
        near = difflib.get_close_matches(ref, names, n=1, cutoff=0.6)
        hint = f"did you mean `{near[0]}`? " if near else ""
        raise self.doc.error(
            node, path, f"`{ref}` names no item in this list; {hint}ids: {', '.join(self.ids)}; "
            f"classes: {', '.join(self.by_class)}"
        )

    def field(self, node: Node, path: str) -> tuple[str, ...]:
        if isinstance(node, SequenceNode):
            subs = self.doc.sequence(node, path, "a list of references")
            if not subs:
                raise self.doc.error(node, path, "is an empty list; name at least one item id or class")
            pairs = [(n, f"{path}[{i}]") for i, n in enumerate(subs)]
        else:
            pairs = [(node, path)]
        out: list[str] = []
        for n, p in pairs:
            if isinstance(n, ScalarNode) and n.tag in (_YAML_INT, _YAML_FLOAT):
                ref = n.value
            else:
                ref = _string(self.doc, n, p, "an item id or a class name")
            for i in self.one(ref, n, p):
                if i not in out:
                    out.append(i)
        order = {i: k for k, i in enumerate(self.ids)}
        return tuple(sorted(out, key=order.__getitem__))


def _build_constraint(
    doc: _Doc, resolver: _Resolver, ctype: ConstraintType, fields: Mapping[str, tuple[Node, Node]],
    node: Node, path: str,
) -> ConstraintSpec:
    refs: dict[str, tuple[str, ...]] = {}
    for r in ctype.refs:
        if r.name not in fields:
            if r.required:
                raise doc.error(node, path, f"`{ctype.name}` needs `{r.name}` (an item id or class)")
            continue
        vnode = fields[r.name][1]
        ids = resolver.field(vnode, _sub(path, r.name))
        if r.single and len(ids) != 1:
            raise doc.error(
                vnode, _sub(path, r.name), f"`{ctype.name}` takes one item in `{r.name}`, but this names "
                f"{len(ids)} ({', '.join(ids)}); name one of their ids"
            )
        refs[r.name] = ids
    for a, b in ctype.distinct:
        if a in refs and b in refs and len(refs[a]) == 1 and refs[a] == refs[b]:
            raise doc.error(
                fields[b][1], _sub(path, b), f"`{a}` and `{b}` both name `{refs[a][0]}`; a constraint relates "
                "two different items"
            )
    params: dict[str, Any] = {}
    for p in ctype.all_params:
        parse = PARAM_KINDS[p.kind][1]
        if p.name in fields:
            params[p.key] = parse(doc, fields[p.name][1], _sub(path, p.name))
        elif p.required:
            raise doc.error(node, path, f"`{ctype.name}` needs `{p.name}` ({p.doc or p.kind})")
        elif p.default is not None:
            params[p.key] = _default_si(p)
    if ctype.check is not None:
        msg = ctype.check(params)
        if msg:
            raise doc.error(node, path, msg)
    return ConstraintSpec(ctype.name, refs, params, where=doc.where(node, path))


def _default_si(p: ParamField) -> Any:
    if p.kind == "angle":
        return math.radians(p.default)
    if p.kind in ("length", "positive"):
        return float(p.default)
    if p.kind == "side":
        return _SIDES[p.default]
    return p.default


def _read_constraint(doc: _Doc, resolver: _Resolver, node: Node, index: int) -> ConstraintSpec:
    path = f"constraints[{index}]"
    doc.tick(node)
    if not isinstance(node, MappingNode):
        raise doc.error(node, path, f"must be a mapping like {{type: near, subject: ..., target: ...}}, got {doc.show(node)}")
    type_node = None
    for k, v in node.value:
        if isinstance(k, ScalarNode) and k.value == "type":
            type_node = v
    if type_node is None:
        raise doc.error(node, path, f"missing `type`; one of: {', '.join(CONSTRAINT_TYPES)}")
    tname = _string(doc, type_node, _sub(path, "type"), "a constraint type")
    ctype = CONSTRAINT_TYPES.get(tname)
    if ctype is None:
        near = difflib.get_close_matches(tname, list(CONSTRAINT_TYPES), n=1, cutoff=0.5)
        hint = f"did you mean `{near[0]}`? " if near else ""
        raise doc.error(type_node, _sub(path, "type"), f"unknown constraint type `{tname}`; {hint}types: {', '.join(CONSTRAINT_TYPES)}")
    fields = doc.mapping(node, path, ctype.fields, "a mapping")
    return _build_constraint(doc, resolver, ctype, fields, node, path)


def _parse_list(
    text: str, source: str, base_dir: Path, catalogue: Mapping[str, CatalogueEntry] | None
) -> FurnitureList:
    catalogue = load_catalogue() if catalogue is None else catalogue
    doc = _Doc(source)
    root = _compose(text, source)
    if root is None:
        raise doc.error(None, "", "the file is empty; a furniture list is a mapping with `items:` (a list of classes)")
    top = doc.mapping(root, "", _TOP_KEYS, "a mapping with `items:` (a list of furniture)")
    if "items" not in top:
        raise doc.error(root, "", "missing `items:`, the list of furniture to place (for example `items: [sofa, armchair]`)")
    if "version" in top:
        vnode = top["version"][1]
        doc.tick(vnode, "version")
        v = doc.value(vnode, "version") if isinstance(vnode, ScalarNode) and vnode.tag == _YAML_INT else None
        if v not in SCHEMA_VERSIONS:
            raise doc.error(vnode, "version", f"version {doc.show(vnode)} is not known; this arlayout reads version 1")
    semantics = None
    if "semantics" in top:
        semantics, catalogue = _read_semantics(doc, top["semantics"][1], catalogue)
    items_node = top["items"][1]
    item_nodes = doc.sequence(items_node, "items", "a list of furniture entries (each line starting with `- `)")
    if not item_nodes:
        raise doc.error(items_node, "items", "is empty; list at least one item, for example `items: [sofa]`")
    entries = [_read_entry(doc, n, i, catalogue, base_dir) for i, n in enumerate(item_nodes)]
    total = sum(e.count for e in entries)
    if total > MAX_ITEMS:
        raise doc.error(items_node, "items", f"{total} items in all is more than a list may hold ({MAX_ITEMS}); lower the counts")

    # ids: a class met once is its own id; otherwise numbered in list order
    per_class: dict[str, int] = {}
    for e in entries:
        per_class[e.cls] = per_class.get(e.cls, 0) + e.count
    seen_class: dict[str, int] = {}
    owner: dict[str, tuple[Node, str]] = {}
    items: list[FurnitureItem] = []
    for e in entries:
        for copy in range(e.count):
            k = seen_class[e.cls] = seen_class.get(e.cls, 0) + 1
            if e.user_id is not None:
                iid, inode, ipath = e.user_id, e.id_node, f"items[{e.index}].id"
                if iid in per_class and not (iid == e.cls and per_class[e.cls] == 1):
                    raise doc.error(
                        inode, ipath, f"id `{iid}` is also the class of other items, so references to it would "
                        "be ambiguous; pick another id"
                    )
            else:
                iid = e.cls if per_class[e.cls] == 1 else f"{e.cls}-{k}"
                inode, ipath = e.node, f"items[{e.index}]"
            if iid in owner:
                first = owner[iid][0].start_mark.line + 1
                raise doc.error(inode, ipath, f"duplicate id `{iid}` (also on line {first}); give each item its own id")
            owner[iid] = (inode, ipath)
            e.ids.append(iid)
            items.append(dataclasses.replace(e.proto, id=iid, copy=copy))

    resolver = _Resolver(doc, items, catalogue)
    items = _resolve_on(doc, resolver, entries, items)
    constraints: list[ConstraintSpec] = []
    for e in entries:
        for tname, vnode, vpath in e.shortcuts:
            ctype = CONSTRAINT_TYPES[tname]
            if isinstance(vnode, MappingNode):
                raise doc.error(vnode, vpath, f"must be an item id or class (or a list of them); for parameters "
                                f"write a `{tname}` entry under `constraints:`")
            constraints.append(_build_shortcut(doc, resolver, ctype, e, vnode, vpath))
        if e.at is not None:
            constraints.append(_build_at(doc, e, *e.at))
    if "constraints" in top:
        cnodes = doc.sequence(top["constraints"][1], "constraints", "a list of constraints (each line starting with `- `)")
        constraints.extend(_read_constraint(doc, resolver, n, i) for i, n in enumerate(cnodes))

    # against_wall constraints set the items' flag, unless an item said false
    wall_ids: set[str] = set()
    for c in constraints:
        if c.type == "against_wall":
            wall_ids.update(c.refs["subject"])
    for e in entries:
        if e.wall_node is not None and not e.proto.against_wall and wall_ids.intersection(e.ids):
            raise doc.error(
                e.wall_node, f"items[{e.index}].against_wall", "says false, but an `against_wall` constraint "
                "names this item; remove one of the two"
            )
    items = [dataclasses.replace(it, against_wall=True, wall_from_list=True) if it.id in wall_ids else it for it in items]
    return FurnitureList(tuple(items), tuple(constraints), source, semantics)


def _resolve_on(doc: _Doc, resolver: _Resolver, entries: Sequence[_Entry], items: list[FurnitureItem]) -> list[FurnitureItem]:
    """Resolve each entry's ``on:`` to item ids (or ``("floor",)``); CAPS items may not carry others."""
    on_of: dict[str, tuple[str, ...]] = {}
    caps_ids: set[str] = set()
    nodes: dict[str, tuple[Node, str]] = {}
    by_id = {it.id: it for it in items}
    for e in entries:
        on = None
        if e.on is not None:
            vnode, vpath = e.on

            def is_floor(n: Node) -> bool:
                return isinstance(n, ScalarNode) and n.tag == _YAML_STR and normalize_class(n.value) == "floor"

            if is_floor(vnode):
                on = ("floor",)
            else:
                subs = doc.sequence(vnode, vpath, "a list of references") if isinstance(vnode, SequenceNode) else []
                if subs and any(is_floor(n) for n in subs):  # `on: [table, floor]`: the table's surfaces or the floor
                    got: list[str] = []
                    for i, n in enumerate(subs):
                        for iid in (["floor"] if is_floor(n) else resolver.field(n, f"{vpath}[{i}]")):
                            if iid not in got:
                                got.append(iid)
                    on = tuple(got)
                else:
                    on = resolver.field(vnode, vpath)
                if set(on) & set(e.ids):
                    raise doc.error(vnode, vpath, f"names the entry's own item(s) ({', '.join(sorted(set(on) & set(e.ids)))}); "
                                    "name the furniture they rest on, or `floor`")
            if e.at is not None and on != ("floor",):
                raise doc.error(e.at[0], e.at[1], "`at` pins an item on the floor, but this entry is put `on` another "
                                "item; drop one of the two")
        for iid in e.ids:
            if on is not None:
                on_of[iid] = on
                nodes[iid] = e.on  # type: ignore[assignment]
            if e.proto.small or (on is not None and on != ("floor",)):
                caps_ids.add(iid)
    for iid, on in on_of.items():
        bad = [t for t in on if t in caps_ids]
        if bad:
            vnode, vpath = nodes[iid]
            raise doc.error(
                vnode, vpath, f"names {', '.join(bad)}, which {'is' if len(bad) == 1 else 'are'} itself placed on a "
                f"surface ({by_id[bad[0]].cls}); `on` names furniture standing on the floor (objects still pile on "
                "each other by themselves)"
            )
    return [dataclasses.replace(it, on=on_of.get(it.id)) for it in items]


def _read_semantics(
    doc: _Doc, node: Node, catalogue: Mapping[str, CatalogueEntry]
) -> tuple[dict, Mapping[str, CatalogueEntry]]:
    """The ``semantics:`` section, validated class by class against the shipped database.

    Returns the section as plain values, and the catalogue extended by every
    class of the section that is not in it but has a ``size_m`` (a new small
    object: accepted in ``items`` without a ``size``).
    """
    from pipeline.semantics_io import load_semantics
    from synth.caps.semantics import CapsError, SemanticDB, merge_semantics

    top = doc.mapping(node, "semantics", ("classes", "scenarios"), "a mapping with `classes:` and/or `scenarios:`")
    section: dict[str, dict] = {}
    located: list[tuple[str, str, Node, str]] = []
    base = load_semantics()
    for key in ("classes", "scenarios"):
        if key not in top:
            continue
        knode = top[key][1]
        kpath = f"semantics.{key}"
        if not isinstance(knode, MappingNode):
            raise doc.error(knode, kpath, f"must be a mapping of names to fields, got {doc.show(knode)}")
        section[key] = {}
        for name_node, value_node in doc.pairs(knode, kpath):
            name = _string(doc, name_node, kpath, "a class name" if key == "classes" else "a scenario name")
            vpath = _sub(kpath, name)
            if key == "classes" and not _CLASS_RE.match(name):
                raise doc.error(name_node, vpath, "class names are lower case letters, digits and `_`, starting with a letter")
            value = doc.value(value_node, vpath)
            if value is None:
                value = {}
            if not isinstance(value, dict):
                raise doc.error(value_node, vpath, f"must be a mapping of fields, got {doc.show(value_node)}")
            section[key][name] = value
            located.append((key, name, value_node, vpath))
    try:
        db = SemanticDB(merge_semantics(base, section))
    except CapsError as err:
        first_err: tuple = (node, "semantics", err)
        part: dict[str, dict] = {}
        for key, name, value_node, vpath in located:  # the first entry that breaks it, for its line
            part.setdefault(key, {})[name] = section[key][name]
            try:
                SemanticDB(merge_semantics(base, part))
            except CapsError as e:
                first_err = (value_node, vpath, e)
                break
        raise doc.error(first_err[0], first_err[1], f"{first_err[2]}; see pipeline/semantics.yaml for the fields") from None
    extended = dict(catalogue)
    for name, spec in section.get("classes", {}).items():
        cls = normalize_class(name)
        if cls in extended or _resolve_class(cls, catalogue) != cls or spec.get("size_m") is None:
            continue
        if db.info(cls).abstract or db.is_a(cls, "furniture"):
            continue  # furniture stands on the floor: give its `size` in `items` like any custom class
        try:
            size = tuple(float(v) for v in spec["size_m"])
        except (TypeError, ValueError):
            continue  # refused above by the database's own check
        extended[cls] = CatalogueEntry(cls=cls, size_m=size, color_rgb=(0.6, 0.6, 0.6), against_wall=False, small=True,
                                       description="small object from the list's semantics section")
    return section, extended


def _build_shortcut(doc: _Doc, resolver: _Resolver, ctype: ConstraintType, e: _Entry, vnode: Node, vpath: str) -> ConstraintSpec:
    targets = resolver.field(vnode, vpath)
    subjects = tuple(e.ids)
    if len(subjects) == 1 and targets == subjects:
        raise doc.error(vnode, vpath, f"names the item itself (`{subjects[0]}`); name another item")
    params = {p.key: _default_si(p) for p in ctype.all_params if p.default is not None}
    return ConstraintSpec(ctype.name, {"subject": subjects, "target": targets}, params, where=doc.where(vnode, vpath))


def _build_at(doc: _Doc, e: _Entry, node: Node, path: str) -> ConstraintSpec:
    vals = None
    if isinstance(node, SequenceNode) and len(node.value) in (2, 3):
        vals = [_length_signed(doc, n, path) for n in node.value[:2]]
        if len(node.value) == 3:
            got = _number(doc, node.value[2], path, units=False)
            vals.append(None if got is None or not math.isfinite(got[0]) else math.radians(got[0]))
    if vals is None or any(v is None for v in vals):
        raise doc.error(node, path, f"must be [x, y] or [x, y, yaw_deg] (metres, degrees), got {doc.show(node)}")
    params: dict[str, Any] = {"xy_m": (vals[0], vals[1]), "weight": 1.0}
    if len(vals) == 3:
        params["yaw_rad"] = vals[2]
    return ConstraintSpec("at", {"subject": tuple(e.ids)}, params, where=doc.where(node, path))


def parse_furniture_list(
    text: str,
    *,
    source: str = "<string>",
    base_dir: str | os.PathLike | None = None,
    catalogue: Mapping[str, CatalogueEntry] | None = None,
) -> FurnitureList:
    """Parse and validate a furniture list held in ``text``.

    Parameters
    ----------
    text : str
        The YAML document (see the module docstring for the schema).
    source : str
        Name used in error messages and kept as ``FurnitureList.source``.
    base_dir : path-like, optional
        Folder that ``mesh`` paths are relative to and may not leave;
        default the current directory.
    catalogue : mapping, optional
        Class name -> :class:`CatalogueEntry`; default :func:`load_catalogue`.

    Returns
    -------
    FurnitureList

    Raises
    ------
    FurnitureListError
        For any mistake, naming ``source``, the line and the field.

    >>> fl = parse_furniture_list("items: [sofa, {class: chair, count: 2}]")
    >>> [it.id for it in fl.items]
    ['sofa', 'chair-1', 'chair-2']
    >>> fl.items[0].size_m
    (2.0, 0.9, 0.85)
    """
    if not isinstance(text, str):
        raise TypeError(f"`text` must be a str, got {type(text).__name__}")
    base = Path.cwd() if base_dir is None else Path(base_dir)
    return _parse_list(text, source, base, catalogue)


def load_furniture_list(
    path: str | os.PathLike, *, catalogue: Mapping[str, CatalogueEntry] | None = None
) -> FurnitureList:
    """Read and validate the furniture list file at ``path``.

    Mesh paths are resolved relative to the file's folder. Errors name
    ``path`` as given.

    Raises
    ------
    FurnitureListError
        The file is missing, unreadable, too large, not UTF-8, or invalid.
    """
    p = Path(path)
    name = str(path)
    if not p.exists():
        raise FurnitureListError(f"{name}: no such file; check the path given to --furniture")
    if not p.is_file():
        raise FurnitureListError(f"{name}: is not a file; give the path of a .yaml furniture list")
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise FurnitureListError(
                f"{name}: {size} bytes is too large for a furniture list (at most {MAX_FILE_BYTES}); is it the right file?"
            )
        data = p.read_bytes()
    except OSError as e:
        raise FurnitureListError(f"{name}: cannot read it ({e.strerror})") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise FurnitureListError(f"{name}: not UTF-8 text (byte {e.start}); save the list as UTF-8") from None
    return _parse_list(text, name, p.resolve().parent, catalogue)
