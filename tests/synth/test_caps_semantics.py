"""The semantic database: inheritance, relations, scenarios, overrides, validation, YAML I/O."""

from __future__ import annotations

import math

import pytest

from pipeline.semantics_io import DEFAULT_SEMANTICS, SemanticsFileError, load_semantics, load_semantics_db
from synth.caps.semantics import (
    SemanticDB,
    SemanticsError,
    UnknownClassError,
    UnknownScenarioError,
    merge_semantics,
)


@pytest.fixture(scope="module")
def db():
    return load_semantics_db()


def test_default_database_covers_household_classes(db):
    for c in ["table", "desk", "counter", "bookshelf", "chair", "sofa", "book", "plate", "cup", "lamp",
              "plant", "vase", "laptop", "monitor", "cushion", "carafe"]:
        assert not db.info(c).abstract, c
    assert db.is_a("desk", "surface") and db.is_a("dining_table", "table") and db.is_a("sofa", "seating")
    assert not db.is_a("chair", "surface")


def test_inherited_relations_without_listing_every_class(db):
    # vase names no parents: it inherits small_object's {surface: 1} and so may rest on any surface
    assert db.may_rest_directly("vase", "sideboard") and db.may_rest_directly("vase", "dining_table")
    assert not db.may_rest_directly("vase", "chair")
    # a new class added by a user inherits too
    data = merge_semantics(load_semantics(), {"classes": {"teapot": {"is_a": "small_object", "size_m": [0.2, 0.15, 0.18]}}})
    db2 = SemanticDB(data)
    assert db2.may_rest_directly("teapot", "counter") and db2.may_rest_directly("teapot", "coffee_table")
    assert "teapot" in db2.child_classes("counter")
    assert "book" in db.child_classes("bookshelf") and "plate" not in db.child_classes("bookshelf")


def test_flags_and_piling_follow_the_paper(db):
    lamp, book, carafe, table = (db.info(c) for c in ("lamp", "book", "carafe", "table"))
    assert lamp.can_support is False and carafe.can_be_supported is False
    assert db.may_pile(book, book)  # books pile
    assert not db.may_pile(book, lamp)  # nothing on a lamp
    assert not db.may_pile(carafe, book)  # a carafe never on a book
    assert db.may_pile(carafe, table)  # but on its parent class


def test_children_relation_is_symmetric_to_parents():
    db = SemanticDB({"classes": {"shelf": {"children": ["trophy"]}, "trophy": {}}})
    assert db.may_rest_directly("trophy", "shelf") and not db.may_rest_directly("shelf", "trophy")


def test_scenarios_override_parent_weights(db):
    before = db.parent_weights("plate", "before supper")
    after = db.parent_weights("plate", "After-Supper")
    assert before["dining_table"] == 0.8 and before["counter"] == 0.2
    assert after["dining_table"] == 0.25 and after["counter"] == 0.75
    assert db.parent_weights("plate")["table"] == 1.0
    assert db.parent_weights("cup", "after supper") == db.parent_weights("cup")
    with pytest.raises(UnknownScenarioError, match="unknown scenario `dessert`"):
        db.parent_weights("plate", "dessert")


def test_orientation_constraint_per_parent_class(db):
    book = db.info("book")
    assert db.match_key("bookshelf", book.orientation) == "shelf"
    assert [round(math.degrees(o)) for o in book.orientation["shelf"].offsets_rad] == [0, 180]
    assert db.match_key("desk", book.orientation) == "object"
    assert db.info("plate").orientation["object"].offsets_rad is None  # free


def test_books_stand_in_rows_on_shelves_and_plates_hold_only_plates(db):
    book, plate, vase = (db.info(c) for c in ("book", "plate", "vase"))
    row = book.orientation["shelf"].row
    assert (row.front_axis, row.up_axis) == ("-x", "+y") and row.turned_size(book.size_m) == (0.035, 0.15, 0.22)
    assert book.orientation["object"].row is None  # on a table a book lies as modelled
    assert plate.centred_on == ("plate",) and db.may_pile(plate, plate)
    assert not db.may_pile(vase, plate) and not db.may_pile(book, plate)


def test_instance_overrides_class_defaults(db):
    lamp = db.instance("lamp", {"can_support": True, "size_m": [0.2, 0.2, 0.3]})
    assert lamp.can_support is True and lamp.size_m == (0.2, 0.2, 0.3)
    assert db.info("lamp").can_support is False  # the class is unchanged
    with pytest.raises(SemanticsError, match="cannot override \\['parents'\\]"):
        db.instance("lamp", {"parents": {"floor": 1}})
    with pytest.raises(SemanticsError, match="`can_support` must be true or false"):
        db.instance("lamp", {"can_support": "no"})
    with pytest.raises(SemanticsError, match="footprint must be one of"):
        db.instance("lamp", {"footprint": "star"})


def test_unknown_class_names_the_fix(db):
    with pytest.raises(UnknownClassError, match="unknown class `teapot`.*Add it under `classes:`"):
        db.info("teapot")


@pytest.mark.parametrize(
    "data, match",
    [
        ({"classes": {"a": {"colour": 1}}}, "class `a`: unknown field"),
        ({"classes": {"a": {"is_a": "b"}, "b": {"is_a": "a"}}}, "inheritance cycle"),
        ({"classes": {"a": {"is_a": "zzz"}}}, "is_a names unknown class `zzz`"),
        ({"classes": {"a": {"parents": {"b": -1}}, "b": {}}}, "weight of `b` must be finite and >= 0"),
        ({"classes": {"a": {"parents": {"b": "x"}}, "b": {}}}, "weight of `b` must be a number"),
        ({"classes": {"a": {"parents": {"nope": 1}}}}, "unknown parent class `nope`"),
        ({"classes": {"a": {"parents": [1]}}}, "parents must map class -> weight"),
        ({"classes": {"a": {"can_support": 1}}}, "`can_support` must be true or false"),
        ({"classes": {"a": {"orientation": {"a": {"offsets_deg": []}}}}}, "offsets_deg must not be empty"),
        ({"classes": {"a": {"orientation": {"a": {"yaw": 3}}}}}, "orientation must be"),
        ({"classes": {"a": {"orientation": {"a": {"offsets_deg": ["x"]}}}}}, "must be numbers"),
        ({"classes": {"a": {"orientation": {"q": "free"}}}}, "orientation names unknown class `q`"),
        ({"classes": {"a": {"orientation": [1]}}}, "orientation must map parent class"),
        ({"classes": {"a": {"size_m": [1, 2]}}}, "size_m must be three positive numbers"),
        ({"classes": {"a": {"footprint": "hex"}}}, "footprint must be one of"),
        ({"classes": {"a": {"surfaces": {"kind": "top"}}}}, "surfaces must be a list"),
        ({"classes": {"a": {"surfaces": [{"kind": "roof"}]}}}, "kind one of"),
        ({"classes": {"a": {"surfaces": [{"kind": "top", "tilt": 1}]}}}, "unknown surface field"),
        ({"classes": {"a": {"surfaces": [{"kind": "top", "z_m": "high"}]}}}, "surface fields must be numbers"),
        ({"classes": {"a": {"surfaces": [{"kind": "shelves", "count": 0}]}}}, "count >= 1"),
        ({"classes": {"a": {"children": ["zz"]}}}, "children names unknown class `zz`"),
        ({"classes": {"a": {"orientation": {"a": {"row": "upright"}}}}}, "`row` must be \\{front: -x, up: \\+y"),
        ({"classes": {"a": {"orientation": {"a": {"row": {"front": "x"}}}}}}, "row `front` must be one of \\+x, -x"),
        ({"classes": {"a": {"orientation": {"a": {"row": {"front": "-x", "up": "+x"}}}}}}, "row `front` -x and `up` \\+x are parallel"),
        ({"classes": {"a": {"orientation": {"a": {"row": {"gap_m": -1}}}}}}, "row `gap_m` must be a length in metres >= 0"),
        ({"classes": {"a": {"orientation": {"a": {"row": {"gap_m": "wide"}}}}}}, "row `gap_m` must be a length"),
        ({"classes": {"a": {"centred_on": ["zz"]}}}, "class `a`: centred_on names unknown class `zz`"),
        ({"classes": {"a": 3}}, "class `a`: must be a mapping"),
        ({"classes": {"a": {}}, "scenarios": {"s": {"zz": {}}}}, "scenario `s`: unknown class `zz`"),
        ({"things": {}}, "expected a mapping with a `classes:`"),
    ],
)
def test_invalid_databases_name_class_and_field(data, match):
    with pytest.raises(SemanticsError, match=match):
        SemanticDB(data)


def test_merge_overrides_fields_and_rejects_unknown_sections():
    base = {"classes": {"a": {"can_support": True, "parents": {"t": 1}}, "t": {}}, "scenarios": {"s": {"a": {"t": 1}}}}
    out = merge_semantics(base, {"classes": {"a": {"can_support": False}}, "scenarios": {"s": {"a": {"t": 2}}}})
    assert out["classes"]["a"] == {"can_support": False, "parents": {"t": 1}}
    assert out["scenarios"]["s"]["a"]["t"] == 2 and base["scenarios"]["s"]["a"]["t"] == 1
    with pytest.raises(SemanticsError, match="unknown top-level key `furniture`"):
        merge_semantics(base, {"furniture": []})
    with pytest.raises(SemanticsError, match="class `a`: must be a mapping"):
        merge_semantics(base, {"classes": {"a": [1]}})


# --- YAML I/O (pipeline/semantics_io.py) ----------------------------------------------


def test_load_default_and_user_additions(tmp_path):
    extra = tmp_path / "mine.yaml"
    extra.write_text("classes:\n  lamp: {can_support: true}\n  teapot: {is_a: small_object, size_m: [0.2, 0.15, 0.18]}\n")
    db = load_semantics_db(extra, {"scenarios": {"tea time": {"teapot": {"coffee_table": 1}}}})
    assert db.info("lamp").can_support is True and db.is_a("teapot", "small_object")
    assert db.parent_weights("teapot", "tea time")["coffee_table"] == 1
    assert DEFAULT_SEMANTICS.exists()


def test_semantics_file_errors_name_the_file(tmp_path):
    with pytest.raises(SemanticsFileError, match="cannot read the semantics file"):
        load_semantics(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("classes: [unclosed\n")
    with pytest.raises(SemanticsFileError, match="bad.yaml: not valid YAML \\(line"):
        load_semantics(bad)
    lst = tmp_path / "list.yaml"
    lst.write_text("- a\n- b\n")
    with pytest.raises(SemanticsFileError, match="list.yaml: expected a mapping"):
        load_semantics(lst)
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text("classes:\n  book: {can_support: maybe}\n")
    with pytest.raises(SemanticsFileError, match="class `book`: `can_support` must be true or false"):
        load_semantics(wrong)
    top = tmp_path / "top.yaml"
    top.write_text("furniture: []\n")
    with pytest.raises(SemanticsFileError, match="top.yaml: semantics: unknown top-level key"):
        load_semantics(top)
