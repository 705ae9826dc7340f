"""The safe YAML node reader of the furniture list and the catalogue: tags, size limits, error locations.

A document is composed with ``yaml.SafeLoader`` into nodes (never Python
objects); :class:`_Doc` walks them with a budget of values and YAML's safe
tags only, and every message it raises names the file, the 1-based line
and the field.
"""

from __future__ import annotations

import difflib
from typing import Any, Sequence

import yaml
from yaml.nodes import MappingNode, Node, ScalarNode, SequenceNode

from pipeline.errors import FurnitureListError

MAX_FILE_BYTES = 1 << 20
"""Largest furniture list file read, bytes."""
MAX_NODES = 200_000
"""Most YAML values examined in one document (guards against alias bombs)."""
_YAML_STR = "tag:yaml.org,2002:str"
_YAML_INT = "tag:yaml.org,2002:int"
_YAML_FLOAT = "tag:yaml.org,2002:float"
_YAML_BOOL = "tag:yaml.org,2002:bool"
_YAML_NULL = "tag:yaml.org,2002:null"
_SAFE_TAGS = frozenset(
    "tag:yaml.org,2002:" + t
    for t in ("str", "int", "float", "bool", "null", "seq", "map", "merge", "timestamp", "binary", "set", "omap", "pairs")
)


class _Doc:
    """Validation context of one YAML document: its source name and a node budget."""

    def __init__(self, source: str):
        self.source = source
        self.budget = MAX_NODES
        self.constructor = yaml.constructor.SafeConstructor()
        self._flat: dict[int, tuple[Node, list[tuple[Node, Node]]]] = {}

    def where(self, node: Node | None, path: str = "") -> str:
        parts = [self.source]
        if node is not None:
            parts.append(f"line {node.start_mark.line + 1}")
        if path:
            parts.append(path)
        return ", ".join(parts)

    def error(self, node: Node | None, path: str, msg: str) -> FurnitureListError:
        return FurnitureListError(f"{self.where(node, path)}: {msg}")

    def tick(self, node: Node, path: str = "") -> None:
        """Count one value against the budget and refuse tags outside YAML's safe set."""
        if node.tag not in _SAFE_TAGS:
            raise self.error(
                node, path, f"the YAML tag `{node.tag}` is not allowed; a furniture list holds plain values only "
                "(remove the `!`-tag)"
            )
        self.budget -= 1
        if self.budget < 0:
            raise self.error(
                node, "", f"the document holds more than {MAX_NODES} values (through YAML aliases?); "
                "write the list out plainly"
            )

    def value(self, node: Node, path: str) -> Any:
        """Build the plain Python value of ``node`` (safe types only)."""
        self.tick(node)
        try:
            return self.constructor.construct_object(node, deep=True)
        except (yaml.YAMLError, ValueError, TypeError, OverflowError) as e:
            raise self.error(node, path, f"cannot read {self.show(node)} as YAML {node.tag.rsplit(':', 1)[-1]} ({e})") from None

    def show(self, node: Node, limit: int = 80) -> str:
        """A short text of what ``node`` holds, for messages (never expands more than ``limit`` characters)."""
        parts: list[str] = []
        size = 0

        def put(text: str) -> bool:
            nonlocal size
            parts.append(text)
            size += len(text)
            return size <= limit

        def walk(n: Node) -> bool:
            if isinstance(n, ScalarNode):
                if n.tag == _YAML_STR:
                    return put(repr(n.value))
                return put("null" if n.tag == _YAML_NULL else n.value)
            if isinstance(n, SequenceNode):
                put("[")
                for i, sub in enumerate(n.value):
                    if (i and not put(", ")) or not walk(sub):
                        return False
                return put("]")
            put("{")
            for i, (k, v) in enumerate(n.value):
                if (i and not put(", ")) or not walk(k) or not put(": ") or not walk(v):
                    return False
            return put("}")

        text = "".join(parts) if walk(node) else "".join(parts)[: limit - 3] + "..."
        return text

    def mapping(self, node: Node, path: str, allowed: Sequence[str], what: str) -> dict[str, tuple[Node, Node]]:
        """Check ``node`` is a mapping of known string keys; return ``{key: (key_node, value_node)}``."""
        self.tick(node, path)
        if not isinstance(node, MappingNode) or node.tag != "tag:yaml.org,2002:map":
            raise self.error(node, path, f"must be {what}, got {self.show(node)}")
        out: dict[str, tuple[Node, Node]] = {}
        for key_node, value_node in self.pairs(node, path):
            self.tick(key_node)
            # YAML 1.1 reads a bare `on:` as the boolean true; as a key it is the word
            named = isinstance(key_node, ScalarNode) and (
                key_node.tag == _YAML_STR or (key_node.tag == _YAML_BOOL and key_node.value in allowed)
            )
            if not named:
                raise self.error(key_node, path, f"keys must be names, got {self.show(key_node)}")
            key = key_node.value
            sub = f"{path}.{key}" if path else key
            if key in out:
                raise self.error(
                    key_node, sub,
                    f"duplicate key `{key}` (first on line {out[key][0].start_mark.line + 1}); keep one",
                )
            if key not in allowed:
                near = difflib.get_close_matches(key, allowed, n=1, cutoff=0.5)
                hint = f"did you mean `{near[0]}`?" if near else "valid keys are " + ", ".join(f"`{k}`" for k in allowed)
                raise self.error(key_node, sub, f"unknown key `{key}`; {hint}")
            out[key] = (key_node, value_node)
        return out

    def pairs(self, node: MappingNode, path: str, depth: int = 0) -> list[tuple[Node, Node]]:
        """The (key, value) node pairs of ``node`` with YAML merge keys (``<<``) applied.

        Written here rather than using PyYAML's ``flatten_mapping``, which
        copies merged pairs without removing repeats, so nested merges grow
        exponentially. Each mapping is flattened once (memoised).
        """
        memo = self._flat.get(id(node))
        if memo is not None:
            return memo[1]
        if depth > 64:
            raise self.error(node, path, "YAML merges (`<<`) nested too deeply")
        explicit: list[tuple[Node, Node]] = []
        merged: dict[Any, tuple[Node, Node]] = {}
        for key_node, value_node in node.value:
            self.tick(key_node, path)
            if key_node.tag != "tag:yaml.org,2002:merge":
                explicit.append((key_node, value_node))
                continue
            if isinstance(value_node, MappingNode):
                sources = [value_node]
            elif isinstance(value_node, SequenceNode) and all(isinstance(v, MappingNode) for v in value_node.value):
                sources = list(value_node.value)
            else:
                raise self.error(key_node, path, "a YAML merge (`<<`) takes a mapping or a list of mappings")
            for src in sources:  # the first source wins, as YAML says
                for k, v in self.pairs(src, path, depth + 1):
                    merged.setdefault(k.value if isinstance(k, ScalarNode) else id(k), (k, v))
        own = {k.value for k, _ in explicit if isinstance(k, ScalarNode)}
        result = [p for key, p in merged.items() if key not in own] + explicit
        self._flat[id(node)] = (node, result)
        return result

    def sequence(self, node: Node, path: str, what: str) -> list[Node]:
        self.tick(node, path)
        if not isinstance(node, SequenceNode) or node.tag != "tag:yaml.org,2002:seq":
            raise self.error(node, path, f"must be {what}, got {self.show(node)}")
        return list(node.value)



def _sub(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key



def _bool(doc: _Doc, node: Node, path: str) -> bool:
    doc.tick(node, path)
    if isinstance(node, ScalarNode) and node.tag == _YAML_BOOL:
        return bool(doc.value(node, path))
    raise doc.error(node, path, f"must be true or false, got {doc.show(node)}")



def _string(doc: _Doc, node: Node, path: str, what: str = "a name") -> str:
    doc.tick(node, path)
    if isinstance(node, ScalarNode) and node.tag == _YAML_STR and node.value.strip():
        return node.value.strip()
    raise doc.error(node, path, f"must be {what}, got {doc.show(node)}")



def _broken_token(text: str, e: yaml.MarkedYAMLError):
    """Where the token that broken YAML ``text`` starts, what is wrong, and the fix: ``(mark, what, fix)``.

    PyYAML marks where it gave up, which for an unclosed quote or bracket is
    the end of the file; the token that broke starts earlier: at the opening
    quote or bracket (the error's context mark), or, when a later quote closed
    an unclosed one, at the start of the first quoted text that runs over a
    line end (a furniture list never needs one).
    """
    what = " ".join(t for t in (e.context, e.problem) if t) or "bad YAML"
    if "'\\t'" in what:
        return e.problem_mark or e.context_mark, what, "indent with spaces, not tabs"
    fix = "check the indentation, the `-` of list entries, and quote text holding `:` or `#`"
    mark = e.problem_mark or e.context_mark
    at_end = e.problem_mark is not None and not text[e.problem_mark.index:].strip()
    if at_end and e.context_mark is not None:
        opener = text[e.context_mark.index:e.context_mark.index + 1]
        closer = {"'": "'", '"': '"', "[": "]", "{": "}"}.get(opener)
        if closer:
            return e.context_mark, f"the {opener} here is never closed ({e.problem})", f"close it with {closer}"
        return e.context_mark, what, fix
    for tok in _tokens_before_error(text):
        if isinstance(tok, yaml.ScalarToken) and tok.style in ("'", '"') and tok.start_mark.line != tok.end_mark.line:
            q = tok.style
            return tok.start_mark, f"the text quoted with {q} here runs on to line {tok.end_mark.line + 1} ({what})", (
                f"close the {q} on this line; {fix}")
    return mark, what, fix



def _tokens_before_error(text: str) -> list:
    """The YAML tokens of ``text`` up to where scanning fails."""
    out = []
    try:
        for tok in yaml.scan(text, Loader=yaml.SafeLoader):
            out.append(tok)
    except yaml.YAMLError:
        pass
    return out



def _compose(text: str, source: str) -> Node | None:
    try:
        return yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as e:
        mark, what, fix = _broken_token(text, e)
        where = f"{source}, line {mark.line + 1}, column {mark.column + 1}" if mark else source
        raise FurnitureListError(f"{where}: YAML syntax error: {what}; {fix}") from None
    except yaml.YAMLError as e:  # ReaderError: bad characters
        raise FurnitureListError(f"{source}: not readable as YAML: {e}") from None
    except RecursionError:
        raise FurnitureListError(f"{source}: YAML nested too deeply; a furniture list is at most a few levels deep") from None

