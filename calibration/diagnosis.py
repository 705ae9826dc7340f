"""Why a board was not found, or why a found one cannot be used: the errors of :func:`calibration.detect_corners`.

A second board of the same size in view (:class:`MultipleBoards`), a board
found only with its grey levels inverted (:class:`NoWhiteBorder`), and, when
no board of the given size was found, a search for boards of other sizes
that tells a cut-off board (:class:`BoardCutOff`) from one of another size
(:class:`WrongBoardSize`) and from none at all (:class:`CheckerboardNotFound`).
"""

from __future__ import annotations

import os
import time

import cv2
import numpy as np

from .detectors import _CLASSIC_FLAGS, _SB_FLAGS, DETECTORS, _resize, _run_detectors, _stretch, _to_full
from .errors import BoardCutOff, CheckerboardNotFound, MultipleBoards, NoWhiteBorder, WrongBoardSize
from .grid_checks import (_board_quad_px, _is_board_grid, _is_checker_grid, _pattern_continues, _sample, _square_px,
                          homography_residual_px)

#: Longest side of the copy the size search for error messages runs on, and
#: the time it may take (on top of ``time_budget_s``; calls already started finish).
_DIAGNOSE_SIDE_PX = 800
_DIAGNOSE_BUDGET_S = 1.5
#: ``cv2.checkChessboard`` misses boards whose squares are smaller than this on
#: the copy it looks at; the second-board check then also looks at a copy
#: enlarged by ``_GATE_UPSCALE``.
_GATE_MIN_SQUARE_PX = 20.0
_GATE_UPSCALE = 2.0
#: A partial grid of the size search whose corners a homography misses by more
#: than this many squares (RMS) is a lattice of unrelated corners, not a board.
_MAX_PART_RESIDUAL_SQUARES = 0.1
#: Seeds of the SB ``CALIB_CB_LARGER`` search besides the board's own size:
#: a 4x4 seed grows into the visible part of a cut-off board where 3x3 may not.
_LARGER_SEEDS = ((4, 4), (3, 3))


def _name_part(name):
    return f" in {os.path.basename(str(name))}" if name else ""


def _check_single_board(small, s, gray, spec, corners, name, deadline, stretch_v=1.0):
    """Raise MultipleBoards when a second board of the same size is in view.

    The found board, with its margin, is painted over on the search copy.
    ``cv2.checkChessboard`` (milliseconds) then says whether another board may
    be there; it misses boards of small squares, so when the found board's
    squares are under 20 px on the search copy it also looks at a copy
    enlarged twice (and, for a board found on a vertically stretched copy, at
    that stretch). Only where it says yes do the detectors look for the
    second board, on that copy.
    """
    grid = (corners.reshape(spec.rows, spec.cols, 2) + 0.5) * s - 0.5
    masked = small.copy()
    quad = _board_quad_px(grid, 2.2)
    cv2.fillConvexPoly(masked, np.round(quad).astype(np.int32), int(np.median(small)))
    h, w = masked.shape
    variants = [(1.0, 1.0)]
    if stretch_v > 1.0:
        variants.append((1.0, float(stretch_v)))
    if _square_px(grid) < _GATE_MIN_SQUARE_PX:
        variants += [(_GATE_UPSCALE, _GATE_UPSCALE * sv) for _, sv in list(variants)]
    others, searched = [], set()
    for fx, fy in variants:
        if (fx, fy) != (1.0, 1.0) and time.perf_counter() > deadline + 1.0:
            break
        img = masked if (fx, fy) == (1.0, 1.0) else cv2.resize(
            masked, (round(w * fx), round(h * fy)), interpolation=cv2.INTER_LINEAR)
        if not cv2.checkChessboard(img, spec.pattern_size):
            continue
        # the detectors find small squares the gate misses: try the copy without the enlargement first
        tries = [(1.0, fy / fx)] + ([(fx, fy)] if fx != 1.0 else [])
        for j, (tx, ty) in enumerate(tries):
            if (tx, ty) in searched or (j > 0 and time.perf_counter() > deadline + 1.0):
                continue
            searched.add((tx, ty))
            im = img if (tx, ty) == (fx, fy) else masked if ty == 1.0 else _stretch(masked, 1.0, ty)[0]
            scale = (s * im.shape[1] / w, s * im.shape[0] / h)
            budget = max(deadline, time.perf_counter() + 1.0)
            if tx == 1.0:
                cands = _run_detectors(im, scale, spec, budget, DETECTORS, mode="stretched")
            else:  # the enlarged copy: only its windows where the gate says yes (a whole tiled floor takes seconds)
                cands = _detect_in_windows(im, scale, spec, budget, (w, h), _GATE_MIN_SQUARE_PX * tx)
            others = [c for _, c in cands if _is_board_grid(gray, c.reshape(spec.rows, spec.cols, 2))]
            if others:
                break
        if others:
            break
    if not others:
        return
    centres = [corners.mean(axis=0), others[0].mean(axis=0)]
    raise MultipleBoards(
        f"found two {spec.name} boards{_name_part(name)}, centred near ({centres[0][0]:.0f}, {centres[0][1]:.0f}) and "
        f"({centres[1][0]:.0f}, {centres[1][1]:.0f}) px: the floor frame would be ambiguous; leave one board in view "
        "(remove or cover the others) and take the photo again",
        centres,
    )


def _detect_in_windows(img, scale, spec, deadline, window_wh, square_px):
    """Run the detectors on the windows of ``img`` where ``cv2.checkChessboard`` says a board may be.

    The caller has passed the whole of ``img`` through that gate.

    The windows are at least ``window_wh`` (the plain search copy's size) and
    twice the size of a board of squares of ``square_px`` with four squares of
    margin, at half-window steps, so any such board lies wholly inside one of
    them (a second board of larger squares passes the gate on the plain copy).
    Detectors on a few windows cost a fraction of a search of the whole
    enlarged copy, which a tiled floor makes slow; and a tiled floor's quads,
    spread over the whole copy, pass the gate there when no window holds a
    board. Corners come back at full resolution, as from :func:`_run_detectors`.
    """
    H, W = img.shape
    side = 2.0 * (max(spec.cols, spec.rows) + 1 + 4) * square_px
    tw, th = min(W, max(int(window_wh[0]), int(side))), min(H, max(int(window_wh[1]), int(side)))
    if (tw, th) == (W, H):  # one window, the whole copy, which the caller's gate has passed
        return _run_detectors(img, scale, spec, deadline, DETECTORS, mode="stretched")
    xs = sorted({*range(0, W - tw + 1, max(1, tw // 2)), W - tw})
    ys = sorted({*range(0, H - th + 1, max(1, th // 2)), H - th})
    fired = [(x, y) for y in ys for x in xs if cv2.checkChessboard(img[y:y + th, x:x + tw], spec.pattern_size)]
    sxy = np.asarray(scale, dtype=np.float64).reshape(-1)
    for k, (x, y) in enumerate(fired):
        if k > 0 and time.perf_counter() > deadline:
            break
        found = _run_detectors(np.ascontiguousarray(img[y:y + th, x:x + tw]), scale, spec, deadline, DETECTORS,
                               mode="stretched")
        if found:
            return [(d, c + np.array([x, y], np.float64) / sxy) for d, c in found]
    return []


def _check_white_border(small, s, gray, spec, name):
    """Raise NoWhiteBorder when the board is found only with its grey levels inverted.

    A board whose outer squares touch a dark floor has no edge the detectors
    can find; inverted, the dark floor becomes the white margin such a board
    lacks, and the classic detector finds it. The ring of the margin, in the
    photo, must then be dark (as dark as the black squares) to confirm.
    """
    inv = 255 - small
    ok, c = cv2.findChessboardCorners(inv, spec.pattern_size, flags=_CLASSIC_FLAGS)
    if not ok:
        return
    c = _to_full(c, s)
    grid = c.reshape(spec.rows, spec.cols, 2)
    if not _is_checker_grid(255 - gray, grid):
        return
    rows, cols = grid.shape[:2]
    gx, gy = np.meshgrid(np.arange(cols, dtype=np.float64), np.arange(rows, dtype=np.float64))
    H, _ = cv2.findHomography(np.stack([gx.ravel(), gy.ravel()], 1), grid.reshape(-1, 2), 0)
    cx, cy = np.meshgrid(np.arange(cols - 1) + 0.5, np.arange(rows - 1) + 0.5)
    cells = _sample(gray, H, np.stack([cx.ravel(), cy.ravel()], 1))
    dark, light = np.percentile(cells, 25), np.percentile(cells, 75)
    ring = np.concatenate([
        np.stack([np.arange(-1, cols + 1, dtype=np.float64), np.full(cols + 2, y)], 1) for y in (-1.5, rows + 0.5)
    ] + [np.stack([np.full(rows + 2, x), np.arange(-1, rows + 1, dtype=np.float64)], 1) for x in (-1.5, cols + 0.5)])
    margin = _sample(gray, H, ring)
    if np.all(np.isnan(margin)) or np.nanmedian(margin) > 0.5 * (dark + light):
        return
    raise NoWhiteBorder(
        f"the {spec.name} board{_name_part(name)} has no white border: its outer squares touch a dark floor "
        f"(grey {np.nanmedian(margin):.0f} around it, its white squares {light:.0f}), so its edge cannot be found; "
        "print it with a white margin of at least one square (`arlayout board` does) or lay it on white paper"
    )


def _sb_size(img, pattern, flags=_SB_FLAGS | cv2.CALIB_CB_LARGER):
    """Size (cols, rows) and corners of the board SB finds with ``CALIB_CB_LARGER``, or None."""
    try:
        ok, c, meta = cv2.findChessboardCornersSBWithMeta(img, pattern, flags)
    except cv2.error:
        return None
    if not ok or c is None or meta is None:
        return None
    rows, cols = meta.shape[:2]
    c = np.asarray(c, dtype=np.float64).reshape(-1, 2)
    if c.shape[0] != rows * cols:
        return None
    return (cols, rows), c


def _grow(img, size, c):
    """Grow a partial board ``size``/``c`` by the checker rings that continue beyond it; verify with the classic detector."""
    grid = c.reshape(size[1], size[0], 2)
    ext = _pattern_continues(img, grid)
    if ext is None or not any(ext):
        return None
    guess = (size[0] + ext[0] + ext[1], size[1] + ext[2] + ext[3])
    for g in (guess, (guess[1], guess[0])):
        ok, c2 = cv2.findChessboardCorners(img, g, flags=_CLASSIC_FLAGS)
        if ok:
            c2 = np.asarray(c2, dtype=np.float64).reshape(-1, 2)
            if _is_board_part(img, g, c2):
                return g, c2
    return None


def _is_board_part(img, size, c) -> bool:
    """True when corners ``c`` of a ``size`` (cols, rows) grid alternate like a checker and fit a plane homography.

    The homography test (RMS residual at most 0.1 square) rejects lattices of
    unrelated corners (window frames, cars, railings) that the SB detector
    can return as small grids and whose few cells happen to alternate.
    """
    cols, rows = size
    grid = np.asarray(c, dtype=np.float64).reshape(rows, cols, 2)
    if not _is_checker_grid(img, grid):
        return False
    gx, gy = np.meshgrid(np.arange(cols, dtype=np.float64), np.arange(rows, dtype=np.float64))
    res = homography_residual_px(grid.reshape(-1, 2), np.stack([gx.ravel(), gy.ravel()], 1))
    return bool(res <= _MAX_PART_RESIDUAL_SQUARES * max(_square_px(grid), 1.0))


def _search_sizes(img, spec, deadline):
    """Boards of any size on ``img``: (size, corners) pairs, validated as checker grids.

    Order: the classic detector on the four sizes one off ``spec`` (cheap and
    exact), then SB with ``CALIB_CB_LARGER`` seeded with ``spec``, a 4x4 and
    a 3x3 pattern (finds larger boards and parts of cut-off ones; a part is
    grown by the checker rings that continue beyond it), then the classic detector
    on sizes up to two off. Stops once a board at least as large as ``spec``
    is found or ``deadline`` has passed.
    """
    found: list[tuple[tuple[int, int], np.ndarray]] = []

    def covers():
        return any(f[0][0] * f[0][1] >= spec.n_corners for f in found)

    def classic(deltas):
        for dc, dr in deltas:
            if time.perf_counter() > deadline:
                return
            size = (spec.cols + dc, spec.rows + dr)
            if min(size) < 3:
                continue
            ok, c = cv2.findChessboardCorners(img, size, flags=_CLASSIC_FLAGS)
            if ok:
                c = np.asarray(c, dtype=np.float64).reshape(-1, 2)
                if _is_board_part(img, size, c):
                    found.append((size, c))
                    return

    near = [(1, 0), (-1, 0), (0, 1), (0, -1)]
    classic(near)
    if covers():
        return found
    for seed in (spec.pattern_size, *_LARGER_SEEDS):
        if time.perf_counter() > deadline:
            break
        r = _sb_size(img, seed)
        if r is not None and _is_board_part(img, *r):
            found.append(r)
            g = _grow(img, *r)
            if g is not None:
                found.append(g)
            if covers():
                return found
    far = sorted(
        ((dc, dr) for dc in range(-2, 3) for dr in range(-2, 3) if (dc, dr) != (0, 0) and (dc, dr) not in near),
        key=lambda d: (abs(d[0]) + abs(d[1]), d),
    )
    classic(far)
    return found


def _as_given(size, spec):
    """``size`` or its transpose, whichever is closer to the counts the user gave."""
    a, b = size
    return (a, b) if abs(a - spec.cols) + abs(b - spec.rows) <= abs(b - spec.cols) + abs(a - spec.rows) else (b, a)


def _diagnose(small, s, spec, name, deadline):
    """Work out why the board was not found and raise the matching error.

    The size search runs on an 800 px copy first, then on the search copy
    itself when that is larger (small boards in large photos).
    """
    img, _ = _resize(small, _DIAGNOSE_SIDE_PX)
    found = _search_sizes(img, spec, deadline)
    if not found and img.shape != small.shape:
        img = small
        found = _search_sizes(img, spec, deadline)
    h, w = img.shape
    where = _name_part(name)
    if not found:
        raise CheckerboardNotFound(
            f"found 0 of {spec.name} inner corners{where}; is the whole board in view, with a white border? "
            "(a board of COLSxROWS inner corners has COLS+1 by ROWS+1 squares)"
        )
    (fc, fr), c = max(found, key=lambda f: f[0][0] * f[0][1])
    grid = c.reshape(fr, fc, 2)
    sq = max(_square_px(grid), 1.0)
    margin = float(np.min([c[:, 0].min(), c[:, 1].min(), w - 1 - c[:, 0].max(), h - 1 - c[:, 1].max()]))
    covers = (fc >= spec.cols and fr >= spec.rows) or (fc >= spec.rows and fr >= spec.cols)
    if not covers and margin >= 2.0 * sq:
        # a part whose checker pattern goes on up to the image edge is cut off, however far its corners are from it
        cont = _pattern_continues(img, grid, with_edges=True)
        if cont is not None and any(cont[1]):
            margin = 0.0
    if not covers and margin >= 2.0 * sq and fc * fr < 0.5 * spec.n_corners:
        raise CheckerboardNotFound(
            f"found 0 of {spec.name} inner corners{where} (only a {fc}x{fr} patch of squares was recognised); "
            "is the whole board in view, evenly lit, with a white border, and is --board right?"
        )
    if not covers and margin < 2.0 * sq:
        pc, pr = _as_given((fc, fr), spec)
        raise BoardCutOff(
            f"found {fc * fr} of {spec.name} inner corners{where} (a {pc}x{pr} part of the board) running off "
            "the image edge: re-frame so the whole board, with its white border, is in view"
        )
    fc, fr = _as_given((fc, fr), spec)
    raise WrongBoardSize(
        f"no {spec.name} board{where}, but a {fc}x{fr} board was found: pass --board {fc}x{fr}",
        (fc, fr),
    )


def _raise_larger(small, s, spec, name, ext, deadline):
    """The detected corners are part of a larger board: find its size and raise WrongBoardSize."""
    img, _ = _resize(small, _DIAGNOSE_SIDE_PX)
    found = [f for f in _search_sizes(img, spec, deadline) if f[0][0] * f[0][1] > spec.n_corners]
    where = _name_part(name)
    if found:
        fc, fr = _as_given(max(found, key=lambda f: f[0][0] * f[0][1])[0], spec)
        msg = f"no {spec.name} board{where}, but a {fc}x{fr} board was found: pass --board {fc}x{fr}"
    else:  # the larger board could not be confirmed: give the estimate from the rings
        fc, fr = _as_given((spec.cols + ext[0] + ext[1], spec.rows + ext[2] + ext[3]), spec)
        msg = (
            f"no {spec.name} board{where}, but the checker pattern continues beyond the {spec.name} corners "
            f"found (a board of about {fc}x{fr}): count the inner corners and pass --board COLSxROWS"
        )
    raise WrongBoardSize(msg, (fc, fr))
