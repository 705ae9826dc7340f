"""Settings of a run (:class:`RunOptions`), each field with its command-line flag, help and check.

Every field carries an :class:`OptionFlag` in ``metadata["cli"]``: the
flag, the help text (``{default}`` and ``{choices}`` in it are filled in from
the field's default and its choices), the metavar, and the values it takes:
``choices`` names the registry that lists them (the segmenters of
:mod:`models.segment`, the ground modes of :mod:`models.ade20k`), ``parse``
turns a command-line word into the field's value and raises
:class:`ValueError` saying what it takes. ``cli.py`` builds every
subcommand's run options from these; :class:`RunOptions` checks its values
with the same ``parse`` and ``choices``, so the rules are written once.

>>> RunOptions().board
'9x6'
>>> option_flags()["camera_clearance_m"].flag
'--camera-clearance'
"""

from __future__ import annotations

import dataclasses
import math
import operator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from pipeline.errors import OptionError

__all__ = ["RunOptions", "OptionFlag", "option_flags", "IMAGE_FORMATS", "parse_int", "parse_positive_int",
           "parse_metres", "parse_positive_metres", "parse_fraction"]

IMAGE_FORMATS = ("png", "jpg")
"""Image formats of the composites (what :func:`pipeline.run.write_outputs` writes)."""


def _segmenter_names() -> tuple[str, ...]:
    from models.segment import available_segmenters

    return available_segmenters()


def _ground_modes() -> tuple[str, ...]:
    from models.ade20k import GROUND_MODES

    return GROUND_MODES


def _image_formats() -> tuple[str, ...]:
    return IMAGE_FORMATS


def parse_int(value: Any) -> int:
    """A whole number from a command-line word or an integer; :class:`ValueError` otherwise.

    >>> parse_int("-3"), parse_int(7)
    (-3, 7)
    """
    try:
        if isinstance(value, bool):
            raise TypeError
        return int(value, 10) if isinstance(value, str) else operator.index(value)
    except (TypeError, ValueError):
        raise ValueError(f"must be a whole number, got {value!r}") from None


def parse_positive_int(value: Any) -> int:
    """A whole number of at least 1.

    >>> parse_positive_int("2")
    2
    """
    try:
        n = parse_int(value)
    except ValueError:
        n = 0
    if n < 1:
        raise ValueError(f"must be a whole number of at least 1, got {value!r}")
    return n


def _number(value: Any) -> float:
    if isinstance(value, bool):
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def parse_metres(value: Any) -> float:
    """A distance in metres, 0 or more (finite).

    >>> parse_metres("0.8")
    0.8
    """
    v = _number(value)
    if not (0 <= v < math.inf):
        raise ValueError(f"must be a distance in metres, 0 or more, got {value!r}")
    return v


def parse_positive_metres(value: Any) -> float:
    """A distance in metres, more than 0 (finite)."""
    v = _number(value)
    if not (0 < v < math.inf):
        raise ValueError(f"must be a distance in metres, more than 0, got {value!r}")
    return v


def parse_fraction(value: Any) -> float:
    """A fraction from 0 up to (not including) 1.

    >>> parse_fraction("0.02")
    0.02
    """
    v = _number(value)
    if not (0 <= v < 1):
        raise ValueError(f"must be a fraction from 0 up to 1 (0.02 is 2 %), got {value!r}")
    return v


@dataclass(frozen=True)
class OptionFlag:
    """How one :class:`RunOptions` field appears on the command line.

    Parameters
    ----------
    flag : str
        The long flag, ``"--camera-clearance"``.
    help : str
        Help text; ``{default}`` and ``{choices}`` are filled in.
    metavar : str, optional
        What the value is called in the help (``"M"``, ``"COLSxROWS"``).
    choices : callable, optional
        Returns the values the field takes (a registry's names), asked when
        the parser is built or a value is checked.
    parse : callable, optional
        Command-line word (or value) to the field's value; raises
        :class:`ValueError` with what it takes. None: the word as it is.
    switch : bool
        A flag without a value that sets the field to True.
    """

    flag: str
    help: str
    metavar: str | None = None
    choices: Callable[[], tuple[str, ...]] | None = None
    parse: Callable[[Any], Any] | None = None
    switch: bool = False


def _opt(default, flag: str, help: str, **kw) -> Any:
    return field(default=default, metadata={"cli": OptionFlag(flag, help, **kw)})


@dataclass(frozen=True)
class RunOptions:
    """Settings of a run; saved in ``scene.json`` under ``config``.

    Each field's help (what it is, its unit, its values) is in its
    ``metadata["cli"]`` (:func:`option_flags`); it is the CLI's help too.
    Bad values raise :class:`pipeline.errors.OptionError`.
    """

    board: str = _opt(
        "9x6", "--board",
        "INNER corners of the board, e.g. 9x6 for a board of 10 x 7 squares (default {default}, what `arlayout board` "
        "prints and the shipped example's board)", metavar="COLSxROWS")
    square: str | None = _opt(
        None, "--square",
        "side of one square: metres (0.02) or with a unit (20mm, 2cm, 0.75in); default: measured from the "
        "A4/Letter/A3 sheet around the board, else 20mm (what `arlayout board` prints); a --square the sheet disagrees "
        "with is warned about", metavar="SIZE")
    camera_file: str | None = _opt(
        None, "--camera",
        "OpenCV camera file (camera_matrix, distortion_coefficients, image_width, image_height); without it the focal "
        "length is estimated from the board", metavar="CAMERA.yaml")
    seed: int = _opt(0, "--seed", "random seed of the layout (same inputs and seed give the same scene.json)",
                     parse=parse_int)
    segmenter: str = _opt(
        "auto", "--segmenter",
        "floor segmenter (default {default}: the shipped model refined by GrabCut, falling back to GrabCut; the installed "
        "scene parser first); the others run alone (models/segment.py lists them)", choices=_segmenter_names)
    segmenter_model: str | None = _opt(
        None, "--segmenter-model", "model card of another floor model (YAML beside its .onnx; see models/floor.yaml)",
        metavar="CARD.yaml")
    max_pixels: int = _opt(100_000_000, "--max-pixels", "refuse photos with more pixels than this (default {default})",
                           metavar="N", parse=parse_positive_int)
    min_floor_fraction: float = _opt(
        0.02, "--min-floor-fraction", "refuse a floor that covers less than this fraction of the photo (default {default})",
        metavar="F", parse=parse_fraction)
    simplify_m: float = _opt(0.02, "--simplify", "tolerance of the floor polygon's simplification, metres (default {default})",
                             metavar="M", parse=parse_metres)
    max_distance_m: float = _opt(12.0, "--max-distance",
                                 "cut the floor polygon at this distance from the camera, metres (default {default})",
                                 metavar="M", parse=parse_positive_metres)
    camera_clearance_m: float = _opt(
        1.6, "--camera-clearance",
        "keep furniture this many metres from the point on the floor below the camera, where it would fill the picture "
        "(default {default})", metavar="M", parse=parse_metres)
    variants: int = _opt(
        1, "--variants",
        "composite K layouts (solver seeds SEED .. SEED+K-1) as composite-1 ... composite-K, the scene of layout k in "
        "variant-k/scene.json (default {default})", metavar="K", parse=parse_positive_int)
    format: str = _opt("png", "--format", "image format of the composites; jpg adds composite.jpg (default {default})",
                       choices=_image_formats)
    scenario: str | None = _opt(
        None, "--scenario",
        "scenario of the semantic database for small objects, e.g. \"after supper\" (pipeline/semantics.yaml or the "
        "list's semantics: section); default: the classes' own weights", metavar="NAME")
    strict: bool = _opt(
        False, "--strict",
        "fail (exit 1, no outputs) when any item of the list does not fit, instead of placing what fits and naming "
        "the rest", switch=True)
    ground: str = _opt(
        "indoor", "--ground",
        "with the pretrained scene parser installed: furnish the floor (indoor, default), the outdoor ground (grass, "
        "earth, sidewalk, road, field), or pick (auto: outdoor when the photo shows ground and sky but no floor)",
        choices=_ground_modes)

    def __post_init__(self):
        for f in dataclasses.fields(self):
            spec: OptionFlag = f.metadata["cli"]
            value = getattr(self, f.name)
            if value is None:
                continue
            if spec.choices is not None and value not in spec.choices():
                raise OptionError(f"`{f.name}` ({spec.flag}) must be one of {', '.join(spec.choices())}, got {value!r}")
            if spec.parse is not None:
                try:
                    spec.parse(value)
                except ValueError as e:
                    raise OptionError(f"`{f.name}` ({spec.flag}) {e}") from None

    @classmethod
    def from_cli(cls, **kw) -> "RunOptions":
        """Options from CLI values, ``None`` meaning the default."""
        return cls(**{k: v for k, v in kw.items() if v is not None})

    def to_config(self) -> dict:
        d = dataclasses.asdict(self)
        for key in ("camera_file", "segmenter_model"):
            if d[key] is not None:
                d[key] = Path(d[key]).name
        return d


def option_flags() -> dict[str, OptionFlag]:
    """``{field name: OptionFlag}`` of every :class:`RunOptions` field, in field order."""
    return {f.name: f.metadata["cli"] for f in dataclasses.fields(RunOptions)}
