"""Small, odd and empty floors: from the layout stage down, a run gives a layout or a named error, never a traceback.

The floors and cameras are built directly (no photo, no segmenter) so that
hypothesis can try many: floors from empty to a hectare, slivers, holes,
floors that the camera's keep-clear circle swallows, boards at the edge of
the frame, lenses from very wide to very long. Each example runs the layout
stage, the hard-constraint check, the plan and overlay pictures, the glTF
export and a ``scene.json`` round trip; a few run the renderer too.
"""

from __future__ import annotations

import functools
import math
from pathlib import Path

import numpy as np
import pytest
import shapely
import shapely.affinity
import shapely.geometry as sg
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from pipeline.errors import USER_ERRORS, NoFloorFound
from pipeline.furniture import parse_furniture_list
from pipeline.run import RunOptions, layout_stage, measure_layout
from pipeline.scene import EDGE_TYPES, Board, Camera, Floor, Scene, board_object_points
from synth import LayoutInputError, LayoutItem, solve_layout

LISTS = {
    "living": "items:\n  - sofa\n  - armchair\n  - coffee_table\n  - {class: book, count: 3, on: coffee_table}\n"
              "  - {class: rug, size: [1.6, 1.2, 0.01]}\n"
              "constraints:\n  - {type: distance, a: sofa, b: coffee_table, min: 0.35, max: 0.5}\n"
              "  - {type: near, subject: rug, target: coffee_table}\n",
    "one": "items:\n  - armchair\n",
    "shelf": "items:\n  - {class: bookshelf, id: shelf}\n  - {class: book, count: 4, on: shelf}\n"
             "constraints:\n  - {type: against_wall, subject: shelf}\n",
    "small": "items:\n  - plant\n  - side_table\n  - {class: vase, on: side_table}\n",
}


EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
#: Every furniture list shipped in ``examples/`` (whole rooms, one list per constraint type), and the small ones above.
LIST_NAMES = sorted(LISTS) + sorted(str(p.relative_to(EXAMPLES)) for p in EXAMPLES.rglob("*.yaml"))


@functools.lru_cache(maxsize=None)
def furniture(name: str):
    """The furniture list ``name``: a key of :data:`LISTS` or a file under ``examples/``."""
    from pipeline.furniture import load_furniture_list

    return parse_furniture_list(LISTS[name]) if name in LISTS else load_furniture_list(EXAMPLES / name)


def look_at_camera(center_m, target_m, f_px, size_wh) -> Camera:
    """A pinhole camera at ``center_m`` (floor frame) looking at ``target_m``, no roll."""
    c, t = np.asarray(center_m, float), np.asarray(target_m, float)
    z = t - c
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-9:  # straight down
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    T = np.eye(4)
    T[:3, :3] = np.stack([x, y, z])
    T[:3, 3] = -T[:3, :3] @ c
    w, h = size_wh
    K = np.array([[f_px, 0, (w - 1) / 2], [0, f_px, (h - 1) / 2], [0, 0, 1.0]])
    return Camera(K, np.zeros(5), (w, h), T, "board")


def camera_at(x_m, y_m, height_m=1.4, f_px=800.0, size_wh=(1280, 960)) -> Camera:
    """A camera above ``(x_m, y_m)`` looking along +y and 35 degrees down."""
    d = math.cos(math.radians(35)), math.sin(math.radians(35))
    return look_at_camera((x_m, y_m, height_m), (x_m, y_m + d[0], height_m - d[1]), f_px, size_wh)


# --- the reported traceback, reproduced ------------------------------------------------


def test_floor_all_within_the_camera_clearance_names_what_to_change():
    # a small board's photo: about 1.1 m2 of floor seen, all of it within the 1.6 m kept clear round the
    # camera's foot point; the solver sampled the empty region left and stopped with OverflowError
    fl = parse_furniture_list(LISTS["living"])
    floor = Floor(sg.box(-0.5, 0.2, 0.6, 1.2), ("image_border",) * 4, "test")
    cam = camera_at(0.0, 0.0)
    with pytest.raises(NoFloorFound, match=r"the floor seen is 1\.1 m2, all within 1\.6 m of the point below the "
                                           r"camera.*step back.*or lower --camera-clearance \(now 1\.6 m\)"):
        layout_stage(fl, floor, cam, RunOptions())
    # with the clearance lowered, the same floor gets a layout (what fits of it)
    placements, report = layout_stage(fl, floor, cam, RunOptions(camera_clearance_m=0.3))
    assert len(placements) + len(report["unplaced"]) == len(fl.items)


def test_cli_on_a_photo_of_a_small_floor_says_what_to_change(tmp_path, capsys):
    # the photo, rendered: a 20 mm board on the floor of a 1.6 x 1.8 m alcove, the camera 1.2 m up
    # inside it; the floor seen (1.3 m2) lies within the 1.6 m kept clear round the camera's foot point
    import cv2

    import cli
    from models.synthroom import RoomSpec, random_camera, render_room

    spec = RoomSpec(floor_polygon_m=((-0.7, -1.3), (0.9, -1.3), (0.9, 0.5), (-0.7, 0.5)), board=(9, 6, 0.02))
    cam = random_camera(np.random.default_rng(0), (960, 720), room=spec, height_m=(1.1, 1.3),
                        board_distance_m=(1.3, 1.7), pitch_down_deg=(45, 75), min_square_px=8)
    photo = tmp_path / "alcove.png"
    cv2.imwrite(str(photo), render_room(spec, cam).image[:, :, ::-1])
    (tmp_path / "list.yaml").write_text(LISTS["living"])
    out = tmp_path / "out"
    argv = [str(photo), "-f", str(tmp_path / "list.yaml"), "--board", "9x6", "--square", "20mm", "--out", str(out)]
    assert cli.main(argv) == 1
    err = capsys.readouterr().err
    assert "error: NoFloorFound: the floor seen is 1.3 m2, all within 1.6 m of the point below the camera" in err
    assert "lower --camera-clearance (now 1.6 m)" in err and "Traceback" not in err
    assert not out.exists() or not any(out.iterdir())


def test_floor_all_in_forbidden_zones_names_it():
    fl = parse_furniture_list(LISTS["one"])
    box = sg.box(0, 2, 2, 4)
    floor = Floor(box, ("wall",) * 4, "test", forbidden=(box.buffer(0.1),))
    with pytest.raises(NoFloorFound, match=r"the floor seen is 4\.0 m2, all of it in the floor's forbidden zones"):
        layout_stage(fl, floor, camera_at(1.0, 0.0), RunOptions())


def test_no_floor_at_all_names_it():
    fl = parse_furniture_list(LISTS["one"])
    for poly, seen in ((sg.Polygon(), "0"), (sg.box(0, 1, 0.05, 1.1), "0.005")):
        floor = Floor(poly, ("wall",) * (0 if poly.is_empty else 4), "test")
        with pytest.raises(NoFloorFound, match=rf"the floor seen is {seen} m2, too little for any furniture: "
                                               "photograph more of the floor"):
            layout_stage(fl, floor, camera_at(0.0, 0.0), RunOptions(camera_clearance_m=0.0))


def test_solver_on_a_container_wholly_forbidden_names_it():
    box = sg.box(0, 0, 1, 1)
    with pytest.raises(LayoutInputError, match=r"no floor is left to lay furniture out on: the 1\.00 m2 of "
                                               r"`container` lie wholly in `forbidden` zones"):
        solve_layout([LayoutItem("a", "chair", (0.5, 0.5, 0.8))], box, np.zeros((0, 2, 2)), forbidden=(box,))


def test_cli_camera_clearance_option():
    import cli

    args = cli._build_main_parser().parse_args(["room.jpg", "-f", "l.yaml", "--camera-clearance", "0.8"])
    assert cli._options(args).camera_clearance_m == 0.8
    assert cli._options(cli._build_main_parser().parse_args(["room.jpg", "-f", "l.yaml"])).camera_clearance_m == 1.6
    for bad in ("-1", "nan", "far"):
        with pytest.raises(SystemExit):
            cli._build_main_parser().parse_args(["room.jpg", "-f", "l.yaml", "--camera-clearance", bad])


def test_cli_camera_clearance_error_message(capsys):
    import cli

    with pytest.raises(SystemExit) as e:
        cli._build_main_parser().parse_args(["room.jpg", "-f", "l.yaml", "--camera-clearance", "-1"])
    assert e.value.code == 2
    assert "must be a distance in metres, 0 or more, got '-1'" in capsys.readouterr().err


# --- fuzzing -------------------------------------------------------------------------------


@st.composite
def floors(draw, roomy=False):
    """A floor polygon as the floor stage could make one, from nothing to a hectare, possibly with holes.

    ``roomy``: only floors of a room's size round the board, where furniture may fit.
    """
    kinds = ["star", "box", "holes"] if roomy else ["star", "star", "box", "box", "holes", "holes", "sliver", "empty", "dot"]
    kind = draw(st.sampled_from(kinds))
    # the floor frame's origin is the board's first corner: floors hold it, or lie anywhere (a far off pin)
    cx, cy = (draw(st.floats(-1.5, 0.0) if roomy else st.one_of(st.floats(-1.5, 0.0), st.floats(-20, 20))) for _ in range(2))
    scale = draw(st.sampled_from([2.0, 3.0, 6.0] if roomy else [1e-3, 0.05, 0.3, 1.0, 3.0, 3.0, 10.0, 10.0, 100.0]))
    if kind == "empty":
        poly = sg.Polygon()
    elif kind == "dot":
        poly = sg.box(cx, cy, cx + 1e-7, cy + 1e-7)
    elif kind == "box" or kind == "holes":
        w, d = draw(st.floats(0.05, 3.0)) * scale, draw(st.floats(0.05, 3.0)) * scale
        poly = sg.box(cx, cy, cx + w, cy + d)
        if kind == "holes":
            n = draw(st.integers(1, 4))
            for _ in range(n):
                hx, hy = draw(st.floats(0, 1)), draw(st.floats(0, 1))
                hw, hd = draw(st.floats(0.01, 0.6)), draw(st.floats(0.01, 0.6))
                poly = poly.difference(sg.box(cx + hx * w, cy + hy * d, cx + min(1, hx + hw) * w, cy + min(1, hy + hd) * d))
    elif kind == "sliver":
        length, width = draw(st.floats(0.5, 20.0)), draw(st.sampled_from([1e-4, 1e-3, 0.01, 0.05]))
        poly = shapely.affinity.rotate(sg.box(cx, cy, cx + length, cy + width), draw(st.floats(0, 180)), origin=(cx, cy))
    else:
        n = draw(st.integers(3, 12))
        radii = draw(st.lists(st.floats(0.2, 1.0), min_size=n, max_size=n))
        ang = np.sort(np.array(draw(st.lists(st.floats(0, 2 * math.pi), min_size=n, max_size=n, unique=True))))
        poly = sg.Polygon([(cx + scale * r * math.cos(a), cy + scale * r * math.sin(a)) for r, a in zip(radii, ang)])
    poly = shapely.make_valid(poly)
    if poly.geom_type != "Polygon":  # the floor stage keeps the largest polygon
        parts = [g for g in getattr(poly, "geoms", []) if g.geom_type == "Polygon"]
        poly = max(parts, key=lambda g: g.area) if parts else sg.Polygon()
    n_edges = max(len(poly.exterior.coords) - 1, 0) if not poly.is_empty else 0
    types = tuple(draw(st.lists(st.sampled_from(EDGE_TYPES), min_size=n_edges, max_size=n_edges)))
    forbidden = ()
    if not poly.is_empty and draw(st.booleans()):
        x0, y0, x1, y1 = poly.bounds
        fx, fy, fr = draw(st.floats(0, 1)), draw(st.floats(0, 1)), draw(st.floats(0.01, 2.0))
        forbidden = (sg.Point(x0 + fx * (x1 - x0), y0 + fy * (y1 - y0)).buffer(fr * max(x1 - x0, y1 - y0, 1e-3)),)
    return poly, types, forbidden


@st.composite
def cameras(draw, floor_poly):
    """A camera somewhere near the floor, with a lens from 150 to 1 degree wide, and the board it sees."""
    w, h = draw(st.sampled_from([(64, 48), (160, 120), (320, 240), (48, 64)]))
    fov_deg = draw(st.sampled_from([150.0, 120.0, 90.0, 60.0, 30.0, 5.0, 1.0]))
    f_px = 0.5 * w / math.tan(math.radians(0.5 * fov_deg))
    if floor_poly.is_empty:
        fx, fy = 0.0, 0.0
    else:
        p = floor_poly.representative_point()
        fx, fy = p.x, p.y
    cx, cy = fx + draw(st.floats(-4, 4)), fy + draw(st.floats(-4, 4))
    height = draw(st.sampled_from([0.05, 0.3, 1.4, 2.5, 10.0]))
    tx, ty = draw(st.floats(-3, 3)), draw(st.floats(-3, 3))
    if math.hypot(tx, ty) < 1e-3:
        tx = 0.5
    cam = look_at_camera((cx, cy, height), (cx + tx, cy + ty, 0.0), f_px, (w, h))
    # the board lies where the camera looks, nudged towards (or past) the edge of the frame
    bx, by = cx + tx + draw(st.floats(-1.0, 1.0)), cy + ty + draw(st.floats(-1.0, 1.0))
    return cam, (bx, by)


def _board_in_view(cam: Camera, origin_xy):
    """A Board whose corners are the camera's projection of a 9x6 board at ``origin_xy``; None when behind the camera."""
    pts = board_object_points(9, 6, 0.04) + [origin_xy[0], origin_xy[1], 0.0]
    pc = pts @ cam.R.T + cam.t
    if np.any(pc[:, 2] <= 1e-3):
        return None
    uv = cam.project(pts)
    if not np.all(np.isfinite(uv)) or np.abs(uv).max() > 1e6:
        return None
    return Board(9, 6, 0.04, uv, 0.2, "fuzz")


def _run_from_layout(fl, floor: Floor, cam: Camera, board, options: RunOptions, *, render: bool):
    """The run from the layout stage down: layout, check, pictures, glTF, scene.json; a named error is a result.

    With ``render``, the renderer and compositor run too and every output file is written.
    """
    import tempfile

    from pipeline.export import scene_glb_bytes
    from pipeline.plots import draw_overlay, draw_plan
    from pipeline.run import OUTPUT_FILES, write_outputs
    from pipeline.scene import read_scene, write_scene

    try:
        placements, report = layout_stage(fl, floor, cam, options)
    except USER_ERRORS as e:
        assert str(e) and type(e).__name__ != "ValueError"
        event(f"named error {type(e).__name__}: {str(e)[:200]}")
        return None
    event("layout with " + ("nothing placed" if not placements else "something placed"))
    report = dict(report)
    report.update(measure_layout([p for p in placements if p.support in (None, "floor")], floor))
    w, h = cam.size_wh
    rgb = np.full((h, w, 3), 128, np.uint8)
    mask = np.zeros((h, w), bool)
    mask[h // 2:] = True
    comp = None
    if render:
        from pipeline.run import render_stage

        comp, extra = render_stage(rgb, cam, placements, mask, board=board)
        assert comp.shape == rgb.shape
        report.update(extra)
    scene = Scene(photo={"name": "fuzz.jpg"}, camera=cam, board=board, floor=floor, placements=tuple(placements),
                  report=report, config={})
    assert draw_plan(floor, scene.placements, board=board, camera=cam).ndim == 3
    assert draw_overlay(rgb, cam, board=board, floor=floor, mask=mask).shape == rgb.shape
    assert len(scene_glb_bytes(scene)) > 0
    with tempfile.TemporaryDirectory() as tmp:
        back = read_scene(write_scene(scene, Path(tmp) / "scene.json"))
        assert len(back.placements) == len(placements)
        if comp is not None:
            out = write_outputs(Path(tmp) / "out", scene, rgb, comp, mask, {"layout": 0.0})
            assert all((out / name).is_file() for name in OUTPUT_FILES)
    return placements, report


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_fuzz_from_the_layout_stage_down(data):
    poly, types, forbidden = data.draw(floors())
    floor = Floor(poly, types, "fuzz", forbidden=forbidden)
    cam, board_xy = data.draw(cameras(poly))
    board = _board_in_view(cam, board_xy)
    fl = furniture(data.draw(st.sampled_from(LIST_NAMES)))
    clearance = data.draw(st.sampled_from([0.0, 0.5, 1.6, 1.6, 5.0, 50.0]))
    _run_from_layout(fl, floor, cam, board, RunOptions(camera_clearance_m=clearance, seed=data.draw(st.integers(0, 3))),
                     render=False)


@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(data=st.data())
def test_fuzz_rendered(data):
    poly, types, forbidden = data.draw(floors(roomy=True))
    floor = Floor(poly, types, "fuzz", forbidden=forbidden)
    cam, board_xy = data.draw(cameras(poly))
    fl = furniture(data.draw(st.sampled_from(LIST_NAMES)))
    _run_from_layout(fl, floor, cam, _board_in_view(cam, board_xy), RunOptions(camera_clearance_m=0.5), render=True)
