"""The layout stage: a furniture list on a floor, through ``synth``'s solver, to placements.

Floor-standing furniture is laid out by :func:`synth.solve_layout` on the
floor polygon, with only the polygon's ``wall`` edges counting as walls.
Floor coverings (rugs) do not collide with furniture: they are laid out
afterwards, centred under what they are ``near`` when that fits on the floor.

The furniture list speaks of gaps between footprints; the solver's distance
constraints are between centres. A gap is turned into a centre distance by
adding half of each footprint's smaller side, which is exact for two pieces
facing each other front to front (sofa and coffee table, chairs at a table's
long side) and conservative otherwise.
"""

from __future__ import annotations

import math

import numpy as np
import shapely.geometry

from pipeline.errors import FurnitureListError
from pipeline.scene import Floor, Placement

__all__ = ["solve_furniture_layout", "layout_items"]


def _half_min(item) -> float:
    return 0.5 * min(item.size_m[0], item.size_m[1])


def layout_items(furniture, *, exclude=()):
    """The synth requests for a furniture list: ``(items, constraints, pinned_ids)``."""
    from synth import Distance, Facing, LayoutItem

    by_id = {it.id: it for it in furniture.items}
    pins = {}
    wall = {it.id: it.against_wall for it in furniture.items}
    constraints = []
    for c in furniture.constraints:
        refs = {k: tuple(v) for k, v in c.refs.items()}
        p = dict(c.params)
        if c.type == "at":
            (sid,) = refs["subject"]
            x, y = p["xy_m"]
            pins[sid] = (float(x), float(y), float(p.get("yaw_rad") or 0.0))
            continue
        if c.type == "against_wall":
            for sid in refs["subject"]:
                wall[sid] = True
            continue
    items = []
    for it in furniture.items:
        if it.id in exclude:
            continue
        items.append(
            LayoutItem(
                id=it.id,
                cls=it.cls,
                size_m=tuple(it.size_m),
                against_wall=bool(wall[it.id]) and it.id not in pins,
                pinned=pins.get(it.id),
                clearance_front_m=float(it.min_clearance_front_m),
                priority=float(np.prod(it.size_m[:2])) + (10.0 if it.large else 0.0),
            )
        )
    kept = {i.id for i in items}
    for c in furniture.constraints:
        refs = {k: tuple(v) for k, v in c.refs.items()}
        p = dict(c.params)
        if c.type == "distance":
            pairs = [(a, b, p.get("min_m"), p.get("max_m")) for a in refs["a"] for b in refs["b"]]
        elif c.type == "near":
            pairs = [(a, b, None, p.get("max_m", 1.0)) for a in refs["subject"] for b in refs["target"]]
        elif c.type == "away":
            pairs = [(a, b, p.get("min_m", 1.5), None) for a in refs["subject"] for b in refs["target"]]
        elif c.type == "face":
            for a in refs["subject"]:
                for b in refs["target"]:
                    if a in kept and b in kept and a != b:
                        constraints.append(Facing(a, b))
            continue
        elif c.type in ("at", "against_wall"):
            continue
        else:
            raise FurnitureListError(f"{c.where}: constraint type `{c.type}` is not supported by the layout solver yet")
        for a, b, lo, hi in pairs:
            if a not in kept or b not in kept or a == b:
                continue
            extra = _half_min(by_id[a]) + _half_min(by_id[b])
            lo_c = 0.0 if lo is None else float(lo) + extra
            hi_c = math.inf if hi is None else float(hi) + extra
            constraints.append(Distance(a, b, min_m=lo_c, max_m=max(hi_c, lo_c)))
    return items, constraints, set(pins)


def _rug_pose(rug, target: Placement | None, free: shapely.geometry.Polygon, floor: Floor, rng) -> tuple[float, float, float] | None:
    """A pose for a floor covering: under its target when that fits on the floor, else anywhere on it."""
    cands = []
    if target is not None:
        cands.append((float(target.pos_m[0]), float(target.pos_m[1]), target.yaw_rad))
    c = free.representative_point()
    cands.append((c.x, c.y, 0.0))
    grown = floor.polygon.buffer(1e-6)
    for x, y, yaw in cands:
        p = Placement(rug.id, rug.cls, rug.size_m, (x, y, 0.0), yaw)
        if grown.contains(p.footprint_m()):
            return x, y, yaw
    # search the floor for a spot that holds it
    minx, miny, maxx, maxy = floor.polygon.bounds
    for _ in range(400):
        x, y = rng.uniform(minx, maxx), rng.uniform(miny, maxy)
        for yaw in (0.0, math.pi / 2):
            p = Placement(rug.id, rug.cls, rug.size_m, (x, y, 0.0), yaw)
            if grown.contains(p.footprint_m()):
                return x, y, yaw
    return None


def solve_furniture_layout(furniture, floor: Floor, *, seed: int = 0):
    """Lay ``furniture`` out on ``floor``.

    Returns
    -------
    placements : list of Placement
        The placed objects, in the list's order.
    report : dict
        The solver's report (``unplaced`` lists what did not fit, with reasons).
    """
    from synth import solve_layout

    coverings = [it for it in furniture.items if it.floor_covering]
    items, constraints, _ = layout_items(furniture, exclude={it.id for it in coverings})
    res = solve_layout(
        items,
        floor.polygon,
        floor.wall_segments_m(),
        forbidden=floor.forbidden,
        seed=seed,
        constraints=constraints,
    )
    by_id = {it.id: it for it in furniture.items}
    placed: dict[str, Placement] = {}
    for k, li in enumerate(items):
        if not res.placed[k]:
            continue
        it = by_id[li.id]
        placed[li.id] = Placement(
            id=it.id,
            cls=it.cls,
            size_m=it.size_m,
            pos_m=(float(res.pos_m[k, 0]), float(res.pos_m[k, 1]), 0.0),
            yaw_rad=float(res.yaw_rad[k]),
            color_rgb=it.color_rgb,
            mesh=it.mesh,
            support="floor",
        )
    report = dict(res.report)
    unplaced = list(report.get("unplaced", []))
    reasons = dict(report.get("unplaced_reasons", {}))
    rng = np.random.default_rng(seed)
    free = floor.polygon
    near = {}
    for c in furniture.constraints:
        if c.type in ("near", "distance"):
            subj = c.refs.get("subject", c.refs.get("a", ()))
            tgt = c.refs.get("target", c.refs.get("b", ()))
            for s in subj:
                if tgt:
                    near.setdefault(s, tgt[0])
    for rug in coverings:
        target = placed.get(near.get(rug.id, ""))
        pose = _rug_pose(rug, target, free, floor, rng)
        if pose is None:
            unplaced.append(rug.id)
            reasons[rug.id] = "no spot on the floor holds it"
            continue
        placed[rug.id] = Placement(rug.id, rug.cls, rug.size_m, (pose[0], pose[1], 0.0), pose[2], rug.color_rgb, rug.mesh, "floor")
    report["unplaced"] = unplaced
    report["unplaced_reasons"] = reasons
    ordered = [placed[it.id] for it in furniture.items if it.id in placed]
    return ordered, report
