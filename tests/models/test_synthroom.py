"""Synthetic rooms: exact floor masks, detectable boards, determinism, the CLI."""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
import pytest
import shapely

from models.synthroom import (
    RoomSpec,
    SynthError,
    board_cells,
    main,
    random_camera,
    random_room_spec,
    render_room,
)
from pipeline.render import floor_xy_from_pixels
from pipeline.scene import Camera, board_object_points


def polygon_raster(camera: Camera, polygon) -> np.ndarray:
    """Pixels whose centre ray meets the floor inside ``polygon`` (no occlusion), (H, W) bool."""
    xy, hits = floor_xy_from_pixels(camera)
    m = np.zeros(hits.shape, bool)
    pts = xy[hits].astype(np.float64)
    m[hits] = shapely.contains_xy(polygon, pts[:, 0], pts[:, 1])
    return m


def synth(seed, size_wh=(640, 480), **spec_kw):
    rng = np.random.default_rng(seed)
    spec = random_room_spec(rng, **spec_kw)
    # below 640x480 the 4 cm squares cannot all be 6 px wide: drop that check there
    cam = random_camera(rng, size_wh, room=spec, min_square_px=6.0 if size_wh[0] >= 640 else 0.0)
    return render_room(spec, cam)


def match_corners(found: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Distance from each true corner to the nearest detected one (detectors may reorder the grid)."""
    return np.linalg.norm(truth[:, None, :] - found[None, :, :], axis=2).min(axis=1)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_floor_mask_of_a_rectangular_room_is_the_projected_floor_polygon(seed):
    ph = synth(seed, shape="rect")
    truth = polygon_raster(ph.camera, ph.floor_polygon_m)
    iou = (truth & ph.floor_mask).sum() / (truth | ph.floor_mask).sum()
    assert iou > 0.97
    assert ph.floor_mask.dtype == bool and ph.floor_mask.shape == (480, 640)
    assert 0.05 < ph.floor_mask.mean() < 0.98


def test_floor_mask_of_an_l_room_is_the_visible_part_of_the_polygon():
    ph = synth(5, shape="L")
    truth = polygon_raster(ph.camera, ph.floor_polygon_m)
    # walls of the inner corner may hide floor, but the mask never leaves the polygon
    outside = ph.floor_mask & ~truth
    assert outside.sum() <= 0.005 * ph.floor_mask.sum()
    assert (truth & ph.floor_mask).sum() > 0.8 * truth.sum() or len(ph.spec.floor_polygon_m) == 6


@pytest.mark.parametrize("seed, size_wh", [(0, (640, 480)), (3, (640, 480)), (1, (1280, 960))])
def test_opencv_finds_the_board_where_the_camera_projects_it(seed, size_wh):
    ph = synth(seed, size_wh)
    cols, rows, sq = ph.board_spec
    gray = cv2.cvtColor(ph.image, cv2.COLOR_RGB2GRAY)
    ok, corners = cv2.findChessboardCornersSB(gray, (cols, rows), flags=cv2.CALIB_CB_ACCURACY)
    assert ok, "findChessboardCornersSB missed the board"
    truth = ph.camera.project(board_object_points(cols, rows, sq))
    d = match_corners(corners.reshape(-1, 2), truth)
    assert d.max() < 0.5
    assert d.mean() < 0.2


def test_classic_detector_with_subpixel_refinement_is_accurate():
    ph = synth(2)
    cols, rows, sq = ph.board_spec
    gray = cv2.cvtColor(ph.image, cv2.COLOR_RGB2GRAY)
    ok, corners = cv2.findChessboardCorners(gray, (cols, rows))
    assert ok
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_COUNT, 50, 1e-3)
    corners = cv2.cornerSubPix(gray, corners, (3, 3), (-1, -1), crit)
    d = match_corners(corners.reshape(-1, 2), ph.camera.project(board_object_points(cols, rows, sq)))
    assert d.max() < 0.5


def test_board_has_a_white_margin_and_black_and_white_squares():
    ph = synth(1)
    cols, rows, sq = ph.board_spec
    gray = cv2.cvtColor(ph.image, cv2.COLOR_RGB2GRAY).astype(float)
    xs, ys, black = board_cells(cols, rows, sq)
    cx, cy = (xs[:-1] + xs[1:]) / 2, (ys[:-1] + ys[1:]) / 2
    vals = {True: [], False: []}
    margin = []
    for j in range(len(cy)):
        for i in range(len(cx)):
            u, v = ph.camera.project(np.array([[cx[i], cy[j], 0.0]]))[0]
            g = gray[int(round(v)), int(round(u))]
            if i in (0, len(cx) - 1) or j in (0, len(cy) - 1):
                margin.append(g)
            else:
                vals[bool(black[j, i])].append(g)
    assert max(vals[True]) < 70 < 150 < min(vals[False])
    assert min(margin) > 150


def test_renders_are_deterministic_given_the_seed():
    a = synth(11, (160, 120))
    b = synth(11, (160, 120))
    c = synth(12, (160, 120))
    assert np.array_equal(a.image, b.image) and np.array_equal(a.floor_mask, b.floor_mask)
    assert a.camera == b.camera
    assert not np.array_equal(a.image, c.image)


def test_random_specs_vary_materials_shapes_and_doors():
    rng = np.random.default_rng(0)
    specs = [random_room_spec(rng) for _ in range(40)]
    assert {s.floor_kind for s in specs} == {"wood", "tiles", "carpet", "concrete"}
    assert {len(s.floor_polygon_m) for s in specs} == {4, 6}
    assert sum(s.door is not None for s in specs) > 20
    assert all(0.08 <= s.baseboard_height_m <= 0.12 for s in specs)
    for s in specs:
        assert s.polygon.contains(s.board_footprint_m())


def test_random_camera_respects_ranges_and_sees_the_board():
    rng = np.random.default_rng(4)
    spec = random_room_spec(rng)
    for _ in range(5):
        cam = random_camera(rng, (640, 480), room=spec, height_m=(1.3, 1.5), hfov_deg=(60, 60))
        assert cam.intrinsics_source == "synthetic"
        assert 1.3 <= cam.height_m <= 1.5
        assert np.isclose(2 * np.degrees(np.arctan(320 / cam.K[0, 0])), 60)
        assert spec.polygon.contains(shapely.Point(cam.center_floor_m[:2]))
        fp = np.array(spec.board_footprint_m().exterior.coords)[:-1]
        uv = cam.project(np.c_[fp, np.zeros(4)])
        assert np.all((uv >= 0) & (uv <= [639, 479]))
        pitch = np.degrees(np.arcsin(-cam.R[2, 2]))  # optical axis below the horizon
        assert 25 <= pitch <= 50


def test_photo_fields():
    ph = synth(7, (320, 240))
    assert ph.image.shape == (240, 320, 3) and ph.image.dtype == np.uint8
    assert ph.board_spec == (9, 6, 0.04)
    assert ph.floor_polygon_m.equals(ph.spec.polygon)
    assert ph.camera.size_wh == (320, 240)


def test_cli_writes_photo_mask_and_camera(tmp_path):
    out, mask, camj = tmp_path / "room.png", tmp_path / "mask.png", tmp_path / "cam.json"
    rc = main(["--seed", "3", "--size", "320x240", "--out", str(out), "--mask-out", str(mask),
               "--camera-out", str(camj)])
    assert rc == 0
    img = cv2.imread(str(out))
    assert img.shape == (240, 320, 3)
    m = cv2.imread(str(mask), cv2.IMREAD_GRAYSCALE)
    assert set(np.unique(m)) <= {0, 255} and (m > 0).mean() > 0.05
    import json

    info = json.loads(camj.read_text())
    assert info["size_wh"] == [320, 240] and info["board"] == [9, 6, 0.04]
    with pytest.raises(SystemExit):
        main(["--seed", "3", "--size", "320by240", "--out", str(out)])
    with pytest.raises(SystemExit):
        main(["--seed", "3", "--board", "9x6", "--out", str(out)])



def test_arlayout_synthroom_is_the_generators_command(tmp_path, capsys):
    import cli

    direct, via_cli = tmp_path / "direct.png", tmp_path / "cli.png"
    assert main(["--seed", "3", "--size", "320x240", "--out", str(direct)]) == 0
    assert cli.main(["synthroom", "--seed", "3", "--size", "320x240", "--out", str(via_cli)]) == 0
    assert direct.read_bytes() == via_cli.read_bytes()
    with pytest.raises(SystemExit):
        cli.main(["synthroom", "--help"])
    assert "usage: arlayout synthroom" in capsys.readouterr().out

def test_cli_reports_impossible_rooms(tmp_path, capsys):
    rc = main(["--seed", "1", "--size", "320x240", "--board", "9x6x0.9", "--out", str(tmp_path / "x.png")])
    assert rc == 1
    assert "SynthError" in capsys.readouterr().err


def test_board_cells_layout():
    xs, ys, black = board_cells(9, 6, 0.04)
    assert len(xs) == 13 and len(ys) == 10 and black.shape == (9, 12)
    assert np.isclose(xs[0], -0.08) and np.isclose(xs[-1], 9 * 0.04 + 0.04)
    assert not black[0].any() and not black[:, 0].any() and not black[-1].any()
    assert black[1, 1] and not black[1, 2]  # the square at the first inner corner's lower left is black
    assert black.sum() == 35  # 10 x 7 squares, half black


def _rect_spec(**kw):
    return RoomSpec(floor_polygon_m=((-1, -1), (3, -1), (3, 3), (-1, 3)), **kw)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"floor_kind": "lava"}, "`floor_kind` must be one of"),
        ({"wall_kind": "glass"}, "`wall_kind` must be one of"),
        ({"wall_height_m": 0}, "`wall_height_m` must be positive"),
        ({"vignette": 1.0}, r"`vignette` must be in \[0, 1\)"),
        ({"door": (9, 0.5, 0.8, 2.0)}, "`door` edge index must be"),
        ({"door": (0, 3.5, 0.8, 2.0)}, "does not fit wall 0"),
        ({"board": (1, 6, 0.04)}, "`board` must be"),
        ({"board": (9, 6, 0.5)}, "must lie inside `floor_polygon_m`"),
        ({"board_bend_m": 0.05}, r"`board_bend_m` must be a few millimetres, at most a fifth of the sheet's half"),
        ({"board_bend_m": float("nan")}, "`board_bend_m` must be a few millimetres"),
    ],
)
def test_bad_room_specs_raise(kw, match):
    with pytest.raises(SynthError, match=match):
        _rect_spec(**kw)


def test_other_synth_errors():
    with pytest.raises(SynthError, match="simple polygon"):
        RoomSpec(floor_polygon_m=((0, 0), (1, 1), (0, 1), (1, 0)))
    with pytest.raises(SynthError, match="`shape` must be"):
        random_room_spec(np.random.default_rng(0), shape="round")
    with pytest.raises(SynthError, match="too small for the board"):
        random_room_spec(np.random.default_rng(0), size_m=(1.0, 1.0))
    spec = _rect_spec()
    with pytest.raises(SynthError, match="no camera pose in the given ranges"):
        random_camera(np.random.default_rng(0), (64, 48), room=spec, board_distance_m=(0.5, 0.6), max_tries=50)
    with pytest.raises(SynthError, match="`size_wh` must be positive"):
        random_camera(np.random.default_rng(0), (0, 48))
    cam = random_camera(np.random.default_rng(0), (64, 48), room=spec, min_square_px=0)
    with pytest.raises(SynthError, match="zero `dist_coeffs`"):
        render_room(spec, dataclasses.replace(cam, dist_coeffs=np.array([0.1, 0, 0, 0, 0])))
    T = cam.cam_from_floor.copy()
    T[:3, 3] = -cam.R @ np.array([10.0, 0.0, 1.5])  # the same view from 10 m away, outside the walls
    with pytest.raises(SynthError, match="outside the room"):
        render_room(spec, dataclasses.replace(cam, cam_from_floor=T))


# --- domain randomisation for segmenter training -----------------------------------


def test_irregular_rooms_are_valid_and_hold_the_board():
    for seed in range(8):
        spec = random_room_spec(np.random.default_rng(seed), shape="irregular")
        poly = spec.polygon
        assert poly.is_valid and len(spec.floor_polygon_m) >= 5  # at least one corner cut
        assert poly.contains(spec.board_footprint_m())
        assert poly.area < shapely.box(*poly.bounds).area  # not a rectangle


def test_clutter_hides_floor_and_is_not_floor():
    """A box standing on the floor between the camera and the board: its pixels leave the floor mask."""
    from models.synthroom import random_room_camera  # noqa: F401  (public API)

    rng = np.random.default_rng(5)
    spec = _rect_spec()
    cam = random_camera(rng, (160, 120), room=spec, min_square_px=0)
    foot = cam.center_floor_m[:2]
    centre = np.array([0.16, 0.12])
    mid = foot + 0.55 * (centre - foot)
    box_item = ("box", float(mid[0]), float(mid[1]), 0.3, 0.3, 0.25, 0.0, (0.8, 0.1, 0.1))
    bare = render_room(spec, cam, ssaa=1)
    cluttered = render_room(dataclasses.replace(spec, clutter=(box_item,)), cam, ssaa=1)
    lost = bare.floor_mask & ~cluttered.floor_mask
    assert lost.sum() > 50
    assert not (cluttered.floor_mask & ~bare.floor_mask).any()
    # the pixels the box took are red, not floor-coloured
    assert cluttered.image[lost][:, 0].mean() > 1.5 * cluttered.image[lost][:, 1].mean()


def test_no_board_window_gloss_and_photo_textures_render():
    rng = np.random.default_rng(3)
    spec = _rect_spec()
    cam = random_camera(rng, (160, 120), room=spec, min_square_px=0)
    with_board = render_room(spec, cam, ssaa=1)
    wide = dataclasses.replace(spec, board_visible=False, floor_kind="photo", floor_photo="gravel",
                               wall_kind="photo", wall_photo="brick", floor_roughness=0.15,
                               windows=((1, 0.5, 1.2, 0.6, 2.2),), texture_max_px=256)
    p = render_room(wide, cam, ssaa=1)
    # without the board its pixels are floor-textured: no black and white squares there
    ring = np.asarray(spec.board_footprint_m().exterior.coords)[:-1]
    uv = cam.project(np.c_[ring, np.zeros(len(ring))])
    board_px = np.zeros((120, 160), np.uint8)
    cv2.fillPoly(board_px, [np.round(uv).astype(np.int32)], 1)
    board_px = board_px.astype(bool)
    assert board_px.sum() > 20
    grey_with = with_board.image[board_px].astype(float).mean(axis=1)
    grey_without = p.image[board_px].astype(float).mean(axis=1)
    assert grey_with.std() > 2 * grey_without.std()
    np.testing.assert_array_equal(p.floor_mask, with_board.floor_mask)  # the board counts as floor either way


def test_window_is_bright_and_not_floor():
    spec = RoomSpec(floor_polygon_m=((-1, -1), (3, -1), (3, 3), (-1, 3)), windows=((2, 0.8, 1.6, 0.4, 2.3),),
                    window_intensity=10.0)
    # a camera in the room looking at the window wall (the edge from (3, 3) to (-1, 3)), level
    from models.synthroom.cameras import _look_rotation

    R = _look_rotation(np.pi / 2, 0.0, 0.0)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = -R @ np.array([1.0, 0.0, 1.4])
    cam = Camera(np.array([[80.0, 0, 80], [0, 80.0, 60], [0, 0, 1]]), np.zeros(5), (160, 120), T, "synthetic")
    p = render_room(spec, cam, ssaa=1)
    plain = render_room(dataclasses.replace(spec, windows=()), cam, ssaa=1)
    centre = p.camera.project(np.array([[1.0, 3.0, 1.35]]))[0]
    u, v = int(round(centre[0])), int(round(centre[1]))
    assert p.image[v, u].mean() > 230
    assert p.image[v, u].mean() > plain.image[v, u].mean() + 10
    assert not p.floor_mask[v, u]


def test_randomized_specs_are_deterministic_and_varied():
    from models.synthroom import randomize_room_spec

    def draw(seed):
        rng = np.random.default_rng(seed)
        return randomize_room_spec(rng, random_room_spec(rng))

    a, b = draw(11), draw(11)
    assert a.clutter == b.clutter and a.windows == b.windows and a.floor_kind == b.floor_kind
    specs = [draw(s) for s in range(40)]
    assert any(s.clutter for s in specs) and any(s.windows for s in specs)
    assert any(not s.board_visible for s in specs) and any(s.floor_roughness is not None for s in specs)
    assert {"photo"} & {s.floor_kind for s in specs} and {"photo"} & {s.wall_kind for s in specs}
    for s in specs:  # clutter never covers the board
        for item in s.clutter:
            from models.synthroom.cameras import _clutter_footprint

            assert not _clutter_footprint(item).intersects(s.board_footprint_m())


def test_random_room_camera_stands_clear_of_clutter():
    from models.synthroom import random_room_camera
    from models.synthroom.cameras import _clutter_footprint

    item = ("box", 1.0, 1.0, 1.5, 1.5, 0.5, 0.0, (0.5, 0.5, 0.5))
    spec = dataclasses.replace(_rect_spec(), clutter=(item,))
    rng = np.random.default_rng(0)
    for _ in range(20):
        cam = random_room_camera(rng, (64, 48), spec)
        c = cam.center_floor_m
        assert spec.polygon.buffer(-0.2).contains(shapely.Point(c[:2]))
        assert _clutter_footprint(item).distance(shapely.Point(c[:2])) > 0.25
        assert 0.9 <= c[2] <= 1.9


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"floor_kind": "photo", "floor_photo": "nothing"}, "`floor_photo` must be one of"),
        ({"wall_kind": "photo", "wall_photo": "nothing"}, "`wall_photo` must be one of"),
        ({"windows": ((7, 0.5, 1.0, 0.5, 2.0),)}, "window edge index must be"),
        ({"windows": ((0, 3.5, 1.0, 0.5, 2.0),)}, "does not fit wall 0"),
        ({"windows": ((0, 0.5, 1.0, 1.5, 1.0),)}, "0 < sill < top"),
        ({"windows": ((0, 0.5, 1.0, 0.5, 2.0), (0, 1.0, 1.0, 0.5, 2.0))}, "openings on wall 0 overlap"),
        ({"door": (0, 0.5, 0.8, 2.0), "windows": ((0, 1.0, 1.0, 0.5, 2.0),)}, "openings on wall 0 overlap"),
        ({"clutter": (("piano", 0, 0, 1, 1, 1, 0, (1, 1, 1)),)}, "clutter items are"),
        ({"clutter": (("box", 0, 0, 1, 0, 1, 0, (1, 1, 1)),)}, "clutter sizes must be positive"),
        ({"wall_kind": "tiles", "wall_tile_m": 0.0}, "`wall_tile_m` must be positive"),
        ({"floor_reflectance": 1.0}, r"`floor_reflectance` must be in \[0, 1\)"),
        ({"floor_reflectance": -0.1}, r"`floor_reflectance` must be in \[0, 1\)"),
        ({"ceiling_lights": ((1.0, 1.0, 0.5, 0.0, 0.0),)}, "ceiling lights are"),
        ({"ceiling_lights": ((1.0, 1.0, 0.5),)}, "ceiling lights are"),
    ],
)
def test_bad_randomisation_fields_raise(kw, match):
    with pytest.raises(SynthError, match=match):
        _rect_spec(**kw)


def test_room_camera_error_without_free_floor():
    from models.synthroom import random_room_camera

    item = ("box", 1.0, 1.0, 3.9, 3.9, 0.5, 0.0, (0.5, 0.5, 0.5))
    spec = dataclasses.replace(_rect_spec(), clutter=(item,))
    with pytest.raises(SynthError, match="no free floor for a camera"):
        random_room_camera(np.random.default_rng(0), (64, 48), spec)


def test_tiled_walls_show_grout_lines_and_leave_the_floor_mask_alone():
    rng = np.random.default_rng(3)
    spec = _rect_spec()
    cam = random_camera(rng, (320, 240), room=spec, min_square_px=0, pitch_down_deg=(5, 15))
    paint = render_room(spec, cam, ssaa=1)
    tiled = render_room(dataclasses.replace(spec, wall_kind="tiles", wall_rgb=(0.9, 0.9, 0.9), wall_rgb2=(0.3, 0.3, 0.3),
                                            wall_tile_m=0.15, wall_roughness=0.3), cam, ssaa=1)
    half = render_room(dataclasses.replace(spec, wall_kind="tiles", wall_rgb=(0.9, 0.9, 0.9),
                                           wall_rgb2=(0.3, 0.3, 0.3), wall_tile_m=0.15, wall_tile_top_m=1.2),
                       cam, ssaa=1)
    np.testing.assert_array_equal(tiled.floor_mask, paint.floor_mask)
    np.testing.assert_array_equal(half.floor_mask, paint.floor_mask)
    wall = ~paint.floor_mask
    edges = lambda img: cv2.Canny(cv2.cvtColor(img, cv2.COLOR_RGB2GRAY), 40, 120)[wall].mean()  # noqa: E731
    assert edges(tiled.image) > 4 * edges(paint.image) + 1  # dark grout between light tiles
    assert edges(paint.image) < edges(half.image) < edges(tiled.image)  # tiles below 1.2 m, paint above


def test_tiled_walls_are_opt_in_and_leave_older_seeds_as_they_were():
    from models.synthroom import randomize_room_spec

    def draw(seed, **kw):
        rng = np.random.default_rng(seed)
        return randomize_room_spec(rng, random_room_spec(rng), **kw)

    for seed in range(20):
        assert dataclasses.asdict(draw(seed)) == dataclasses.asdict(draw(seed, p_tiled_wall=0.0))
        assert draw(seed).wall_kind != "tiles"
    tiled = [draw(seed, p_tiled_wall=1.0) for seed in range(20)]
    assert all(s.wall_kind == "tiles" and 0.1 <= s.wall_tile_m <= 0.4 for s in tiled)
    assert {s.wall_tile_top_m is None for s in tiled} == {True, False}
    # everything drawn before the tiles is the room the seed gave without them
    for seed, s in enumerate(tiled):
        base = draw(seed)
        assert (s.clutter, s.windows, s.floor_kind, s.board_visible) == (base.clutter, base.windows, base.floor_kind,
                                                                         base.board_visible)


def _mirror_shot():
    """A room with a red box beyond the board, seen low and level enough that the floor mirrors the box."""
    from models.synthroom.cameras import _look_rotation

    spec = _rect_spec(clutter=(("box", 1.6, 2.0, 0.6, 0.4, 0.8, 0.0, (0.9, 0.05, 0.05)),))
    R = _look_rotation(np.pi / 2, np.radians(20), 0.0)
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = -R @ np.array([0.6, -0.9, 1.2])
    cam = Camera(np.array([[160.0, 0, 160], [0, 160.0, 120], [0, 0, 1]]), np.zeros(5), (320, 240), T, "synthetic")
    return spec, cam


def test_polished_floor_mirrors_the_room_and_leaves_the_mask_alone():
    spec, cam = _mirror_shot()
    matte = render_room(spec, cam, ssaa=1)
    shiny = render_room(dataclasses.replace(spec, floor_roughness=0.05, floor_reflectance=0.2), cam, ssaa=1)
    np.testing.assert_array_equal(shiny.floor_mask, matte.floor_mask)
    diff = np.abs(shiny.image.astype(int) - matte.image.astype(int)).max(axis=2)
    assert (diff[~matte.floor_mask] <= 6).mean() > 0.99  # off the floor only noise differs
    # the floor just below the box's foot shows its red mirror image
    foot = cam.project(np.array([[1.6, 1.79, 0.0]]))[0]
    u, v = int(round(foot[0])), int(round(foot[1]))
    below = (slice(v + 3, v + 15), slice(u - 6, u + 7))
    assert matte.floor_mask[below].all()
    red = lambda img: img[below][..., 0].astype(float).mean() - img[below][..., 1:].astype(float).mean()  # noqa: E731
    assert red(shiny.image) > red(matte.image) + 15
    # the board is matte paper: no mirror image on it
    ring = np.asarray(spec.board_footprint_m().buffer(-0.02).exterior.coords)[:-1]
    uv = cam.project(np.c_[ring, np.zeros(len(ring))])
    paper = np.zeros((240, 320), np.uint8)
    cv2.fillPoly(paper, [np.round(uv).astype(np.int32)], 1)
    assert paper.sum() > 100 and (diff[paper.astype(bool)] <= 6).mean() > 0.99


def test_ceiling_lights_shine_in_a_polished_floor():
    spec, cam = _mirror_shot()
    shiny = dataclasses.replace(spec, floor_roughness=0.05, floor_reflectance=0.3)
    lit = dataclasses.replace(shiny, ceiling_lights=((1.0, 2.6, 1.0, 0.5, 0.0),))
    a, b = render_room(shiny, cam, ssaa=1), render_room(lit, cam, ssaa=1)
    gain = b.image.astype(float).mean(axis=2) - a.image.astype(float).mean(axis=2)
    # a bright patch on the floor: white panel against the mirrored ceiling, at 30 % reflectance (seen this
    # steeply, Fresnel adds little)
    assert (gain[a.floor_mask] > 20).sum() > 30
    assert np.abs(gain[~a.floor_mask]).max() <= 6


def test_mirror_floors_are_opt_in_and_leave_older_seeds_as_they_were():
    from models.synthroom import randomize_room_spec

    def draw(seed, **kw):
        rng = np.random.default_rng(seed)
        return randomize_room_spec(rng, random_room_spec(rng), p_tiled_wall=0.3, **kw)

    for seed in range(20):
        assert dataclasses.asdict(draw(seed)) == dataclasses.asdict(draw(seed, p_mirror_floor=0.0))
        assert draw(seed).floor_reflectance == 0.0 and draw(seed).ceiling_lights == ()
    shiny = [draw(seed, p_mirror_floor=1.0) for seed in range(20)]
    assert all(0.05 <= s.floor_reflectance <= 0.4 and 0.05 <= s.floor_roughness <= 0.3 for s in shiny)
    assert any(s.ceiling_lights for s in shiny)
    for seed, s in enumerate(shiny):  # the mirror is drawn last
        base = draw(seed)
        assert (s.clutter, s.windows, s.wall_kind, s.board_visible) == (base.clutter, base.windows, base.wall_kind,
                                                                        base.board_visible)


def test_pale_floors_and_dark_walls_are_opt_in_and_drawn_last():
    from models.synthroom import randomize_room_spec

    def draw(seed, **kw):
        rng = np.random.default_rng(seed)
        return randomize_room_spec(rng, random_room_spec(rng), p_tiled_wall=0.3, p_mirror_floor=0.4, **kw)

    for seed in range(20):
        assert dataclasses.asdict(draw(seed)) == dataclasses.asdict(draw(seed, p_pale_floor=0.0, p_dark_wall=0.0))
    pale = [draw(seed, p_pale_floor=1.0) for seed in range(20)]
    assert all(s.floor_kind in ("tiles", "concrete") and min(s.floor_rgb) > 0.68 for s in pale)
    dark = [draw(seed, p_pale_floor=1.0, p_dark_wall=1.0) for seed in range(20)]
    assert all(s.wall_kind == "paint" and max(s.wall_rgb) < 0.7 for s in dark)
    for seed, (p, d) in enumerate(zip(pale, dark)):
        base = draw(seed)
        assert (p.clutter, p.floor_reflectance, p.wall_rgb) == (base.clutter, base.floor_reflectance, base.wall_rgb)
        assert (d.floor_rgb, d.floor_kind) == (p.floor_rgb, p.floor_kind)
