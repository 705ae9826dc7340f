"""Tests of pipeline/furniture/bridge.py: a synth request that declares LIST_SCHEMA is a list type.

A request class declared only here (no pipeline edit) is registered, parsed
from YAML with its parameters' kinds checked, described, and converted to
itself with its references, parameters and the layout's context filled in.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import pytest

from pipeline.errors import FurnitureListError
from pipeline.furniture import CONSTRAINT_TYPES, describe_constraint_types, parse_furniture_list
from pipeline.furniture.bridge import list_type_of, register_request_types
from pipeline.layout import layout_items


@dataclasses.dataclass(frozen=True)
class SeenTest:
    """A test-only request: ``items`` seen from ``viewer_xy_m``, a ``share`` of them, the ``focus`` one first."""

    items: tuple
    viewer_xy_m: tuple
    focus: str = ""
    share: float = 0.5
    reach_m: float = 2.0
    weight: float = 1.0
    label: str = dataclasses.field(default="", compare=False)

    LIST_SCHEMA: ClassVar[dict] = {
        "type": "seen_test",
        "doc": "a test type",
        "refs": ({"name": "items", "doc": "what is seen"},
                 {"name": "focus", "required": False, "single": True}),
        "params": ({"name": "share", "kind": "fraction", "default": 0.6, "doc": "how much"},
                   {"name": "reach", "kind": "length", "field": "reach_m"}),
        "context": {"viewer_xy_m": "viewer_xy_m"},
    }


@pytest.fixture
def seen_type():
    assert register_request_types([SeenTest]) == ["seen_test"]
    yield "seen_test"
    CONSTRAINT_TYPES.pop("seen_test", None)


def _list(constraint: str):
    return parse_furniture_list(f"items: [sofa, tv_stand, plant]\nconstraints:\n  - {constraint}\n", source="t.yaml")


def test_a_declared_request_is_parsed_and_described(seen_type):
    fl = _list("{type: seen_test, items: [sofa, plant], focus: tv_stand, share: 0.25, reach: 80 cm, weight: 2}")
    c = fl.constraints[0]
    assert c.refs == {"items": ("sofa", "plant"), "focus": ("tv_stand",)}
    assert c.params == {"share": 0.25, "reach_m": pytest.approx(0.8), "weight": 2.0}
    text = describe_constraint_types()
    assert "- `seen_test`: a test type." in text and "`share` (fraction, optional): how much" in text


@pytest.mark.parametrize("bad, match", [
    ("share: 1.5", r"constraints\[0\]\.share: must be a fraction from 0 to 1, got 1\.5"),
    ("reach: -1", r"constraints\[0\]\.reach: must be a length in metres"),
    ("colour: red", r"constraints\[0\].*colour"),
])
def test_a_bad_parameter_is_refused_by_name(seen_type, bad, match):
    with pytest.raises(FurnitureListError, match=match):
        _list(f"{{type: seen_test, items: sofa, {bad}}}")


def test_it_converts_to_the_request_with_the_context(seen_type):
    fl = _list("{type: seen_test, items: [sofa, plant], focus: tv_stand, reach: 1.5}")
    _, cons, _, _ = layout_items(fl, context={"viewer_xy_m": (1.0, -2.0)}, exclude={"plant"})
    assert cons == [SeenTest(items=("sofa",), viewer_xy_m=(1.0, -2.0), focus="tv_stand", share=0.6, reach_m=1.5)]
    assert cons[0].label == "t.yaml, line 3, constraints[0]"
    # without the context (no camera) or with nothing of `items` laid out, it asks nothing of the solver
    assert layout_items(fl)[1] == []
    assert layout_items(fl, context={"viewer_xy_m": (0.0, 0.0)}, exclude={"sofa", "plant"})[1] == []


def test_registering_again_is_a_no_op_and_a_clash_is_refused(seen_type):
    assert register_request_types([SeenTest]) == ["seen_test"]

    @dataclasses.dataclass(frozen=True)
    class Clash:
        a: tuple
        label: str = ""
        LIST_SCHEMA: ClassVar[dict] = {"type": "near", "refs": ({"name": "a"},)}

    with pytest.raises(ValueError, match=r"`near` is already registered"):
        register_request_types([Clash])


@pytest.mark.parametrize("schema, match", [
    ({"type": "x_test", "refs": ({"name": "nope"},)}, r"LIST_SCHEMA of Bad fills field\(s\) \['nope'\]"),
    ({"type": "x_test", "refs": ({"name": "a"},), "context": {"a": "moon"}}, r"reads context key\(s\) \['moon'\]"),
])
def test_a_bad_schema_is_refused(schema, match):
    @dataclasses.dataclass(frozen=True)
    class Bad:
        a: tuple
        label: str = ""

    Bad.LIST_SCHEMA = schema
    with pytest.raises(ValueError, match=match):
        list_type_of(Bad)
