"""Compositing rendered furniture into the photo.

Order of operations (all in the photo's sRGB values, which is exact for the
shadow ratio because pyrender's output gamma is a pure power law, so a ratio
of rendered values equals the linear ratio raised to 1/2.2):

1. Floor pixels (and only floor pixels) are darkened by the renderer's
   shadow-catcher ratio (``render.shadow``) and its soft contact shadow
   (``render.contact``), each blended by its strength.
2. The furniture colour is alpha-composited over the result:
   ``out = color * alpha + base * (1 - alpha)`` (``color`` is straight, not
   premultiplied).

3. With the photo's ``camera``, obstacles standing on the floor hide the
   furniture behind them (:func:`occluded_pixels`): each hole of the floor
   mask (a connected region of non-floor that does not reach the image
   border, so floor surrounds it: a box, a pillar) is taken to stand on the
   floor along its bottom boundary. In each image column the hole's distance
   is the floor's camera depth where it stands: the first floor pixel below
   its lowest pixel in that column, followed down the image of a vertical
   line, and the nearest of that within :data:`FOOT_SPREAD_PX` columns.
   Furniture pixels inside the hole whose rendered depth is greater keep the
   photo, furniture in front of the obstacle stays. Non-floor that reaches
   the border (walls, and an obstacle that touches the image edge or merges
   with a wall in the image) never hides furniture: in an empty room the
   furniture stands in front of the walls.

Pixels outside the floor mask where the furniture's alpha is 0 are returned
bit-for-bit unchanged, and so are the pixels an obstacle hides.
"""

from __future__ import annotations

import math

import cv2
import numba
import numpy as np

from pipeline.errors import ArlayoutError
from pipeline.render import RenderResult

__all__ = ["CompositeError", "composite", "composite_look", "floor_shading", "occluded_pixels", "occluded_by_standing"]


class CompositeError(ArlayoutError):
    """Inputs of :func:`composite` that do not fit together (sizes, dtypes, strengths)."""


def _check(photo_rgb, render: RenderResult, floor_mask) -> tuple[int, int]:
    photo = np.asarray(photo_rgb)
    if photo.ndim != 3 or photo.shape[2] != 3 or photo.dtype != np.uint8:
        raise CompositeError(f"`photo_rgb` must be a (H, W, 3) uint8 RGB image, got {photo.shape} {photo.dtype}")
    H, W = photo.shape[:2]
    for name in ("alpha", "shadow", "contact", "depth_m"):
        a = getattr(render, name)
        if a.shape != (H, W):
            raise CompositeError(
                f"render.{name} has shape {a.shape} but the photo is {W}x{H}; render with the photo's camera "
                "(camera.size_wh must equal the photo's size)"
            )
    if render.color.shape != (H, W, 3):
        raise CompositeError(f"render.color must have shape {(H, W, 3)}, got {render.color.shape}")
    m = np.asarray(floor_mask)
    if m.shape != (H, W) or m.dtype != bool:
        raise CompositeError(f"`floor_mask` must be a (H, W) = {(H, W)} bool array, got {m.shape} {m.dtype}")
    return H, W


def floor_shading(render: RenderResult, floor_mask: np.ndarray, *, shadow_strength: float = 1.0,
                  contact_strength: float = 1.0) -> np.ndarray:
    """Per-pixel multiplier for the photo: shadow and contact shadow on the floor, 1 elsewhere.

    Returns
    -------
    ndarray of shape (H, W) and dtype float32, values in [0, 1]
    """
    f = (1.0 - shadow_strength * (1.0 - render.shadow)) * (1.0 - contact_strength * (1.0 - render.contact))
    return np.where(floor_mask, np.clip(f, 0.0, 1.0), 1.0).astype(np.float32)


def composite(
    photo_rgb: np.ndarray,
    render: RenderResult,
    floor_mask: np.ndarray,
    *,
    camera=None,
    shadow_strength: float = 1.0,
    contact_strength: float = 1.0,
    standing_mask: np.ndarray | None = None,
) -> np.ndarray:
    """Composite a furniture render with its shadows into the photo, behind the obstacles on the floor.

    Parameters
    ----------
    photo_rgb : ndarray of shape (H, W, 3) and dtype uint8
        The photo (RGB).
    render : RenderResult
        From :func:`pipeline.render.render_objects` with the photo's camera.
    floor_mask : ndarray of shape (H, W) and dtype bool
        Floor pixels; shadows are applied there and nowhere else. Its holes
        are obstacles standing on the floor (see the module notes).
    camera : pipeline.scene.Camera or None
        The photo's camera (the render's). Given, the mask's holes hide the
        furniture behind them (:func:`occluded_pixels`); None draws the
        furniture over everything.
    shadow_strength, contact_strength : float
        0 (none) to 1 (as rendered) for the key-light shadow and the
        contact shadow.
    standing_mask : ndarray of shape (H, W) and dtype bool, optional
        Pixels of things the scene parser saw standing on the floor (a real
        table, a bed; :mod:`pipeline.room`): with ``camera``, they hide the
        furniture behind them even where they touch the image's side or top
        edge or a wall (:func:`occluded_by_standing`).

    Returns
    -------
    ndarray of shape (H, W, 3) and dtype uint8

    Raises
    ------
    CompositeError
        When sizes or dtypes do not match, or a strength is outside [0, 1].

    >>> from pipeline.render import RenderResult
    >>> z = np.zeros((2, 2), np.float32); o = np.ones((2, 2), np.float32)
    >>> r = RenderResult(np.ones((2, 2, 3), np.float32), z + [[1, 0], [0, 0]], z, o * 0.5, o)
    >>> composite(np.full((2, 2, 3), 200, np.uint8), r, np.array([[0, 0], [1, 0]], bool))[..., 0].tolist()
    [[255, 200], [100, 200]]
    """
    for name, v in (("shadow_strength", shadow_strength), ("contact_strength", contact_strength)):
        if not 0.0 <= float(v) <= 1.0:
            raise CompositeError(f"`{name}` must be in [0, 1], got {v}")
    _check(photo_rgb, render, floor_mask)
    result = np.array(photo_rgb, dtype=np.uint8, order="C", copy=True)
    _composite_into(result, np.ascontiguousarray(render.color, np.float32), _f32(render.alpha), _f32(render.shadow),
                    _f32(render.contact), np.ascontiguousarray(floor_mask), np.float32(shadow_strength),
                    np.float32(contact_strength))
    if camera is not None:
        rows, cols = occluded_pixels(render, floor_mask, camera)
        result[rows, cols] = np.asarray(photo_rgb)[rows, cols]  # non-floor, so the photo as it was
        if standing_mask is not None and np.any(standing_mask):
            rows, cols = occluded_by_standing(render, standing_mask, floor_mask, camera)
            result[rows, cols] = np.asarray(photo_rgb)[rows, cols]
    return result


def occluded_by_standing(render: RenderResult, standing_mask: np.ndarray, floor_mask: np.ndarray,
                         camera) -> tuple[np.ndarray, np.ndarray]:
    """The furniture pixels that real things standing on the floor hide.

    Each connected region (8-neighbours) of ``standing_mask`` is a vertical
    surface standing on the floor where it meets it: in each column whose
    lowest region pixel has floor right below it, at the camera depth of that
    floor pixel, the nearest such depth within half the region's width
    (floor seen under a table top is farther than the legs that carry it); in
    the columns between the depth is interpolated along the image row, and
    held beyond the outermost ones. A furniture pixel of the region
    (``alpha > 0``) deeper than that, or on the renderer's soft rim (coverage
    without depth), is hidden. A region that nowhere meets the floor hides nothing.
    Unlike the floor mask's holes (:func:`occluded_pixels`), a region may touch
    the image's edge or a wall.

    Parameters
    ----------
    render : RenderResult
    standing_mask : ndarray of shape (H, W), bool
    floor_mask : ndarray of shape (H, W), bool
    camera : pipeline.scene.Camera

    Returns
    -------
    (rows, cols) : two ndarrays of dtype intp, row-major as :func:`numpy.nonzero` gives them
    """
    m = np.asarray(standing_mask, bool)
    H, W = m.shape
    if render.alpha.shape != (H, W) or np.shape(floor_mask) != (H, W):
        raise CompositeError(f"`standing_mask` {m.shape}, `floor_mask` {np.shape(floor_mask)} and the render "
                             f"{render.alpha.shape} must have the same shape")
    n, lab = cv2.connectedComponents(m.view(np.uint8), connectivity=8)
    empty = (np.zeros(0, np.intp), np.zeros(0, np.intp))
    if n <= 1:
        return empty
    vs, us = np.nonzero(lab)
    key = lab[vs, us].astype(np.int64) * W + us
    low = np.full(n * W, -1, np.int64)
    np.maximum.at(low, key, vs)
    keys = np.nonzero(low >= 0)[0]
    reg, col, v_low = keys // W, keys % W, low[keys]
    below = np.minimum(v_low + 1, H - 1)
    contact = (v_low + 1 < H) & np.asarray(floor_mask, bool)[below, col]
    depth_col = np.full(n * W, np.inf)
    for r in np.unique(reg):
        sel = reg == r
        c_sel = sel & contact
        if not c_sel.any():
            continue
        d = _floor_depth_m(camera, np.c_[col[c_sel], below[c_sel]].astype(np.float64))
        c0, c1 = int(col[sel].min()), int(col[sel].max())
        span = np.full(c1 - c0 + 1, np.inf, np.float32)
        span[col[c_sel] - c0] = d
        # floor seen under an overhang (a table top) is farther than the legs it rests on: each column takes
        # the nearest contact within half the region's width
        k = max(1, (c1 - c0 + 1) // 2)
        span = cv2.erode(span[None], np.ones((1, 2 * k + 1), np.uint8), borderType=cv2.BORDER_CONSTANT,
                         borderValue=np.inf)[0]
        ok = np.isfinite(span)
        cs = np.arange(c0, c1 + 1)
        depth_col[keys[sel]] = np.interp(col[sel], cs[ok], span[ok])
    d_pix = depth_col[key]
    a = _f32(render.alpha)[vs, us]
    z = _f32(render.depth_m)[vs, us]
    hidden = (a > 0) & np.isfinite(d_pix) & ((z > d_pix) | (z == 0))
    return vs[hidden].astype(np.intp), us[hidden].astype(np.intp)


def occluded_pixels(render: RenderResult, floor_mask: np.ndarray, camera) -> tuple[np.ndarray, np.ndarray]:
    """The furniture pixels that obstacles on the floor (the floor mask's holes) hide.

    A hole is a connected region (8-neighbours) of non-floor that does not
    reach the image border. In each image column, the hole's pixels are
    given the camera depth of the floor where the hole stands on it: the
    first floor pixel going from the hole's lowest pixel in that column down
    the image of a vertical line (towards the vertical vanishing point, so
    the overhanging top corner of a box finds the box's foot, not the floor
    behind it). A furniture pixel (``alpha > 0``) of the hole whose
    ``render.depth_m`` is greater is hidden; a pixel of the renderer's soft
    silhouette rim (coverage without depth) takes its neighbours' depth.

    Parameters
    ----------
    render : RenderResult
        From :func:`pipeline.render.render_objects` with ``camera``.
    floor_mask : ndarray of shape (H, W) and dtype bool
    camera : pipeline.scene.Camera
        Its ``K``, ``dist_coeffs`` and ``cam_from_floor`` give the floor's
        depth at each contact pixel (lens distortion undone).

    Returns
    -------
    (rows, cols) : two ndarrays of dtype intp
        The hidden pixels, as :func:`numpy.nonzero` gives them.

    Raises
    ------
    CompositeError
        When sizes or dtypes do not match.

    The holes are found on the mask's run-length code, so the cost is
    about one read of the mask plus one of the furniture under the holes.

    >>> from pipeline.render import RenderResult
    >>> from pipeline.scene import Camera
    >>> cam = Camera(np.array([[4.0, 0, 3.5], [0, 4, 3.5], [0, 0, 1]]), np.zeros(5), (8, 8),
    ...              np.array([[1.0, 0, 0, 0], [0, 0, -1, 1], [0, 1, 0, 0], [0, 0, 0, 1]]), "doc")
    >>> floor = np.ones((8, 8), bool); floor[:2] = False; floor[3:5, 3:5] = False  # a wall, and a box
    >>> z = np.zeros((8, 8), np.float32); a = z.copy(); a[2:6, 2:6] = 1
    >>> far = RenderResult(np.ones((8, 8, 3), np.float32), a, a * 9.0, z + 1, z + 1)
    >>> [v.tolist() for v in occluded_pixels(far, floor, cam)]  # furniture 9 m away, the box's foot 2.7 m
    [[3, 3, 4, 4], [3, 4, 3, 4]]
    >>> near = RenderResult(far.color, a, a * 2.0, z + 1, z + 1)
    >>> [v.tolist() for v in occluded_pixels(near, floor, cam)]
    [[], []]
    """
    _check(np.broadcast_to(np.uint8(0), (*np.shape(floor_mask)[:2], 3)), render, floor_mask)
    mask = np.ascontiguousarray(floor_mask)
    down_h = np.asarray(camera.K, np.float64) @ -np.asarray(camera.cam_from_floor, np.float64)[:3, 2]
    u8 = mask.view(np.uint8)
    nw = mask.shape[1] // 8
    words = np.ascontiguousarray(u8[:, :8 * nw]).view(np.uint64)  # no copy when the width is a multiple of 8
    runs = _hole_runs(u8, words, _f32(render.alpha), down_h)  # col, rows, foot col, row, region, hit
    if len(runs) == 0:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    foot_depth = _floor_depth_m(camera, runs[:, [3, 4]].astype(np.float64))
    foot_depth[runs[:, 3] < 0] = np.inf  # its foot is out of sight: it hides nothing
    foot_depth = _nearest_foot_nearby(runs[:, 0], runs[:, 5], foot_depth, FOOT_SPREAD_PX)
    hit = runs[:, 6] == 1
    runs, foot_depth = runs[hit], foot_depth[hit]
    hidden = _hidden_in_runs(runs, foot_depth.astype(np.float32), _f32(render.alpha), _f32(render.depth_m))
    order = np.lexsort((hidden[:, 1], hidden[:, 0]))  # row-major, as np.nonzero
    return hidden[order, 0].astype(np.intp), hidden[order, 1].astype(np.intp)


FOOT_SPREAD_PX = 2
"""A hole's column takes the nearest foot of its region's columns this many pixels either side: at a
silhouette the mask's one-pixel steps can send the way down from the hole's bottom past the obstacle's foot,
onto floor behind it."""


def _nearest_foot_nearby(cols: np.ndarray, region: np.ndarray, depth: np.ndarray, spread: int) -> np.ndarray:
    """For each run, the least ``depth`` among the runs of its region within ``spread`` columns.

    >>> _nearest_foot_nearby(np.array([0, 1, 2, 5, 1]), np.array([7, 7, 7, 7, 8]), np.array([3.0, 2, 4, 1, 9]), 1)
    array([2., 2., 2., 1., 9.])
    """
    stride = int(cols.max()) + 2 * spread + 2  # a region's columns +- spread never reach the next region's keys
    key = region.astype(np.int64) * stride + cols + spread + 1
    uk, inv = np.unique(key, return_inverse=True)
    ud = np.full(len(uk), np.inf)
    np.minimum.at(ud, inv, depth)
    best = ud.copy()
    for step in range(1, spread + 1):
        for sign in (1, -1):
            j = np.minimum(np.searchsorted(uk, uk + sign * step), len(uk) - 1)
            best = np.where(uk[j] == uk + sign * step, np.minimum(best, ud[j]), best)
    return best[inv]


def _floor_depth_m(camera, uv: np.ndarray) -> np.ndarray:
    """Camera z (metres) of the floor plane seen at distorted pixels ``uv`` (n, 2); inf where the ray misses it."""
    K = np.asarray(camera.K, np.float64)
    dist = np.asarray(camera.dist_coeffs, np.float64)
    xy = cv2.undistortPoints(uv.reshape(-1, 1, 2), K, dist).reshape(-1, 2)
    T = np.asarray(camera.cam_from_floor, np.float64)
    n, t = T[:3, 2], T[:3, 3]  # the floor's normal and a point on it, camera frame
    denom = xy @ n[:2] + n[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (n @ t) / denom
    return np.where(np.isfinite(z) & (z > 0), z, np.inf)


@numba.njit(cache=True)
def _root(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@numba.njit(cache=True)
def _hole_runs(floor_u8, words, alpha, down_h):
    """The runs of hole pixels under furniture and where each stands on the floor.

    A run is a vertical stretch of non-floor in one column; the regions are labelled on these runs (the mask's
    run-length code, so the cost is one read of the mask, 8 bytes at a time through ``words``, its rows as
    uint64): runs of neighbouring columns that touch (8-neighbours) are one region, and a region with a run on
    the image border is no hole. For each run of a
    hole with a pixel of ``alpha > 0`` somewhere returns (col, first row, last row, foot col, foot row, region,
    1 if the run itself holds such a pixel): the foot is the first floor pixel met going from the bottom of the
    region's lowest run in that column down the image of a vertical line (``down_h``: the homogeneous image
    point of the floor's -z direction, the vertical vanishing point); (-1, -1) when that line leaves the image
    or does not go down.
    """
    H, W = floor_u8.shape
    nw = words.shape[1]  # the first 8 * nw bytes of each row, 8 at a time
    tr = np.empty(1024, np.int64)  # x * H + y of every (y, x) whose floor value differs from (y - 1, x)
    n = 0
    for y in range(1, H):
        wa = words[y - 1]
        wb = words[y]
        a = floor_u8[y - 1]
        b = floor_u8[y]
        for i in range(nw + 1):
            if i < nw:
                if wa[i] == wb[i]:  # most of a row equals the row above
                    continue
                x0, x1 = 8 * i, 8 * i + 8
            else:
                x0, x1 = 8 * nw, W
            for x in range(x0, x1):
                if a[x] != b[x]:
                    if n == tr.shape[0]:
                        bigger = np.empty(2 * n, np.int64)
                        bigger[:n] = tr
                        tr = bigger
                    tr[n] = x * H + y
                    n += 1
    tr = np.sort(tr[:n])
    runs = np.empty((n + W, 3), np.int32)  # col, first row, last row
    col_start = np.zeros(W + 1, np.int64)
    nr = 0
    p = 0
    for x in range(W):
        col_start[x] = nr
        inside = floor_u8[0, x] == 0
        y0 = 0
        while p < n and tr[p] // H == x:
            y = tr[p] % H
            if inside:
                runs[nr, 0] = x
                runs[nr, 1] = y0
                runs[nr, 2] = y - 1
                nr += 1
            else:
                y0 = y
            inside = not inside
            p += 1
        if inside:
            runs[nr, 0] = x
            runs[nr, 1] = y0
            runs[nr, 2] = H - 1
            nr += 1
    col_start[W] = nr
    parent = np.arange(nr)
    for x in range(W - 1):  # join touching runs of neighbouring columns (merge of two sorted lists)
        i, ie = col_start[x], col_start[x + 1]
        j, je = col_start[x + 1], col_start[x + 2]
        while i < ie and j < je:
            if runs[i, 1] <= runs[j, 2] + 1 and runs[j, 1] <= runs[i, 2] + 1:
                ri, rj = _root(parent, i), _root(parent, j)
                if ri != rj:
                    parent[max(ri, rj)] = min(ri, rj)
            if runs[i, 2] < runs[j, 2]:
                i += 1
            else:
                j += 1
    border = np.zeros(nr, np.bool_)
    for r in range(nr):
        if runs[r, 1] == 0 or runs[r, 2] == H - 1 or runs[r, 0] == 0 or runs[r, 0] == W - 1:
            border[_root(parent, r)] = True
    region_hit = np.zeros(nr, np.bool_)
    run_hit = np.zeros(nr, np.bool_)
    for r in range(nr):
        root = _root(parent, r)
        if border[root]:
            continue
        x = runs[r, 0]
        for y in range(runs[r, 1], runs[r, 2] + 1):
            if alpha[y, x] > 0:
                run_hit[r] = True
                region_hit[root] = True
                break
    out = np.empty((nr, 7), np.int32)
    k = 0
    for r in range(nr):
        root = _root(parent, r)
        if border[root] or not region_hit[root]:
            continue
        x = runs[r, 0]
        bottom = runs[r, 2]
        for q in range(r + 1, col_start[x + 1]):  # lower runs of the same region in this column
            if _root(parent, q) == root:
                bottom = runs[q, 2]
        # from there down the image of a vertical line (towards the vertical vanishing point) to the floor
        fx, fy = -1, -1
        px, py = float(x), float(bottom)
        dx, dy = down_h[0] - down_h[2] * px, down_h[1] - down_h[2] * py
        norm = math.sqrt(dx * dx + dy * dy)
        if norm > 0 and dy > 0:
            dx, dy = dx / norm, dy / norm
            for _ in range(H + W):
                px += dx
                py += dy
                ix, iy = int(round(px)), int(round(py))
                if ix < 0 or ix >= W or iy < 0 or iy >= H:
                    break
                if floor_u8[iy, ix] != 0:
                    fx, fy = ix, iy
                    break
        out[k, 0] = x
        out[k, 1] = runs[r, 1]
        out[k, 2] = runs[r, 2]
        out[k, 3] = fx
        out[k, 4] = fy
        out[k, 5] = root
        out[k, 6] = run_hit[r]
        k += 1
    return out[:k]


@numba.njit(cache=True)
def _hidden_in_runs(runs, foot_depth, alpha, depth):
    """(row, col) of the pixels of ``runs`` whose furniture lies farther than the run's foot. A pixel with
    coverage but no depth (the renderer's soft rim of a silhouette) takes the nearest depth of its 3x3
    neighbours."""
    H, W = alpha.shape
    n = 0
    for i in range(runs.shape[0]):
        n += runs[i, 2] - runs[i, 1] + 1
    out = np.empty((n, 2), np.int32)
    k = 0
    for i in range(runs.shape[0]):
        x = runs[i, 0]
        for y in range(runs[i, 1], runs[i, 2] + 1):
            if alpha[y, x] <= 0:
                continue
            d = depth[y, x]
            if d <= 0:
                d = np.float32(np.inf)
                for yy in range(max(y - 1, 0), min(y + 2, H)):
                    for xx in range(max(x - 1, 0), min(x + 2, W)):
                        if 0 < depth[yy, xx] < d:
                            d = depth[yy, xx]
            if np.isfinite(d) and d > foot_depth[i]:
                out[k, 0] = y
                out[k, 1] = x
                k += 1
    return out[:k]


def _f32(a):
    return np.ascontiguousarray(a, dtype=np.float32)


@numba.njit(cache=True)
def _composite_into(img, color, alpha, shadow, contact, floor_mask, shadow_strength, contact_strength):
    """In place on ``img`` (H, W, 3) uint8, one pass: the same arithmetic as :func:`floor_shading` followed by
    ``color * a + photo * f * (1 - a)`` in float32, rounded to nearest; untouched where ``f == 1`` and ``a == 0``."""
    H, W = alpha.shape
    one = np.float32(1.0)
    for y in range(H):
        for x in range(W):
            a = min(max(alpha[y, x], np.float32(0.0)), one)
            f = one
            if floor_mask[y, x]:
                f = (one - shadow_strength * (one - shadow[y, x])) * (one - contact_strength * (one - contact[y, x]))
                f = min(max(f, np.float32(0.0)), one)
            if f >= one and a <= 0:
                continue
            for c in range(3):
                p = np.float32(img[y, x, c]) * np.float32(1.0 / 255.0)
                v = color[y, x, c] * a + (p * f) * (one - a)
                v = np.float32(np.rint(v * np.float32(255.0)))
                img[y, x, c] = np.uint8(min(max(v, np.float32(0.0)), np.float32(255.0)))


# --- the photo's look: linear light through the photo's response ---------------------


def composite_look(photo_rgb: np.ndarray, render: RenderResult, floor_mask: np.ndarray, look, camera=None, *,
                   shadow_strength: float = 1.0, contact_strength: float = 1.0, seed: int = 0,
                   standing_mask: np.ndarray | None = None) -> np.ndarray:
    """Composite the furniture in the photo's own light, response, blur, noise and JPEG softness.

    In this order, on the window of pixels the furniture or its shadows touch:

    1. the rendered colour (pyrender's ``x ** (1 / 2.2)`` of linear light,
       lights from :func:`pipeline.look.linear_lighting`) is decoded to
       radiance relative to the paper (``x ** 2.2 / PAPER_RENDER_LEVEL``),
       premultiplied by its (antialiased) coverage;
    2. colour and coverage are blurred with ``look.blur_sigma_px`` (the lens,
       in linear light);
    3. the photo is decoded with the inverse of ``look.response``, floor
       pixels darkened by the shadow and contact ratios (read as ratios of
       encoded values, as :func:`composite`), the layer laid over it, and the
       sum encoded with ``look.response``;
    4. with ``look.jpeg_quality``, the window goes through a JPEG round trip
       at that quality and is kept in proportion to coverage;
    5. noise is added in proportion to coverage: ``look.noise_std`` levels,
       less (in quadrature) what the round trip's own ringing and chroma
       blocks measure as, on the fully covered pixels. The noise comes last
       because it is measured on the photo after its compression; noise put
       through a second JPEG would lose a share that depends on the noise,
       the quality and the blocks' content.

    Parameters
    ----------
    photo_rgb, render, floor_mask, camera, shadow_strength, contact_strength, standing_mask
        As :func:`composite`.
    look : pipeline.look.PhotoLook
    seed : int
        Seed of the noise (the same seed, the same pixels).

    Returns
    -------
    ndarray of shape (H, W, 3) and dtype uint8
        Pixels the furniture and its shadows do not touch are the photo's, bit for bit.

    Raises
    ------
    CompositeError
        As :func:`composite`.
    """
    from pipeline.look import PAPER_RENDER_LEVEL, T_MAX, response_luts

    for name, v in (("shadow_strength", shadow_strength), ("contact_strength", contact_strength)):
        if not 0.0 <= float(v) <= 1.0:
            raise CompositeError(f"`{name}` must be in [0, 1], got {v}")
    _check(photo_rgb, render, floor_mask)
    photo = np.asarray(photo_rgb)
    result = np.array(photo, dtype=np.uint8, order="C", copy=True)
    alpha, shadow, contact = _f32(render.alpha), _f32(render.shadow), _f32(render.contact)
    mask = np.ascontiguousarray(floor_mask)
    box = _boxes(alpha, shadow, contact, mask)
    if box[1] <= box[0]:
        return result
    sigma = float(look.blur_sigma_px)
    pad = int(math.ceil(3 * sigma)) + 2
    H, W = alpha.shape
    r0, r1, c0, c1 = max(box[0] - pad, 0), min(box[1] + pad, H), max(box[2] - pad, 0), min(box[3] + pad, W)
    win = (slice(r0, r1), slice(c0, c1))
    out = result[win]  # a view: the window is composited in place
    # the layer's own window: coverage with its blur and the JPEG's blocks and chroma neighbours around it,
    # on the window's 16-pixel grid (the same blocks as a round trip of the whole window); nothing outside
    reach = (int(math.ceil(4 * sigma)) + 1 if sigma > 0.05 else 0) + 32
    lr0, lr1 = _on_grid(box[4], box[5], reach, r0, r1)
    lc0, lc1 = _on_grid(box[6], box[7], reach, c0, c1)
    lay = (slice(lr0, lr1), slice(lc0, lc1))
    inv_level = np.float32(1.0 / PAPER_RENDER_LEVEL)
    if sigma > 0.05:  # 1. straight encoded colour -> premultiplied radiance relative to the paper; 2. the lens
        pm = _decode_premultiplied(render.color[lay], alpha[lay], inv_level, _DECODE_LUT)
        layer, ab = cv2.GaussianBlur(pm, (0, 0), sigma), cv2.GaussianBlur(alpha[lay], (0, 0), sigma)
        inv_level = np.float32(0.0)  # premultiplied already
    else:  # decoded in the pass below
        layer, ab = render.color[lay], alpha[lay]
    to_lin, from_lin = response_luts(look.response)
    rng = np.random.default_rng(seed)
    noise_seed = np.uint64(rng.integers(1, 2**63))
    _look_into(out, photo[win], layer, ab, lr0 - r0, lc0 - c0, inv_level, _DECODE_LUT, shadow[win], contact[win],
               mask[win], np.float32(shadow_strength), np.float32(contact_strength),
               to_lin, from_lin, np.float32(T_MAX), np.float32(0.0 if look.jpeg_quality else look.noise_std),
               noise_seed, _NOISE,
               np.float32(2.2 / look.response.gamma if not any(look.response.offset) else -1.0))
    if look.jpeg_quality is not None and ab.size:  # 5. the photo's compression, where there is coverage
        out_l = result[lay]
        ok, buf = cv2.imencode(".jpg", cv2.cvtColor(out_l, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, int(look.jpeg_quality)])
        if ok:
            soft_bgr = cv2.imdecode(buf, cv2.IMREAD_COLOR)
            ab = np.ascontiguousarray(ab)
            # the round trip's own ringing and chroma blocks measure as noise: add only the rest
            art = _artefact_std(out_l, soft_bgr, ab)
            std = math.sqrt(max(float(look.noise_std) ** 2 - art**2, 0.0))
            _blend_and_noise(out_l, soft_bgr, ab, np.float32(std), noise_seed, _NOISE)
    if camera is not None:
        rows, cols = occluded_pixels(render, floor_mask, camera)
        result[rows, cols] = photo[rows, cols]
        if standing_mask is not None and np.any(standing_mask):  # what already stands there hides what is behind it
            rows, cols = occluded_by_standing(render, standing_mask, floor_mask, camera)
            result[rows, cols] = photo[rows, cols]
    return result


@numba.njit(cache=True)
def _boxes(alpha, shadow, contact, floor_mask):
    """Rows and columns ``(r0, r1, c0, c1)`` of the pixels with coverage, or floor pixels with shadow or contact,
    then those of the pixels with coverage alone (empty: ``r1 <= r0``)."""
    H, W = alpha.shape
    r0, r1, c0, c1, ar0, ar1, ac0, ac1 = H, 0, W, 0, H, 0, W, 0
    for y in range(H):
        for x in range(W):
            if alpha[y, x] > 0:
                ar0, ar1, ac0, ac1 = min(ar0, y), max(ar1, y + 1), min(ac0, x), max(ac1, x + 1)
            elif not (floor_mask[y, x] and (shadow[y, x] < 1 or contact[y, x] < 1)):
                continue
            r0, r1, c0, c1 = min(r0, y), max(r1, y + 1), min(c0, x), max(c1, x + 1)
    return r0, r1, c0, c1, ar0, ar1, ac0, ac1


def _on_grid(a0: int, a1: int, reach: int, w0: int, w1: int) -> tuple[int, int]:
    """``[a0 - reach, a1 + reach)`` widened to multiples of 16 from ``w0`` and cut to ``[w0, w1)``; empty stays empty."""
    if a1 <= a0:
        return w0, w0
    return w0 + max(a0 - reach - w0, 0) // 16 * 16, min(w0 - (-(a1 + reach - w0) // 16) * 16, w1)


_DECODE_LUT = np.linspace(0.0, 1.0, 4097, dtype=np.float64) ** 2.2  # pyrender's encoding undone, 1/4096 steps
_DECODE_LUT = _DECODE_LUT.astype(np.float32)
_NOISE = np.random.default_rng(12345).standard_normal(1 << 16).astype(np.float32)
"""A table of normal draws the layer's noise is read from (a xorshift stream picks the entries)."""


@numba.njit(cache=True)
def _decoded(lut, v, a, inv_level):
    """``(v ** 2.2) * inv_level * a`` through ``lut`` (``x ** 2.2`` at 1/4096 steps, linearly interpolated)."""
    n = lut.shape[0] - 1
    q = min(max(v, np.float32(0.0)), np.float32(1.0)) * np.float32(n)
    i = min(int(q), n - 1)
    fr = q - np.float32(i)
    return (lut[i] * (np.float32(1.0) - fr) + lut[i + 1] * fr) * inv_level * a


@numba.njit(cache=True)
def _decode_premultiplied(color, alpha, inv_level, lut):
    """:func:`_decoded` of ``color`` (h, w, 3) float32 with ``alpha``; pyrender encodes with ``x ** (1 / 2.2)``."""
    h, w = alpha.shape
    out = np.zeros((h, w, 3), np.float32)
    for y in range(h):
        for x in range(w):
            if alpha[y, x] > 0:
                for c in range(3):
                    out[y, x, c] = _decoded(lut, color[y, x, c], alpha[y, x], inv_level)
    return out


@numba.njit(cache=True)
def _artefact_std(before, after_bgr, ab):
    """Standard deviation (levels, mean over channels) of the four-neighbour residual of ``after - before`` on
    fully covered pixels where ``before`` is flat (within 3 levels) 2 px each way, every other row; scaled as the board's noise measure
    (1 / sqrt(1.25)); ``after_bgr`` in OpenCV's channel order. 0 when no pixel qualifies."""
    h, w = ab.shape
    s = 0.0
    ss = 0.0
    n = 0
    for y in range(4, h - 4, 2):
        for x in range(4, w - 4):
            if ab[y, x] < 1 or ab[y - 1, x] < 1 or ab[y + 1, x] < 1 or ab[y, x - 1] < 1 or ab[y, x + 1] < 1:
                continue
            # only where the layer is flat 2 px around (near edges, not on them: as the board's squares are read)
            flat = True
            for k in range(1, 3):
                for c in range(3):
                    b0 = np.int32(before[y, x, c])
                    if (abs(np.int32(before[y - k, x, c]) - b0) > 3 or abs(np.int32(before[y + k, x, c]) - b0) > 3
                            or abs(np.int32(before[y, x - k, c]) - b0) > 3 or abs(np.int32(before[y, x + k, c]) - b0) > 3):
                        flat = False
            if not flat:
                continue
            for c in range(3):
                d0 = np.float64(after_bgr[y, x, 2 - c]) - np.float64(before[y, x, c])
                dn = 0.0
                for yy, xx in ((y - 1, x), (y + 1, x), (y, x - 1), (y, x + 1)):
                    dn += np.float64(after_bgr[yy, xx, 2 - c]) - np.float64(before[yy, xx, c])
                r = d0 - 0.25 * dn
                s += r
                ss += r * r
                n += 1
    if n < 100:
        return 0.0
    m = s / n
    return math.sqrt(max(ss / n - m * m, 0.0) / 1.25)


@numba.njit(cache=True)
def _blend_and_noise(out, soft_bgr, ab, noise_std, seed, noise_table):
    """Where the coverage ``a`` is positive, in place on ``out`` (uint8, rounded at each step): ``soft * a + out *
    (1 - a)`` (``soft_bgr`` in OpenCV's channel order), then normal noise of ``noise_std`` levels times ``a``."""
    h, w = ab.shape
    state = np.uint64(seed)
    mask = np.uint64(noise_table.shape[0] - 1)
    for y in range(h):
        for x in range(w):
            a = min(ab[y, x], np.float32(1.0))
            if a <= 0:
                continue
            for c in range(3):
                v = np.float32(soft_bgr[y, x, 2 - c]) * a + np.float32(out[y, x, c]) * (np.float32(1.0) - a)
                out[y, x, c] = np.uint8(min(max(np.rint(v), np.float32(0.0)), np.float32(255.0)))
            if noise_std <= 0:
                continue
            for c in range(3):
                state ^= state << np.uint64(13)
                state ^= state >> np.uint64(7)
                state ^= state << np.uint64(17)
                v = np.float32(out[y, x, c]) + noise_std * a * noise_table[state & mask]
                out[y, x, c] = np.uint8(min(max(np.rint(v), np.float32(0.0)), np.float32(255.0)))


@numba.njit(cache=True)
def _look_into(out, photo, layer, ab, lr, lc, inv_level, lut, shadow, contact, floor_mask, shadow_strength,
               contact_strength, to_lin, from_lin, t_max, noise_std, seed, noise_table, shade_power):
    """Step 3 and 4 of :func:`composite_look`, in place on ``out`` (h, w, 3) uint8; pixels with no coverage and
    no shading are left as they are. ``layer`` (lh, lw, 3) float32 and its coverage ``ab`` lie at row ``lr``,
    column ``lc`` of ``out``: straight encoded colour decoded here (``inv_level > 0``), else premultiplied."""
    h, w = out.shape[:2]
    lh, lw = ab.shape
    n = from_lin.shape[1]
    one = np.float32(1.0)
    zero = np.float32(0.0)
    state = np.uint64(seed)
    mask = np.uint64(noise_table.shape[0] - 1)
    scale = np.float32(n - 1)
    for y in range(h):
        ly = y - lr
        for x in range(w):
            lx = x - lc
            inside = 0 <= ly < lh and 0 <= lx < lw
            a_raw = ab[ly, lx] if inside else zero
            a = min(max(a_raw, zero), one)
            f = one
            if floor_mask[y, x]:
                f = (one - shadow_strength * (one - shadow[y, x])) * (one - contact_strength * (one - contact[y, x]))
                f = min(max(f, zero), one)
            if a <= 0 and f >= one:
                continue
            if a <= 0 and shade_power > 0:  # shading alone, through an offset-free power response: p * f ** (2.2 / gamma)
                g = f ** shade_power
                for c in range(3):
                    out[y, x, c] = np.uint8(min(max(np.rint(np.float32(photo[y, x, c]) * g), zero), np.float32(255.0)))
                continue
            f_lin = f ** np.float32(2.2) if f < one else one
            for c in range(3):
                pm = zero
                if inside and inv_level <= 0:
                    pm = layer[ly, lx, c]
                elif inside and a_raw > 0:
                    pm = _decoded(lut, layer[ly, lx, c], a_raw, inv_level)
                p = to_lin[c, photo[y, x, c]]
                v = pm + p * f_lin * (one - a)
                if v < 0:
                    v = zero
                q = math.sqrt(min(v, t_max) / t_max) * scale
                i = int(q)
                if i >= n - 1:
                    lvl = from_lin[c, n - 1]
                else:
                    fr = np.float32(q - i)
                    lvl = from_lin[c, i] * (one - fr) + from_lin[c, i + 1] * fr
                if noise_std > 0 and a > 0:  # a normal draw per channel, from the table by a xorshift stream
                    state ^= state << np.uint64(13)
                    state ^= state >> np.uint64(7)
                    state ^= state << np.uint64(17)
                    lvl += noise_std * a * noise_table[state & mask]
                out[y, x, c] = np.uint8(min(max(np.rint(lvl), zero), np.float32(255.0)))
