"""Calibration: board specs, corner detection, intrinsics and the floor pose.

Imports only numpy and OpenCV. Returns plain arrays and small frozen
dataclasses; its :class:`Camera` (``calibration/camera.py``) is the one camera
type of every stage, the scene's camera included.
"""

from .board import BoardSpec, board_ambiguity_warning, parse_board, parse_length
from .camera import Camera
from .corner_order import orient_corners
from .detect import Detection, detect_corners
from .errors import (
    BoardCutOff,
    BoardSpecError,
    CalibrationError,
    CameraFileError,
    CheckerboardNotFound,
    IntrinsicsUnreliable,
    MultipleBoards,
    NoWhiteBorder,
    PoseImplausible,
    WrongBoardSize,
)
from .grid_checks import homography_residual_px
from .intrinsics import (
    CameraIntrinsics,
    adapt_intrinsics,
    board_intrinsics,
    focal_from_board,
    focal_from_exif,
    load_camera_file,
    read_camera_file,
    write_camera_file,
)
from .pose import Pose, max_plausible_rms_px, solve_floor_pose
from .single_view import SingleViewCalibration, calibrate_single_view

__all__ = [
    "BoardSpec", "parse_board", "parse_length", "board_ambiguity_warning", "Camera",
    "Detection", "detect_corners", "orient_corners", "homography_residual_px",
    "CalibrationError", "BoardSpecError", "CheckerboardNotFound", "WrongBoardSize", "BoardCutOff",
    "NoWhiteBorder", "MultipleBoards",
    "CameraFileError", "IntrinsicsUnreliable", "PoseImplausible",
    "CameraIntrinsics", "load_camera_file", "adapt_intrinsics", "read_camera_file", "write_camera_file",
    "focal_from_board", "board_intrinsics", "focal_from_exif", "Pose", "solve_floor_pose", "max_plausible_rms_px",
    "SingleViewCalibration", "calibrate_single_view",
]
