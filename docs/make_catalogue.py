"""Render every catalogue class with arlayout's own renderer into one contact sheet: ``docs/catalogue.png``.

    python docs/make_catalogue.py [--out docs/catalogue.png] [--cell 200x170] [--cols 6]

Each piece stands at its catalogue size and colour on a grey floor, seen
from in front and to the right, with its shadow and contact shadow, the
camera framed on its bounding sphere.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import cv2
import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline.meshes import KNOWN_CLASSES, furniture_mesh, furniture_parts  # noqa: E402
from pipeline.render import Lighting, RenderObject, render_objects  # noqa: E402
from pipeline.scene import Camera  # noqa: E402

FLOOR_SRGB = 0.62
EXTRA = [("tv_stand", (1.6, 0.42, 1.15), "tv stand, 1.15 m: with its TV")]
"""Pieces shown again at another size: (class, size_m, label)."""


def _look_at(eye, target) -> np.ndarray:
    eye = np.asarray(eye, float)
    f = np.asarray(target, float) - eye
    f /= np.linalg.norm(f)
    x = np.cross(f, [0, 0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(f, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, f])
    T[:3, 3] = -T[:3, :3] @ eye
    return T


def _catalogue() -> dict:
    cat = yaml.safe_load((ROOT / "pipeline" / "catalogue.yaml").read_text())
    out = {}
    for cls in KNOWN_CLASSES:
        e = cat.get(cls) or {}
        size = e.get("size")
        color = e.get("color")
        if size is None:  # aliases such as `table` and `lamp` have no entry of their own
            continue
        rgb = tuple(int(color[i:i + 2], 16) / 255 for i in (1, 3, 5)) if color else None
        out[cls] = (tuple(size), rgb)
    return out


def render_cell(cls: str, size, rgb, cell_wh, ssaa: int = 2, label: str | None = None) -> np.ndarray:
    """One class on a floor, (h, w, 3) uint8 RGB."""
    w, h = cell_wh
    sz = np.asarray(size, float)
    radius = 0.5 * np.linalg.norm(sz)
    target = np.array([0.0, 0.0, 0.45 * sz[2]])
    direction = np.array([0.55, 1.0, 0.55])
    direction /= np.linalg.norm(direction)
    f = 1.1 * w
    dist = radius * 1.1 / np.sin(np.arctan(0.5 * min(w, h) / f))
    eye = target + dist * direction
    K = np.array([[f, 0, w / 2], [0, f, h / 2 + 0.06 * h], [0, 0, 1]])
    cam = Camera(K, np.zeros(5), (w, h), _look_at(eye, target), "catalogue")
    obj = RenderObject(furniture_mesh(cls, size, rgb), np.eye(4), parts=furniture_parts(cls, size, rgb))
    light = Lighting(key_dir_floor=(-0.45, -0.35, -1.0), key_intensity=2.6, ambient=0.55)
    r = render_objects(cam, [obj], light=light, ssaa=ssaa)
    floor = np.full((h, w, 3), FLOOR_SRGB, np.float32) * (r.shadow * r.contact)[..., None]
    img = r.color * r.alpha[..., None] + floor * (1 - r.alpha[..., None])
    out = np.clip(img * 255 + 0.5, 0, 255).astype(np.uint8)
    cv2.putText(out, label or cls.replace("_", " "), (6, h - 8), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (25, 25, 25), 1, cv2.LINE_AA)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "docs" / "catalogue.png"))
    ap.add_argument("--cell", default="200x170")
    ap.add_argument("--cols", type=int, default=6)
    ap.add_argument("--only", nargs="*", default=None, help="render these classes only")
    args = ap.parse_args()
    cw, ch = (int(v) for v in args.cell.split("x"))
    items = _catalogue()
    if args.only:
        items = {k: v for k, v in items.items() if k in args.only}
    cells = [render_cell(cls, size, rgb, (cw, ch)) for cls, (size, rgb) in items.items()]
    cells += [render_cell(cls, size, items[cls][1], (cw, ch), label=label) for cls, size, label in EXTRA if cls in items]
    rows = -(-len(cells) // args.cols)
    sheet = np.full((rows * ch, args.cols * cw, 3), 255, np.uint8)
    for k, c in enumerate(cells):
        r, q = divmod(k, args.cols)
        sheet[r * ch:(r + 1) * ch, q * cw:(q + 1) * cw] = c
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    from PIL import Image

    Image.fromarray(sheet).quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE).save(
        args.out, optimize=True)
    print(f"{args.out}: {len(cells)} classes, {Path(args.out).stat().st_size // 1024} kB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
