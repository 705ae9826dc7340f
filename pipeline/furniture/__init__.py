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
:data:`CONSTRAINT_TYPES`, declared in :mod:`pipeline.furniture.constraint_types`;
:func:`register_constraint_type` adds one, see :mod:`pipeline.furniture.schema`; a synth request
that declares its ``LIST_SCHEMA`` is registered by :mod:`pipeline.furniture.bridge`):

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

from pipeline.furniture import constraint_types  # noqa: F401  (registers the built-in types)
from pipeline.furniture.bridge import register_request_types
from pipeline.furniture.catalogue import CATALOGUE_PATH, CatalogueEntry, load_catalogue, normalize_class
from pipeline.furniture.colors import CSS_COLORS, parse_color
from pipeline.furniture.entries import MAX_ITEMS, MESH_SUFFIXES
from pipeline.furniture.model import ConstraintSpec, FrozenDict, FurnitureItem, FurnitureList
from pipeline.furniture.nodes import MAX_FILE_BYTES
from pipeline.furniture.parse import load_furniture_list, parse_furniture_list
from pipeline.furniture.schema import (
    CONSTRAINT_TYPES, PARAM_KINDS, ConstraintType, ParamField, RefField, SolverPlan, UnsupportedConstraintType,
    constraint_label, describe_constraint_types, register_constraint_type,
)
from pipeline.furniture.units import MAX_SIZE_M
from pipeline.scene import MESH_AXES  # values of `mesh_front` and `mesh_up`

register_request_types()  # the floor solver's requests that declare a LIST_SCHEMA, after the built-in types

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
    "register_request_types",
    "describe_constraint_types",
    "SolverPlan",
    "UnsupportedConstraintType",
    "constraint_label",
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
