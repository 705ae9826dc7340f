"""The scenes of the paper's Fig. 10 / Table 1, rebuilt from its text as layout requests.

Each builder returns a :class:`PaperScene`: the items, the container and
walls, the soft constraints and groups, the solver options the paper used
(collisions off in Theater-2) and the paper's run-times from Table 1. The
paper gives constraint lists and object counts, not coordinates or sizes:
sizes are common furniture sizes and the room sizes are chosen so the
objects fit the way its figures show; "tightly packed" scenes fill more
than half of the floor with footprints.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import shapely.geometry

from ..families import (
    ArcGroup,
    Distance,
    Facing,
    FocalPoint,
    HeatPoint,
    RigidGroup,
    SegmentGroup,
    Stack,
    Symmetry,
    TrafficLane,
    VisualBalance,
)
from ..items import LayoutItem

__all__ = ["PaperScene", "SCENES", "build_scene", "theater1", "theater2", "picnic", "living_room", "desk",
           "tp_bedroom", "tp_picnic", "box_walls"]


@dataclass(frozen=True, eq=False)
class PaperScene:
    """One benchmark scene.

    Attributes
    ----------
    name : str
    items : list of LayoutItem
    container : shapely Polygon
    walls_m : ndarray of shape (k, 2, 2)
    constraints : list
    groups : list
    options : dict
        Extra keyword arguments for :func:`synth.solve_layout` (``collision``).
    paper_pbd_s, paper_sa_s : float
        Table 1's seconds (``inf`` where the paper's SA-MCMC did not finish).
    """

    name: str
    items: list
    container: object
    walls_m: np.ndarray
    constraints: list = field(default_factory=list)
    groups: list = field(default_factory=list)
    options: dict = field(default_factory=dict)
    paper_pbd_s: float = math.nan
    paper_sa_s: float = math.nan

    @property
    def collisions_enabled(self) -> bool:
        return self.options.get("collision", "obb") != "off"


def box_walls(w: float, d: float) -> np.ndarray:
    """The four walls of the room ``[0, w] x [0, d]``, shape (4, 2, 2)."""
    c = [(0, 0), (w, 0), (w, d), (0, d)]
    return np.array([[c[k], c[(k + 1) % 4]] for k in range(4)], dtype=np.float64)


def _room(w, d):
    return shapely.geometry.box(0, 0, w, d), box_walls(w, d)


def theater1(n_chairs: int = 200, *, tiers: int | None = None) -> PaperScene:
    """Theater-1: a stage against the front wall and ``n_chairs`` chairs in tiers at focal-point distances.

    Approach 1 of Sec. 4.1.1: each chair is at its tier's distance from the
    stage (focal point, facing it), two traffic lanes run from the stage,
    and chairs only collide (no pairwise distances). The room grows with
    the number of chairs so the tiers fit (the scaling runs use this).
    """
    tiers = tiers or max(1, int(round(math.sqrt(n_chairs / 3.0))))
    per = [n_chairs // tiers + (1 if k < n_chairs % tiers else 0) for k in range(tiers)]
    pitch = 0.9
    # chairs 0.5 m wide need 0.6 m of arc; the first tier sits where its chairs fit on a half circle
    r0 = max(3.5, 1.15 * 0.6 * max(per) / math.pi - (tiers - 1) * pitch * 0.5)
    radii = [r0 + k * pitch for k in range(tiers)]
    while any(p * 0.62 > (math.pi - 0.6) * r for p, r in zip(per, radii)):
        radii = [r + 0.2 for r in radii]
    w = 2 * radii[-1] + 3.0
    d = radii[-1] + 4.0
    room, walls = _room(w, d)
    items = [LayoutItem("stage", "stage", (6.0, 2.5, 0.8), against_wall=True)]
    cons: list = [HeatPoint(("stage",), (w / 2, d - 1.255))]
    k = 0
    for t, (cnt, r) in enumerate(zip(per, radii)):
        ids = []
        for _ in range(cnt):
            k += 1
            ids.append(f"chair-{k}")
            items.append(LayoutItem(ids[-1], "chair", (0.5, 0.5, 0.9)))
        cons.append(FocalPoint("stage", tuple(ids), r + 1.25, 0.15))
    for ang in (-0.45, 0.45):  # two aisles from the stage into the audience
        v = (radii[-1] + 2) * np.array([math.sin(ang), 1.0 * math.cos(ang)])
        cons.append(TrafficLane(tuple(it.id for it in items[1:]), "stage", (float(v[0]), float(v[1])), 0.45))
    return PaperScene(f"Theater-1 ({n_chairs} chairs)" if n_chairs != 200 else "Theater-1", items, room, walls,
                      cons, [], {}, 39.50, 5852.0)


def _tier_plan(shape: str, per: int, r: float, lanes: int, aisle_m: float, lane_rad: float,
               front_m: float) -> tuple[list[int], list[float], tuple[float, float], float]:
    """Where a tier's ``lanes`` pathways open it: ``(gap_after, gap_m, centre, reach)``.

    Chairs 0.6 m apart (centre to centre; a chord on an arc) run along the
    tier in their order; a pathway from the stage opens an aisle between
    chairs ``gap_after[k]`` and ``gap_after[k] + 1``, ``gap_m[k]`` apart
    where the lane crosses the tier. One pathway runs down the middle; two
    run ``lane_rad`` either side of it, and the middle block is as many
    chairs (of the right parity) as leaves the lane in the middle of its
    aisle with the aisle closest to ``0.6 + aisle_m``. ``centre`` is the
    centre of mass of the chairs so placed, in the tier's frame (its
    heat point), ``reach`` the farthest chair from the tier's middle (metres
    along a segment, radians round an arc). ``front_m``: from the stage's
    centre to the tiers' origin (an arc's centre; a segment lies ``r``
    further on).
    """
    if shape == "seg":
        step = 0.6
        chord = lambda u: u  # noqa: E731 (coordinates along a segment are distances)
        cross = (front_m + r) * math.tan(lane_rad)
    else:  # coordinates are angles from the arc's middle
        step = 2.0 * math.asin(0.3 / r)
        chord = lambda u: 2.0 * r * math.sin(0.5 * u)  # noqa: E731
        c = math.cos(lane_rad)
        lam = front_m * c + math.sqrt(r * r - (front_m * math.sin(lane_rad)) ** 2)  # stage ray meets the arc
        cross = math.atan2(lam * math.sin(lane_rad), lam * c - front_m)
    aisle_u = (0.6 + aisle_m) if shape == "seg" else 2.0 * math.asin(0.5 * (0.6 + aisle_m) / r)
    if lanes == 0:
        u = (np.arange(per) - 0.5 * (per - 1)) * step
        gaps: list[int] = []
    elif lanes == 1:
        n1 = per // 2
        u = np.concatenate([-0.5 * aisle_u - step * np.arange(n1)[::-1], 0.5 * aisle_u + step * np.arange(per - n1)])
        gaps = [n1 - 1]
    else:
        best = None
        for n2 in range(per % 2 or 2, per - 1, 2):
            a_u = 2.0 * (cross - 0.5 * (n2 - 1) * step)  # the aisle that centres this lane in it
            if chord(a_u) >= 0.3 + aisle_m and (best is None or abs(chord(a_u) - 0.6 - aisle_m) < best[0]):
                best = (abs(chord(a_u) - 0.6 - aisle_m), n2, a_u)
        _, n2, aisle_u = best
        n1 = (per - n2) // 2
        mid = (np.arange(n2) - 0.5 * (n2 - 1)) * step
        side = mid[-1] + aisle_u + step * np.arange(n1)
        u = np.concatenate([-side[::-1], mid, side])
        gaps = [n1 - 1, n1 + n2 - 1]
    if shape == "seg":
        centre = (float(u.mean()), 0.0)
    else:
        centre = (float(np.mean(r * np.sin(u))), float(np.mean(r - r * np.cos(u))))
    return gaps, [float(chord(u[g + 1] - u[g])) for g in gaps], centre, float(np.abs(u).max())


def theater2(shape: str = "arc", lanes: int = 0) -> PaperScene:
    """Theater-2: chairs in tier groups (arcs or segments), grouped again as all tiers; collisions off.

    Approach 2 of Sec. 4.1.1: each tier is a non-rigid group along an arc
    (or a segment) with its chairs in order and equally spaced (0.6 m),
    centred on the tier by a heat point; all tiers form a rigid group
    (nesting), centred before the stage (a symmetry about the stage's axis:
    "tiers are constrained to be centered before the stage, or layouts like
    that in Fig. 12 may result"); each tier keeps its distance to the
    stage; every chair faces the stage; ``lanes`` (0 to 2) traffic lanes
    run from the stage. A pathway opens an aisle in each tier where it
    crosses it (:func:`_tier_plan`): the chairs either side of it are the
    aisle apart instead of 0.6 m, and the tier's heat point is the centre
    of its chairs so spaced. A chair inside a pathway leaves it by the side
    its place in the tier is on (``TrafficLane.sides``), so that a lane
    never holds a chair on the wrong side of its aisle. Collision detection
    is disabled, as in the paper.
    """
    if shape not in ("arc", "seg") or lanes not in (0, 1, 2):
        raise ValueError(f"theater2: shape must be 'arc' or 'seg' and lanes 0..2, got {shape!r}, {lanes}")
    if shape == "arc":
        tiers, per = 9, 20
    elif lanes < 2:
        tiers, per = 8, 21
    else:
        tiers, per = 7, 35
    pitch = 1.0
    r0 = 5.0
    front = 1.25  # stage centre to the tiers' origin
    lane_rad = [0.0, 0.0, 0.35][lanes]
    w = 2 * (r0 + tiers * pitch) + 4.0 if shape == "arc" else per * 0.6 + 6.0
    d = r0 + tiers * pitch + 4.0
    room, walls = _room(w, d)
    items = [LayoutItem("stage", "stage", (6.0, 2.5, 0.8), against_wall=True)]
    cons: list = [HeatPoint(("stage",), (w / 2, d - 1.255))]
    groups: list = []
    tier_ids = []
    tier_gaps = []  # per tier: the chair after which each planned aisle opens
    k = 0
    aisle = 1.5  # the aisle a pathway opens, beyond the 0.6 m spacing
    for t in range(tiers):
        r = r0 + t * pitch
        ids = []
        for _ in range(per):
            k += 1
            ids.append(f"chair-{k}")
            items.append(LayoutItem(ids[-1], "chair", (0.5, 0.5, 0.9)))
        gid = f"tier-{t + 1}"
        tier_ids.append(gid)
        gap_after, gap_m, centre, reach = _tier_plan(shape, per, r, lanes, aisle, lane_rad, front)
        tier_gaps.append(gap_after)
        # the curve holds the chairs as planned, plus half a spacing beyond the outermost
        if shape == "arc":
            span = max(min(math.pi * 0.9, (per * 0.62 + aisle * lanes) / r), 2.0 * reach + 2.0 * math.asin(0.3 / r))
            groups.append(ArcGroup(gid, tuple(ids), r, span, spacing_m=0.55, tolerance_m=0.02))
        else:
            length = max(per * 0.6 + aisle * lanes, 2.0 * reach + 0.6)
            groups.append(SegmentGroup(gid, tuple(ids), length, spacing_m=0.55, tolerance_m=0.02))
        cons.append(HeatPoint(tuple(ids), centre, relative_to=gid))
        cons.append(Distance(gid, "stage", r + front, r + front + 0.2, anchor_b=True))
        cons.append(Facing(gid, "stage"))
        cons.extend(Facing(c, "stage") for c in ids)
        for q, (a, b) in enumerate(zip(ids, ids[1:])):  # equally spaced, but for the aisles
            g = gap_m[gap_after.index(q)] if q in gap_after else 0.6
            cons.append(Distance(a, b, g, g))
    groups.append(RigidGroup("tiers", tuple(tier_ids), tuple((0.0, -(r0 + t * pitch), 0.0) for t in range(tiers))))
    cons += [Facing("tiers", "stage"), Distance("tiers", "stage", front - 0.1, front + 0.1, anchor_b=True),
             # centred before the stage; weight 3: firmer than the rest, which settles the tiers before
             # their chairs (weight 1 leaves seg-1 settled on 8 of 10 seeds, weight 3 on 10 of 10)
             Symmetry(("tiers",), "stage", weight=3.0)]
    for q, ang in enumerate([(), (0.0,), (-lane_rad, lane_rad)][lanes]):
        v = (d - 2.0) * np.array([math.sin(ang), math.cos(ang)])
        # each chair keeps the side of the pathway its place in the tier is on: the chairs up to the aisle
        # this pathway opens sit right of it (seen from the stage), the rest left (the lane at -lane_rad
        # opens a tier's second aisle)
        aisle_q = q if lanes == 1 else 1 - q
        sides = tuple(-1 if c <= tier_gaps[t][aisle_q] else 1 for t in range(tiers) for c in range(per))
        cons.append(TrafficLane(tuple(it.id for it in items[1:]), "stage", (float(v[0]), float(v[1])), 0.5,
                                sides=sides))
    paper = {("arc", 0): 1.27, ("arc", 1): 1.31, ("arc", 2): 1.36, ("seg", 0): 0.48, ("seg", 1): 0.52,
             ("seg", 2): 0.73}[(shape, lanes)]
    # uniform random starts, as the paper: the warm start (stage at its heat point first) traps the
    # rigid group of tiers facing away more often than it helps here
    return PaperScene(f"Theater-2 ({shape}-{lanes})", items, room, walls, cons, groups,
                      {"collision": "off", "warm_start": False},
                      paper, math.inf)


def picnic() -> PaperScene:
    """Picnic: 14 tables, 48 chairs (4 around each of 12 tables), 8 trash cans, 6 BBQ grills, a carousel (77)."""
    w, d = 30.0, 22.0
    room = shapely.geometry.box(0, 0, w, d)
    walls = np.zeros((0, 2, 2))
    items, cons = [], []
    rng = np.random.default_rng(7)
    areas = [(4 + 5.0 * (k % 5), 4 + 5.0 * (k // 5)) for k in range(14)]
    for t in range(14):
        tid = f"table-{t + 1}"
        items.append(LayoutItem(tid, "picnic_table", (1.8, 0.8, 0.75)))
        cons.append(HeatPoint((tid,), areas[t]))
        if t < 12:
            chairs = tuple(f"chair-{4 * t + c + 1}" for c in range(4))
            for c in chairs:
                items.append(LayoutItem(c, "chair", (0.45, 0.45, 0.9)))
            cons.append(FocalPoint(tid, chairs, 0.85, 0.25))
            for a, b in zip(chairs, chairs[1:] + chairs[:1]):
                cons.append(Distance(a, b, 0.6, 1.6))
    grills = tuple(f"bbq-{k + 1}" for k in range(6))
    for g in grills:
        items.append(LayoutItem(g, "bbq_grill", (0.9, 0.6, 1.0)))
    for a, b in zip(grills, grills[1:]):
        cons.append(Distance(a, b, 1.2, 1.8, between="footprints"))
    # the grills get an area of their own: (26, 4) was beside table-5's area (24, 4), and the chain of
    # six pushed that table and its chairs off their places
    cons.append(HeatPoint(grills, (25.5, 16.5)))
    spots = [(2.0, 2.0), (28.0, 2.0), (2.0, 20.0), (28.0, 12.0)]
    for p in range(4):
        pair = (f"trash-{2 * p + 1}", f"trash-{2 * p + 2}")
        for c in pair:
            items.append(LayoutItem(c, "trash_can", (0.5, 0.5, 0.9)))
        cons.append(Distance(pair[0], pair[1], 0.1, 0.4, between="footprints"))
        cons.append(HeatPoint(pair, spots[p]))
    items.append(LayoutItem("carousel", "carousel", (4.0, 4.0, 2.5)))
    cons.append(HeatPoint(("carousel",), (w / 2, d - 2.5)))
    del rng
    return PaperScene("Picnic", items, room, walls, cons, [], {}, 4.77, 253.0)


def living_room() -> PaperScene:
    """Living-Room (10): 2 armchairs, 2 plants, sofa, coat rack, door, desk, office chair, TV (Fig. 14)."""
    room, walls = _room(6.0, 5.0)
    items = [
        LayoutItem("tv", "tv_stand", (1.6, 0.45, 0.6), against_wall=True),
        LayoutItem("sofa", "sofa", (2.0, 0.9, 0.8), clearance_front_m=0.5),
        LayoutItem("chair-1", "armchair", (0.8, 0.8, 0.8)),
        LayoutItem("chair-2", "armchair", (0.8, 0.8, 0.8)),
        LayoutItem("desk", "desk", (1.2, 0.6, 0.75)),
        LayoutItem("office_chair", "office_chair", (0.55, 0.55, 0.9)),
        LayoutItem("bookcase", "bookcase", (1.0, 0.35, 1.8), against_wall=True),
        LayoutItem("coat_rack", "coat_rack", (0.5, 0.5, 1.8), against_wall=True),
        LayoutItem("door", "door", (0.9, 0.05, 2.0), against_wall=True, clearance_front_m=0.9),
        LayoutItem("plant-1", "plant", (0.4, 0.4, 1.0), against_wall=True),
    ]
    cons = [
        FocalPoint("tv", ("sofa", "chair-1", "chair-2"), 2.6, 0.4),
        FocalPoint("sofa", ("desk",), 1.8, 0.4, face=False),
        FocalPoint("desk", ("office_chair",), 0.55, 0.1),
        Symmetry(("chair-1", "chair-2"), "tv"),
        VisualBalance(),
    ]
    return PaperScene("Living-Room", items, room, walls, cons, [], {}, 0.62, 27.0)


def desk() -> PaperScene:
    """Desk (21): 12 books in two stacks, 3 pencils, a plate, binder, photo frame, plant, laptop, mug.

    The container is the desk top (1.6 x 0.8 m); its back edge is the wall.
    """
    top = shapely.geometry.box(0, 0, 1.6, 0.8)
    walls = np.array([[[1.6, 0.8], [0.0, 0.8]]])
    items = [
        LayoutItem("laptop", "laptop", (0.34, 0.24, 0.02)),
        LayoutItem("plate", "plate", (0.22, 0.22, 0.03)),
        LayoutItem("binder", "binder", (0.06, 0.3, 0.32), against_wall=True),
        LayoutItem("frame", "photo_frame", (0.15, 0.05, 0.2), against_wall=True),
        LayoutItem("plant", "potted_plant", (0.14, 0.14, 0.3)),
        LayoutItem("mug", "mug", (0.09, 0.09, 0.1)),
    ]
    items += [LayoutItem(f"pencil-{k + 1}", "pencil", (0.18, 0.01, 0.01)) for k in range(3)]
    books = []
    for s in range(2):
        ids = [f"book-{6 * s + b + 1}" for b in range(6)]
        books.append(ids)
        for b, bid in enumerate(ids):
            items.append(LayoutItem(bid, "book", (0.24 - 0.01 * b, 0.17 - 0.005 * b, 0.03),
                                    against_wall=(s == 0 and b == 0)))
    cons: list = [Stack(a, b) for ids in books for b, a in zip(ids, ids[1:])]
    cons += [
        HeatPoint(("laptop",), (0.8, 0.2)),
        HeatPoint(("plate",), (1.35, 0.2)),
        HeatPoint(("mug",), (0.25, 0.2)),
        Distance("plant", books[0][0], 0.02, 0.1, between="footprints"),
        Distance(books[0][0], "binder", 0.02, 0.1, between="footprints"),
        Distance("binder", "frame", 0.02, 0.15, between="footprints"),
        # the mug also takes the paper's Rubik's cube's place at the front left (below), 0.5 m from the
        # frame on the back edge at the least
        Distance("frame", "mug", 0.1, 0.6, between="footprints"),
        Distance("pencil-1", "pencil-2", 0.01, 0.03, between="footprints"),
        Distance("pencil-2", "pencil-3", 0.01, 0.03, between="footprints"),
        # the plate also takes the paper's notepad's place at the front right: 0.55 m from the laptop
        FocalPoint("laptop", ("plate",), 0.5, 0.1, face=False),
        FocalPoint("mug", ("pencil-1", "pencil-2", "pencil-3"), 0.15, 0.05),
        FocalPoint("mug", (books[1][0],), 0.3, 0.1, face=False),
    ]
    return PaperScene("Desk", items, top, walls, cons, [], {}, 0.69, 37.0)


def tp_bedroom() -> PaperScene:
    """Tightly-packed bedroom (12): two beds rigidly grouped with a nightstand and a trunk, closet, rack, ...

    The bed group stands against a wall through its nightstand (the group's
    back middle); one wall constraint per rigid group, since members pulled
    to different walls would tear at the group.
    """
    room, walls = _room(4.2, 3.6)
    items = [
        LayoutItem("bed-1", "bed", (0.9, 2.0, 0.5)),
        LayoutItem("bed-2", "bed", (0.9, 2.0, 0.5)),
        LayoutItem("nightstand-1", "nightstand", (0.4, 0.4, 0.5), against_wall=True),
        LayoutItem("trunk", "trunk", (0.8, 0.4, 0.4)),
        LayoutItem("bookcase", "bookcase", (0.8, 0.3, 1.8), against_wall=True),
        LayoutItem("table", "table", (0.8, 0.5, 0.75), against_wall=True),
        LayoutItem("chair", "chair", (0.45, 0.45, 0.9)),
        LayoutItem("floor_lamp", "floor_lamp", (0.3, 0.3, 1.6)),
        LayoutItem("coat_rack", "coat_rack", (0.4, 0.4, 1.7)),
        LayoutItem("closet", "wardrobe", (1.0, 0.55, 2.0), against_wall=True),
        LayoutItem("rack", "shoe_rack", (0.6, 0.3, 0.5), against_wall=True),
        LayoutItem("nightstand-2", "nightstand", (0.4, 0.4, 0.5)),
    ]
    groups = [RigidGroup("beds", ("bed-1", "nightstand-1", "bed-2", "trunk"),
                         ((-0.7, 0.0, 0.0), (0.0, -0.8, 0.0), (0.7, 0.0, 0.0), (0.0, 1.25, 0.0)))]
    cons = [
        Distance("floor_lamp", "table", 0.0, 0.3, between="footprints"),
        Distance("floor_lamp", "chair", 0.0, 0.5, between="footprints"),
        Distance("chair", "table", 0.0, 0.15, between="footprints"),
        Distance("bookcase", "coat_rack", 0.05, 0.4, between="footprints"),
        Facing("chair", "table"),
        Distance("nightstand-2", "bed-2", 0.0, 0.2, between="footprints"),
    ]
    # a single start succeeds about one time in four: allow more fresh starts than the default 4
    return PaperScene("TP Bedroom", items, room, walls, cons, groups, {"restarts": 12}, 0.67, 22.0)


def tp_picnic() -> PaperScene:
    """Tightly-packed picnic (53): round tables with 4 rigidly attached chairs, rectangular tables, grills, cans."""
    w, d = 14.0, 11.0
    room = shapely.geometry.box(0, 0, w, d)
    walls = np.zeros((0, 2, 2))
    items, cons, groups = [], [], []
    for t in range(7):
        tid = f"round-{t + 1}"
        items.append(LayoutItem(tid, "round_table", (1.0, 1.0, 0.75)))
        chairs = tuple(f"chair-{4 * t + c + 1}" for c in range(4))
        items += [LayoutItem(c, "chair", (0.45, 0.45, 0.9)) for c in chairs]
        offs = ((0.0, -0.8, 0.0), (0.8, 0.0, math.pi / 2), (0.0, 0.8, math.pi), (-0.8, 0.0, -math.pi / 2))
        groups.append(RigidGroup(f"set-{t + 1}", (tid,) + chairs, ((0.0, 0.0, 0.0),) + offs))
    for t in range(3):
        items.append(LayoutItem(f"rect-{t + 1}", "picnic_table", (1.8, 1.5, 0.75)))
    grills = tuple(f"bbq-{k + 1}" for k in range(6))
    items += [LayoutItem(g, "bbq_grill", (0.9, 0.6, 1.0)) for g in grills]
    for a, b in zip(grills, grills[1:]):
        cons.append(Distance(a, b, 0.2, 0.6, between="footprints"))
    spots = [(1.0, 1.0), (13.0, 1.0), (1.0, 10.0), (13.0, 6.0)]
    for p in range(4):
        pair = (f"trash-{2 * p + 1}", f"trash-{2 * p + 2}")
        items += [LayoutItem(c, "trash_can", (0.5, 0.5, 0.9)) for c in pair]
        cons.append(Distance(pair[0], pair[1], 0.05, 0.3, between="footprints"))
        cons.append(HeatPoint(pair, spots[p]))
    items.append(LayoutItem("carousel", "carousel", (3.5, 3.5, 2.5)))
    cons.append(HeatPoint(("carousel",), (w / 2, d - 2.0)))
    return PaperScene("TP Picnic", items, room, walls, cons, groups, {}, 2.42, 109.0)


SCENES = {
    "theater-1": theater1,
    "theater-2-arc-0": lambda: theater2("arc", 0),
    "theater-2-arc-1": lambda: theater2("arc", 1),
    "theater-2-arc-2": lambda: theater2("arc", 2),
    "theater-2-seg-0": lambda: theater2("seg", 0),
    "theater-2-seg-1": lambda: theater2("seg", 1),
    "theater-2-seg-2": lambda: theater2("seg", 2),
    "picnic": picnic,
    "living-room": living_room,
    "desk": desk,
    "tp-bedroom": tp_bedroom,
    "tp-picnic": tp_picnic,
}
"""Scene key -> builder, in Table 1's order."""


def build_scene(key: str) -> PaperScene:
    """The scene ``key`` of :data:`SCENES`; raises KeyError naming the keys."""
    if key not in SCENES:
        raise KeyError(f"unknown scene {key!r}; known: {', '.join(SCENES)}")
    return SCENES[key]()
