"""Floor mask (pixels) to the metric floor polygon with typed edges.

:func:`fit_floor_polygon` turns a binary floor mask and the calibrated camera
into a :class:`~pipeline.scene.Floor`:

1. The mask is cut where back-projection onto the floor is ill-conditioned:
   rays less than ``horizon_margin_deg`` below the horizon, and floor farther
   than ``max_distance_m`` from the camera's foot point. Both are the same
   kind of cut - a ray's depression angle ``theta`` meets the floor at
   ``h / tan(theta)`` from the foot point - so the region kept is the image of
   a floor disc of radius ``min(max_distance_m, h / tan(horizon_margin_deg))``.
2. The connected region (8-connected) that holds the board is kept (the
   largest one without a board).
3. Its outer contour and holes are traced in pixels, straightened to within
   ``simplify_px``, densified to at most 4 px steps, undistorted and intersected with
   the plane ``z = 0``.
4. Holes smaller than ``min_hole_area_m2`` are dropped; the polygon is made
   valid and simplified with a tolerance of ``simplify_m`` metres.
5. Each exterior edge is typed:

   - ``image_border``: its pixel preimage lies within ``border_tol_px`` of the
     image frame or on the distance/horizon cut: the floor goes on, unseen;
   - ``occluder``: the floor is hidden behind something standing on it. Rule
     (masks carry no depth, so this is geometric and kept simple): looking
     from the edge away from the floor (along the outward normal in the
     image, toward the horizon, and halfway between), floor shows up again beyond a stretch of
     non-floor - the thing has floor behind it; or the non-floor side faces
     the camera (the outward normal points away from the horizon), which no
     wall of the room the camera stands in can do;
   - ``wall`` otherwise: the floor meets something that rises to the horizon
     or the image border with no floor behind it.

   Edges along holes (obstacles inside the floor) count as ``occluder``
   when they end up on the exterior ring.
"""

from __future__ import annotations

import math

import cv2
import numba
import numpy as np
import shapely
from shapely.geometry import Polygon
from shapely.geometry.polygon import orient

from pipeline.errors import NoFloorFound
from pipeline.filestamp import file_stamp
from pipeline.floor_priors import floor_priors
from pipeline.scene import Camera, Floor

__all__ = ["fit_floor_polygon", "backproject_to_floor", "depression_sine_map", "cut_radius_m", "segment_floor",
           "explain_missing_board"]


def _floor_dirs(uv: np.ndarray, camera: Camera) -> np.ndarray:
    """Unit ray directions in the floor frame for pixels ``uv`` (N, 2), shape (N, 3)."""
    pts = np.ascontiguousarray(uv, dtype=np.float64).reshape(-1, 1, 2)
    if np.any(camera.dist_coeffs != 0):
        xy = cv2.undistortPoints(pts, camera.K, camera.dist_coeffs).reshape(-1, 2)
    else:
        Kinv = np.linalg.inv(camera.K)
        h = np.c_[pts.reshape(-1, 2), np.ones(len(pts))] @ Kinv.T
        xy = h[:, :2] / h[:, 2:3]
    d_cam = np.c_[xy, np.ones(len(xy))]
    d = d_cam @ camera.R  # R^T applied to each row
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def backproject_to_floor(uv: np.ndarray, camera: Camera) -> np.ndarray:
    """Intersect the rays of pixels with the floor plane ``z = 0``.

    Parameters
    ----------
    uv : ndarray of shape (N, 2)
        Pixel points ``(u, v)`` of the (distorted) photo.
    camera : Camera

    Returns
    -------
    ndarray of shape (N, 2), float64
        Floor points ``(x, y)`` in metres; NaN where the ray does not go down
        to the floor (on or above the horizon).

    Examples
    --------
    >>> R = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)  # level, looking along +y
    >>> T = np.eye(4); T[:3, :3] = R; T[:3, 3] = -R @ [0, 0, 1.5]
    >>> cam = Camera(np.array([[500, 0, 320], [0, 500, 240], [0, 0, 1.0]]), np.zeros(5), (640, 480), T, "t")
    >>> backproject_to_floor(np.array([[320.0, 490.0], [320.0, 100.0]]), cam).round(6).tolist()
    [[0.0, 3.0], [nan, nan]]
    """
    d = _floor_dirs(uv, camera)
    c = camera.center_floor_m
    out = np.full((len(d), 2), np.nan)
    down = d[:, 2] < -1e-12
    s = -c[2] / d[down, 2]
    out[down] = c[:2] + s[:, None] * d[down, :2]
    return out


def cut_radius_m(camera: Camera, max_distance_m: float, horizon_margin_deg: float) -> float:
    """Radius of the floor disc around the camera's foot point that :func:`fit_floor_polygon` keeps.

    >>> R = np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float)
    >>> T = np.eye(4); T[:3, :3] = R; T[:3, 3] = -R @ [0, 0, 1.5]
    >>> cam = Camera(np.diag([500.0, 500.0, 1.0]), np.zeros(5), (640, 480), T, "t")
    >>> cut_radius_m(cam, 12.0, 3.0), round(cut_radius_m(cam, 100.0, 3.0), 3)
    (12.0, 28.622)
    """
    h = camera.height_m
    return float(min(max_distance_m, h / math.tan(math.radians(horizon_margin_deg))))


def depression_sine_map(camera: Camera, shape_hw: tuple[int, int], *, max_grid: int = 512) -> np.ndarray:
    """Sine of each pixel's ray angle below the horizon, float32 (H, W).

    Positive below the horizon (the ray meets the floor), negative above.
    Computed exactly on a grid of at most ``max_grid`` nodes along the long
    side and interpolated linearly (the map is smooth).
    """
    H, W = shape_hw
    scale = min(1.0, max_grid / max(H, W))
    gw, gh = max(2, int(round(W * scale))), max(2, int(round(H * scale)))
    u = (np.arange(gw) + 0.5) * (W / gw) - 0.5
    v = (np.arange(gh) + 0.5) * (H / gh) - 0.5
    uu, vv = np.meshgrid(u, v)
    d = _floor_dirs(np.c_[uu.ravel(), vv.ravel()], camera)
    q = (-d[:, 2]).reshape(gh, gw).astype(np.float32)
    if (gw, gh) != (W, H):
        q = cv2.resize(q, (W, H), interpolation=cv2.INTER_LINEAR)
    return q


def _ring_px(contour: np.ndarray, eps_px: float, max_step_px: float = 4.0) -> np.ndarray:
    """Straighten a pixel contour to ``eps_px`` and densify it to steps of at most ``max_step_px``; (N, 2) float64."""
    approx = cv2.approxPolyDP(contour, eps_px, True).reshape(-1, 2).astype(np.float64)
    if len(approx) < 3:
        approx = contour.reshape(-1, 2).astype(np.float64)
    nxt = np.roll(approx, -1, axis=0)
    seg = np.linalg.norm(nxt - approx, axis=1)
    n = np.maximum(1, np.ceil(seg / max_step_px).astype(int))
    parts = [approx[i] + np.outer(np.arange(n[i]) / n[i], nxt[i] - approx[i]) for i in range(len(approx))]
    return np.concatenate(parts)


def _to_floor(ring_uv: np.ndarray, camera: Camera, radius_m: float) -> np.ndarray:
    """Back-project a pixel ring, clamped to the disc of ``radius_m`` around the foot point; (N, 2)."""
    d = _floor_dirs(ring_uv, camera)
    c = camera.center_floor_m
    dz = np.minimum(d[:, 2], -1e-9)
    xy = c[:2] + (-c[2] / dz)[:, None] * d[:, :2]
    off = xy - c[:2]
    r = np.linalg.norm(off, axis=1)
    far = r > radius_m
    off[far] *= (radius_m / r[far])[:, None]
    return c[:2] + off


def _board_pixels(board_polygon_m, camera: Camera, shape_hw) -> np.ndarray:
    """Rasterise the floor polygon of the board into the image, bool (H, W)."""
    poly = board_polygon_m if isinstance(board_polygon_m, Polygon) else Polygon(np.asarray(board_polygon_m))
    ring = np.asarray(poly.exterior.coords)[:-1]
    dense = np.concatenate([np.linspace(ring[i], ring[(i + 1) % len(ring)], 16, endpoint=False) for i in range(len(ring))])
    uv = camera.project(np.c_[dense, np.zeros(len(dense))])
    if not np.all(np.isfinite(uv)):
        raise NoFloorFound(
            "the board polygon projects behind the camera; check that `board_polygon_m` is in the floor "
            "frame of this camera"
        )
    out = np.zeros(shape_hw, np.uint8)
    cv2.fillPoly(out, [np.round(uv * 16).astype(np.int32).reshape(-1, 1, 2)], 1, shift=4)
    return out.astype(bool)


def _sample(mask: np.ndarray, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(inside_image, mask_value)`` at points ``uv`` (..., 2), nearest pixel."""
    H, W = mask.shape
    ui = np.round(uv[..., 0]).astype(np.int64)
    vi = np.round(uv[..., 1]).astype(np.int64)
    inside = (ui >= 0) & (ui < W) & (vi >= 0) & (vi < H)
    val = np.zeros(ui.shape, bool)
    val[inside] = mask[vi[inside], ui[inside]]
    return inside, val


def _march_finds_floor(floor_any: np.ndarray, valid: np.ndarray, start: np.ndarray, dirs: np.ndarray,
                       step_px: float, n_steps: int) -> np.ndarray:
    """From each start (N, 2) walk along dirs (N, 2): True where floor comes back after non-floor.

    The walk samples the nearest pixel at ``start + k * step_px * dir`` for
    ``k = 1 .. n_steps`` and stops at the image frame or where ``valid`` is
    False (the cut); each ray stops as soon as its answer is known.
    """
    return _march_kernel(np.ascontiguousarray(floor_any, dtype=np.bool_), np.ascontiguousarray(valid, dtype=np.bool_),
                         np.ascontiguousarray(start, dtype=np.float64), np.ascontiguousarray(dirs, dtype=np.float64),
                         float(step_px), int(n_steps))


@numba.njit(cache=True)
def _march_kernel(floor_any, valid, start, dirs, step_px, n_steps):
    H, W = floor_any.shape
    out = np.zeros(start.shape[0], np.bool_)
    for i in range(start.shape[0]):
        nonfloor_seen = False
        for k in range(1, n_steps + 1):
            t = k * step_px
            # the same float64 arithmetic and half-to-even rounding as numpy's start + t * dir, np.round
            ui = np.int64(np.rint(start[i, 0] + t * dirs[i, 0]))
            vi = np.int64(np.rint(start[i, 1] + t * dirs[i, 1]))
            if ui < 0 or ui >= W or vi < 0 or vi >= H or not valid[vi, ui]:
                break  # off the image, or past the cut
            if not floor_any[vi, ui]:
                nonfloor_seen = True
            elif nonfloor_seen:
                out[i] = True
                break
    return out


def _occluder_flags(ring_uv: np.ndarray, floor_any: np.ndarray, valid: np.ndarray, toward_horizon: np.ndarray) -> np.ndarray:
    """Per-vertex occluder flags of an exterior pixel ring (see the module docstring)."""
    H, W = floor_any.shape
    n = len(ring_uv)
    k = 2 if n > 8 else 1
    tangent = np.roll(ring_uv, -k, axis=0) - np.roll(ring_uv, k, axis=0)
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-9)
    normal = np.c_[tangent[:, 1], -tangent[:, 0]]
    probe = 3.0
    in_a, fl_a = _sample(floor_any, ring_uv + probe * normal)
    in_b, fl_b = _sample(floor_any, ring_uv - probe * normal)
    nonfloor_a = ~(in_a & fl_a)
    nonfloor_b = ~(in_b & fl_b)
    flip = (~nonfloor_a & nonfloor_b) | ((nonfloor_a == nonfloor_b) & (normal @ toward_horizon < 0))
    out_normal = np.where(flip[:, None], -normal, normal)
    facing_camera = out_normal @ toward_horizon < -0.3
    step = max(1.5, math.hypot(H, W) / 400.0)
    n_steps = int(math.hypot(H, W) / step) + 1
    start = ring_uv + 1.0 * out_normal
    behind = _march_finds_floor(floor_any, valid, start, out_normal, step, n_steps)
    found = facing_camera | behind
    up = np.broadcast_to(toward_horizon, ring_uv.shape)
    diag = out_normal + up
    diag /= np.maximum(np.linalg.norm(diag, axis=1, keepdims=True), 1e-9)
    for dirs in (up, diag):
        first_nonfloor = ~_sample(floor_any, ring_uv + probe * dirs)[1]
        found |= _march_finds_floor(floor_any, valid, ring_uv, dirs, step, n_steps) & first_nonfloor
    return found


def _border_flags(ring_uv: np.ndarray, ring_xy: np.ndarray, camera: Camera, shape_hw, radius_m: float,
                  tol_px: float) -> np.ndarray:
    """Per-vertex flags: on the image frame or on the distance/horizon cut."""
    H, W = shape_hw
    u, v = ring_uv[:, 0], ring_uv[:, 1]
    frame = (u <= tol_px) | (v <= tol_px) | (u >= W - 1 - tol_px) | (v >= H - 1 - tol_px)
    h = camera.height_m
    f = float(np.sqrt(abs(np.linalg.det(camera.K[:2, :2]))))
    tol_m = (tol_px + 1.0) * (radius_m**2 + h**2) / (h * f)
    r = np.linalg.norm(ring_xy - camera.center_floor_m[:2], axis=1)
    return frame | (r >= radius_m - tol_m)


def _edge_types(poly: Polygon, ref_xy: np.ndarray, ref_border: np.ndarray, ref_occ: np.ndarray) -> tuple[str, ...]:
    """Type each exterior edge of ``poly`` by majority over points along it, via the nearest reference vertex."""
    ring = np.asarray(poly.exterior.coords)
    a, b = ring[:-1], ring[1:]
    ts = np.array([0.1, 0.3, 0.5, 0.7, 0.9])
    pts = (a[:, None, :] + ts[None, :, None] * (b - a)[:, None, :]).reshape(-1, 2)
    nearest = np.empty(len(pts), np.int64)
    chunk = max(1, 4_000_000 // max(1, len(ref_xy)))
    for i in range(0, len(pts), chunk):
        d2 = ((pts[i:i + chunk, None, :] - ref_xy[None, :, :]) ** 2).sum(axis=2)
        nearest[i:i + chunk] = np.argmin(d2, axis=1)
    nb = ref_border[nearest].reshape(-1, len(ts)).sum(axis=1)
    no = ref_occ[nearest].reshape(-1, len(ts)).sum(axis=1)
    types = []
    for kb, ko in zip(nb, no):
        types.append("image_border" if kb >= 3 else ("occluder" if ko >= 3 else "wall"))
    return tuple(types)


def _largest_polygon(geom, board: Polygon | None) -> Polygon | None:
    polys = [g for g in getattr(geom, "geoms", [geom]) if isinstance(g, Polygon) and not g.is_empty]
    polys += [p for g in getattr(geom, "geoms", []) if not isinstance(g, Polygon) for p in getattr(g, "geoms", [])
              if isinstance(p, Polygon)]
    if not polys:
        return None
    if board is not None:
        return max(polys, key=lambda p: (p.intersection(board).area, p.area))
    return max(polys, key=lambda p: p.area)


def fit_floor_polygon(
    mask: np.ndarray,
    camera: Camera,
    *,
    board_polygon_m=None,
    max_distance_m: float = 12.0,
    simplify_m: float = 0.02,
    simplify_px: float = 1.5,
    horizon_margin_deg: float = 3.0,
    min_area_m2: float = 0.25,
    min_hole_area_m2: float = 0.01,
    border_tol_px: float = 2.0,
    segmenter: str = "unknown",
) -> Floor:
    """The metric floor polygon of a floor mask, with typed exterior edges.

    Parameters
    ----------
    mask : ndarray of shape (H, W), bool
        Floor pixels; ``(W, H)`` must equal ``camera.size_wh``.
    camera : Camera
        The calibrated camera of the photo.
    board_polygon_m : shapely Polygon or ndarray of shape (k, 2), optional
        The board on the floor (floor frame, metres). The region that holds it
        is kept; without it, the largest region.
    max_distance_m : float
        Floor farther than this from the camera's foot point is cut off.
    simplify_m : float
        Simplification tolerance in metres.
    simplify_px : float
        Simplification tolerance in pixels, applied to the contour before it
        is projected: far away one pixel spans decimetres, and the mask's
        pixel steps should not become wall corners.
    horizon_margin_deg : float
        Rays less than this far below the horizon are cut off.
    min_area_m2 : float
        A floor polygon smaller than this raises :class:`NoFloorFound`.
    min_hole_area_m2 : float
        Holes smaller than this are filled.
    border_tol_px : float
        Edges within this many pixels of the image frame are ``image_border``.
    segmenter : str
        Name of the segmenter that made ``mask`` (recorded in the result).

    Returns
    -------
    Floor
        Counter-clockwise exterior, holes for obstacles, one edge type per
        exterior edge.

    Raises
    ------
    NoFloorFound
        No region holds the board, or the floor is smaller than ``min_area_m2``.
    ValueError
        ``mask`` does not match ``camera.size_wh``, the camera is not above
        the floor, or a setting is out of range.

    Examples
    --------
    >>> R = np.array([[1, 0, 0], [0, -0.6, -0.8], [0, 0.8, -0.6]])  # pitched down about 37 degrees
    >>> T = np.eye(4); T[:3, :3] = R; T[:3, 3] = -R @ [0, 0, 1.5]
    >>> cam = Camera(np.array([[400, 0, 320], [0, 400, 240], [0, 0, 1.0]]), np.zeros(5), (640, 480), T, "t")
    >>> m = np.zeros((480, 640), bool); m[200:, :] = True
    >>> floor = fit_floor_polygon(m, cam)
    >>> sorted(set(floor.edge_types))
    ['image_border', 'wall']
    """
    m = np.asarray(mask)
    W, H = camera.size_wh
    _check_fit_inputs(m, camera, max_distance_m, simplify_m, horizon_margin_deg)
    m = m.astype(bool)
    board = None
    if board_polygon_m is not None:
        board = board_polygon_m if isinstance(board_polygon_m, Polygon) else Polygon(np.asarray(board_polygon_m))

    radius_m = cut_radius_m(camera, max_distance_m, horizon_margin_deg)
    q = depression_sine_map(camera, (H, W))
    h = camera.height_m
    valid = q >= h / math.hypot(h, radius_m)
    floor_any = m & (q > 0)
    region = m & valid

    comp = _floor_component(region, board, camera, radius_m)

    contours, hierarchy = cv2.findContours(comp, cv2.RETR_CCOMP, cv2.CHAIN_APPROX_NONE)
    hier = hierarchy[0]
    outer = [i for i in range(len(contours)) if hier[i][3] < 0]
    top = max(outer, key=lambda i: cv2.contourArea(contours[i]))
    ext_uv = _ring_px(contours[top], simplify_px)
    ext_xy = _to_floor(ext_uv, camera, radius_m)
    ref_xy = [ext_xy]
    ref_border = [_border_flags(ext_uv, ext_xy, camera, (H, W), radius_m, border_tol_px)]
    ref_occ = [_exterior_occluder_flags(ext_uv, floor_any, valid, camera)]

    poly = shapely.make_valid(Polygon(ext_xy))
    poly = _largest_polygon(poly, board)
    if poly is None:
        raise NoFloorFound("the floor region collapses to nothing on the floor plane; is the board lying on the floor?")
    poly = _cut_holes(poly, [contours[i] for i in range(len(contours)) if hier[i][3] == top], camera, radius_m,
                      simplify_px, min_hole_area_m2, (ref_xy, ref_border, ref_occ))
    poly = _largest_polygon(poly, board)
    if poly is None:
        raise NoFloorFound("the floor region around the board is covered by obstacles; is the board lying on the floor?")
    if simplify_m > 0:
        simple = _largest_polygon(shapely.make_valid(poly.simplify(simplify_m, preserve_topology=True)), board)
        poly = simple if simple is not None else poly
    poly = orient(Polygon(poly.exterior.coords, [r.coords for r in poly.interiors
                                                   if Polygon(r).area >= min_hole_area_m2]), 1.0)
    if poly.area < min_area_m2:
        raise NoFloorFound(
            f"the floor region is {poly.area:.2f} m^2, under the minimum of {min_area_m2} m^2; "
            "is the board lying on the floor, with free floor around it?"
        )
    if board is not None and poly.intersection(board).area < 0.5 * board.area:
        raise NoFloorFound("the floor mask holds no region around the board; is the board lying on the floor?")
    types = _edge_types(poly, np.concatenate(ref_xy), np.concatenate(ref_border), np.concatenate(ref_occ))
    return Floor(polygon=poly, edge_types=types, segmenter=segmenter)



def _check_fit_inputs(m, camera, max_distance_m, simplify_m, horizon_margin_deg):
    """ValueError when :func:`fit_floor_polygon`'s mask, camera or settings cannot be used."""
    W, H = camera.size_wh
    if m.ndim != 2:
        raise ValueError(f"`mask` must have shape (H, W), got {m.shape}")
    if m.shape != (H, W):
        raise ValueError(
            f"`mask` has shape {m.shape} but the camera was calibrated for {W}x{H} (size_wh); "
            "segment the image at the camera's resolution or rescale the camera first"
        )
    if camera.height_m <= 0:
        raise ValueError(f"the camera is {camera.height_m:.3f} m above the floor; `cam_from_floor` must put it above z = 0")
    if max_distance_m <= 0 or simplify_m < 0 or not 0 < horizon_margin_deg < 90:
        raise ValueError(
            f"need max_distance_m > 0, simplify_m >= 0 and 0 < horizon_margin_deg < 90; got "
            f"{max_distance_m}, {simplify_m}, {horizon_margin_deg}"
        )


def _floor_component(region, board, camera, radius_m):
    """The 8-connected region of ``region`` (H, W) bool that holds the board (the largest without one), as uint8."""
    H, W = region.shape
    n, labels, stats, _ = cv2.connectedComponentsWithStats(region.astype(np.uint8), connectivity=8)
    if board is not None:
        bpx = _board_pixels(board, camera, (H, W))
        if not bpx.any():
            raise NoFloorFound("the board lies outside the image; check `board_polygon_m` and the camera")
        counts = np.bincount(labels[bpx], minlength=n)
        counts[0] = 0
        keep = int(np.argmax(counts))
        if counts[keep] < 0.5 * bpx.sum():
            raise NoFloorFound(
                "the floor mask holds no region around the board; is the board lying on the floor? "
                f"({100.0 * counts[keep] / bpx.sum():.0f} % of the board's pixels are floor)"
            )
    else:
        if n <= 1:
            raise NoFloorFound(
                f"the floor mask holds no floor within {radius_m:.1f} m of the camera; "
                "is the floor in view, below the horizon?"
            )
        keep = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    return (labels == keep).astype(np.uint8)


def _exterior_occluder_flags(ext_uv, floor_any, valid, camera):
    """:func:`_occluder_flags` of the exterior ring ``ext_uv`` (n, 2) px, on a copy at most 1024 px on its long side."""
    H, W = floor_any.shape
    n_cam = camera.R[:, 2]
    line = np.linalg.inv(camera.K).T @ n_cam  # floor pixels have line . (u, v, 1) < 0
    toward_horizon = line[:2] / max(np.linalg.norm(line[:2]), 1e-12)
    if np.linalg.norm(line[:2]) < 1e-12:
        toward_horizon = np.array([0.0, -1.0])
    # the occluder test looks far across the image: run it on a copy at most 1024 px on its long side
    sc = min(1.0, 1024.0 / max(H, W))
    if sc < 1.0:
        size = (max(2, int(round(W * sc))), max(2, int(round(H * sc))))
        fa = cv2.resize(floor_any.view(np.uint8), size, interpolation=cv2.INTER_NEAREST).view(bool)
        va = cv2.resize(valid.view(np.uint8), size, interpolation=cv2.INTER_NEAREST).view(bool)
        sx, sy = size[0] / W, size[1] / H
        ring_s = (ext_uv + 0.5) * [sx, sy] - 0.5
    else:
        fa, va, ring_s = floor_any, valid, ext_uv
    return _occluder_flags(ring_s, fa, va, toward_horizon)


def _cut_holes(poly, hole_contours, camera, radius_m, simplify_px, min_hole_area_m2, refs):
    """``poly`` less the holes (on the floor plane) of ``hole_contours`` of at least ``min_hole_area_m2``.

    Each hole cut adds its ring to ``refs`` (the lists of ring points, border
    flags and occluder flags the edge types are read from): not on the
    border, occluder.
    """
    ref_xy, ref_border, ref_occ = refs
    for contour in hole_contours:
        if len(contour) < 3:
            continue
        hole_uv = _ring_px(contour, simplify_px)
        hole_xy = _to_floor(hole_uv, camera, radius_m)
        hole = shapely.make_valid(Polygon(hole_xy))
        if hole.area >= min_hole_area_m2:
            poly = poly.difference(hole)
            ref_xy.append(hole_xy)
            ref_border.append(np.zeros(len(hole_xy), bool))
            ref_occ.append(np.ones(len(hole_xy), bool))
    return poly

_SEGMENTERS: dict = {}


_CARD_MODELS: dict = {}


def _card_model_path(card):
    """The model file a card names, the card read once per process while its file stays the same.

    Raises what :func:`models.onnx.load_card` raises for a bad or missing card.
    """
    from models.onnx import load_card

    stamp = file_stamp(card)
    path = _CARD_MODELS.get(stamp)
    if path is None:
        path = load_card(card).model_path
        _CARD_MODELS.clear()
        _CARD_MODELS[stamp] = path
    return path


def _cached_segmenter(get_segmenter, name: str, kw: dict):
    """``get_segmenter(name, **kw)``, built once per process for the same model card and model file.

    Building the ONNX segmenter loads the model into a new onnxruntime
    session (tens of milliseconds, more on a busy machine); a batch worker
    runs many photos with one. The key holds the card's and the model
    file's path, modification time and size, so a retrained model is loaded
    again. Segmenting keeps no state between photos (onnxruntime sessions
    may be shared).
    """
    from models.onnx import DEFAULT_CARD

    card = kw.get("card", DEFAULT_CARD)
    stamps: tuple = ()
    if name in ("onnx", "auto"):
        try:
            model = _card_model_path(card)
        except Exception:  # a bad card: let the segmenter itself say what is wrong
            return get_segmenter(name, **kw)
        stamps = (file_stamp(card), file_stamp(model))
        if name == "auto" and "card" not in kw:
            from models.ade20k import find_network

            net = find_network()  # installing or removing the network changes what auto runs
            stamps += (file_stamp(net) if net is not None else None,)
    if name == "ade20k":
        from models.ade20k import find_network

        net = find_network()
        stamps = (file_stamp(net) if net is not None else None,)
    key = (name, stamps, tuple(sorted(kw.items())))
    seg = _SEGMENTERS.get(key)
    if seg is None:
        seg = get_segmenter(name, **kw)
        _SEGMENTERS.clear()  # one at a time: a process rarely switches models
        _SEGMENTERS[key] = seg
    return seg


def segment_floor(rgb: np.ndarray, camera: Camera | None = None, board=None, *, segmenter: str = "auto",
                  model_card=None, ground: str = "indoor", refuse_no_floor: bool = True):
    """Segment the floor of a photo with the named segmenter and the board's priors.

    Parameters
    ----------
    rgb : ndarray of shape (H, W, 3), uint8
    camera : Camera or None
        With a camera: the horizon prior (nothing beyond it is floor); with a
        board as well: the board and its margin are sure floor. None: no priors.
    board : pipeline.scene.Board or None
    segmenter : str
        Registry name (``auto``, ``onnx``, ``grabcut``).
    model_card : str or Path or None
        Model card of the network for ``onnx`` and ``auto`` (the shipped one by default).
    ground : {"indoor", "outdoor", "auto"}
        With the pretrained scene parser (``auto`` when it is installed, or
        ``ade20k``): the container is the floor (indoor, the default), the
        outdoor ground, or outdoor when the photo shows ground and sky but no floor.
    refuse_no_floor : bool
        Raise :class:`~pipeline.errors.NoFloorFound` when the scene parser
        sees no floor (naming what it saw instead).

    Returns
    -------
    models.segment.Segmentation
        ``segmenter`` says which ran (``"onnx+grabcut"``, ``"onnx"``,
        ``"grabcut"``); for ``auto``, ``info["auto"]`` says why.

    Raises
    ------
    models.errors.SegmenterError
        For an unknown segmenter, a model card given to ``grabcut``, or a bad card.
    NoFloorFound
        When the scene parser sees no floor (or no ground outdoors) in the photo.
    """
    from models.errors import UnknownSegmenter
    from models.segment import get_segmenter

    kw = {}
    if model_card is not None:
        if segmenter not in ("onnx", "auto"):
            raise UnknownSegmenter(
                f"a model card ({model_card}) only applies to the onnx and auto segmenters, not {segmenter!r}; "
                "drop --segmenter-model or pass --segmenter onnx"
            )
        _card_model_path(model_card)  # a card the user names must exist and be valid (auto falls back only for the model file)
        kw["card"] = model_card
    if segmenter in ("auto", "ade20k") and ground != "indoor":
        kw["ground"] = ground
    seg = _cached_segmenter(get_segmenter, segmenter, kw)
    priors = None
    if camera is not None:
        priors = floor_priors(camera, board)
    res = seg.segment(rgb, priors)
    no_floor = (res.info.get("room") or {}).get("no_floor")
    if refuse_no_floor and no_floor:
        raise NoFloorFound(f"{no_floor}; take the photo so that the floor around the board fills a good part of it"
                           + (" (or pass --ground outdoor for a photo outside)" if "no floor" in no_floor else ""))
    return res


def explain_missing_board(rgb: np.ndarray, error: BaseException, *, ground: str = "indoor") -> None:
    """Add to the board's error what the installed scene parser sees, when it sees no floor (or ground).

    For a photo whose board was not found, that it shows no floor at all is
    worth saying; the error keeps its class (the board check still comes
    first), its message gains "; the scene parser sees no floor either: the
    photo shows wall 61 %, building 30 %". Does nothing when the network is
    not installed or sees floor.
    """
    from models.ade20k import find_network
    from models.segment import get_segmenter

    if find_network() is None:
        return
    seg = _cached_segmenter(get_segmenter, "ade20k", {"ground": ground} if ground != "indoor" else {})
    no_floor = seg.segment(rgb, None).info["room"]["no_floor"]
    if no_floor:
        what = no_floor.split(": ", 1)[1]
        thing = "ground" if no_floor.startswith("no ground") else "floor"
        error.args = (f"{error}; the scene parser sees no {thing} either: {what}",)
