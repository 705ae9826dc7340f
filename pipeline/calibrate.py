"""The calibration helpers that the CLI reaches through the pipeline.

``arlayout calibrate`` (several views of a board, one camera file out) and
the board options of every command use these; the CLI imports only
``pipeline``, so this module hands on what it needs from ``calibration``.
"""

from calibration import BoardSpec, BoardSpecError, CalibrationError, parse_board, parse_length
from calibration.board import DEFAULT_BOARD, DEFAULT_SQUARE
from calibration.charuco import CharucoSpec
from calibration.coverage import coverage_image
from calibration.multiview import calibrate_detections, calibrate_views, write_camera_file
from calibration.views import detect_views, expand_image_paths

__all__ = [
    "BoardSpec",
    "BoardSpecError",
    "CalibrationError",
    "CharucoSpec",
    "DEFAULT_BOARD",
    "DEFAULT_SQUARE",
    "calibrate_detections",
    "calibrate_views",
    "coverage_image",
    "detect_views",
    "expand_image_paths",
    "parse_board",
    "parse_length",
    "write_camera_file",
]
