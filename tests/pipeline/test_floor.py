"""Floor mask to metric floor polygon: geometry, holes, edge types, cuts, errors."""

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import shapely.geometry
from shapely.geometry import Polygon, box

from pipeline.errors import NoFloorFound
from pipeline.floor import backproject_to_floor, cut_radius_m, depression_sine_map, fit_floor_polygon
from pipeline.scene import Camera, Floor

W, H = 640, 480


def make_camera(pitch_down_deg=45.0, height_m=1.5, foot_xy=(0.0, -2.0), f=500.0, dist=(0, 0, 0, 0, 0), size_wh=(W, H)):
    """A camera at ``foot_xy`` and ``height_m``, looking along floor +y, pitched down."""
    p = math.radians(pitch_down_deg)
    x_c = np.array([1.0, 0.0, 0.0])
    z_c = np.array([0.0, math.cos(p), -math.sin(p)])
    y_c = np.cross(z_c, x_c)
    R = np.stack([x_c, y_c, z_c])
    C = np.array([foot_xy[0], foot_xy[1], height_m])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = -R @ C
    K = np.array([[f, 0, size_wh[0] / 2 - 0.5], [0, f, size_wh[1] / 2 - 0.5], [0, 0, 1]])
    return Camera(K, np.array(dist, float), size_wh, T, "test")


def rasterise(camera, poly_m, holes_m=()):
    """The image mask of a floor polygon (and holes) seen by ``camera``."""
    def px(ring):
        ring = np.asarray(ring, float)
        dense = np.concatenate([np.linspace(ring[i], ring[(i + 1) % len(ring)], 200, endpoint=False) for i in range(len(ring))])
        uv = camera.project(np.c_[dense, np.zeros(len(dense))])
        return np.round(uv * 16).astype(np.int32).reshape(-1, 1, 2)

    m = np.zeros((camera.size_wh[1], camera.size_wh[0]), np.uint8)
    cv2.fillPoly(m, [px(poly_m)], 1, shift=4)
    for hole in holes_m:
        cv2.fillPoly(m, [px(hole)], 0, shift=4)
    return m.astype(bool)


def poly_iou(a, b):
    return a.intersection(b).area / a.union(b).area


RECT = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.5), (-1.0, 1.5)]  # 1 m to 3.5 m in front of the camera


def types_near(floor, point_xy, radius_m=0.15):
    """Types of the exterior edges that pass within ``radius_m`` of a floor point."""
    xy = np.asarray(floor.polygon.exterior.coords)
    p = shapely.geometry.Point(point_xy)
    return {t for t, a, b in zip(floor.edge_types, xy[:-1], xy[1:]) if shapely.geometry.LineString([a, b]).distance(p) < radius_m}


def test_backprojection_inverts_projection():
    cam = make_camera(dist=(-0.05, 0.01, 0.001, -0.001, 0.0))
    rng = np.random.default_rng(0)
    pts = np.c_[rng.uniform(-1, 1, 50), rng.uniform(-0.5, 2, 50), np.zeros(50)]
    uv = cam.project(pts)
    np.testing.assert_allclose(backproject_to_floor(uv, cam), pts[:, :2], atol=1e-5)


def test_depression_sine_is_zero_on_the_horizon():
    cam = make_camera(pitch_down_deg=10.0)
    q = depression_sine_map(cam, (H, W))
    v_h = cam.K[1, 2] - cam.K[1, 1] * math.tan(math.radians(10.0))  # horizon row at the centre column
    col = q[:, W // 2]
    assert col[0] < 0 < col[-1]
    v0 = np.interp(0.0, col, np.arange(H))
    assert abs(v0 - v_h) < 0.5
    np.testing.assert_allclose(col[int(cam.K[1, 2])], math.sin(math.radians(10.0)), atol=2e-3)


def test_rectangle_mask_gives_the_metric_rectangle():
    cam = make_camera()
    floor = fit_floor_polygon(rasterise(cam, RECT), cam, segmenter="grabcut")
    assert isinstance(floor, Floor)
    assert floor.segmenter == "grabcut"
    truth = Polygon(RECT)
    assert poly_iou(floor.polygon, truth) > 0.97
    assert abs(floor.polygon.area / truth.area - 1) < 0.03
    assert len(floor.polygon.exterior.coords) - 1 <= 12  # simplified to a few vertices
    assert floor.polygon.exterior.is_ccw
    # the far edge and the sides meet what rises from the floor; the near edge faces the camera
    assert types_near(floor, (0.0, 1.5)) == {"wall"}
    assert types_near(floor, (-1.0, 0.25)) == {"wall"}
    assert types_near(floor, (0.0, -1.0)) == {"occluder"}


def test_distorted_camera_gives_the_same_rectangle():
    cam = make_camera(dist=(-0.12, 0.03, 0.0, 0.0, 0.0))
    floor = fit_floor_polygon(rasterise(cam, RECT), cam)
    assert poly_iou(floor.polygon, Polygon(RECT)) > 0.97


def test_holes_are_kept_and_tiny_ones_dropped():
    cam = make_camera()
    hole = [(-0.2, 0.0), (0.2, 0.0), (0.2, 0.4), (-0.2, 0.4)]
    speck = [(0.6, 0.8), (0.65, 0.8), (0.65, 0.85), (0.6, 0.85)]  # 25 cm^2, under min_hole_area_m2
    floor = fit_floor_polygon(rasterise(cam, RECT, [hole, speck]), cam)
    assert len(floor.polygon.interiors) == 1
    got = Polygon(floor.polygon.interiors[0])
    assert poly_iou(got, Polygon(hole)) > 0.85
    assert poly_iou(floor.polygon, Polygon(RECT, [hole])) > 0.96


def test_board_selects_its_region():
    cam = make_camera()
    left = [(-1.0, -0.5), (-0.3, -0.5), (-0.3, 1.0), (-1.0, 1.0)]
    right = [(0.1, -0.5), (1.0, -0.5), (1.0, 1.5), (0.1, 1.5)]  # larger
    mask = rasterise(cam, left) | rasterise(cam, right)
    board = box(-0.8, 0.0, -0.5, 0.3)
    floor = fit_floor_polygon(mask, cam, board_polygon_m=board)
    assert floor.polygon.contains(board)
    assert poly_iou(floor.polygon, Polygon(left)) > 0.95
    assert poly_iou(fit_floor_polygon(mask, cam).polygon, Polygon(right)) > 0.95  # largest without a board


def test_image_border_and_wall_edges():
    cam = make_camera()
    mask = np.zeros((H, W), bool)
    mask[200:, :] = True  # floor fills the image below row 200
    floor = fit_floor_polygon(mask, cam)
    xy = np.asarray(floor.polygon.exterior.coords)
    mid = (xy[:-1] + xy[1:]) / 2
    uv = cam.project(np.c_[mid, np.zeros(len(mid))])
    on_frame = (uv[:, 0] < 3) | (uv[:, 0] > W - 4) | (uv[:, 1] > H - 4)
    assert on_frame.any() and (~on_frame).any()
    for t, f, p in zip(floor.edge_types, on_frame, uv):
        assert t == ("image_border" if f else "wall"), (t, p)
    assert abs(uv[~on_frame, 1] - 199.5).max() < 1.5  # the wall edge is the mask's top row
    assert len(floor.wall_segments_m()) >= 1


def test_max_distance_cut():
    cam = make_camera(pitch_down_deg=8.0, foot_xy=(0.0, 0.0))
    q = depression_sine_map(cam, (H, W))
    mask = q > 0  # floor everywhere below the horizon
    floor = fit_floor_polygon(mask, cam, max_distance_m=5.0, horizon_margin_deg=1.0)
    r = np.linalg.norm(np.asarray(floor.polygon.exterior.coords) - cam.center_floor_m[:2], axis=1)
    assert r.max() <= 5.0 + 1e-9
    assert r.max() > 4.95
    # the cut arc is typed image_border, as are the image frame edges: nothing here is a wall
    assert set(floor.edge_types) == {"image_border"}
    assert types_near(floor, (0.0, 5.0)) == {"image_border"}
    # the horizon margin cuts too: with a far max distance, the disc radius is h / tan(margin)
    floor2 = fit_floor_polygon(mask, cam, max_distance_m=100.0, horizon_margin_deg=4.0)
    r2 = np.linalg.norm(np.asarray(floor2.polygon.exterior.coords) - cam.center_floor_m[:2], axis=1)
    assert abs(r2.max() - cut_radius_m(cam, 100.0, 4.0)) < 0.2
    assert cut_radius_m(cam, 100.0, 4.0) == pytest.approx(1.5 / math.tan(math.radians(4.0)))


def test_object_with_floor_behind_it_is_an_occluder():
    cam = make_camera()
    mask = np.zeros((H, W), bool)
    mask[150:, :] = True
    mask[260:360, :200] = False  # a sofa coming in from the left, with floor visible behind it
    floor = fit_floor_polygon(mask, cam)
    top_of_sofa = backproject_to_floor(np.array([[100.0, 259.0]]), cam)[0]
    bottom_of_sofa = backproject_to_floor(np.array([[100.0, 360.0]]), cam)[0]
    side_of_sofa = backproject_to_floor(np.array([[200.0, 310.0]]), cam)[0]
    back_wall = backproject_to_floor(np.array([[400.0, 150.0]]), cam)[0]
    assert types_near(floor, bottom_of_sofa, 0.03) == {"occluder"}
    assert types_near(floor, top_of_sofa, 0.03) == {"occluder"}
    assert "occluder" in types_near(floor, side_of_sofa, 0.03)
    assert types_near(floor, back_wall, 0.05) == {"wall"}


def test_no_floor_around_the_board():
    cam = make_camera()
    mask = rasterise(cam, [(0.3, -0.5), (1.0, -0.5), (1.0, 1.0), (0.3, 1.0)])
    with pytest.raises(NoFloorFound, match="the floor mask holds no region around the board; is the board lying on the floor"):
        fit_floor_polygon(mask, cam, board_polygon_m=box(-0.8, 0.0, -0.5, 0.3))
    with pytest.raises(NoFloorFound, match="the board lies outside the image"):
        fit_floor_polygon(mask, cam, board_polygon_m=box(20.0, 0.0, 20.3, 0.3))
    with pytest.raises(NoFloorFound, match="projects behind the camera"):
        fit_floor_polygon(mask, cam, board_polygon_m=box(-0.2, -4.5, 0.2, -4.0))


def test_empty_or_tiny_floor():
    cam = make_camera()
    with pytest.raises(NoFloorFound, match="holds no floor within 12.0 m of the camera"):
        fit_floor_polygon(np.zeros((H, W), bool), cam)
    tiny = rasterise(cam, [(0.0, 0.0), (0.3, 0.0), (0.3, 0.3), (0.0, 0.3)])
    with pytest.raises(NoFloorFound, match=r"the floor region is 0.09 m\^2, under the minimum of 0.25"):
        fit_floor_polygon(tiny, cam)
    # above the horizon only: nothing survives the cut
    sky = np.zeros((H, W), bool)
    sky[:5] = True
    with pytest.raises(NoFloorFound, match="holds no floor"):
        fit_floor_polygon(sky, make_camera(pitch_down_deg=5.0))


def test_argument_errors():
    cam = make_camera()
    with pytest.raises(ValueError, match=r"but the camera was calibrated for 640x480"):
        fit_floor_polygon(np.ones((240, 320), bool), cam)
    with pytest.raises(ValueError, match=r"`mask` must have shape \(H, W\)"):
        fit_floor_polygon(np.ones((H, W, 3), bool), cam)
    with pytest.raises(ValueError, match="need max_distance_m > 0"):
        fit_floor_polygon(np.ones((H, W), bool), cam, max_distance_m=0.0)
    below = make_camera(height_m=-1.0)
    with pytest.raises(ValueError, match="must put it above z = 0"):
        fit_floor_polygon(np.ones((H, W), bool), below)


def test_grabcut_mask_to_floor_end_to_end():
    """Render a floor rectangle with a board into a picture, segment it with GrabCut, fit the polygon."""
    from models.segment import Priors, get_segmenter

    cam = make_camera()
    rng = np.random.default_rng(1)
    floor_truth = Polygon([(-1.2, -1.2), (1.2, -1.2), (1.2, 2.5), (-1.2, 2.5)])
    fm = rasterise(cam, floor_truth.exterior.coords[:-1])
    img = np.empty((H, W, 3), np.float32)
    img[:] = (200, 205, 215)
    img[fm] = (120, 90, 60)
    img += rng.normal(0, 6, img.shape)
    board = box(-0.3, 0.0, 0.3, 0.4)
    bm = rasterise(cam, board.exterior.coords[:-1])
    img[bm] = 240
    img = np.clip(img, 0, 255).astype(np.uint8)
    ring = np.asarray(board.exterior.coords)[:-1]
    sure = cam.project(np.c_[ring, np.zeros(len(ring))])
    n_cam = cam.R[:, 2]
    horizon = np.linalg.inv(cam.K).T @ n_cam
    seg = get_segmenter("grabcut").segment(img, Priors(sure_floor_px=[sure], horizon=horizon, floor_side_sign=-1))
    floor = fit_floor_polygon(seg.mask, cam, board_polygon_m=board, segmenter=seg.segmenter)
    assert floor.segmenter == "grabcut"
    visible = floor_truth.intersection(fit_floor_polygon(fm, cam).polygon.buffer(0.05))
    assert poly_iou(floor.polygon, visible) > 0.95


def test_real_photo_of_a_board_on_a_lab_floor():
    """The book's photo of a 12x12 board on a glossy lab floor: calibrate, segment with GrabCut, fit the floor."""
    from models.segment import Priors, get_segmenter

    folder = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "learning-opencv3" / "birdseye"
    if not (folder / "IMG_0214.jpg").is_file():
        pytest.skip(f"real test data not found in {folder}")
    fs = cv2.FileStorage(str(folder / "intrinsics.xml"), cv2.FILE_STORAGE_READ)
    K_land, dist = fs.getNode("camera_matrix").mat(), fs.getNode("distortion_coefficients").mat().ravel()
    # the photo is portrait: the same sensor turned by 90 degrees (radial distortion only, so it turns with it)
    K = np.array([[K_land[1, 1], 0, K_land[1, 2]], [0, K_land[0, 0], K_land[0, 2]], [0, 0, 1.0]])
    bgr = cv2.imread(str(folder / "IMG_0214.jpg"))
    grey = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
    found, corners = cv2.findChessboardCorners(grey, (12, 12))
    assert found
    s = 0.025  # the book does not give the square size; the shape of the result does not depend on it
    obj = np.zeros((144, 3))
    obj[:, 0] = np.arange(144) % 12 * s
    obj[:, 1] = -(np.arange(144) // 12) * s  # board rows run toward the camera: y away from it keeps z up
    ok, rvec, tvec = cv2.solvePnP(obj, corners.reshape(-1, 1, 2).astype(np.float64), K, dist)
    T = np.eye(4)
    T[:3, :3] = cv2.Rodrigues(rvec)[0]
    T[:3, 3] = tvec.ravel()
    H_img, W_img = grey.shape
    cam = Camera(K, dist, (W_img, H_img), T, "book")
    assert cam.height_m > 0
    board_m = box(-s, -12 * s, 12 * s, s)  # the printed squares
    ring = np.asarray(box(-1.9 * s, -12.9 * s, 12.9 * s, 1.9 * s).exterior.coords)[:-1]
    dense = np.concatenate([np.linspace(ring[i], ring[(i + 1) % 4], 16, endpoint=False) for i in range(4)])
    sure = cam.project(np.c_[dense, np.zeros(len(dense))])
    horizon = np.linalg.inv(cam.K).T @ cam.R[:, 2]
    rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    seg = get_segmenter("grabcut").segment(rgb, Priors(sure_floor_px=[sure], horizon=horizon, floor_side_sign=-1))
    # what the photo shows: floor from the bottom up to the base of the far wall (about 27 % down),
    # shelves, a door and walls above it
    assert seg.mask[int(0.30 * H_img):].mean() > 0.97
    assert seg.mask[: int(0.20 * H_img)].mean() < 0.03
    floor = fit_floor_polygon(seg.mask, cam, board_polygon_m=board_m, segmenter=seg.segmenter)
    assert floor.polygon.contains(board_m)
    # the floor runs past the cut (h / tan(3 deg) from the camera's foot): sides and far edge are all cut or frame
    assert set(floor.edge_types) == {"image_border"}
    r = np.linalg.norm(np.asarray(floor.polygon.exterior.coords) - cam.center_floor_m[:2], axis=1)
    assert r.max() == pytest.approx(cut_radius_m(cam, 12.0, 3.0), abs=0.02)  # within simplify_m


def test_the_march_kernel_answers_like_the_array_formulation():
    # the occluder test's ray march (a numba loop that stops each ray early) against the plain array
    # formulation it replaced: every sample on every ray, the answer read off cumulative masks
    from pipeline.floor import _march_finds_floor, _sample

    def by_arrays(floor_any, valid, start, dirs, step_px, n_steps):
        t = (np.arange(1, n_steps + 1) * step_px)[None, :, None]
        pts = start[:, None, :] + t * dirs[:, None, :]
        inside, fl = _sample(floor_any, pts)
        _, ok = _sample(valid, pts)
        live = np.cumprod(inside & ok, axis=1).astype(bool)
        nonfloor_seen = np.cumsum(~fl & live, axis=1) > 0
        return np.any(fl & live & nonfloor_seen, axis=1)

    rng = np.random.default_rng(0)
    found = 0
    for _ in range(20):
        H, W = (int(v) for v in rng.integers(20, 160, 2))
        floor_any = rng.random((H, W)) > rng.random()
        valid = rng.random((H, W)) > 0.1
        start = rng.uniform(-5, max(H, W) + 5, (200, 2))
        dirs = rng.normal(size=(200, 2))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        step, n = float(rng.uniform(0.3, 3.0)), int(rng.integers(1, 150))
        want = by_arrays(floor_any, valid, start, dirs, step, n)
        np.testing.assert_array_equal(_march_finds_floor(floor_any, valid, start, dirs, step, n), want)
        found += int(want.sum())
    assert found > 0  # some rays do find floor again


def test_floor_priors_put_the_board_and_its_margin_below_the_horizon():
    from pipeline.floor_priors import floor_priors
    from pipeline.scene import Board

    cam = make_camera(pitch_down_deg=30.0)
    board = Board(9, 6, 0.03, np.zeros((54, 2)), 0.1, "sb")
    pri = floor_priors(cam, board)
    (ring,) = pri.sure_floor_px
    a, b, c = pri.horizon
    assert ring.shape == (64, 2) and pri.floor_side_sign == -1
    assert np.all(ring @ [a, b] + c < 0)  # floor side of the horizon
    # the ring is the board's outline with 0.9 squares of margin, projected
    m = 1.9 * 0.03
    corner = cam.project(np.array([[-m, -m, 0.0]]))[0]
    assert np.linalg.norm(ring - corner, axis=1).min() < 1e-9
    assert floor_priors(cam, None).sure_floor_px == ()
