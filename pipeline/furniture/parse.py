"""Reading a furniture list: the document, its entries' ids, references, constraints and semantics."""

from __future__ import annotations

import dataclasses
import difflib
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from pipeline.errors import FurnitureListError
from pipeline.furniture.catalogue import _CLASS_RE, CatalogueEntry, _resolve_class, load_catalogue, normalize_class
from pipeline.furniture.entries import MAX_ITEMS, _Entry, _read_entry
from pipeline.furniture.model import ConstraintSpec, FurnitureItem, FurnitureList
from pipeline.furniture.nodes import MAX_FILE_BYTES, _YAML_FLOAT, _YAML_INT, _YAML_STR, _compose, _Doc, _string, _sub
from pipeline.furniture.schema import CONSTRAINT_TYPES, PARAM_KINDS, ConstraintType, _default_si
from pipeline.furniture.units import _length_signed, _number

SCHEMA_VERSIONS = (1,)
_TOP_KEYS = ("items", "constraints", "version", "semantics")


class _Resolver:
    """Turns references (ids, classes, aliases) into item ids."""

    def __init__(self, doc: _Doc, items: Sequence[FurnitureItem], catalogue: Mapping[str, CatalogueEntry]):
        self.doc = doc
        self.catalogue = catalogue
        self.ids = [it.id for it in items]
        self.by_class: dict[str, list[str]] = {}
        for it in items:
            self.by_class.setdefault(it.cls, []).append(it.id)

    def one(self, ref: str, node: Node, path: str) -> list[str]:
        if ref in self.ids:
            return [ref]
        cls = _resolve_class(normalize_class(ref), self.catalogue)
        if cls in self.by_class:
            return list(self.by_class[cls])
        names = self.ids + list(self.by_class)
        near = difflib.get_close_matches(ref, names, n=1, cutoff=0.6)
        hint = f"did you mean `{near[0]}`? " if near else ""
        raise self.doc.error(
            node, path, f"`{ref}` names no item in this list; {hint}ids: {', '.join(self.ids)}; "
            f"classes: {', '.join(self.by_class)}"
        )

    def field(self, node: Node, path: str) -> tuple[str, ...]:
        if isinstance(node, SequenceNode):
            subs = self.doc.sequence(node, path, "a list of references")
            if not subs:
                raise self.doc.error(node, path, "is an empty list; name at least one item id or class")
            pairs = [(n, f"{path}[{i}]") for i, n in enumerate(subs)]
        else:
            pairs = [(node, path)]
        out: list[str] = []
        for n, p in pairs:
            if isinstance(n, ScalarNode) and n.tag in (_YAML_INT, _YAML_FLOAT):
                ref = n.value
            else:
                ref = _string(self.doc, n, p, "an item id or a class name")
            for i in self.one(ref, n, p):
                if i not in out:
                    out.append(i)
        order = {i: k for k, i in enumerate(self.ids)}
        return tuple(sorted(out, key=order.__getitem__))



def _build_constraint(
    doc: _Doc, resolver: _Resolver, ctype: ConstraintType, fields: Mapping[str, tuple[Node, Node]],
    node: Node, path: str,
) -> ConstraintSpec:
    refs: dict[str, tuple[str, ...]] = {}
    for r in ctype.refs:
        if r.name not in fields:
            if r.required:
                raise doc.error(node, path, f"`{ctype.name}` needs `{r.name}` (an item id or class)")
            continue
        vnode = fields[r.name][1]
        ids = resolver.field(vnode, _sub(path, r.name))
        if r.single and len(ids) != 1:
            raise doc.error(
                vnode, _sub(path, r.name), f"`{ctype.name}` takes one item in `{r.name}`, but this names "
                f"{len(ids)} ({', '.join(ids)}); name one of their ids"
            )
        refs[r.name] = ids
    for a, b in ctype.distinct:
        if a in refs and b in refs and len(refs[a]) == 1 and refs[a] == refs[b]:
            raise doc.error(
                fields[b][1], _sub(path, b), f"`{a}` and `{b}` both name `{refs[a][0]}`; a constraint relates "
                "two different items"
            )
    params: dict[str, Any] = {}
    for p in ctype.all_params:
        parse = PARAM_KINDS[p.kind][1]
        if p.name in fields:
            params[p.key] = parse(doc, fields[p.name][1], _sub(path, p.name))
        elif p.required:
            raise doc.error(node, path, f"`{ctype.name}` needs `{p.name}` ({p.doc or p.kind})")
        elif p.default is not None:
            params[p.key] = _default_si(p)
    if ctype.check is not None:
        msg = ctype.check(params)
        if msg:
            raise doc.error(node, path, msg)
    return ConstraintSpec(ctype.name, refs, params, where=doc.where(node, path))



def _read_constraint(doc: _Doc, resolver: _Resolver, node: Node, index: int) -> ConstraintSpec:
    path = f"constraints[{index}]"
    doc.tick(node)
    if not isinstance(node, MappingNode):
        raise doc.error(node, path, f"must be a mapping like {{type: near, subject: ..., target: ...}}, got {doc.show(node)}")
    type_node = None
    for k, v in node.value:
        if isinstance(k, ScalarNode) and k.value == "type":
            type_node = v
    if type_node is None:
        raise doc.error(node, path, f"missing `type`; one of: {', '.join(CONSTRAINT_TYPES)}")
    tname = _string(doc, type_node, _sub(path, "type"), "a constraint type")
    ctype = CONSTRAINT_TYPES.get(tname)
    if ctype is None:
        near = difflib.get_close_matches(tname, list(CONSTRAINT_TYPES), n=1, cutoff=0.5)
        hint = f"did you mean `{near[0]}`? " if near else ""
        raise doc.error(type_node, _sub(path, "type"), f"unknown constraint type `{tname}`; {hint}types: {', '.join(CONSTRAINT_TYPES)}")
    fields = doc.mapping(node, path, ctype.fields, "a mapping")
    return _build_constraint(doc, resolver, ctype, fields, node, path)



def _parse_list(
    text: str, source: str, base_dir: Path, catalogue: Mapping[str, CatalogueEntry] | None
) -> FurnitureList:
    catalogue = load_catalogue() if catalogue is None else catalogue
    doc = _Doc(source)
    root = _compose(text, source)
    if root is None:
        raise doc.error(None, "", "the file is empty; a furniture list is a mapping with `items:` (a list of classes)")
    top = doc.mapping(root, "", _TOP_KEYS, "a mapping with `items:` (a list of furniture)")
    if "items" not in top:
        raise doc.error(root, "", "missing `items:`, the list of furniture to place (for example `items: [sofa, armchair]`)")
    if "version" in top:
        vnode = top["version"][1]
        doc.tick(vnode, "version")
        v = doc.value(vnode, "version") if isinstance(vnode, ScalarNode) and vnode.tag == _YAML_INT else None
        if v not in SCHEMA_VERSIONS:
            raise doc.error(vnode, "version", f"version {doc.show(vnode)} is not known; this arlayout reads version 1")
    semantics = None
    if "semantics" in top:
        semantics, catalogue = _read_semantics(doc, top["semantics"][1], catalogue)
    items_node = top["items"][1]
    item_nodes = doc.sequence(items_node, "items", "a list of furniture entries (each line starting with `- `)")
    if not item_nodes:
        raise doc.error(items_node, "items", "is empty; list at least one item, for example `items: [sofa]`")
    entries = [_read_entry(doc, n, i, catalogue, base_dir) for i, n in enumerate(item_nodes)]
    total = sum(e.count for e in entries)
    if total > MAX_ITEMS:
        raise doc.error(items_node, "items", f"{total} items in all is more than a list may hold ({MAX_ITEMS}); lower the counts")

    # ids: a class met once is its own id; otherwise numbered in list order
    per_class: dict[str, int] = {}
    for e in entries:
        per_class[e.cls] = per_class.get(e.cls, 0) + e.count
    seen_class: dict[str, int] = {}
    owner: dict[str, tuple[Node, str]] = {}
    items: list[FurnitureItem] = []
    for e in entries:
        for copy in range(e.count):
            k = seen_class[e.cls] = seen_class.get(e.cls, 0) + 1
            if e.user_id is not None:
                iid, inode, ipath = e.user_id, e.id_node, f"items[{e.index}].id"
                if iid in per_class and not (iid == e.cls and per_class[e.cls] == 1):
                    raise doc.error(
                        inode, ipath, f"id `{iid}` is also the class of other items, so references to it would "
                        "be ambiguous; pick another id"
                    )
            else:
                iid = e.cls if per_class[e.cls] == 1 else f"{e.cls}-{k}"
                inode, ipath = e.node, f"items[{e.index}]"
            if iid in owner:
                first = owner[iid][0].start_mark.line + 1
                raise doc.error(inode, ipath, f"duplicate id `{iid}` (also on line {first}); give each item its own id")
            owner[iid] = (inode, ipath)
            e.ids.append(iid)
            items.append(dataclasses.replace(e.proto, id=iid, copy=copy))

    resolver = _Resolver(doc, items, catalogue)
    items = _resolve_on(doc, resolver, entries, items)
    constraints: list[ConstraintSpec] = []
    for e in entries:
        for tname, vnode, vpath in e.shortcuts:
            ctype = CONSTRAINT_TYPES[tname]
            if isinstance(vnode, MappingNode):
                raise doc.error(vnode, vpath, f"must be an item id or class (or a list of them); for parameters "
                                f"write a `{tname}` entry under `constraints:`")
            constraints.append(_build_shortcut(doc, resolver, ctype, e, vnode, vpath))
        if e.at is not None:
            constraints.append(_build_at(doc, e, *e.at))
    if "constraints" in top:
        cnodes = doc.sequence(top["constraints"][1], "constraints", "a list of constraints (each line starting with `- `)")
        constraints.extend(_read_constraint(doc, resolver, n, i) for i, n in enumerate(cnodes))

    # against_wall constraints set the items' flag, unless an item said false
    wall_ids: set[str] = set()
    for c in constraints:
        if c.type == "against_wall":
            wall_ids.update(c.refs["subject"])
    for e in entries:
        if e.wall_node is not None and not e.proto.against_wall and wall_ids.intersection(e.ids):
            raise doc.error(
                e.wall_node, f"items[{e.index}].against_wall", "says false, but an `against_wall` constraint "
                "names this item; remove one of the two"
            )
    items = [dataclasses.replace(it, against_wall=True, wall_from_list=True) if it.id in wall_ids else it for it in items]
    return FurnitureList(tuple(items), tuple(constraints), source, semantics)



def _resolve_on(doc: _Doc, resolver: _Resolver, entries: Sequence[_Entry], items: list[FurnitureItem]) -> list[FurnitureItem]:
    """Resolve each entry's ``on:`` to item ids (or ``("floor",)``); CAPS items may not carry others."""
    on_of: dict[str, tuple[str, ...]] = {}
    caps_ids: set[str] = set()
    nodes: dict[str, tuple[Node, str]] = {}
    by_id = {it.id: it for it in items}
    for e in entries:
        on = None
        if e.on is not None:
            vnode, vpath = e.on

            def is_floor(n: Node) -> bool:
                return isinstance(n, ScalarNode) and n.tag == _YAML_STR and normalize_class(n.value) == "floor"

            if is_floor(vnode):
                on = ("floor",)
            else:
                subs = doc.sequence(vnode, vpath, "a list of references") if isinstance(vnode, SequenceNode) else []
                if subs and any(is_floor(n) for n in subs):  # `on: [table, floor]`: the table's surfaces or the floor
                    got: list[str] = []
                    for i, n in enumerate(subs):
                        for iid in (["floor"] if is_floor(n) else resolver.field(n, f"{vpath}[{i}]")):
                            if iid not in got:
                                got.append(iid)
                    on = tuple(got)
                else:
                    on = resolver.field(vnode, vpath)
                if set(on) & set(e.ids):
                    raise doc.error(vnode, vpath, f"names the entry's own item(s) ({', '.join(sorted(set(on) & set(e.ids)))}); "
                                    "name the furniture they rest on, or `floor`")
            if e.at is not None and on != ("floor",):
                raise doc.error(e.at[0], e.at[1], "`at` pins an item on the floor, but this entry is put `on` another "
                                "item; drop one of the two")
        for iid in e.ids:
            if on is not None:
                on_of[iid] = on
                nodes[iid] = e.on  # type: ignore[assignment]
            if e.proto.small or (on is not None and on != ("floor",)):
                caps_ids.add(iid)
    for iid, on in on_of.items():
        bad = [t for t in on if t in caps_ids]
        if bad:
            vnode, vpath = nodes[iid]
            raise doc.error(
                vnode, vpath, f"names {', '.join(bad)}, which {'is' if len(bad) == 1 else 'are'} itself placed on a "
                f"surface ({by_id[bad[0]].cls}); `on` names furniture standing on the floor (objects still pile on "
                "each other by themselves)"
            )
    return [dataclasses.replace(it, on=on_of.get(it.id)) for it in items]



def _read_semantics(
    doc: _Doc, node: Node, catalogue: Mapping[str, CatalogueEntry]
) -> tuple[dict, Mapping[str, CatalogueEntry]]:
    """The ``semantics:`` section, validated class by class against the shipped database.

    Returns the section as plain values, and the catalogue extended by every
    class of the section that is not in it but has a ``size_m`` (a new small
    object: accepted in ``items`` without a ``size``).
    """
    from pipeline.semantics_io import load_semantics
    from synth.caps.semantics import CapsError, SemanticDB, merge_semantics

    top = doc.mapping(node, "semantics", ("classes", "scenarios"), "a mapping with `classes:` and/or `scenarios:`")
    section: dict[str, dict] = {}
    located: list[tuple[str, str, Node, str]] = []
    base = load_semantics()
    for key in ("classes", "scenarios"):
        if key not in top:
            continue
        knode = top[key][1]
        kpath = f"semantics.{key}"
        if not isinstance(knode, MappingNode):
            raise doc.error(knode, kpath, f"must be a mapping of names to fields, got {doc.show(knode)}")
        section[key] = {}
        for name_node, value_node in doc.pairs(knode, kpath):
            name = _string(doc, name_node, kpath, "a class name" if key == "classes" else "a scenario name")
            vpath = _sub(kpath, name)
            if key == "classes" and not _CLASS_RE.match(name):
                raise doc.error(name_node, vpath, "class names are lower case letters, digits and `_`, starting with a letter")
            value = doc.value(value_node, vpath)
            if value is None:
                value = {}
            if not isinstance(value, dict):
                raise doc.error(value_node, vpath, f"must be a mapping of fields, got {doc.show(value_node)}")
            section[key][name] = value
            located.append((key, name, value_node, vpath))
    try:
        db = SemanticDB(merge_semantics(base, section))
    except CapsError as err:
        first_err: tuple = (node, "semantics", err)
        part: dict[str, dict] = {}
        for key, name, value_node, vpath in located:  # the first entry that breaks it, for its line
            part.setdefault(key, {})[name] = section[key][name]
            try:
                SemanticDB(merge_semantics(base, part))
            except CapsError as e:
                first_err = (value_node, vpath, e)
                break
        raise doc.error(first_err[0], first_err[1], f"{first_err[2]}; see pipeline/semantics.yaml for the fields") from None
    extended = dict(catalogue)
    for name, spec in section.get("classes", {}).items():
        cls = normalize_class(name)
        if cls in extended or _resolve_class(cls, catalogue) != cls or spec.get("size_m") is None:
            continue
        if db.info(cls).abstract or db.is_a(cls, "furniture"):
            continue  # furniture stands on the floor: give its `size` in `items` like any custom class
        try:
            size = tuple(float(v) for v in spec["size_m"])
        except (TypeError, ValueError):
            continue  # refused above by the database's own check
        extended[cls] = CatalogueEntry(cls=cls, size_m=size, color_rgb=(0.6, 0.6, 0.6), against_wall=False, small=True,
                                       description="small object from the list's semantics section")
    return section, extended



def _build_shortcut(doc: _Doc, resolver: _Resolver, ctype: ConstraintType, e: _Entry, vnode: Node, vpath: str) -> ConstraintSpec:
    targets = resolver.field(vnode, vpath)
    subjects = tuple(e.ids)
    if len(subjects) == 1 and targets == subjects:
        raise doc.error(vnode, vpath, f"names the item itself (`{subjects[0]}`); name another item")
    params = {p.key: _default_si(p) for p in ctype.all_params if p.default is not None}
    return ConstraintSpec(ctype.name, {"subject": subjects, "target": targets}, params, where=doc.where(vnode, vpath))



def _build_at(doc: _Doc, e: _Entry, node: Node, path: str) -> ConstraintSpec:
    vals = None
    if isinstance(node, SequenceNode) and len(node.value) in (2, 3):
        vals = [_length_signed(doc, n, path) for n in node.value[:2]]
        if len(node.value) == 3:
            got = _number(doc, node.value[2], path, units=False)
            vals.append(None if got is None or not math.isfinite(got[0]) else math.radians(got[0]))
    if vals is None or any(v is None for v in vals):
        raise doc.error(node, path, f"must be [x, y] or [x, y, yaw_deg] (metres, degrees), got {doc.show(node)}")
    params: dict[str, Any] = {"xy_m": (vals[0], vals[1]), "weight": 1.0}
    if len(vals) == 3:
        params["yaw_rad"] = vals[2]
    return ConstraintSpec("at", {"subject": tuple(e.ids)}, params, where=doc.where(node, path))



def parse_furniture_list(
    text: str,
    *,
    source: str = "<string>",
    base_dir: str | os.PathLike | None = None,
    catalogue: Mapping[str, CatalogueEntry] | None = None,
) -> FurnitureList:
    """Parse and validate a furniture list held in ``text``.

    Parameters
    ----------
    text : str
        The YAML document (see the module docstring for the schema).
    source : str
        Name used in error messages and kept as ``FurnitureList.source``.
    base_dir : path-like, optional
        Folder that ``mesh`` paths are relative to and may not leave;
        default the current directory.
    catalogue : mapping, optional
        Class name -> :class:`CatalogueEntry`; default :func:`load_catalogue`.

    Returns
    -------
    FurnitureList

    Raises
    ------
    FurnitureListError
        For any mistake, naming ``source``, the line and the field.

    >>> fl = parse_furniture_list("items: [sofa, {class: chair, count: 2}]")
    >>> [it.id for it in fl.items]
    ['sofa', 'chair-1', 'chair-2']
    >>> fl.items[0].size_m
    (2.0, 0.9, 0.85)
    """
    if not isinstance(text, str):
        raise TypeError(f"`text` must be a str, got {type(text).__name__}")
    base = Path.cwd() if base_dir is None else Path(base_dir)
    return _parse_list(text, source, base, catalogue)



def load_furniture_list(
    path: str | os.PathLike, *, catalogue: Mapping[str, CatalogueEntry] | None = None
) -> FurnitureList:
    """Read and validate the furniture list file at ``path``.

    Mesh paths are resolved relative to the file's folder. Errors name
    ``path`` as given.

    Raises
    ------
    FurnitureListError
        The file is missing, unreadable, too large, not UTF-8, or invalid.
    """
    p = Path(path)
    name = str(path)
    if not p.exists():
        raise FurnitureListError(f"{name}: no such file; check the path given to --furniture")
    if not p.is_file():
        raise FurnitureListError(f"{name}: is not a file; give the path of a .yaml furniture list")
    try:
        size = p.stat().st_size
        if size > MAX_FILE_BYTES:
            raise FurnitureListError(
                f"{name}: {size} bytes is too large for a furniture list (at most {MAX_FILE_BYTES}); is it the right file?"
            )
        data = p.read_bytes()
    except OSError as e:
        raise FurnitureListError(f"{name}: cannot read it ({e.strerror})") from None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise FurnitureListError(f"{name}: not UTF-8 text (byte {e.start}); save the list as UTF-8") from None
    return _parse_list(text, name, p.resolve().parent, catalogue)

