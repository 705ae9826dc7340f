"""Piles and dependency tracking; scenarios and redistribution (sections 3.4.3 and 3.4.4)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.semantics_io import load_semantics_db
from synth.caps import CapsLayout, PlaceRequest, RequestError, SupportObject, UnknownScenarioError
from test_caps_helpers import check_physical

BOOK_H = 0.035


@pytest.fixture(scope="module")
def db():
    return load_semantics_db()


def stack(lay, on, xy, n, prefix="s", yaw=0.0):
    for i in range(n):
        lay.place([PlaceRequest("book", 1, on=on, ids=(f"{prefix}{i}",), exact_xy_m=xy, yaw_rad=yaw)])


def test_exact_books_pile_up(db):
    lay = CapsLayout(db, [SupportObject("t", "table", (1.2, 0.8, 0.75), (0, 0, 0))])
    stack(lay, "t", (0.1, 0.1), 4)
    z = [lay.objects[f"s{i}"].z for i in range(4)]
    np.testing.assert_allclose(z, 0.75 + BOOK_H * np.arange(4))
    assert [lay.objects[f"s{i}"].support for i in range(4)] == ["t", "s0", "s1", "s2"]
    assert lay.pile("s1") == ["s1", "s2", "s3"]
    assert sorted(lay.pile("t")) == ["s0", "s1", "s2", "s3"]


def test_moving_a_table_moves_its_pile(db):
    table = SupportObject("t", "table", (1.2, 0.8, 0.75), (1.0, 1.0, 0.0), 0.2)
    lay = CapsLayout(db, [table], seed=4)
    stack(lay, "t", (1.2, 1.1), 3, yaw=0.2)
    lay.place([PlaceRequest("cup", 6, on="t"), PlaceRequest("book", 10, on="t")])
    before = {p.id: p for p in lay.placements()}

    def in_table_frame(p, pose):
        x, y, yaw = pose
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = p.pos_m[0] - x, p.pos_m[1] - y
        return (c * dx + s * dy, -s * dx + c * dy, p.pos_m[2], math.remainder(p.yaw_rad - yaw, 2 * math.pi))

    moved = lay.move_support("t", pos_m=(3.0, -1.0, 0.0), yaw_rad=1.4)
    assert sorted(moved) == sorted(before)
    after = {p.id: p for p in lay.placements()}
    for pid, p in before.items():
        np.testing.assert_allclose(in_table_frame(after[pid], (3.0, -1.0, 1.4)), in_table_frame(p, (1.0, 1.0, 0.2)), atol=1e-9)
        assert after[pid].support == p.support and after[pid].supported_by == p.supported_by
    check_physical(lay)
    # raising it (a table on a platform) lifts the pile too
    lay.move_support("t", pos_m=(3.0, -1.0, 0.1))
    assert lay.objects["s0"].z == pytest.approx(0.85)
    check_physical(lay)
    with pytest.raises(RequestError, match="`ghost` is not a supporting object"):
        lay.move_support("ghost", pos_m=(0, 0, 0))


def test_removing_the_bottom_book_resettles_the_books_above(db):
    lay = CapsLayout(db, [SupportObject("t", "table", (1.2, 0.8, 0.75), (0, 0, 0))])
    stack(lay, "t", (0.1, 0.1), 3)
    res = lay.remove("s0")
    assert sorted(p.id for p in res.placements) == ["s1", "s2"] and res.unplaced == ()
    assert lay.objects["s1"].z == pytest.approx(0.75) and lay.objects["s1"].support == "t"
    assert lay.objects["s2"].z == pytest.approx(0.75 + BOOK_H) and lay.objects["s2"].support == "s1"
    assert "s0" not in lay.objects and lay.objects["s1"].under == set()
    check_physical(lay)
    with pytest.raises(RequestError, match="`s0` is not a placed object"):
        lay.remove("s0")


def test_a_bridge_that_loses_a_pillar_is_placed_again(db):
    lay = CapsLayout(db, [SupportObject("t", "table", (1.2, 0.8, 0.75), (0, 0, 0))], seed=1)
    lay.place([PlaceRequest("book", 1, on="t", ids=("a",), exact_xy_m=(0.0, 0.0), yaw_rad=0.0)])
    lay.place([PlaceRequest("book", 1, on="t", ids=("b",), exact_xy_m=(0.2, 0.0), yaw_rad=0.0)])
    lay.place([PlaceRequest("book", 1, on="t", ids=("c",), exact_xy_m=(0.1, 0.0), yaw_rad=0.0)])
    assert lay.objects["c"].under == {"a", "b"}
    lay.place([PlaceRequest("book", 1, on="t", ids=("d",), exact_xy_m=(0.1, 0.02), yaw_rad=0.0)])
    assert lay.objects["d"].support == "c"
    res = lay.remove("a")
    # c would tip off b (its centre is outside the contact), so it is placed again on the table
    assert {p.id for p in res.placements} == {"c", "d"}
    c = lay.objects["c"]
    assert c.surface == "t/top" and not np.allclose(c.xy, (0.1, 0.0))
    check_physical(lay)


def test_scenario_switch_moves_plates_in_proportion(db):
    sup = [SupportObject("dt", "dining_table", (1.6, 0.9, 0.75), (0, 0, 0)),
           SupportObject("ct", "counter", (2.0, 0.6, 0.9), (3, 0, 0), math.pi / 2)]
    n_plates, seeds = 10, 40
    before, after = [], []
    for seed in range(seeds):
        lay = CapsLayout(db, sup, scenario="before supper", seed=seed)
        res = lay.place([PlaceRequest("plate", n_plates)])
        assert len(res.placements) == n_plates
        before.append(np.mean([p.surface_id == "ct/top" for p in res.placements]))
        ids = sorted(p.id for p in res.placements)
        res = lay.set_scenario("after supper")
        assert sorted(p.id for p in res.placements) == ids and res.unplaced == ()
        after.append(np.mean([p.surface_id == "ct/top" for p in lay.placements()]))
        check_physical(lay)
    assert np.mean(before) == pytest.approx(0.2, abs=0.07)
    assert np.mean(after) == pytest.approx(0.75, abs=0.07)


def test_scenario_switch_resettles_what_the_plates_supported(db):
    sup = [SupportObject("dt", "dining_table", (1.0, 0.6, 0.75), (0, 0, 0)),
           SupportObject("ct", "counter", (2.0, 0.6, 0.9), (3, 0, 0))]
    resettled = 0
    for seed in range(8):
        lay = CapsLayout(db, sup, scenario="before supper", seed=seed)
        lay.place([PlaceRequest("plate", 6, overrides={"can_support": True})])  # plates that books may lie on
        lay.place([PlaceRequest("book", 12, on="dt")])  # placed by hand: they stay on the table
        plates = {p.id for p in lay.placements() if p.cls == "plate"}
        on_plates = [p.id for p in lay.placements() if p.cls == "book" and set(p.supported_by) & plates]
        books_before = {p.id for p in lay.placements() if p.cls == "book"}
        lay.set_scenario("after supper")
        books_after = {p.id: p for p in lay.placements() if p.cls == "book"}
        assert set(books_after) == books_before
        for bid in on_plates:
            p = books_after[bid]
            assert p.surface_id == "dt/top" and not set(p.supported_by) & plates  # fell onto what stayed
            resettled += 1
        check_physical(lay)
    assert resettled > 0


def test_classes_whose_weights_do_not_change_stay_put(db):
    sup = [SupportObject("dt", "dining_table", (1.6, 0.9, 0.75), (0, 0, 0)),
           SupportObject("ct", "counter", (2.0, 0.6, 0.9), (3, 0, 0))]
    lay = CapsLayout(db, sup, scenario="before supper", seed=0)
    lay.place([PlaceRequest("cup", 5)])
    before = {p.id: p.pos_m for p in lay.placements()}
    res = lay.set_scenario("after supper")
    assert res.placements == ()
    assert {p.id: p.pos_m for p in lay.placements()} == before
    with pytest.raises(UnknownScenarioError, match="unknown scenario `brunch`"):
        lay.set_scenario("brunch")
    with pytest.raises(UnknownScenarioError, match="known scenarios: after_supper, before_supper"):
        CapsLayout(db, sup, scenario="brunch")


def test_moving_a_book_carries_the_books_above_and_leaves_the_one_below(db):
    lay = CapsLayout(db, [SupportObject("t", "table", (1.2, 0.8, 0.75), (0, 0, 0))], seed=2)
    stack(lay, "t", (0.1, 0.1), 4)
    res = lay.move_object("s1", (-0.3, -0.1), yaw_rad=0.5)
    assert sorted(p.id for p in res.placements) == ["s1", "s2", "s3"] and res.unplaced == ()
    s1, s2, s3 = (lay.objects[i] for i in ("s1", "s2", "s3"))
    assert s1.support == "t" and s1.z == pytest.approx(0.75) and s1.yaw == pytest.approx(0.5)
    np.testing.assert_allclose(s1.xy, (-0.3, -0.1))
    assert s2.support == "s1" and s3.support == "s2" and s3.z == pytest.approx(0.75 + 2 * BOOK_H)
    np.testing.assert_allclose(s3.xy, (-0.3, -0.1), atol=1e-12)
    assert lay.objects["s0"].over == set() and lay.objects["s0"].z == pytest.approx(0.75)
    check_physical(lay)
    # onto a spot that is not safe (over the edge): nothing moves
    before = {p.id: p for p in lay.placements()}
    res = lay.move_object("s1", (0.58, 0.0))
    assert res.placements == () and "cannot move" in res.unplaced[0].reason
    assert {p.id: p for p in lay.placements()} == before
    check_physical(lay)
    with pytest.raises(RequestError, match="`ghost` is not a placed object"):
        lay.move_object("ghost", (0, 0))
