"""CAPS benchmark: ``python bench/caps.py`` prints a table of timings.

Cases: 1,000 small objects distributed by class over 50 surfaces (target
under 2 s; best of two runs), then a scenario switch that redistributes the
350 plates and forks and a table move, 100 books onto a five-shelf
bookshelf, and the Minkowski kernels alone.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from pipeline.semantics_io import load_semantics_db  # noqa: E402
from synth.caps import PlaceRequest, SupportObject, place_objects, safe_translations  # noqa: E402
from synth.caps.minkowski import minkowski_difference  # noqa: E402


def fifty_surfaces(seed: int = 0) -> list[SupportObject]:
    """50 supporting objects, one surface each: tables, dining tables, counters, desks, sideboards."""
    rng = np.random.default_rng(seed)
    kinds = ["table"] * 15 + ["dining_table"] * 10 + ["counter"] * 10 + ["desk"] * 10 + ["sideboard"] * 5
    sizes = {"table": (1.2, 0.8, 0.75), "dining_table": (1.6, 0.9, 0.75), "counter": (2.0, 0.6, 0.9),
             "desk": (1.4, 0.7, 0.74), "sideboard": (1.6, 0.45, 0.85)}
    out = []
    for i, k in enumerate(kinds):
        out.append(SupportObject(f"{k}_{i}", k, sizes[k], ((i % 10) * 3.0, (i // 10) * 3.0, 0.0), float(rng.uniform(-np.pi, np.pi))))
    return out


CPU = {}


def timed(fn, repeat: int = 2):
    """Best wall-clock seconds of ``repeat`` runs (its CPU seconds go to ``CPU[id(out)]``)."""
    best, out, cpu = np.inf, None, np.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        best = min(best, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    CPU["last"] = cpu
    return best, out


def main() -> None:
    db = load_semantics_db()
    rows = []
    supports = fifty_surfaces()
    mix = {"book": 300, "plate": 200, "cup": 250, "fork": 150, "laptop": 50, "carafe": 50}
    reqs = [PlaceRequest(c, n) for c, n in mix.items()]
    t, res = timed(lambda: place_objects(reqs, supports, db, scenario="before supper", seed=0))
    rows.append(("1000 small objects, 50 surfaces", 1000, 50, len(res.placements), len(res.unplaced), t))
    cpu_1000 = CPU["last"]
    layout = res.layout
    t0 = time.perf_counter()
    res2 = layout.set_scenario("after supper")
    t = time.perf_counter() - t0
    rows.append(("  then switch to 'after supper' (plates, forks move)", 350, 50, len(res2.placements), len(res2.unplaced), t))
    t0 = time.perf_counter()
    moved = layout.move_support(supports[0].id, pos_m=(-3.0, -3.0, 0.0), yaw_rad=1.0)
    t = time.perf_counter() - t0
    rows.append(("  then move one table with its piles", len(moved), 1, len(moved), 0, t))

    shelf = SupportObject("bookshelf", "bookshelf", (0.9, 0.3, 1.8), (0, 0, 0), 0.0, overrides={
        "surfaces": [{"kind": "shelves", "count": 5, "bottom_m": 0.08, "board_m": 0.02, "inset_m": 0.02}]})
    t, res3 = timed(lambda: place_objects([PlaceRequest("book", 100, on="bookshelf")], [shelf], db, seed=0))
    rows.append(("100 books, five-shelf bookshelf", 100, 5, len(res3.placements), len(res3.unplaced), t))

    rng = np.random.default_rng(1)
    import shapely
    container = shapely.Polygon([(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)])
    fps = [np.array([[-0.1, -0.05], [0.1, -0.05], [0.1, 0.05], [-0.1, 0.05]]) @ np.array(
        [[np.cos(a), np.sin(a)], [-np.sin(a), np.cos(a)]]) for a in rng.uniform(0, np.pi, 1000)]
    forb = [np.array([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]]) + rng.uniform(0, 1.9, 2) for _ in range(20)]
    t, _ = timed(lambda: [minkowski_difference(container, f) for f in fps], 1)
    rows.append(("1000 Minkowski differences (L container)", 1000, 1, 1000, 0, t))
    t, _ = timed(lambda: [safe_translations(container, forb, f) for f in fps], 1)
    rows.append(("1000 safe regions (L, 20 forbidden)", 1000, 1, 1000, 0, t))

    print(f"{'case':52s} {'objects':>7s} {'surfaces':>8s} {'placed':>6s} {'unplaced':>8s} {'seconds':>8s} {'ms/object':>9s}")
    for name, n, s, p, u, t in rows:
        print(f"{name:52s} {n:7d} {s:8d} {p:6d} {u:8d} {t:8.3f} {1000 * t / max(n, 1):9.3f}")
    print(f"target: 1000 small objects on 50 surfaces under 2 s: {'met' if rows[0][5] < 2.0 else 'NOT met'} "
          f"({rows[0][5]:.3f} s wall, {cpu_1000:.3f} s CPU)")


if __name__ == "__main__":
    main()
