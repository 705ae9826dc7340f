"""The CAPS semantic database (paper sections 3.3 and 5.3).

A database is built from a plain dict (``pipeline/semantics_io.py`` reads it
from YAML; synth never opens files)::

    {"classes": {name: {field: value}}, "scenarios": {name: {cls: {parent: weight}}}}

Class fields (all optional):

``is_a``
    a class name or a list of them: the class inherits every field it does not
    set itself (depth-first, left to right). ``parents`` and ``orientation``
    are merged with the inherited ones (own entries win); the rest replace.
``abstract``
    no instances; used for inheritance (``surface``, ``seating``) and as a
    parent key that matches every descendant.
``parents``
    ``{class: weight}``: what objects of this class may rest on, each with its
    default scenario weight. A key matches that class and all its descendants.
``children``
    classes that may rest on this class (the symmetric relation).
``can_support`` / ``can_be_supported``
    the paper's ``CANSUPPORT`` / ``CANBESUPPORTED`` flags: whether objects
    other than the child classes may rest on it, and whether it may rest on
    objects other than its parent classes.
``orientation``
    ``{parent class: {"offsets_deg": [...], "jitter_deg": j}}`` or
    ``{parent class: "free"}``: yaw relative to the supporting object. An
    entry may add ``"row": {"front": "-x", "up": "+y", "gap_m": g}``: on that
    parent the objects stand side by side in a row along the surface's width,
    from its left end (its -x), ``g`` apart, turned so that their own axis
    ``front`` faces the parent's front and ``up`` points up (a book: spine
    out, head up); the offsets and jitter then apply only where no row has
    room left and the object lies as modelled, piled.
``centred_on``
    classes this one is centred on (and turned as) when it comes to rest on
    one of them: plates stack centred on plates.
``size_m``, ``footprint``
    default ``(width, depth, height)`` and footprint shape (``rect`` or ``circle``).
``surfaces``
    support surfaces of a supporting class, a list of
    ``{"kind": "top", "z_m": .., "inset_m": .., "front_frac": .., "clearance_m": ..}``
    or ``{"kind": "shelves", "count": n, "bottom_m": .., "board_m": .., "inset_m": ..}``.

Class values are defaults for instances (section 3.3.3):
:meth:`SemanticDB.instance` applies an instance's overrides.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field, replace

import numpy as np

__all__ = [
    "CapsError",
    "SemanticsError",
    "UnknownClassError",
    "UnknownScenarioError",
    "Orientation",
    "Row",
    "SurfaceSpec",
    "ClassInfo",
    "SemanticDB",
    "merge_semantics",
    "normalise_name",
]

CLASS_FIELDS = frozenset(
    {"is_a", "abstract", "parents", "children", "can_support", "can_be_supported", "orientation",
     "size_m", "footprint", "surfaces", "description", "color_rgb", "centred_on"}
)
INSTANCE_FIELDS = frozenset({"can_support", "can_be_supported", "orientation", "size_m", "footprint", "surfaces"})
SURFACE_KINDS = ("top", "shelves")
FOOTPRINTS = ("rect", "circle")


class CapsError(ValueError):
    """Base class of the errors a user can cause in CAPS placement."""


class SemanticsError(CapsError):
    """A semantic database that does not validate; the message names the class and field."""


class UnknownClassError(CapsError):
    """A class name that the semantic database does not define."""


class UnknownScenarioError(CapsError):
    """A scenario name that the semantic database does not define."""


def normalise_name(name: str) -> str:
    """Lower-case, spaces and hyphens to underscores: ``"Before supper"`` -> ``"before_supper"``.

    >>> normalise_name("After-Supper ")
    'after_supper'
    """
    return str(name).strip().lower().replace(" ", "_").replace("-", "_")


def merge_semantics(base: dict, extra: dict | None) -> dict:
    """Merge a user's additions into a semantic database dict (neither is modified).

    A class in ``extra`` that exists in ``base`` overrides it field by field
    (``parents`` and ``orientation`` entry by entry); a new class is added.
    Scenarios merge class by class.

    >>> merge_semantics({"classes": {"a": {"can_support": True, "parents": {"t": 1}}}},
    ...                 {"classes": {"a": {"parents": {"u": 2}}}})["classes"]["a"]["parents"]
    {'t': 1, 'u': 2}
    """
    out = copy.deepcopy(base) if base else {}
    if not extra:
        return out
    for key in extra:
        if key not in ("classes", "scenarios"):
            raise SemanticsError(f"semantics: unknown top-level key `{key}`; use `classes:` and `scenarios:`")
    out.setdefault("classes", {})
    for name, spec in (extra.get("classes") or {}).items():
        if not isinstance(spec, dict):
            raise SemanticsError(f"class `{name}`: must be a mapping of fields, got {type(spec).__name__}")
        cur = out["classes"].setdefault(name, {})
        for f, v in spec.items():
            if f in ("parents", "orientation") and isinstance(v, dict) and isinstance(cur.get(f), dict):
                cur[f] = {**cur[f], **copy.deepcopy(v)}
            else:
                cur[f] = copy.deepcopy(v)
    out.setdefault("scenarios", {})
    for sname, table in (extra.get("scenarios") or {}).items():
        cur = out["scenarios"].setdefault(sname, {})
        for cls, weights in (table or {}).items():
            cur[cls] = {**cur.get(cls, {}), **copy.deepcopy(weights)}
    return out


AXES = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0), "+z": (0, 0, 1), "-z": (0, 0, -1)}
"""An object's own axes by name: x along its width, y its depth (front +y), z its height."""


@dataclass(frozen=True)
class Row:
    """Objects that stand side by side along a surface's width, turned (books on a shelf, spines out).

    ``front_axis`` and ``up_axis`` name the object's own axes (:data:`AXES`,
    as its ``size_m`` is given) that face the supporting object's front and
    point up; ``gap_m`` is left between neighbours and at the row's ends.

    >>> Row("-x", "+y").turned_size((0.15, 0.22, 0.035))
    (0.035, 0.15, 0.22)
    """

    front_axis: str = "+y"
    up_axis: str = "+z"
    gap_m: float = 0.002

    def frame(self) -> np.ndarray:
        """Rows: the turned object's x, y (front) and z (up) in the object's own axes, shape (3, 3)."""
        f, u = np.array(AXES[self.front_axis], float), np.array(AXES[self.up_axis], float)
        return np.stack([np.cross(f, u), f, u])

    def turned_size(self, size_m) -> tuple[float, float, float]:
        """``(width, depth, height)`` of an object of ``size_m`` once turned."""
        w, d, h = (float(v) for v in np.abs(self.frame()) @ np.asarray(size_m, dtype=np.float64))
        return (w, d, h)


@dataclass(frozen=True)
class Orientation:
    """Yaw of an object relative to the object that supports it.

    ``offsets_rad`` None means free (uniform yaw); otherwise one offset is
    chosen at random and ``jitter_rad`` uniform noise is added. ``row``, when
    set, stands the objects in a row on this parent first (see :class:`Row`).
    """

    offsets_rad: tuple[float, ...] | None = None
    jitter_rad: float = 0.0
    row: Row | None = None

    def sample(self, host_yaw_rad: float, rng: np.random.Generator) -> float:
        """A yaw in radians for an object on a host of yaw ``host_yaw_rad``."""
        if self.offsets_rad is None:
            return float(rng.uniform(-math.pi, math.pi))
        off = self.offsets_rad[int(rng.integers(len(self.offsets_rad)))]
        return float(host_yaw_rad + off + rng.uniform(-self.jitter_rad, self.jitter_rad))


@dataclass(frozen=True)
class SurfaceSpec:
    """One kind of support surface of a class (see the module docstring)."""

    kind: str = "top"
    z_m: float | None = None
    inset_m: float = 0.0
    front_frac: float = 1.0
    clearance_m: float = math.inf
    count: int = 1
    bottom_m: float = 0.0
    board_m: float = 0.02


@dataclass(frozen=True)
class ClassInfo:
    """A class with inheritance resolved (or an instance with overrides applied)."""

    name: str
    ancestors: tuple[str, ...]
    abstract: bool = False
    parents: dict = field(default_factory=dict)
    children: tuple[str, ...] = ()
    can_support: bool = True
    can_be_supported: bool = True
    orientation: dict = field(default_factory=dict)
    size_m: tuple[float, float, float] | None = None
    footprint: str = "rect"
    surfaces: tuple[SurfaceSpec, ...] = ()
    color_rgb: tuple[float, float, float] | None = None
    centred_on: tuple[str, ...] = ()


def _parse_row(where: str, v) -> Row:
    if not isinstance(v, dict) or not set(v) <= {"front", "up", "gap_m"}:
        raise SemanticsError(f"{where}: `row` must be {{front: -x, up: +y, gap_m: 0.002}}, got {v!r}")
    front, up = v.get("front", "+y"), v.get("up", "+z")
    for name, a in (("front", front), ("up", up)):
        if a not in AXES:
            raise SemanticsError(f"{where}: row `{name}` must be one of {', '.join(AXES)}, got {a!r}")
    if front[1] == up[1]:
        raise SemanticsError(f"{where}: row `front` {front} and `up` {up} are parallel; name two different axes")
    try:
        gap = float(v.get("gap_m", 0.002))
    except (TypeError, ValueError):
        gap = -1.0
    if not (0 <= gap < 1):
        raise SemanticsError(f"{where}: row `gap_m` must be a length in metres >= 0, got {v.get('gap_m')!r}")
    return Row(front, up, gap)


def _parse_orientation(where: str, v) -> Orientation:
    if v == "free" or v is None:
        return Orientation(None, 0.0)
    if not isinstance(v, dict) or not set(v) <= {"offsets_deg", "jitter_deg", "row"}:
        raise SemanticsError(
            f"{where}: orientation must be \"free\" or {{offsets_deg: [...], jitter_deg: x, row: {{...}}}}, got {v!r}")
    offs = v.get("offsets_deg", [0.0])
    if isinstance(offs, (int, float)):
        offs = [offs]
    try:
        offsets = tuple(math.radians(float(o)) for o in offs)
        jitter = math.radians(float(v.get("jitter_deg", 0.0)))
    except (TypeError, ValueError):
        raise SemanticsError(f"{where}: orientation offsets_deg and jitter_deg must be numbers, got {v!r}") from None
    if not offsets:
        raise SemanticsError(f"{where}: orientation offsets_deg must not be empty; use \"free\" for any yaw")
    return Orientation(offsets, jitter, None if v.get("row") is None else _parse_row(where, v["row"]))


def _parse_surface(where: str, v) -> SurfaceSpec:
    if not isinstance(v, dict) or v.get("kind", "top") not in SURFACE_KINDS:
        raise SemanticsError(f"{where}: each surface must be a mapping with kind one of {SURFACE_KINDS}, got {v!r}")
    allowed = set(SurfaceSpec.__dataclass_fields__)
    bad = set(v) - allowed
    if bad:
        raise SemanticsError(f"{where}: unknown surface field(s) {sorted(bad)}; allowed: {sorted(allowed)}")
    kw = dict(v)
    try:
        for k in ("z_m", "inset_m", "front_frac", "clearance_m", "bottom_m", "board_m"):
            if kw.get(k) is not None:
                kw[k] = float(kw[k])
        if "count" in kw:
            kw["count"] = int(kw["count"])
    except (TypeError, ValueError):
        raise SemanticsError(f"{where}: surface fields must be numbers, got {v!r}") from None
    s = SurfaceSpec(**kw)
    if s.count < 1 or not (0 < s.front_frac <= 1) or s.inset_m < 0:
        raise SemanticsError(f"{where}: surface needs count >= 1, 0 < front_frac <= 1, inset_m >= 0, got {v!r}")
    return s


class SemanticDB:
    """Classes, their relations and scenarios (paper section 3.3.1, with inheritance).

    Parameters
    ----------
    data : dict
        ``{"classes": {...}, "scenarios": {...}}`` as described in the module docstring.

    >>> db = SemanticDB({"classes": {"surface": {"abstract": True}, "table": {"is_a": "surface"},
    ...                              "cup": {"parents": {"surface": 1}}}})
    >>> db.may_rest_directly("cup", "table"), db.may_rest_directly("table", "cup")
    (True, False)
    """

    def __init__(self, data: dict):
        if not isinstance(data, dict) or not isinstance(data.get("classes"), dict):
            raise SemanticsError("semantics: expected a mapping with a `classes:` mapping of class name -> fields")
        self._raw = {}
        for name, spec in data["classes"].items():
            spec = spec or {}
            if not isinstance(spec, dict):
                raise SemanticsError(f"class `{name}`: must be a mapping of fields, got {type(spec).__name__}")
            bad = set(spec) - CLASS_FIELDS
            if bad:
                raise SemanticsError(f"class `{name}`: unknown field(s) {sorted(bad)}; allowed: {sorted(CLASS_FIELDS)}")
            self._raw[str(name)] = spec
        self.scenarios: dict[str, dict[str, dict[str, float]]] = {}
        for sname, table in (data.get("scenarios") or {}).items():
            t = {}
            for cls, weights in (table or {}).items():
                if cls not in self._raw:
                    raise SemanticsError(f"scenario `{sname}`: unknown class `{cls}`; define it under `classes:`")
                t[cls] = self._weights(f"scenario `{sname}`, class `{cls}`", weights)
            self.scenarios[normalise_name(sname)] = t
        self._cache: dict[str, ClassInfo] = {}
        for name in self._raw:
            self.info(name)

    # --- resolution ---------------------------------------------------------------

    def _weights(self, where: str, weights) -> dict[str, float]:
        if not isinstance(weights, dict):
            raise SemanticsError(f"{where}: parents must map class -> weight, got {weights!r}")
        out = {}
        for k, w in weights.items():
            if k not in self._raw:
                raise SemanticsError(f"{where}: unknown parent class `{k}`")
            try:
                w = float(w)
            except (TypeError, ValueError):
                raise SemanticsError(f"{where}: weight of `{k}` must be a number, got {w!r}") from None
            if not (w >= 0 and math.isfinite(w)):
                raise SemanticsError(f"{where}: weight of `{k}` must be finite and >= 0, got {w}")
            out[k] = w
        return out

    def _mro(self, name: str, stack=()) -> list[str]:
        if name in stack:
            raise SemanticsError(f"class `{name}`: inheritance cycle {' -> '.join((*stack, name))}")
        isa = self._raw[name].get("is_a", [])
        isa = [isa] if isinstance(isa, str) else list(isa)
        order = [name]
        for p in isa:
            if p not in self._raw:
                raise SemanticsError(f"class `{name}`: is_a names unknown class `{p}`")
            for a in self._mro(p, (*stack, name)):
                if a not in order:
                    order.append(a)
        return order

    def info(self, name: str) -> ClassInfo:
        """The class ``name`` with inheritance resolved.

        Raises
        ------
        UnknownClassError
            When ``name`` is not defined.
        """
        if name in self._cache:
            return self._cache[name]
        if name not in self._raw:
            known = ", ".join(sorted(n for n in self._raw if not self._raw[n].get("abstract")))
            raise UnknownClassError(
                f"unknown class `{name}`; known classes: {known}. Add it under `classes:` in the semantics YAML"
            )
        mro = self._mro(name)
        where = f"class `{name}`"

        def first(f, default):
            for a in mro:
                if f in self._raw[a]:
                    return self._raw[a][f]
            return default

        parents: dict[str, float] = {}
        orient_raw: dict = {}
        for a in reversed(mro):
            parents.update(self._weights(f"class `{a}`", self._raw[a].get("parents") or {}))
            o = self._raw[a].get("orientation") or {}
            if not isinstance(o, dict):
                raise SemanticsError(f"class `{a}`: orientation must map parent class -> spec, got {o!r}")
            orient_raw.update(o)
        orientation = {}
        for k, v in orient_raw.items():
            if k not in self._raw:
                raise SemanticsError(f"{where}: orientation names unknown class `{k}`")
            orientation[k] = _parse_orientation(f"{where}, orientation for `{k}`", v)
        children = tuple(first("children", []) or [])
        for c in children:
            if c not in self._raw:
                raise SemanticsError(f"{where}: children names unknown class `{c}`")
        flags = {}
        for f in ("can_support", "can_be_supported"):
            v = first(f, True)
            if not isinstance(v, bool):
                raise SemanticsError(f"{where}: `{f}` must be true or false, got {v!r}")
            flags[f] = v
        size = first("size_m", None)
        if size is not None:
            size = self._size(where, size)
        fp = first("footprint", "rect")
        if fp not in FOOTPRINTS:
            raise SemanticsError(f"{where}: footprint must be one of {FOOTPRINTS}, got {fp!r}")
        surfaces = first("surfaces", []) or []
        if not isinstance(surfaces, list):
            raise SemanticsError(f"{where}: surfaces must be a list, got {surfaces!r}")
        col = first("color_rgb", None)
        centred = first("centred_on", []) or []
        centred = [centred] if isinstance(centred, str) else list(centred)
        for c in centred:
            if c not in self._raw:
                raise SemanticsError(f"{where}: centred_on names unknown class `{c}`")
        info = ClassInfo(
            name=name,
            ancestors=tuple(mro),
            abstract=bool(self._raw[name].get("abstract", False)),
            parents=parents,
            children=children,
            orientation=orientation,
            size_m=size,
            footprint=fp,
            surfaces=tuple(_parse_surface(f"{where}, surfaces[{i}]", s) for i, s in enumerate(surfaces)),
            color_rgb=None if col is None else tuple(float(c) for c in col),
            centred_on=tuple(centred),
            **flags,
        )
        self._cache[name] = info
        return info

    @staticmethod
    def _size(where, size) -> tuple[float, float, float]:
        try:
            s = tuple(float(v) for v in size)
        except (TypeError, ValueError):
            s = ()
        if len(s) != 3 or not all(v > 0 and math.isfinite(v) for v in s):
            raise SemanticsError(f"{where}: size_m must be three positive numbers (width, depth, height), got {size!r}")
        return s

    def instance(self, name: str, overrides: dict | None = None) -> ClassInfo:
        """Class defaults with an instance's overrides applied (section 3.3.3).

        ``overrides`` may set ``can_support``, ``can_be_supported``,
        ``orientation`` (merged per parent class), ``size_m``, ``footprint`` and
        ``surfaces``.

        Raises
        ------
        SemanticsError
            On an unknown override field or a bad value.
        """
        info = self.info(name)
        if not overrides:
            return info
        bad = set(overrides) - INSTANCE_FIELDS
        if bad:
            raise SemanticsError(
                f"instance of `{name}`: cannot override {sorted(bad)}; instance fields are {sorted(INSTANCE_FIELDS)}"
            )
        kw = {}
        where = f"instance of `{name}`"
        for f in ("can_support", "can_be_supported"):
            if f in overrides:
                if not isinstance(overrides[f], bool):
                    raise SemanticsError(f"{where}: `{f}` must be true or false, got {overrides[f]!r}")
                kw[f] = overrides[f]
        if "orientation" in overrides:
            o = dict(info.orientation)
            for k, v in overrides["orientation"].items():
                if k not in self._raw:
                    raise SemanticsError(f"{where}: orientation names unknown class `{k}`")
                o[k] = v if isinstance(v, Orientation) else _parse_orientation(f"{where}, orientation", v)
            kw["orientation"] = o
        if "size_m" in overrides:
            kw["size_m"] = self._size(where, overrides["size_m"])
        if "footprint" in overrides:
            if overrides["footprint"] not in FOOTPRINTS:
                raise SemanticsError(f"{where}: footprint must be one of {FOOTPRINTS}, got {overrides['footprint']!r}")
            kw["footprint"] = overrides["footprint"]
        if "surfaces" in overrides:
            kw["surfaces"] = tuple(_parse_surface(f"{where}, surfaces", s) for s in overrides["surfaces"])
        return replace(info, **kw)

    # --- relations ----------------------------------------------------------------

    @property
    def class_names(self) -> tuple[str, ...]:
        """Every defined class, abstract ones included."""
        return tuple(self._raw)

    def is_a(self, name: str, ancestor: str) -> bool:
        """Whether ``name`` is ``ancestor`` or inherits from it."""
        return ancestor in self.info(name).ancestors

    def match_key(self, name: str, keys) -> str | None:
        """The most specific of ``keys`` that ``name`` is a (None when none is)."""
        for a in self.info(name).ancestors:
            if a in keys:
                return a
        return None

    def may_rest_directly(self, cls: str | ClassInfo, host_cls: str | ClassInfo) -> bool:
        """Whether ``cls`` may rest on ``host_cls`` by the parent/child relations alone."""
        ci = cls if isinstance(cls, ClassInfo) else self.info(cls)
        hi = host_cls if isinstance(host_cls, ClassInfo) else self.info(host_cls)
        if any(a in ci.parents for a in hi.ancestors):
            return True
        return any(c in hi.children for c in ci.ancestors)

    def may_pile(self, obj: ClassInfo, under: ClassInfo) -> bool:
        """Whether object ``obj`` may rest on an already placed ``under`` (section 3.3.1).

        True when ``under`` is one of ``obj``'s parent classes (or ``obj`` one of
        its children), or when ``under`` can support others and ``obj`` can be
        supported by others.
        """
        return self.may_rest_directly(obj, under) or (under.can_support and obj.can_be_supported)

    def child_classes(self, host_cls: str) -> tuple[str, ...]:
        """Concrete classes that may rest on ``host_cls`` (what section 3.4.1 lists for a surface)."""
        return tuple(
            n for n in self._raw if not self.info(n).abstract and n != "floor" and self.may_rest_directly(n, host_cls)
        )

    def scenario(self, name: str | None) -> dict:
        """The weights table of scenario ``name`` (empty for None).

        Raises
        ------
        UnknownScenarioError
            When ``name`` is not defined.
        """
        if name is None:
            return {}
        key = normalise_name(name)
        if key not in self.scenarios:
            raise UnknownScenarioError(
                f"unknown scenario `{name}`; known scenarios: {', '.join(sorted(self.scenarios)) or '(none)'}. "
                "Add it under `scenarios:` in the semantics YAML"
            )
        return self.scenarios[key]

    def parent_weights(self, cls: str | ClassInfo, scenario: str | None = None) -> dict[str, float]:
        """Parent-class weights of ``cls`` under ``scenario`` (section 3.4.3).

        The class's own ``parents`` weights, overridden entry by entry by the
        scenario's table for the most specific ancestor of ``cls`` it names.
        """
        ci = cls if isinstance(cls, ClassInfo) else self.info(cls)
        w = dict(ci.parents)
        table = self.scenario(scenario)
        for a in reversed(ci.ancestors):
            if a in table:
                w.update(table[a])
        return w
