"""Placement requests from plain dicts (a furniture YAML's ``objects:`` list, parsed by pipeline).

Each item::

    {class: book, count: 100, on: bookshelf_1}            # "put N objects of class C on surface S"
    {class: cup, count: 4, on: [table_1, counter_1]}      # on any of these (by surface area)
    {class: plate, count: 8}                              # wherever the scenario sends plates
    {class: fork, near: [{anchor: plate_1, distance_m: 0.15, density: directional, direction_deg: 90}]}
    {class: cup, on: desk_1, away: [{anchor: laptop_1, distance_m: 0.2}], overrides: {can_support: true}}

Fields: ``class`` (or ``cls``), ``count`` (default 1), ``on``, ``ids``,
``size_m``, ``overrides``, ``exact_xy_m``, ``yaw_deg`` or ``yaw_rad``,
``container_m`` and ``forbidden_m`` (lists of polygons, each a list of
``[x, y]`` in the floor frame), ``near``, ``away``, ``secondary``.
"""

from __future__ import annotations

import math

import shapely

from synth.caps.objects import PlaceRequest
from synth.caps.planning import Away, Near, RequestError

__all__ = ["request_from_dict", "requests_from_dicts"]

FIELDS = frozenset({"class", "cls", "count", "on", "ids", "size_m", "overrides", "exact_xy_m", "yaw_deg", "yaw_rad",
                    "container_m", "forbidden_m", "near", "away", "secondary"})
DENSITIES = ("uniform", "gaussian", "directional")


def _polys(where, v):
    try:
        out = tuple(shapely.Polygon([(float(x), float(y)) for x, y in ring]) for ring in v)
    except (TypeError, ValueError):
        raise RequestError(f"{where}: must be a list of polygons, each a list of [x, y] points in metres") from None
    for p in out:
        if not p.is_valid or p.area <= 0:
            raise RequestError(f"{where}: polygon {list(p.exterior.coords)[:-1]} is not a simple polygon with area")
    return out


def request_from_dict(item: dict, where: str = "objects[0]") -> PlaceRequest:
    """One :class:`PlaceRequest` from a dict (see the module docstring).

    Raises
    ------
    RequestError
        Naming ``where`` and the bad field.

    >>> request_from_dict({"class": "book", "count": 100, "on": "bookshelf_1"}).count
    100
    """
    if not isinstance(item, dict):
        raise RequestError(f"{where}: must be a mapping like {{class: book, count: 3, on: desk_1}}, got {item!r}")
    bad = set(item) - FIELDS
    if bad:
        raise RequestError(f"{where}: unknown field(s) {sorted(bad)}; allowed: {sorted(FIELDS)}")
    cls = item.get("class", item.get("cls"))
    if not isinstance(cls, str) or not cls:
        raise RequestError(f"{where}: needs `class:` (a class of the semantic database)")
    kw: dict = {"cls": cls}
    count = item.get("count", 1)
    if isinstance(count, bool) or not isinstance(count, int) or count < 0:
        raise RequestError(f"{where}: `count` must be a whole number >= 0, got {count!r}")
    kw["count"] = count
    if item.get("on") is not None:
        on = item["on"]
        kw["on"] = tuple(str(v) for v in on) if isinstance(on, (list, tuple)) else str(on)
    if item.get("ids") is not None:
        kw["ids"] = tuple(str(i) for i in item["ids"])
    if item.get("size_m") is not None:
        kw["size_m"] = tuple(item["size_m"])
    if item.get("overrides"):
        if not isinstance(item["overrides"], dict):
            raise RequestError(f"{where}: `overrides` must be a mapping of class fields")
        kw["overrides"] = dict(item["overrides"])
    if item.get("exact_xy_m") is not None:
        try:
            x, y = (float(v) for v in item["exact_xy_m"])
        except (TypeError, ValueError):
            raise RequestError(f"{where}: `exact_xy_m` must be [x, y] in metres, got {item['exact_xy_m']!r}") from None
        kw["exact_xy_m"] = (x, y)
    if "yaw_deg" in item and "yaw_rad" in item:
        raise RequestError(f"{where}: give `yaw_deg` or `yaw_rad`, not both")
    for k, conv in (("yaw_deg", math.radians), ("yaw_rad", float)):
        if item.get(k) is not None:
            try:
                kw["yaw_rad"] = float(conv(float(item[k])))
            except (TypeError, ValueError):
                raise RequestError(f"{where}: `{k}` must be a number, got {item[k]!r}") from None
    for k in ("container_m", "forbidden_m"):
        if item.get(k):
            kw[k] = _polys(f"{where}.{k}", item[k])
    near = []
    for i, n in enumerate(item.get("near") or []):
        w = f"{where}.near[{i}]"
        if not isinstance(n, dict) or "anchor" not in n or "distance_m" not in n:
            raise RequestError(f"{w}: needs `anchor` (an object id) and `distance_m`")
        extra = set(n) - {"anchor", "distance_m", "density", "sigma_m", "direction_deg", "kappa"}
        if extra:
            raise RequestError(f"{w}: unknown field(s) {sorted(extra)}")
        density = n.get("density", "uniform")
        if density not in DENSITIES:
            raise RequestError(f"{w}: `density` must be one of {DENSITIES}, got {density!r}")
        try:
            near.append(Near(str(n["anchor"]), float(n["distance_m"]), density,
                             None if n.get("sigma_m") is None else float(n["sigma_m"]),
                             float(n.get("direction_deg", 0.0)), float(n.get("kappa", 4.0))))
        except (TypeError, ValueError):
            raise RequestError(f"{w}: distance_m, sigma_m, direction_deg and kappa must be numbers") from None
    away = []
    for i, a in enumerate(item.get("away") or []):
        w = f"{where}.away[{i}]"
        if not isinstance(a, dict) or set(a) != {"anchor", "distance_m"}:
            raise RequestError(f"{w}: needs exactly `anchor` (an object id) and `distance_m`")
        try:
            away.append(Away(str(a["anchor"]), float(a["distance_m"])))
        except (TypeError, ValueError):
            raise RequestError(f"{w}: `distance_m` must be a number") from None
    kw["near"], kw["away"] = tuple(near), tuple(away)
    if item.get("secondary"):
        try:
            kw["secondary"] = {str(k): float(v) for k, v in item["secondary"].items()}
        except (AttributeError, TypeError, ValueError):
            raise RequestError(f"{where}: `secondary` must map object id -> weight") from None
    return PlaceRequest(**kw)


def requests_from_dicts(items, where: str = "objects") -> list[PlaceRequest]:
    """:func:`request_from_dict` for each item of a list."""
    if not isinstance(items, (list, tuple)):
        raise RequestError(f"{where}: must be a list of requests, got {type(items).__name__}")
    return [request_from_dict(it, f"{where}[{i}]") for i, it in enumerate(items)]
