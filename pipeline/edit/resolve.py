"""Re-solving a layout after a user's edit: the dropped piece pinned, the others settling, piles carried along.

What CAPS calls direct user manipulation (section 3.4.4) on top of the
run's own stages:

- A floor-standing piece dropped at a pose is pinned there and the floor
  solver (:func:`synth.solve_layout`, fed by :func:`pipeline.layout.layout_items`
  exactly as in a run) starts from the current layout: the other pieces
  settle under the list's constraints. When that leaves an overlap, a
  second solve from there with the hard constraints alone (collisions,
  the floor, the forbidden zones) pushes the pieces apart, as CAPS keeps
  collision detection on while semantic constraints are off.
- What rests on a floor-standing piece that moved comes along rigidly
  (:func:`synth.caps.piles.dependents`, :func:`synth.caps.piles.rigid_motion`,
  the grouping of ``CapsLayout.move_support``).
- A small object (support not the floor) is moved by CAPS itself
  (:func:`move_small_object`): the scene as it stands becomes a live
  :class:`synth.caps.CapsLayout` (:func:`caps_layout_of`, semantic
  constraints off, collisions and the dependency graph on); the object is
  taken out of its pile (:meth:`CapsLayout.remove`: what rested on it falls
  onto what is now below it) and dropped at the new spot on the same
  surface (an exact :class:`synth.caps.PlaceRequest`: onto the books there
  when it lands on a pile). A pose off the top it stands on, or where CAPS
  finds no safe, stable rest, is refused (:class:`EditRefused`), nothing
  changes.
- A floor covering (a rug) lies under furniture and collides with none: it
  is put where it was dropped.

>>> from pipeline.scene import Placement
>>> table = Placement("t", "coffee_table", (1.0, 0.6, 0.4), (0.0, 0.0, 0.0), 0.0, support="floor")
>>> book = Placement("b", "book", (0.2, 0.15, 0.03), (0.3, 0.0, 0.4), 0.0, support="t")
>>> moved = carry_piles([table, book], {"t": (1.0, 2.0, 0.0)})
>>> [p.pos_m.round(3).tolist() for p in moved]
[[1.0, 2.0, 0.0], [1.3, 2.0, 0.4]]
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from pipeline.errors import ArlayoutError
from pipeline.scene import Floor, Placement, replace

__all__ = ["EditRefused", "Resolved", "carry_piles", "caps_layout_of", "move_small_object", "resolve_drop",
           "resolve_layout", "FLOOR_SUPPORTS"]

FLOOR_SUPPORTS = (None, "", "floor")


class EditRefused(ArlayoutError):
    """An edit that cannot be carried out: an unknown piece, a pose off its support."""


@dataclass
class Resolved:
    """What a re-solve gives.

    Attributes
    ----------
    placements : list of Placement
        Every placement, in the order given.
    moved : list of str
        Ids whose pose changed.
    report : dict
        ``collisions``, ``out_of_floor``, ``in_forbidden`` of the floor
        solver's exact check, and ``passes`` (1, or 2 with the hard-only pass).
    seconds : dict
        ``solve`` and ``total``.
    """

    placements: list[Placement]
    moved: list[str]
    report: dict = field(default_factory=dict)
    seconds: dict = field(default_factory=dict)


def _pose(p: Placement) -> tuple[float, float, float]:
    return float(p.pos_m[0]), float(p.pos_m[1]), float(p.yaw_rad)


def _over_map(placements) -> dict[str, set]:
    over: dict[str, set] = {}
    for p in placements:
        if p.support not in FLOOR_SUPPORTS:
            over.setdefault(p.support, set()).add(p.id)
    return over


def carry_piles(placements: Sequence[Placement], new_poses: dict, *, dz_m: dict | None = None) -> list[Placement]:
    """Set the poses of ``new_poses`` (id -> ``(x, y, yaw_rad)``) and carry what rests on each along rigidly.

    Parameters
    ----------
    placements : sequence of Placement
    new_poses : dict of str to (float, float, float)
        Floor-frame footprint centre, metres, and yaw, radians.
    dz_m : dict of str to float, optional
        A change of base height per moved id (default none), carried to its pile too.

    Returns
    -------
    list of Placement
        In the order given.
    """
    from synth.caps.piles import dependents, rigid_motion

    by_id = {p.id: p for p in placements}
    over = _over_map(placements)
    out = dict(by_id)
    dz_m = dz_m or {}
    for oid, pose in new_poses.items():
        old = by_id[oid]
        x, y, yaw = (float(v) for v in pose)
        dz = float(dz_m.get(oid, 0.0))
        out[oid] = replace(old, pos_m=(x, y, float(old.pos_m[2]) + dz), yaw_rad=math.remainder(yaw, 2.0 * math.pi))
        pile = [d for d in dependents(over, [oid]) if d not in new_poses]
        if not pile:
            continue
        xy = np.array([by_id[d].pos_m[:2] for d in pile])
        yaws = np.array([by_id[d].yaw_rad for d in pile])
        nxy, nyaw = rigid_motion(xy, yaws, _pose(old), (x, y, yaw))
        for k, d in enumerate(pile):
            q = by_id[d]
            out[d] = replace(q, pos_m=(float(nxy[k, 0]), float(nxy[k, 1]), float(q.pos_m[2]) + dz),
                             yaw_rad=math.remainder(float(nyaw[k]), 2.0 * math.pi))
    return [out[p.id] for p in placements]


def _changed(a: Placement, b: Placement) -> bool:
    return bool(np.any(np.abs(a.pos_m - b.pos_m) > 1e-9) or abs(math.remainder(a.yaw_rad - b.yaw_rad, 2 * math.pi)) > 1e-9)


def _unsettled(report: dict) -> bool:
    return bool(report.get("collisions") or report.get("out_of_floor") or report.get("in_forbidden"))


def resolve_layout(furniture, placements: Sequence[Placement], floor: Floor, *, pins: dict | None = None,
                   keep_clear=(), seed: int = 0) -> Resolved:
    """Re-solve the floor-standing pieces from where they stand, ``pins`` (id -> pose) held fixed.

    Parameters
    ----------
    furniture : pipeline.furniture.FurnitureList
        The pieces of the scene (its constraints are the solver's); an item
        without a placement is a new piece to place.
    placements : sequence of Placement
        The current layout; a piece of the list that is not in it yet (a
        new one) starts on a free spot of the floor.
    floor : Floor
    pins : dict of str to (float, float, float), optional
        Floor-standing ids to hold at these poses (the dropped piece).
    keep_clear : sequence of shapely Polygon
        Zones no furniture may touch, besides the floor's forbidden ones.
    seed : int

    Returns
    -------
    Resolved
    """
    from synth import solve_layout

    from pipeline.caps_stage import split_furniture
    from pipeline.layout import layout_items

    t0 = time.perf_counter()
    pins = dict(pins or {})
    by_id = {p.id: p for p in placements}
    floor_list, _ = split_furniture(furniture)
    exclude = {it.id for it in floor_list.items if it.floor_covering}
    items, constraints, _, groups = layout_items(floor_list, exclude=exclude)
    items = [dataclasses.replace(li, pinned=tuple(float(v) for v in pins[li.id])) if li.id in pins else li for li in items]
    forbidden = tuple(floor.forbidden) + tuple(keep_clear)
    spot = floor.polygon.representative_point()
    pos = np.array([by_id[li.id].pos_m[:2] if li.id in by_id else (spot.x, spot.y) for li in items], dtype=np.float64)
    yaw = np.array([by_id[li.id].yaw_rad if li.id in by_id else 0.0 for li in items], dtype=np.float64)
    passes, report, t_solve = 0, {"collisions": 0, "out_of_floor": 0, "in_forbidden": 0}, 0.0
    new_poses: dict[str, tuple] = {}
    if items:
        walls = floor.wall_segments_m()
        kw = dict(forbidden=forbidden, groups=groups, seed=seed, starts=1, restarts=0, on_failure="report")
        res = solve_layout(items, floor.polygon, walls, constraints=constraints, init=(pos, yaw), **kw)
        passes = 1
        if _unsettled(res.report):  # the list's constraints off: only the hard ones, from where the pieces are
            res = solve_layout(items, floor.polygon, walls, constraints=(), init=(res.pos_m, res.yaw_rad), **kw)
            passes = 2
        if _unsettled(res.report):  # boxed in where they stand: fresh starts round the pinned piece
            kw.update(starts=4, restarts=2)
            res = solve_layout(items, floor.polygon, walls, constraints=constraints, **kw)
            passes = 3
        t_solve = res.seconds.get("total", 0.0) if isinstance(res.seconds, dict) else 0.0
        report = {k: res.report.get(k, 0) for k in ("collisions", "out_of_floor", "in_forbidden")}
        for k, li in enumerate(items):
            new_poses[li.id] = (float(res.pos_m[k, 0]), float(res.pos_m[k, 1]), float(res.yaw_rad[k]))
    for oid, pose in pins.items():  # a pinned rug is not in the solve
        new_poses.setdefault(oid, tuple(float(v) for v in pose))
    known = list(placements)
    for li in items:  # new pieces get a placement first, so that poses can be set
        if li.id not in by_id:
            it = furniture.item(li.id)
            known.append(Placement(it.id, it.cls, it.size_m, (0.0, 0.0, 0.0), 0.0, it.color_rgb, it.mesh, "floor",
                                   mesh_front=it.mesh_front, mesh_up=it.mesh_up))
    moved_poses = {oid: pose for oid, pose in new_poses.items()
                   if oid not in by_id or _pose(by_id[oid]) != tuple(pose)}
    out = carry_piles(known, moved_poses)
    before = {p.id: p for p in known}
    moved = [p.id for p in out if p.id not in by_id or _changed(before[p.id], p)]
    report["passes"] = passes
    return Resolved(out, moved, report, {"solve": round(t_solve, 5), "total": round(time.perf_counter() - t0, 5)})


def resolve_drop(furniture, placements: Sequence[Placement], floor: Floor, moved_id: str, xy_m, yaw_rad: float, *,
                 keep_clear=(), seed: int = 0) -> Resolved:
    """The layout after ``moved_id`` was dropped at ``xy_m`` turned to ``yaw_rad``.

    A floor-standing piece is pinned there and the rest re-solved
    (:func:`resolve_layout`); a floor covering is only moved (what rests on
    it comes along); a small object is moved by CAPS on the surface its pile
    stands on, out from under what rested on it (:func:`move_small_object`;
    refused when it would not rest on that top).

    Raises
    ------
    EditRefused
        ``moved_id`` is not placed, or a small object would leave its top or
        find no safe, stable rest there.
    """
    from pipeline.rerender import check_supports

    by_id = {p.id: p for p in placements}
    if moved_id not in by_id:
        raise EditRefused(f"`{moved_id}` is not in the scene; it has {', '.join(sorted(by_id)) or 'nothing'}")
    p = by_id[moved_id]
    pose = (float(xy_m[0]), float(xy_m[1]), float(yaw_rad))
    t0 = time.perf_counter()
    covering = _is_covering(furniture, p)
    if p.support in FLOOR_SUPPORTS and not covering:
        return resolve_layout(furniture, placements, floor, pins={moved_id: pose}, keep_clear=keep_clear, seed=seed)
    if p.support not in FLOOR_SUPPORTS:
        base = _base_of(by_id, p)  # alone, straight on the surface its pile stands on: does it stay on that top?
        alone = [replace(q, pos_m=(*pose[:2], float(base.pos_m[2])), yaw_rad=pose[2], support=base.support)
                 if q.id == moved_id else q for q in placements]
        off, problems = check_supports(alone)
        if moved_id in off:
            mine = [m for m in problems if m.startswith(f"`{moved_id}`")] or problems
            raise EditRefused(f"`{moved_id}` cannot go there: " + "; ".join(mine)
                              + "; drop it within the top it rests on")
        out = move_small_object(furniture, placements, floor, moved_id, pose, seed=seed)
    else:
        out = carry_piles(placements, {moved_id: pose})
    moved = [q.id for q, o in zip(placements, out) if _changed(q, o) or q.support != o.support]
    return Resolved(out, moved, {"collisions": 0, "out_of_floor": 0, "in_forbidden": 0, "passes": 0},
                    {"solve": 0.0, "total": round(time.perf_counter() - t0, 5)})


def _is_covering(furniture, p: Placement) -> bool:
    try:
        return bool(furniture.item(p.id).floor_covering)
    except KeyError:
        from pipeline.furniture import load_catalogue

        cat = load_catalogue()
        return p.cls in cat and bool(cat[p.cls].floor_covering)


def _base_of(by_id: dict, p: Placement) -> Placement:
    """The object at the bottom of ``p``'s pile: the one resting on a floor-standing piece (or the floor)."""
    seen = {p.id}
    while p.support not in FLOOR_SUPPORTS and p.support in by_id and by_id[p.support].support not in FLOOR_SUPPORTS:
        p = by_id[p.support]
        if p.id in seen:  # a cycle in hand-edited supports: stop where it closes
            break
        seen.add(p.id)
    return p


def caps_layout_of(furniture, placements: Sequence[Placement], floor: Floor, *, seed: int = 0):
    """The scene as it stands as a live CAPS layout, for direct manipulation (section 3.4.4).

    Floor-standing pieces become supporting objects; each small object is
    placed again at its exact pose and yaw on the surface its pile stands on
    (the one of its base object's owner nearest its height), lowest first, so
    that CAPS rebuilds its dependency graph (what rests on what). No
    semantic constraint (near, away) is given: while a user drags, only
    collisions, support and stability count.

    Parameters
    ----------
    furniture : pipeline.furniture.FurnitureList
    placements : sequence of Placement
    floor : Floor

    Returns
    -------
    layout : synth.caps.CapsLayout
    surface_of : dict of str to str
        Small object id -> CAPS surface id (its pile's, placed or not).
    failed : dict of str to str
        Small object id -> why CAPS could not take it up where it stands
        (it is not in ``layout``).
    """
    from synth.caps import CapsError, CapsLayout, PlaceRequest

    from pipeline.caps_stage import caps_semantics, split_furniture, support_objects

    by_id = {p.id: p for p in placements}
    _, caps_items = split_furniture(furniture)
    small_ids = {it.id for it in caps_items} | {p.id for p in placements if p.support not in FLOOR_SUPPORTS}
    db = caps_semantics(furniture)
    lay = CapsLayout(db, support_objects([p for p in placements if p.id not in small_ids], db),
                     floor_polygon=floor.polygon, seed=seed)
    order = sorted((k, p) for k, p in enumerate(placements) if p.id in small_ids)
    order.sort(key=lambda kp: (float(kp[1].pos_m[2]), kp[0]))
    surface_of, failed = {}, {}
    for _, p in order:
        base = _base_of(by_id, p)
        owner = "floor" if base.support in FLOOR_SUPPORTS else base.support
        surfs = [s for s in lay.surfaces.values() if s.owner_id == owner]
        if not surfs:
            failed[p.id] = f"`{owner}` has no surface CAPS knows"
            continue
        s = min(surfs, key=lambda s: abs(s.z_m - float(base.pos_m[2])))
        surface_of[p.id] = s.id
        req = PlaceRequest(p.cls, 1, on=s.id, ids=(p.id,), size_m=tuple(float(v) for v in p.size_m),
                           exact_xy_m=(float(p.pos_m[0]), float(p.pos_m[1])), yaw_rad=float(p.yaw_rad))
        try:
            res = lay.place([req])
        except CapsError as e:
            failed[p.id] = str(e)
            continue
        if res.unplaced:
            failed[p.id] = res.unplaced[0].reason
    return lay, surface_of, failed


def move_small_object(furniture, placements: Sequence[Placement], floor: Floor, oid: str, pose, *,
                      seed: int = 0) -> list[Placement]:
    """Move small object ``oid`` to ``pose`` (``(x, y, yaw_rad)``) on its surface, CAPS's way.

    It is taken out from under what rested on it, which re-settles onto
    what is now below (``CapsLayout.remove``), then dropped at ``pose``
    (an exact request: it rests on whatever is there, a book on a pile of
    books). Nothing else moves.

    Returns
    -------
    list of Placement
        In the order given: ``oid`` and its former pile with their new
        poses and supports, the rest as they were.

    Raises
    ------
    EditRefused
        When CAPS cannot take up the pile as it stands, or finds no stable
        rest for what was on it or no safe, stable spot at ``pose``.
    """
    from synth.caps import PlaceRequest

    lay, surface_of, failed = caps_layout_of(furniture, placements, floor, seed=seed)
    pile = [oid] if oid in failed or oid not in surface_of else lay.pile(oid)
    bad = {i: failed[i] for i in pile if i in failed}
    if bad:
        raise EditRefused(f"`{oid}` cannot be moved: CAPS cannot take up its pile as it stands ("
                          + "; ".join(f"`{i}`: {why}" for i, why in bad.items()) + ")")
    p = next(q for q in placements if q.id == oid)
    gone = lay.remove(oid)  # what rested on it re-settles (or, rarely, finds no stable place: then refused)
    # what CAPS could not take up on that surface still takes room there: collisions stay on
    keep_off = tuple(q.footprint_m() for q in placements if q.id in failed and surface_of.get(q.id) == surface_of[oid])
    req = PlaceRequest(p.cls, 1, on=surface_of[oid], ids=(oid,), size_m=tuple(float(v) for v in p.size_m),
                       exact_xy_m=(float(pose[0]), float(pose[1])), yaw_rad=float(pose[2]), forbidden_m=keep_off)
    res = gone if gone.unplaced else lay.place([req])
    if res.unplaced:
        raise EditRefused(f"`{oid}` cannot go there: " + "; ".join(f"`{u.id}`: {u.reason}" for u in res.unplaced)
                          + "; drop it on a free spot or on a pile it may rest on")
    now = {q.id: q for q in lay.placements()}
    out = []
    for q in placements:
        c = now.get(q.id)
        if q.id in pile and c is not None:
            q = replace(q, pos_m=c.pos_m, yaw_rad=math.remainder(c.yaw_rad, 2.0 * math.pi), support=c.support)
        out.append(q)
    return out
