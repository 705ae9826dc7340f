"""Layout quality over the example lists: ``python bench/quality.py [--json FILE] [--seeds N] [--photos ...]``.

For every list in ``examples/`` and ``examples/constraints/`` (and each
scenario of a list with ``scenarios:`` comments, see :data:`SCENARIOS`), on
each photo (``room``: ``examples/room.jpg``; ``IMG_0214``, ``IMG_0217``:
the book's birdseye photos with their ``intrinsics.xml``, a 12x12 board of
25 mm squares assumed; ``gen-L``, ``gen-door``: rooms from
``models/synthroom/``), the floor is found once and the list laid out
for seeds 0..N-1 (layout and CAPS only; no rendering). One row per list and
photo: the share of runs with every constraint of the list met (and the
scenario's promise kept), the catalogue defaults that gave way (per run),
collisions and pieces off the floor (sums), pieces dropped (per run, with
the first reason), the visible fraction of the floor pieces' silhouettes
(:mod:`pipeline.visibility`; mean and minimum), navigability (median) and
layout seconds (median).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

BIRDSEYE = ROOT.parent / "shared" / "data" / "learning-opencv3" / "birdseye"

#: (list, scenario, item class, support id, least share): the scenario's promise, from the list's comment.
SCENARIOS = (
    ("dinner-scenarios.yaml", "tea time", "cup", "sideboard", 1.0),
    ("dinner-scenarios.yaml", "before supper", "plate", "table", 0.5),
    ("dinner-scenarios.yaml", "after supper", "plate", "counter", 0.5),
)

KEYS = ("list", "photo", "runs", "explicit_met", "gave_way", "collisions", "out_of_floor", "dropped",
        "navigability", "seconds", "why_dropped")


def _photo(name: str, tmp: Path):
    """``(path, RunOptions)`` of a photo by name, or None when its data is absent."""
    from pipeline.run import RunOptions

    if name == "room":
        return ROOT / "examples" / "room.jpg", RunOptions()
    if name in ("IMG_0214", "IMG_0217"):
        p = BIRDSEYE / f"{name}.jpg"
        if not p.is_file():
            return None
        return p, RunOptions(board="12x12", square="0.025", camera_file=str(BIRDSEYE / "intrinsics.xml"))
    if name in ("gen-L", "gen-door"):
        import numpy as np

        from pipeline.imageio import write_image_atomic
        from models.synthroom import random_camera, random_room_spec, render_room

        for seed in range(40):  # the first draw of the wanted kind
            rng = np.random.default_rng(seed)
            spec = random_room_spec(rng, board=(9, 6, 0.04), shape="L" if name == "gen-L" else "rect",
                                    size_m=(5.0, 6.5))
            if name == "gen-door" and spec.door is None:
                continue
            cam = random_camera(rng, (1280, 960), room=spec, hfov_deg=(80, 80), pitch_down_deg=(35, 35),
                                height_m=(1.7, 1.7), board_distance_m=(3.2, 3.2))
            shot = render_room(spec, cam)
            return write_image_atomic(tmp / f"{name}.png", shot.image), RunOptions(board="9x6", square="0.04")
    raise SystemExit(f"unknown photo {name!r}")


def _floor(path: Path, options):
    """Camera and floor of a photo, as ``arlayout`` finds them."""
    from pipeline.imageio import read_photo
    from pipeline.run import calibrate_stage, floor_stage, segment_stage

    photo = read_photo(path, max_pixels=options.max_pixels)
    camera, board, _ = calibrate_stage(photo.rgb, options, name=photo.path.name, exif=photo.exif)
    mask, segmenter = segment_stage(photo.rgb, camera, board, options)[:2]
    return camera, floor_stage(mask, camera, board, segmenter, options)


def _lists() -> list[tuple[str, Path, str | None]]:
    ex = ROOT / "examples"
    out = [(p.name, p, None) for p in sorted(ex.glob("*.yaml"))]
    out += [(f"constraints/{p.name}", p, None) for p in sorted((ex / "constraints").glob("*.yaml"))]
    for name, scen, *_ in SCENARIOS:
        out.append((f"{name} [{scen}]", ex / name, scen))
    return out


def _promise(name: str, scenario: str | None, placements) -> bool:
    """Whether a scenario's run keeps its list's promise (True when it has none)."""
    for lname, scen, cls, support, share in SCENARIOS:
        if name.startswith(lname) and scen == scenario:
            under = {p.id: p.support for p in placements}

            def root(i):  # a plate on a pile of plates on the counter is on the counter
                seen = set()
                while under.get(under.get(i)) not in (None, "floor") and i not in seen:
                    seen.add(i)
                    i = under[i]
                return under.get(i)

            objs = [p for p in placements if p.cls == cls]
            return bool(objs) and sum(root(p.id) == support for p in objs) >= share * len(objs)
    return True


def run_one(name, path, scenario, photo, camera, floor, options, seed) -> dict:
    from pipeline.furniture import load_furniture_list
    from pipeline.layout import unmet_constraints
    from pipeline.run import layout_stage

    fl = load_furniture_list(path)
    opts = dataclasses.replace(options, seed=seed, scenario=scenario)
    t = time.perf_counter()
    placements, report = layout_stage(fl, floor, camera, opts)
    secs = time.perf_counter() - t
    met = not unmet_constraints(report) and _promise(name, scenario, placements)
    from pipeline.visibility import visible_fractions

    floor_pieces = [p for p in placements if p.support in (None, "floor")]
    rugs = {it.id for it in fl.items if it.floor_covering}
    vis = list(visible_fractions(camera, floor_pieces, skip_ids=rugs).values())
    reasons = report.get("unplaced_reasons", {})
    return {
        "list": name, "photo": photo, "seed": seed, "explicit_met": bool(met),
        "gave_way": len(report.get("gave_way", [])), "collisions": int(report.get("collisions", 0)),
        "out_of_floor": int(report.get("out_of_floor", 0)), "dropped": len(report.get("unplaced", [])),
        "dropped_ids": list(report.get("unplaced", [])),
        "why_dropped": next((f"{u}: {reasons[u]}" for u in report.get("unplaced", []) if u in reasons), ""),
        "navigability": float(report.get("navigability", 1.0)), "seconds": secs,
        "visible_mean": float(sum(vis) / len(vis)) if vis else None, "visible_min": min(vis) if vis else None,
        "floor_m2": float(floor.polygon.area),
    }


def summarise(rows) -> dict:
    n = len(rows)
    return {
        "list": rows[0]["list"], "photo": rows[0]["photo"], "runs": n,
        "explicit_met": sum(r["explicit_met"] for r in rows) / n,
        "gave_way": sum(r["gave_way"] for r in rows) / n,
        "collisions": sum(r["collisions"] for r in rows), "out_of_floor": sum(r["out_of_floor"] for r in rows),
        "dropped": sum(r["dropped"] for r in rows) / n,
        "navigability": statistics.median(r["navigability"] for r in rows),
        "seconds": statistics.median(r["seconds"] for r in rows),
        "why_dropped": next((r["why_dropped"] for r in rows if r["why_dropped"]), ""),
        "visible_mean": _mean([r["visible_mean"] for r in rows]),
        "visible_min": min((r["visible_min"] for r in rows if r["visible_min"] is not None), default=None),
        "floor_m2": rows[0]["floor_m2"],
    }


def _mean(v):
    v = [x for x in v if x is not None]
    return sum(v) / len(v) if v else None


def _f(v, fmt=".2f"):
    return "-" if v is None else format(v, fmt)


def _table(summary) -> str:
    head = ("list", "photo", "floor m2", "met", "gave way", "coll", "off", "dropped", "vis mean", "vis min", "nav", "s",
            "why dropped (first)")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in summary:
        lines.append(f"| {s['list']} | {s['photo']} | {s['floor_m2']:.1f} | {s['explicit_met']:.0%} | {s['gave_way']:.1f} | "
                     f"{s['collisions']} | {s['out_of_floor']} | {s['dropped']:.1f} | {_f(s['visible_mean'])} | "
                     f"{_f(s['visible_min'])} | {s['navigability']:.2f} | {s['seconds']:.2f} | {s['why_dropped'][:90]} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="write one row per run here")
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--photos", nargs="+", default=["room"],
                    help="room, IMG_0214, IMG_0217, gen-L, gen-door (default: room)")
    ap.add_argument("--lists", nargs="*", help="only lists whose name contains one of these")
    a = ap.parse_args(argv)
    rows, summary = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for photo in a.photos:
            got = _photo(photo, Path(tmp))
            if got is None:
                print(f"{photo}: data absent, skipped", file=sys.stderr)
                continue
            path, options = got
            camera, floor = _floor(path, options)
            for name, lpath, scen in _lists():
                if a.lists and not any(s in name for s in a.lists):
                    continue
                rs = [run_one(name, lpath, scen, photo, camera, floor, options, s) for s in range(a.seeds)]
                rows += rs
                summary.append(summarise(rs))
                print(_table(summary[-1:]).splitlines()[-1], flush=True)
    print()
    print(_table(summary))
    if a.json:
        Path(a.json).write_text(json.dumps({"rows": rows, "summary": summary}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
