import numpy as np
import pytest

from calibration import BoardSpec, BoardSpecError, board_ambiguity_warning, parse_board, parse_length
from pipeline.scene import board_object_points


@pytest.mark.parametrize(
    "text, metres",
    [("0.025", 0.025), ("25mm", 0.025), ("2.5cm", 0.025), ("1in", 0.0254), ("0.03 m", 0.03), ("2.5 CM", 0.025), ("1e-2", 0.01)],
)
def test_parse_length_units(text, metres):
    assert parse_length(text) == pytest.approx(metres, rel=1e-12)


@pytest.mark.parametrize("text, msg", [("abc", "cannot read the length"), ("25 furlongs", "unknown unit"), ("0mm", "positive")])
def test_parse_length_errors(text, msg):
    with pytest.raises(BoardSpecError, match=msg):
        parse_length(text)


@pytest.mark.parametrize("text, counts", [("9x6", (9, 6)), ("12X12", (12, 12)), (" 7 x 5 ", (7, 5)), ("9\u00d76", (9, 6))])
def test_parse_board(text, counts):
    assert parse_board(text) == counts


def test_parse_board_errors():
    with pytest.raises(BoardSpecError, match="give the inner-corner counts as COLSxROWS"):
        parse_board("9by6")
    with pytest.raises(BoardSpecError, match="too small"):
        parse_board("2x6")


def test_spec_square_plausibility():
    with pytest.raises(BoardSpecError, match="implausible.*25mm"):
        BoardSpec(9, 6, 25.0)
    assert BoardSpec.from_strings("9x6", "25mm") == BoardSpec(9, 6, 0.025)


@pytest.mark.parametrize("cols, rows", [(9, 6), (3, 4), (12, 12)])
def test_object_points_match_scene_model(cols, rows):
    spec = BoardSpec(cols, rows, 0.03)
    pts = spec.object_points()
    assert pts.shape == (cols * rows, 3)
    np.testing.assert_array_equal(pts, board_object_points(cols, rows, 0.03))
    i = cols + 2
    np.testing.assert_allclose(pts[i], [2 * 0.03, 0.03, 0.0])


@pytest.mark.parametrize("cols, rows, ambiguous", [(9, 6, False), (7, 4, False), (8, 6, True), (12, 12, True), (7, 7, True)])
def test_ambiguity(cols, rows, ambiguous):
    spec = BoardSpec(cols, rows, 0.02)
    assert spec.is_ambiguous is ambiguous
    w = board_ambiguity_warning(spec)
    assert (w is not None) is ambiguous
    if ambiguous:
        assert "one odd and one even" in w
