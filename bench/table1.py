"""The paper's Table 1, rerun: ``python bench/table1.py [--json FILE] [--runs N] [--scenes KEY ...]``.

Every scene of :mod:`synth.scenes` runs with our PBD solver and our
SA-MCMC baseline (same energy, same state), ``--runs`` times each with
seeds 0.. (median seconds and energies; collisions and out-of-floor objects
are the worst PBD run, navigability the median PBD run). Both solvers keep
their result as is when the exact check fails (``on_failure="report"``),
so collisions are counted, never hidden by dropping objects.

Numba's first call (compilation, or loading its on-disk cache) is timed
apart, on a tiny scene, before anything else; pass ``--cold`` to compile
from scratch into a fresh cache folder. The table's seconds are warm.

Besides the whole call, the table splits each solver's time into its loop
(``LayoutResult.seconds["solve"]``: inside ``run_pbd`` or ``run_sa``) and
the rest, which is the same work for both (checking the input, building the
problem arrays, the exact checks that decide restarts, the final report
with its navigability).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

KEYS = ("scene", "objects", "paper_pbd_s", "paper_sa_s", "pbd_s", "sa_s", "pbd_energy", "sa_energy", "collisions",
        "out_of_floor", "navigability")


def _solve(scene, solver, seed, sa_iters, **extra):
    from synth import solve_layout

    t = time.perf_counter()
    r = solve_layout(scene.items, scene.container, scene.walls_m, constraints=scene.constraints, groups=scene.groups,
                     seed=seed, starts=1, on_failure="report", solver=solver, sa_iters=sa_iters, **scene.options,
                     **extra)
    return time.perf_counter() - t, r


def warm_up() -> dict:
    """Time the first and second call of both solvers on a tiny scene (compile or cache load, then warm)."""
    t0 = time.perf_counter()
    import synth  # noqa: F401
    from synth.scenes import tp_bedroom

    t_import = time.perf_counter() - t0
    s = tp_bedroom()
    out = {"import_s": t_import}
    for solver in ("pbd", "sa"):
        first, _ = _solve(s, solver, 0, 2000)
        second, _ = _solve(s, solver, 0, 2000)
        out[f"{solver}_first_call_s"] = first
        out[f"{solver}_warm_call_s"] = second
    return out


def run(keys, runs, sa_iters, pbd_extra=None) -> list[dict]:
    from synth.scenes import build_scene

    rows = []
    for key in keys:
        scene = build_scene(key)
        pbd = [_solve(scene, "pbd", seed, sa_iters, **(pbd_extra or {})) for seed in range(runs)]
        sa = [_solve(scene, "sa", seed, sa_iters) for seed in range(runs)]
        med = statistics.median
        row = {
            "scene": scene.name,
            "objects": len(scene.items),
            "paper_pbd_s": scene.paper_pbd_s,
            "paper_sa_s": scene.paper_sa_s if math.isfinite(scene.paper_sa_s) else None,
            "pbd_s": med(t for t, _ in pbd),
            "sa_s": med(t for t, _ in sa),
            "pbd_energy": med(r.energy for _, r in pbd),
            "sa_energy": med(r.energy for _, r in sa),
            "collisions": max(r.report["collisions"] for _, r in pbd),
            "out_of_floor": max(r.report["out_of_floor"] for _, r in pbd),
            "navigability": med(r.report["navigability"] for _, r in pbd),
            # extras, beyond the keys
            "collisions_enabled": scene.collisions_enabled,
            "sa_collisions": max(r.report["collisions"] for _, r in sa),
            "sa_out_of_floor": max(r.report["out_of_floor"] for _, r in sa),
            "pbd_iterations": med(r.iterations for _, r in pbd),
            "sa_iterations": med(r.iterations for _, r in sa),
            # time inside the solvers' loops (run_pbd / run_sa, all solves of a call), and the rest of
            # the call (input checks, problem arrays, exact checks, final report), which both share
            "pbd_loop_s": med(r.seconds["solve"] for _, r in pbd),
            "sa_loop_s": med(r.seconds["solve"] for _, r in sa),
            "pbd_rest_s": med(t - r.seconds["solve"] for t, r in pbd),
            "sa_rest_s": med(t - r.seconds["solve"] for t, r in sa),
        }
        rows.append(row)
        print(_line(row), flush=True)
    return rows


HEADER = (f"{'scene':20s} {'obj':>4s} {'paper PBD':>9s} {'paper SA':>8s} {'PBD s':>8s} {'SA s':>8s} {'SA/PBD':>7s} "
          f"{'E PBD':>8s} {'E SA':>8s} {'coll':>4s} {'out':>4s} {'nav':>5s} {'SA coll':>7s} "
          f"{'PBD loop':>8s} {'SA loop':>8s} {'loop x':>6s} {'rest':>6s}")


def _line(r) -> str:
    sa_paper = "inf" if r["paper_sa_s"] is None else f"{r['paper_sa_s']:.0f}"
    coll = f"{r['collisions']}" + ("" if r["collisions_enabled"] else "*")
    return (f"{r['scene']:20s} {r['objects']:4d} {r['paper_pbd_s']:9.2f} {sa_paper:>8s} {r['pbd_s']:8.3f} "
            f"{r['sa_s']:8.3f} {r['sa_s'] / r['pbd_s']:7.1f} {r['pbd_energy']:8.3f} {r['sa_energy']:8.3f} "
            f"{coll:>4s} {r['out_of_floor']:4d} {r['navigability']:5.2f} {r['sa_collisions']:7d} "
            f"{r['pbd_loop_s']:8.4f} {r['sa_loop_s']:8.3f} {r['sa_loop_s'] / r['pbd_loop_s']:6.0f} "
            f"{r['pbd_rest_s']:6.4f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, help="write the rows to this file")
    ap.add_argument("--runs", type=int, default=3, help="runs per scene and solver (median; default 3)")
    ap.add_argument("--sa-iters", type=int, default=20000, help="SA-MCMC step cap (default 20000)")
    ap.add_argument("--scenes", nargs="*", help="scene keys (default: all of synth.scenes.SCENES)")
    ap.add_argument("--cold", action="store_true", help="compile numba kernels from scratch (fresh cache folder)")
    ap.add_argument("--no-distance-chains", action="store_true",
                    help="PBD projects chains of distances link by link (the solver's behaviour before chains)")
    ap.add_argument("--no-chebyshev", action="store_true",
                    help="PBD without the Chebyshev acceleration (plain Gauss-Seidel sweeps, Algorithm 1)")
    args = ap.parse_args(argv)
    if args.cold:
        os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="arlayout-numba-")
    w = warm_up()
    print(f"numba: import {w['import_s']:.2f} s; PBD first call {w['pbd_first_call_s']:.2f} s vs warm "
          f"{w['pbd_warm_call_s']:.3f} s; SA first call {w['sa_first_call_s']:.2f} s vs warm "
          f"{w['sa_warm_call_s']:.3f} s ({'compiled' if args.cold else 'compiled or loaded from the cache'})")
    from synth.scenes import SCENES

    keys = args.scenes or list(SCENES)
    print(HEADER)
    pbd_extra = {}
    if args.no_distance_chains:
        pbd_extra["distance_chains"] = False
    if args.no_chebyshev:
        pbd_extra["chebyshev_rho"] = 0.0
    rows = run(keys, max(1, args.runs), args.sa_iters, pbd_extra=pbd_extra or None)
    print("* collisions disabled in this scene, as in the paper (counted, not enforced)")
    print("PBD s / SA s: the whole solve_layout call. PBD loop / SA loop: inside run_pbd / run_sa only "
          "(every solve of the call); loop x: their ratio; rest: the PBD call's time outside its loop "
          "(input checks, problem arrays, exact checks, final report with navigability), the same work "
          "for both solvers")
    if args.json:
        args.json.write_text(json.dumps({"rows": [{k: r[k] for k in KEYS} for r in rows]}["rows"], indent=1))
        args.json.with_suffix(".full.json").write_text(json.dumps({"numba": w, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
