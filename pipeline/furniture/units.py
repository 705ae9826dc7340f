"""Numbers and lengths in the furniture list: metres, or a number with a unit (``"90 cm"``, ``3ft``)."""

from __future__ import annotations

import math
import re

from yaml.nodes import Node, ScalarNode, SequenceNode

from pipeline.furniture.nodes import _YAML_FLOAT, _YAML_INT, _YAML_STR, _Doc

MAX_SIZE_M = 10.0
"""Largest width, depth or height accepted, metres (larger means a unit slip)."""
MAX_LENGTH_M = 1000.0
"""Largest distance or coordinate accepted in a constraint, metres."""
_NUMBER_RE = re.compile(r"^\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][+-]?\d+)?)\s*([A-Za-z]*)\s*$")
_UNITS_M = {"": 1.0, "m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254, "ft": 0.3048}


def _number(doc: _Doc, node: Node, path: str, *, units: bool) -> tuple[float, str] | None:
    """The number in ``node`` (and the unit it was written with), or None if it is none."""
    doc.tick(node, path)
    if not isinstance(node, ScalarNode):
        return None
    if node.tag in (_YAML_INT, _YAML_FLOAT):
        v = doc.value(node, path)
        try:
            return float(v), ""
        except OverflowError:
            return math.inf, ""
    if node.tag == _YAML_STR:
        m = _NUMBER_RE.match(node.value)
        if m is None:
            return None
        unit = m.group(2).lower()
        if unit and (not units or unit not in _UNITS_M):
            return None
        if not unit and node.style is not None:
            return None  # a quoted "1.5" is text
        return float(m.group(1)), unit
    return None



def _length(doc: _Doc, node: Node, path: str) -> float | None:
    got = _number(doc, node, path, units=True)
    if got is None:
        return None
    v, unit = got
    return v * _UNITS_M[unit]



def _length_signed(doc: _Doc, node: Node, path: str) -> float | None:
    v = _length(doc, node, path)
    if v is None or not math.isfinite(v) or abs(v) > MAX_LENGTH_M:
        return None
    return v



def _size(doc: _Doc, node: Node, path: str) -> tuple[float, float, float]:
    vals = None
    if isinstance(node, SequenceNode) and len(node.value) == 3:
        vals = [_length(doc, n, path) for n in node.value]
    if vals is None or any(v is None or not math.isfinite(v) or v <= 0 for v in vals):
        raise doc.error(
            node, path, f"must be 3 positive lengths in metres (width, depth, height), got {doc.show(node)}"
        )
    if max(vals) > MAX_SIZE_M:  # type: ignore[type-var]
        metres = [round(v / 100.0, 4) for v in vals]  # type: ignore[operator]
        raise doc.error(
            node, path, f"{doc.show(node)} is larger than {MAX_SIZE_M:g} m; sizes are in metres "
            f"(if you meant centimetres, write {metres} or add the unit: [200cm, 90cm, 80cm])"
        )
    return tuple(vals)  # type: ignore[return-value]

