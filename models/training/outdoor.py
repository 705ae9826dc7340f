"""Synthetic outdoor scenes: pictures with ground but no floor, for the floor model's negatives.

A model that has only seen rooms takes any textured ground plane for floor: a
lawn, a road, a square. These scenes teach it the difference. Each is seen by
a pinhole camera 1.1 to 2.0 m above flat ground, pitched 25 degrees up to 35
down, rolled up to 10 degrees, with a 40 to 90 degree field of view, redrawn
until the sky takes at least :data:`MIN_SKY_SHARE` of the frame, and holds:

- a sky (clear, overcast or at sunset, with clouds) above the horizon;
- ground made of strips (asphalt with lane markings, paving slabs, grass,
  gravel, dirt; procedural or cut from scikit-image's ``grass`` and ``gravel``
  photographs) at a random angle to the view;
- buildings: boxes with brick, stone, plaster, wooden or concrete facades,
  windows and doors, sometimes a pitched roof;
- trees, hedges, low garden walls, poles and car-like boxes;
- sunlight on each face, and haze that grows with distance.

Every plane is drawn with its exact perspective (the plane's homography,
painter's order from far to near) at twice the output size and then
averaged down. Nothing here is floor: the label of every pixel is 0.

>>> img = outdoor_scene(np.random.default_rng(0), (64, 48))
>>> img.shape, img.dtype
((48, 64, 3), dtype('uint8'))
"""

from __future__ import annotations

import math
import time
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np

__all__ = ["outdoor_scene", "outdoor_set", "load_or_draw_outdoor", "outdoor_photo_with_board", "OUTDOOR_SEED"]

OUTDOOR_SEED = 7_000_000
"""Seed of the training set of outdoor scenes (scene ``i`` is ``default_rng([OUTDOOR_SEED, i])``)."""

_SKIES = {  # (zenith, horizon) linear-ish RGB in [0, 1]
    "clear": ((0.18, 0.38, 0.80), (0.70, 0.82, 0.95)),
    "hazy": ((0.40, 0.55, 0.80), (0.85, 0.88, 0.92)),
    "overcast": ((0.62, 0.65, 0.70), (0.82, 0.83, 0.85)),
    "sunset": ((0.25, 0.30, 0.55), (0.98, 0.62, 0.35)),
    "dusk": ((0.10, 0.12, 0.30), (0.75, 0.45, 0.45)),
}
_GROUND = {  # base colours per ground kind
    "asphalt": ((0.22, 0.22, 0.23), (0.42, 0.42, 0.43)),
    "paving": ((0.50, 0.48, 0.45), (0.75, 0.73, 0.70)),
    "grass": ((0.18, 0.35, 0.10), (0.45, 0.60, 0.25)),
    "gravel": ((0.45, 0.42, 0.38), (0.70, 0.66, 0.60)),
    "dirt": ((0.35, 0.27, 0.18), (0.60, 0.50, 0.36)),
    "sand": ((0.70, 0.62, 0.45), (0.88, 0.80, 0.62)),
}
MIN_SKY_SHARE = 0.125
"""Share of the picture above the horizon (before buildings and trees hide some of it) that every scene keeps:
ground seen from close by with nothing around it (paving slabs, asphalt) cannot be told from a floor."""
_FACADES = ("brick", "brick_photo", "stone", "plaster", "siding", "concrete")


def _u(rng, lo, hi):
    return float(rng.uniform(lo, hi))


def _mix(rng, pair):
    lo, hi = (np.asarray(p, np.float32) for p in pair)
    return lo + (hi - lo) * np.float32(rng.random())


def _periodic_noise(rng, n=64, blur=1.5):
    """A smooth random field on an ``n x n`` torus, about zero mean and unit spread, float32."""
    g = rng.standard_normal((n, n)).astype(np.float32)
    g = cv2.GaussianBlur(np.tile(g, (3, 3)), (0, 0), blur)[n:2 * n, n:2 * n]
    return (g - g.mean()) / max(float(g.std()), 1e-6)


def _sample(tex, x, y):
    """``tex`` (h, w[, c]) sampled at texel coordinates (x, y), wrapping around (bilinear)."""
    return cv2.remap(tex, np.ascontiguousarray(x, np.float32), np.ascontiguousarray(y, np.float32),
                     cv2.INTER_LINEAR, borderMode=cv2.BORDER_WRAP)


def _multi_noise(rng, X, Y, scales_m, weights):
    """Sum of periodic noise fields sampled at world coordinates (metres) with the given cell sizes."""
    out = np.zeros(X.shape, np.float32)
    for s, w in zip(scales_m, weights):
        tex = _periodic_noise(rng)
        out += np.float32(w) * _sample(tex, X / s, Y / s)
    return out


@lru_cache(maxsize=None)
def _photo(name):
    import skimage.data

    img = np.asarray(getattr(skimage.data, name)()).astype(np.float32) / 255.0
    if img.ndim == 2:
        img = np.repeat(img[..., None], 3, axis=2)
    return img[..., :3] / max(float(img.mean()), 1e-3)


class _View:
    """A pinhole camera over flat ground: world x right, y ahead, z up; the camera at (0, 0, height)."""

    def __init__(self, rng, size_wh):
        w, h = size_wh
        self.w, self.h = w, h
        hfov = math.radians(_u(rng, 40, 90))
        f = (w / 2) / math.tan(hfov / 2)
        self.K = np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1.0]])
        pitch = math.radians(_u(rng, -25, 35))  # positive looks down
        roll = math.radians(_u(rng, -10, 10))
        fwd = np.array([0.0, math.cos(pitch), -math.sin(pitch)])
        x = np.cross(fwd, [0.0, 0.0, 1.0])
        x /= np.linalg.norm(x)
        y = np.cross(fwd, x)
        c, s = math.cos(roll), math.sin(roll)
        x, y = c * x + s * y, -s * x + c * y
        self.R = np.stack([x, y, fwd])  # rows: camera axes in world coordinates
        self.C = np.array([0.0, 0.0, _u(rng, 1.1, 2.0)])
        self.f = f
        u, v = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
        rays = np.stack([u, v, np.ones_like(u)], -1) @ np.linalg.inv(self.K).T @ self.R
        self.d = (rays / np.linalg.norm(rays, axis=-1, keepdims=True)).astype(np.float32)

    def project(self, P):
        """Pixel coordinates and depth of world points (n, 3)."""
        q = (np.asarray(P, float) - self.C) @ self.R.T
        return q[:, :2] / q[:, 2:3] * [self.K[0, 0], self.K[1, 1]] + self.K[:2, 2], q[:, 2]

    def plane_to_image(self, origin, a, b):
        """Homography from plane coordinates (s, t) (metres along unit axes ``a``, ``b`` from ``origin``) to pixels."""
        return self.K @ self.R @ np.column_stack([a, b, np.asarray(origin, float) - self.C])


def _sky(rng, view):
    kind = str(rng.choice(list(_SKIES), p=[0.4, 0.15, 0.25, 0.12, 0.08]))
    zen, hor = (np.asarray(c, np.float32) * np.float32(_u(rng, 0.85, 1.1)) for c in _SKIES[kind])
    dz = np.clip(view.d[..., 2], 0, 1)
    t = np.sqrt(dz)[..., None]
    sky = hor + (zen - hor) * t
    cover = {"overcast": 0.9, "clear": _u(rng, 0.0, 0.5)}.get(kind, _u(rng, 0.1, 0.7))
    if cover > 0.02:
        k = np.maximum(view.d[..., 2], 0.02)
        cx, cy = view.d[..., 0] / k, view.d[..., 1] / k  # a cloud layer over the camera
        sc = _u(rng, 0.6, 2.5)
        n = _sample(_periodic_noise(rng, 64, 2.0), cx * 8 / sc, cy * 8 / sc) + 0.5 * _sample(
            _periodic_noise(rng, 64, 1.0), cx * 24 / sc, cy * 24 / sc)
        a = np.clip((n - (1.5 - 2.5 * cover)) * 0.8, 0, 1)[..., None]
        cloud = np.float32(_u(rng, 0.75, 1.0)) * (hor * 0.3 + 0.7)
        sky = sky * (1 - a) + cloud * a
    return sky.astype(np.float32), hor


def _ground_layer(rng, kind, X, Y, foot):
    """Colour (h, w, 3) of one ground kind at world (X, Y), ``foot`` the pixel footprint in metres (for LOD)."""
    base = _mix(rng, _GROUND[kind])
    if kind in ("grass", "gravel") and rng.random() < 0.5:
        tex = _photo(kind)
        ppm = _u(rng, 150, 500) if kind == "grass" else _u(rng, 200, 700)
        val = _sample(tex, X * ppm, Y * ppm)
        grey = val.mean(axis=2, keepdims=True)
        val = grey + (val - grey) * np.float32(_u(rng, 0.0, 0.6))
        detail, feat = val - 1.0, 1.0 / ppm
        col = base * (1 + np.float32(_u(rng, 0.5, 1.0)) * detail)
    else:
        if kind == "grass":
            n = _multi_noise(rng, X, Y, (0.02, 0.3, 3.0), (0.25, 0.15, 0.12))
            feat = 0.02
        elif kind == "asphalt":
            n = _multi_noise(rng, X, Y, (0.01, 0.5, 4.0), (0.12, 0.05, 0.08))
            feat = 0.01
        elif kind == "paving":
            s = _u(rng, 0.3, 0.8)
            ry = 1 if rng.random() < 0.5 else 2  # square slabs or slabs twice as long as wide
            ix, iy = np.floor(X / s), np.floor(Y * ry / s)
            tint = np.sin(ix * 12.9898 + iy * 78.233) * 43758.5453
            tint = (tint - np.floor(tint) - 0.5) * 0.15
            joint = (np.mod(X, s) < 0.015) | (np.mod(Y * ry, s) < 0.015)
            n = tint.astype(np.float32) + _multi_noise(rng, X, Y, (0.02, 2.0), (0.05, 0.06)) - 0.35 * joint
            feat = 0.015
        else:
            n = _multi_noise(rng, X, Y, (0.015, 0.2, 2.0), (0.2, 0.12, 0.1))
            feat = 0.015
        col = base * (1 + n[..., None])
    lod = np.clip(foot / (4 * feat) - 0.25, 0, 1)[..., None]  # far away the texture averages out
    return (col * (1 - lod) + base * lod).astype(np.float32)


def _ground(rng, view, sun_gain):
    d = view.d
    down = d[..., 2] < -1e-4
    t = np.where(down, view.C[2] / np.maximum(-d[..., 2], 1e-4), 1e4)
    t = np.minimum(t, 1e4)
    X, Y = t * d[..., 0], t * d[..., 1]
    foot = t / view.f / np.maximum(-d[..., 2], 0.02)  # a pixel's length on the ground, metres
    ang = math.radians(_u(rng, -40, 40))
    lat = X * math.cos(ang) - Y * math.sin(ang)  # across the strips
    along = X * math.sin(ang) + Y * math.cos(ang)
    layout = str(rng.choice(["road", "lawn", "plaza", "field", "road"]))
    if layout == "lawn":
        strips = [("grass", 1e9)]
    elif layout == "plaza":
        strips = [(str(rng.choice(["paving", "gravel", "paving", "asphalt"])), 1e9)]
    elif layout == "field":
        strips = [(str(rng.choice(["dirt", "sand", "grass", "gravel"])), 1e9)]
    else:
        rw = _u(rng, 5, 14)
        side = [("paving", _u(rng, 1.5, 4)), ("grass", _u(rng, 1, 6))]
        strips = [("asphalt", rw)] + side
    off = _u(rng, -6, 6)
    kinds = {k for k, _ in strips}
    layers = {k: _ground_layer(rng, k, X, Y, foot) for k in kinds}
    col = layers[strips[0][0]].copy()
    if len(strips) > 1:
        rw = strips[0][1]
        a = np.abs(lat - off)
        edge = rw / 2
        for k, wdt in strips[1:]:
            sel = (a >= edge)[..., None]
            col = np.where(sel, layers[k], col)
            edge += wdt
        # markings on the road: centre line and edge lines, sometimes dashed, white, yellow or red
        mcol = np.asarray([(0.9, 0.9, 0.88), (0.85, 0.7, 0.15), (0.7, 0.12, 0.1)][int(rng.integers(3))], np.float32)
        lines = [0.0, rw / 2 - 0.3, -(rw / 2 - 0.3)]
        if rng.random() < 0.4:
            lines += [rw / 2 - 0.5, -(rw / 2 - 0.5)]
        lw = _u(rng, 0.08, 0.18)
        dash = _u(rng, 2, 6)
        paint = np.zeros(X.shape, bool)
        for i, l in enumerate(lines):
            m = np.abs(lat - off - l) < lw / 2
            if i == 0 and rng.random() < 0.6:
                m &= np.mod(along, 2 * dash) < dash
            paint |= m
        fade = np.clip(1.5 - foot / lw, 0, 1)[..., None]
        col = np.where(paint[..., None], col * (1 - 0.85 * fade) + mcol * 0.85 * fade, col)
    col = col * np.float32(sun_gain)
    return col, down, t


def _facade_texture(rng, kind, w_m, h_m, ppm, windows=True):
    tw, th = max(8, int(w_m * ppm)), max(8, int(h_m * ppm))
    xs = (np.arange(tw, dtype=np.float32) + 0.5)[None, :] / ppm
    ys = (np.arange(th, dtype=np.float32) + 0.5)[:, None] / ppm  # from the top
    X, Y = np.broadcast_to(xs, (th, tw)), np.broadcast_to(ys, (th, tw))
    if kind in ("brick", "brick_photo"):
        base = _mix(rng, ((0.45, 0.22, 0.15), (0.75, 0.45, 0.32)))
        if kind == "brick_photo":
            tex = _photo("brick")
            s = _u(rng, 60, 160)
            col = base * (0.4 + 0.6 * _sample(tex, X * s, Y * s))
        else:
            bh, bw = 0.075, 0.23
            row = np.floor(Y / bh)
            xo = X + np.mod(row, 2) * bw / 2
            tint = np.sin(np.floor(xo / bw) * 12.9898 + row * 78.233) * 43758.5453
            tint = (tint - np.floor(tint) - 0.5) * 0.3
            mortar = (np.mod(Y, bh) < 0.012) | (np.mod(xo, bw) < 0.012)
            col = base * (1 + tint[..., None]).astype(np.float32)
            col = np.where(mortar[..., None], np.float32(_u(rng, 0.6, 0.85)), col)
    elif kind == "stone":
        base = _mix(rng, ((0.45, 0.42, 0.36), (0.78, 0.70, 0.55)))
        tex = _photo("gravel")
        s = _u(rng, 40, 120)
        g = _sample(tex, X * s, Y * s).mean(axis=2, keepdims=True)
        col = base * (0.5 + 0.5 * g)
    elif kind == "siding":
        base = _mix(rng, ((0.35, 0.3, 0.25), (0.95, 0.95, 0.92)))
        b = _u(rng, 0.12, 0.25)
        col = base * (1 - 0.25 * (np.mod(Y, b) / b) ** 4)[..., None]
    else:  # plaster, concrete
        base = _mix(rng, ((0.55, 0.52, 0.48), (0.97, 0.94, 0.88)))
        col = base * (1 + _multi_noise(rng, X, Y, (0.05, 1.0), (0.04, 0.05))[..., None])
    col = np.broadcast_to(col, (th, tw, 3)).astype(np.float32).copy()
    if windows and h_m > 2.2:
        glass = _mix(rng, ((0.05, 0.07, 0.1), (0.35, 0.42, 0.5)))
        frame = np.float32(_u(rng, 0.1, 0.95))
        fh = _u(rng, 2.6, 3.5)
        ww, wh = _u(rng, 0.6, 2.0), _u(rng, 0.8, 1.8)
        pitch = ww + _u(rng, 0.6, 2.5)
        x0 = _u(rng, 0, pitch)
        cell_x, cell_y = np.mod(X - x0, pitch), np.mod(Y - _u(rng, 0.6, 1.2), fh)
        in_w = (cell_x < ww) & (cell_y < wh) & (Y < h_m - 0.6)
        border = in_w & ((cell_x < 0.06) | (cell_x > ww - 0.06) | (cell_y < 0.06) | (cell_y > wh - 0.06))
        col[in_w] = glass * (1 + 0.3 * np.float32(rng.random()))
        col[border] = frame
        if rng.random() < 0.6:  # a door
            dx = _u(rng, 0.5, max(0.6, w_m - 1.5))
            door = (X > dx) & (X < dx + 1.0) & (Y > h_m - 2.1)
            col[door] = _mix(rng, ((0.1, 0.08, 0.06), (0.6, 0.2, 0.15)))
    return col


def _draw_quad(canvas, view, corners, tex, ppm, shade, haze_col, vis_m, alpha=None):
    """Warp ``tex`` onto the planar quad ``corners`` (4, 3: top-left, top-right, bottom-right, bottom-left).

    ``alpha`` (the texture's shape, float32) cuts a sprite out of the quad (a tree); None covers all of it.
    Returns False (nothing drawn) when a corner is not in front of the camera.
    """
    _, z = view.project(corners)
    if np.any(z < 0.3):
        return False
    a = corners[1] - corners[0]
    b = corners[3] - corners[0]
    la, lb = np.linalg.norm(a), np.linalg.norm(b)
    H = view.plane_to_image(corners[0], a / la, b / lb) @ np.diag([1 / ppm, 1 / ppm, 1.0])
    h, w = canvas.shape[:2]
    dist = float(np.linalg.norm(corners.mean(0) - view.C))
    fog = np.float32(1 - math.exp(-dist / vis_m))
    col = tex * np.float32(shade) * (1 - fog) + haze_col * fog
    img = cv2.warpPerspective(col, H, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT)
    cover = np.ones(tex.shape[:2], np.float32) if alpha is None else alpha
    m = cv2.warpPerspective(cover, H, (w, h), flags=cv2.INTER_LINEAR)[..., None]
    canvas *= 1 - m
    canvas += img * m
    return True


def _upright_quad(view, base, width_m, height_m):
    """An upright quad standing on ``base``, facing the camera (its horizontal axis along the camera's x)."""
    a = view.R[0].copy()
    a[2] = 0
    a /= max(np.linalg.norm(a), 1e-6)
    up = np.array([0.0, 0.0, height_m])
    half = width_m / 2 * a
    return np.array([base - half + up, base + half + up, base + half, base - half])


def _box_faces(cx, cy, yaw, wd, dp, z0, z1):
    """The four vertical faces of a box (corner lists as for :func:`_draw_quad`) with their outward normals."""
    c, s = math.cos(yaw), math.sin(yaw)
    ex, ey = np.array([c, s, 0.0]), np.array([-s, c, 0.0])
    ctr = np.array([cx, cy, 0.0])
    pts = [ctr + sx * wd / 2 * ex + sy * dp / 2 * ey for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
    faces = []
    for i in range(4):
        p, q = pts[i], pts[(i + 1) % 4]
        n = np.cross(q - p, [0, 0, 1.0])
        n /= np.linalg.norm(n)
        n = -n if np.dot(n, (p + q) / 2 - ctr) < 0 else n
        quad = np.array([p + [0, 0, z1], q + [0, 0, z1], q + [0, 0, z0], p + [0, 0, z0]])
        faces.append((quad, n, float(np.linalg.norm(q - p))))
    return faces


def outdoor_scene(rng: np.random.Generator, size_wh=(256, 192), *, ssaa: int = 2) -> np.ndarray:
    """One synthetic outdoor picture with no floor in it, sRGB uint8 (H, W, 3); see the module's text.

    Parameters
    ----------
    rng : numpy Generator
    size_wh : (int, int)
        Output size.
    ssaa : int
        Drawn at this multiple of the size and averaged down.
    """
    W, H = int(size_wh[0]), int(size_wh[1])
    if W < 8 or H < 8 or ssaa < 1:
        raise ValueError(f"outdoor_scene needs a size of at least 8x8 and ssaa >= 1, got {size_wh} and {ssaa}")
    for _ in range(50):  # the sky shows on at least an eighth of the picture: outdoors, not a floor seen close
        view = _View(rng, (W * ssaa, H * ssaa))
        if float((view.d[..., 2] > 0).mean()) >= MIN_SKY_SHARE:
            break
    sun_el = math.radians(_u(rng, 8, 70))
    sun_az = _u(rng, 0, 2 * math.pi)
    sun = np.array([math.cos(sun_el) * math.cos(sun_az), math.cos(sun_el) * math.sin(sun_az), math.sin(sun_el)])
    amb = _u(rng, 0.35, 0.6)
    sky, haze = _sky(rng, view)
    vis = _u(rng, 150, 3000)
    ground, down, t = _ground(rng, view, amb + (1 - amb) * sun[2])
    fog = (1 - np.exp(-t / vis))[..., None].astype(np.float32)
    ground = ground * (1 - fog) + haze * fog
    canvas = np.where(down[..., None], ground, sky).astype(np.float32)

    objects = _scene_objects(rng)
    for _, kind, p in objects:
        if kind in ("building", "wall", "car"):
            _draw_box_object(canvas, view, rng, kind, p, sun, amb, haze, vis)
        elif kind == "pole":
            cx, cy = p
            ht = _u(rng, 3, 9)
            quad = _upright_quad(view, np.array([cx, cy, 0.0]), _u(rng, 0.08, 0.3), ht)
            tex = np.broadcast_to(_mix(rng, ((0.1, 0.1, 0.1), (0.6, 0.6, 0.6))), (32, 4, 3)).astype(np.float32)
            _draw_quad(canvas, view, quad, tex, 32 / ht, 1.0, haze, vis)
        else:  # a tree: a billboard facing the camera
            cx, cy = p
            ht = _u(rng, 1.0, 14.0)
            crown = ht * _u(rng, 0.4, 0.9)
            ppm = 96 / ht
            tw, th = int(crown * ppm) + 2, 97
            yy, xx = np.mgrid[0:th, 0:tw].astype(np.float32)
            trunk_h = ht - crown * _u(rng, 0.8, 1.1) if ht > 3 else 0.0
            cyc = (ht - crown / 2) * ppm
            r = np.hypot((xx - tw / 2) / (tw / 2), (th - yy - cyc) / (crown * ppm / 2))
            g = _sample(_periodic_noise(rng, 32, 0.7), xx * 0.25, yy * 0.25)
            leaf = r + 0.25 * g < 1
            trunk = (np.abs(xx - tw / 2) < max(1, 0.04 * ht * ppm)) & (th - yy < trunk_h * ppm + 3)
            col = np.zeros((th, tw, 3), np.float32)
            lc = _mix(rng, ((0.06, 0.18, 0.04), (0.35, 0.5, 0.15)))
            col[:] = lc * (1 + 0.4 * g[..., None])
            col[trunk & ~leaf] = (0.25, 0.18, 0.12)
            quad = _upright_quad(view, np.array([cx, cy, 0.0]), tw / ppm, th / ppm)
            _draw_quad(canvas, view, quad, col, ppm, amb + (1 - amb) * 0.7, haze, vis,
                       alpha=(leaf | trunk).astype(np.float32))
    out = cv2.resize(canvas, (W, H), interpolation=cv2.INTER_AREA) if ssaa > 1 else canvas
    return (np.clip(out, 0, 1) ** (1 / 1.8) * 255 + 0.5).astype(np.uint8)



def _scene_objects(rng) -> list:
    """The scene's buildings, trees, walls, cars and poles, ``(distance, kind, params)``, farthest first."""
    objects = []  # (distance, draw function)
    for _ in range(int(rng.integers(0, 7))):  # buildings
        cy = _u(rng, 10, 90)
        cx = _u(rng, -1.2, 1.2) * cy
        wd, dp, ht = _u(rng, 6, 30), _u(rng, 6, 16), _u(rng, 3.5, 25)
        objects.append((math.hypot(cx, cy), "building", (cx, cy, _u(rng, -0.6, 0.6), wd, dp, ht)))
    for _ in range(int(rng.integers(0, 9))):  # trees and bushes
        cy = _u(rng, 3, 60)
        objects.append((math.hypot(0, cy), "tree", (_u(rng, -1.0, 1.0) * cy, cy)))
    for _ in range(int(rng.integers(0, 3))):  # low walls and hedges
        cy = _u(rng, 3, 30)
        objects.append((cy, "wall", (_u(rng, -0.8, 0.8) * cy, cy, _u(rng, -0.8, 0.8))))
    for _ in range(int(rng.integers(0, 4))):  # cars and poles
        cy = _u(rng, 4, 40)
        objects.append((cy, str(rng.choice(["car", "pole"])), (_u(rng, -0.6, 0.6) * cy, cy)))
    objects.sort(key=lambda o: -o[0])
    return objects


def _draw_box_object(canvas, view, rng, kind, p, sun, amb, haze, vis):
    """Draw a building (with a pitched roof, half the time), a low wall or hedge, or a car: a lit, textured box."""
    if kind == "building":
        cx, cy, yaw, wd, dp, ht = p
        fk = str(rng.choice(_FACADES))
        ppm, windows, z0 = 16.0, True, 0.0
    elif kind == "wall":
        cx, cy, yaw = p
        wd, dp, ht = _u(rng, 3, 25), _u(rng, 0.3, 1.2), _u(rng, 0.5, 1.8)
        fk = str(rng.choice(["stone", "brick", "hedge"]))
        ppm, windows, z0 = 60.0, False, 0.0
    else:
        cx, cy = p
        yaw = _u(rng, -0.4, 0.4) + (math.pi / 2 if rng.random() < 0.5 else 0)
        wd, dp, ht = 1.8, 4.3, _u(rng, 1.3, 1.6)
        fk, ppm, windows, z0 = "car", 40.0, False, 0.25
    for quad, n, length in _box_faces(cx, cy, yaw, wd, dp, z0, ht):
        if np.dot(n, view.C - quad.mean(0)) <= 0:
            continue
        shade = amb + (1 - amb) * max(0.0, float(np.dot(n, sun)))
        if fk == "hedge":
            leaf = _mix(rng, ((0.08, 0.2, 0.05), (0.3, 0.45, 0.15)))
            tw, th = int(length * ppm), int(ht * ppm)
            g = _sample(_periodic_noise(rng, 64, 0.8), *np.meshgrid(np.arange(tw) * 0.5, np.arange(th) * 0.5))
            tex = leaf * (1 + 0.35 * g[..., None])
        elif fk == "car":
            body = _mix(rng, ((0.05, 0.05, 0.05), (0.9, 0.9, 0.9))) * np.asarray(
                rng.uniform(0.4, 1.0, 3), np.float32)
            tex = np.empty((int(ht * ppm) + 1, int(length * ppm) + 1, 3), np.float32)
            tex[:] = body
            tex[: tex.shape[0] // 2, int(0.15 * tex.shape[1]):int(0.85 * tex.shape[1])] = (0.1, 0.12, 0.15)
        else:
            tex = _facade_texture(rng, fk, length, ht - z0, ppm, windows)
        _draw_quad(canvas, view, quad, tex, ppm, shade, haze, vis)
    if kind == "building" and rng.random() < 0.5:  # a pitched roof over the long side
        roof_c = _mix(rng, ((0.25, 0.12, 0.08), (0.6, 0.35, 0.25)))
        c, s = math.cos(yaw), math.sin(yaw)
        ex, ey = np.array([c, s, 0.0]), np.array([-s, c, 0.0])
        ctr = np.array([cx, cy, ht])
        rise = _u(rng, 1.5, 5.0)
        for sy in (-1, 1):
            e0 = ctr + sy * dp / 2 * ey
            ridge = ctr + [0, 0, rise]
            quad = np.array([ridge - wd / 2 * ex, ridge + wd / 2 * ex, e0 + wd / 2 * ex, e0 - wd / 2 * ex])
            n = np.cross(quad[1] - quad[0], quad[3] - quad[0])
            n /= np.linalg.norm(n)
            n = n if n[2] > 0 else -n
            if np.dot(n, view.C - quad.mean(0)) <= 0:
                continue
            L = float(np.linalg.norm(quad[3] - quad[0]))
            tex = np.broadcast_to(roof_c, (int(L * 12) + 2, int(wd * 12) + 2, 3)).astype(np.float32)
            tex = tex * (1 - 0.3 * (np.mod(np.arange(tex.shape[0]), 4) == 0))[:, None, None]
            _draw_quad(canvas, view, quad, tex, 12.0,
                       amb + (1 - amb) * max(0.0, float(np.dot(n, sun))), haze, vis)


def outdoor_set(n: int, size_wh=(256, 192), *, seed: int = OUTDOOR_SEED, start: int = 0, progress=None) -> np.ndarray:
    """Scenes ``start .. start + n - 1`` (scene ``i`` drawn from ``default_rng([seed, i])``), uint8 (n, H, W, 3)."""
    w, h = size_wh
    out = np.empty((int(n), h, w, 3), np.uint8)
    t0 = time.perf_counter()
    for k in range(int(n)):
        out[k] = outdoor_scene(np.random.default_rng([seed, start + k]), size_wh)
        if progress is not None and (k + 1) % 250 == 0:
            progress(f"drew {k + 1}/{n} outdoor scenes in {time.perf_counter() - t0:.0f} s")
    return out


def load_or_draw_outdoor(path, n: int, size_wh=(256, 192), *, seed: int = OUTDOOR_SEED, progress=None) -> np.ndarray:
    """:func:`outdoor_set` of ``n`` scenes, loaded from the cache ``path`` when it holds exactly those.

    ``path`` None: drawn, no cache.
    """
    if path is not None and Path(path).exists():
        with np.load(path) as z:
            if int(z["seed"]) == seed and z["images"].shape == (n, size_wh[1], size_wh[0], 3):
                return z["images"]
    images = outdoor_set(n, size_wh, seed=seed, progress=progress)
    if path is not None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(path.name + ".tmp.npz")
        np.savez_compressed(tmp, images=images, seed=np.array(seed))
        tmp.replace(path)
    return images


def outdoor_photo_with_board(seed, size_wh=(960, 720), *, board=(9, 6, 0.08), distance_m: float = 2.2,
                             margin_squares: float = 1.0) -> np.ndarray:
    """An outdoor scene (:func:`outdoor_scene` of ``default_rng(seed)``, no supersampling) with a printed board
    lying flat on the ground ``distance_m`` ahead of the camera, sRGB uint8 (H, W, 3).

    ``board`` is ``(cols, rows, square_m)`` in inner corners, with a white margin of ``margin_squares``. The
    board is drawn with the scene's own camera (the plane's homography), over whatever is there: pick a seed
    whose camera looks down at open ground (``seed=[9, 15]`` does, 23 degrees down).
    """
    W, H = int(size_wh[0]), int(size_wh[1])
    img = outdoor_scene(np.random.default_rng(seed), (W, H), ssaa=1)
    rng = np.random.default_rng(seed)  # the same draws as outdoor_scene's: the same camera
    for _ in range(50):
        view = _View(rng, (W, H))
        if float((view.d[..., 2] > 0).mean()) >= MIN_SKY_SHARE:
            break
    cols, rows, sq = board
    ppm = 400.0
    w_m, h_m = (cols + 1 + 2 * margin_squares) * sq, (rows + 1 + 2 * margin_squares) * sq
    tex = np.full((int(round(h_m * ppm)), int(round(w_m * ppm)), 3), 235, np.uint8)
    for j in range(rows + 1):
        for i in range(cols + 1):
            if (i + j) % 2 == 0:
                x0, y0 = int(round((margin_squares + i) * sq * ppm)), int(round((margin_squares + j) * sq * ppm))
                tex[y0:int(round(y0 + sq * ppm)), x0:int(round(x0 + sq * ppm))] = 20
    # texture pixels -> ground metres (x right, y ahead) -> image pixels (pixel centres at integers)
    S = np.array([[1 / ppm, 0, -w_m / 2], [0, -1 / ppm, distance_m + h_m / 2], [0, 0, 1]])
    M = np.array([[1, 0, -0.5], [0, 1, -0.5], [0, 0, 1]]) @ view.plane_to_image(
        np.zeros(3), np.array([1.0, 0, 0]), np.array([0, 1.0, 0])) @ S
    warp = cv2.warpPerspective(tex, M, (W, H), flags=cv2.INTER_LINEAR)
    inside = cv2.warpPerspective(np.full(tex.shape[:2], 255, np.uint8), M, (W, H)) > 128
    img[inside] = warp[inside]
    return img
