"""CAPS placement: shelves and stacks, support flags, proximity, densities, errors."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely
from hypothesis import example, given, settings
from hypothesis import strategies as st

from pipeline.semantics_io import load_semantics_db
from synth.caps import (
    Away,
    CapsLayout,
    Near,
    PlaceRequest,
    RequestError,
    SupportObject,
    UnknownClassError,
    place_objects,
    surfaces_of,
)
from synth.caps.minkowski import convex_xy, minkowski_difference, safe_translations
from synth.caps.planning import footprint_local_xy, rotate_xy
from test_caps_helpers import check_physical

FIVE_SHELVES = {"surfaces": [{"kind": "shelves", "count": 5, "bottom_m": 0.08, "board_m": 0.02, "inset_m": 0.02}]}
TOL = 1e-9


@pytest.fixture(scope="module")
def db():
    return load_semantics_db()


def test_bookshelf_surfaces_have_heights_and_clearances(db):
    so = SupportObject("bs", "bookshelf", (0.9, 0.3, 1.8), (1.0, 2.0, 0.0), 0.3, FIVE_SHELVES)
    surfs = surfaces_of(so, db.instance("bookshelf", FIVE_SHELVES).surfaces)
    assert [s.id for s in surfs] == [f"bs/shelf{i}" for i in range(5)]
    pitch = (1.8 - 0.08) / 5
    np.testing.assert_allclose([s.z_m for s in surfs], 0.08 + pitch * np.arange(5))
    np.testing.assert_allclose([s.clearance_m for s in surfs], pitch - 0.02)
    assert surfs[0].polygon.area == pytest.approx(0.86 * 0.26)
    sofa = surfaces_of(SupportObject("s", "sofa", (2.0, 0.9, 0.85), (0, 0, 0)), db.info("sofa").surfaces)[0]
    assert sofa.z_m == 0.45 and sofa.polygon.bounds[1] > -0.45 + 0.15  # the seat, in front of the backrest


BOOK = (0.15, 0.22, 0.035)  # as modelled, lying flat: cover width, height, thickness
UPRIGHT = (0.035, 0.15, 0.22)  # standing on a shelf, spine out


def _row_x(p, so):
    """A placement's centre along its shelf (the shelf's x), and across it (its y)."""
    return rotate_xy(np.array([p.pos_m[:2]]) - so.pos_m[:2], -so.yaw_rad)[0]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_hundred_books_stand_upright_side_by_side_spines_out(db, seed):
    so = SupportObject("bs", "bookshelf", (0.9, 0.3, 1.8), (1.0, 2.0, 0.0), 0.4, FIVE_SHELVES)
    res = place_objects([PlaceRequest("book", 100, on="bs")], [so], db, seed=seed)
    assert len(res.placements) == 100 and res.unplaced == ()
    assert {p.surface_id for p in res.placements} == {f"bs/shelf{i}" for i in range(5)}
    check_physical(res.layout)
    gap = db.info("book").orientation["shelf"].row.gap_m
    for p in res.placements:  # 100 books fit the five rows: none lies in a pile
        assert p.axes == ("-x", "+y") and p.size_m == pytest.approx(UPRIGHT) and p.support == "bs"
        assert p.yaw_rad == pytest.approx(0.4, abs=1e-12)  # spine (its front) faces the shelf's front
        front = _row_x(p, so)[1] + p.size_m[1] / 2
        assert front == pytest.approx(0.15 - 0.02 - gap, abs=1e-6)  # at the front edge, the gap behind it
    for k in range(5):
        xs = sorted(_row_x(p, so)[0] for p in res.placements if p.surface_id == f"bs/shelf{k}")
        assert xs[0] == pytest.approx(-0.45 + 0.02 + gap + 0.035 / 2, abs=1e-6)  # from the left end
        np.testing.assert_allclose(np.diff(xs), 0.035 + gap, atol=1e-6)  # side by side


def test_books_lie_in_piles_only_where_the_row_is_full(db):
    so = SupportObject("bs", "bookshelf", (0.9, 0.3, 1.8), (1.0, 2.0, 0.0), 0.4, FIVE_SHELVES)
    res = place_objects([PlaceRequest("book", 140, on="bs")], [so], db, seed=3)
    assert len(res.placements) == 140
    check_physical(res.layout)
    gap = db.info("book").orientation["shelf"].row.gap_m
    per_row = int((0.86 - gap) // (0.035 + gap))
    flat = [p for p in res.placements if p.axes is None]
    assert len(flat) == 140 - 5 * per_row > 0
    for p in flat:
        assert p.size_m == BOOK
        assert sum(1 for q in res.placements if q.surface_id == p.surface_id and q.axes) == per_row
    # and every book that stands was placed before the first that lies: no pile while a row had room
    order = [p.axes is None for p in res.placements]
    assert order == sorted(order)


def test_books_on_a_table_still_lie_flat(db):
    table = SupportObject("t", "coffee_table", (1.0, 0.55, 0.42), (0, 0, 0), 0.0)
    res = place_objects([PlaceRequest("book", 6, on="t")], [table], db, seed=0)
    assert len(res.placements) == 6 and all(p.axes is None and p.size_m == BOOK for p in res.placements)


def test_plates_stack_centred_on_plates_and_no_vase_stands_on_a_plate(db):
    on_plates = 0
    for seed in range(12):
        table = SupportObject("t", "side_table", (0.6, 0.6, 0.55), (0, 0, 0), 0.3)
        lay = CapsLayout(db, [table], seed=seed)
        res = lay.place([PlaceRequest("plate", 7, on="t"), PlaceRequest("vase", 1, on="t"), PlaceRequest("book", 3, on="t")])
        check_physical(lay)
        by = {p.id: p for p in lay.placements()}
        for p in by.values():
            if p.cls == "plate" and p.support in by:
                on_plates += 1
                assert by[p.support].cls == "plate"
                assert p.pos_m[:2] == pytest.approx(by[p.support].pos_m[:2], abs=1e-12), "a plate off the centre of its pile"
            if p.cls in ("vase", "book"):
                assert p.support not in by or by[p.support].cls != "plate", f"{p.id} stands on {p.support}"
        assert "vase_8" in by or any(u.cls == "vase" for u in res.unplaced)
    assert on_plates > 20  # seven plates on a 0.6 m table: piles


def test_a_vase_never_stands_on_a_plate_on_a_dining_table(db):
    for seed in range(10):
        table = SupportObject("dt", "dining_table", (1.6, 0.9, 0.75), (0, 0, 0), 0.0)
        res = place_objects([PlaceRequest("plate", 8, on="dt"), PlaceRequest("vase", 2, on="dt")], [table], db, seed=seed)
        assert all(p.support == "dt" for p in res.placements if p.cls == "vase")


def test_lamp_never_has_anything_on_it(db):
    desk = SupportObject("desk", "desk", (1.4, 0.7, 0.74), (0, 0, 0), 0.2)
    for seed in range(5):
        lay = CapsLayout(db, [desk], seed=seed)
        lay.place([PlaceRequest("lamp", 1, on="desk", ids=("lamp",), exact_xy_m=(0.2, 0.05))])
        res = lay.place([PlaceRequest("book", 40, on="desk"), PlaceRequest("cup", 10, on="desk")])
        assert len(res.placements) > 20
        lamp_fp = lay.footprint("lamp")
        for p in lay.placements():
            assert "lamp" not in p.supported_by and p.support != "lamp"
            if p.id != "lamp":
                assert lamp_fp.intersection(lay.footprint(p.id)).area < 1e-9
        check_physical(lay)
    # the same lamp with CANSUPPORT overridden to true does get books piled on it
    piled = 0
    for seed in range(5):
        lay = CapsLayout(db, [desk], seed=seed)
        lay.place([PlaceRequest("lamp", 1, on="desk", ids=("lamp",), exact_xy_m=(0.2, 0.05),
                                overrides={"can_support": True})])
        lay.place([PlaceRequest("book", 40, on="desk")])
        piled += sum(p.support == "lamp" for p in lay.placements())
    assert piled > 0


def test_carafe_never_rests_on_a_book(db):
    """The paper's Fig. 3: a tabletop with three books; the carafe goes only where the books are not."""
    table = SupportObject("table", "table", (1.2, 0.8, 0.75), (0, 0, 0), 0.0)
    book_xy = [(-0.3, 0.1), (0.1, -0.15), (0.35, 0.2)]
    on_books_for_books = 0
    for seed in range(30):
        lay = CapsLayout(db, [table], seed=seed)
        lay.place([PlaceRequest("book", 1, on="table", ids=(f"b{i}",), exact_xy_m=xy, yaw_rad=0.3)
                   for i, xy in enumerate(book_xy)])
        res = lay.place([PlaceRequest("carafe", 1, on="table", ids=("carafe",))])
        (c,) = res.placements
        assert c.support == "table" and c.supported_by == () and c.pos_m[2] == pytest.approx(0.75)
        for b in lay.placements():
            if b.cls == "book":
                assert lay.footprint("carafe").intersection(lay.footprint(b.id)).area < 1e-9
        # a book in the same place may land on the books (so the carafe's rule is what keeps it off)
        r = lay.place([PlaceRequest("book", 1, on="table")])
        on_books_for_books += r.placements[0].support != "table"
    assert on_books_for_books > 0


def test_fig3_safe_region_is_top_minus_book_sums(db):
    table = SupportObject("table", "table", (1.2, 0.8, 0.75), (0, 0, 0), 0.0)
    lay = CapsLayout(db, [table], seed=3)
    for i, xy in enumerate([(-0.3, 0.1), (0.1, -0.15), (0.35, 0.2)]):
        lay.place([PlaceRequest("book", 1, on="table", ids=(f"b{i}",), exact_xy_m=xy, yaw_rad=0.3)])
    top = lay.surfaces["table/top"].polygon
    fp = footprint_local_xy(db.info("carafe").size_m, "circle")
    safe = safe_translations(top, [convex_xy(lay.footprint(f"b{i}")) for i in range(3)], fp)
    assert 0 < safe.area < minkowski_difference(top, fp).area
    for seed in range(10):
        lay2 = CapsLayout(db, [table], seed=seed)
        for i, xy in enumerate([(-0.3, 0.1), (0.1, -0.15), (0.35, 0.2)]):
            lay2.place([PlaceRequest("book", 1, on="table", ids=(f"b{i}",), exact_xy_m=xy, yaw_rad=0.3)])
        c = lay2.place([PlaceRequest("carafe", 1, on="table")]).placements[0]
        # exact for the footprint's chosen orientation
        safe_c = safe_translations(top, [convex_xy(lay.footprint(f"b{i}")) for i in range(3)], rotate_xy(fp, c.yaw_rad))
        assert safe_c.buffer(1e-9).contains(shapely.Point(c.pos_m[:2]))


def test_exact_placement_and_its_failure(db):
    table = SupportObject("t", "table", (1.2, 0.8, 0.75), (0, 0, 0))
    lay = CapsLayout(db, [table])
    r = lay.place([PlaceRequest("book", 1, on="t", exact_xy_m=(0.1, 0.2), yaw_rad=0.0, ids=("a",))])
    assert r.placements[0].pos_m == pytest.approx((0.1, 0.2, 0.75))
    r = lay.place([PlaceRequest("book", 1, on="t", exact_xy_m=(0.58, 0.0), yaw_rad=0.0)])  # hangs over the edge
    assert r.placements == () and "exact position" in r.unplaced[0].reason


def test_what_does_not_fit_is_reported(db):
    nightstand = SupportObject("n", "nightstand", (0.45, 0.4, 0.55), (0, 0, 0))
    res = place_objects([PlaceRequest("lamp", 5, on="n")], [nightstand], db, seed=0)
    assert 1 <= len(res.placements) < 5
    assert len(res.unplaced) == 5 - len(res.placements)
    assert all("no safe" in u.reason and "n/top" in u.reason for u in res.unplaced)
    # a class whose parents are all absent, or present only with weight 0
    res = place_objects([PlaceRequest("floor_lamp", 1)], [nightstand], db)
    assert res.placements == () and "no surface its class may rest on" in res.unplaced[0].reason
    res = place_objects([PlaceRequest("monitor", 1)], [nightstand], db)
    assert res.placements == () and "weight 0" in res.unplaced[0].reason


def test_near_gaussian_and_directional_densities(db):
    table = SupportObject("t", "dining_table", (1.6, 0.9, 0.75), (0, 0, 0), 0.0)
    dist = {"uniform": [], "gaussian": []}
    left = 0
    n = 40
    for seed in range(n):
        for density in dist:
            lay = CapsLayout(db, [table], seed=seed)
            lay.place([PlaceRequest("plate", 1, on="t", ids=("p",), exact_xy_m=(0.0, 0.0), yaw_rad=0.0)])
            c = lay.place([PlaceRequest("cup", 1, on="t", near=(Near("p", 0.4, density, sigma_m=0.05),))]).placements[0]
            d = lay.footprint("p").distance(shapely.Point(c.pos_m[:2]))
            assert d <= 0.4 + 1e-9  # NEAR restricts the container
            dist[density].append(d)
        lay = CapsLayout(db, [table], seed=seed)
        lay.place([PlaceRequest("plate", 1, on="t", ids=("p",), exact_xy_m=(0.0, 0.0), yaw_rad=0.0)])
        near = Near("p", 0.15, "directional", direction_deg=90.0, kappa=6.0, sigma_m=0.05)
        f = lay.place([PlaceRequest("fork", 1, on="t", near=(near,), overrides={"can_be_supported": False})])
        x, y, _ = f.placements[0].pos_m
        left += x < -0.13 and -x > abs(y)  # beside the plate, on its left (-x for a plate of yaw 0)
    assert np.mean(dist["gaussian"]) < 0.6 * np.mean(dist["uniform"])
    assert left >= 0.85 * n


def test_away_keeps_its_distance(db):
    desk = SupportObject("d", "desk", (1.4, 0.7, 0.74), (0, 0, 0))
    for seed in range(10):
        lay = CapsLayout(db, [desk], seed=seed)
        lay.place([PlaceRequest("laptop", 1, on="d", ids=("lap",), exact_xy_m=(0, 0), yaw_rad=0.0)])
        c = lay.place([PlaceRequest("cup", 1, on="d", away=(Away("lap", 0.2),))]).placements[0]
        assert lay.footprint("lap").distance(lay.footprint(c.id)) >= 0.2 - 1e-3  # buffer is a polygon


def test_container_and_forbidden_polygons(db):
    desk = SupportObject("d", "desk", (1.4, 0.7, 0.74), (0, 0, 0))
    left_half = shapely.box(-0.7, -0.35, 0.0, 0.35)
    ell = shapely.Polygon([(-0.7, -0.35), (-0.3, -0.35), (-0.3, 0.0), (0.0, 0.0), (0.0, 0.35), (-0.7, 0.35)])
    res = place_objects([PlaceRequest("cup", 15, on="d", container_m=(left_half,), forbidden_m=(ell,))], [desk], db)
    assert len(res.placements) > 3
    for p in res.placements:
        fp = res.layout.footprint(p.id)
        assert left_half.buffer(1e-9).covers(fp) and fp.intersection(ell).area < 1e-9


def test_secondary_distribution_favours_objects(db):
    sup = [SupportObject("a", "dining_table", (1.6, 0.9, 0.75), (0, 0, 0)),
           SupportObject("b", "dining_table", (1.6, 0.9, 0.75), (3, 0, 0))]
    on_a = 0
    total = 0
    for seed in range(10):
        res = place_objects([PlaceRequest("cup", 10, secondary={"a": 9.0, "b": 1.0})], sup, db, seed=seed)
        on_a += sum(p.surface_id == "a/top" for p in res.placements)
        total += len(res.placements)
    assert total == 100 and 0.8 <= on_a / total <= 0.97


def test_on_several_objects_spreads_over_them_only(db):
    sup = [SupportObject("a", "dining_table", (1.6, 0.9, 0.75), (0, 0, 0)),
           SupportObject("b", "dining_table", (1.6, 0.9, 0.75), (3, 0, 0)),
           SupportObject("c", "dining_table", (1.6, 0.9, 0.75), (6, 0, 0))]
    res = place_objects([PlaceRequest("plate", 12, on=("a", "b"))], sup, db, seed=4)
    assert not res.unplaced and {p.surface_id for p in res.placements} == {"a/top", "b/top"}
    with pytest.raises(RequestError, match="`on` names no surface"):
        place_objects([PlaceRequest("plate", 1, on=())], sup, db)
    with pytest.raises(RequestError, match="no surface or supporting object `zz`"):
        place_objects([PlaceRequest("plate", 1, on=("a", "zz"))], sup, db)


def test_floor_is_a_surface_with_furniture_forbidden(db):
    floor = shapely.Polygon([(0, 0), (4, 0), (4, 3), (0, 3)], [[(1.8, 1.3), (2.2, 1.3), (2.2, 1.7), (1.8, 1.7)]])
    table = SupportObject("t", "table", (1.2, 0.8, 0.75), (1.0, 1.0, 0.0), 0.5)
    res = place_objects([PlaceRequest("floor_lamp", 10), PlaceRequest("cup", 3)], [table], db, floor_polygon=floor, seed=2)
    lamps = [p for p in res.placements if p.cls == "floor_lamp"]
    assert len(lamps) >= 5 and all(p.support == "floor" and p.pos_m[2] == 0 for p in lamps)
    for p in lamps:
        fp = res.layout.footprint(p.id)
        assert floor.buffer(1e-9).covers(fp) and fp.intersection(res.layout.footprint("t")).area < 1e-9
    assert all(p.support == "t" for p in res.placements if p.cls == "cup")


def test_request_errors_name_the_problem(db):
    table = SupportObject("t", "table", (1.2, 0.8, 0.75), (0, 0, 0))
    lay = CapsLayout(db, [table, SupportObject("c", "chair", (0.45, 0.5, 0.9), (3, 0, 0))])
    with pytest.raises(RequestError, match="no surface or supporting object `shelf9`"):
        lay.place([PlaceRequest("book", 1, on="shelf9")])
    with pytest.raises(RequestError, match="class `cushion` may not rest on `b` \\(bookshelf\\).*Add `bookshelf`"):
        CapsLayout(db, [SupportObject("b", "bookshelf", (0.9, 0.3, 1.8), (0, 0, 0))]).place(
            [PlaceRequest("cushion", 1, on="b")])
    with pytest.raises(RequestError, match="`c` \\(chair\\) has no support surfaces"):
        lay.place([PlaceRequest("book", 1, on="c")])
    with pytest.raises(RequestError, match="count must be a whole number"):
        lay.place([PlaceRequest("book", -1)])
    with pytest.raises(RequestError, match="abstract"):
        lay.place([PlaceRequest("small_object", 1)])
    with pytest.raises(RequestError, match="give `size_m`"):
        CapsLayout(db.__class__({"classes": {"t": {"surfaces": [{"kind": "top"}]}, "x": {"parents": {"t": 1}}}}),
                   [SupportObject("t", "t", (1, 1, 1), (0, 0, 0))]).place([PlaceRequest("x", 1)])
    with pytest.raises(RequestError, match="2 ids given for count 1"):
        lay.place([PlaceRequest("book", 1, ids=("a", "b"))])
    with pytest.raises(RequestError, match="id `t` is used twice"):
        lay.place([PlaceRequest("book", 1, ids=("t",))])
    with pytest.raises(RequestError, match="id `t` is used twice"):
        lay.add_support(SupportObject("t", "table", (1, 1, 1), (0, 0, 0)))
    with pytest.raises(RequestError, match="proximity anchor `ghost`"):
        lay.place([PlaceRequest("cup", 1, on="t", near=(Near("ghost", 0.2),))])
    with pytest.raises(RequestError, match="id `a` is used twice"):
        lay.place([PlaceRequest("book", 1, on="t", ids=("a",)), PlaceRequest("cup", 1, on="t", ids=("a",))])
    # a bad request anywhere in a call places nothing
    n_before = len(lay.placements())
    with pytest.raises(RequestError, match="proximity anchor `ghost`"):
        lay.place([PlaceRequest("book", 3, on="t"), PlaceRequest("cup", 1, on="t", away=(Away("ghost", 0.2),))])
    assert len(lay.placements()) == n_before and len(lay.objects) == n_before
    with pytest.raises(RequestError, match="too small for its surface inset"):
        CapsLayout(db, [SupportObject("tiny", "table", (0.01, 0.01, 0.7), (0, 0, 0))])
    with pytest.raises(RequestError, match="leave no clearance"):
        CapsLayout(db, [SupportObject("b", "bookshelf", (0.9, 0.3, 0.2), (0, 0, 0),
                                      overrides={"surfaces": [{"kind": "shelves", "count": 10, "board_m": 0.05}]})])
    with pytest.raises(UnknownClassError, match="unknown class `teapot`"):
        lay.place([PlaceRequest("teapot", 1)])


def test_requests_from_dicts_and_their_errors(db):
    from synth.caps import requests_from_dicts

    shelf = SupportObject("bs", "bookshelf", (0.9, 0.3, 1.8), (0, 0, 0))
    table = SupportObject("dt", "dining_table", (1.6, 0.9, 0.75), (3, 0, 0))
    reqs = requests_from_dicts([
        {"class": "book", "count": 20, "on": "bs"},
        {"class": "plate", "count": 1, "on": "dt", "ids": ["p1"], "exact_xy_m": [3.0, 0.0], "yaw_deg": 0},
        {"class": "fork", "on": "dt", "overrides": {"can_be_supported": False},
         "near": [{"anchor": "p1", "distance_m": 0.15, "density": "directional", "direction_deg": 90}]},
        {"class": "cup", "on": "dt", "away": [{"anchor": "p1", "distance_m": 0.3}],
         "forbidden_m": [[[3.3, -0.45], [3.8, -0.45], [3.8, 0.45], [3.3, 0.45]]]},
    ])
    res = place_objects(reqs, [shelf, table], db, seed=0)
    assert res.unplaced == () and len(res.placements) == 23
    cup = next(p for p in res.placements if p.cls == "cup")
    assert cup.footprint_m().distance(res.layout.footprint("p1")) >= 0.3 - 1e-3 and cup.pos_m[0] < 3.3
    kw = cup.placement_fields()
    assert kw["support"] == "dt" and kw["pos_m"][2] == pytest.approx(0.75) and kw["cls"] == "cup"
    bad = [
        ("x", "must be a mapping"),
        ({"count": 2}, "needs `class:`"),
        ({"class": "book", "colour": 1}, "unknown field\\(s\\) \\['colour'\\]"),
        ({"class": "book", "count": -2}, "`count` must be a whole number"),
        ({"class": "book", "exact_xy_m": [1]}, "`exact_xy_m` must be \\[x, y\\]"),
        ({"class": "book", "yaw_deg": 1, "yaw_rad": 1}, "not both"),
        ({"class": "book", "yaw_deg": "left"}, "`yaw_deg` must be a number"),
        ({"class": "book", "overrides": [1]}, "`overrides` must be a mapping"),
        ({"class": "book", "container_m": [[[0, 0], [1, 1], [2, 2]]]}, "not a simple polygon"),
        ({"class": "book", "container_m": [1]}, "must be a list of polygons"),
        ({"class": "book", "near": [{"anchor": "a"}]}, "needs `anchor`"),
        ({"class": "book", "near": [{"anchor": "a", "distance_m": 1, "x": 1}]}, "unknown field"),
        ({"class": "book", "near": [{"anchor": "a", "distance_m": 1, "density": "cauchy"}]}, "`density` must be one of"),
        ({"class": "book", "near": [{"anchor": "a", "distance_m": "far"}]}, "must be numbers"),
        ({"class": "book", "away": [{"anchor": "a"}]}, "needs exactly `anchor`"),
        ({"class": "book", "away": [{"anchor": "a", "distance_m": "far"}]}, "`distance_m` must be a number"),
        ({"class": "book", "secondary": [1]}, "`secondary` must map"),
    ]
    for item, match in bad:
        with pytest.raises(RequestError, match="objects\\[0\\].*" + match):
            requests_from_dicts([item])
    with pytest.raises(RequestError, match="must be a list of requests"):
        requests_from_dicts({"class": "book"})


def test_same_seed_same_layout(db):
    sup = [SupportObject("dt", "dining_table", (1.6, 0.9, 0.75), (0, 0, 0)),
           SupportObject("bs", "bookshelf", (0.9, 0.3, 1.8), (3, 0, 0), 0.5)]
    reqs = [PlaceRequest("book", 30), PlaceRequest("plate", 6), PlaceRequest("cup", 6)]
    a = place_objects(reqs, sup, db, scenario="before supper", seed=7).placements
    b = place_objects(reqs, sup, db, scenario="before supper", seed=7).placements
    c = place_objects(reqs, sup, db, scenario="before supper", seed=8).placements
    assert a == b and a != c


@settings(max_examples=12, deadline=None)
@given(st.integers(0, 2**31 - 1))
@example(35476)  # GEOS's float overlay raised a TopologyException on this one's safe region
def test_random_scenes_are_physically_valid(seed):
    db = load_semantics_db()
    rng = np.random.default_rng(seed)
    kinds = [("dining_table", (1.6, 0.9, 0.75)), ("desk", (1.4, 0.7, 0.74)), ("counter", (2.0, 0.6, 0.9)),
             ("bookshelf", (0.9, 0.3, 1.8)), ("nightstand", (0.45, 0.4, 0.55))]
    sup = []
    for i in range(int(rng.integers(1, 5))):
        k, size = kinds[int(rng.integers(len(kinds)))]
        sup.append(SupportObject(f"s{i}", k, size, (3.0 * i, 0.0, 0.0), float(rng.uniform(-np.pi, np.pi))))
    classes = ["book", "plate", "cup", "lamp", "carafe", "vase", "laptop", "fork"]
    reqs = [PlaceRequest(c, int(rng.integers(0, 12))) for c in rng.choice(classes, 4, replace=False)]
    res = place_objects(reqs, sup, db, scenario=str(rng.choice(["before supper", "after supper"])), seed=seed)
    lay = res.layout
    assert len(res.placements) + len(res.unplaced) == sum(r.count for r in reqs)
    check_physical(lay)
    for p in lay.placements():
        under = [lay.objects[u].cls for u in p.supported_by]
        assert not any(c in ("lamp", "cup", "carafe", "vase", "laptop", "fork") for c in under)  # CANSUPPORT false
        if p.cls == "carafe":
            assert p.supported_by == ()  # CANBESUPPORTED false
    if lay.placements():
        victim = lay.placements()[int(rng.integers(len(lay.placements())))].id
        lay.remove(victim)
        check_physical(lay)


def test_cushions_go_on_seats_and_beds_by_weight(db):
    sup = [SupportObject("s", "sofa", (2.0, 0.9, 0.85), (0, 0, 0)), SupportObject("b", "bed", (1.6, 2.0, 0.55), (3, 0, 0)),
           SupportObject("t", "table", (1.2, 0.8, 0.75), (6, 0, 0))]
    where = []
    for seed in range(10):
        res = place_objects([PlaceRequest("cushion", 4)], sup, db, seed=seed)
        assert res.unplaced == ()
        where += [p.surface_id for p in res.placements]
        for p in res.placements:
            if p.surface_id == "s/top":
                assert p.pos_m[2] >= 0.45 - 1e-9  # on the seat, 0.45 m up
    assert "t/top" not in where  # weight 0 on plain surfaces
    assert 0.45 <= where.count("s/top") / len(where) <= 0.75  # seating 3 : bed 2
