"""Batch throughput: N synthetic photos through ``run_batch`` with 1 and 2 workers.

    python bench/batch.py [--n 20] [--size 1600x1200] [--workers 1,2] [--executor local] [--json FILE]

The photos are synthetic rooms from ``models.synthroom`` (seeded, so every
run sees the same photos). Each worker count gets a fresh output folder, so
nothing is skipped. "photo/s" is the whole batch's wall-clock rate, start-up
of the worker processes included (what a user waits for); "steady" leaves
out the time to the first finished photo. The stage table is the mean of
every photo's stage timings (as in its ``timings.json``, plus ``write``), so
it shows where the time goes inside one worker. Target: at least 1 photo/s with 2 workers.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def make_photos(folder: Path, n: int, size_wh: tuple[int, int], seed: int = 0) -> list[Path]:
    """``n`` synthetic room photos (PNG) of ``size_wh`` in ``folder``."""
    import numpy as np

    from pipeline.imageio import write_image_atomic
    from models.synthroom import random_camera, random_room_spec, render_room

    folder.mkdir(parents=True, exist_ok=True)
    out = []
    for k in range(n):
        rng = np.random.default_rng(seed * 1000 + k)
        spec = random_room_spec(rng, board=(9, 6, 0.04))
        cam = random_camera(rng, size_wh, room=spec, board_distance_m=(1.6, 2.6))
        dst = folder / f"room{k:02d}.png"
        if not dst.is_file():  # --keep: the same seeds made the same photo last time
            write_image_atomic(dst, render_room(spec, cam).image)
        out.append(dst)
    return out


def run_once(photos_dir: Path, furniture: str, out: Path, workers: int, executor: str, seed: int) -> dict:
    from pipeline.batch import run_batch
    from pipeline.run import RunOptions

    ends = []
    t0 = time.perf_counter()
    res = run_batch(photos_dir, furniture, out, options=RunOptions(seed=seed), workers=workers, executor=executor,
                    progress=lambda done, total, o: ends.append(time.perf_counter() - t0))
    wall = time.perf_counter() - t0
    n = len(res.outcomes)
    ok = [o for o in res.outcomes if o.status == "ok"]
    # the stages' timings as run_photo measured them (timings.json holds the same, less `write`, which ends after it)
    stages: dict[str, list[float]] = {}
    for o in ok:
        for k, v in o.timings.items():
            stages.setdefault(k, []).append(float(v))
    per_photo = [o.seconds for o in ok]
    # a worker's time per photo outside run_photo: the resume key's hashing, the contact sheet's thumbnails
    outside = [o.seconds - sum(o.timings.values()) for o in ok]
    steady = (n - 1) / (ends[-1] - ends[0]) if n > 1 and ends[-1] > ends[0] else float("nan")
    return {
        "workers": workers,
        "executor": executor,
        "photos": n,
        "ok": sum(1 for o in res.outcomes if o.status == "ok"),
        "failed": [f"{o.photo} ({o.error})" for o in res.failed],
        "wall_s": round(wall, 2),
        "first_photo_s": round(ends[0], 2) if ends else None,
        "photos_per_s": round(n / wall, 3),
        "steady_photos_per_s": round(steady, 3),
        "photo_s_median": round(statistics.median(per_photo), 3) if per_photo else None,
        "stage_mean_s": {**{k: round(statistics.fmean(v), 3) for k, v in stages.items()},
                         "thumbs+other": round(statistics.fmean(outside), 3) if outside else None},
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=20, help="photos (default 20)")
    ap.add_argument("--size", default="1600x1200", help="photo size WxH (default 1600x1200)")
    ap.add_argument("--workers", default="1,2", help="worker counts to compare (default 1,2)")
    ap.add_argument("--executor", choices=("local", "ray"), default="local")
    ap.add_argument("--furniture", default=str(ROOT / "examples" / "living-room.yaml"))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--keep", default=None, metavar="DIR", help="work in DIR and keep it (default: a temporary folder)")
    ap.add_argument("--json", default=None, metavar="FILE", help="also write the results as JSON")
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.lower().split("x"))
    counts = [int(c) for c in args.workers.split(",")]

    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="arlayout-bench-batch-"))
    t0 = time.perf_counter()
    make_photos(work / "photos", args.n, (w, h), seed=args.seed)
    print(f"{args.n} photos {w}x{h} made in {time.perf_counter() - t0:.1f} s in {work / 'photos'}; {os.cpu_count()} cores; "
          f"furniture {Path(args.furniture).name}; load average {os.getloadavg()[0]:.1f}", flush=True)

    rows = []
    for k in counts:
        out = work / f"out-{args.executor}-{k}"
        if out.exists():
            import shutil

            shutil.rmtree(out)
        rows.append(run_once(work / "photos", args.furniture, out, k, args.executor, args.seed))
        r = rows[-1]
        r["load_average_after"] = round(os.getloadavg()[0], 2)
        print(f"  {k} worker(s): {r['wall_s']:.1f} s, {r['photos_per_s']:.2f} photo/s, {r['ok']} ok; "
              f"load average {r['load_average_after']:.1f} (other processes share these cores)", flush=True)

    base = rows[0]["photos_per_s"]
    print()
    print(f"{'workers':>7} {'wall s':>8} {'first s':>8} {'photo/s':>8} {'steady':>8} {'speed-up':>8} {'photo s':>8}")
    for r in rows:
        print(f"{r['workers']:>7} {r['wall_s']:>8.1f} {r['first_photo_s']:>8.1f} {r['photos_per_s']:>8.2f} "
              f"{r['steady_photos_per_s']:>8.2f} {r['photos_per_s'] / base:>8.2f} {r['photo_s_median']:>8.2f}")
    stages = list(rows[0]["stage_mean_s"])
    print()
    print("mean seconds per photo and stage (run_photo's timings; thumbs+other: the rest of the worker's time):")
    print(f"{'stage':>12} " + " ".join(f"{str(r['workers']) + ' w':>8}" for r in rows))
    for s in stages:
        print(f"{s:>12} " + " ".join(f"{r['stage_mean_s'].get(s, float('nan')):>8.3f}" for r in rows))
    best = max(rows, key=lambda r: r["photos_per_s"])
    two = next((r for r in rows if r["workers"] == 2), None)
    if two is not None:
        verdict = "met" if two["photos_per_s"] >= 1.0 else "NOT met"
        print(f"\ntarget >= 1 photo/s at 2 workers: {verdict} ({two['photos_per_s']:.2f} photo/s)")
    if any(r["failed"] for r in rows):
        print("failed: " + "; ".join(", ".join(r["failed"]) for r in rows if r["failed"]))
    if args.json:
        Path(args.json).write_text(json.dumps({"size_wh": [w, h], "n": args.n, "cores": os.cpu_count(), "runs": rows,
                                               "best_photos_per_s": best["photos_per_s"]}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
