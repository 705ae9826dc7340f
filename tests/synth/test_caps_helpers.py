"""Shared checks of the CAPS tests (no tests here): physical validity of a whole layout."""

from __future__ import annotations

import pytest
import shapely

TOL = 1e-9


def footprint(layout, pid):
    return layout.footprint(pid)


def check_physical(layout):
    """Every placed object: inside its surface, within clearance, supported by what `support` names, no 3D overlap."""
    objs = layout.placements()
    by_id = {p.id: p for p in objs}
    for p in objs:
        s = layout.surfaces[p.surface_id]
        fp = footprint(layout, p.id)
        assert s.polygon.buffer(1e-9).covers(fp), f"{p.id} leaves {s.id}"
        top = p.pos_m[2] + p.size_m[2]
        assert top <= s.z_m + s.clearance_m + TOL, f"{p.id} breaks the clearance of {s.id}"
        if p.support == s.owner_id:
            assert p.pos_m[2] == pytest.approx(s.z_m, abs=TOL)
            assert p.supported_by == ()
        else:
            sup = by_id[p.support]
            assert sup.surface_id == p.surface_id
            assert p.pos_m[2] == pytest.approx(sup.pos_m[2] + sup.size_m[2], abs=TOL)
            assert p.support in p.supported_by and p.id in sup.supports
            contacts = [footprint(layout, c) for c in p.supported_by]
            for c in p.supported_by:
                assert by_id[c].pos_m[2] + by_id[c].size_m[2] == pytest.approx(p.pos_m[2], abs=TOL)
            hull = shapely.union_all([fp.intersection(c) for c in contacts]).convex_hull
            assert hull.contains(shapely.Point(p.pos_m[:2])), f"{p.id} is not stable"
    # no two objects share volume
    for i, a in enumerate(objs):
        fa = footprint(layout, a.id)
        for b in objs[i + 1:]:
            if a.surface_id != b.surface_id:
                continue
            if fa.intersection(footprint(layout, b.id)).area > 1e-9:
                lo = max(a.pos_m[2], b.pos_m[2])
                hi = min(a.pos_m[2] + a.size_m[2], b.pos_m[2] + b.size_m[2])
                assert hi <= lo + TOL, f"{a.id} and {b.id} overlap"
