"""One photo through every stage: calibrate, segment, fit the floor, lay out, render, composite.

Each stage is a function with plain inputs and outputs; :func:`run_photo`
calls them in a row, keeps everything in memory, and writes the outputs only
when every stage has succeeded (each file atomically), so a failed run leaves
nothing behind.

>>> RunOptions().board
'9x6'
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math
import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely.geometry

from pipeline.errors import ArlayoutError, FurnitureDidNotFit, NoFloorFound
from pipeline.options import RunOptions
from pipeline.scene import Board, Camera, Floor, Placement, Scene

log = logging.getLogger("arlayout")

__all__ = ["RunOptions", "RunResult", "run_photo", "calibrate_stage", "segment_stage", "floor_stage", "layout_stage", "render_stage", "measure_layout"]

OUTPUT_FILES = ("composite.png", "scene.json", "scene.glb", "plan.png", "overlay.png", "mask.png", "timings.json")


@dataclass
class RunResult:
    """What :func:`run_photo` returns."""

    scene: Scene
    out_dir: Path | None
    timings_s: dict
    composite: np.ndarray = field(repr=False)
    warnings: tuple[str, ...] = ()
    photo_rgb: np.ndarray | None = field(default=None, repr=False)
    """The photo as the run read it (EXIF orientation applied)."""
    variant_scenes: tuple[Scene, ...] = field(default=(), repr=False)
    """With ``variants`` K > 1: the scenes of layouts 2 .. K (written to ``variant-2/`` .. ``variant-K/``)."""

    def summary(self) -> dict:
        r = self.scene.report
        return {
            "photo": self.scene.photo.get("name"),
            "out_dir": None if self.out_dir is None else str(self.out_dir),
            "placed": r.get("placed"),
            "unplaced": r.get("unplaced", []),
            "collisions": r.get("collisions"),
            "out_of_floor": r.get("out_of_floor"),
            "focal_px": float(self.scene.camera.K[0, 0]),
            "intrinsics_source": self.scene.camera.intrinsics_source,
            "camera_height_m": self.scene.camera.height_m,
            "board_rms_px": None if self.scene.board is None else self.scene.board.reprojection_rms_px,
            "floor_area_m2": None if self.scene.floor is None else float(self.scene.floor.polygon.area),
            "timings_s": self.timings_s,
            "warnings": list(self.warnings),
        }

    def summary_line(self) -> str:
        r = self.scene.report
        s = f"{self.scene.photo.get('name')}: placed {r.get('placed')} objects"
        if r.get("unplaced"):
            s += f" ({len(r['unplaced'])} did not fit: {', '.join(r['unplaced'])})"
        s += f", {r.get('collisions')} collisions, {r.get('out_of_floor')} off the floor"
        from pipeline.layout import unmet_constraints

        unmet = len(unmet_constraints(r))
        if unmet:
            s += f", {unmet} constraint{'s' if unmet > 1 else ''} not met"
        seg = r.get("segmentation") or {}
        if seg.get("ran"):
            s += f", floor by {seg['ran']}" + (f" ({seg['model']})" if seg.get("model") else "")
        if self.out_dir is not None:
            s += f" -> {self.out_dir}/"
        s += f" in {sum(self.timings_s.values()):.1f} s"
        if seg.get("network"):
            s += f"; {seg['network']}"
        return s


@contextmanager
def _timed(timings: dict, name: str):
    log.info("stage %s", name)
    t0 = time.perf_counter()
    try:
        yield
    finally:
        timings[name] = round(time.perf_counter() - t0, 4)


# --- stages ------------------------------------------------------------------


def calibrate_stage(rgb: np.ndarray, options: RunOptions, *, name: str | None = None, exif=None, scale_info: dict | None = None):
    """Board detection, intrinsics and floor pose; returns ``(Camera, Board, warnings)``.

    The square's side is ``options.square``, else the printed sheet's, else
    the default (:func:`pipeline.scale.board_scale`); ``scale_info``, a dict
    when given, receives what decided it (for ``scene.json``). A camera
    height outside :data:`pipeline.scale.HEIGHT_RANGE_M` is warned about.

    Intrinsics come from ``options.camera_file``, else from ``exif`` (the
    photo's :class:`pipeline.imageio.ExifInfo`: its 35 mm equivalent focal
    length, checked against the board), else from the board alone; the
    camera's ``intrinsics_source`` (``"camera_file"``, ``"exif"``, ``"board"``)
    and ``focal_std_px`` say which, and the warnings say why.
    """
    from calibration import BoardSpec, calibrate_single_view, parse_board, parse_length
    from calibration.board import DEFAULT_SQUARE
    from pipeline.scale import board_scale, height_warning

    cols, rows = parse_board(options.board)
    square_m = parse_length(options.square if options.square is not None else DEFAULT_SQUARE)
    spec = BoardSpec(cols, rows, square_m)
    exif_kw = {}
    if exif is not None and options.camera_file is None:
        exif_kw = {"exif_focal_35mm": exif.focal_35mm, "exif_focal_mm": exif.focal_mm}
    cal = calibrate_single_view(rgb, spec, camera_file=options.camera_file, name=name, **exif_kw)
    used_m, info, scale_warnings = board_scale(rgb, cal.corners_px, cols, rows, options.square)
    cam_from_floor = np.array(cal.camera.cam_from_floor, dtype=np.float64)
    cam_from_floor[:3, 3] *= used_m / square_m  # the pose scales with the square; the intrinsics do not
    square_m = used_m
    camera = dataclasses.replace(cal.camera, cam_from_floor=cam_from_floor)
    board = Board(cols, rows, square_m, cal.corners_px, cal.reprojection_rms_px, cal.detector)
    hw = height_warning(camera.height_m, info["source"])
    if scale_info is not None:
        scale_info.update(info)
    return camera, board, tuple(cal.warnings) + tuple(scale_warnings) + ((hw,) if hw else ())


def segment_stage(rgb: np.ndarray, camera: Camera, board: Board | None, options: RunOptions, *,
                  return_info: bool = False):
    """Floor mask (H, W) bool and the name of the segmenter that ran (for ``Floor.segmenter``).

    ``auto`` runs the shipped model refined by GrabCut (``"onnx+grabcut"``),
    or GrabCut alone (``"grabcut"``) when the model file is missing or its
    output is implausible; ``options.segmenter_model`` (when the options
    have it) names another model card. With ``return_info`` a third value,
    a JSON-able dict, says which ran and why (``ran``, ``reason``,
    ``floor_fraction``) for ``scene.json``.
    """
    from pipeline.floor import segment_floor

    seg = segment_floor(rgb, camera, board, segmenter=options.segmenter,
                        model_card=getattr(options, "segmenter_model", None), ground=options.ground)
    if not return_info:
        return seg.mask, seg.segmenter
    auto = seg.info.get("auto", {})
    info = {"requested": options.segmenter, "ran": seg.segmenter, "model": seg.info.get("model"),
            **({"network": auto["network"]} if auto.get("network") else {}),
            "reason": auto.get("reason", f"{options.segmenter} was asked for"),
            "floor_fraction": round(seg.floor_fraction, 4),
            "seconds": round(float(seg.info.get("seconds", {}).get("auto_total",
                                                                   seg.info.get("seconds", {}).get("total", 0.0))), 4)}
    if seg.room is not None:  # the scene parse, for pipeline.room (run_photo takes it out before scene.json)
        info["ground"] = seg.info.get("room", {}).get("ground", "indoor")
        info["_parse"] = seg.room
    return seg.mask, seg.segmenter, info


def floor_stage(mask: np.ndarray, camera: Camera, board: Board, segmenter: str, options: RunOptions) -> Floor:
    from pipeline.floor import fit_floor_polygon

    frac = float(mask.mean())
    if frac < options.min_floor_fraction:
        raise NoFloorFound(
            f"only {100 * frac:.1f} % of the photo looks like floor; take the photo so that the floor "
            "around the board fills a good part of the picture"
        )
    return fit_floor_polygon(
        mask,
        camera,
        board_polygon_m=board.footprint_m(margin_squares=0.0),
        max_distance_m=options.max_distance_m,
        simplify_m=options.simplify_m,
        segmenter=segmenter,
    )


def camera_keep_clear(camera: Camera, clearance_m: float):
    """The floor around the camera's foot point, where furniture would block the view."""
    if clearance_m <= 0:
        return ()
    c = camera.center_floor_m
    return (shapely.geometry.Point(float(c[0]), float(c[1])).buffer(clearance_m, quad_segs=16),)


def layout_stage(furniture, floor: Floor, camera: Camera, options: RunOptions, *, extra_keep_clear=()):
    """Lay the furniture list out: the floor-standing pieces by the floor solver, then small objects by CAPS.

    Returns ``(placements, report)``: the floor furniture in list order, then
    the small objects (with ``support`` and their base height in ``pos_m[2]``);
    the report is the floor solver's, with CAPS's ``unplaced`` items added and
    its own summary under ``caps``.
    """
    from pipeline.caps_stage import place_small_objects, split_furniture
    from pipeline.layout import check_free_floor, solve_furniture_layout, viewer_context

    keep_clear = camera_keep_clear(camera, options.camera_clearance_m) + tuple(extra_keep_clear)
    if furniture.items:  # no floor left for any of it: a named error, not a solver's traceback
        check_free_floor(floor, keep_clear, clearance_m=options.camera_clearance_m)
    floor_list, caps_items = split_furniture(furniture)
    if floor_list.items:
        from pipeline.ranks import solve_with_ranks  # the list's constraints first: catalogue defaults give way

        placements, report = solve_with_ranks(
            floor_list,
            lambda fl, attempt: solve_furniture_layout(fl, floor, seed=options.seed + 7919 * attempt, keep_clear=keep_clear,
                                                       context=viewer_context(camera)),  # the camera is a viewer
            solve_whole=lambda fl, attempt: solve_furniture_layout(fl, floor, seed=options.seed + 7919 * attempt,
                                                                   keep_clear=keep_clear, on_failure="report",
                                                                   context=viewer_context(camera)))
    else:
        placements, report = [], {"unplaced": [], "unplaced_reasons": {}}
    small, caps_report = place_small_objects(
        furniture, placements, floor, scenario=options.scenario, seed=options.seed, keep_clear=keep_clear
    )
    report = dict(report)
    report["unplaced"] = list(report.get("unplaced", [])) + caps_report["unplaced"]
    report["unplaced_reasons"] = {**report.get("unplaced_reasons", {}), **caps_report["unplaced_reasons"]}
    report["caps"] = {k: v for k, v in caps_report.items() if k not in ("unplaced", "unplaced_reasons")}
    return list(placements) + small, report


def measure_layout(placements, floor: Floor, *, floor_coverings=frozenset()) -> dict:
    """Hard-constraint check of placed objects, independent of the solver.

    ``collisions`` counts pairs of overlapping footprints (a floor covering
    such as a rug may lie under furniture), ``out_of_floor`` objects not
    wholly on the floor polygon (holes excluded), ``in_forbidden`` (object,
    forbidden zone) pairs that overlap; :func:`placement_violations` measures them.
    """
    pairs, out, forb = placement_violations(placements, floor.polygon, floor.forbidden, floor_coverings=floor_coverings)
    return {"collisions": len(pairs), "out_of_floor": len(out), "in_forbidden": forb}


def placement_violations(placements, container, forbidden=(), *, floor_coverings=frozenset()):
    """The hard constraints of :func:`synth.check_layout` on placements, by the pipeline's rules.

    Parameters
    ----------
    placements : sequence of Placement
    container : shapely Polygon
        The floor; a footprint not within it grown by 1e-6 m is off it.
    forbidden : sequence of shapely Polygon
        Zones; each (object, zone) pair overlapping by more than 1e-6 m2 counts.
    floor_coverings : set of str
        Ids of rugs and the like: they collide only with each other.

    Returns
    -------
    pairs : list of (int, int)
        Overlapping pairs ``i < j`` (area over 1e-6 m2), in sorted order.
    out : list of int
        Indices of the footprints off the container.
    in_forbidden : int
        Number of overlapping (object, zone) pairs.
    """
    from synth import check_layout

    pos = np.array([np.asarray(p.pos_m, dtype=np.float64)[:2] for p in placements]).reshape(-1, 2)
    yaw = np.array([float(p.yaw_rad) for p in placements], dtype=np.float64)
    size = np.array([np.asarray(p.size_m, dtype=np.float64)[:3] for p in placements]).reshape(-1, 3)
    rug = [p.id in floor_coverings for p in placements]
    grown = container.buffer(1e-6)
    chk = check_layout(pos, yaw, size, grown)
    pairs = [(i, j) for i, j, _ in chk["overlaps"] if rug[i] == rug[j]]
    out = [int(i) for i in np.flatnonzero(chk["outside_m2"] > 0.0)]
    forb = sum(int(np.sum(check_layout(pos, yaw, size, grown, (z,))["forbidden_m2"] > 1e-6)) for z in forbidden)
    return pairs, out, forb


SSAA_MAX_PIXELS = 1_300_000
"""Frames up to this size (1280x960 and smaller) are rendered at 2x supersampling on top of 4x MSAA.

Larger frames get 4x MSAA alone (and above 4 Mpx the split path of
``render_objects``): their pixels are small enough that the edges look the
same, and 2x supersampling of a 2 Mpx frame costs about as much as the rest
of the run's rendering and compositing together.
"""


def render_stage(rgb: np.ndarray, camera: Camera, placements, mask: np.ndarray, *, board: Board | None = None,
                 light_override: dict | None = None, jpeg_quality: int | None = None,
                 standing_mask: np.ndarray | None = None):
    """Render the placements with the photo's camera (lens distortion included) and composite them with shadows.

    The board is the light meter (:func:`pipeline.look.estimate_look`): the
    furniture is rendered in linear light under the photo's light
    (:func:`pipeline.light.estimate_photo_light`) and composited through the
    photo's response, blur, noise and ``jpeg_quality``
    (:func:`pipeline.composite.composite_look`);
    frames of up to :data:`SSAA_MAX_PIXELS` (1.3 Mpx) are supersampled 2x on top of 4x MSAA. With a
    ``board``, a virtual copy of it is rendered at the recovered pose and its
    corners measured against the detected ones (``board_alignment_px``).

    Returns
    -------
    composite : ndarray of shape (H, W, 3) and dtype uint8
    report_extra : dict
        ``lighting``, ``render_ssaa``, ``lens_distortion_rendered`` and,
        with a board, ``board_alignment_px`` (None when it cannot be measured).
    """
    from pipeline.composite import composite_look
    from pipeline.light import estimate_lighting, estimate_photo_light
    from pipeline.look import estimate_look, linear_lighting
    from pipeline.render import BoardAlignmentError, board_alignment_px, objects_from_placements, render_objects

    w, h = camera.size_wh
    ssaa = 2 if w * h <= SSAA_MAX_PIXELS else 1
    # the board is the light meter: the photo's response, blur and noise, then its light in linear terms
    look = estimate_look(rgb, camera, board, jpeg_quality=jpeg_quality)
    target = np.mean([p.pos_m[:2] for p in placements], axis=0) if len(placements) else None
    plight = estimate_photo_light(rgb, mask, camera, look, board=board, target_xy_m=target)
    light, penumbra = plight.lighting, plight.penumbra_m
    if light_override:  # the override's direction wins; the levels stay normalised to the paper
        o = estimate_lighting(rgb, mask, camera, override=light_override)
        light = linear_lighting(o.key_dir_floor, plight.ambient_share, source="override")
    objects = objects_from_placements(placements)
    rr = render_objects(camera, objects, light=light, ssaa=ssaa, penumbra_m=penumbra)
    extra = {
        "lighting": {**light.to_dict(), **{k: v for k, v in plight.to_dict().items() if k not in light.to_dict()}},
        "photometry": look.to_dict(),
        "render_ssaa": ssaa,
        "lens_distortion_rendered": bool(np.any(np.asarray(camera.dist_coeffs) != 0)),
    }
    if board is not None:
        try:
            extra["board_alignment_px"] = round(board_alignment_px(camera, board), 4)
        except BoardAlignmentError as e:
            log.warning("board alignment not measured: %s", e)
            extra["board_alignment_px"] = None
    return composite_look(rgb, rr, mask, look, camera=camera, standing_mask=standing_mask), extra


# --- the whole run ---------------------------------------------------------------


def default_out_dir(photo_path: str | Path) -> Path:
    return Path("arlayout-out") / Path(photo_path).stem


def run_photo(
    photo_path: str | Path,
    furniture_path: str | Path,
    *,
    out_dir: str | Path | None = None,
    options: RunOptions | None = None,
    write: bool = True,
) -> RunResult:
    """Furnish one photo; the Python API behind ``arlayout PHOTO --furniture LIST``.

    Parameters
    ----------
    photo_path : path
        The photo, with the board lying on the floor.
    furniture_path : path
        The furniture list (YAML).
    out_dir : path, optional
        Where the outputs go (default ``arlayout-out/<photo stem>/``).
    options : RunOptions, optional
        Settings; defaults match the shipped example.
    write : bool
        Write the output files (``False`` only returns the result).
    """
    from pipeline.furniture import load_furniture_list
    from pipeline.imageio import read_photo
    from pipeline.look import read_jpeg_quality

    options = options or RunOptions()
    timings: dict[str, float] = {}
    warnings: list[str] = []
    with _timed(timings, "read"):
        furniture = load_furniture_list(furniture_path)
        photo = read_photo(photo_path, max_pixels=options.max_pixels)
    rgb = photo.rgb
    scale_info: dict = {}
    with _timed(timings, "calibrate"):
        from calibration.errors import CheckerboardNotFound

        try:
            camera, board, w = calibrate_stage(rgb, options, name=photo.path.name, exif=photo.exif, scale_info=scale_info)
        except CheckerboardNotFound as e:
            from pipeline.floor import explain_missing_board

            explain_missing_board(rgb, e, ground=options.ground)  # and no floor either, when the parser sees none
            raise
        warnings += w
    with _timed(timings, "segment"):
        mask, segmenter, seg_info = segment_stage(rgb, camera, board, options, return_info=True)
    with _timed(timings, "floor"):
        floor = floor_stage(mask, camera, board, segmenter, options)
    room, parse = None, seg_info.pop("_parse", None)
    if parse is not None:  # doors, windows and what already stands there, from the same forward pass
        from pipeline.room import understand_room, window_zones_for_tall

        with _timed(timings, "room"):
            floor, room = understand_room(floor, parse, mask, camera, ground=seg_info.get("ground", "indoor"))
    with _timed(timings, "layout"):
        placements, solver_report = layout_stage(furniture, floor, camera, options,
                                                 extra_keep_clear=window_zones_for_tall(room, furniture) if room else ())
    _check_unplaced(photo_path, placements, solver_report, floor, options, warnings)
    with _timed(timings, "render"):
        comp, render_report = render_stage(rgb, camera, placements, mask, board=board,
                                           jpeg_quality=read_jpeg_quality(photo.path),
                                           standing_mask=room.standing_mask if room else None)
    variants = []  # --variants K: the layouts of seeds seed+1 .. seed+K-1, composited beside the first
    for k in range(1, max(1, options.variants)):
        with _timed(timings, f"variant{k + 1}"):
            vp, v_report = layout_stage(furniture, floor, camera, dataclasses.replace(options, seed=options.seed + k),
                                        extra_keep_clear=window_zones_for_tall(room, furniture) if room else ())
            v_comp, v_render = render_stage(rgb, camera, vp, mask, standing_mask=room.standing_mask if room else None)
            variants.append((options.seed + k, vp, v_comp, (v_report, v_render)))

    from pipeline.layout import unmet_constraints

    unmet = unmet_constraints(solver_report)
    if unmet:
        n_all = sum(1 for e in solver_report.get("constraints", []) if e.get("met") is not None)
        warnings.append(f"{len(unmet)} of {n_all} constraints of the list not met on this floor: " + "; ".join(unmet))
    report = _photo_report(solver_report, placements, floor, furniture, mask, seg_info, room, board, scale_info, warnings)
    report.update(render_report)
    if variants:
        report["variants"] = [{"seed": options.seed, "placed": len(placements), "scene": "scene.json"}] + [
            {"seed": sd, "placed": len(vp), "scene": f"{variant_dir(k)}/scene.json"} for k, (sd, vp, _, _) in enumerate(variants, 2)]
    config = options.to_config()
    config["furniture"] = Path(furniture_path).name
    config["segmenter_used"] = segmenter
    photo_info = {**photo.info(), "path": str(photo.path.resolve())}  # scene.json: relative to the output folder
    scene = Scene(photo=photo_info, camera=camera, board=board, floor=floor, placements=tuple(placements), report=report, config=config)
    variant_scenes = [_variant_scene(scene, solver_report, k, sd, vp, *extra, furniture)
                      for k, (sd, vp, _, extra) in enumerate(variants, 2)]

    out = None
    if write:
        with _timed(timings, "write"):
            out = write_outputs(out_dir if out_dir is not None else default_out_dir(photo_path), scene, rgb, comp, mask, timings,
                                variants=[c for _, _, c, _ in variants], image_format=options.format, room=room)
            for k, (vs, (_, _, v_comp, _)) in enumerate(zip(variant_scenes, variants), 2):
                write_outputs(out / variant_dir(k), vs, rgb, v_comp, mask, {f"variant{k}": timings[f"variant{k}"]},
                              image_format=options.format, room=room)
    for msg in warnings:
        log.warning(msg)
    return RunResult(scene=scene, out_dir=out, timings_s=timings, composite=comp, warnings=tuple(warnings), photo_rgb=rgb,
                     variant_scenes=tuple(variant_scenes))



def _check_unplaced(photo_path, placements, solver_report, floor, options, warnings):
    """Refuse a run where nothing fits (or, with ``options.strict``, anything is left out); else warn of what is."""
    unplaced = list(solver_report.get("unplaced", []))
    if options.strict and unplaced:
        reasons = solver_report.get("unplaced_reasons", {})
        why = "; ".join(dict.fromkeys(str(reasons[u]) for u in unplaced if reasons.get(u)))
        raise FurnitureDidNotFit(
            f"{Path(photo_path).name}: {len(unplaced)} of {len(unplaced) + len(placements)} items did not fit on the "
            f"{floor.polygon.area:.1f} m2 of floor: {', '.join(unplaced)}" + (f" ({why})" if why else "")
            + "; shorten the list, or drop --strict to place what fits and name the rest"
        )
    if unplaced and not placements:
        from pipeline.errors import NothingFits

        reasons = solver_report.get("unplaced_reasons", {})
        why = "; ".join(f"{u}: {reasons[u]}" for u in unplaced[:4] if reasons.get(u))
        raise NothingFits(
            f"{Path(photo_path).name}: none of the {len(unplaced)} items fits on the {floor.polygon.area:.1f} m2 of "
            f"floor found ({why}{'; ...' if len(unplaced) > 4 else ''}); shorten the list or use smaller pieces")
    if unplaced:
        from pipeline.fitting import partial_summary

        reasons = solver_report.get("unplaced_reasons", {})
        warnings.append(partial_summary({"unplaced": unplaced, "placed": len(placements)}) + ": "
                        + "; ".join(f"{u}: {reasons.get(u, 'no reason given')}" for u in unplaced))


def _photo_report(solver_report, placements, floor, furniture, mask, seg_info, room, board, scale_info, warnings) -> dict:
    """``scene.json``'s report of one run: the solver's, its hard constraints measured again, and what each stage found."""
    report = dict(solver_report)
    # objects resting on furniture are checked by CAPS on their own surface; here the floor-standing ones
    on_floor = [p for p in placements if p.support in (None, "floor")]
    report.update(measure_layout(on_floor, floor, floor_coverings={it.id for it in furniture.items if it.floor_covering}))
    report["placed"] = len(placements)
    report["floor_mask_fraction"] = float(mask.mean())
    report["segmentation"] = {k: v for k, v in seg_info.items() if k != "seconds"}
    if room is not None:
        report["room"] = room.to_dict()
    report["board_reprojection_rms_px"] = board.reprojection_rms_px
    report["board_scale"] = scale_info  # where the square's side came from: --square, the sheet, or the default
    report["warnings"] = list(warnings)
    return report

def variant_dir(k: int) -> str:
    """The folder, inside a run's output folder, of layout ``k`` (2 .. K) of ``--variants K``: ``variant-k``."""
    return f"variant-{k}"


def _variant_scene(scene: Scene, solver_report: dict, k: int, seed: int, placements, v_report: dict, v_render: dict,
                   furniture) -> Scene:
    """The scene of layout ``k`` of ``--variants``: the run's scene with that layout, its solver report and checks.

    Everything the run measured on the photo (camera, board, floor, lighting)
    is shared; what the layout solver and the checks report is the variant's.
    """
    from pipeline.layout import unmet_constraints

    report = {key: v for key, v in scene.report.items() if key not in solver_report and key != "variants"}
    report.update(v_report)
    on_floor = [p for p in placements if p.support in (None, "floor")]
    report.update(measure_layout(on_floor, scene.floor, floor_coverings={it.id for it in furniture.items if it.floor_covering}))
    report.update(v_render)
    report["placed"] = len(placements)
    warned = [w for w in report.get("warnings", []) if "constraints of the list not met" not in w]
    unmet = unmet_constraints(v_report)
    if unmet:
        n_all = sum(1 for e in v_report.get("constraints", []) if e.get("met") is not None)
        warned.append(f"{len(unmet)} of {n_all} constraints of the list not met on this floor: " + "; ".join(unmet))
    report["warnings"] = warned
    report["variant"] = {"index": k, "of": len(scene.report["variants"]), "seed": seed}
    return dataclasses.replace(scene, placements=tuple(placements), report=report, config={**scene.config, "seed": seed})


def write_outputs(out_dir: str | Path, scene: Scene, rgb: np.ndarray, comp: np.ndarray, mask: np.ndarray, timings: dict,
                  *, variants=(), image_format: str = "png", room=None) -> Path:
    """Write every output of one run, each file atomically; ``timings.json`` last.

    ``composite.png``, ``plan.png``, ``overlay.png``, ``mask.png``,
    ``scene.json``, ``scene.glb`` (:mod:`pipeline.export`); with
    ``image_format="jpg"`` also ``composite.jpg``; with ``variants`` (the
    composites of further layouts) ``composite-1`` (this scene's) to
    ``composite-K`` in the chosen format.
    """
    from pipeline.export import scene_glb_bytes
    from pipeline.imageio import encode_image, encode_mask, write_bytes_atomic
    from pipeline.plots import draw_overlay, draw_plan
    from pipeline.scene import write_scene

    if image_format not in ("png", "jpg"):
        raise ArlayoutError(f"unknown image format {image_format!r}; use --format png or --format jpg")
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ArlayoutError(f"{out}: cannot create the output folder ({e.strerror}); choose another with --out") from e
    for stale in out.glob(".*.tmp"):  # left by a run killed while writing (write_bytes_atomic's temporaries)
        stale.unlink(missing_ok=True)
    ext = "." + image_format
    jobs = {
        "composite.png": lambda: encode_image(comp),
        "plan.png": lambda: encode_image(draw_plan(scene.floor, scene.placements, board=scene.board, camera=scene.camera)),
        "overlay.png": lambda: encode_image(draw_overlay(rgb, scene.camera, board=scene.board, floor=scene.floor, mask=mask,
                                                         room=room)),
        "mask.png": lambda: encode_mask(np.asarray(mask, bool)),
        "scene.glb": lambda: scene_glb_bytes(scene),
    }
    if image_format == "jpg":
        jobs["composite.jpg"] = lambda: encode_image(comp, ".jpg", jpeg_quality=92)
    if variants:  # composite-1 is this scene's composite: the same bytes as composite.png (.jpg), encoded once
        for k, c in enumerate(variants, start=2):
            jobs[f"composite-{k}{ext}"] = lambda c=c: encode_image(c, ext, jpeg_quality=92)
    blobs = _in_threads(jobs, first=("overlay.png", "composite.png"))
    if variants:
        blobs[f"composite-1{ext}"] = blobs[f"composite{ext}"]
    try:
        for name, data in blobs.items():
            write_bytes_atomic(out / name, data)
        write_scene(scene, out / "scene.json")
        write_bytes_atomic(out / "timings.json", (json.dumps(timings, indent=2) + "\n").encode())
    except BaseException as e:  # disk full, or Ctrl-C while writing
        # a partial set would mix this run's files with none or another run's: leave no outputs at all
        for name in (*blobs, *OUTPUT_FILES):
            try:
                (out / name).unlink(missing_ok=True)
            except OSError:
                pass
        if not isinstance(e, OSError):
            raise
        raise ArlayoutError(f"{out}: writing the outputs failed ({e.strerror}); free some space or choose another --out") from e
    return out


def _in_threads(jobs: dict, *, first=()) -> dict:
    """Run the callables of ``jobs`` (name: callable returning bytes) in threads; their results by name, in ``jobs``'s order.

    PNG and JPEG encoding release the GIL, so the pictures of one run are
    encoded on every core at once. Each result depends only on its own
    inputs, so the bytes are the same as in a sequential run. The names in
    ``first`` (the slowest jobs) start first. Once every job has ended, the
    exception of the first failed job (in ``jobs``'s order) is raised here.
    """
    from concurrent.futures import ThreadPoolExecutor

    order = [n for n in first if n in jobs] + [n for n in jobs if n not in first]
    n_threads = max(1, min(len(jobs), os.cpu_count() or 1, 4))
    if n_threads == 1:
        return {name: job() for name, job in jobs.items()}
    with ThreadPoolExecutor(max_workers=n_threads, thread_name_prefix="arlayout-write") as pool:
        futures = {name: pool.submit(jobs[name]) for name in order}
    return {name: futures[name].result() for name in jobs}

