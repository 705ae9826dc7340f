"""The constraint schema of the furniture list: parameter kinds, field declarations and the registry.

:class:`ConstraintType` declares one ``type:`` of the ``constraints:``
section in one place: its reference fields, its parameters, a cross-field
check, a line of doc and ``to_solver``, its conversion to the floor
solver's requests. :func:`register_constraint_type` adds it to
:data:`CONSTRAINT_TYPES`, which the list parser,
:func:`describe_constraint_types` and :func:`pipeline.layout.layout_items`
read. The built-in types are declared in
:mod:`pipeline.furniture.constraint_types`.

Adding a constraint type
------------------------
A type that an existing solver request (``synth.Distance``, ``Facing``,
``HeatPoint``, ... or a group) expresses touches one file,
``pipeline/furniture/constraint_types.py`` (a plug-in may do the same from
its own module, imported before the list is read):

1. write ``_mytype_to_solver(c, plan)``: it reads ``c.refs`` (item ids per
   reference field) and ``c.params`` (SI units, ``weight`` included) of the
   :class:`~pipeline.furniture.model.ConstraintSpec` and appends synth
   requests to ``plan.constraints`` (or groups to ``plan.groups``, or sets
   item flags such as ``plan.pins``) of the :class:`SolverPlan`, naming only
   ids in ``plan.keep(...)`` and labelled ``plan.label(c)``;
2. register it: ``register_constraint_type(ConstraintType("mytype",
   refs=(RefField("subject"), ...), params=(ParamField("max", "length"), ...),
   check=..., doc="...", to_solver=_mytype_to_solver))``.

A type that is one synth request, its fields filled 1:1 from the list's
references and parameters (and from the layout's :data:`CONTEXT_KEYS`, such
as the viewer from the camera), needs no edit here: the request class
declares its ``LIST_SCHEMA`` and :mod:`pipeline.furniture.bridge`
registers it.

The parser, its messages and the layout stage need nothing more. For a
built-in type the tests then ask for an example list
``examples/constraints/mytype.yaml`` and a case in
``tests/pipeline/test_layout_stage.py`` (the request the list gives).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Iterable, Mapping

from yaml.nodes import Node, SequenceNode

from pipeline.errors import FurnitureListError
from pipeline.furniture.nodes import _bool, _Doc, _string
from pipeline.furniture.units import MAX_LENGTH_M, _length, _length_signed, _number

if TYPE_CHECKING:
    from pipeline.furniture.model import ConstraintSpec, FurnitureItem


class UnsupportedConstraintType(FurnitureListError):
    """A list constraint whose type is not registered, or has no conversion to the floor solver (``to_solver``)."""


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


def _kind_fraction(doc: _Doc, node: Node, path: str) -> float:
    got = _number(doc, node, path, units=False)
    if got is None or not math.isfinite(got[0]) or not 0.0 <= got[0] <= 1.0:
        raise doc.error(node, path, f"must be a fraction from 0 to 1, got {doc.show(node)}")
    return got[0]


def _kind_xy(doc: _Doc, node: Node, path: str) -> tuple[float, float]:
    vals = None
    if isinstance(node, SequenceNode) and len(node.value) == 2:
        vals = [_length_signed(doc, n, path) for n in node.value]
    if vals is None or any(v is None for v in vals):
        raise doc.error(node, path, f"must be [x, y] in metres on the floor, got {doc.show(node)}")
    return (vals[0], vals[1])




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
    "fraction": ("", _kind_fraction),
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
    to_solver : callable or None
        ``to_solver(spec, plan) -> None``: adds what a parsed constraint of
        this type asks of the floor solver to the :class:`SolverPlan`. None
        for a type that parses but that the layout stage refuses.
    """

    name: str
    refs: tuple[RefField, ...]
    params: tuple[ParamField, ...] = ()
    check: Callable[[Mapping[str, Any]], str | None] | None = None
    distinct: tuple[tuple[str, str], ...] = ()
    doc: str = ""
    weighted: bool = True
    to_solver: Callable[[ConstraintSpec, SolverPlan], None] | None = None

    @property
    def fields(self) -> tuple[str, ...]:
        """Every YAML key a constraint of this type may hold."""
        return ("type",) + tuple(r.name for r in self.refs) + tuple(p.name for p in self.all_params)

    @property
    def all_params(self) -> tuple[ParamField, ...]:
        """Its parameters, with ``weight`` for a weighted type."""
        return self.params + ((_WEIGHT,) if self.weighted else ())


#: What a :class:`SolverPlan`'s ``context`` may hold (a request's ``LIST_SCHEMA`` fills fields from it).
CONTEXT_KEYS = {
    "viewer_xy_m": "the camera centre's point on the floor, (x, y) in metres",
    "viewer_height_m": "the camera centre's height above the floor, metres",
}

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
    if ctype.to_solver is not None and not callable(ctype.to_solver):
        raise ValueError(f"`to_solver` of `{ctype.name}` must be a function (spec, plan) -> None, "
                         f"got {type(ctype.to_solver).__name__}")
    CONSTRAINT_TYPES[ctype.name] = ctype
    return ctype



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



def _default_si(p: ParamField) -> Any:
    if p.kind == "angle":
        return math.radians(p.default)
    if p.kind in ("length", "positive", "fraction"):
        return float(p.default)
    if p.kind == "side":
        return _SIDES[p.default]
    return p.default



def constraint_label(c) -> str:
    """Where a list's constraint was written, with the file's name only: ``"list.yaml, line 23, constraints[0]"``.

    >>> from types import SimpleNamespace
    >>> constraint_label(SimpleNamespace(where="/home/me/rooms/list.yaml, line 23, constraints[0]"))
    'list.yaml, line 23, constraints[0]'
    """
    head, sep, tail = c.where.partition(", line ")
    return (head.replace("\\", "/").rsplit("/", 1)[-1] + sep + tail) if sep else c.where


@dataclass
class SolverPlan:
    """What a furniture list asks of the floor solver, filled in by each constraint's ``to_solver``.

    :func:`pipeline.layout.layout_items` makes one per list, hands it to the
    ``to_solver`` of every constraint in list order, then builds one
    ``synth.LayoutItem`` per kept item from the item flags.

    Attributes
    ----------
    by_id : Mapping[str, FurnitureItem]
        Every item of the list, by id.
    kept : frozenset of str
        The ids laid out (the list's floor items less those left out); a
        request may name only these.
    wall : dict of str to bool
        Whether the item's back goes against a wall; starts as the items' ``against_wall``.
    index : int
        Place of the constraint being converted in the list's constraints, 0-based (group ids use it).
    pins : dict of str to (float, float, float)
        ``(x_m, y_m, yaw_rad)`` of the items pinned in place.
    wall_gap_m : dict of str to (float, float)
        The ``(min, max)`` gap in metres between an item's back and its wall.
    parallel, faces, grouped : set of str
        Items asked to turn parallel to a wall; turned to face something;
        held by a group or a stack (none of these turns to a wall by itself).
    constraints, groups : list
        The synth requests (``Distance``, ``Facing``, ...) and groups
        (``RigidGroup``, ``SegmentGroup``, ``ArcGroup``), in list order.
    context : dict
        What the layout knows besides the list, by the keys of
        :data:`CONTEXT_KEYS` (absent keys: not known, e.g. no camera).
    """

    by_id: Mapping[str, FurnitureItem]
    kept: frozenset[str]
    wall: dict[str, bool]
    index: int = 0
    pins: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    wall_gap_m: dict[str, tuple[float, float]] = field(default_factory=dict)
    parallel: set[str] = field(default_factory=set)
    faces: set[str] = field(default_factory=set)
    grouped: set[str] = field(default_factory=set)
    constraints: list = field(default_factory=list)
    groups: list = field(default_factory=list)
    context: dict = field(default_factory=dict)

    def keep(self, ids: Iterable[str]) -> tuple[str, ...]:
        """The ids of ``ids`` that are laid out, in their order."""
        return tuple(i for i in ids if i in self.kept)

    def label(self, c) -> str:
        """The label a request made from constraint ``c`` carries (:func:`constraint_label`)."""
        return constraint_label(c)
