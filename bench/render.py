"""Render + composite benchmark: ``python bench/render.py [--size 4032x3024] [--objects 20] [--dist]``.

A 12 Mpx photo (a flat grey floor below the horizon, a wall above), 20
catalogue objects laid out in a grid in front of the camera (the furniture
covers a good part of the frame), rendered with the photo's camera
(``render_objects`` at the render stage's settings: ssaa 1 above 2.5 Mpx,
so a 12 Mpx frame takes the split path (full-resolution depth-only coverage,
half-resolution 4x MSAA colour), raster shadows, contact shadows) and
composited. Prints the best of
``--repeat`` warm runs (the GL context and the lens tables are made once,
before timing), the cold first run, the split between render and composite,
the process CPU time (meaningful when other work shares the cores), and the peak memory (resident set of the process, and numpy's peak
allocations traced during one warm run). Target: under 1.5 s on 2 cores.
"""

from __future__ import annotations

import argparse
import math
import resource
import sys
import time
import tracemalloc
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from pipeline.composite import composite  # noqa: E402
from pipeline.render import Lighting, objects_from_placements, render_objects  # noqa: E402
from pipeline.scene import Camera, Placement  # noqa: E402

CLASSES = ["sofa", "armchair", "chair", "dining_table", "coffee_table", "desk", "bed", "bookshelf", "tv_stand", "plant",
           "floor_lamp", "side_table", "wardrobe", "nightstand", "dresser", "bench", "office_chair", "sideboard",
           "ottoman", "console_table"]
SIZES = {"sofa": (2.0, 0.9, 0.85), "armchair": (0.85, 0.85, 0.9), "chair": (0.45, 0.52, 0.85), "dining_table": (1.6, 0.9, 0.75),
         "coffee_table": (1.1, 0.6, 0.42), "desk": (1.4, 0.7, 0.75), "bed": (1.7, 2.1, 1.0), "bookshelf": (0.9, 0.3, 1.8),
         "tv_stand": (1.5, 0.4, 1.1), "plant": (0.5, 0.5, 1.2), "floor_lamp": (0.4, 0.4, 1.6), "side_table": (0.5, 0.5, 0.55),
         "wardrobe": (1.0, 0.6, 2.0), "nightstand": (0.45, 0.4, 0.55), "dresser": (1.2, 0.5, 0.9), "bench": (1.2, 0.4, 0.45),
         "office_chair": (0.65, 0.65, 1.1), "sideboard": (1.6, 0.45, 0.85), "ottoman": (0.6, 0.6, 0.42),
         "console_table": (1.1, 0.35, 0.78)}


def camera(size_wh, dist: bool) -> Camera:
    w, h = size_wh
    f = 0.8 * w
    K = np.array([[f, 0, w / 2 - 0.5], [0, f, h / 2 - 0.5], [0, 0, 1]])
    eye = np.array([0.0, -1.5, 1.5])
    target = np.array([0.0, 3.5, 0.0])
    fwd = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(fwd, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(fwd, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, fwd])
    T[:3, 3] = -T[:3, :3] @ eye
    d = np.array([-0.12, 0.03, 0.0, 0.0, 0.0]) if dist else np.zeros(5)
    return Camera(K, d, size_wh, T, "bench")


def scene(cam: Camera, n: int):
    w, h = cam.size_wh
    rgb = np.empty((h, w, 3), np.uint8)
    # floor below the horizon: rows whose ray goes down
    M = cam.R.T @ np.linalg.inv(cam.K)
    v = np.arange(h)[:, None]
    u = np.arange(w)[None, :]
    floor = (M[2, 0] * u + M[2, 1] * v + M[2, 2]) < 0
    rgb[:] = (200, 200, 195)
    rgb[floor] = (150, 120, 90)
    placements = []
    for i in range(n):
        cls = CLASSES[i % len(CLASSES)]
        x = -3.0 + 1.5 * (i % 5) + 0.1 * (i // 5)
        y = 1.2 + 1.6 * (i // 5)
        placements.append(Placement(f"{cls}{i}", cls, SIZES[cls], (x, y, 0.0), math.radians(15 * i), None))
    return rgb, floor, placements


CPU_S = []


def run_once(cam, rgb, mask, objects):
    c0 = time.process_time()
    t0 = time.perf_counter()
    rr = render_objects(cam, objects, light=Lighting(), ssaa=2 if cam.size_wh[0] * cam.size_wh[1] <= 2_500_000 else 1)
    t1 = time.perf_counter()
    out = composite(rgb, rr, mask, camera=cam)  # as the pipeline does: holes in the mask may hide furniture
    t2 = time.perf_counter()
    CPU_S.append(time.process_time() - c0)
    return out, rr, t1 - t0, t2 - t1


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", default="4032x3024")
    ap.add_argument("--objects", type=int, default=20)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dist", action="store_true", help="a camera with lens distortion (adds the warp)")
    args = ap.parse_args(argv)
    w, h = (int(v) for v in args.size.lower().split("x"))
    cam = camera((w, h), args.dist)
    rgb, mask, placements = scene(cam, args.objects)
    objects = objects_from_placements(placements)
    t0 = time.perf_counter()
    out, rr, tr, tc = run_once(cam, rgb, mask, objects)
    cold = time.perf_counter() - t0
    cover = float(rr.alpha.mean())
    del rr
    best = None
    for _ in range(args.repeat):
        _, rr, tr, tc = run_once(cam, rgb, mask, objects)
        del rr
        if best is None or tr + tc < best[0] + best[1]:
            best = (tr, tc)
    tracemalloc.start()
    run_once(cam, rgb, mask, objects)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"render+composite {w}x{h}, {args.objects} objects, lens distortion {'on' if args.dist else 'off'}; "
          f"furniture covers {100 * cover:.0f} % of the frame")
    print(f"  cold first run        {cold:6.2f} s  (GL context, lens tables)")
    print(f"  best of {args.repeat} warm runs   {best[0] + best[1]:6.2f} s  = render {best[0]:.2f} s + composite {best[1]:.2f} s"
          f"   (target < 1.5 s)")
    print(f"  process CPU time, best warm run {min(CPU_S[1:]):6.2f} s  (all threads, llvmpipe included; on a loaded "
          "machine wall time overstates, CPU time / 2 is the 2-core wall time when nothing else runs)")
    print(f"  load average while measuring  {__import__('os').getloadavg()[0]:.1f}")
    print(f"  peak numpy/python allocations {peak / 2**20:7.0f} MiB (tracemalloc, one warm run)")
    print(f"  peak resident set             {rss_mb:7.0f} MiB (whole process, GL buffers included)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
