"""Synthetic training data for the floor model, rendered with :mod:`models.synthroom`.

Each sample is drawn from its own seed: a room (rectangular, L-shaped or
irregular, :func:`~models.synthroom.random_room_spec`) widened by
:func:`~models.synthroom.randomize_room_spec` (photo textures, glossy
floors, windows, clutter, sometimes no board), seen by a camera 0.9 to
1.9 m high, pitched 0 to 60 degrees down, rolled up to 10 degrees, with a
40 to 90 degree field of view: 80 % aimed so that the board is in view, 20 %
anywhere in the room. Training seeds are ``TRAIN_SEED_BASE + i``, held-out
seeds ``HELDOUT_SEED_BASE + i``: the two never meet, so materials, rooms and
cameras of the held-out set are draws the model never saw.

``python -m models.training.data --n 100 --heldout --out /tmp/heldout.npz``
writes a compressed cache (``images`` (N, H, W, 3) uint8, ``masks`` (N, H, W)
bool, ``seeds`` (N,) int64).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from models.synthroom import (
    SynthError,
    random_camera,
    random_room_camera,
    random_room_spec,
    randomize_room_spec,
    render_room,
)
from models.training.augment import augment

__all__ = [
    "TRAIN_SEED_BASE",
    "HELDOUT_SEED_BASE",
    "RECIPES",
    "RECIPE_SEED_BASE",
    "render_sample",
    "render_sample_photo",
    "render_set",
    "load_or_render",
    "heldout_photos",
    "truth_priors",
]

TRAIN_SEED_BASE = 1_000_000
HELDOUT_SEED_BASE = 9_000_000
RECIPES = {
    "v1": {},
    "v2": {"p_tiled_wall": 0.3, "p_photo_wall": 0.3, "max_clutter": 10},
    "v3": {"p_tiled_wall": 0.3, "p_photo_wall": 0.3, "max_clutter": 10, "p_mirror_floor": 0.4, "p_pale_floor": 0.35,
           "p_dark_wall": 0.15},
}
"""Data recipes: keyword arguments of :func:`~models.synthroom.randomize_room_spec` on top of its defaults.
``v1`` made the shipped model's first two stages and the held-out set; ``v2`` adds tiled walls (bathrooms,
kitchens), more photo-textured walls and up to ten clutter objects; ``v3`` is ``v2`` with polished floors that
mirror the room and its ceiling lights (40 %), pale floors (35 %) and dark walls (15 %)."""
RECIPE_SEED_BASE = {"v1": TRAIN_SEED_BASE, "v2": 1_100_000, "v3": 1_200_000}
"""First training seed of each recipe (the ranges never meet each other or the held-out seeds)."""
SHAPES = ("rect", "rect", "L", "irregular")


def render_sample_photo(seed: int, size_wh=(256, 192), *, ssaa: int = 2, recipe: str = "v1"):
    """The :class:`~models.synthroom.SynthPhoto` of sample ``seed`` (no degradation): see :func:`render_sample`."""
    if recipe not in RECIPES:
        raise ValueError(f"unknown data recipe {recipe!r}; known: {sorted(RECIPES)}")
    for attempt in range(20):
        rng = np.random.default_rng([seed, attempt])
        try:
            spec = random_room_spec(rng, shape=SHAPES[int(rng.integers(len(SHAPES)))])
            spec = randomize_room_spec(rng, spec, **RECIPES[recipe])
            if rng.random() < 0.8:
                cam = random_camera(rng, size_wh, room=spec, hfov_deg=(40, 90), height_m=(0.9, 1.9),
                                    pitch_down_deg=(5, 60), roll_deg=(-10, 10), board_distance_m=(1.0, 5.0),
                                    border_frac=0.0, min_square_px=0.0, max_tries=500)
            else:
                cam = random_room_camera(rng, size_wh, spec)
            return render_room(spec, cam, ssaa=ssaa)
        except SynthError:
            continue
    raise SynthError(f"no renderable room for seed {seed} in 20 attempts")


def render_sample(seed: int, size_wh=(256, 192), *, degrade: bool = False, recipe: str = "v1"):
    """One randomised render and its exact floor mask.

    Parameters
    ----------
    seed : int
    size_wh : (int, int)
    degrade : bool
        Apply :func:`~models.training.augment.augment` (without mirroring),
        seeded by ``seed``: used for held-out sets, whose photos should carry
        the same camera effects as the training inputs.
    recipe : str
        Key of :data:`RECIPES`.

    Returns
    -------
    image : ndarray of shape (H, W, 3), uint8
    mask : ndarray of shape (H, W), bool
    """
    photo = render_sample_photo(seed, size_wh, recipe=recipe)
    img, mask = photo.image, photo.floor_mask
    if degrade:
        img, mask = augment(img, mask, np.random.default_rng([seed, 77]), flip=False)
    return img, mask


def render_set(seeds, size_wh=(256, 192), *, degrade=False, progress=None, recipe="v1"):
    """Render many samples; returns ``images`` (N, H, W, 3) uint8 and ``masks`` (N, H, W) bool."""
    w, h = size_wh
    images = np.zeros((len(seeds), h, w, 3), np.uint8)
    masks = np.zeros((len(seeds), h, w), bool)
    t0 = time.perf_counter()
    for i, s in enumerate(seeds):
        images[i], masks[i] = render_sample(int(s), size_wh, degrade=degrade, recipe=recipe)
        if progress is not None and (i + 1) % 100 == 0:
            progress(f"rendered {i + 1}/{len(seeds)} in {time.perf_counter() - t0:.0f} s")
    return images, masks


def load_or_render(path, seeds, size_wh=(256, 192), *, degrade=False, progress=None, recipe="v1"):
    """Load a cache written for exactly these seeds, size and recipe, or render it and write it (compressed npz)."""
    path = Path(path)
    seeds = np.asarray(seeds, np.int64)
    if path.exists():
        with np.load(path) as z:
            if np.array_equal(z["seeds"], seeds) and tuple(z["images"].shape[1:3]) == (size_wh[1], size_wh[0]) \
                    and bool(z["degraded"]) == bool(degrade) \
                    and (str(z["recipe"]) if "recipe" in z.files else "v1") == recipe:
                return z["images"], z["masks"]
    images, masks = render_set(seeds, size_wh, degrade=degrade, progress=progress, recipe=recipe)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez_compressed(tmp, images=images, masks=masks, seeds=seeds, degraded=np.array(bool(degrade)),
                        recipe=np.array(recipe))
    tmp.replace(path)
    return images, masks


BOARD_SEEN_MIN_FLOOR = 0.9
"""A board's prior counts only where at least this share of its projected outline (in the frame) is visible floor."""


def truth_priors(photo):
    """Priors from a synthetic photo's true camera and board (what calibration would give).

    The board (with its margin) is sure floor only where the photo shows it:
    when a wall or clutter hides it (less than :data:`BOARD_SEEN_MIN_FLOOR`
    of its projected outline, inside the frame, is visible floor), no
    detector could find it, so it gives no sure-floor polygon; the horizon
    stays (as for the renders without a board).
    """
    from models.grabcut import _fill_polys
    from models.segment import Priors
    from pipeline.floor_priors import horizon_line

    sure = []
    if photo.spec.board_visible:
        cols, rows, s = photo.spec.board
        m = 0.9 * s + s
        ring = np.array([[-m, -m], [(cols - 1) * s + m, -m], [(cols - 1) * s + m, (rows - 1) * s + m],
                         [-m, (rows - 1) * s + m]])
        dense = np.concatenate([np.linspace(ring[i], ring[(i + 1) % 4], 16, endpoint=False) for i in range(4)])
        uv = photo.camera.project(np.c_[dense, np.zeros(len(dense))])
        if np.all(np.isfinite(uv)):
            seen = photo.floor_mask[_fill_polys(photo.floor_mask.shape, [uv]) > 0]
            if seen.size and float(seen.mean()) >= BOARD_SEEN_MIN_FLOOR:
                sure.append(uv)
    return Priors(sure_floor_px=tuple(sure), horizon=tuple(float(v) for v in horizon_line(photo.camera)),
                  floor_side_sign=-1)


def heldout_photos(n, size_wh, start=0):
    """``n`` held-out photos: a list of (degraded image (H, W, 3) uint8, SynthPhoto), seeds ``HELDOUT_SEED_BASE + start + i``."""
    out = []
    for i in range(start, start + n):
        seed = HELDOUT_SEED_BASE + i
        photo = render_sample_photo(seed, size_wh)
        img, _ = augment(photo.image, photo.floor_mask, np.random.default_rng([seed, 77]), flip=False)
        out.append((img, photo))
    return out


def main(argv=None) -> int:
    """``python -m models.training.data``: render a cache of training or held-out samples."""
    ap = argparse.ArgumentParser(prog="python -m models.training.data", description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, required=True, help="number of samples")
    ap.add_argument("--start", type=int, default=0, help="first sample index")
    ap.add_argument("--heldout", action="store_true", help="held-out seeds (and degraded photos)")
    ap.add_argument("--size", default="256x192", help="WxH")
    ap.add_argument("--recipe", default="v1", choices=sorted(RECIPES), help="data recipe (training seeds only)")
    ap.add_argument("--out", required=True, help="output .npz")
    a = ap.parse_args(argv)
    w, h = (int(v) for v in a.size.split("x"))
    if a.heldout and a.recipe != "v1":
        print("error: the held-out set is made with recipe v1 only", file=sys.stderr)
        return 2
    base = HELDOUT_SEED_BASE if a.heldout else RECIPE_SEED_BASE[a.recipe]
    seeds = base + a.start + np.arange(a.n)
    t0 = time.perf_counter()
    images, masks = load_or_render(a.out, seeds, (w, h), degrade=a.heldout, recipe=a.recipe,
                                   progress=lambda m: print(m, file=sys.stderr, flush=True))
    print(f"{a.out}: {len(images)} samples, floor fraction {masks.mean():.3f}, {time.perf_counter() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
