"""The ``arlayout`` command line: argument parsing, logging, exit codes; nothing else.

Exit codes: 0 success, 1 a photo or input failed (a named error is printed),
2 bad usage, 130 interrupted (Ctrl-C).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys

from pipeline import __version__

MAIN_EXAMPLE = """\
commands:
  arlayout PHOTO --furniture LIST.yaml   furnish one photo (this page)
  arlayout batch DIR ...                 furnish every photo in a folder
  arlayout render OUT/scene.json         re-render a scene after editing it by hand
  arlayout edit OUT_DIR                  rearrange a furnished photo in the browser
  arlayout calibrate IMAGES... ...       calibrate a camera from views of a board
  arlayout board ...                     write a printable board (PDF and PNG)
  arlayout segment PHOTO --out mask.png  the floor mask of any photo
  arlayout models install NAME           install a pretrained network (arlayout models list)

example:
  arlayout examples/room.jpg --furniture examples/living-room.yaml
  arlayout photo.jpg --furniture list.yaml --board 9x6 --square 0.025 --camera camera.yaml --out out/photo

--board counts INNER corners: a board of 10 x 7 squares has 9 x 6 inner corners.
Outputs in --out (default arlayout-out/<photo stem>/): composite.png, scene.json,
plan.png, overlay.png, mask.png, timings.json.
"""


def _build_main_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="arlayout",
        description="Furnish a photo of an empty room that shows a printed checkerboard lying on the floor.",
        epilog=MAIN_EXAMPLE,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("photo", help="photo of the room (JPEG, PNG, WebP, TIFF) with the board on the floor")
    p.add_argument("--furniture", "-f", required=True, metavar="LIST.yaml", help="what to place (see examples/*.yaml)")
    p.add_argument("--out", "-o", metavar="DIR", help="output folder (default arlayout-out/<photo stem>/)")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary on stdout")
    _add_run_options(p)
    _add_log_options(p)
    p.add_argument("--version", action="version", version=f"arlayout {__version__}")
    return p


def _setup_logging(verbose: int, quiet: bool) -> None:
    level = logging.ERROR if quiet else (logging.DEBUG if verbose > 1 else logging.INFO if verbose else logging.WARNING)
    logging.basicConfig(level=level, format="%(levelname)s %(name)s: %(message)s", stream=sys.stderr)


def _note_cold_solver(quiet: bool) -> None:
    """Say on stderr, before a long silence, that numba compiles on this first run."""
    from pipeline.layout import solver_compiled

    if not quiet and not solver_compiled():
        print("note: first run on this machine: numba compiles the layout solver and the renderer before they run "
              "(a minute or two, once; it keeps them for the next runs; `bash .ci/setup.sh` does it ahead of time)",
              file=sys.stderr)


def _fail(exc: BaseException) -> int:
    print(f"error: {type(exc).__name__}: {exc}", file=sys.stderr)
    return 1


BATCH_EXAMPLE = """\
example:
  arlayout batch photos/ --furniture examples/living-room.yaml --out out/ --workers 2

Every image in the folder (jpg, jpeg, png, webp, tif, tiff) goes to OUT/<stem>/.
A rerun skips photos already done with the same inputs and settings.
At the end: OUT/summary.csv and OUT/index.html (open it in a browser).
Exit code 1 when any photo failed.
"""


def _word(parse):
    """An argparse ``type`` from a parse function of :mod:`pipeline.options` (its ValueError becomes the usage error)."""

    def word(text: str):
        try:
            return parse(text)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e)) from None

    word.__name__ = parse.__name__
    return word


def _add_run_options(p, names=None, *, help: dict | None = None) -> None:
    """Add the flags of the ``RunOptions`` fields ``names`` (default all) to ``p``, as their metadata defines them.

    Each value lands in ``args.<field name>``, None when not given (the
    field's default then); ``help`` replaces a field's help text where a
    subcommand uses the option otherwise.
    """
    from pipeline.options import RunOptions, option_flags

    flags, defaults = option_flags(), RunOptions()
    for name in names or flags:
        spec = flags[name]
        choices = spec.choices() if spec.choices is not None else None
        text = (help or {}).get(name, spec.help).format(default=getattr(defaults, name), choices=", ".join(choices or ()))
        if spec.switch:
            p.add_argument(spec.flag, dest=name, action="store_true", default=None, help=text)
        else:
            p.add_argument(spec.flag, dest=name, default=None, metavar=spec.metavar, choices=choices, help=text,
                           type=None if spec.parse is None else _word(spec.parse))


def _add_log_options(p: argparse.ArgumentParser, *, quiet: str = "only errors") -> None:
    p.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    p.add_argument("-q", "--quiet", action="store_true", help=quiet)


def _options(args):
    """``RunOptions`` from the run options on ``args`` (those the subcommand has), defaults for the others."""
    from pipeline.options import RunOptions, option_flags

    return RunOptions.from_cli(**{name: getattr(args, name) for name in option_flags() if hasattr(args, name)})


class _Progress:
    """A one-line progress bar on stderr: count, rate, ETA, last photo."""

    def __init__(self, enabled: bool):
        import time

        self.quiet = not enabled  # -q: no bar, no lines
        self.enabled = enabled and sys.stderr.isatty()
        self.t0 = time.perf_counter()
        self.first = None

    def __call__(self, done: int, total: int, outcome) -> None:
        import time

        if self.quiet:
            return
        now = time.perf_counter()
        if outcome.status == "skipped":
            self.t0 = now
            self.first = done
            return
        if self.first is None:
            self.first = done - 1
        n = done - self.first
        rate = n / max(now - self.t0, 1e-9)
        eta = (total - done) / rate if rate > 0 else float("inf")
        width = 24
        fill = int(width * done / max(total, 1))
        line = f"[{'#' * fill}{'.' * (width - fill)}] {done}/{total}  {rate:.2f} photo/s  ETA {eta:4.0f} s  {outcome.photo}: {outcome.status}"
        if self.enabled:
            print("\r" + line[:120].ljust(120), end="" if done < total else "\n", file=sys.stderr, flush=True)
        else:
            print(line, file=sys.stderr, flush=True)


def _main_batch(argv: list[str]) -> int:
    from pipeline.options import parse_positive_int

    p = argparse.ArgumentParser(prog="arlayout batch", description="Furnish every photo in a folder.", epilog=BATCH_EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("folder", help="folder of photos")
    p.add_argument("--furniture", "-f", required=True, metavar="LIST.yaml", help="what to place in every photo")
    p.add_argument("--out", "-o", required=True, metavar="OUT", help="output folder")
    p.add_argument("--workers", type=_word(parse_positive_int), default=None, help="parallel workers (default: the number of cores)")
    p.add_argument("--executor", choices=("local", "ray"), default="local", help="local process pool, or a Ray cluster")
    p.add_argument("--address", default=None, metavar="RAY_ADDRESS", help="Ray cluster address (default: start a local Ray)")
    p.add_argument("--recursive", "-r", action="store_true", help="also photos in subfolders")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary on stdout")
    _add_run_options(p)
    _add_log_options(p)
    args = p.parse_args(argv)
    _setup_logging(args.verbose, args.quiet)
    from pipeline.batch import run_batch
    from pipeline.errors import USER_ERRORS

    _note_cold_solver(args.quiet)
    try:
        res = run_batch(
            args.folder, args.furniture, args.out, options=_options(args), workers=args.workers,
            executor=args.executor, address=args.address, recursive=args.recursive, progress=_Progress(not args.quiet),
        )
    except USER_ERRORS as e:
        return _fail(e)
    if args.json:
        print(json.dumps({"summary": res.summary_line(), "photos": [o.row() for o in res.outcomes]}, indent=2))
    print(res.summary_line(), file=sys.stderr if args.json else sys.stdout)  # with -q too: the batch's one line of result
    return 1 if res.failed else 0


CALIBRATE_EXAMPLE = """\
example:
  arlayout calibrate photos/calib/ --board 9x6 --square 20mm --out camera.yaml   # arlayout board's default board
  arlayout calibrate left*.jpg --board 9x6 --square 0.025 --fix-aspect-ratio --out camera.yaml
  arlayout calibrate shots/ --charuco 7x5 --square 25mm --marker 19mm --out camera.yaml
  arlayout room.jpg --furniture list.yaml --camera camera.yaml ...

--board counts INNER corners (where four squares meet): a board of 10 x 7 squares
has 9 x 6 inner corners. --charuco counts SQUARES, as OpenCV does; a ChArUco
board may be partly hidden or cut off in a photo. Take 10 to 20 photos of the board (print one with
`arlayout board`) from different angles and distances, with the board near every
part of the frame, all at the same zoom and resolution. Portrait photos of a
landscape camera are turned back; photos of another size are refused.
Writes the camera file (OpenCV FileStorage YAML: camera_matrix,
distortion_coefficients, image_width, image_height, rms, per_view_rms, std_dev,
board, flags) and a coverage picture beside it (camera.yaml -> camera-coverage.png).

Corner refinement: by default each corner is refined with a cornerSubPix
half-window of 0.4 of a square, which never reaches a neighbouring corner.
OpenCV's calibration sample uses an 11 px half-window; to reproduce its
reference result on its own left*.jpg views (fx 535.916 px, RMS 0.3926 px) add
--subpix-window 11 --keep-outliers: fx 535.951 px, RMS 0.3928 px. The default
refinement gives fx 535.409 px (-0.1 %) at RMS 0.340 px on the same views (without
--keep-outliers an 11 px window makes left02.jpg, whose squares are small, an outlier).
"""


def _board_arg(text: str) -> tuple[int, int]:
    from pipeline.calibrate import BoardSpecError, parse_board

    try:
        return parse_board(text)
    except BoardSpecError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _square_arg(text: str) -> float:
    from pipeline.calibrate import BoardSpecError, parse_length

    try:
        return parse_length(text)
    except BoardSpecError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _squares_arg(text: str) -> tuple[int, int]:
    import re

    m = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if m is None:
        raise argparse.ArgumentTypeError(f"cannot read {text!r}: give the ChArUco board's SQUARES as SXxSY, e.g. 7x5")
    return int(m.group(1)), int(m.group(2))


def _add_board_options(p: argparse.ArgumentParser, *, defaults: bool = False) -> None:
    """--board/--charuco, --square, --marker, --dict; ``defaults``: the default board (``arlayout board``) when none is given."""
    from pipeline.calibrate import DEFAULT_BOARD, DEFAULT_SQUARE

    g = p.add_mutually_exclusive_group(required=not defaults)
    g.add_argument("--board", type=_board_arg, metavar="COLSxROWS", help="checkerboard: INNER corners, e.g. 9x6 for a board of 10 x 7 squares"
                   + (f" (default {DEFAULT_BOARD}, the board a run assumes)" if defaults else ""))
    g.add_argument("--charuco", type=_squares_arg, metavar="SXxSY", help="ChArUco board instead: SQUARES (not corners), e.g. 7x5 (6 x 4 inner corners)")
    p.add_argument("--square", required=not defaults, default=_square_arg(DEFAULT_SQUARE) if defaults else None, type=_square_arg, metavar="SIZE",
                   help="side of one square: metres (0.025) or with a unit (25mm, 2.5cm, 1in)"
                   + (f" (default {DEFAULT_SQUARE}, which prints on A4 and on Letter)" if defaults else ""))
    p.add_argument("--marker", type=_square_arg, default=None, metavar="SIZE", help="ChArUco only: side of one marker (default 0.75 of --square)")
    p.add_argument("--dict", default="DICT_5X5_100", metavar="NAME", help="ChArUco only: ArUco dictionary (default DICT_5X5_100)")


def _board_spec(args):
    """BoardSpec or CharucoSpec from --board/--charuco, --square, --marker, --dict (raises the packages' spec errors)."""
    from pipeline.calibrate import BoardSpec
    from pipeline.calibrate import CharucoSpec

    if args.charuco is not None:
        marker = args.marker if args.marker is not None else round(0.75 * args.square, 6)
        return CharucoSpec(args.charuco[0], args.charuco[1], args.square, marker, args.dict)
    if args.board is None:  # `arlayout board` without --board: the default board
        from pipeline.calibrate import DEFAULT_BOARD

        args.board = _board_arg(DEFAULT_BOARD)
    return BoardSpec(args.board[0], args.board[1], args.square)


def _main_calibrate(argv: list[str]) -> int:
    p = argparse.ArgumentParser(
        prog="arlayout calibrate", description="Calibrate a camera from several photos of a printed checkerboard.",
        epilog=CALIBRATE_EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("images", nargs="+", metavar="IMAGE|DIR", help="photos of the board, or folders of them")
    _add_board_options(p)
    p.add_argument("--out", "-o", default="camera.yaml", metavar="CAMERA.yaml", help="camera file to write (.yaml or .xml; default camera.yaml)")
    p.add_argument("--fix-aspect-ratio", action="store_true", help="keep fx = fy (square pixels)")
    p.add_argument("--fix-principal-point", action="store_true", help="keep the principal point at the image centre")
    p.add_argument("--no-tangential", action="store_true", help="no tangential distortion (p1 = p2 = 0)")
    k3 = p.add_mutually_exclusive_group()
    k3.add_argument("--fix-k3", dest="fix_k3", action="store_const", const=True, default=None, help="k3 = 0 (advised with fewer than 10 views); default: k3 free unless the fit folds back inside the image")
    k3.add_argument("--free-k3", dest="fix_k3", action="store_const", const=False, help="k3 free even when the fit folds back (only warn)")
    p.add_argument("--keep-outliers", action="store_true", help="keep views whose RMS is far above the others (default: drop them and name them)")
    p.add_argument("--subpix-window", type=int, default=None, metavar="N", help="refine corners again with this cornerSubPix half-window in pixels (OpenCV's sample uses 11; see below); default: 0.4 of a square")
    _add_log_options(p, quiet="no progress lines")
    args = p.parse_args(argv)
    if args.subpix_window is not None and not 1 <= args.subpix_window <= 50:
        p.error(f"--subpix-window must be from 1 to 50 pixels, got {args.subpix_window}")
    _setup_logging(args.verbose, args.quiet)
    from pathlib import Path

    from pipeline.calibrate import CalibrationError
    from pipeline.calibrate import calibrate_detections, coverage_image, detect_views, expand_image_paths, write_camera_file
    from pipeline.errors import ArlayoutError
    from pipeline.imageio import write_image_atomic

    def progress(done, total, view):
        if not args.quiet:
            print(f"[{done:{len(str(total))}d}/{total}] {view.line()}", file=sys.stderr, flush=True)

    out = Path(args.out)
    try:
        spec = _board_spec(args)
        paths = expand_image_paths(args.images)
        views = detect_views(paths, spec, subpix_window_px=args.subpix_window, progress=progress)
        calib = calibrate_detections(
            views, spec, fix_aspect_ratio=args.fix_aspect_ratio, fix_principal_point=args.fix_principal_point,
            no_tangential=args.no_tangential, fix_k3=args.fix_k3, drop_outliers=not args.keep_outliers,
        )
        out.parent.mkdir(parents=True, exist_ok=True)
        write_camera_file(out, calib)
        cov = write_image_atomic(out.with_name(f"{out.stem}-coverage.png"), coverage_image(calib))
    except (CalibrationError, ArlayoutError, OSError) as e:
        return _fail(e)
    print("\n".join(calib.summary_lines()))
    print(f"wrote {out} and {cov}")
    return 0


BOARD_EXAMPLE = """\
example:
  arlayout board                          # the default board: 9x6 inner corners, 20 mm squares, A4
  arlayout board --paper letter --out board.pdf
  arlayout board --board 9x6 --square 20mm --paper a4 --out board.pdf
  arlayout board --board 9x6 --square 0.03 --paper a3 --out board.pdf --dpi 600
  arlayout board --charuco 7x5 --square 25mm --marker 19mm --out charuco.pdf

--board counts INNER corners: a board of 10 x 7 squares has 9 x 6 inner corners.
Writes board.pdf (true scale) and board.png (at --dpi). Print at 100 % ("actual
size", not "fit to page"), then measure the 10 cm ruler and one square. A run
finds the square's size from the sheet around the board (A4, Letter, A3) when
the sheet is seen against a darker floor; pass the measured size to --square to
be sure.
"""


def _main_board(argv: list[str]) -> int:
    p = argparse.ArgumentParser(
        prog="arlayout board", description="Write a printable checkerboard at true scale (PDF and PNG).",
        epilog=BOARD_EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _add_board_options(p, defaults=True)
    p.add_argument("--paper", choices=("a4", "letter", "a3"), default="a4", help="paper size (default a4)")
    p.add_argument("--out", "-o", default="board.pdf", metavar="BOARD.pdf", help="PDF to write; the PNG goes beside it (default board.pdf)")
    p.add_argument("--dpi", type=int, default=300, help="resolution of the PNG, 72 to 1200 (default 300)")
    args = p.parse_args(argv)
    if not 72 <= args.dpi <= 1200:
        p.error(f"--dpi must be from 72 to 1200, got {args.dpi}")
    from pipeline.calibrate import CalibrationError
    from pipeline.boardprint import write_board
    from pipeline.errors import ArlayoutError

    try:
        spec = _board_spec(args)
        pdf, png = write_board(spec, args.out, paper=args.paper, dpi=args.dpi)
    except (CalibrationError, ArlayoutError, OSError) as e:
        return _fail(e)
    what = f"{spec.name} squares" if args.charuco else f"{spec.name} inner corners"
    print(f"wrote {pdf} and {png} ({what}, {spec.square_m * 1000:g} mm squares, {args.paper}); "
          "print at 100 % and check the 10 cm ruler")
    return 0


RENDER_EXAMPLE = """\
example:
  arlayout room.jpg --furniture list.yaml --out out/room
  (edit out/room/scene.json by hand: an object's pos_m, its yaw_rad, delete one)
  arlayout render out/room/scene.json
  arlayout render out/room/scene.json --out out/room-edit --photo photos/room.jpg --json

Calibration and segmentation are not redone: scene.json keeps the camera and the
floor, mask.png beside it the floor mask. The original photo is found where
scene.json records it (relative to the run's folder, so a folder moved with its
photo still finds it), else by name beside the run's folder (or from a batch's
record); a moved photo needs --photo. Its bytes must be those recorded in
scene.json (sha256), and so must those of custom meshes.
Rewrites composite.png, plan.png, overlay.png and scene.json (report recomputed).
Overlaps and objects off the floor are reported and named; they do not change the
exit code (0). Exit code 1 when scene.json, the photo or the mask cannot be had.
"""


def _main_render(argv: list[str]) -> int:
    p = argparse.ArgumentParser(
        prog="arlayout render", description="Re-render a scene after a hand edit of its scene.json, re-checking its hard constraints.",
        epilog=RENDER_EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scene", metavar="OUT/scene.json", help="scene.json of an arlayout run, edited or not")
    p.add_argument("--out", "-o", metavar="DIR", default=None, help="output folder (default: the scene's own folder, overwritten)")
    p.add_argument("--photo", metavar="PATH", default=None, help="the original photo, when it is not where scene.json records it (moved)")
    p.add_argument("--furniture", "-f", metavar="LIST.yaml", default=None,
                   help="the furniture list, to re-check its constraints, when it is not found by name")
    p.add_argument("--json", action="store_true", help="print a machine-readable summary on stdout")
    _add_log_options(p)
    args = p.parse_args(argv)
    _setup_logging(args.verbose, args.quiet)
    from pipeline.errors import USER_ERRORS
    from pipeline.rerender import rerender_scene

    try:
        res = rerender_scene(args.scene, out_dir=args.out, photo=args.photo, furniture=args.furniture)
    except USER_ERRORS as e:
        return _fail(e)
    if args.json:
        print(json.dumps(res.summary(), indent=2))
    if not args.quiet:
        for line in res.problems:
            print(f"warning: {line}", file=sys.stderr)
        print(res.summary_line(), file=sys.stderr if args.json else sys.stdout)
    return 0


SEGMENT_EXAMPLE = """\
example:
  arlayout segment photo.jpg --out mask.png
  arlayout segment photo.jpg --out mask.png --board 9x6 --square 25mm
  arlayout segment photo.jpg --out mask.png --segmenter onnx --segmenter-model my-ade20k.yaml

Writes the floor mask (white = floor) at the photo's size. Works on any photo:
without --board there are no priors; with --board the board is found and its
priors are used (the board is floor, nothing above the horizon is).
--segmenter auto (default) runs the shipped model refined by GrabCut and falls
back to GrabCut alone when the model is missing or implausible; which ran and
why is printed. --segmenter-model takes a model card (YAML beside an .onnx).
"""


SEGMENT_HELP = {
    "segmenter_model": "model card of the network for onnx/auto (default: the shipped model)",
    "board": "INNER corners of a board on the floor: use its priors (default: no board, no priors)",
    "square": "side of one square (with --board; default: from the sheet around the board, else 20mm)",
    "camera_file": "OpenCV camera file (with --board)",
    "ground": "with the pretrained scene parser: the floor (default), the outdoor ground, or pick (auto)",
}
"""Help of the run options ``arlayout segment`` takes, where it uses them otherwise than a run."""


def _main_segment(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="arlayout segment", description="Write the floor mask of a photo.",
                                epilog=SEGMENT_EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("photo", help="photo (JPEG, PNG, WebP, TIFF), with or without a board")
    p.add_argument("--out", "-o", required=True, metavar="MASK.png", help="mask to write (PNG, 255 = floor)")
    _add_run_options(p, ("segmenter", "segmenter_model", "board", "square", "camera_file"), help=SEGMENT_HELP)
    p.add_argument("--prob-out", default=None, metavar="PROB.png", help="also write the floor probability (0..255)")
    _add_run_options(p, ("ground",), help=SEGMENT_HELP)
    p.add_argument("--json", action="store_true", help="print a machine-readable summary on stdout")
    _add_log_options(p)
    args = p.parse_args(argv)
    _setup_logging(args.verbose, args.quiet)
    from pipeline.errors import USER_ERRORS
    from pipeline.floor import segment_floor
    from pipeline.imageio import read_photo, write_image_atomic
    from pipeline.run import calibrate_stage

    try:
        opts = _options(args)
        photo = read_photo(args.photo)
        camera = board = None
        if args.board is not None:
            camera, board, _ = calibrate_stage(photo.rgb, opts, name=photo.path.name)
        seg = segment_floor(photo.rgb, camera, board, segmenter=opts.segmenter, model_card=opts.segmenter_model,
                            ground=opts.ground)
        write_image_atomic(args.out, seg.mask.astype("uint8") * 255)
        if args.prob_out:
            write_image_atomic(args.prob_out, (seg.probability * 255 + 0.5).astype("uint8"))
    except (*USER_ERRORS, OSError) as e:
        return _fail(e)
    reason = seg.info.get("auto", {}).get("reason", f"{opts.segmenter} was asked for")
    summary = {"photo": args.photo, "mask": args.out, "segmenter": seg.segmenter, "reason": reason,
               "floor_fraction": round(seg.floor_fraction, 4), "board": board is not None}
    if args.json:
        print(json.dumps(summary, indent=2))
    elif not args.quiet:
        print(f"wrote {args.out}: {100 * seg.floor_fraction:.1f} % floor by {seg.segmenter} ({reason})"
              + ("" if board is not None else "; no board, no priors"))
        if seg.info.get("auto", {}).get("network"):
            print(seg.info["auto"]["network"])
    return 0


MODELS_EXAMPLE = """\
example:
  arlayout models install ade20k-mosaic-r3
  arlayout models install ade20k-mosaic-r3 --from mobile_segmenter_r3_quant_argmax_uint8.tflite
  arlayout models list

install fetches the network's file from its upstream location (or takes it from
--from FILE, or a folder holding it), checks its sha256, translates it to ONNX
and writes model.onnx, its card model.yaml and LICENCE.md into the model
folder: $ARLAYOUT_MODELS, else $XDG_DATA_HOME/arlayout/models
(~/.local/share/arlayout/models). Nothing of it is part of arlayout.
"""


def _main_models(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="arlayout models", description="Install and list pretrained networks in the user's model folder.",
                                epilog=MODELS_EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="action", required=True, metavar="{install,list}")
    inst = sub.add_parser("install", help="install a network (download or --from FILE), checked by its sha256")
    inst.add_argument("name", help="the network, e.g. ade20k-mosaic-r3")
    inst.add_argument("--from", dest="source", default=None, metavar="FILE", help="the network's file (or a folder holding it) instead of downloading it")
    inst.add_argument("--force", action="store_true", help="translate and write it again even when it is installed")
    sub.add_parser("list", help="say which networks are installed, and where")
    args = p.parse_args(argv)
    from pipeline.errors import USER_ERRORS
    from pipeline.installed_models import KNOWN_MODELS, install_model, list_installed, models_dir

    try:
        if args.action == "install":
            print(install_model(args.name, args.source, force=args.force).line())
            return 0
        found = list_installed()
    except (*USER_ERRORS, OSError) as e:
        return _fail(e)
    for m in found:
        print(m.line())
    missing = sorted(set(KNOWN_MODELS) - {m.name for m in found})
    if not found:
        print(f"no network installed in {models_dir()}")
    for name in missing:
        print(f"not installed: {name} (arlayout models install {name})")
    return 0


EDIT_EXAMPLE = """\
example:
  arlayout edit out/room                                  edit a finished run in the browser
  arlayout edit examples/room.jpg --furniture examples/living-room.yaml --out out/room

Prints a URL with a random token; open it in a browser on this machine. Drag a
piece on the photo or on the plan; [ and ] (or the handle on the plan) turn it,
Delete removes it, Ctrl-Z / Ctrl-Y undo and redo. On each drop the layout is
re-solved with that piece pinned and a preview rendered; Save writes scene.json
and every output at full resolution (the old files kept as *.prev until done).
Listens on 127.0.0.1 only, unless --host says otherwise. Ctrl-C stops it.
"""


def _main_edit(argv: list[str]) -> int:
    p = argparse.ArgumentParser(prog="arlayout edit", description="Rearrange a furnished photo in the browser.",
                                epilog=EDIT_EXAMPLE, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("target", metavar="OUT_DIR | PHOTO", help="a finished run's folder, or a photo to furnish first")
    p.add_argument("--furniture", "-f", metavar="LIST.yaml", default=None,
                   help="the furniture list (needed with a PHOTO; for OUT_DIR found by name when left out)")
    p.add_argument("--out", "-o", metavar="DIR", default=None, help="with a PHOTO: the run's folder (default arlayout-out/<photo stem>/)")
    p.add_argument("--photo", metavar="PATH", default=None, help="with OUT_DIR: the original photo, when it is not found by name")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--port", type=int, default=0, help="port (default: a free one)")
    _add_run_options(p.add_argument_group("run options", "with a PHOTO, how it is furnished first; --seed also seeds the re-solves"),
                     help={"seed": "seed of the run (with a PHOTO) and of the re-solves"})
    _add_log_options(p, quiet="only errors (the URL is still printed)")
    args = p.parse_args(argv)
    _setup_logging(args.verbose, args.quiet)
    from pathlib import Path

    from pipeline.errors import USER_ERRORS
    from pipeline.options import option_flags

    target = Path(args.target)
    if not target.exists():
        p.error(f"{target}: no such file or folder; give a run's folder (with scene.json) or a photo")
    if not (0 <= args.port <= 65535):
        p.error(f"--port must be 0..65535, got {args.port}")
    given = [flag.flag for name, flag in option_flags().items() if name != "seed" and getattr(args, name) is not None]
    if given and not target.is_file():
        p.error(f"{', '.join(given)} only apply with a PHOTO to furnish; {target} is a finished run, which keeps its settings")
    try:
        from pipeline.edit.server import LOCAL_HOSTS, serve
        from pipeline.edit.session import EditSession

        photo = args.photo
        if target.is_file():
            if args.furniture is None:
                p.error("with a PHOTO, --furniture LIST.yaml is required (or give a finished run's folder)")
            from pipeline.run import default_out_dir, run_photo

            _note_cold_solver(args.quiet)
            out = Path(args.out) if args.out else default_out_dir(target)
            res = run_photo(target, args.furniture, out_dir=out, options=_options(args))
            if not args.quiet:
                print(res.summary_line(), file=sys.stderr)
            target, photo = out, target
        if args.host not in LOCAL_HOSTS:
            print(f"warning: listening on {args.host}: anyone who can reach this address and has the URL can edit "
                  "and overwrite the run; use the default 127.0.0.1 unless you need it", file=sys.stderr)
        session = EditSession(target, furniture=args.furniture, photo=photo, seed=args.seed or 0)
        if not session.constraints_checked:
            print("note: the furniture list was not found beside the run: its constraints are not checked "
                  "(pass --furniture LIST.yaml)", file=sys.stderr)

        def ready(url):
            print(f"arlayout edit: {session.out_dir} at {url}  (Ctrl-C stops)", flush=True)

        serve(session, host=args.host, port=args.port, on_ready=ready)
    except USER_ERRORS as e:
        return _fail(e)
    if session.version != session.saved_version and not args.quiet:
        print("note: stopped with unsaved edits; the run's files are as last saved", file=sys.stderr)
    return 0


SUBCOMMANDS = {"batch": _main_batch, "render": _main_render, "calibrate": _main_calibrate, "board": _main_board, "segment": _main_segment}
SUBCOMMANDS["models"] = _main_models
SUBCOMMANDS["edit"] = _main_edit


def _main_synthroom(argv: list[str]) -> int:
    """``arlayout synthroom``: the synthetic room generator's command (tooling, imported only for it)."""
    from models.synthroom.cli import main as synthroom_main

    return synthroom_main(argv)


SUBCOMMANDS["synthroom"] = _main_synthroom


INTERRUPTED_EXIT = 130
"""Exit status after Ctrl-C (128 + SIGINT), as shells report it."""


def main(argv: list[str] | None = None) -> int:
    """Run ``arlayout``; Ctrl-C ends it with one line on stderr and exit status 130, no traceback."""
    try:
        return _main(argv)
    except KeyboardInterrupt:
        print("error: interrupted (Ctrl-C); outputs are written only when complete, so nothing half-written "
              "was left: run the same command again to finish", file=sys.stderr)
        return INTERRUPTED_EXIT


def _main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in ("--version", "-V"):
        print(f"arlayout {__version__}")
        return 0
    if argv and argv[0] in SUBCOMMANDS:
        return SUBCOMMANDS[argv[0]](argv[1:])
    parser = _build_main_parser()
    args = parser.parse_args(argv)
    _setup_logging(args.verbose, args.quiet)

    from pipeline.errors import USER_ERRORS
    from pipeline.run import run_photo

    _note_cold_solver(args.quiet)
    try:
        result = run_photo(args.photo, args.furniture, out_dir=args.out, options=_options(args))
    except USER_ERRORS as e:
        return _fail(e)
    summary = result.summary()
    if args.json:
        print(json.dumps(summary, indent=2))
    elif not args.quiet:
        print(result.summary_line())
    return 0


if __name__ == "__main__":
    sys.exit(main())
