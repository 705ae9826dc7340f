"""Colours in the furniture list: ``"#rrggbb"``, a CSS colour name, or ``[r, g, b]``."""

from __future__ import annotations

import difflib
import math
import re
import types
from typing import Mapping, Sequence

import yaml
from yaml.nodes import Node, ScalarNode, SequenceNode

from pipeline.furniture.nodes import _YAML_NULL, _YAML_STR, _Doc
from pipeline.furniture.units import _number

_HEX_RE = re.compile(r"^#?([0-9a-fA-F]{3}|[0-9a-fA-F]{6})$")

# CSS Color Module Level 4 named colours.
_CSS_HEX = """
aliceblue f0f8ff antiquewhite faebd7 aqua 00ffff aquamarine 7fffd4 azure f0ffff beige f5f5dc
bisque ffe4c4 black 000000 blanchedalmond ffebcd blue 0000ff blueviolet 8a2be2 brown a52a2a
burlywood deb887 cadetblue 5f9ea0 chartreuse 7fff00 chocolate d2691e coral ff7f50
cornflowerblue 6495ed cornsilk fff8dc crimson dc143c cyan 00ffff darkblue 00008b darkcyan 008b8b
darkgoldenrod b8860b darkgray a9a9a9 darkgreen 006400 darkgrey a9a9a9 darkkhaki bdb76b
darkmagenta 8b008b darkolivegreen 556b2f darkorange ff8c00 darkorchid 9932cc darkred 8b0000
darksalmon e9967a darkseagreen 8fbc8f darkslateblue 483d8b darkslategray 2f4f4f
darkslategrey 2f4f4f darkturquoise 00ced1 darkviolet 9400d3 deeppink ff1493 deepskyblue 00bfff
dimgray 696969 dimgrey 696969 dodgerblue 1e90ff firebrick b22222 floralwhite fffaf0
forestgreen 228b22 fuchsia ff00ff gainsboro dcdcdc ghostwhite f8f8ff gold ffd700 goldenrod daa520
gray 808080 grey 808080 green 008000 greenyellow adff2f honeydew f0fff0 hotpink ff69b4
indianred cd5c5c indigo 4b0082 ivory fffff0 khaki f0e68c lavender e6e6fa lavenderblush fff0f5
lawngreen 7cfc00 lemonchiffon fffacd lightblue add8e6 lightcoral f08080 lightcyan e0ffff
lightgoldenrodyellow fafad2 lightgray d3d3d3 lightgreen 90ee90 lightgrey d3d3d3 lightpink ffb6c1
lightsalmon ffa07a lightseagreen 20b2aa lightskyblue 87cefa lightslategray 778899
lightslategrey 778899 lightsteelblue b0c4de lightyellow ffffe0 lime 00ff00 limegreen 32cd32
linen faf0e6 magenta ff00ff maroon 800000 mediumaquamarine 66cdaa mediumblue 0000cd
mediumorchid ba55d3 mediumpurple 9370db mediumseagreen 3cb371 mediumslateblue 7b68ee
mediumspringgreen 00fa9a mediumturquoise 48d1cc mediumvioletred c71585 midnightblue 191970
mintcream f5fffa mistyrose ffe4e1 moccasin ffe4b5 navajowhite ffdead navy 000080 oldlace fdf5e6
olive 808000 olivedrab 6b8e23 orange ffa500 orangered ff4500 orchid da70d6 palegoldenrod eee8aa
palegreen 98fb98 paleturquoise afeeee palevioletred db7093 papayawhip ffefd5 peachpuff ffdab9
peru cd853f pink ffc0cb plum dda0dd powderblue b0e0e6 purple 800080 rebeccapurple 663399
red ff0000 rosybrown bc8f8f royalblue 4169e1 saddlebrown 8b4513 salmon fa8072 sandybrown f4a460
seagreen 2e8b57 seashell fff5ee sienna a0522d silver c0c0c0 skyblue 87ceeb slateblue 6a5acd
slategray 708090 slategrey 708090 snow fffafa springgreen 00ff7f steelblue 4682b4 tan d2b48c
teal 008080 thistle d8bfd8 tomato ff6347 turquoise 40e0d0 violet ee82ee wheat f5deb3
white ffffff whitesmoke f5f5f5 yellow ffff00 yellowgreen 9acd32
""".split()
CSS_COLORS: Mapping[str, str] = types.MappingProxyType(dict(zip(_CSS_HEX[0::2], _CSS_HEX[1::2])))
"""CSS colour names to ``rrggbb`` hex."""


def _hex_rgb(h: str) -> tuple[float, float, float]:
    h = h.lstrip("#")
    if len(h) == 3:
        h = "".join(c * 2 for c in h)
    return tuple(int(h[i : i + 2], 16) / 255.0 for i in (0, 2, 4))  # type: ignore[return-value]



def _color(doc: _Doc, node: Node, path: str) -> tuple[float, float, float]:
    doc.tick(node, path)
    if isinstance(node, ScalarNode) and node.tag == _YAML_NULL:
        raise doc.error(
            node, path, "is empty; a hex colour must be quoted (`color: \"#8a6f5a\"`), "
            "because YAML reads an unquoted # as the start of a comment"
        )
    if isinstance(node, ScalarNode) and node.tag == _YAML_STR:
        text = node.value.strip()
        if _HEX_RE.match(text):
            return _hex_rgb(text)
        name = re.sub(r"[\s_\-]", "", text.lower())
        if name in CSS_COLORS:
            return _hex_rgb(CSS_COLORS[name])
        near = difflib.get_close_matches(name, list(CSS_COLORS), n=1, cutoff=0.6)
        hint = f"did you mean `{near[0]}`? " if near else ""
        raise doc.error(
            node, path, f"`{text}` is not a colour; {hint}give \"#rrggbb\" (quoted), a CSS name like navy, "
            "or [r, g, b]"
        )
    if isinstance(node, SequenceNode) and len(node.value) == 3:
        vals = [_number(doc, n, path, units=False) for n in node.value]
        if all(v is not None and math.isfinite(v[0]) and v[0] >= 0 for v in vals):
            rgb = [v[0] for v in vals]  # type: ignore[index]
            if max(rgb) <= 1.0:
                return tuple(rgb)  # type: ignore[return-value]
            if max(rgb) <= 255.0:
                return tuple(c / 255.0 for c in rgb)  # type: ignore[return-value]
    raise doc.error(
        node, path, f"must be \"#rrggbb\", a CSS colour name, or [r, g, b] in 0..1 or 0..255, got {doc.show(node)}"
    )



def parse_color(value: str | Sequence[float]) -> tuple[float, float, float]:
    """A colour as the list reads it: hex, CSS name, or ``[r, g, b]`` (0..1, or 0..255 if any is above 1).

    Returns
    -------
    (float, float, float)
        In 0..1. Raises :class:`FurnitureListError` if ``value`` is no colour.

    >>> parse_color("navy")
    (0.0, 0.0, 0.5019607843137255)
    >>> parse_color([255, 128, 0])[1]
    0.5019607843137255
    """
    doc = _Doc("<color>")
    try:
        plain = value if isinstance(value, str) else [float(v) for v in value]
    except (TypeError, ValueError):
        raise doc.error(None, "color", f"must be a colour name, \"#rrggbb\" or [r, g, b], got {value!r}") from None
    return _color(doc, yaml.compose(yaml.safe_dump(plain), Loader=yaml.SafeLoader), "color")

