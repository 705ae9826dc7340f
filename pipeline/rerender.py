"""Re-render a scene after a hand edit of its ``scene.json``, without redoing calibration or segmentation.

A run's folder holds ``scene.json`` (camera, floor, placements) and
``mask.png`` (the floor mask). After objects were moved, turned, added or
removed by hand in ``scene.json``, :func:`rerender_scene` reads the original
photo again, re-checks the hard constraints with
:func:`pipeline.run.measure_layout` (overlapping footprints, off the floor,
in a forbidden zone) and what stands on other objects
(:func:`check_supports`), names what fails, renders and composites the
edited scene, and writes the run's outputs again with
:func:`pipeline.run.write_outputs` (``composite.png``, ``plan.png``,
``overlay.png``, ``scene.json`` with the report recomputed, ...). What the
layout solver measured on its own layout (energy, residuals, each
constraint's residual, navigability) no longer describes an edited one: the
report keeps it under ``as_solved``.

The photo is found, in this order: the path given (``--photo``); the path
``scene.json`` records (relative to its folder, so a folder moved together
with its photo still finds it); the absolute path a batch recorded in the
folder's ``.arlayout-done.json``; a file of the recorded name in the
scene's folder, the two folders above it, or the current folder. Its bytes
must match the ``sha256`` in ``scene.json``: a recorded photo with other
bytes, and no other that matches, is a :class:`PhotoMismatch`. Custom meshes
are found where ``scene.json`` records them, checked the same way
(:func:`check_meshes`).

With the furniture list (given, or found by the name recorded in
``config["furniture"]``, see :func:`find_furniture_list`) every constraint
of the list is measured again on the edited layout (:func:`recheck_scene`,
which ``arlayout edit`` uses too). The old outputs stay as ``*.prev`` until
the new set is complete (:func:`write_outputs_keeping_prev`).

Re-settling piles (moving what stands on a table with the table, CAPS
placement on the new surfaces) is a hook: ``settle=`` a function
``(placements, floor) -> placements`` runs before the checks. Without it the
objects stay exactly where the edit put them.

>>> from pipeline.scene import Placement
>>> table = Placement("t", "table", (1.0, 1.0, 0.7), (0.0, 0.0, 0.0), 0.0, support="floor")
>>> vase = Placement("v", "vase", (0.2, 0.2, 0.3), (0.6, 0.0, 0.7), 0.0, support="t")
>>> check_supports([table, vase])
(['v'], ['`v` overhangs `t`, which it stands on'])
"""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import shapely
import shapely.geometry

from pipeline.errors import ArlayoutError
from pipeline.filestamp import file_sha256
from pipeline.scene import Floor, Placement, Scene

__all__ = [
    "RerenderError",
    "PhotoNotFound",
    "PhotoMismatch",
    "FloorMaskError",
    "RerenderResult",
    "find_photo",
    "MeshNotFound",
    "check_meshes",
    "check_supports",
    "check_placements",
    "find_furniture_list",
    "recheck_scene",
    "write_outputs_keeping_prev",
    "render_edited",
    "rerender_scene",
]

FLOOR_SUPPORTS = (None, "", "floor")


class RerenderError(ArlayoutError):
    """A scene that cannot be re-rendered: no scene.json, no floor in it, a support loop."""


class PhotoNotFound(RerenderError):
    """The scene's original photo is nowhere it was looked for."""


class PhotoMismatch(RerenderError):
    """The photo given is not the one the scene was made from (other bytes or size)."""


class MeshNotFound(RerenderError):
    """A placement's custom mesh is not where ``scene.json`` records it, or has other bytes."""


class FloorMaskError(RerenderError):
    """``mask.png`` is missing beside ``scene.json``, unreadable, or of another size than the photo."""


@dataclass
class RerenderResult:
    """What :func:`rerender_scene` returns.

    Attributes
    ----------
    scene : Scene
        The scene as written, report recomputed.
    out_dir : Path
        Where the outputs went.
    photo_path : Path
        The photo that was used.
    problems : list of str
        One line per failed hard constraint (empty when all hold).
    timings_s : dict
        Seconds per step.
    composite : ndarray of shape (H, W, 3) and dtype uint8
        The new composite.
    """

    scene: Scene
    out_dir: Path
    photo_path: Path
    problems: list[str]
    timings_s: dict
    composite: np.ndarray = field(repr=False)

    def summary(self) -> dict:
        """Machine-readable summary (what ``arlayout render --json`` prints)."""
        r = self.scene.report
        return {
            "scene": str(self.out_dir / "scene.json"),
            "photo": str(self.photo_path),
            "out_dir": str(self.out_dir),
            "placed": r.get("placed"),
            "collisions": r.get("collisions"),
            "collision_pairs": r.get("collision_pairs", []),
            "out_of_floor": r.get("out_of_floor"),
            "out_of_floor_ids": r.get("out_of_floor_ids", []),
            "in_forbidden": r.get("in_forbidden"),
            "off_support": r.get("off_support"),
            "problems": list(self.problems),
            "timings_s": self.timings_s,
        }

    def summary_line(self) -> str:
        r = self.scene.report
        s = f"{self.scene.photo.get('name')}: re-rendered {r.get('placed')} objects, {r.get('collisions')} collisions"
        if r.get("collision_pairs"):
            s += " (" + ", ".join(f"{a} / {b}" for a, b in r["collision_pairs"]) + ")"
        s += f", {r.get('out_of_floor')} off the floor"
        if r.get("out_of_floor_ids"):
            s += " (" + ", ".join(r["out_of_floor_ids"]) + ")"
        if r.get("off_support"):
            s += f", {r['off_support']} off their support"
        return s + f" -> {self.out_dir}/ in {sum(self.timings_s.values()):.1f} s"


def find_photo(scene_path: str | os.PathLike, photo_info: dict, *, photo: str | os.PathLike | None = None) -> Path:
    """The original photo of the scene at ``scene_path``, checked against its recorded ``sha256``.

    Parameters
    ----------
    scene_path : path
        The ``scene.json``.
    photo_info : dict
        Its ``photo`` entry (``name``, ``sha256``, ``size_wh``, ``path`` as
        :func:`pipeline.scene.read_scene` resolves it).
    photo : path, optional
        The photo, when the caller knows it; then only it is tried.

    Raises
    ------
    PhotoMismatch
        ``photo`` was given, or only the recorded path was found, and its
        bytes differ from the recorded ones.
    PhotoNotFound
        No candidate exists with the recorded bytes.
    """
    want = photo_info.get("sha256")
    name = photo_info.get("name")
    if photo is not None:
        p = Path(photo)
        if not p.is_file():
            raise PhotoNotFound(f"{p}: no such file; give the photo that {scene_path} was made from to --photo")
        if want and file_sha256(p) != want:
            raise PhotoMismatch(
                f"{p}: is not the photo {scene_path} was made from (its sha256 differs from the recorded {want[:12]}...); "
                f"give the original {name or 'photo'} to --photo"
            )
        return p
    folder = Path(scene_path).resolve().parent
    candidates: list[Path] = []
    if photo_info.get("path"):
        candidates.append(Path(photo_info["path"]))
    from pipeline.batch import DONE_NAME

    try:
        recorded = json.loads((folder / DONE_NAME).read_text()).get("photo_path")
        if recorded:
            candidates.append(Path(recorded))
    except (OSError, json.JSONDecodeError, AttributeError):
        pass
    if name:
        for d in (folder, folder.parent, folder.parent.parent, Path.cwd()):
            candidates.append(d / name)
    tried, mismatched = [], []
    for c in candidates:
        if c in tried:
            continue
        tried.append(c)
        if c.is_file():
            if not want or file_sha256(c) == want:
                return c
            mismatched.append(c)
    if mismatched and photo_info.get("path") and mismatched[0] == Path(photo_info["path"]):
        raise PhotoMismatch(
            f"{mismatched[0]}: is not the photo {scene_path} was made from (its sha256 differs from the recorded "
            f"{want[:12]}...; the file was replaced or edited since the run); give the original {name or 'photo'} "
            "to --photo PATH"
        )
    msg = f"{scene_path}: cannot find its photo {name or '(no name recorded)'}; looked for " + ", ".join(str(t) for t in tried)
    if mismatched:
        msg += f" ({', '.join(str(m) for m in mismatched)} has other bytes than the recorded sha256)"
    raise PhotoNotFound(msg + "; give the original photo with --photo PATH")


def check_meshes(scene_path: str | os.PathLike, placements: Sequence[Placement]) -> None:
    """Every custom mesh is where ``scene.json`` records it, with the recorded bytes.

    Raises
    ------
    MeshNotFound
        Naming the placement, the path looked at and what to do.
    """
    for p in placements:
        if not p.mesh:
            continue
        path = Path(p.mesh)
        if not path.is_file():
            raise MeshNotFound(
                f"{scene_path}: placement `{p.id}`'s mesh {path} is missing; move the mesh with the output folder "
                "(scene.json records it relative to its folder), or set the placement's `mesh` to where it is now"
            )
        if p.mesh_sha256 and file_sha256(path) != p.mesh_sha256:
            raise MeshNotFound(
                f"{scene_path}: placement `{p.id}`'s mesh {path} has other bytes than when the scene was made "
                f"(sha256 {p.mesh_sha256[:12]}...); put the original back, or delete the placement's `mesh_sha256` "
                "to render the file as it is now"
            )


def check_supports(placements: Sequence[Placement]) -> tuple[list[str], list[str]]:
    """Objects standing on another object that no longer holds them.

    An object whose ``support`` names another object must have that object
    in the scene, its footprint on the support's footprint (on a pile, such
    as a book on books: its centre over the hull of what its base touches, so that it
    rests stably), and
    its base no higher than the support's top. Heights are not changed: the base ``z``
    of an object on a shelf is that shelf's height, which only the CAPS
    surfaces know (re-settling is the ``settle`` hook of :func:`rerender_scene`).

    Returns
    -------
    off_support_ids : list of str
        Ids that overhang their support, float above it, or name a missing one.
    problems : list of str
        One line each, for people.
    """
    by_id = {p.id: p for p in placements}
    off, problems = [], []
    for p in placements:
        if p.support in FLOOR_SUPPORTS:
            continue
        parent = by_id.get(p.support)
        if parent is None:
            off.append(p.id)
            problems.append(f"`{p.id}` stands on `{p.support}`, which is not in the scene")
            continue
        if parent.support not in FLOOR_SUPPORTS:
            # on a pile (a book on books) it may overhang, as long as its centre is over what its base touches
            z = float(p.pos_m[2])
            under = [q.footprint_m() for q in placements if q is not p and q.support not in FLOOR_SUPPORTS
                     and abs(float(q.pos_m[2] + q.size_m[2]) - z) < 2e-3] + [parent.footprint_m()]
            own = p.footprint_m()
            contact = shapely.union_all([fp.intersection(own) for fp in under]).convex_hull
            held = contact.buffer(1e-6).contains(shapely.geometry.Point(p.pos_m[:2]))
        else:
            held = parent.footprint_m().buffer(1e-6).contains(p.footprint_m())
        if not held:
            off.append(p.id)
            problems.append(f"`{p.id}` overhangs `{parent.id}`, which it stands on")
        elif float(p.pos_m[2]) > float(parent.pos_m[2] + parent.size_m[2]) + 1e-3:
            off.append(p.id)
            problems.append(f"`{p.id}` floats above the top of `{parent.id}`, which it stands on")
    return off, problems


def _floor_coverings(placements: Sequence[Placement]) -> set[str]:
    from pipeline.furniture import load_catalogue

    cat = load_catalogue()
    return {p.id for p in placements if p.cls in cat and cat[p.cls].floor_covering}


#: Report keys the layout solver measured on its own layout; a re-render moves them under ``as_solved``.
SOLVER_FIGURES = ("energy", "residuals", "unsatisfied", "constraints", "navigability", "iterations", "solves")


def check_placements(placements: Sequence[Placement], floor: Floor, *, floor_coverings=None) -> tuple[dict, list[str]]:
    """Hard-constraint check of edited placements, naming what fails.

    Objects are grouped by what they stand on and at which height (the
    floor; each shelf or top of a piece of furniture); within a group,
    :func:`pipeline.run.measure_layout` counts overlapping footprints, and
    names the pairs when called pair by pair. Objects on the floor are also
    checked against the floor polygon and its forbidden zones. An object does
    not collide with what it stands on (see :func:`check_supports`).

    Parameters
    ----------
    placements : sequence of Placement
    floor : Floor
    floor_coverings : set of str, optional
        Ids of rugs and the like that furniture may stand on; default the
        ids whose class is a floor covering in the catalogue.

    Returns
    -------
    report : dict
        ``collisions``, ``collision_pairs`` (list of ``[id, id]``),
        ``out_of_floor``, ``out_of_floor_ids``, ``in_forbidden``,
        ``off_support``, ``off_support_ids``.
    problems : list of str
        One line per failure, for people.

    >>> import shapely.geometry
    >>> from pipeline.scene import Floor, Placement
    >>> floor = Floor(shapely.geometry.box(0, 0, 4, 4), ("wall",) * 4)
    >>> a = Placement("a", "sofa", (2.0, 1.0, 0.8), (1.5, 1.0, 0.0), 0.0, support="floor")
    >>> b = Placement("b", "armchair", (1.0, 1.0, 0.8), (2.0, 1.2, 0.0), 0.0, support="floor")
    >>> check_placements([a, b], floor)[0]["collision_pairs"]
    [['a', 'b']]
    """
    from pipeline.run import placement_violations

    if floor_coverings is None:
        floor_coverings = _floor_coverings(placements)
    groups: dict[tuple, list[Placement]] = {}
    for p in placements:
        key = ("floor", 0.0) if p.support in FLOOR_SUPPORTS else (p.support, round(float(p.pos_m[2]), 2))
        groups.setdefault(key, []).append(p)
    on_floor = groups.get(("floor", 0.0), [])
    # the rules of pipeline.run.measure_layout: overlaps within each group, the floor and its zones for the floor's
    floor_pairs, out, forbidden = placement_violations(on_floor, floor.polygon, floor.forbidden,
                                                       floor_coverings=floor_coverings)
    pairs = []
    for key, g in groups.items():
        ij = floor_pairs if key == ("floor", 0.0) else placement_violations(g, floor.polygon, floor_coverings=floor_coverings)[0]
        pairs += [[g[i].id, g[j].id] for i, j in ij]
    out_ids = [on_floor[i].id for i in out]
    report = {"collisions": len(pairs), "out_of_floor": len(out_ids), "in_forbidden": forbidden}
    off_support, support_problems = check_supports(placements)
    report.update(collision_pairs=pairs, out_of_floor_ids=out_ids, off_support=len(off_support), off_support_ids=off_support)
    problems = [f"`{a}` and `{b}` overlap" for a, b in pairs]
    problems += [f"`{i}` is not wholly on the floor" for i in out_ids]
    if report.get("in_forbidden"):
        problems.append(f"{report['in_forbidden']} object(s) stand in a forbidden zone")
    return report, problems + support_problems


def find_furniture_list(scene_path: str | os.PathLike, scene: Scene, *, furniture=None):
    """The furniture list ``scene`` was made from, or None when it cannot be had.

    ``furniture`` (a path or a parsed list) wins; otherwise a file of the
    name recorded in ``config["furniture"]`` is looked for in the scene's
    folder, the two folders above it and the current folder. A list found
    by name is used only when it holds every constraint label the scene
    records (another list of the same name would measure other constraints).

    Raises
    ------
    pipeline.errors.FurnitureListError
        ``furniture`` was given and does not parse.
    """
    from pipeline.furniture import FurnitureList, load_furniture_list
    from pipeline.layout import _label

    if isinstance(furniture, FurnitureList):
        return furniture
    if furniture is not None:
        return load_furniture_list(furniture)
    name = scene.config.get("furniture")
    if not name or Path(name).name != name:
        return None
    folder = Path(scene_path).resolve().parent
    want = {e.get("label") for e in scene.report.get("constraints", scene.report.get("as_solved", {}).get("constraints", []))}
    for d in (folder, folder.parent, folder.parent.parent, Path.cwd()):
        cand = d / name
        if not cand.is_file():
            continue
        try:
            fl = load_furniture_list(cand)
        except ArlayoutError:
            continue
        if want <= {_label(c) for c in fl.constraints}:
            return fl
    return None


def recheck_scene(placements: Sequence[Placement], floor: Floor, *, furniture=None, keep_clear=(),
                  floor_coverings=None) -> tuple[dict, list[str]]:
    """Every check of an edited layout: the hard constraints, and each of the list's constraints when it is known.

    The one check behind ``arlayout render`` and ``arlayout edit``:
    :func:`check_placements`, then (with ``furniture``)
    :func:`pipeline.layout.check_list_constraints` on the placements as
    they stand.

    Returns
    -------
    report : dict
        :func:`check_placements`'s keys; with ``furniture`` also
        ``constraints`` (entries as in a run's report) and ``unmet`` (one
        line per constraint not met, with where it was written).
    problems : list of str
        One line per failure, for people (unmet constraints included).
    """
    from pipeline.layout import check_list_constraints, unmet_constraints

    report, problems = check_placements(placements, floor, floor_coverings=floor_coverings)
    if furniture is not None:
        report["constraints"] = check_list_constraints(furniture, placements, floor, keep_clear=keep_clear)
        report["unmet"] = unmet_constraints(report)
        problems = problems + [f"constraint not met: {u}" for u in report["unmet"]]
    return report, problems


#: Suffix of the previous outputs while new ones are written; removed once every new file is in place.
PREV_SUFFIX = ".prev"


def write_outputs_keeping_prev(out: Path, write: Callable[[], object], names: Sequence[str]) -> None:
    """Run ``write()`` (which writes the files ``names`` in ``out``), keeping each old file as ``NAME.prev`` meanwhile.

    The old files are copied to ``*.prev`` first; when ``write`` fails, or
    is interrupted, they are put back, so the folder holds either the whole
    old set or the whole new one; the ``*.prev`` files are removed once the
    new set is complete.
    """
    import shutil

    out = Path(out)
    kept = []
    for name in names:
        src, prev = out / name, out / (name + PREV_SUFFIX)
        if not src.is_file():
            continue
        prev.unlink(missing_ok=True)
        shutil.copy2(src, prev)  # a copy, not a link: a writer that rewrites a file in place must not reach it
        kept.append(name)
    try:
        write()
    except BaseException:
        for name in kept:
            os.replace(out / (name + PREV_SUFFIX), out / name)
        raise
    for name in kept:
        (out / (name + PREV_SUFFIX)).unlink(missing_ok=True)


def _read_mask(path: Path, size_wh: tuple[int, int]) -> np.ndarray:
    import cv2

    if not path.is_file():
        raise FloorMaskError(f"{path}: no floor mask beside scene.json; re-render in the run's own folder, or copy its mask.png there")
    m = cv2.imread(str(path), cv2.IMREAD_GRAYSCALE)
    if m is None:
        raise FloorMaskError(f"{path}: not a readable PNG; re-run arlayout on the photo to write it again")
    if (m.shape[1], m.shape[0]) != tuple(size_wh):
        raise FloorMaskError(
            f"{path}: is {m.shape[1]}x{m.shape[0]} but the photo is {size_wh[0]}x{size_wh[1]}; it belongs to another run"
        )
    return m > 127


def rerender_scene(
    scene_path: str | os.PathLike,
    *,
    out_dir: str | os.PathLike | None = None,
    photo: str | os.PathLike | None = None,
    settle: Callable[[list[Placement], Floor], list[Placement]] | None = None,
    floor_coverings=None,
    furniture=None,
) -> RerenderResult:
    """Re-render the (hand-edited) scene at ``scene_path``; the Python API behind ``arlayout render``.

    Parameters
    ----------
    scene_path : path
        A ``scene.json`` with ``mask.png`` beside it.
    out_dir : path, optional
        Where to write (default: the scene's own folder, overwriting).
    photo : path, optional
        The original photo (default: found as the module docstring says).
    settle : callable, optional
        ``settle(placements, floor) -> placements``, run first: the hook for
        re-settling piles on surfaces (CAPS).
    floor_coverings : set of str, optional
        Ids that furniture may stand on; default from the catalogue classes.
    furniture : path or FurnitureList, optional
        The furniture list, to re-check its constraints (default: found by
        :func:`find_furniture_list`; without one only the hard constraints
        are checked).

    Returns
    -------
    RerenderResult

    Raises
    ------
    RerenderError
        No such scene.json, or it has no floor.
    SceneFileError
        scene.json does not parse.
    PhotoNotFound, PhotoMismatch, FloorMaskError, MeshNotFound
        The photo, the mask or a custom mesh cannot be had.
    """
    from pipeline.imageio import read_photo
    from pipeline.run import render_stage, write_outputs
    from pipeline.scene import read_scene

    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    scene_path = Path(scene_path)
    if not scene_path.is_file():
        raise RerenderError(f"{scene_path}: no such file; give the scene.json of an arlayout run (OUT/<photo>/scene.json)")
    scene = read_scene(scene_path)
    if scene.floor is None:
        raise RerenderError(f"{scene_path}: holds no floor, so nothing can be checked or rendered; re-run arlayout on the photo")
    photo_path = find_photo(scene_path, scene.photo, photo=photo)
    check_meshes(scene_path, scene.placements)
    ph = read_photo(photo_path)
    if ph.size_wh != scene.camera.size_wh:
        raise PhotoMismatch(
            f"{photo_path}: is {ph.size_wh[0]}x{ph.size_wh[1]} but {scene_path}'s camera is for "
            f"{scene.camera.size_wh[0]}x{scene.camera.size_wh[1]}; give the original photo with --photo"
        )
    mask = _read_mask(scene_path.parent / "mask.png", ph.size_wh)
    timings["read"] = round(time.perf_counter() - t0, 4)

    placements = list(scene.placements)
    if settle is not None:
        placements = list(settle(placements, scene.floor))
    fl = find_furniture_list(scene_path, scene, furniture=furniture)
    out = scene_path.parent if out_dir is None else Path(out_dir)
    new, comp, problems = render_edited(scene, placements, ph.rgb, mask, out, furniture=fl, floor_coverings=floor_coverings,
                                        timings=timings)
    if fl is None and scene.report.get("constraints", scene.report.get("as_solved", {}).get("constraints")):
        problems.append(f"the list's constraints were not re-checked: {scene.config.get('furniture') or 'its furniture list'} "
                        "was not found beside the scene; pass it with --furniture")
    if (out / ".thumbs").is_dir():  # a batch's folder: keep its contact sheet telling the truth
        from pipeline.batch import write_thumbnails

        write_thumbnails(photo_path, out)
    return RerenderResult(scene=new, out_dir=out, photo_path=photo_path, problems=problems, timings_s=timings, composite=comp)


def render_edited(scene: Scene, placements: Sequence[Placement], rgb: np.ndarray, mask: np.ndarray, out: Path, *,
                  furniture=None, floor_coverings=None, timings: dict | None = None):
    """Check, render at full resolution and write an edited layout of ``scene`` into ``out``.

    The checks are :func:`recheck_scene`'s; the outputs are a run's
    (:func:`pipeline.run.write_outputs`), written with
    :func:`write_outputs_keeping_prev`.

    Returns
    -------
    scene : Scene
        As written, report recomputed.
    composite : ndarray of shape (H, W, 3) and dtype uint8
    problems : list of str
    """
    from pipeline.run import OUTPUT_FILES, camera_keep_clear, render_stage, write_outputs

    timings = {} if timings is None else timings
    t0 = time.perf_counter()
    keep_clear = camera_keep_clear(scene.camera, float(scene.config.get("camera_clearance_m", 0.0)))
    checked, problems = recheck_scene(placements, scene.floor, furniture=furniture, keep_clear=keep_clear,
                                      floor_coverings=floor_coverings)
    timings["check"] = round(time.perf_counter() - t0, 4)

    t0 = time.perf_counter()
    comp, render_report = render_stage(rgb, scene.camera, placements, mask, board=scene.board)
    timings["render"] = round(time.perf_counter() - t0, 4)

    report = dict(scene.report)
    # the layout solver's own figures describe the layout as it solved it, not as edited: kept apart
    solved = dict(report.get("as_solved", {}))
    for k in SOLVER_FIGURES:
        if k in report:
            solved[k] = report.pop(k)
    if solved:
        report["as_solved"] = solved
    report.update(render_report)
    report.update(checked)
    report["placed"] = len(placements)
    ids = {p.id for p in placements}
    report["unplaced"] = [u for u in report.get("unplaced", []) if u not in ids]
    report["edited"] = True
    report["rerender_problems"] = list(problems)
    new = Scene(photo=scene.photo, camera=scene.camera, board=scene.board, floor=scene.floor, placements=tuple(placements),
                report=report, config=scene.config)

    out = Path(out)
    fmt = str(scene.config.get("format", "png"))
    names = [*OUTPUT_FILES] + (["composite.jpg"] if fmt == "jpg" else [])
    write_outputs_keeping_prev(out, lambda: write_outputs(out, new, rgb, comp, mask, timings, image_format=fmt), names)
    return new, comp, problems
