"""CAPS placement (section 3.4): surfaces, planning, dropping, piles, scenarios.

The placement of one object follows the paper's steps:

1. choose a surface amongst the objects of its parent classes, by the
   scenario's parent-class weights and the secondary distribution;
2. collect the forbidden regions on it: the request's forbidden polygons,
   ``AWAY`` polygons, the footprints of objects already there that may not
   support it (``CANSUPPORT`` false, or it has ``CANBESUPPORTED`` false), and
   of objects so tall that resting on them would break the surface's
   clearance;
3. plan: safe translations = (container ⊖ footprint) \\ ∪ (forbidden ⊕ -footprint),
   the container being the surface polygon cut to the request's containers
   and ``NEAR`` polygons;
4. with no safe position, go back to 1 on another surface; earlier
   placements are never undone; with none left, report why;
5. draw positions in the safe region (uniform, or by the ``NEAR`` density);
6. drop: the object rests on the highest top under its footprint, and is
   kept only if its centre of mass projects inside its support polygon
   (the convex hull of its contacts); otherwise the next drawn position is
   tried. A class ``centred_on`` another (plates on plates) is moved onto
   the centre of what it would rest on.

An orientation constraint with a ``row`` (books on a shelf) comes first:
the object stands turned, side by side with the others of the row, at the
leftmost free place along the front of a surface of that parent; only when
no row it may join has room left is it placed by the steps above, lying as
modelled (piled where the others leave no room).

Frames: floor frame, metres, z up; yaw counter-clockwise, 0 = front faces +y;
``pos_m`` is the centre of the footprint at the object's base.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import shapely
import shapely.geometry

from synth.caps.minkowski import convex_pieces, convex_xy, lowest_first, minkowski_difference, minkowski_sums_convex
from synth.caps.objects import CapsResult, PlacedObject, PlaceRequest, Unplaced, _Obj
from synth.caps.piles import dependents, rigid_motion
from synth.caps.planning import (
    RequestError,
    Surface,
    SupportObject,
    density_weights,
    floor_surface,
    footprint_local_xy,
    rotate_xy,
    sample_uniform,
    surfaces_of,
)
from synth.caps.rows import leftmost_on_row
from synth.caps.scenarios import surface_weights
from synth.caps.semantics import ClassInfo, Orientation, Row, SemanticDB, normalise_name

__all__ = ["CapsLayout", "place_objects"]

EPS_Z = 1e-9
CANDIDATES = 24
ROUNDS = 2


class CapsLayout:
    """A scene of supporting objects and the objects CAPS placed on them.

    Parameters
    ----------
    db : SemanticDB
    supports : sequence of SupportObject
        Furniture (laid out on the floor by the floor-level solver) whose
        surfaces small objects may rest on.
    floor_polygon : shapely Polygon, optional
        The floor as a surface too (holes are obstacles; the supports'
        footprints are forbidden on it).
    scenario : str, optional
        Active scenario (``db.scenarios``).
    seed : int

    Examples
    --------
    >>> db = SemanticDB({"classes": {"table": {"surfaces": [{"kind": "top"}]},
    ...                              "cup": {"parents": {"table": 1}, "size_m": [0.08, 0.08, 0.1]}}})
    >>> lay = CapsLayout(db, [SupportObject("t", "table", (1.0, 0.6, 0.75), (0, 0, 0))])
    >>> res = lay.place([PlaceRequest("cup", 3)])
    >>> [(p.support, round(p.pos_m[2], 2)) for p in res.placements]
    [('t', 0.75), ('t', 0.75), ('t', 0.75)]
    """

    def __init__(self, db: SemanticDB, supports=(), *, floor_polygon=None, scenario: str | None = None, seed: int = 0):
        self.db = db
        db.scenario(scenario)  # validate
        self.scenario = None if scenario is None else normalise_name(scenario)
        self.rng = np.random.default_rng(seed)
        self.supports: dict[str, SupportObject] = {}
        self.hosts: dict[str, ClassInfo] = {}
        self.surfaces: dict[str, Surface] = {}
        self.objects: dict[str, _Obj] = {}
        self._on: dict[str, list[str]] = {}
        self._serial = 0
        self._choice_cache: dict = {}
        self._pile_cache: dict = {}
        self._row_full: dict = {}  # (surface, request, turned size) -> the removal count when its row was found full
        self._removals = 0
        self.floor_polygon = None if floor_polygon is None else shapely.Polygon(floor_polygon)
        if self.floor_polygon is not None:
            self.hosts["floor"] = db.info("floor") if "floor" in db.class_names else ClassInfo("floor", ("floor",))
            s = floor_surface(self.floor_polygon)
            self.surfaces[s.id] = s
            self._on[s.id] = []
        for so in supports:
            self.add_support(so)

    # --- supporting objects ------------------------------------------------------------

    def add_support(self, so: SupportObject) -> list[Surface]:
        """Add a supporting object and its surfaces.

        Raises
        ------
        RequestError
            When the id is already used.
        """
        if so.id in self.supports or so.id in self.objects or so.id == "floor":
            raise RequestError(f"id `{so.id}` is used twice; give every object a unique id")
        info = self.db.instance(so.cls, so.overrides)
        self.supports[so.id] = so
        self.hosts[so.id] = info
        self._choice_cache.clear()
        surfs = surfaces_of(so, info.surfaces)
        for s in surfs:
            self.surfaces[s.id] = s
            self._on[s.id] = []
        return surfs

    def move_support(self, support_id: str, *, pos_m=None, yaw_rad=None) -> list[str]:
        """Move a supporting object; every pile on it moves with it (implicit grouping).

        Returns
        -------
        list of str
            Ids of the placed objects that moved.

        Raises
        ------
        RequestError
            When ``support_id`` is not a supporting object.
        """
        old = self._support(support_id)
        new = replace(
            old,
            pos_m=tuple(float(v) for v in (old.pos_m if pos_m is None else pos_m)),
            yaw_rad=float(old.yaw_rad if yaw_rad is None else yaw_rad),
        )
        dz = new.pos_m[2] - old.pos_m[2]
        moved = []
        for s in surfaces_of(old, self.hosts[support_id].surfaces):
            ids = self._on[s.id]
            if ids:
                xy = np.array([self.objects[i].xy for i in ids])
                yaw = np.array([self.objects[i].yaw for i in ids])
                nxy, nyaw = rigid_motion(xy, yaw, (*old.pos_m[:2], old.yaw_rad), (*new.pos_m[:2], new.yaw_rad))
                for k, i in enumerate(ids):
                    o = self.objects[i]
                    o.set_pose(nxy[k], o.z + dz, nyaw[k])
                moved += ids
        self.supports[support_id] = new
        for s in surfaces_of(new, self.hosts[support_id].surfaces):
            self.surfaces[s.id] = s
        self._choice_cache.clear()
        return moved

    def _support(self, sid) -> SupportObject:
        if sid not in self.supports:
            raise RequestError(
                f"`{sid}` is not a supporting object; known: {', '.join(sorted(self.supports)) or '(none)'}"
            )
        return self.supports[sid]

    # --- queries --------------------------------------------------------------------

    def placements(self) -> tuple[PlacedObject, ...]:
        """Every object currently placed, in placement order."""
        return tuple(self._public(o) for o in self.objects.values() if o.surface is not None)

    def _public(self, o: _Obj) -> PlacedObject:
        return PlacedObject(
            id=o.id,
            cls=o.cls,
            size_m=tuple(float(v) for v in o.size),
            pos_m=(float(o.xy[0]), float(o.xy[1]), float(o.z)),
            yaw_rad=float(o.yaw),
            support=o.support,
            surface_id=o.surface,
            supported_by=tuple(sorted(o.under)),
            supports=tuple(sorted(o.over)),
            footprint=o.info.footprint if o.axes is None else "rect",
            color_rgb=o.info.color_rgb,
            axes=o.axes,
        )

    def footprint(self, oid: str) -> shapely.Polygon:
        """Exact footprint of a placed or supporting object (16-gon for round classes)."""
        if oid in self.objects:
            return self.objects[oid].footprint()
        so = self._support(oid)
        info = self.hosts[oid]
        return shapely.Polygon(rotate_xy(footprint_local_xy(so.size_m, info.footprint), so.yaw_rad) + so.pos_m[:2])

    def pile(self, oid: str) -> list[str]:
        """The ids that move with ``oid``: itself and everything depending on it."""
        if oid in self.supports:
            return [i for s in self.surfaces.values() if s.owner_id == oid for i in self._on[s.id]]
        return [oid, *dependents(self._over_map(), [oid])]

    def _over_map(self):
        return {i: o.over for i, o in self.objects.items()}

    # --- placement --------------------------------------------------------------------

    def place(self, requests) -> CapsResult:
        """Place objects, one at a time, in request order (section 3.4).

        Raises
        ------
        RequestError
            On a bad count, a reused id, an unknown ``on`` or anchor, or a
            class that may not rest on the named surface.
        UnknownClassError
            On a class the database does not define.
        """
        pending: dict[str, _Obj] = {}
        batches = [self._new_objects(req, pending) for req in requests]  # validate everything first
        for o in pending.values():
            self.objects[o.id] = o
        return self._place_all([o for batch in batches for o in batch])

    def _place_all(self, objs, *, failed=()) -> "CapsResult":
        """Place ``objs`` in order (never undoing earlier ones); what fails is listed with its reason."""
        placed, unplaced = [], list(failed)
        for o in objs:
            ok, reason = self._place_obj(o)
            if ok:
                placed.append(self._public(o))
            else:
                unplaced.append(Unplaced(o.id, o.cls, reason))
        return CapsResult(tuple(placed), tuple(unplaced), self)

    def _new_objects(self, req: PlaceRequest, pending: dict) -> list[_Obj]:
        if not isinstance(req.count, int) or req.count < 0:
            raise RequestError(f"request for `{req.cls}`: count must be a whole number >= 0, got {req.count!r}")
        info = self.db.instance(req.cls, req.overrides)
        if info.abstract:
            raise RequestError(f"class `{req.cls}` is abstract; request one of its concrete classes")
        size = req.size_m if req.size_m is not None else info.size_m
        if size is None:
            raise RequestError(f"request for `{req.cls}`: give `size_m` (the class has no default size)")
        if req.ids is not None and len(req.ids) != req.count:
            raise RequestError(f"request for `{req.cls}`: {len(req.ids)} ids given for count {req.count}")
        if req.on is not None:
            self._surfaces_for(info, req)  # validate early
        for a in (*req.near, *req.away):
            if a.anchor not in self.objects and a.anchor not in self.supports and a.anchor not in pending:
                raise RequestError(
                    f"proximity anchor `{a.anchor}` of a `{req.cls}` request is neither a placed object, "
                    "a supporting object, nor requested before it"
                )
        out = []
        for k in range(req.count):
            if req.ids is not None:
                oid = str(req.ids[k])
            else:
                while True:
                    self._serial += 1
                    oid = f"{req.cls}_{self._serial}"
                    if oid not in self.objects and oid not in self.supports and oid not in pending:
                        break
            if oid in self.objects or oid in self.supports or oid in pending or oid == "floor":
                raise RequestError(f"id `{oid}` is used twice; give every object a unique id")
            o = _Obj(oid, info, size, req)
            pending[oid] = o
            out.append(o)
        return out

    def _surfaces_for(self, info: ClassInfo, req: PlaceRequest) -> list[Surface]:
        if req.on is None:
            return [s for s in self.surfaces.values() if self.db.may_rest_directly(info, self.hosts[s.owner_id])]
        out: list[Surface] = []
        for on in ((req.on,) if isinstance(req.on, str) else tuple(req.on)):
            if on in self.surfaces:
                surfs = [self.surfaces[on]]
            elif on in self.supports:
                surfs = [s for s in self.surfaces.values() if s.owner_id == on]
                if not surfs:
                    raise RequestError(f"`{on}` ({self.supports[on].cls}) has no support surfaces")
            else:
                known = ", ".join(sorted([*self.supports, *self.surfaces]))
                raise RequestError(f"request for `{req.cls}`: no surface or supporting object `{on}`; known: {known}")
            host = self.hosts[surfs[0].owner_id]
            if not self.db.may_rest_directly(info, host):
                raise RequestError(
                    f"class `{info.name}` may not rest on `{on}` ({host.name}); it may rest on "
                    f"{sorted(k for k, w in info.parents.items())}. Add `{host.name}` to its `parents` in the semantics"
                )
            out += [s for s in surfs if all(s.id != t.id for t in out)]
        if not out:
            raise RequestError(f"request for `{req.cls}`: `on` names no surface; give an id, a surface id or `floor`")
        return out

    def _place_obj(self, o: _Obj) -> tuple[bool, str]:
        req = o.req
        o.set_turn(None)
        surfs, w = self._choices(o)
        if not surfs:
            return False, f"no surface its class may rest on has room for its height {o.size[2]:.3g} m"
        if self._place_in_row(o, surfs, w):
            return True, ""
        reasons = []
        w = w.copy()
        while w.sum() > 0:
            i = int(self.rng.choice(len(surfs), p=w / w.sum()))
            ok, why = self._try_surface(o, surfs[i])
            if ok:
                return True, ""
            reasons.append(f"{surfs[i].id}: {why}")
            w[i] = 0.0
        if not reasons:
            return False, "every surface its class may rest on has weight 0 in this scenario"
        shown = "; ".join(reasons[:4]) + (f"; ... ({len(reasons) - 4} more)" if len(reasons) > 4 else "")
        return False, f"no safe, stable position on any of {len(reasons)} surface(s) ({shown})"

    def _row_spec(self, o: _Obj, s: Surface) -> Row | None:
        """The row ``o`` stands in on ``s`` by its orientation constraint for ``s``'s owner (None: no row)."""
        if o.req.yaw_rad is not None or o.req.exact_xy_m is not None:
            return None  # an explicit pose wins
        key = self.db.match_key(s.owner_cls, o.info.orientation)
        return None if key is None else o.info.orientation[key].row

    def _place_in_row(self, o: _Obj, surfs: list[Surface], w: np.ndarray) -> bool:
        """Stand ``o`` in a row on one of ``surfs`` (tried in the random order of the weights ``w``)."""
        if not any(spec.row for spec in o.info.orientation.values()):
            return False
        w = np.array([wi if self._row_spec(o, s) is not None else 0.0 for s, wi in zip(surfs, w)])
        while w.sum() > 0:
            i = int(self.rng.choice(len(surfs), p=w / w.sum()))
            if self._try_row(o, surfs[i], self._row_spec(o, surfs[i])):
                return True
            w[i] = 0.0
        o.set_turn(None)
        return False

    def _try_row(self, o: _Obj, s: Surface, row: Row) -> bool:
        """Stand ``o`` turned by ``row`` at the leftmost free place along the front of ``s``, on ``s`` itself."""
        o.set_turn(row)
        w, d, h = (float(v) for v in o.size)
        if h > s.clearance_m + EPS_Z:
            return False
        full_key = (s.id, id(o.req), w, d, h)
        if self._row_full.get(full_key) == self._removals:
            return False  # full when last tried, and nothing has left a surface since
        regions = self._regions(o, s)
        if isinstance(regions, str):
            return False
        container, _, forb_xy = regions
        grown = rotate_xy(footprint_local_xy((w + 2 * row.gap_m, d, h)), s.yaw_rad)  # the gap on either side
        others = [self.objects[j].world_xy() for j in self._on[s.id] if j != o.id]  # it stands on the surface itself
        permitted = minkowski_difference(container, grown)
        if permitted.is_empty or permitted.area <= 0:
            return False
        sums = minkowski_sums_convex(others + [lowest_first(f) for f in forb_xy], -grown, normalised=True)
        safe = permitted.difference(shapely.union_all(sums)) if len(sums) else permitted
        t = leftmost_on_row(safe, s.polygon, s.yaw_rad, d, max(row.gap_m, 1e-4))
        if t is None:
            self._row_full[full_key] = self._removals
            return False
        self._commit(o, s, t, s.z_m, s.yaw_rad, [], s.owner_id)
        return True

    def _centred_on(self, o: _Obj, t: np.ndarray, yaw: float, contacts) -> "_Obj | None":
        """The contact of a class ``o`` is ``centred_on`` that ``o`` drawn at ``t`` overlaps most (None: none)."""
        under = [u for u in contacts if any(self.db.is_a(u.cls, c) for c in o.info.centred_on)]
        if not under:
            return None
        fp = shapely.Polygon(rotate_xy(o.local, yaw) + t)
        return under[int(np.argmax([fp.intersection(u.footprint()).area for u in under]))]

    def _choices(self, o: _Obj) -> tuple[list[Surface], np.ndarray]:
        """Candidate surfaces and their first-choice probabilities (cached per request and scenario)."""
        req = o.req
        key = (id(o.info), id(req), self.scenario, float(o.size[2]))
        hit = self._choice_cache.get(key)
        if hit is not None and hit[0] is o.info and hit[1] is req:
            return hit[2], hit[3]
        surfs = [s for s in self._surfaces_for(o.info, req) if s.clearance_m >= o.size[2]]
        if req.on is None:
            w = surface_weights(self.db, o.info, surfs, self.hosts, scenario=self.scenario, secondary=req.secondary)
        else:
            w = np.array([s.area_m2 for s in surfs])
            w = w / w.sum() if len(w) else w
        self._choice_cache[key] = (o.info, req, surfs, w)
        return surfs, w

    def _may_pile(self, a: ClassInfo, b: ClassInfo) -> bool:
        key = (id(a), id(b))
        hit = self._pile_cache.get(key)
        if hit is None or hit[0] is not a or hit[1] is not b:
            hit = (a, b, self.db.may_pile(a, b))
            self._pile_cache[key] = hit
        return hit[2]

    def _anchor(self, aid: str):
        if aid in self.objects and self.objects[aid].surface is not None:
            o = self.objects[aid]
            return o.footprint(), o.xy, o.yaw
        if aid in self.supports:
            so = self.supports[aid]
            return self.footprint(aid), np.asarray(so.pos_m[:2], dtype=np.float64), so.yaw_rad
        raise RequestError(f"proximity anchor `{aid}` is neither a placed object nor a supporting object")

    def _yaw_for(self, o: _Obj, s: Surface) -> float:
        if o.req.yaw_rad is not None:
            return float(o.req.yaw_rad)
        key = self.db.match_key(s.owner_cls, o.info.orientation)
        spec = o.info.orientation[key] if key is not None else Orientation(None)
        return spec.sample(s.yaw_rad, self.rng)

    def _regions(self, o: _Obj, s: Surface):
        """``(container, nears, forbidden convex pieces)`` of ``o``'s request on ``s``, or why there are none (str)."""
        req = o.req
        for a in (*req.near, *req.away):
            if a.anchor in self.objects and self.objects[a.anchor].surface is None:
                return f"its proximity anchor `{a.anchor}` is not placed"
        container = s.polygon
        if req.container_m:
            container = container.intersection(shapely.union_all(list(req.container_m)))
        nears = []
        for n in req.near:
            fp, c, ay = self._anchor(n.anchor)
            container = container.intersection(fp.buffer(n.distance_m))
            nears.append((n, fp, c, ay))
        forb_xy = []
        for f in req.forbidden_m:
            forb_xy += convex_pieces(f)
        for a in req.away:
            fp, _, _ = self._anchor(a.anchor)
            forb_xy.append(convex_xy(fp.buffer(a.distance_m)))
        if s.id == "floor":
            forb_xy += [convex_xy(self.footprint(sid)) for sid, so in self.supports.items() if abs(so.pos_m[2]) < 1e-6]
        return container, nears, forb_xy

    def _try_surface(self, o: _Obj, s: Surface, yaw: float | None = None) -> tuple[bool, str]:
        req = o.req
        regions = self._regions(o, s)
        if isinstance(regions, str):
            return False, regions
        container, nears, forb_xy = regions
        yaw = self._yaw_for(o, s) if yaw is None else yaw
        b = rotate_xy(o.local, yaw)
        limit = s.z_m + s.clearance_m - o.size[2]
        others = [self.objects[j] for j in self._on[s.id] if j != o.id]
        stack = [u for u in others if u.top <= limit + EPS_Z and self._may_pile(o.info, u.info)]
        stack_ids = {u.id for u in stack}
        blocked = [u for u in others if u.id not in stack_ids]
        permitted = minkowski_difference(container, b)
        if permitted.is_empty or permitted.area <= 0:
            return False, "its footprint does not fit in the container"
        # an object that forbids nothing the one it rests on does not already (a plate on a pile of plates) is left out
        others = [u for u in others if not self._hidden_by_support(u, stack_ids)]
        sums = minkowski_sums_convex([u.world_xy() for u in others] + [lowest_first(f) for f in forb_xy], -b,
                                     normalised=True)
        is_stack = np.array([u.id in stack_ids for u in others] + [False] * len(forb_xy), dtype=bool)
        forb_sum = sums[~is_stack]
        safe = permitted.difference(shapely.union_all(forb_sum)) if len(forb_sum) else permitted
        if safe.is_empty or safe.area <= 0:
            return False, (
                f"no safe position left ({len(blocked)} of the {len(others)} objects there are forbidden to it "
                "by CANSUPPORT/CANBESUPPORTED or the clearance, plus any forbidden and AWAY polygons)"
            )
        stack_sums = sums[is_stack]
        tops = np.array([u.top for u in stack])
        for _ in range(1 if req.exact_xy_m is not None else ROUNDS):
            if req.exact_xy_m is not None:
                cand = np.asarray(req.exact_xy_m, dtype=np.float64).reshape(1, 2)
                if safe.distance(shapely.Point(cand[0])) > 1e-9:
                    return False, f"the exact position {tuple(cand[0])} is not safe there"
                order = np.array([0])
            else:
                cand = sample_uniform(safe, CANDIDATES, self.rng)
                w = density_weights(cand, nears)
                with np.errstate(divide="ignore"):
                    keys = np.log(w) + self.rng.gumbel(size=len(w))
                order = np.argsort(-keys)
            if len(stack):
                shapely.prepare(stack_sums)
                inside = shapely.contains_xy(stack_sums[:, None], cand[None, :, 0], cand[None, :, 1])
                rest = np.where(inside, tops[:, None], -np.inf).max(axis=0)
            else:
                inside = np.zeros((0, len(cand)), dtype=bool)
                rest = np.full(len(cand), -np.inf)
            for idx in order:
                t = cand[idx]
                z = max(rest[idx], s.z_m)
                if z <= s.z_m + EPS_Z:
                    self._commit(o, s, t, s.z_m, yaw, [], s.owner_id)
                    return True, ""
                contacts = [stack[j] for j in np.flatnonzero(inside[:, idx]) if abs(tops[j] - z) <= EPS_Z]
                u = self._centred_on(o, t, yaw, contacts) if o.info.centred_on else None
                if u is not None:  # onto the centre of what it rests on (a plate on a plate)
                    if not u.over and np.array_equal(u.size, o.size):
                        # the top of a pile of its own kind: it takes the exact place of the one below
                        self._commit(o, s, u.xy.copy(), u.top, u.yaw, [u], u.id)
                        return True, ""
                    t = u.xy.copy()
                    if safe.distance(shapely.Point(t)) > 1e-9:
                        continue
                    at = shapely.contains_xy(stack_sums, t[0], t[1])
                    z = max(float(tops[at].max()), s.z_m) if at.any() else s.z_m
                    contacts = [stack[j] for j in np.flatnonzero(at) if abs(tops[j] - z) <= EPS_Z]
                    if u not in contacts:
                        continue
                ok, support = self._stable(b + t, t, contacts)
                if ok:
                    self._commit(o, s, t, z, yaw, contacts, support)
                    return True, ""
        return False, f"no stable resting position among {ROUNDS * CANDIDATES} drawn safe positions"

    def _hidden_by_support(self, u: _Obj, stack_ids: set) -> bool:
        """Whether ``u`` is forbidden and rests on a forbidden object of exactly its footprint."""
        v = self.objects.get(u.support)
        return (u.id not in stack_ids and v is not None and v.id not in stack_ids
                and np.array_equal(u.world_xy(), v.world_xy()))

    @staticmethod
    def _stable(fp_xy: np.ndarray, com_xy: np.ndarray, contacts) -> tuple[bool, str | None]:
        """Centre of mass inside the support polygon (hull of the contact areas)?"""
        if not contacts:
            return False, None
        fp = shapely.Polygon(fp_xy)
        parts = shapely.intersection(fp, np.array([u.footprint() for u in contacts], dtype=object))
        areas = shapely.area(parts)
        if areas.max() <= 1e-12:
            return False, None
        hull = shapely.union_all(parts).convex_hull
        com = shapely.Point(com_xy)
        if not hull.contains(com):
            return False, None
        for u in contacts:
            if u.footprint().contains(com):
                return True, u.id
        return True, contacts[int(np.argmax(areas))].id

    def _commit(self, o: _Obj, s: Surface, xy, z, yaw, contacts, support):
        o.set_pose(xy, z, yaw)
        o.surface = s.id
        o.support = support
        o.under = {u.id for u in contacts}
        for u in contacts:
            u.over.add(o.id)
        self._on[s.id].append(o.id)

    # --- removal, re-settling, scenarios -------------------------------------------------

    def _detach(self, o: _Obj):
        self._removals += 1  # room may have been made: rows found full are tried again
        if o.surface is not None and o.id in self._on[o.surface]:
            self._on[o.surface].remove(o.id)
        for u in o.under:
            if u in self.objects:
                self.objects[u].over.discard(o.id)
        o.under = set()

    def _resettle(self, ids) -> tuple[list[str], list[Unplaced]]:
        """Drop ``ids`` (already detached from what was removed) straight down, lowest first."""
        objs = sorted((self.objects[i] for i in ids), key=lambda o: o.z)
        for o in objs:
            self._detach(o)
        for o in objs:
            o.over = set()
        moved, failed = [], []
        for o in objs:
            s = self.surfaces[o.surface]
            o.surface = None
            ok = self._drop(o, s)
            if not ok:
                req = o.req
                if req.exact_xy_m is not None:  # its exact spot is gone: let it go anywhere on the surface
                    o.req = replace(req, exact_xy_m=None)
                ok, why = self._try_surface(o, s, yaw=o.yaw)
                o.req = req
                if not ok:
                    o.surface = None
                    failed.append(Unplaced(o.id, o.cls, f"could not re-settle on {s.id}: {why}"))
                    continue
            moved.append(o.id)
        return moved, failed

    def _drop(self, o: _Obj, s: Surface) -> bool:
        """Let ``o`` fall straight down on ``s`` from where it is; False if it would not rest stably."""
        others = [self.objects[j] for j in self._on[s.id]]
        fp = o.footprint()
        if others:
            areas = shapely.area(shapely.intersection(fp, np.array([u.footprint() for u in others], dtype=object)))
            under = [u for u, a in zip(others, areas) if a > 1e-12]
        else:
            under = []
        if not under:
            self._commit(o, s, o.xy, s.z_m, o.yaw, [], s.owner_id)
            return True
        z = max(u.top for u in under)
        contacts = [u for u in under if abs(u.top - z) <= EPS_Z]
        if z + o.size[2] > s.z_m + s.clearance_m + EPS_Z or not all(self._may_pile(o.info, u.info) for u in contacts):
            return False
        ok, support = self._stable(o.world_xy(), o.xy, contacts)
        if ok:
            self._commit(o, s, o.xy, z, o.yaw, contacts, support)
        return ok

    def move_object(self, oid: str, xy_m, *, yaw_rad: float | None = None) -> CapsResult:
        """Move a placed object on its surface; its pile comes along (implicit grouping, section 3.4.4).

        The object is dropped at ``xy_m`` (which must be a safe position for
        it there); what rested on it keeps its offset and is dropped again on
        top, lowest first (re-placed on the surface if it would not be
        stable). What it rested on is unaffected. When ``xy_m`` is not safe,
        nothing moves and ``unplaced`` says why.

        Returns
        -------
        CapsResult
            ``placements``: the moved objects, with their new poses.

        Raises
        ------
        RequestError
            When ``oid`` is not a placed object.
        """
        if oid not in self.objects or self.objects[oid].surface is None:
            raise RequestError(f"`{oid}` is not a placed object; placed: {len(self.placements())} objects")
        o = self.objects[oid]
        s = self.surfaces[o.surface]
        members = [o] + sorted((self.objects[i] for i in dependents(self._over_map(), [oid])), key=lambda m: m.z)
        saved = {m.id: (m.xy.copy(), m.z, m.yaw, m.support, set(m.under), set(m.over)) for m in members}
        new_yaw = o.yaw if yaw_rad is None else float(yaw_rad)
        xy, yaw = rigid_motion(np.array([m.xy for m in members]), np.array([m.yaw for m in members]),
                               (*o.xy, o.yaw), (float(xy_m[0]), float(xy_m[1]), new_yaw))
        for m in members:
            self._detach(m)
        for m in members:
            m.over = set()
        req = o.req
        o.req = replace(req, exact_xy_m=(float(xy_m[0]), float(xy_m[1])))
        ok, why = self._try_surface(o, s, yaw=new_yaw)
        o.req = req
        if not ok:  # put everything back as it was
            for m in members:
                oxy, oz, oyaw, osup, ounder, oover = saved[m.id]
                m.set_pose(oxy, oz, oyaw)
                m.surface, m.support, m.under, m.over = s.id, osup, ounder, oover
                self._on[s.id].append(m.id)
                for u in ounder:
                    self.objects[u].over.add(m.id)
            return CapsResult((), (Unplaced(oid, o.cls, f"cannot move to {tuple(xy_m)}: {why}"),), self)
        for k, m in enumerate(members[1:], start=1):
            m.set_pose(xy[k], m.z, yaw[k])
        _, failed = self._resettle([m.id for m in members[1:]])
        for f in failed:
            self.objects.pop(f.id, None)
        moved = [self._public(m) for m in members if m.id in self.objects and m.surface is not None]
        return CapsResult(tuple(moved), tuple(failed), self)

    def remove(self, oid: str) -> CapsResult:
        """Remove a placed object; what rested on it re-settles (section 3.4.4).

        Objects that cannot rest stably where they fall are re-placed on the
        same surface, or reported in ``unplaced``.

        Returns
        -------
        CapsResult
            ``placements``: the re-settled objects (new poses).

        Raises
        ------
        RequestError
            When ``oid`` is not a placed object.
        """
        if oid not in self.objects or self.objects[oid].surface is None:
            raise RequestError(f"`{oid}` is not a placed object; placed: {len(self.placements())} objects")
        deps = dependents(self._over_map(), [oid])
        o = self.objects.pop(oid)
        self._detach(o)
        moved, failed = self._resettle(deps)
        for f in failed:
            self.objects.pop(f.id, None)
        return CapsResult(tuple(self._public(self.objects[i]) for i in moved), tuple(failed), self)

    def set_scenario(self, scenario: str | None) -> CapsResult:
        """Switch scenario and redistribute the affected objects (section 3.4.3).

        Objects placed by class (``on=None``) whose parent-class weights differ
        between the old and the new scenario are removed (what they supported
        re-settles) and placed again, in their original order, by the new
        weights. Ids are kept.

        Raises
        ------
        UnknownScenarioError
        """
        self.db.scenario(scenario)
        new = None if scenario is None else normalise_name(scenario)
        old = self.scenario
        changed: dict[str, bool] = {}
        moving = []
        for o in self.objects.values():
            if not o.auto:
                continue
            if o.cls not in changed:
                changed[o.cls] = self.db.parent_weights(o.info, old) != self.db.parent_weights(o.info, new)
            if changed[o.cls]:
                moving.append(o)
        moving_ids = {o.id for o in moving}
        deps = [d for d in dependents(self._over_map(), moving_ids) if d not in moving_ids]
        for o in moving:
            if o.surface is not None:
                self._detach(o)
            o.surface = None
            o.over = set()
        _, failed = self._resettle([d for d in deps if self.objects[d].surface is not None])
        self.scenario = new
        return self._place_all(moving, failed=failed)


def place_objects(
    requests,
    supports,
    db: SemanticDB,
    *,
    floor_polygon=None,
    scenario: str | None = None,
    seed: int = 0,
) -> CapsResult:
    """Place objects on supporting objects' surfaces in one call (sections 3.4 and 3.4.1).

    Parameters
    ----------
    requests : sequence of PlaceRequest
        ``PlaceRequest("book", 100, on="bookshelf")`` puts 100 books on the
        bookshelf; ``PlaceRequest("plate", 8)`` puts 8 plates wherever the
        scenario's weights send them.
    supports : sequence of SupportObject
        The furniture, posed in the floor frame (``pos_m`` = base centre).
    db : SemanticDB
    floor_polygon : shapely Polygon, optional
        Makes the floor a surface too.
    scenario : str, optional
    seed : int

    Returns
    -------
    CapsResult
        ``placements`` (id, cls, size_m, pos_m with z, yaw_rad, support, ...),
        ``unplaced`` (id, cls, reason), and ``layout`` for further moves,
        removals and scenario switches.
    """
    layout = CapsLayout(db, supports, floor_polygon=floor_polygon, scenario=scenario, seed=seed)
    return layout.place(requests)
