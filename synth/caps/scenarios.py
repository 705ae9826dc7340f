"""Choosing a surface: scenario weights and secondary distributions (section 3.4.3).

An object of class ``C`` goes onto the objects of its parent classes in
proportion to the parent-class weights of the active scenario; amongst the
objects of one parent class a secondary distribution (default uniform) may
favour particular objects; amongst one object's surfaces (a bookshelf's
shelves) the choice is proportional to surface area.
"""

from __future__ import annotations

import numpy as np

from synth.caps.semantics import ClassInfo, SemanticDB

__all__ = ["surface_weights", "CHILD_RELATION_WEIGHT"]

CHILD_RELATION_WEIGHT = 1.0
"""Weight of a host reached only through its ``children`` list (no parent entry names it)."""


def surface_weights(
    db: SemanticDB,
    info: ClassInfo,
    surfaces,
    hosts: dict[str, ClassInfo],
    *,
    scenario: str | None = None,
    secondary: dict[str, float] | None = None,
) -> np.ndarray:
    """Probability of trying each surface first for an object of class ``info``.

    Parameters
    ----------
    db : SemanticDB
    info : ClassInfo
        The object's (instance) class.
    surfaces : sequence of Surface
        Candidate surfaces, already filtered to those ``info`` may rest on.
    hosts : dict of str to ClassInfo
        Owner id -> the owner's (instance) class.
    scenario : str or None
        Active scenario name.
    secondary : dict of str to float, optional
        Owner id -> weight within its parent class (default 1 each).

    Returns
    -------
    ndarray of shape (len(surfaces),), float64
        Sums to 1, or all zero when no surface has positive weight.
    """
    pw = db.parent_weights(info, scenario)
    secondary = secondary or {}
    n = len(surfaces)
    keys = []
    for s in surfaces:
        k = db.match_key(s.owner_cls, pw)
        keys.append("\0children" if k is None else k)
    key_w = {k: (CHILD_RELATION_WEIGHT if k == "\0children" else pw[k]) for k in set(keys)}
    total_key = sum(key_w.values())
    if total_key <= 0:
        return np.zeros(n)
    owners_by_key: dict[str, dict[str, float]] = {}
    area_by_owner: dict[str, float] = {}
    for s, k in zip(surfaces, keys):
        owners_by_key.setdefault(k, {})[s.owner_id] = float(secondary.get(s.owner_id, 1.0))
        area_by_owner[s.owner_id] = area_by_owner.get(s.owner_id, 0.0) + s.area_m2
    w = np.zeros(n)
    for i, (s, k) in enumerate(zip(surfaces, keys)):
        owners = owners_by_key[k]
        tot_sec = sum(owners.values())
        if tot_sec <= 0 or area_by_owner[s.owner_id] <= 0:
            continue
        w[i] = key_w[k] / total_key * owners[s.owner_id] / tot_sec * s.area_m2 / area_by_owner[s.owner_id]
    tot = w.sum()
    return w / tot if tot > 0 else w
