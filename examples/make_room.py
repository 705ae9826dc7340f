"""Make the shipped example photo with the project's own room generator.

    .venv/bin/python examples/make_room.py [--seed 21] [--out examples/room.jpg]

A wide view across a 4.5 x 6.5 m rectangular room, camera 1.6 m high and
pitched 25 degrees down, with the default board (9x6 inner corners, 20 mm
squares) on the A4 sheet `arlayout board` prints it on, 2.4 m in front of it:
the board the CLI's defaults expect, and a sheet a run measures the squares
from.
"""

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=21)
    ap.add_argument("--out", default=str(Path(__file__).with_name("room.jpg")))
    args = ap.parse_args()

    import numpy as np

    from calibration.board import DEFAULT_BOARD, DEFAULT_SQUARE, parse_board, parse_length
    from pipeline.imageio import encode_image, write_bytes_atomic
    from models.synthroom import random_camera, random_room_spec, render_room

    rng = np.random.default_rng(args.seed)
    board = (*parse_board(DEFAULT_BOARD), parse_length(DEFAULT_SQUARE))
    spec = random_room_spec(rng, board=board, shape="rect", size_m=(4.5, 6.5), paper="a4")
    cam = random_camera(rng, (1280, 960), room=spec, hfov_deg=(70, 70), pitch_down_deg=(25, 25), height_m=(1.6, 1.6), board_distance_m=(2.4, 2.4))
    shot = render_room(spec, cam)
    out = Path(args.out)
    write_bytes_atomic(out, encode_image(shot.image, out.suffix or ".jpg", jpeg_quality=92))
    print(f"wrote {out} ({shot.image.shape[1]}x{shot.image.shape[0]}, camera {cam.height_m:.2f} m high, fx {cam.K[0, 0]:.1f} px)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
