"""Visible fraction of placed pieces through the scene camera (projected boxes in depth order)."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.scene import Camera, Placement
from pipeline.visibility import visible_fractions


def _camera():
    """A 640x480 camera 3 m behind the floor origin (y = -3), 1.2 m up, looking level along +y."""
    R = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # floor x, -z, y -> camera x, y, z
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = -R @ np.array([0.0, -3.0, 1.2])
    K = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])
    return Camera(K, np.zeros(5), (640, 480), T, "board")


def test_a_tall_piece_in_front_hides_the_one_behind():
    near = Placement("wardrobe", "wardrobe", (1.0, 0.6, 2.0), (0.0, 0.0, 0.0), 0.0)
    far = Placement("sofa", "sofa", (0.8, 0.8, 0.8), (0.0, 2.0, 0.0), 0.0)
    side = Placement("plant", "plant", (0.4, 0.4, 1.0), (2.0, 2.0, 0.0), 0.0)
    v = visible_fractions(_camera(), [far, near, side])
    assert v["wardrobe"] == 1.0 and v["plant"] == 1.0
    assert v["sofa"] == pytest.approx(0.0, abs=1e-9)
    v2 = visible_fractions(_camera(), [far, side])
    assert v2["sofa"] == 1.0


def test_a_rug_hides_nothing_and_a_piece_behind_the_camera_is_not_seen():
    rug = Placement("rug", "rug", (2.0, 2.0, 0.01), (0.0, 0.0, 0.0), 0.0)
    chair = Placement("chair", "chair", (0.5, 0.5, 0.9), (0.0, 1.0, 0.0), 0.0)
    behind = Placement("lamp", "floor_lamp", (0.3, 0.3, 1.6), (0.0, -4.0, 0.0), 0.0)
    v = visible_fractions(_camera(), [rug, chair, behind], skip_ids={"rug"})
    assert set(v) == {"chair", "lamp"} and v["chair"] == 1.0 and v["lamp"] == 0.0
