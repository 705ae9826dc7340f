"""Scaling of the PBD solver: ``python bench/scaling.py [--sizes 100 1000 10000]``.

Times Theater-1-style scenes (a stage, chairs at focal-point distances in
tiers, two traffic lanes, collisions on oriented footprints) with growing
numbers of chairs, and prints seconds, iterations, seconds per object and
per object-iteration, and how the call's time splits (``LayoutResult.seconds``:
the solver's loop, the exact checks, the final report, the setup). One run
per size, after a warm-up that takes numba's compile or cache-load time out
of the figures (printed apart).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="*", default=[100, 1000, 10000])
    ap.add_argument("--max-iters", type=int, default=2000)
    args = ap.parse_args(argv)
    from synth import solve_layout
    from synth.scenes import theater1

    t = time.perf_counter()
    s = theater1(20)
    solve_layout(s.items, s.container, s.walls_m, constraints=s.constraints, starts=1, on_failure="report")
    print(f"warm-up (numba compile or cache load included): {time.perf_counter() - t:.2f} s")
    print(f"{'chairs':>7s} {'objects':>7s} {'seconds':>8s} {'iters':>6s} {'s/object':>9s} {'us/obj/iter':>11s} "
          f"{'coll':>5s} {'out':>4s} {'energy':>8s} {'loop s':>7s} {'check s':>7s} {'report s':>8s} {'setup s':>7s}")
    for n in args.sizes:
        s = theater1(n)
        t = time.perf_counter()
        r = solve_layout(s.items, s.container, s.walls_m, constraints=s.constraints, starts=1, restarts=0,
                         on_failure="report", max_iters=args.max_iters)
        dt = time.perf_counter() - t
        m = len(s.items)
        print(f"{n:7d} {m:7d} {dt:8.2f} {r.iterations:6d} {dt / m:9.5f} {1e6 * dt / m / max(1, r.iterations):11.2f} "
              f"{r.report['collisions']:5d} {r.report['out_of_floor']:4d} {r.energy:8.3f} {r.seconds['solve']:7.3f} "
              f"{r.seconds['check']:7.3f} {r.seconds['report']:8.3f} {r.seconds['setup']:7.3f}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
