"""What fits when not everything does: importance order, drops with their reasons, the named error."""

from __future__ import annotations

from pathlib import Path

import pytest
import shapely.geometry

from pipeline.errors import FurnitureListError, NothingFits
from pipeline.fitting import (
    fits_somewhere, importance_order, largest_free_rectangle, partial_summary, pre_drop, solver_priorities,
)
from pipeline.furniture import parse_furniture_list

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _list(text):
    return parse_furniture_list(text, source="t.yaml")


def test_extra_copies_go_before_any_class_and_priority_goes_first():
    fl = _list("items:\n  - {class: bed, count: 3}\n  - wardrobe\n  - {class: plant, priority: 5}\n")
    assert importance_order(fl.items) == ["plant", "bed-1", "wardrobe", "bed-2", "bed-3"]
    pr = solver_priorities(fl.items)
    assert pr["plant"] > pr["bed-1"] > pr["wardrobe"] > pr["bed-2"] > pr["bed-3"]


def test_priority_must_be_a_number():
    with pytest.raises(FurnitureListError, match=r"items\[0\]\.priority: must be a number"):
        _list("items:\n  - {class: bed, priority: high}\n")


def test_largest_free_rectangle_of_an_l_shape():
    ell = shapely.geometry.box(0, 0, 4, 1).union(shapely.geometry.box(0, 0, 1, 3))
    long, short = largest_free_rectangle(ell)
    assert long == pytest.approx(4.0, abs=0.05) and short == pytest.approx(1.0, abs=0.05)
    assert fits_somewhere(ell, (0.9, 2.9)) and fits_somewhere(ell, (3.9, 0.9))
    assert not fits_somewhere(ell, (1.5, 1.5))


def test_too_big_and_no_room_left_have_their_own_reasons():
    fl = _list("items:\n  - {class: bed, count: 3}\n  - {class: dining_table, size: [4.0, 1.0, 0.75]}\n")
    room = shapely.geometry.box(0, 0, 2.5, 2.5)  # 6.25 m2: one bed and a bit
    why = pre_drop(fl.items, room)
    assert set(why) == {"dining_table", "bed-2", "bed-3"}
    assert why["dining_table"].startswith("too big for any free region: the largest free rectangle is 2.5 x 2.5 m "
                                          "and the dining_table needs 4.0 x 1.0 m")
    assert "no floor left" in why["bed-3"] and "bed-1" in why["bed-3"]


def test_partial_summary_names_the_dropped():
    assert partial_summary({"unplaced": ["bed-2", "bed-3"], "placed": 9}) == "partial: 2 of 11 dropped (bed-2, bed-3)"
    assert partial_summary({"unplaced": [], "placed": 3}) == ""


needs_photo = pytest.mark.skipif(not (EXAMPLES / "room.jpg").is_file(), reason="examples/room.jpg is absent")


@needs_photo
def test_a_list_too_big_places_what_fits_in_order(tmp_path):
    from pipeline.run import RunOptions, run_photo

    f = tmp_path / "big.yaml"
    f.write_text("items:\n  - {class: bed, count: 6}\n  - {class: wardrobe, count: 4}\n"
                 "  - {class: dining_table, size: [4.0, 1.0, 0.75]}\n")
    res = run_photo(EXAMPLES / "room.jpg", f, options=RunOptions(), write=False)
    placed = {p.id for p in res.scene.placements}
    assert {"bed-1", "wardrobe-1"} <= placed
    r = res.scene.report
    assert len(r["unplaced"]) == 11 - len(placed) and r["collisions"] == 0
    assert all(r["unplaced_reasons"].get(u) for u in r["unplaced"])
    assert len(set(r["unplaced_reasons"].values())) > 1  # not one shared reason for all
    assert any(w.startswith(f"partial: {len(r['unplaced'])} of 11 dropped") for w in res.warnings)


@needs_photo
def test_nothing_placed_is_a_named_error_with_no_outputs(tmp_path):
    from pipeline.run import RunOptions, run_photo

    f = tmp_path / "huge.yaml"
    f.write_text("items:\n  - {class: bed, size: [4.5, 4.0, 0.5]}\n")
    out = tmp_path / "out"
    with pytest.raises(NothingFits, match=r"none of the 1 items fits .* too big for any free region"):
        run_photo(EXAMPLES / "room.jpg", f, out_dir=out, options=RunOptions())
    assert not out.exists() or not any(out.iterdir())


@needs_photo
def test_batch_says_partial_with_the_names(tmp_path):
    import csv
    import shutil

    from pipeline.batch import run_batch
    from pipeline.run import RunOptions

    d = tmp_path / "photos"
    d.mkdir()
    shutil.copy(EXAMPLES / "room.jpg", d / "room.jpg")
    f = tmp_path / "beds.yaml"
    f.write_text("items:\n  - {class: bed, count: 6}\n")
    out = tmp_path / "out"
    res = run_batch(d, f, out, options=RunOptions(), workers=1)
    (o,) = res.outcomes
    assert o.status == "ok" and o.unplaced
    row = next(csv.DictReader((out / "summary.csv").open()))
    assert row["message"].startswith(f"partial: {len(o.unplaced)} of 6 dropped (") and o.unplaced[0] in row["message"]
    assert f"partial: {len(o.unplaced)} of 6 dropped" in (out / "index.html").read_text()
