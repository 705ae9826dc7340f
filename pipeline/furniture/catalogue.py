"""The furniture catalogue (``pipeline/catalogue.yaml``): built-in classes, their defaults and aliases."""

from __future__ import annotations

import functools
import os
import re
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from yaml.nodes import MappingNode

from pipeline.errors import FurnitureListError
from pipeline.furniture.colors import _color
from pipeline.furniture.nodes import _bool, _compose, _Doc, _string, _sub
from pipeline.furniture.schema import _kind_length
from pipeline.furniture.units import _size

CATALOGUE_PATH = Path(__file__).resolve().parents[1] / "catalogue.yaml"

_CLASS_RE = re.compile(r"^[a-z][a-z0-9_]{0,63}$")


@dataclass(frozen=True)
class CatalogueEntry:
    """A built-in furniture class with its defaults.

    Attributes
    ----------
    cls : str
        The class name (``"sofa"``).
    size_m : (float, float, float)
        Default ``(width, depth, height)`` in metres.
    color_rgb : (float, float, float)
        Default colour, 0..1.
    against_wall : bool
        Default for items of this class.
    large, surface, floor_covering, small : bool
        See :class:`FurnitureItem`.
    min_clearance_front_m, min_clearance_back_m : float
        Free floor wanted in front and behind, metres.
    aliases : tuple of str
        Other names that mean this class.
    description : str
        One line for people.
    """

    cls: str
    size_m: tuple[float, float, float]
    color_rgb: tuple[float, float, float]
    against_wall: bool
    large: bool = False
    surface: bool = False
    floor_covering: bool = False
    min_clearance_front_m: float = 0.0
    min_clearance_back_m: float = 0.0
    aliases: tuple[str, ...] = ()
    small: bool = False
    description: str = ""



_CATALOGUE_KEYS = (
    "size", "color", "against_wall", "large", "surface", "floor_covering",
    "min_clearance_front", "min_clearance_back", "aliases", "description", "small",
)


def normalize_class(name: str) -> str:
    """``"Coffee table"`` -> ``"coffee_table"``: lower case, spaces and hyphens to ``_``.

    >>> normalize_class(" Coffee-Table ")
    'coffee_table'
    """
    return re.sub(r"[\s\-]+", "_", name.strip().lower())



def _resolve_class(cls: str, catalogue: Mapping[str, CatalogueEntry]) -> str:
    if cls in catalogue:
        return cls
    for entry in catalogue.values():
        if cls in entry.aliases:
            return entry.cls
    return cls



def _parse_catalogue(text: str, source: str) -> dict[str, CatalogueEntry]:
    doc = _Doc(source)
    root = _compose(text, source)
    if root is None:
        raise doc.error(None, "", "the catalogue is empty")
    doc.tick(root)
    if not isinstance(root, MappingNode):
        raise doc.error(root, "", f"must be a mapping of class names to their defaults, got {doc.show(root)}")
    out: dict[str, CatalogueEntry] = {}
    alias_of: dict[str, str] = {}
    for key_node, value_node in doc.pairs(root, ""):
        cls = _string(doc, key_node, "", "a class name")
        if not _CLASS_RE.match(cls):
            raise doc.error(key_node, cls, "class names are lower case letters, digits and `_`, starting with a letter")
        if cls in out:
            raise doc.error(key_node, cls, f"duplicate class `{cls}`")
        m = doc.mapping(value_node, cls, _CATALOGUE_KEYS, "a mapping of defaults")
        for need in ("size", "color"):
            if need not in m:
                raise doc.error(value_node, cls, f"missing `{need}`")

        def opt_bool(k, default=False):
            return _bool(doc, m[k][1], _sub(cls, k)) if k in m else default

        aliases: list[str] = []
        if "aliases" in m:
            for i, n in enumerate(doc.sequence(m["aliases"][1], _sub(cls, "aliases"), "a list of names")):
                a = normalize_class(_string(doc, n, f"{cls}.aliases[{i}]"))
                if not _CLASS_RE.match(a) or a in alias_of or a in out:
                    raise doc.error(n, f"{cls}.aliases[{i}]", f"alias `{a}` is not a valid, unused name")
                alias_of[a] = cls
                aliases.append(a)
        out[cls] = CatalogueEntry(
            cls=cls,
            size_m=_size(doc, m["size"][1], _sub(cls, "size")),
            color_rgb=_color(doc, m["color"][1], _sub(cls, "color")),
            against_wall=opt_bool("against_wall"),
            large=opt_bool("large"),
            surface=opt_bool("surface"),
            floor_covering=opt_bool("floor_covering"),
            min_clearance_front_m=(
                _kind_length(doc, m["min_clearance_front"][1], _sub(cls, "min_clearance_front"))
                if "min_clearance_front" in m else 0.0
            ),
            min_clearance_back_m=(
                _kind_length(doc, m["min_clearance_back"][1], _sub(cls, "min_clearance_back"))
                if "min_clearance_back" in m else 0.0
            ),
            aliases=tuple(aliases),
            description=_string(doc, m["description"][1], _sub(cls, "description"), "text") if "description" in m else "",
            small=opt_bool("small"),
        )
    clash = sorted(set(alias_of) & set(out))
    if clash:
        raise doc.error(root, "", f"alias(es) {clash} are also class names")
    return out



@functools.lru_cache(maxsize=8)
def _load_catalogue_cached(path: str) -> types.MappingProxyType:
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as e:
        raise FurnitureListError(f"{p}: cannot read the catalogue ({e.strerror})") from None
    return types.MappingProxyType(_parse_catalogue(text, str(p)))



def load_catalogue(path: str | os.PathLike | None = None) -> dict[str, CatalogueEntry]:
    """The furniture catalogue: class name -> :class:`CatalogueEntry` (parsed once, cached).

    Parameters
    ----------
    path : path-like, optional
        A catalogue YAML file; default the built-in ``pipeline/catalogue.yaml``.

    Returns
    -------
    dict
        A fresh dict each call (the entries themselves are frozen).

    >>> load_catalogue()["sofa"].against_wall
    True
    """
    p = CATALOGUE_PATH if path is None else Path(path).resolve()
    return dict(_load_catalogue_cached(str(p)))

