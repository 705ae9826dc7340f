"""Floor segmentation benchmark: ``python bench/segment.py`` prints one table (model, priors, GrabCut, IoU, ms).

Cases (each with the issue's target):

- ``hypersim``: Hypersim's bathroom frame, no board, no priors; floor label
  RGB (152, 223, 138); target IoU >= 0.92;
- ``no-floor``: the NYUv2 and ADE20K frames without floor: floor share of the
  mask, target under 1 % each, and whether ``segment_floor`` refuses the photo;
- ``synthetic``: held-out synthetic renders (``--n``, seeds
  ``HELDOUT_SEED_BASE + i`` of :mod:`models.training.data`, never used in
  training, with the same camera degradations) at ``--size``, with priors
  from the true camera and board; target IoU >= 0.95;
- ``IMG_0214``, ``IMG_0217``: the book's photos with their 12x12 board
  (priors from the board found in the photo and the book's intrinsics),
  against the hand-drawn masks in ``tests/data/floor_masks/``; target IoU >= 0.95;
- ``stage-12MP``: the whole segmentation stage (``pipeline.floor.segment_floor``,
  ``auto``, with priors) on a 4032x3024 synthetic photo; target <= 600 ms warm.

Configurations (rows per case): ``built-in`` is ``auto`` with the project's
own model (``models/floor.onnx``) refined by GrabCut; ``ade20k`` the
installed network alone (floor + rug probability > 0.5, brought to full size
bilinearly, no priors, no GrabCut); ``ade20k+priors+GrabCut`` is ``auto``
with the network installed (the photo padded into the network's square
input); ``... squash`` the same with the photo squashed into the square
(for comparison). The network rows appear when it is installed
(``ARLAYOUT_MODELS`` or the user's model folder); ``--no-network`` leaves
them out. Times are per image, wall clock, on this machine's cores
(onnxruntime uses 2 threads).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import cv2  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT.parent / "shared" / "data"
MASKS = ROOT / "tests" / "data" / "floor_masks"


def iou(a, b):
    u = np.logical_or(a, b).sum()
    return 1.0 if u == 0 else float(np.logical_and(a, b).sum() / u)


def rgb_of(path):
    return cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB)


def hand_mask(name: str) -> np.ndarray:
    """The hand-drawn floor mask of a birdseye photo (``tests/data/floor_masks/NAME.json``), (H, W) bool."""
    d = json.loads((MASKS / f"{name}.json").read_text(encoding="utf-8"))
    w, h = d["size_wh"]
    m = np.zeros((h, w), np.uint8)
    for poly in d["floor_polygons_uv"]:
        cv2.fillPoly(m, [np.asarray(poly, np.int32).reshape(-1, 1, 2)], 1)
    return m.astype(bool)


def birdseye_priors(rgb: np.ndarray):
    """Priors of a birdseye photo: its 12x12 board (25 mm squares assumed: the scale does not matter) and the book's intrinsics."""
    from shapely.geometry import box

    from models.segment import Priors
    from pipeline.scene import Camera

    fs = cv2.FileStorage(str(DATA / "learning-opencv3" / "birdseye" / "intrinsics.xml"), cv2.FILE_STORAGE_READ)
    K_land, dist = fs.getNode("camera_matrix").mat(), fs.getNode("distortion_coefficients").mat().ravel()
    K = np.array([[K_land[1, 1], 0, K_land[1, 2]], [0, K_land[0, 0], K_land[0, 2]], [0, 0, 1.0]])  # portrait
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    found, corners = cv2.findChessboardCorners(grey, (12, 12))
    if not found:
        return None
    s = 0.025
    obj = np.zeros((144, 3))
    obj[:, 0] = np.arange(144) % 12 * s
    obj[:, 1] = -(np.arange(144) // 12) * s
    _, rvec, tvec = cv2.solvePnP(obj, corners.reshape(-1, 1, 2).astype(np.float64), K, dist)
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(rvec)[0]
    T[:3, 3] = tvec.ravel()
    H, W = grey.shape
    cam = Camera(K, dist, (W, H), T, "book")
    ring = np.asarray(box(-1.9 * s, -12.9 * s, 12.9 * s, 1.9 * s).exterior.coords)[:-1]
    dense = np.concatenate([np.linspace(ring[i], ring[(i + 1) % 4], 16, endpoint=False) for i in range(4)])
    return Priors(sure_floor_px=[cam.project(np.c_[dense, np.zeros(len(dense))])],
                  horizon=np.linalg.inv(cam.K).T @ cam.R[:, 2], floor_side_sign=-1)


class NetworkAlone:
    """The installed network without priors or GrabCut: floor + rug probability > 0.5 at full size."""

    def __init__(self, ade):
        self.ade = ade

    def segment(self, img, priors=None):
        from models.room import FLOOR_CLASSES
        from models.segment import Segmentation

        rp = self.ade.parse(img)
        H, W = img.shape[:2]
        p = rp.at_size(FLOOR_CLASSES, (W, H))
        return Segmentation(probability=p, mask=p > 0.5, segmenter="ade20k", info={}, room=rp)


def ran_grabcut(res) -> str:
    return "yes" if "grabcut" in res.segmenter else "no"


def stage_12mp(configs, net, row) -> None:
    """The segment stage on a 12 MP synthetic photo, with the built-in model and with the network."""
    import os

    from models.training.data import render_sample_photo
    from pipeline.floor import segment_floor
    from pipeline.scene import Board

    big = render_sample_photo(3_000_000, (4032, 3024), ssaa=1)
    b_cols, b_rows, b_sq = big.spec.board
    board = Board(b_cols, b_rows, b_sq, np.zeros((b_cols * b_rows, 2)), 0.1, "synthetic")
    for cfg, network in (("built-in", None), ("ade20k+priors+GrabCut", net)):
        if cfg not in configs:
            continue
        old = os.environ.get("ARLAYOUT_MODELS")
        if network is None:
            os.environ["ARLAYOUT_MODELS"] = str(ROOT / "no-models-here")
        else:
            os.environ["ARLAYOUT_MODELS"] = str(Path(network).parents[1])
        try:
            secs, res = [], None
            for _ in range(4):
                t = time.perf_counter()
                res = segment_floor(big.image, big.camera, board, segmenter="auto", refuse_no_floor=False)
                secs.append(time.perf_counter() - t)
        finally:
            if old is None:
                os.environ.pop("ARLAYOUT_MODELS", None)
            else:
                os.environ["ARLAYOUT_MODELS"] = old
        warm = min(secs[1:])
        row("stage-12MP (4032x3024)", cfg, True, ran_grabcut(res), f"IoU {iou(res.mask, big.floor_mask):.4f}",
            [warm], "<= 600 ms", warm <= 0.6, f"{res.segmenter}; best warm of 3 (cold {1000 * secs[0]:.0f} ms)")


def print_table(rows) -> None:
    """The rows as aligned columns."""
    head = ("case", "config", "model", "priors", "GrabCut", "result", "ms/img", "target", "met", "note")
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    for r in [head] + rows:
        print("  ".join(str(v).ljust(wd) for v, wd in zip(r, widths)).rstrip())


def main(argv=None) -> int:
    from models.ade20k import Ade20kSegmenter, find_network
    from models.onnx import AutoSegmenter
    from models.training.data import heldout_photos, truth_priors

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=30, help="held-out synthetic renders (default 30)")
    ap.add_argument("--size", default="640x480", help="render size WxH")
    ap.add_argument("--no-network", action="store_true", help="leave the installed network out")
    ap.add_argument("--skip-12mp", action="store_true", help="leave the 12 MP stage timing out")
    a = ap.parse_args(argv)
    w, h = (int(v) for v in a.size.split("x"))
    net = None if a.no_network else find_network()
    configs = {"built-in": ("floor.onnx", AutoSegmenter(network=None))}
    if net is not None:
        ade_pad = Ade20kSegmenter(net)
        configs["ade20k"] = ("ade20k-mosaic-r3", NetworkAlone(ade_pad))
        configs["ade20k+priors+GrabCut"] = ("ade20k-mosaic-r3", AutoSegmenter(network=net))
        configs["... squash"] = ("ade20k-mosaic-r3", Ade20kSegmenter(net, fit="squash"))
    print(f"network: {net if net is not None else 'not installed (arlayout models install ade20k-mosaic-r3)'}",
          file=sys.stderr)
    rows = []

    def row(case, cfg, uses_priors, grabcut, value, secs, target, met, note=""):
        model = configs[cfg][0] if cfg in configs else cfg
        rows.append((case, cfg, model, "yes" if uses_priors else "no", grabcut, value,
                     f"{1000 * statistics.mean(secs):.0f}", target, "yes" if met else "NO", note))
        print("  ".join(map(str, rows[-1])), file=sys.stderr, flush=True)

    hs = DATA / "hypersim-bathroom"
    if (hs / "frame.0000.color.jpg").is_file():
        img = rgb_of(hs / "frame.0000.color.jpg")
        truth = np.all(rgb_of(hs / "frame.0000.semantic.png") == (152, 223, 138), axis=-1)
        for cfg, (_, seg) in configs.items():
            seg.segment(img)  # warm
            t = time.perf_counter()
            res = seg.segment(img)
            v = iou(res.mask, truth)
            row("hypersim (no board)", cfg, False, ran_grabcut(res), f"IoU {v:.4f}", [time.perf_counter() - t],
                ">= 0.92", v >= 0.92, res.segmenter)

    nf = sorted((DATA / "no-floor").rglob("*.jpg")) + sorted((DATA / "no-floor").rglob("image.png"))
    for f in nf:
        img = rgb_of(f)
        for cfg, (_, seg) in configs.items():
            if cfg == "... squash":
                continue
            t = time.perf_counter()
            res = seg.segment(img)
            dt = time.perf_counter() - t
            refusal = ((res.info.get("room") or {}).get("no_floor") or "") if cfg != "ade20k" else ""
            row(f"no-floor {f.parent.name}/{f.name}", cfg, False, ran_grabcut(res),
                f"floor {100 * res.floor_fraction:.2f} %", [dt], "< 1 %", res.floor_fraction < 0.01,
                f"refused: {refusal}" if refusal else "")

    for name in ("IMG_0214", "IMG_0217"):
        path = DATA / "learning-opencv3" / "birdseye" / f"{name}.jpg"
        if not path.is_file():
            continue
        img, truth = rgb_of(path), hand_mask(name)
        pr = birdseye_priors(img)
        for cfg, (_, seg) in configs.items():
            t = time.perf_counter()
            res = seg.segment(img, pr if cfg != "ade20k" else None)
            v = iou(res.mask, truth)
            row(f"{name} (board, hand mask)", cfg, cfg != "ade20k", ran_grabcut(res), f"IoU {v:.4f}",
                [time.perf_counter() - t], ">= 0.95", v >= 0.95, res.segmenter)

    if a.n > 0:
        t0 = time.perf_counter()
        photos = heldout_photos(a.n, (w, h))
        print(f"rendered {len(photos)} held-out photos at {w}x{h} in {time.perf_counter() - t0:.0f} s", file=sys.stderr)
        for cfg, (_, seg) in configs.items():
            if cfg == "... squash":
                continue
            ious, secs, ran = [], [], {}
            for img, photo in photos:
                pr = truth_priors(photo) if cfg != "ade20k" else None
                t = time.perf_counter()
                res = seg.segment(img, pr)
                secs.append(time.perf_counter() - t)
                ious.append(iou(res.mask, photo.floor_mask))
                ran[res.segmenter] = ran.get(res.segmenter, 0) + 1
            v = float(np.mean(ious))
            row(f"synthetic held-out ({len(photos)}, {w}x{h})", cfg, cfg != "ade20k",
                "yes" if any("grabcut" in k for k in ran) else "no", f"IoU {v:.4f} (min {min(ious):.3f})", secs,
                ">= 0.95", v >= 0.95, ", ".join(f"{k} {c}" for k, c in sorted(ran.items())))

    if not a.skip_12mp:
        stage_12mp(configs, net, row)

    print_table(rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
