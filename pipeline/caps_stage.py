"""The CAPS stage: small objects on the furniture the floor-level solver laid out.

The furniture list's items split in two (:func:`split_furniture`): what
stands on the floor goes to the PBD layout; small objects (catalogue
``small: true``: books, plates, cups, ...) and anything put ``on:`` another
item (but not the items of a ``stack`` constraint, which the floor solver
piles up) are then placed by :mod:`synth.caps` on the surfaces of the placed
furniture (table tops, each shelf of a bookshelf, the floor), with the
semantic database (``pipeline/semantics.yaml`` plus the list's
``semantics:`` section) and an optional scenario. A one-line summary of what
happened goes into the layout report under ``caps``; what could not be placed
is listed under ``unplaced`` with its reason, like the floor solver's.

Item fields become :class:`synth.caps.PlaceRequest` fields: ``on`` (ids, or
``floor``; none = wherever the scenario's weights send the class), ``size``,
and the list's ``near`` / ``away`` constraints whose subject is a small object
become CAPS ``NEAR`` (within ``max``) and ``AWAY`` (beyond ``min``)
proximity constraints; other constraint types on small objects are not used
and are named in the report (``caps.ignored_constraints``).

>>> sorted(PRESETS)
['default']
"""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np

from pipeline.scene import Floor, Placement

__all__ = [
    "PRESETS",
    "split_furniture",
    "caps_semantics",
    "support_objects",
    "caps_requests",
    "place_small_objects",
    "turned_mesh_axes",
]

PRESETS = {
    "default": {
        "shade_jitter": 0.12,  # small objects of one entry vary this much in brightness (books on a shelf)
    },
}


# --- the list, split ---------------------------------------------------------------


def split_furniture(furniture):
    """The floor-standing part of a furniture list, and the items CAPS places.

    Parameters
    ----------
    furniture : pipeline.furniture.FurnitureList

    Returns
    -------
    floor_list : FurnitureList
        The same list without the CAPS items, and without the constraints
        that name one of them (those go to :func:`caps_requests`).
    caps_items : tuple of FurnitureItem
        Items with ``on_surface`` true, in list order, except those a
        ``stack`` constraint names: a stack (books on an ottoman) is the floor
        solver's vertical stacking, so its items stay with the floor solver
        unless one of them is put ``on`` something explicitly.
    """
    stacks = _stack_components(furniture)
    by_id = {it.id: it for it in furniture.items}
    stacked = {i for comp in stacks for i in comp if all(by_id[m].on in (None, ("floor",)) for m in comp)}
    caps = tuple(it for it in furniture.items if it.on_surface and it.id not in stacked)
    caps_ids = {it.id for it in caps}
    keep = tuple(it for it in furniture.items if it.id not in caps_ids)
    cons = tuple(c for c in furniture.constraints if not any(i in caps_ids for ids in c.refs.values() for i in ids))
    return dataclasses.replace(furniture, items=keep, constraints=cons), caps


def _stack_components(furniture) -> list[set]:
    """The ids of each pile the list's ``stack`` constraints build (subject on target, chains joined)."""
    comps: list[set] = []
    for c in furniture.constraints:
        if c.type != "stack":
            continue
        pair = set(c.refs["subject"]) | set(c.refs["target"])
        touching = [k for k in comps if k & pair]
        for k in touching:
            comps.remove(k)
            pair |= k
        comps.append(pair)
    return comps


def caps_semantics(furniture):
    """The semantic database for a list: shipped defaults, the list's ``semantics:``, and its own classes.

    Furniture classes the database does not know (custom classes, catalogue
    classes such as ``bench``) are added as ``surface`` when the catalogue
    says their top holds things, else as plain ``furniture``; a custom small
    class put ``on`` an item is added as a ``small_object`` that may rest on
    that item's class.

    Returns
    -------
    synth.caps.SemanticDB

    Raises
    ------
    pipeline.semantics_io.SemanticsFileError
        When the merged database does not validate.
    """
    from pipeline.semantics_io import load_semantics_db
    from synth.caps import SemanticDB

    base = load_semantics_db(*([dict(furniture.semantics)] if furniture.semantics else []))
    known = set(base.class_names)
    by_id = {it.id: it for it in furniture.items}
    extra: dict[str, dict] = {}
    for it in furniture.items:
        if it.cls in known or it.cls in extra:
            continue
        if it.on_surface:
            targets = sorted({by_id[t].cls for t in (it.on or ()) if t in by_id})
            extra[it.cls] = {"is_a": "small_object", "size_m": list(it.size_m),
                             **({"parents": {t: 1.0 for t in targets}} if targets else {})}
        else:
            extra[it.cls] = {"is_a": "surface" if it.surface else "furniture", "size_m": list(it.size_m)}
    if not extra:
        return base
    from pipeline.semantics_io import load_semantics

    data = load_semantics(*([dict(furniture.semantics)] if furniture.semantics else []), {"classes": extra})
    return SemanticDB(data)


# --- supports ---------------------------------------------------------------------


def support_objects(placements, db):
    """CAPS supporting objects for placed furniture.

    Parameters
    ----------
    placements : sequence of pipeline.scene.Placement
        Furniture laid out on the floor.
    db : synth.caps.SemanticDB
        Should define every placement's class (see :func:`caps_semantics`);
        placements of other classes are left out. Surfaces come from the
        database (the procedural meshes of :mod:`pipeline.meshes` draw their
        shelves at the same heights).

    Returns
    -------
    list of synth.caps.SupportObject
    """
    from synth.caps import SupportObject

    known = set(db.class_names)
    out = []
    for p in placements:
        if p.cls not in known:
            continue
        out.append(SupportObject(p.id, p.cls, tuple(float(v) for v in p.size_m), tuple(float(v) for v in p.pos_m),
                                 float(p.yaw_rad)))
    return out


# --- requests ---------------------------------------------------------------------


def _entries(items):
    """Consecutive items of one list entry (same ``where``, class, size and ``on``)."""
    groups: list[list] = []
    for it in items:
        g = groups[-1] if groups else None
        if g and (g[0].where, g[0].cls, g[0].size_m, g[0].on) == (it.where, it.cls, it.size_m, it.on):
            g.append(it)
        else:
            groups.append([it])
    return groups


def caps_requests(caps_items, constraints, placed_ids, *, floor_forbidden=()):
    """Placement requests for the CAPS items of a list.

    Parameters
    ----------
    caps_items : sequence of FurnitureItem
        From :func:`split_furniture`.
    constraints : sequence of ConstraintSpec
        The whole list's constraints; ``near`` and ``away`` ones whose subject
        is a CAPS item become proximity constraints.
    placed_ids : set of str
        Ids of the furniture the floor solver placed.
    floor_forbidden : sequence of shapely Polygon
        Floor zones no object may occupy (given to requests that may go on
        the floor).

    Returns
    -------
    requests : list of synth.caps.PlaceRequest
    skipped : dict
        ``{item id: reason}`` for items that cannot be requested (what they
        are ``on`` was not placed).
    ignored : list of str
        Constraints naming CAPS items that CAPS does not use, as
        ``"type at where"``.
    """
    from synth.caps import Away, Near, PlaceRequest

    caps_ids = {it.id for it in caps_items}
    near: dict[str, list] = {}
    away: dict[str, list] = {}
    ignored = []
    for c in constraints:
        subj = [i for i in c.refs.get("subject", ()) if i in caps_ids]
        named = [i for ids in c.refs.values() for i in ids if i in caps_ids]
        if not named:
            continue
        if c.type in ("near", "away") and subj:
            for s in subj:
                for t in c.refs.get("target", ()):
                    if t == s:
                        continue
                    if c.type == "near":
                        near.setdefault(s, []).append(Near(t, float(c.params.get("max_m", 1.0)), "gaussian"))
                    else:
                        away.setdefault(s, []).append(Away(t, float(c.params.get("min_m", 1.5))))
            continue
        ignored.append(f"{c.type} at {c.where}")
    requests, skipped = [], {}
    placed = set(placed_ids)
    for group in _entries(caps_items):
        head = group[0]
        on = head.on
        if on is not None and on != ("floor",):
            missing = [t for t in on if t not in placed and t != "floor"]
            on = tuple(t for t in on if t in placed or t == "floor")
            if not on:
                for it in group:
                    skipped[it.id] = f"what it goes on ({', '.join(missing)}) was not placed"
                continue
        # an entry's proximity constraints are the same for all its items; split only when they differ
        parts: list[list] = []
        for it in group:
            key = (tuple(near.get(it.id, ())), tuple(away.get(it.id, ())))
            if parts and parts[-1][0] == key:
                parts[-1][1].append(it.id)
            else:
                parts.append([key, [it.id]])
        for (nears, aways), pids in parts:
            requests.append(PlaceRequest(
                cls=head.cls,
                count=len(pids),
                on=None if on is None else ("floor" if on == ("floor",) else on),
                ids=tuple(pids),
                size_m=tuple(head.size_m),
                near=nears,
                away=aways,
                forbidden_m=tuple(floor_forbidden) if on is None or "floor" in on else (),
            ))
    return requests, skipped, ignored


# --- the stage --------------------------------------------------------------------


def _shade(rgb, oid: str, jitter: float):
    if rgb is None or jitter <= 0:
        return rgb
    u = int.from_bytes(hashlib.blake2s(oid.encode(), digest_size=4).digest(), "little") / 2**32
    k = 1.0 + jitter * (2 * u - 1)
    return tuple(float(min(1.0, max(0.0, c * k))) for c in rgb)


def turned_mesh_axes(mesh, mesh_front, mesh_up, axes):
    """A placement's ``mesh_front`` and ``mesh_up`` for an item CAPS turned by ``axes`` (None: not turned).

    ``axes`` names the item's own axes that face the placement's front and
    point up (:attr:`synth.caps.PlacedObject.axes`); an item with a ``mesh``
    file has its own axes given in the file's (``mesh_front``, ``mesh_up``,
    or the file type's defaults), so the two turns are composed.

    >>> turned_mesh_axes(None, None, None, ("-x", "+y"))
    ('-x', '+y')
    >>> turned_mesh_axes("book.glb", None, None, ("-x", "+y"))  # glTF: front +z, up +y
    ('+x', '+z')
    """
    if axes is None:
        return mesh_front, mesh_up
    if mesh is None:
        return axes
    from pipeline.meshes import AXES

    gltf = str(mesh).lower().endswith((".glb", ".gltf"))
    f = np.array(AXES[mesh_front or ("+z" if gltf else "+y")])
    u = np.array(AXES[mesh_up or ("+y" if gltf else "+z")])
    own = {"x": np.cross(f, u), "y": f, "z": u}  # the item's own axes in the file's

    def name(axis: str) -> str:
        v = own[axis[1]] * (1 if axis[0] == "+" else -1)
        return next(k for k, a in AXES.items() if np.array_equal(np.array(a), v))

    return name(axes[0]), name(axes[1])


def place_small_objects(furniture, floor_placements, floor: Floor, *, scenario: str | None = None, seed: int = 0,
                        keep_clear=(), conf: dict | None = None):
    """Place a list's small objects on the placed furniture with CAPS.

    Parameters
    ----------
    furniture : pipeline.furniture.FurnitureList
        The whole list (its CAPS items are picked out here).
    floor_placements : sequence of pipeline.scene.Placement
        What the floor-level solver placed.
    floor : pipeline.scene.Floor
        The floor is a surface too (its forbidden zones and ``keep_clear``
        are kept free).
    scenario : str, optional
        A scenario of the semantic database (``"after supper"``).
    seed : int
    keep_clear : sequence of shapely Polygon
    conf : dict, optional
        A :data:`PRESETS` entry (default ``PRESETS["default"]``).

    Returns
    -------
    placements : list of pipeline.scene.Placement
        One per placed object, in list order, with ``support`` (the id of
        what it rests on: furniture, another small object, or ``"floor"``)
        and ``pos_m[2]`` its base height.
    report : dict
        ``placed``, ``unplaced`` (ids), ``unplaced_reasons``, ``scenario``,
        ``surfaces`` (how many support surfaces there were), ``on``
        (id -> surface id), ``ignored_constraints``.

    Raises
    ------
    synth.caps.CapsError
        An unknown scenario or class, or an item put ``on`` furniture its
        class may not rest on (the message says what to add to ``semantics:``).
    """
    from synth.caps import CapsLayout

    conf = {**PRESETS["default"], **(conf or {})}
    _, caps_items = split_furniture(furniture)
    db = caps_semantics(furniture)
    db.scenario(scenario)  # an unknown scenario fails even when there is nothing to place
    report = {"placed": 0, "unplaced": [], "unplaced_reasons": {}, "scenario": scenario, "surfaces": 0, "on": {},
              "ignored_constraints": []}
    if not caps_items:
        return [], report
    supports = support_objects(floor_placements, db)
    forbidden = tuple(floor.forbidden) + tuple(keep_clear)
    requests, skipped, ignored = caps_requests(caps_items, furniture.constraints, {p.id for p in floor_placements},
                                               floor_forbidden=forbidden)
    layout = CapsLayout(db, supports, floor_polygon=floor.polygon, scenario=scenario, seed=seed)
    res = layout.place(requests)
    by_id = {it.id: it for it in caps_items}
    done = {p.id: p for p in res.placements}
    out = []
    for it in caps_items:
        p = done.get(it.id)
        if p is None:
            continue
        it = by_id[p.id]
        front, up = turned_mesh_axes(it.mesh, it.mesh_front, it.mesh_up, p.axes)
        out.append(Placement(
            id=p.id, cls=p.cls, size_m=p.size_m, pos_m=p.pos_m, yaw_rad=p.yaw_rad,
            color_rgb=_shade(it.color_rgb, p.id, float(conf["shade_jitter"])),
            mesh=it.mesh, support=p.support, mesh_front=front, mesh_up=up,
        ))
        report["on"][p.id] = p.surface_id
    reasons = dict(skipped)
    reasons.update({u.id: u.reason for u in res.unplaced})
    report.update(placed=len(out), unplaced=[it.id for it in caps_items if it.id in reasons],
                  unplaced_reasons={k: reasons[k] for k in (it.id for it in caps_items) if k in reasons},
                  surfaces=len(layout.surfaces), ignored_constraints=ignored)
    return out, report
