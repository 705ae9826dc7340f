"""``arlayout synthroom``: render one synthetic room photo, with its floor mask and true camera on request."""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from models.synthroom.cameras import random_camera
from models.synthroom.draw import random_room_spec
from models.synthroom.photo import render_room
from pipeline.errors import ArlayoutError


def _parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--size must look like 1280x960, got {text!r}") from None
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"--size must be positive, got {text!r}")
    return w, h


def _parse_board(text: str) -> tuple[int, int, float]:
    try:
        c, r, s = text.lower().split("x")
        return int(c), int(r), float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--board must look like 9x6x0.04 (cols x rows x square_m), got {text!r}") from None


def main(argv=None) -> int:
    """``arlayout synthroom``: render one synthetic room photo."""
    from pipeline.imageio import write_image_atomic

    ap = argparse.ArgumentParser(prog="arlayout synthroom",
                                 description="Render one synthetic room photo with exact ground truth (for tests "
                                             "and training).")
    ap.add_argument("--seed", type=int, default=0, help="random seed (same seed, same photo)")
    ap.add_argument("--size", type=_parse_size, default=(1280, 960), help="image size WxH (default 1280x960)")
    ap.add_argument("--out", required=True, help="output photo (.png or .jpg)")
    ap.add_argument("--board", type=_parse_board, default=(9, 6, 0.04), help="board cols x rows x square_m")
    ap.add_argument("--shape", choices=("rect", "L"), default=None, help="room outline (default: random)")
    ap.add_argument("--mask-out", default=None, help="also write the floor mask as a PNG")
    ap.add_argument("--camera-out", default=None, help="also write the true camera and room as JSON")
    a = ap.parse_args(argv)
    rng = np.random.default_rng(a.seed)
    try:
        spec = random_room_spec(rng, board=a.board, shape=a.shape)
        cam = random_camera(rng, a.size, room=spec)
        photo = render_room(spec, cam)
    except ArlayoutError as e:
        print(f"error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    write_image_atomic(a.out, photo.image)
    if a.mask_out:
        write_image_atomic(a.mask_out, photo.floor_mask.astype(np.uint8) * 255)
    if a.camera_out:
        info = {
            "K": cam.K.tolist(), "dist_coeffs": cam.dist_coeffs.tolist(), "size_wh": list(cam.size_wh),
            "cam_from_floor": cam.cam_from_floor.tolist(), "height_m": cam.height_m,
            "board": list(spec.board), "floor_polygon_m": [list(p) for p in spec.floor_polygon_m],
            "floor_kind": spec.floor_kind, "seed": a.seed,
        }
        with open(a.camera_out, "w", encoding="utf-8") as fh:
            json.dump(info, fh, indent=2)
    print(f"wrote {a.out} ({cam.size_wh[0]}x{cam.size_wh[1]}, {spec.floor_kind} floor, "
          f"camera {cam.height_m:.2f} m high, fx {cam.K[0, 0]:.1f} px)")
    return 0
