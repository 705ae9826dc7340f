"""Issue 8, determinism and security: same inputs and seed give the same bytes; no network; property tests of
the polygon operations (the furniture schema's are in tests/pipeline/test_furniture.py).

(Determinism across 1 and 2 batch workers is tests/pipeline/test_batch_ray.py.)
"""

from __future__ import annotations

import math
import subprocess
import sys

import cv2
import numpy as np
import pytest
import shapely.geometry as sg
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from tests.bad_input_helpers import LIVING, NET_GUARD, assert_success, cli_env, room_shot, run_many, sitecustomize_dir, write_rgb

IMAGES = ("composite.png", "plan.png", "overlay.png", "mask.png")


@pytest.fixture(scope="module")
def twice(tmp_path_factory):
    """The same photo, list and --seed run twice; the second run with every internet connection refused and logged."""
    d = tmp_path_factory.mktemp("det")
    photo = write_rgb(d / "room.png", room_shot().image)
    guard = sitecustomize_dir(d / "site", NET_GUARD)
    log = d / "net.log"
    a = run_many([[photo, "--furniture", LIVING, "--out", d / "a", "--seed", "7"]])[0]
    b = run_many([[photo, "--furniture", LIVING, "--out", d / "b", "--seed", "7"]], env=cli_env(guard, ARLAYOUT_NET_LOG=str(log)))[0]
    return (a, d / "a"), (b, d / "b"), guard, log


def test_same_inputs_and_seed_give_byte_identical_scene_and_identical_images(twice):
    (ra, a), (rb, b), _, _ = twice
    assert_success(ra, a)
    assert_success(rb, b)
    assert (a / "scene.json").read_bytes() == (b / "scene.json").read_bytes()
    for name in IMAGES:
        ia, ib = cv2.imread(str(a / name), cv2.IMREAD_UNCHANGED), cv2.imread(str(b / name), cv2.IMREAD_UNCHANGED)
        assert ia.shape == ib.shape and np.array_equal(ia, ib), name
    assert (a / "scene.glb").read_bytes() == (b / "scene.glb").read_bytes()


def test_a_whole_run_makes_no_network_connection(twice, tmp_path):
    (_, _), (rb, b), guard, log = twice
    assert rb.rc == 0
    assert not log.exists() or log.read_text() == "", log.read_text()
    # the guard does bite: the same environment refuses a real attempt and logs it
    probe_log = tmp_path / "probe.log"
    p = subprocess.run([sys.executable, "-c", "import urllib.request; urllib.request.urlopen('http://example.com', timeout=5)"],
                       env=cli_env(guard, ARLAYOUT_NET_LOG=str(probe_log)), capture_output=True, text=True, timeout=60)
    assert p.returncode != 0 and "network access refused by the test" in p.stderr
    assert "example.com" in probe_log.read_text()


# --- property-based tests of the polygon operations ------------------------------------


def _camera(pitch_down_deg: float, height_m: float, k1: float):
    from pipeline.scene import Camera

    p = math.radians(pitch_down_deg)
    # camera looking along +y, pitched down: OpenCV axes x right, y down, z forward
    fwd = np.array([0.0, math.cos(p), -math.sin(p)])
    right = np.array([1.0, 0.0, 0.0])
    down = np.cross(fwd, right)
    R = np.stack([right, down, fwd])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = -R @ np.array([0.0, 0.0, height_m])
    K = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])
    return Camera(K, np.array([k1, 0, 0, 0, 0.0]), (640, 480), T, "test")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(pitch=st.floats(15, 75), height=st.floats(0.8, 2.0), k1=st.floats(-0.15, 0.05),
       u=st.floats(20, 620), v=st.floats(20, 460))
def test_backprojected_pixels_project_back_onto_themselves(pitch, height, k1, u, v):
    from pipeline.floor import backproject_to_floor

    cam = _camera(pitch, height, k1)
    xy = backproject_to_floor(np.array([[u, v]]), cam)
    assume(np.all(np.isfinite(xy)) and np.hypot(*(xy[0] - cam.center_floor_m[:2])) < 50)
    uv = cam.project(np.c_[xy, np.zeros(1)])
    assert np.allclose(uv, [[u, v]], atol=0.05)


@settings(max_examples=80, deadline=None)
@given(w=st.floats(0.1, 3.0), d=st.floats(0.1, 3.0), x=st.floats(-5, 5), y=st.floats(-5, 5), yaw=st.floats(-7, 7))
def test_footprint_is_the_rotated_rectangle_around_the_position(w, d, x, y, yaw):
    from pipeline.scene import Placement

    p = Placement("a", "box", np.array([w, d, 0.5]), np.array([x, y, 0.0]), yaw)
    fp = p.footprint_m()
    assert fp.is_valid and math.isclose(fp.area, w * d, rel_tol=1e-9)
    assert np.allclose(fp.centroid.coords[0], (x, y), atol=1e-9)
    # the front (+y of the object) points at yaw: the front edge's midpoint
    front = np.array([x, y]) + d / 2 * np.array([-math.sin(yaw), math.cos(yaw)])
    assert fp.exterior.distance(sg.Point(front)) < 1e-9
    # a full turn gives the same footprint
    q = Placement("a", "box", np.array([w, d, 0.5]), np.array([x, y, 0.0]), yaw + 2 * math.pi)
    assert fp.symmetric_difference(q.footprint_m()).area < 1e-9


@settings(max_examples=60, deadline=None)
@given(w=st.floats(0.2, 1.5), d=st.floats(0.2, 1.5), yaw_a=st.floats(-3.2, 3.2), yaw_b=st.floats(-3.2, 3.2),
       gap=st.floats(0.01, 2.0), angle=st.floats(-3.2, 3.2))
def test_measure_layout_counts_overlaps_and_objects_off_the_floor(w, d, yaw_a, yaw_b, gap, angle):
    from pipeline.run import measure_layout
    from pipeline.scene import Floor, Placement

    floor = Floor(sg.box(-10, -10, 10, 10), ("wall",) * 4)
    r = math.hypot(w, d)  # circumscribed diameter: further apart than this never overlaps
    off = (r + gap) * np.array([math.cos(angle), math.sin(angle)])
    a = Placement("a", "box", np.array([w, d, 0.5]), np.array([0.0, 0.0, 0.0]), yaw_a)
    b = Placement("b", "box", np.array([w, d, 0.5]), np.array([off[0], off[1], 0.0]), yaw_b)
    assert measure_layout([a, b], floor) == {"collisions": 0, "out_of_floor": 0, "in_forbidden": 0}
    c = Placement("c", "box", np.array([w, d, 0.5]), np.array([0.05 * w, 0.0, 0.0]), yaw_b)  # overlaps a
    m = measure_layout([a, b, c], floor)
    assert m["collisions"] == 1 + int(b.footprint_m().intersection(c.footprint_m()).area > 1e-6)
    # a rug under the sofa is not a collision
    assert measure_layout([a, c], floor, floor_coverings={"c"})["collisions"] == 0
    edge = Placement("e", "box", np.array([w, d, 0.5]), np.array([10.0, 0.0, 0.0]), yaw_a)  # half off the floor
    assert measure_layout([edge], floor)["out_of_floor"] == 1
    zone = Floor(sg.box(-10, -10, 10, 10), ("wall",) * 4, forbidden=(sg.Point(0, 0).buffer(0.05),))
    assert measure_layout([a], zone)["in_forbidden"] == 1
