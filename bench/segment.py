"""Floor segmentation benchmark: ``python bench/segment.py`` prints one table of IoU and time per segmenter.

Cases:

- ``synthetic``: held-out synthetic renders (``--n``, default 100; seeds
  ``HELDOUT_SEED_BASE + i`` of :mod:`models.training.data`, never used in
  training, with the same camera degradations), rendered at ``--size``
  (default 640x480); with priors from the true camera and board (when the
  board is in the room) and without any priors;
- ``hypersim``: Hypersim's bathroom frame (no board, no priors), floor label
  RGB (152, 223, 138);
- ``no-floor``: the NYUv2 and ADE20K frames without floor: floor fraction
  (should be under 2 %);
- ``stage-12MP``: the whole segmentation stage (``pipeline.floor.segment_floor``,
  ``auto``, with priors) on a 4032x3024 synthetic photo (target under 0.5 s).

Times are per image, wall clock, on this machine's cores (onnxruntime uses 2 threads).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import cv2  # noqa: E402
import numpy as np  # noqa: E402

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
SEGMENTERS = ("onnx", "grabcut", "auto")


def iou(a, b):
    u = np.logical_or(a, b).sum()
    return 1.0 if u == 0 else float(np.logical_and(a, b).sum() / u)


def main(argv=None) -> int:
    from models.segment import get_segmenter
    from models.training.data import heldout_photos, truth_priors

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100, help="held-out synthetic renders")
    ap.add_argument("--size", default="640x480", help="render size WxH")
    ap.add_argument("--card", default=None, help="model card for onnx/auto (default: the shipped one)")
    ap.add_argument("--write-card", action="store_true", help="record the measured figures in the card's `metrics`")
    a = ap.parse_args(argv)
    w, h = (int(v) for v in a.size.split("x"))
    segs = {name: get_segmenter(name, **({"card": a.card} if a.card and name != "grabcut" else {})) for name in SEGMENTERS}
    t0 = time.perf_counter()
    photos = heldout_photos(a.n, (w, h))
    print(f"rendered {len(photos)} held-out photos at {w}x{h} in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
    rows = []
    measured = {}

    def row(case, name, ious, secs, note=""):
        if ious:
            measured[f"{case} | {name}"] = {"iou_mean": round(float(np.mean(ious)), 4), "n": len(ious),
                                            "ms_per_image": round(1000 * statistics.mean(secs), 1)}
        rows.append((case, name, f"{np.mean(ious):.4f}" if ious else "-",
                     f"{np.median(ious):.4f}" if ious else "-", f"{np.min(ious):.3f}" if ious else "-",
                     f"{1000 * statistics.mean(secs):.0f}", note))
        print("  ".join(map(str, rows[-1])), file=sys.stderr, flush=True)

    for name, seg in segs.items():
        for with_priors in (True, False):
            ious, secs, ran = [], [], {}
            for img, photo in photos:
                pr = truth_priors(photo) if with_priors else None
                t = time.perf_counter()
                res = seg.segment(img, pr)
                secs.append(time.perf_counter() - t)
                ious.append(iou(res.mask, photo.floor_mask))
                ran[res.segmenter] = ran.get(res.segmenter, 0) + 1
            note = ", ".join(f"{k} {v}" for k, v in sorted(ran.items())) if name == "auto" else ""
            row(f"synthetic {'priors' if with_priors else 'no priors'}", name, ious, secs, note)

    hs = DATA / "hypersim-bathroom"
    if (hs / "frame.0000.color.jpg").is_file():
        img = cv2.cvtColor(cv2.imread(str(hs / "frame.0000.color.jpg")), cv2.COLOR_BGR2RGB)
        lab = cv2.cvtColor(cv2.imread(str(hs / "frame.0000.semantic.png")), cv2.COLOR_BGR2RGB)
        truth = np.all(lab == (152, 223, 138), axis=-1)
        for name, seg in segs.items():
            t = time.perf_counter()
            res = seg.segment(img)
            row("hypersim (no board)", name, [iou(res.mask, truth)], [time.perf_counter() - t], res.segmenter)
    nf = sorted((DATA / "no-floor").rglob("*.jpg")) + sorted((DATA / "no-floor").rglob("image.png"))
    if nf:
        for name, seg in segs.items():
            fr, secs = [], []
            for f in nf:
                img = cv2.cvtColor(cv2.imread(str(f)), cv2.COLOR_BGR2RGB)
                t = time.perf_counter()
                fr.append(seg.segment(img).floor_fraction)
                secs.append(time.perf_counter() - t)
            measured[f"no-floor | {name}"] = {"floor_fraction_max": round(float(max(fr)), 4), "n": len(fr)}
            rows.append((f"no-floor ({len(nf)})", name, "-", "-", "-", f"{1000 * statistics.mean(secs):.0f}",
                         "floor % " + " ".join(f"{100 * v:.1f}" for v in fr)))

    # the whole stage on a 12 MP photo: priors from the camera and board, auto, full-resolution mask
    from models.training.data import render_sample_photo
    from pipeline.floor import segment_floor
    from pipeline.scene import Board

    big = render_sample_photo(3_000_000, (4032, 3024), ssaa=1)
    b_cols, b_rows, b_sq = big.spec.board
    board = Board(b_cols, b_rows, b_sq, np.zeros((b_cols * b_rows, 2)), 0.1, "synthetic")
    secs, res = [], None
    for _ in range(3):
        t = time.perf_counter()
        res = segment_floor(big.image, big.camera, board, segmenter="auto", model_card=a.card)
        secs.append(time.perf_counter() - t)
    row("stage-12MP (auto, priors)", "auto", [iou(res.mask, big.floor_mask)], [min(secs)],
        f"{res.segmenter}; best of 3 (median {1000 * statistics.median(secs):.0f} ms); target < 500 ms")

    if a.write_card:
        import datetime

        import yaml

        from models.onnx import DEFAULT_CARD

        card_path = Path(a.card) if a.card else DEFAULT_CARD
        card = yaml.safe_load(card_path.read_text(encoding="utf-8"))
        card.setdefault("metrics", {})["bench_segment"] = {
            "command": f"python bench/segment.py --n {a.n} --size {a.size}",
            "measured_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "synthetic_render_size_wh": [w, h], **measured}
        card_path.write_text(yaml.safe_dump(card, sort_keys=False), encoding="utf-8")
        print(f"wrote the figures into {card_path}", file=sys.stderr)
    head = ("case", "segmenter", "IoU mean", "median", "min", "ms/img", "note")
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    for r in [head] + rows:
        print("  ".join(str(v).ljust(wd) for v, wd in zip(r, widths)).rstrip())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
