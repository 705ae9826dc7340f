"""Read the CAPS semantic database from YAML (synth never opens files).

The default database ships as ``pipeline/semantics.yaml``. A user's file, or
the ``semantics:`` section of a furniture YAML, adds classes and overrides
any field (``parents`` and ``orientation`` merge entry by entry), with the
same layout::

    classes:
      teapot: {is_a: small_object, size_m: [0.2, 0.15, 0.18], can_support: false}
    scenarios:
      tea time: {teapot: {coffee_table: 1}}
"""

from __future__ import annotations

import copy
import os
from pathlib import Path

import yaml

from pipeline.errors import ArlayoutError
from pipeline.filestamp import file_stamp
from synth.caps.semantics import CapsError, SemanticDB, merge_semantics

__all__ = ["DEFAULT_SEMANTICS", "SemanticsFileError", "load_semantics", "load_semantics_db"]

DEFAULT_SEMANTICS = Path(__file__).with_name("semantics.yaml")


class SemanticsFileError(ArlayoutError):
    """A semantics YAML that cannot be read or does not validate; the message names the file."""


_PARSED: dict = {}
"""Real path -> (file stamp, parsed mapping), the last version read: every photo of a batch reads the shipped database."""


def _read(path: Path) -> dict:
    """The mapping in a semantics YAML (a fresh copy each call: callers merge into it)."""
    stamp = file_stamp(path)
    hit = _PARSED.get(stamp[0])
    if stamp[1] is not None and hit is not None and hit[0] == stamp:
        return copy.deepcopy(hit[1])
    data = _parse(path)
    if stamp[1] is not None:
        _PARSED[stamp[0]] = (stamp, copy.deepcopy(data))
    return data


def _parse(path: Path) -> dict:
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise SemanticsFileError(f"{path}: cannot read the semantics file ({e.strerror}); check the path") from e
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" (line {mark.line + 1}, column {mark.column + 1})" if mark else ""
        raise SemanticsFileError(f"{path}: not valid YAML{where}: {getattr(e, 'problem', e)}") from e
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise SemanticsFileError(f"{path}: expected a mapping with `classes:` and `scenarios:`, got {type(data).__name__}")
    return data


def load_semantics(*extra: str | os.PathLike | dict, base: str | os.PathLike | None = None) -> dict:
    """The semantic database as a plain dict: the default merged with additions.

    Parameters
    ----------
    *extra : path or dict
        YAML files or already-parsed dicts (e.g. a furniture YAML's
        ``semantics:`` section), applied in order.
    base : path, optional
        Replaces the shipped ``pipeline/semantics.yaml``.

    Returns
    -------
    dict
        ``{"classes": ..., "scenarios": ...}``, validated by building a
        :class:`~synth.caps.semantics.SemanticDB` from it.

    Raises
    ------
    SemanticsFileError
        When a file cannot be read, is not YAML, or the merged database does
        not validate (the message names the file and the class and field).
    """
    base_path = Path(base) if base is not None else DEFAULT_SEMANTICS
    data = _read(base_path)
    sources = [str(base_path)]
    for e in extra:
        if isinstance(e, dict):
            add, name = e, "<semantics section>"
        else:
            add, name = _read(Path(e)), str(e)
        sources.append(name)
        try:
            data = merge_semantics(data, add)
        except CapsError as err:
            raise SemanticsFileError(f"{name}: {err}") from err
    try:
        SemanticDB(data)
    except CapsError as err:
        raise SemanticsFileError(f"{' + '.join(sources)}: {err}") from err
    return data


def load_semantics_db(*extra, base=None) -> SemanticDB:
    """:func:`load_semantics`, built into a :class:`~synth.caps.semantics.SemanticDB`."""
    return SemanticDB(load_semantics(*extra, base=base))
