"""Time every stage of one run on a 4032x3024 photo and report peak memory.

    python bench/pipeline.py [--size 4032x3024] [--repeat 2] [--json FILE]

The photo is a synthetic room rendered by the project's own generator at the
requested size, in a child process (the generator's own buffers, several GB
at 12 MP, would otherwise be the process's peak memory). The first run pays
for imports, GL context creation and numba compilation ("cold"); the table
reports the best of the warm repeats per stage and the cold total apart.
Peak memory is this process's maximum resident set: imports, the model, the
GL context and the runs.
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--size", default="4032x3024")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--furniture", default=str(ROOT / "examples" / "living-room.yaml"))
    ap.add_argument("--json", default=None)
    ap.add_argument("--make-photo", default=None, metavar="FILE", help=argparse.SUPPRESS)  # the child's job
    args = ap.parse_args()
    w, h = (int(v) for v in args.size.lower().split("x"))
    if args.make_photo:
        make_photo(Path(args.make_photo), (w, h))
        return 0

    tmp = Path(tempfile.mkdtemp(prefix="arlayout-bench-"))
    photo = tmp / "room.jpg"
    subprocess.run([sys.executable, __file__, "--size", f"{w}x{h}", "--make-photo", str(photo)], check=True)

    t0 = time.perf_counter()
    from pipeline.run import RunOptions, run_photo

    t_import = time.perf_counter() - t0
    opts = RunOptions(board="9x6", square="0.04", seed=0)

    t0 = time.perf_counter()
    cold = run_photo(photo, args.furniture, out_dir=tmp / "out", options=opts)
    t_cold = time.perf_counter() - t0
    warm = []
    for _ in range(max(1, args.repeat)):
        t0 = time.perf_counter()
        r = run_photo(photo, args.furniture, out_dir=tmp / "out", options=opts)
        warm.append((time.perf_counter() - t0, r.timings_s))
    best_total = min(t for t, _ in warm)
    stages = list(warm[0][1])
    best = {s: min(ti[s] for _, ti in warm) for s in stages}
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    print(f"arlayout pipeline benchmark: {w}x{h} photo, {args.repeat} warm runs, best per stage")
    print(f"{'stage':<12} {'cold s':>8} {'warm s':>8}")
    for s in stages:
        print(f"{s:<12} {cold.timings_s.get(s, float('nan')):8.3f} {best[s]:8.3f}")
    print(f"{'total':<12} {t_cold:8.3f} {best_total:8.3f}")
    print(f"imports {t_import:.2f} s (not in the totals); peak memory {peak_mb:.0f} MB; target: warm total under 3 s")
    if args.json:
        Path(args.json).write_text(json.dumps({"size_wh": [w, h], "cold_s": t_cold, "warm_s": best_total, "stages_warm_s": best, "stages_cold_s": cold.timings_s, "imports_s": t_import, "peak_mb": peak_mb}, indent=2))
    return 0


def make_photo(path: Path, size_wh: tuple[int, int]) -> Path:
    """The benchmark's photo: a seeded synthetic room with the 9x6 board 2 m in front of the camera."""
    import numpy as np

    from pipeline.imageio import write_image_atomic
    from models.synthroom import random_camera, random_room_spec, render_room

    rng = np.random.default_rng(5)
    spec = random_room_spec(rng, board=(9, 6, 0.04), shape="rect")
    cam = random_camera(rng, size_wh, room=spec, hfov_deg=(65, 65), pitch_down_deg=(35, 35), height_m=(1.5, 1.5),
                        board_distance_m=(2.0, 2.0))
    return write_image_atomic(path, render_room(spec, cam).image)


if __name__ == "__main__":
    sys.exit(main())
