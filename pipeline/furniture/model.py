"""The parsed furniture list: its items, its constraints and the list itself (frozen values)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping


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
    seen_by_default : bool
        Whether the layout's default visibility from the camera keeps it
        unhidden (:func:`pipeline.layout.default_visibility`); the ranks
        machinery switches it off when it stands in the way of the list.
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
    seen_by_default: bool = field(default=True, compare=False)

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

