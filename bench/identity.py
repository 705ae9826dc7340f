"""Fingerprints of results that a refactor must keep: ``python bench/identity.py [--json FILE] [--compare FILE]``.

Two tables of md5 sums:

- ``solve_layout`` (PBD, one start, report on failure, as ``bench/table1.py``)
  on every scene of :data:`synth.scenes.SCENES` for seeds 0-2: the bytes of
  its positions, yaws, base heights and energy;
- ``scene.json`` of every list in ``examples/`` (and ``examples/constraints``)
  run on ``examples/room.jpg`` with seed 0.

``--json`` writes the sums; ``--compare`` reads an earlier file and marks each
row same or DIFFERENT (exit 1 when any differs).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def layout_sums(seeds=(0, 1, 2)) -> dict:
    """md5 of pos, yaw, z and energy of each Table 1 scene and seed."""
    import numpy as np

    from synth import solve_layout
    from synth.scenes import SCENES, build_scene

    out = {}
    for key in SCENES:
        scene = build_scene(key)
        for seed in seeds:
            r = solve_layout(scene.items, scene.container, scene.walls_m, constraints=scene.constraints,
                             groups=scene.groups, seed=seed, starts=1, on_failure="report", **scene.options)
            h = hashlib.md5()
            for a in (r.pos_m, r.yaw_rad, r.z_m, np.float64(r.energy)):
                h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
            out[f"{key} seed {seed}"] = h.hexdigest()
    return out


def example_lists() -> list[Path]:
    ex = ROOT / "examples"
    return sorted(ex.glob("*.yaml")) + sorted((ex / "constraints").glob("*.yaml"))


def scene_sums() -> dict:
    """md5 of scene.json for each example list on examples/room.jpg (seed 0, outputs in a scratch folder)."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        # a copy of examples/ in a scratch folder: the relative paths scene.json records are then the same
        # from every checkout
        ex = Path(tmp) / "examples"
        shutil.copytree(ROOT / "examples", ex)
        for lst in example_lists():
            rel = lst.relative_to(ROOT / "examples")
            dest = Path(tmp) / "out" / str(rel).replace("/", "-").removesuffix(".yaml")
            cmd = [sys.executable, "-m", "cli", str(ex / "room.jpg"), "--furniture", str(ex / rel),
                   "--out", str(dest), "--seed", "0", "-q"]
            p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True,
                               env={**os.environ, "PYTHONPATH": str(ROOT)})
            name = str(rel)
            scene = dest / "scene.json"
            out[name] = hashlib.md5(scene.read_bytes()).hexdigest() if scene.exists() else f"exit {p.returncode}"
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", type=Path, help="write the sums here")
    ap.add_argument("--compare", type=Path, help="an earlier --json file to compare against")
    ap.add_argument("--skip-scenes", action="store_true", help="only the solver's sums")
    args = ap.parse_args(argv)
    sums = {"layout": layout_sums()}
    if not args.skip_scenes:
        sums["scene.json"] = scene_sums()
    old = json.loads(args.compare.read_text()) if args.compare else None
    differ = 0
    for table, rows in sums.items():
        print(f"\n| {table} | md5 |" + (" vs earlier |" if old else ""))
        print("|---|---|" + ("---|" if old else ""))
        for k, v in rows.items():
            mark = ""
            if old:
                same = old.get(table, {}).get(k) == v
                differ += not same
                mark = " same |" if same else " DIFFERENT |"
            print(f"| {k} | {v} |{mark}")
    if args.json:
        args.json.write_text(json.dumps(sums, indent=1))
    if old:
        print(f"\n{differ} row(s) differ")
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
