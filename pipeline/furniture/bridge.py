"""List types from the floor solver's own requests: a synth request that declares ``LIST_SCHEMA`` is a list type.

A request class (one of :data:`synth.families.REQUEST_TYPES`) declares its
list form as plain data in a class attribute ``LIST_SCHEMA``::

    {"type": "visible", "doc": "...",
     "refs": ({"name": "items", "doc": "..."}, {"name": "occluders", "required": False}),
     "params": ({"name": "min_fraction", "kind": "fraction", "default": 0.7, "doc": "..."},),
     "context": {"viewer_xy_m": "viewer_xy_m", "viewer_height_m": "viewer_height_m"}}

``refs`` and ``params`` become :class:`RefField` and :class:`ParamField`
(the same keys; ``field`` names the request field when it differs from
the name); ``context`` maps request fields to keys of the layout's
context (:data:`CONTEXT_KEYS`). The conversion is generic: each reference
fills its request field with the kept ids (one id for a ``single``
reference), each parameter its field with the value in SI units, the
request's ``weight`` and ``label`` are set, and the context fields come
from :attr:`SolverPlan.context`. A constraint whose required references
name no kept item, or whose context the layout lacks (no camera), asks
nothing of the solver.
"""

from __future__ import annotations

import dataclasses
import functools

from pipeline.furniture.schema import (
    CONSTRAINT_TYPES,
    CONTEXT_KEYS,
    ConstraintType,
    ParamField,
    RefField,
    SolverPlan,
    _default_si,
    register_constraint_type,
)

__all__ = ["list_type_of", "register_request_types", "FROM_REQUESTS"]

#: The list types registered from request classes: name -> the class.
FROM_REQUESTS: dict[str, type] = {}


def _to_solver(cls, refs, params, context, weighted, c, plan: SolverPlan) -> None:
    """The generic conversion: one ``cls`` request from the constraint ``c`` (see the module's docstring)."""
    if any(key not in plan.context for key in context.values()):
        return
    kw = {fname: plan.context[key] for fname, key in context.items()}
    for r, fname in refs:
        ids = plan.keep(c.refs.get(r.name, ()))
        if not ids:
            if r.required:
                return
            continue
        kw[fname] = ids[0] if r.single else ids
    for p, fname in params:
        v = c.params.get(p.key, _default_si(p) if p.default is not None else None)
        if v is not None:
            kw[fname] = v
    if weighted:
        kw["weight"] = float(c.params.get("weight", 1.0))
    plan.constraints.append(cls(**kw, label=plan.label(c)))


def list_type_of(cls) -> ConstraintType:
    """The :class:`ConstraintType` a request class's ``LIST_SCHEMA`` declares.

    Raises
    ------
    ValueError
        The schema names a request field ``cls`` does not have, or a context key not in :data:`CONTEXT_KEYS`.
    """
    spec = cls.LIST_SCHEMA
    have = {f.name for f in dataclasses.fields(cls)}
    refs = tuple((RefField(r["name"], required=r.get("required", True), single=r.get("single", False),
                           doc=r.get("doc", "")), r.get("field", r["name"])) for r in spec.get("refs", ()))
    params = tuple((ParamField(p["name"], p["kind"], required=p.get("required", False), default=p.get("default"),
                               doc=p.get("doc", "")), p.get("field", p["name"])) for p in spec.get("params", ()))
    context = dict(spec.get("context", {}))
    missing = sorted(({f for _, f in refs + params} | set(context) | {"label"}) - have)
    if missing:
        raise ValueError(f"LIST_SCHEMA of {cls.__name__} fills field(s) {missing} the request does not have")
    unknown = sorted(set(context.values()) - set(CONTEXT_KEYS))
    if unknown:
        raise ValueError(f"LIST_SCHEMA of {cls.__name__} reads context key(s) {unknown}; known: {sorted(CONTEXT_KEYS)}")
    weighted = "weight" in have
    return ConstraintType(
        spec["type"], refs=tuple(r for r, _ in refs), params=tuple(p for p, _ in params), doc=spec.get("doc", ""),
        weighted=weighted, to_solver=functools.partial(_to_solver, cls, refs, params, context, weighted),
    )


def register_request_types(types=None, *, replace: bool = False) -> list[str]:
    """Register every request type of ``types`` (default :data:`synth.families.REQUEST_TYPES`) with a
    ``LIST_SCHEMA`` as a list type; returns their names. An existing name raises ValueError unless ``replace``
    (or unless it is this very class's type already, registered before)."""
    if types is None:
        from synth.families import REQUEST_TYPES as types
    out = []
    for cls in types:
        if getattr(cls, "LIST_SCHEMA", None) is None:
            continue
        ctype = list_type_of(cls)
        old = CONSTRAINT_TYPES.get(ctype.name)
        again = FROM_REQUESTS.get(ctype.name) is cls and old is not None
        register_constraint_type(ctype, replace=replace or again)
        FROM_REQUESTS[ctype.name] = cls
        out.append(ctype.name)
    return out
