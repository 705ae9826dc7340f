"""Tests of the furniture list: schema, catalogue, examples and every user error."""

from __future__ import annotations

import math
import pickle
import re
import string
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pipeline import furniture as F
from pipeline.errors import FurnitureListError
from pipeline.furniture import (
    CONSTRAINT_TYPES,
    ConstraintType,
    FurnitureItem,
    ParamField,
    RefField,
    load_catalogue,
    load_furniture_list,
    parse_color,
    parse_furniture_list,
    register_constraint_type,
)
from pipeline.furniture.colors import _hex_rgb
from pipeline.furniture.entries import _ITEM_KEYS
from pipeline.furniture.parse import _TOP_KEYS
from pipeline.furniture.units import _UNITS_M

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"


def parse(text: str, **kw):
    return parse_furniture_list(text, source="t.yaml", **kw)


def fails(text: str, match: str, **kw):
    with pytest.raises(FurnitureListError, match=match):
        parse(text, **kw)


# --- the catalogue ------------------------------------------------------------

REQUIRED_CLASSES = (
    "sofa armchair chair dining_table coffee_table desk bed bookshelf tv_stand plant floor_lamp rug "
    "side_table wardrobe nightstand dresser bench office_chair"
).split()


def test_catalogue_has_the_common_classes_with_realistic_sizes():
    cat = load_catalogue()
    assert set(REQUIRED_CLASSES) <= set(cat)
    for name, e in cat.items():
        assert e.cls == name
        w, d, h = e.size_m
        if e.small:  # books, plates, cups...: placed on surfaces by CAPS
            assert 0.005 <= h <= 0.6 and 0.01 <= min(w, d) and max(w, d) <= 0.7, name
            continue
        assert 0.25 <= w <= 2.5 and 0.25 <= d <= 2.5, name
        assert (0.005 <= h <= 0.03) if e.floor_covering else (0.35 <= h <= 2.2), name
        assert all(0.0 <= c <= 1.0 for c in e.color_rgb)
        assert 0.0 <= e.min_clearance_front_m <= 1.5 and 0.0 <= e.min_clearance_back_m <= 1.5
    # a few facts any furnished room shows
    assert cat["sofa"].against_wall and cat["sofa"].large
    assert cat["rug"].floor_covering and not cat["rug"].against_wall
    assert cat["coffee_table"].size_m[2] < cat["dining_table"].size_m[2] < cat["bookshelf"].size_m[2]
    assert cat["bed"].size_m[1] > 1.9 and cat["chair"].size_m[0] < 0.6
    assert cat["dining_table"].surface and not cat["armchair"].surface


def test_catalogue_is_cached_and_callers_cannot_change_it():
    a = load_catalogue()
    a.pop("sofa")
    b = load_catalogue()
    assert "sofa" in b and b["chair"] is load_catalogue()["chair"]


def _cat_file(tmp_path, text):
    p = tmp_path / "cat.yaml"
    p.write_text(text)
    return p


@pytest.mark.parametrize(
    "text, match",
    [
        ("", r"cat\.yaml: the catalogue is empty"),
        ("[a, b]", r"line 1: must be a mapping of class names"),
        ("sofa:\n  color: red\n", r"line 2, sofa: missing `size`"),
        ("Sofa:\n  size: [1, 1, 1]\n  color: red\n", r"line 1, Sofa: class names are lower case"),
        ("a:\n  size: [1, 1, 1]\n  color: red\na:\n  size: [1, 1, 1]\n  color: red\n", r"line 4, a: duplicate class `a`"),
        ("a:\n  size: [1, 1, 1]\n  color: red\n  aliases: [b]\nc:\n  size: [1, 1, 1]\n  color: red\n  aliases: [b]\n",
         r"line 8, c\.aliases\[0\]: alias `b` is not a valid, unused name"),
        ("a:\n  size: [1, 1, 1]\n  color: red\n  aliases: [b]\nb:\n  size: [1, 1, 1]\n  color: red\n",
         r"alias\(es\) \['b'\] are also class names"),
        ("a:\n  size: [1, 1, 1]\n  colour: red\n", r"line 3, a\.colour: unknown key `colour`; did you mean `color`\?"),
        ("a:\n  size: [1, 1, 1]\n  color: red\n  description: 5\n", r"a\.description: must be text"),
    ],
)
def test_bad_catalogue_files_are_refused_with_the_line(tmp_path, text, match):
    with pytest.raises(FurnitureListError, match=match):
        load_catalogue(_cat_file(tmp_path, text))


def test_missing_catalogue_file_is_named(tmp_path):
    with pytest.raises(FurnitureListError, match=r"nope\.yaml: cannot read the catalogue"):
        load_catalogue(tmp_path / "nope.yaml")


def test_a_custom_catalogue_can_be_used(tmp_path):
    cat = load_catalogue(_cat_file(tmp_path, "pouffe:\n  size: [0.5, 0.5, 0.4]\n  color: teal\n  aliases: [pouf]\n"))
    fl = parse("items: [pouf]", catalogue=cat)
    assert fl.items[0].cls == "pouffe" and fl.items[0].color_rgb == (0.0, 128 / 255, 128 / 255)
    fails("items: [sofa]", r"unknown class `sofa`", catalogue=cat)


# --- the examples -------------------------------------------------------------


@pytest.mark.parametrize("name", ["living-room", "bedroom", "dining-room"])
def test_examples_load_and_fit_a_part_of_a_room(name):
    fl = load_furniture_list(EXAMPLES / f"{name}.yaml")
    assert fl.source.endswith(f"{name}.yaml")
    assert len(fl.items) >= 5 and len(fl.constraints) >= 4
    standing = sum(it.size_m[0] * it.size_m[1] for it in fl.items if not it.floor_covering)
    assert standing < 0.5 * 12.0, f"{name}: {standing:.2f} m^2 of furniture does not fit 12 m^2 easily"
    for it in fl.items:
        if not it.floor_covering:
            assert max(it.size_m[:2]) < 3.0
    # every constraint names items that are in the list
    ids = set(fl.ids)
    for c in fl.constraints:
        assert c.type in CONSTRAINT_TYPES
        for v in c.refs.values():
            assert v and set(v) <= ids


def test_example_living_room_reads_as_written():
    fl = load_furniture_list(EXAMPLES / "living-room.yaml")
    assert fl.item("tv").cls == "tv_stand" and fl.item("tv").against_wall
    assert fl.item("plant").against_wall  # set by its against_wall constraint
    face = [c for c in fl.constraints if c.type == "face" and c.refs["subject"] == ("sofa",)]
    assert face and face[0].refs["target"] == ("tv",)


# --- reading valid lists ------------------------------------------------------


def test_counts_expand_to_numbered_ids_across_entries():
    fl = parse("items:\n  - chair\n  - {class: chair, count: 2}\n  - sofa\n  - {class: armchair, count: 1}\n")
    assert fl.ids == ("chair-1", "chair-2", "chair-3", "sofa", "armchair")
    assert all(isinstance(it, FurnitureItem) for it in fl.items)
    assert fl.source == "t.yaml"


def test_user_ids_and_catalogue_defaults():
    fl = parse("items:\n  - {class: tv_stand, id: tv}\n  - {class: sofa, against_wall: false}\n")
    tv, sofa = fl.items
    cat = load_catalogue()
    assert (tv.id, tv.cls, tv.size_m, tv.color_rgb) == ("tv", "tv_stand", cat["tv_stand"].size_m, cat["tv_stand"].color_rgb)
    assert tv.against_wall and not sofa.against_wall
    assert sofa.large and sofa.min_clearance_front_m == cat["sofa"].min_clearance_front_m and not sofa.custom


def test_a_dining_chair_wants_its_free_floor_behind_it():
    # tucked at a table its front is under the table top; it needs room behind to be pulled out
    from pipeline.layout import layout_items

    cat = load_catalogue()
    assert cat["chair"].min_clearance_back_m == 0.6 and cat["chair"].min_clearance_front_m == 0.0
    assert cat["armchair"].min_clearance_back_m == 0.0 and cat["armchair"].min_clearance_front_m > 0
    fl = parse("items: [dining_table, chair, armchair]")
    items = {it.id: it for it in layout_items(fl)[0]}
    assert items["chair"].clearances() == (0.6, 0.0, 0.0, 0.0)  # (back, left, front, right)
    assert items["armchair"].clearances() == (0.0, 0.0, cat["armchair"].min_clearance_front_m, 0.0)


def test_class_names_are_normalised_and_aliases_resolved():
    fl = parse("items: ['Coffee table', couch, Floor-Lamp]")
    assert [it.cls for it in fl.items] == ["coffee_table", "sofa", "floor_lamp"]
    assert fl.ids == ("coffee_table", "sofa", "floor_lamp")


def test_sizes_take_units():
    fl = parse("items:\n  - {class: desk, size: [140cm, 700mm, 2.5ft]}\n  - {class: bench, size: [1e0, 0.4, 18in]}\n")
    assert fl.items[0].size_m == pytest.approx((1.4, 0.7, 0.762))
    assert fl.items[1].size_m == pytest.approx((1.0, 0.4, 0.4572))


@pytest.mark.parametrize(
    "color, rgb",
    [
        ('"#8a6f5a"', (0x8A / 255, 0x6F / 255, 0x5A / 255)),
        ("'#fff'", (1.0, 1.0, 1.0)),
        ("navy", (0.0, 0.0, 128 / 255)),
        ("Dark Olive Green", (0x55 / 255, 0x6B / 255, 0x2F / 255)),
        ("[0.5, 0.25, 1]", (0.5, 0.25, 1.0)),
        ("[1, 0, 0]", (1.0, 0.0, 0.0)),
        ("[255, 128, 0]", (1.0, 128 / 255, 0.0)),
    ],
)
def test_colour_forms(color, rgb):
    fl = parse(f"items:\n  - class: sofa\n    color: {color}\n")
    assert fl.items[0].color_rgb == pytest.approx(rgb)


def test_css_colour_table_is_consistent():
    assert len(F.CSS_COLORS) == 148
    assert F.CSS_COLORS["rebeccapurple"] == "663399" and F.CSS_COLORS["gray"] == F.CSS_COLORS["grey"]
    assert all(re.fullmatch(r"[0-9a-f]{6}", h) for h in F.CSS_COLORS.values())
    assert parse_color("#000") == (0.0, 0.0, 0.0)
    with pytest.raises(FurnitureListError, match=r"`blu` is not a colour; did you mean `blue`\?"):
        parse_color("blu")
    with pytest.raises(FurnitureListError, match=r"<color>, color: must be a colour name.*got \['a', 'b', 'c'\]"):
        parse_color(["a", "b", "c"])
    with pytest.raises(FurnitureListError, match=r"<color>, line 1, color: must be"):
        parse_color([0.5, 0.5])


def test_custom_class_with_size_and_no_colour():
    fl = parse("items:\n  - class: grand piano\n    size: [1.5, 1.9, 1.0]\n")
    (it,) = fl.items
    assert (it.cls, it.custom, it.color_rgb, it.against_wall, it.size_m) == ("grand_piano", True, None, False, (1.5, 1.9, 1.0))


def test_mesh_is_resolved_relative_to_the_list_file(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "fern.glb").write_bytes(b"glTF")
    lst = tmp_path / "list.yaml"
    lst.write_text("items:\n  - class: plant\n    mesh: meshes/fern.glb\n")
    fl = load_furniture_list(lst)
    assert fl.items[0].mesh == str((tmp_path / "meshes" / "fern.glb").resolve())
    assert Path(fl.items[0].mesh).is_absolute()


def test_item_shortcuts_become_constraints_with_defaults():
    fl = parse(
        "items:\n  - sofa\n  - {class: armchair, count: 2, near: sofa, face: [sofa]}\n"
        "  - {class: plant, away: armchair}\n  - {class: rug, at: [1.0, -2.0, 90]}\n  - {class: bench, at: [0, 0]}\n"
    )
    by_type = {c.type: c for c in fl.constraints if c.type != "at"}
    assert by_type["near"].refs == {"subject": ("armchair-1", "armchair-2"), "target": ("sofa",)}
    assert by_type["near"].params == {"max_m": 1.0, "weight": 1.0}
    assert by_type["face"].params["tolerance_rad"] == pytest.approx(math.radians(15))
    assert by_type["away"].refs["target"] == ("armchair-1", "armchair-2") and by_type["away"].params["min_m"] == 1.5
    at = [c for c in fl.constraints if c.type == "at"]
    assert at[0].refs == {"subject": ("rug",)} and at[0].params["xy_m"] == (1.0, -2.0)
    assert at[0].params["yaw_rad"] == pytest.approx(math.pi / 2)
    assert "yaw_rad" not in at[1].params
    assert at[0].where == "t.yaml, line 5, items[3].at"


def test_constraints_resolve_references_and_convert_units():
    fl = parse(
        "items:\n  - sofa\n  - {class: chair, count: 3}\n  - {class: tv_stand, id: tv}\n"
        "constraints:\n"
        "  - {type: distance, a: couch, b: [tv, chair-2], min: 40cm, weight: 2}\n"
        "  - {type: face, subject: chair, target: tv, tolerance: 30}\n"
        "  - {type: at, subject: tv, xy: [1, 2], yaw: -90}\n"
        "  - {type: against_wall, subject: chair-1}\n"
    )
    d, f, a, w = fl.constraints
    assert d.refs == {"a": ("sofa",), "b": ("chair-2", "tv")}  # in list order
    assert d.params == {"min_m": pytest.approx(0.4), "weight": 2.0}
    assert f.refs["subject"] == ("chair-1", "chair-2", "chair-3")
    assert f.params["tolerance_rad"] == pytest.approx(math.pi / 6)
    assert a.params["xy_m"] == (1.0, 2.0) and a.params["yaw_rad"] == pytest.approx(-math.pi / 2)
    assert w.params["gap_m"] == 0.05
    assert fl.item("chair-1").against_wall and not fl.item("chair-2").against_wall
    assert d.where == "t.yaml, line 6, constraints[0]"


def test_parsed_lists_are_frozen_picklable_and_hashable():
    fl = parse("items: [sofa, {class: chair, near: sofa}]")
    assert pickle.loads(pickle.dumps(fl)) == fl
    with pytest.raises(TypeError, match="read-only"):
        fl.constraints[0].params["max_m"] = 3.0
    with pytest.raises(AttributeError):
        fl.items[0].id = "x"  # type: ignore[misc]
    assert hash(fl.constraints[0]) == hash(parse("items: [sofa, {class: chair, near: sofa}]").constraints[0])
    with pytest.raises(KeyError, match=r"no item `bed` in t\.yaml; ids are sofa, chair"):
        fl.item("bed")


def test_yaml_merge_keys_and_anchors_work():
    fl = parse("items:\n  - &c {class: chair, color: red}\n  - {<<: *c, id: spare}\n")
    assert fl.ids == ("chair-1", "spare") and fl.items[1].color_rgb == (1.0, 0.0, 0.0)


def test_describe_constraint_types_lists_every_field():
    text = F.describe_constraint_types()
    for ct in CONSTRAINT_TYPES.values():
        assert f"`{ct.name}`" in text
        for name in ct.fields[1:]:
            assert f"`{name}`" in text


# --- the registry -------------------------------------------------------------


@pytest.fixture
def scratch_type():
    yield "wall_distance_test"
    CONSTRAINT_TYPES.pop("wall_distance_test", None)


def test_a_registered_constraint_type_is_parsed(scratch_type):
    register_constraint_type(ConstraintType(
        scratch_type, refs=(RefField("subject"),), params=(ParamField("min", "length", required=True),
                                                           ParamField("upright", "bool", default=True)),
    ))
    fl = parse(f"items: [sofa]\nconstraints:\n  - {{type: {scratch_type}, subject: sofa, min: 1.2}}\n")
    assert fl.constraints[0].params == {"min_m": 1.2, "upright": True, "weight": 1.0}
    fails(f"items: [sofa]\nconstraints:\n  - {{type: {scratch_type}, subject: sofa}}\n",
          rf"line 3, constraints\[0\]: `{scratch_type}` needs `min`")
    fails(f"items: [sofa]\nconstraints:\n  - {{type: {scratch_type}, subject: sofa, min: 1, upright: 3}}\n",
          r"constraints\[0\]\.upright: must be true or false, got 3")


@pytest.mark.parametrize(
    "ctype, match",
    [
        (ConstraintType("near", refs=(RefField("a"),)), r"`near` is already registered; pass replace=True"),
        (ConstraintType("x_test", refs=(RefField("a"), RefField("a"))), r"repeats or reuses the field\(s\) \['a'\]"),
        (ConstraintType("x_test", refs=(RefField("weight"),)), r"repeats or reuses the field\(s\) \['weight'\]"),
        (ConstraintType("x_test", refs=(RefField("a"),), params=(ParamField("p", "colour"),)), r"unknown kind `colour`"),
        (ConstraintType("x_test", refs=(RefField("a"),), distinct=(("a", "b"),)), r"names a field it does not have"),
        (ConstraintType("x_test", refs=(RefField("a"),), to_solver="distance"),  # type: ignore[arg-type]
         r"`to_solver` of `x_test` must be a function \(spec, plan\) -> None, got str"),
    ],
)
def test_bad_constraint_types_are_refused(ctype, match):
    with pytest.raises(ValueError, match=match):
        register_constraint_type(ctype)
    assert "x_test" not in CONSTRAINT_TYPES


# --- errors: the document -----------------------------------------------------


def test_the_error_of_the_brief_names_file_line_and_field():
    text = "# living room\nitems:\n  - sofa\n  - armchair\n  - class: coffee_table\n    id: ct\n    size: [1.2, -0.5, 0.4]\n"
    with pytest.raises(FurnitureListError) as e:
        parse_furniture_list(text, source="living.yaml")
    assert str(e.value) == (
        "living.yaml, line 7, items[2].size: must be 3 positive lengths in metres (width, depth, height), "
        "got [1.2, -0.5, 0.4]"
    )


@pytest.mark.parametrize(
    "text, match",
    [
        ("items:\n  - class: sofa\n   size: [1, 1, 1]\n", r"t\.yaml, line 3, column 4: YAML syntax error: .*check the indentation"),
        ("items:\n\t- sofa\n", r"t\.yaml, line 2, column 1: YAML syntax error: .*indent with spaces, not tabs"),
        ("items: [sofa\n", r"t\.yaml, line 1, column 8: YAML syntax error: the \[ here is never closed .*close it with \]"),
        # an unclosed quote: where the quote opens, not the end of the file where PyYAML gave up
        ("items:\n  - class: sofa\n  - class: \"chair\n  - bed\n",
         r"t\.yaml, line 3, column 12: YAML syntax error: the \" here is never closed .*close it with \""),
        ("items:\n  - sofa\n  - {class: 'chair, color: red}\n  - bed\n",
         r"t\.yaml, line 3, column 13: YAML syntax error: the ' here is never closed"),
        # closed by the next quote, two lines on: the quoted text that runs over a line end
        ("items:\n  - sofa\n  - class: \"chair\n  - bed\n  - \"lamp\"\n",
         r"t\.yaml, line 3, column 12: YAML syntax error: the text quoted with \" here runs on to line 5 .*close the \" on this line"),
        ("items: [sofa]\n---\nitems: [bed]\n", r"line 2, column 1: YAML syntax error: expected a single document in the stream but found another"),
        ("", r"t\.yaml: the file is empty"),
        ("# just a comment\n", r"t\.yaml: the file is empty"),
        ("- sofa\n- chair\n", r"t\.yaml, line 1: must be a mapping with `items:` \(a list of furniture\), got \['sofa', 'chair'\]"),
        ("sofa\n", r"line 1: must be a mapping with `items:` \(a list of furniture\), got 'sofa'"),
        ("constraints: []\n", r"line 1: missing `items:`"),
        ("items: sofa\n", r"line 1, items: must be a list of furniture entries"),
        ("items: []\n", r"line 1, items: is empty"),
        ("items:\n", r"line 1, items: must be a list of furniture entries \(each line starting with `- `\), got null"),
        ("version: 2\nitems: [sofa]\n", r"line 1, version: version 2 is not known"),
        ("items: [sofa]\nitem: [chair]\n", r"line 2, item: unknown key `item`; did you mean `items`\?"),
        ("items: [sofa]\nitems: [chair]\n", r"line 2, items: duplicate key `items` \(first on line 1\)"),
        ("items: [sofa]\n7: x\n", r"line 2: keys must be names, got 7"),
        ("items: [sofa]\nzzz: 1\n", r"unknown key `zzz`; valid keys are `items`, `constraints`, `version`"),
        ("items: !!python/object:os.system [ls]\n", r"line 1, items: the YAML tag `tag:yaml.org,2002:python/object:os.system` is not allowed"),
        ("items: !custom [sofa]\n", r"line 1, items: the YAML tag `!custom` is not allowed"),
        ("items: [!!set {sofa}]\n", r"line 1, items\[0\]: must be a class name or a mapping"),
        ("items: [!!python/name:os.system x]\n", r"line 1, items\[0\]: the YAML tag `tag:yaml.org,2002:python/name:os.system` is not allowed"),
        ("items: [{class: !!python/object/apply:os.system [ls]}]\n", r"items\[0\]\.class: the YAML tag .*python/object/apply:os.system` is not allowed"),
        ("items: [{class: sofa, color: !!binary aGk=}]\n", r"items\[0\]\.color: must be \"#rrggbb\".*got aGk="),
        ("items:\n  - class: sofa\n    count: !!python/int 3\n", r"line 3, items\[0\]\.count: the YAML tag .*python/int` is not allowed"),
        ("items: [sofa]\u0007\n", r"t\.yaml: not readable as YAML"),
    ],
)
def test_document_errors(text, match):
    fails(text, match)


def test_alias_bomb_is_refused_quickly():
    # 2**40 leaves if expanded; the error must come without expanding it
    doc = "items: [sofa, chair]\nconstraints:\n  - {type: near, subject: chair, target: &t0 [sofa, sofa]}\n"
    for i in range(1, 40):
        doc += f"  - {{type: near, subject: chair, target: &t{i} [*t{i - 1}, *t{i - 1}]}}\n"
    fails(doc, r"line 3, constraints\[1\]\.target\[0\]: must be an item id or a class name, got \['sofa', 'sofa'\]")


def test_merge_bomb_is_refused_quickly():
    # each level merges the one below twice: PyYAML's own flattening would build 2**40 pairs
    def level(i):
        if i == 0:
            return "&m0 {k0: 1}"
        return f"&m{i} {{<<: [{level(i - 1)}, *m{i - 1}], k{i}: 1}}"

    fails("items:\n  - {<<: " + level(40) + ", class: sofa}\n", r"line 2, items\[0\]\.k0: unknown key `k0`")
    fails("items:\n  - &a {class: sofa}\n  - {<<: [*a, *a], k: 1}\n", r"line 3, items\[1\]\.k: unknown key `k`")
    fl = parse("items:\n  - &a {class: chair, color: red}\n  - {<<: [*a, {color: blue}], count: 2}\n")
    assert [it.color_rgb for it in fl.items] == [(1.0, 0.0, 0.0)] * 3  # the first merge source wins


def test_merge_keys_take_only_mappings():
    fails("items:\n  - {<<: 3, class: sofa}\n", r"line 2, items\[0\]: a YAML merge \(`<<`\) takes a mapping")


def test_deep_nesting_is_refused():
    fails("items: " + "[" * 5000 + "]" * 5000 + "\n", r"^t\.yaml: YAML nested too deeply")
    level = "{k: 1}"
    for _ in range(70):
        level = f"{{<<: {level}}}"
    fails("items:\n  - " + level + "\n", r"line 2, items\[0\]: YAML merges \(`<<`\) nested too deeply")


def test_value_budget_is_enforced(monkeypatch):
    from pipeline.furniture import nodes

    monkeypatch.setattr(nodes, "MAX_NODES", 20)
    fails("items: [sofa, chair, bed, rug, desk, plant, bench, ottoman, dresser, wardrobe, armchair, bookshelf,"
          " side_table, tv_stand, floor_lamp, nightstand, sideboard, coffee_table, dining_table, office_chair]\n",
          r"line 1: the document holds more than 20 values")


@pytest.mark.parametrize(
    "item, match",
    [
        ("{class: sofa, count: !!int abc}", r"items\[0\]\.count: cannot read abc as YAML int"),
        ("{class: sofa, size: [!!float x, 1, 1]}", r"items\[0\]\.size: cannot read x as YAML float"),
    ],
)
def test_explicitly_tagged_values_that_do_not_parse(item, match):
    fails(f"items:\n  - {item}\n", match)


# --- errors: items ------------------------------------------------------------


@pytest.mark.parametrize(
    "item, match",
    [
        ("{}", r"line 2, items\[0\]: missing `class`"),
        ("42", r"line 2, items\[0\]: must be a class name or a mapping with `class:`, got 42"),
        ("{class: sofaa}", r"items\[0\]\.class: unknown class `sofaa`; did you mean `sofa`\? To add a custom class, give its size: `size: \[width, depth, height\]`"),
        ("{class: coutch}", r"unknown class `coutch`; did you mean `sofa`\?"),
        ("{class: spaceship}", r"unknown class `spaceship`; To add a custom class, give its size"),
        ("{class: '9lives', size: [1, 1, 1]}", r"items\[0\]\.class: `9lives` is not a class name"),
        ("{class: [sofa]}", r"items\[0\]\.class: must be a class name, got \['sofa'\]"),
        ("{class: '  '}", r"items\[0\]\.class: must be a class name, got '  '"),
        ("{class: sofa, size: [2, 0, 1]}", r"items\[0\]\.size: must be 3 positive lengths in metres \(width, depth, height\), got \[2, 0, 1\]"),
        ("{class: sofa, size: [2, 1]}", r"items\[0\]\.size: must be 3 positive lengths"),
        ("{class: sofa, size: [2, wide, 1]}", r"items\[0\]\.size: must be 3 positive lengths.*got \[2, 'wide', 1\]"),
        ("{class: sofa, size: ['2', 1, 1]}", r"items\[0\]\.size: must be 3 positive lengths"),
        ("{class: sofa, size: [2, .nan, 1]}", r"items\[0\]\.size: must be 3 positive lengths"),
        ("{class: sofa, size: [2, 1, 3 furlongs]}", r"items\[0\]\.size: must be 3 positive lengths"),
        ("{class: sofa, size: 2}", r"items\[0\]\.size: must be 3 positive lengths.*got 2"),
        ("{class: sofa, size: [200, 90, 80]}", r"larger than 10 m; sizes are in metres \(if you meant centimetres, write \[2\.0, 0\.9, 0\.8\]"),
        ("{class: sofa, count: 0}", r"items\[0\]\.count: must be a positive whole number, got 0"),
        ("{class: sofa, count: -2}", r"items\[0\]\.count: must be a positive whole number, got -2"),
        ("{class: sofa, count: 1.5}", r"items\[0\]\.count: must be a positive whole number, got 1\.5"),
        ("{class: sofa, count: two}", r"items\[0\]\.count: must be a positive whole number, got 'two'"),
        ("{class: sofa, count: true}", r"items\[0\]\.count: must be a positive whole number, got true"),
        ("{class: chair, count: 5000}", r"items\[0\]\.count: 5000 is more than a list may hold \(1000 items\)"),
        ("{class: sofa, colour: red}", r"line 2, items\[0\]\.colour: unknown key `colour`; did you mean `color`\?"),
        ("{class: sofa, sizes: [1, 1, 1]}", r"items\[0\]\.sizes: unknown key `sizes`; did you mean `size`\?"),
        ("{class: sofa, color: reddish}", r"items\[0\]\.color: `reddish` is not a colour; did you mean `red`\?"),
        ("{class: sofa, color: [1, 2]}", r"items\[0\]\.color: must be \"#rrggbb\", a CSS colour name, or \[r, g, b\]"),
        ("{class: sofa, color: [300, 0, 0]}", r"items\[0\]\.color: must be .*got \[300, 0, 0\]"),
        ("{class: sofa, color: [-1, 0, 0]}", r"items\[0\]\.color: must be"),
        ("{class: sofa, color: '#12345'}", r"items\[0\]\.color: `#12345` is not a colour"),
        ("{class: sofa, color: 255}", r"items\[0\]\.color: must be \"#rrggbb\""),
        ("{class: sofa, against_wall: 'yes please'}", r"items\[0\]\.against_wall: must be true or false, got 'yes please'"),
        ("{class: sofa, id: 'my sofa'}", r"items\[0\]\.id: `my sofa` is not a valid id"),
        ("{class: sofa, id: [a]}", r"items\[0\]\.id: must be a name"),
        ("{class: chair, count: 2, id: seat}", r"items\[0\]\.id: an `id` names one item, but this entry has count 2; drop `id` \(the items get ids chair-1, chair-2"),
        ("{class: chair, count: 2, at: [0, 0]}", r"items\[0\]\.at: `at` pins one item, but this entry has count 2"),
        ("{class: sofa, at: [0]}", r"items\[0\]\.at: must be \[x, y\] or \[x, y, yaw_deg\]"),
        ("{class: sofa, at: [0, 0, east]}", r"items\[0\]\.at: must be \[x, y\] or \[x, y, yaw_deg\].*got \[0, 0, 'east'\]"),
        ("{class: sofa, at: [1e9, 0]}", r"items\[0\]\.at: must be \[x, y\]"),
        ("{class: sofa, near: sofa}", r"items\[0\]\.near: names the item itself \(`sofa`\)"),
        ("{class: sofa, near: bed}", r"items\[0\]\.near: `bed` names no item in this list; ids: sofa; classes: sofa"),
        ("{class: sofa, face: {target: tv}}", r"items\[0\]\.face: must be an item id or class.*under `constraints:`"),
        ("{class: sofa, away: []}", r"items\[0\]\.away: is an empty list"),
    ],
)
def test_item_errors(item, match):
    fails(f"items:\n  - {item}\n", match)


def test_unquoted_hex_colour_is_explained():
    fails("items:\n  - class: sofa\n    color: #8a6f5a\n", r"line 3, items\[0\]\.color: is empty; a hex colour must be quoted")


def test_duplicate_ids_name_both_lines():
    fails("items:\n  - {class: sofa, id: a}\n  - {class: bed, id: a}\n", r"line 3, items\[1\]\.id: duplicate id `a` \(also on line 2\)")
    fails("items:\n  - {class: sofa, id: chair-2}\n  - {class: chair, count: 2}\n", r"line 3, items\[1\]: duplicate id `chair-2` \(also on line 2\)")


def test_an_id_may_not_be_another_class():
    fails("items:\n  - {class: armchair, id: chair}\n  - chair\n", r"items\[0\]\.id: id `chair` is also the class of other items")
    fails("items:\n  - {class: chair, id: chair}\n  - chair\n", r"items\[0\]\.id: id `chair` is also the class")
    assert parse("items:\n  - {class: armchair, id: chair}\n  - sofa\n").ids == ("chair", "sofa")


def test_too_many_items_in_all():
    fails("items:\n" + "  - {class: chair, count: 600}\n" * 2, r"line 2, items: 1200 items in all is more than a list may hold \(1000\)")


def test_mesh_errors(tmp_path):
    (tmp_path / "lists").mkdir()
    (tmp_path / "outside.glb").write_bytes(b"glTF")
    (tmp_path / "lists" / "notes.txt").write_text("x")
    lst = tmp_path / "lists" / "l.yaml"

    def check(mesh, match):
        lst.write_text(f"items:\n  - class: plant\n    mesh: {mesh}\n")
        with pytest.raises(FurnitureListError, match=match):
            load_furniture_list(lst)

    check("fern.glb", r"l\.yaml, line 3, items\[0\]\.mesh: mesh file `fern\.glb` does not exist \(looked for .*fern\.glb\)")
    check("../outside.glb", r"items\[0\]\.mesh: `\.\./outside\.glb` leads outside the list's folder")
    check(str(tmp_path / "outside.glb"), r"items\[0\]\.mesh: .* leads outside the list's folder")
    check("notes.txt", r"items\[0\]\.mesh: `notes\.txt` is not a mesh file; use one of \.glb")
    check("[a.glb]", r"items\[0\]\.mesh: must be a path to a mesh file")


# --- errors: constraints ------------------------------------------------------

_HEAD = "items:\n  - sofa\n  - {class: chair, count: 2}\n  - {class: tv_stand, id: tv}\nconstraints:\n"


@pytest.mark.parametrize(
    "entry, match",
    [
        ("near sofa", r"line 6, constraints\[0\]: must be a mapping like \{type: near"),
        ("{subject: sofa}", r"line 6, constraints\[0\]: missing `type`; one of: distance, near"),
        ("{type: nearby, subject: sofa, target: tv}", r"constraints\[0\]\.type: unknown constraint type `nearby`; did you mean `near`\?"),
        ("{type: [near]}", r"constraints\[0\]\.type: must be a constraint type"),
        ("{type: near, subject: sofa}", r"constraints\[0\]: `near` needs `target`"),
        ("{type: near, subject: sofa, target: tvv}", r"constraints\[0\]\.target: `tvv` names no item in this list; did you mean `tv`\?"),
        ("{type: near, subject: sofa, target: [tv, bed]}", r"constraints\[0\]\.target\[1\]: `bed` names no item"),
        ("{type: near, subject: sofa, target: {id: tv}}", r"constraints\[0\]\.target: must be an item id or a class name"),
        ("{type: near, subject: sofa, target: tv, maximum: 1}", r"constraints\[0\]\.maximum: unknown key `maximum`; did you mean `max`\?"),
        ("{type: near, subject: sofa, target: couch}", r"constraints\[0\]\.target: `subject` and `target` both name `sofa`"),
        ("{type: near, subject: sofa, target: tv, max: -1}", r"constraints\[0\]\.max: must be a length in metres from 0 to 1000"),
        ("{type: near, subject: sofa, target: tv, max: far}", r"constraints\[0\]\.max: must be a length.*got 'far'"),
        ("{type: near, subject: sofa, target: tv, weight: 0}", r"constraints\[0\]\.weight: must be a positive number, got 0"),
        ("{type: face, subject: sofa, target: tv, tolerance: wide}", r"constraints\[0\]\.tolerance: must be an angle in degrees"),
        ("{type: distance, a: sofa, b: tv}", r"constraints\[0\]: give `min`, `max` or both"),
        ("{type: distance, a: sofa, b: tv, min: 2, max: 1}", r"constraints\[0\]: `min` \(2 m\) is more than `max` \(1 m\); swap them"),
        ("{type: at, subject: chair, xy: [0, 0]}", r"constraints\[0\]\.subject: `at` takes one item in `subject`, but this names 2 \(chair-1, chair-2\)"),
        ("{type: at, subject: tv}", r"constraints\[0\]: `at` needs `xy`"),
        ("{type: at, subject: tv, xy: [0, 0, 0]}", r"constraints\[0\]\.xy: must be \[x, y\] in metres"),
        ("{type: at, subject: tv, xy: 3}", r"constraints\[0\]\.xy: must be \[x, y\]"),
        ("{type: near, type: face, subject: sofa, target: tv}", r"constraints\[0\]\.type: duplicate key `type`"),
    ],
)
def test_constraint_errors(entry, match):
    fails(_HEAD + f"  - {entry}\n", match)


def test_constraints_must_be_a_list():
    fails("items: [sofa]\nconstraints: {type: near}\n", r"line 2, constraints: must be a list of constraints")


def test_against_wall_contradiction():
    fails(
        "items:\n  - {class: sofa, against_wall: false}\nconstraints:\n  - {type: against_wall, subject: sofa}\n",
        r"line 2, items\[0\]\.against_wall: says false, but an `against_wall` constraint names this item",
    )


# --- errors: files ------------------------------------------------------------


def test_file_errors(tmp_path):
    with pytest.raises(FurnitureListError, match=r"missing\.yaml: no such file; check the path given to --furniture"):
        load_furniture_list(tmp_path / "missing.yaml")
    with pytest.raises(FurnitureListError, match=r": is not a file; give the path of a \.yaml furniture list"):
        load_furniture_list(tmp_path)
    big = tmp_path / "big.yaml"
    big.write_text("# " + "x" * (F.MAX_FILE_BYTES + 10))
    with pytest.raises(FurnitureListError, match=r"big\.yaml: \d+ bytes is too large for a furniture list"):
        load_furniture_list(big)
    latin = tmp_path / "latin.yaml"
    latin.write_bytes("items: [sofa]  # f\u00fcr\n".encode("latin-1"))
    with pytest.raises(FurnitureListError, match=r"latin\.yaml: not UTF-8 text \(byte 18\); save the list as UTF-8"):
        load_furniture_list(latin)
    bom = tmp_path / "bom.yaml"
    bom.write_bytes("\ufeffitems: [sofa]\n".encode("utf-8"))
    assert load_furniture_list(bom).ids == ("sofa",)


def test_unreadable_file(tmp_path):
    p = tmp_path / "locked.yaml"
    p.write_text("items: [sofa]\n")
    p.chmod(0)
    try:
        if not _can_read(p):
            target, name = p, r"locked\.yaml"
        elif Path("/proc/self/mem").exists():  # root reads any file; this one fails to read for everyone
            target, name = Path("/proc/self/mem"), r"/proc/self/mem"
        else:
            pytest.skip("no file this user cannot read")
        with pytest.raises(FurnitureListError, match=name + r": cannot read it"):
            load_furniture_list(target)
    finally:
        p.chmod(0o644)


def _can_read(p: Path) -> bool:
    try:
        p.read_bytes()
        return True
    except OSError:
        return False


def test_text_must_be_a_string():
    with pytest.raises(TypeError, match=r"`text` must be a str, got bytes"):
        parse_furniture_list(b"items: [sofa]")  # type: ignore[arg-type]


# --- properties ---------------------------------------------------------------

_CAT = load_catalogue()
_CLASSES = sorted(_CAT)
_CUSTOM = ["piano", "bar_cart", "aquarium", "drum_kit"]


@st.composite
def _valid_entry(draw):
    custom = draw(st.booleans()) and draw(st.booleans())
    cls = draw(st.sampled_from(_CUSTOM if custom else _CLASSES))
    entry: dict = {"class": cls}
    size = None
    if custom or draw(st.booleans()):
        size = tuple(draw(st.floats(0.01, 9.99, allow_nan=False)) for _ in range(3))
        unit = draw(st.sampled_from(["", "cm", "mm"]))
        k = {"": 1.0, "cm": 100.0, "mm": 1000.0}[unit]
        entry["size"] = [v if not unit else f"{v * k!r}{unit}" for v in size]
        if unit:
            size = tuple(v * k * _UNITS_M[unit] for v in size)
    count = draw(st.integers(1, 4))
    if count > 1 or draw(st.booleans()):
        entry["count"] = count
    color = None
    form = draw(st.sampled_from(["none", "hex", "name", "unit", "byte"]))
    if form == "hex":
        rgb = [draw(st.integers(0, 255)) for _ in range(3)]
        entry["color"] = "#" + "".join(f"{c:02x}" for c in rgb)
        color = tuple(c / 255 for c in rgb)
    elif form == "name":
        name = draw(st.sampled_from(sorted(F.CSS_COLORS)))
        entry["color"] = name
        color = _hex_rgb(F.CSS_COLORS[name])
    elif form == "unit":
        color = tuple(draw(st.floats(0, 1)) for _ in range(3))
        entry["color"] = list(color)
    elif form == "byte":
        rgb = [draw(st.integers(2, 255))] + [draw(st.integers(0, 255)) for _ in range(2)]
        entry["color"] = rgb
        color = tuple(c / 255 for c in rgb)
    wall = None
    if draw(st.booleans()):
        wall = draw(st.booleans())
        entry["against_wall"] = wall
    return entry, cls, count, size, color, wall


@st.composite
def _valid_document(draw):
    entries = draw(st.lists(_valid_entry(), min_size=1, max_size=6))
    doc = {"items": [e[0] for e in entries]}
    expected = []
    totals: dict[str, int] = {}
    for _, cls, count, *_ in entries:
        totals[cls] = totals.get(cls, 0) + count
    seen: dict[str, int] = {}
    for _, cls, count, size, color, wall in entries:
        cat = _CAT.get(cls)
        for _ in range(count):
            seen[cls] = seen.get(cls, 0) + 1
            expected.append((
                cls if totals[cls] == 1 else f"{cls}-{seen[cls]}",
                cls,
                size if size is not None else cat.size_m,
                color if color is not None else (cat.color_rgb if cat else None),
                wall if wall is not None else (cat.against_wall if cat else False),
            ))
    ids = [e[0] for e in expected]
    constraints = []
    for _ in range(draw(st.integers(0, 4))):
        a, b = draw(st.lists(st.sampled_from(ids), min_size=2, max_size=2, unique=True)) if len(ids) > 1 else (None, None)
        if a is None:
            break
        kind = draw(st.sampled_from(["near", "away", "face", "distance"]))
        if kind == "distance":
            lo = draw(st.floats(0, 5))
            constraints.append(({"type": "distance", "a": a, "b": b, "min": lo, "max": lo + 1.0},
                                ("distance", {"a": (a,), "b": (b,)}, {"min_m": lo, "max_m": lo + 1.0, "weight": 1.0})))
        else:
            constraints.append(({"type": kind, "subject": a, "target": b}, (kind, {"subject": (a,), "target": (b,)}, None)))
    if constraints:
        doc["constraints"] = [c[0] for c in constraints]
    return doc, expected, [c[1] for c in constraints]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_valid_document(), st.sampled_from(["block", "flow"]))
def test_random_valid_documents_round_trip(case, style):
    doc, expected, constraints = case
    text = yaml.safe_dump(doc, default_flow_style=(style == "flow"), sort_keys=False)
    fl = parse(text)
    got = [(it.id, it.cls, it.size_m, it.color_rgb, it.against_wall) for it in fl.items]
    assert len(got) == len(expected)
    for g, e in zip(got, expected):
        assert g[:2] == e[:2] and g[4] == e[4]
        assert g[2] == pytest.approx(e[2], rel=1e-9)
        assert (g[3] is None) == (e[3] is None)
        if e[3] is not None:
            assert g[3] == pytest.approx(e[3], abs=1e-12)
    order = {i: k for k, i in enumerate(fl.ids)}
    for spec, (kind, refs, params) in zip(fl.constraints, constraints):
        assert spec.type == kind and dict(spec.refs) == refs
        assert all(order[i] >= 0 for v in spec.refs.values() for i in v)
        if params is not None:
            assert dict(spec.params) == pytest.approx(params)


_SCALARS = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12), st.sampled_from(_CLASSES + ["#zz", "#fff", "navy", "1e3", "12cm", "-1"]),
)
_KEYS = st.sampled_from(list(_ITEM_KEYS) + list(_TOP_KEYS) + ["type", "subject", "target", "a", "b", "min", "max",
                                                                 "xy", "yaw", "colour", "x"])
_JUNK = st.recursive(_SCALARS, lambda c: st.lists(c, max_size=4) | st.dictionaries(_KEYS, c, max_size=5), max_leaves=25)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(
    st.text(alphabet=string.printable + "\u00e9\u2603[]{}:-#&*!|>'\"%@`", max_size=120),
    _JUNK.map(lambda v: yaml.safe_dump(v)),
    st.fixed_dictionaries({"items": st.lists(_JUNK, max_size=4)}, optional={"constraints": st.lists(_JUNK, max_size=3)})
    .map(lambda v: yaml.safe_dump(v)),
))
def test_junk_raises_only_furniture_list_errors(text):
    try:
        fl = parse(text)
    except FurnitureListError as e:
        msg = str(e)
        assert msg.startswith("t.yaml") and msg.strip()
    else:
        assert fl.items and all(it.id for it in fl.items)
        assert len(set(fl.ids)) == len(fl.ids)
