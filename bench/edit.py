"""Editor benchmark: ``python bench/edit.py`` prints a table of drop timings.

For each scene, 50 random drags (a random floor-standing piece moved 0.3 to
1 m onto the floor and turned by up to 45 degrees; each undone before the
next) through :class:`pipeline.edit.EditSession`, as the server runs them:

- *drop -> new poses*: the re-solve with the piece pinned and the piles
  carried, plus the re-check of the hard constraints and the list's
  constraints (everything before the server answers the drop);
  targets 50 ms for ``living-room.yaml`` on ``examples/room.jpg`` and 200 ms
  for a 60-piece list (a synthetic 8 x 10 m room);
- *drop -> preview*: the same, then the 960 px wide preview rendered,
  composited and JPEG-encoded (target 400 ms);
- *book drop (CAPS)*: a random small object moved 2 to 20 cm on its top by
  CAPS (out of its pile, the pile re-settling; the scene's target); the
  drops CAPS refuses (into a neighbour, not stable) are counted apart.

Median and worst of the 50, and the ratio of the median to the baseline
measured in the same run: the run's layout stage from scratch
(:func:`pipeline.run.layout_stage`, what re-running the pipeline's layout
after an edit would cost).
``--drags N`` changes the count.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

#: 60 pieces: 22 standing on the floor, 38 small objects on them.
SIXTY = """\
items:
  - {class: sofa, count: 2}
  - {class: coffee_table, count: 2}
  - {class: armchair, count: 4}
  - {class: dining_table, id: table}
  - {class: chair, count: 4, near: table}
  - {class: bookshelf, count: 2}
  - {class: side_table, count: 2}
  - {class: plant, count: 3}
  - {class: floor_lamp, count: 2}
  - {class: book, count: 20, on: bookshelf}
  - {class: plate, count: 6, on: table}
  - {class: book, count: 3, on: coffee_table-1}
  - {class: book, count: 3, on: coffee_table-2}
  - {class: cushion, count: 4, on: sofa}
  - {class: vase, count: 2, on: side_table}
constraints:
  - {type: distance, a: sofa-1, b: coffee_table-1, min: 0.35, max: 0.5}
  - {type: distance, a: sofa-2, b: coffee_table-2, min: 0.35, max: 0.5}
  - {type: against_wall, subject: bookshelf}
"""


def big_room_photo(folder: Path) -> Path:
    """A synthetic 1280 x 960 photo of an 8 x 10 m room with the board on the floor."""
    from pipeline.imageio import write_image_atomic
    from models.synthroom import random_camera, random_room_spec, render_room

    rng = np.random.default_rng(7)
    spec = random_room_spec(rng, board=(9, 6, 0.04), shape="rect", size_m=(8.0, 10.0))
    cam = random_camera(rng, (1280, 960), room=spec, board_distance_m=(2.6, 3.0), pitch_down_deg=(18, 22),
                        height_m=(1.9, 2.0), hfov_deg=(70, 75))  # a wide view: about 50 m2 of floor in sight
    return write_image_atomic(folder / "big-room.png", render_room(spec, cam).image)


def drags(session, n: int, seed: int, *, preview: bool, small: bool = False) -> tuple[list[float], list[float], int]:
    """Wall and CPU seconds (all threads) of ``n`` random drops (with the preview when asked), each undone;
    and how many were refused. ``small``: drop small objects (books) 2 to 20 cm away on their top, through CAPS."""
    from pipeline.edit import EditRefused
    from pipeline.scene import replace

    rng = np.random.default_rng(seed)
    floor = session.scene.floor.polygon
    cands = [p for p in session.placements if (p.support not in (None, "", "floor")) == small]
    out, cpu, refused = [], [], 0
    if not cands:
        return out, cpu, refused
    while len(out) < n and (not small or refused < 20 * n):
        p = cands[rng.integers(len(cands))]
        r, a = rng.uniform(*((0.02, 0.2) if small else (0.3, 1.0))), rng.uniform(0, 2 * math.pi)
        xy = (float(p.pos_m[0] + r * math.cos(a)), float(p.pos_m[1] + r * math.sin(a)))
        yaw = p.yaw_rad + (0.0 if small else rng.uniform(-math.pi / 4, math.pi / 4))
        if not small and not floor.contains(replace(p, pos_m=(*xy, 0.0), yaw_rad=yaw).footprint_m()):
            continue
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            session.drop(p.id, xy, yaw)
        except EditRefused:
            refused += 1
            continue
        if preview:
            session.preview_jpeg()
        out.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        session.undo()
    return out, cpu, refused


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--drags", type=int, default=50)
    args = ap.parse_args(argv)

    from pipeline.edit import EditSession
    from pipeline.furniture import load_furniture_list
    from pipeline.run import RunOptions, layout_stage, run_photo

    tmp = Path(tempfile.mkdtemp(prefix="bench-edit-"))
    (tmp / "sixty.yaml").write_text(SIXTY)
    # the big room's photo shows a 40 mm board without its sheet: its square is given
    scenes = [("living-room.yaml", ROOT / "examples" / "room.jpg", ROOT / "examples" / "living-room.yaml", 0.050, None),
              ("60 pieces", big_room_photo(tmp), tmp / "sixty.yaml", 0.200, "40mm")]
    rows = []
    for name, photo, lst, target, square in scenes:
        res = run_photo(photo, lst, out_dir=tmp / name.replace(" ", "-"), options=RunOptions(seed=0, square=square))
        scene = res.scene
        fl = load_furniture_list(lst)
        layout_stage(fl, scene.floor, scene.camera, RunOptions(seed=1))  # warm
        t0 = time.perf_counter()
        layout_stage(fl, scene.floor, scene.camera, RunOptions(seed=0))
        base = time.perf_counter() - t0
        session = EditSession(res.out_dir, furniture=lst, photo=photo)
        session.preview_jpeg()  # renderer and kernels warm
        drags(session, 3, 99, preview=False)
        poses, poses_cpu, refused = drags(session, args.drags, 1, preview=False)
        previews, previews_cpu, _ = drags(session, args.drags, 2, preview=True)
        books, books_cpu, books_refused = drags(session, args.drags, 3, preview=False, small=True)
        placed = len(session.placements)
        for what, t, c, goal in (("drop -> new poses", poses, poses_cpu, target),
                                 ("drop -> preview 960 px", previews, previews_cpu, 0.400),
                                 ("book drop (CAPS) -> poses", books, books_cpu, target)):
            if not t:
                continue
            med, worst = float(np.median(t)), float(np.max(t))
            rows.append((f"{name} ({placed} placed)", what, len(t), med, worst, float(np.median(c)), goal, base))
        if refused:
            print(f"note: {name}: {refused} drops refused (a small object off its support)")
        if books_refused:
            print(f"note: {name}: {books_refused} book drops refused (off its top, into a neighbour, or not stable)")
    print(f"{'scene':28s} {'what':26s} {'drags':>5s} {'median ms':>10s} {'worst ms':>9s} {'CPU ms':>7s} "
          f"{'target ms':>9s} {'median met':>10s} {'worst met':>9s} {'layout ms':>9s} {'median/layout':>13s}")
    for scene, what, n, med, worst, cpu, goal, base in rows:
        print(f"{scene:28s} {what:26s} {n:5d} {1e3 * med:10.1f} {1e3 * worst:9.1f} {1e3 * cpu:7.1f} {1e3 * goal:9.0f} "
              f"{'yes' if med <= goal else 'NO':>10s} {'yes' if worst <= goal else 'NO':>9s} {1e3 * base:9.1f} "
              f"{med / base:13.3f}")
    print(f"layout = the run's from-scratch layout stage (pipeline.run.layout_stage), timed in the same process; "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the end; CPU ms = median CPU time of "
          "the process, all threads")
    return 0


if __name__ == "__main__":
    sys.exit(main())
