"""The editing state of one finished run: its scene, its list, the edits made, undo and redo, previews, saving.

An :class:`EditSession` opens a run's folder (``scene.json`` beside
``mask.png``), finds the photo it was made from and the furniture list
(:func:`pipeline.rerender.find_photo`, :func:`pipeline.rerender.find_furniture_list`),
and holds the layout as an immutable tuple of placements. Each edit (drop,
delete, add) makes a new tuple through :mod:`pipeline.edit.resolve`, checks
it with :func:`pipeline.rerender.recheck_scene` (the check of
``arlayout render``) and pushes the old one on the undo stack. Nothing is
written until :meth:`EditSession.save`, which writes every output of a run
at full resolution (:func:`pipeline.rerender.render_edited`).

Without a furniture list the pieces keep their sizes and classes, the
re-solve has no soft constraints and none are listed as unmet
(``constraints_checked`` is False).

Not thread-safe: the server calls it from one thread (which also holds the
renderer's OpenGL context).
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.edit.resolve import FLOOR_SUPPORTS, EditRefused, resolve_drop, resolve_layout
from pipeline.scene import Camera, Placement, Scene

__all__ = ["EditSession", "EditRefused", "HISTORY_LIMIT", "PREVIEW_WIDTH_PX", "scaled_camera", "check_pose", "check_id"]

#: Undo steps kept.
HISTORY_LIMIT = 200
#: Width of the rendered previews, pixels.
PREVIEW_WIDTH_PX = 960
#: What a piece id in a request may look like: a short name without control characters.
_ID_OK = re.compile(r"^[^\x00-\x1f\x7f]{1,128}$")


@dataclass(frozen=True)
class _State:
    placements: tuple[Placement, ...]
    furniture: object  # FurnitureList of the pieces in the scene
    check: dict
    problems: tuple[str, ...]


def scaled_camera(camera: Camera, width_px: int) -> Camera:
    """``camera`` for the same view at ``width_px`` wide (pixel centres kept), the height rounded.

    >>> cam = Camera(np.array([[1000.0, 0, 639.5], [0, 1000.0, 479.5], [0, 0, 1]]), np.zeros(5), (1280, 960),
    ...              np.eye(4), "test")
    >>> small = scaled_camera(cam, 640)
    >>> small.size_wh, float(small.K[0, 0]), float(small.K[0, 2])
    ((640, 480), 500.0, 319.5)
    """
    w, h = camera.size_wh
    s = width_px / w
    K = np.array(camera.K, dtype=np.float64)
    K[0, 0] *= s
    K[0, 1] *= s
    K[1, 1] *= s
    K[0, 2] = (K[0, 2] + 0.5) * s - 0.5
    K[1, 2] = (K[1, 2] + 0.5) * s - 0.5
    return Camera(K, camera.dist_coeffs, (int(width_px), max(1, round(h * s))), camera.cam_from_floor,
                  camera.intrinsics_source)


def _furniture_of_scene(scene: Scene, furniture):
    """The pieces of ``scene`` as a furniture list: the list's own items (constraints, wall rules) where known."""
    import dataclasses

    from pipeline.furniture import FurnitureItem, FurnitureList, load_catalogue

    ids = {p.id for p in scene.placements}
    if furniture is not None:
        known = {it.id: it for it in furniture.items}
        items = [known[p.id] if p.id in known else None for p in scene.placements]
    else:
        items = [None] * len(scene.placements)
    cat = load_catalogue()
    out = []
    for p, it in zip(scene.placements, items):
        if it is None:  # not in the list: a piece of its class, at its size
            e = cat.get(p.cls)
            it = FurnitureItem(p.id, p.cls, tuple(float(v) for v in p.size_m), p.color_rgb, p.mesh,
                               against_wall=False, large=bool(e and e.large), surface=bool(e and e.surface),
                               floor_covering=bool(e and e.floor_covering), custom=e is None,
                               small=bool(e and e.small) or p.support not in FLOOR_SUPPORTS,
                               on=None if p.support in FLOOR_SUPPORTS else (p.support,), where=f"scene.json, {p.id}",
                               mesh_front=p.mesh_front, mesh_up=p.mesh_up)
        else:
            it = dataclasses.replace(it, size_m=tuple(float(v) for v in p.size_m))
        out.append(it)
    if furniture is None:
        return FurnitureList(tuple(out), (), "scene.json")
    cons = tuple(c for c in furniture.constraints if all(i in ids for v in c.refs.values() for i in v))
    return dataclasses.replace(furniture, items=tuple(out), constraints=cons)


class EditSession:
    """A run's folder open for editing.

    Parameters
    ----------
    out_dir : path
        A finished run's folder (``scene.json``, ``mask.png``).
    furniture : path or FurnitureList, optional
        The furniture list (default: found by the name ``scene.json`` records).
    photo : path, optional
        The original photo (default: found as :func:`pipeline.rerender.find_photo` says).
    preview_width_px : int
    seed : int
        Seed of the re-solves.

    Raises
    ------
    pipeline.rerender.RerenderError
        No ``scene.json``, no floor, no photo, no mask.
    """

    def __init__(self, out_dir, *, furniture=None, photo=None, preview_width_px: int = PREVIEW_WIDTH_PX, seed: int = 0):
        from pipeline.imageio import read_photo
        from pipeline.rerender import RerenderError, _read_mask, find_furniture_list, find_photo
        from pipeline.run import camera_keep_clear
        from pipeline.scene import read_scene

        self.out_dir = Path(out_dir).resolve()
        scene_path = self.out_dir / "scene.json"
        if not scene_path.is_file():
            raise RerenderError(f"{self.out_dir}: holds no scene.json; give the folder of a finished arlayout run "
                                "(or PHOTO --furniture LIST.yaml to make one)")
        scene = read_scene(scene_path)
        if scene.floor is None:
            raise RerenderError(f"{scene_path}: holds no floor, so nothing can be edited; re-run arlayout on the photo")
        self.scene = scene
        self.photo_path = find_photo(scene_path, scene.photo, photo=photo)
        self.rgb = read_photo(self.photo_path).rgb
        if (self.rgb.shape[1], self.rgb.shape[0]) != scene.camera.size_wh:
            from pipeline.rerender import PhotoMismatch

            raise PhotoMismatch(f"{self.photo_path}: is not the size of {scene_path}'s camera; give the original photo")
        self.mask = _read_mask(self.out_dir / "mask.png", scene.camera.size_wh)
        listed = find_furniture_list(scene_path, scene, furniture=furniture)
        self.constraints_checked = listed is not None
        self.furniture_name = Path(listed.source).name if listed is not None else None
        self.keep_clear = camera_keep_clear(scene.camera, float(scene.config.get("camera_clearance_m", 0.0)))
        self.seed = int(seed)
        self.preview_camera = scaled_camera(scene.camera, min(int(preview_width_px), scene.camera.size_wh[0]))
        self._preview_inputs = None
        self._meshes: dict = {}
        self._preview_cache: tuple[int, bytes] | None = None
        self.version = 0
        self.saved_version = 0
        self._undo: list[_State] = []
        self._redo: list[_State] = []
        self._state = self._checked(tuple(scene.placements), _furniture_of_scene(scene, listed))
        self.last_seconds: dict = {}

    # --- state ------------------------------------------------------------------------

    @property
    def placements(self) -> tuple[Placement, ...]:
        return self._state.placements

    @property
    def furniture(self):
        return self._state.furniture

    def _checked(self, placements, furniture) -> _State:
        from pipeline.rerender import recheck_scene

        check, problems = recheck_scene(list(placements), self.scene.floor,
                                        furniture=furniture if self.constraints_checked else None,
                                        keep_clear=self.keep_clear)
        return _State(tuple(placements), furniture, check, tuple(problems))

    def _push(self, placements, furniture) -> None:
        t0 = time.perf_counter()
        new = self._checked(placements, furniture)
        self.last_seconds["check"] = round(time.perf_counter() - t0, 5)
        self._undo.append(self._state)
        del self._undo[:-HISTORY_LIMIT]
        self._redo.clear()
        self._state = new
        self.version += 1

    def _piece(self, oid: str) -> Placement:
        for p in self.placements:
            if p.id == oid:
                return p
        raise EditRefused(f"`{oid}` is not in the scene; it has {', '.join(p.id for p in self.placements) or 'nothing'}")

    # --- edits ------------------------------------------------------------------------

    def drop(self, oid: str, xy_m, yaw_rad: float) -> list[str]:
        """Drop piece ``oid`` at ``xy_m`` (floor frame, metres) turned to ``yaw_rad``; the others settle.

        Returns the ids that moved. Raises :class:`EditRefused` (nothing changes) when it cannot go there.
        """
        self._piece(oid)
        t0 = time.perf_counter()
        res = resolve_drop(self.furniture, self.placements, self.scene.floor, oid, xy_m, yaw_rad,
                           keep_clear=self.keep_clear, seed=self.seed)
        self.last_seconds = {"resolve": round(time.perf_counter() - t0, 5)}
        if res.report.get("collisions") or res.report.get("out_of_floor") or res.report.get("in_forbidden"):
            raise EditRefused(f"`{oid}` cannot go there: the other pieces find no room around it without overlapping "
                              "or leaving the floor; drop it elsewhere")
        self._push(res.placements, self.furniture)
        return res.moved

    def delete(self, oid: str) -> list[str]:
        """Remove piece ``oid`` and what rests on it; returns the ids removed."""
        from synth.caps.piles import dependents

        self._piece(oid)
        over: dict[str, set] = {}
        for p in self.placements:
            if p.support not in FLOOR_SUPPORTS:
                over.setdefault(p.support, set()).add(p.id)
        gone = {oid, *dependents(over, [oid])}
        import dataclasses

        fl = self.furniture
        fl = dataclasses.replace(fl, items=tuple(it for it in fl.items if it.id not in gone),
                                 constraints=tuple(c for c in fl.constraints
                                                   if not any(i in gone for v in c.refs.values() for i in v)))
        self._push(tuple(p for p in self.placements if p.id not in gone), fl)
        return sorted(gone)

    def add(self, cls: str) -> str:
        """Add a piece of catalogue class ``cls`` on a free spot of the floor; the others settle. Returns its id.

        Raises
        ------
        EditRefused
            ``cls`` is not a floor-standing catalogue class.
        """
        import dataclasses

        from pipeline.furniture import load_catalogue, normalize_class, parse_furniture_list

        cat = load_catalogue()
        name = normalize_class(str(cls))
        if name not in cat:
            raise EditRefused(f"`{cls}` is not a class of the catalogue; pick one of {', '.join(sorted(cat))}")
        if cat[name].small:
            raise EditRefused(f"`{name}` is a small object, which goes on furniture; add a piece of furniture")
        taken = {p.id for p in self.placements} | set(self.furniture.ids)
        oid, k = name, 1
        while oid in taken:
            k += 1
            oid = f"{name}-{k}"
        item = parse_furniture_list(f"items:\n  - {{class: {name}, id: {oid}}}\n", source="the catalogue").items[0]
        fl = dataclasses.replace(self.furniture, items=self.furniture.items + (item,))
        t0 = time.perf_counter()
        if item.floor_covering:
            spot = self.scene.floor.polygon.representative_point()
            placements = self.placements + (Placement(oid, name, item.size_m, (spot.x, spot.y, 0.0), 0.0, item.color_rgb,
                                                      None, "floor"),)
        else:
            placements = tuple(resolve_layout(fl, self.placements, self.scene.floor, keep_clear=self.keep_clear,
                                              seed=self.seed).placements)
        self.last_seconds = {"resolve": round(time.perf_counter() - t0, 5)}
        self._push(placements, fl)
        return oid

    def undo(self) -> bool:
        """Go back one edit; False when there is none."""
        if not self._undo:
            return False
        self._redo.append(self._state)
        self._state = self._undo.pop()
        self.version += 1
        return True

    def redo(self) -> bool:
        """Redo the edit last undone; False when there is none."""
        if not self._redo:
            return False
        self._undo.append(self._state)
        self._state = self._redo.pop()
        self.version += 1
        return True

    # --- what the page shows --------------------------------------------------------------

    def to_dict(self) -> dict:
        """The page's view of the session (JSON-able): camera, floor, pieces, what is wrong, history."""
        from pipeline.furniture import load_catalogue
        from pipeline.layout import unmet_constraints
        from pipeline.plots import class_color

        cam, floor = self.preview_camera, self.scene.floor
        st = self._state
        cat = load_catalogue()
        pieces = []
        for p in st.placements:
            pieces.append({"id": p.id, "class": p.cls, "size_m": p.size_m.tolist(), "pos_m": p.pos_m.tolist(),
                           "yaw_rad": p.yaw_rad, "support": p.support or "floor",
                           "color": "#%02x%02x%02x" % tuple(class_color(p.cls, p.color_rgb))})
        unmet = unmet_constraints(st.check) if self.constraints_checked else []
        constraints = [{"label": e.get("label") or e.get("type"), "items": list(e.get("items", [])), "met": e.get("met")}
                       for e in st.check.get("constraints", [])]
        return {
            "version": self.version,
            "saved": self.version == self.saved_version,
            "camera": {"K": cam.K.tolist(), "dist_coeffs": cam.dist_coeffs.tolist(), "size_wh": list(cam.size_wh),
                       "cam_from_floor": cam.cam_from_floor.tolist()},
            "floor": {"exterior": [list(c) for c in floor.polygon.exterior.coords[:-1]],
                      "holes": [[list(c) for c in r.coords[:-1]] for r in floor.polygon.interiors],
                      "edge_types": list(floor.edge_types),
                      "forbidden": [[list(c) for c in z.exterior.coords[:-1]] for z in floor.forbidden]},
            "board": None if self.scene.board is None else [list(c) for c in
                                                            self.scene.board.footprint_m(0.0).exterior.coords[:-1]],
            "pieces": pieces,
            "constraints_checked": self.constraints_checked,
            "furniture": self.furniture_name,
            "constraints": constraints,
            "unmet": unmet,
            "problems": [q for q in st.problems if not q.startswith("constraint not met: ")],
            "collisions": st.check.get("collision_pairs", []),
            "can_undo": bool(self._undo),
            "can_redo": bool(self._redo),
            "catalogue": sorted(c for c, e in cat.items() if not e.small),
            "seconds": self.last_seconds,
        }

    def _preview_setup(self):
        if self._preview_inputs is None:
            import cv2

            from pipeline.light import estimate_lighting

            w, h = self.preview_camera.size_wh
            rgb = cv2.resize(self.rgb, (w, h), interpolation=cv2.INTER_AREA)
            mask = cv2.resize(self.mask.astype(np.uint8), (w, h), interpolation=cv2.INTER_NEAREST) > 0
            light = estimate_lighting(rgb, mask, self.preview_camera)
            self._preview_inputs = (rgb, mask, light)
        return self._preview_inputs

    def _render_objects(self, placements):
        from pipeline.meshes import furniture_mesh, load_user_mesh
        from pipeline.render import RenderObject

        out = []
        for p in placements:
            key = (p.cls, tuple(p.size_m.tolist()), p.color_rgb, p.mesh, p.mesh_front, p.mesh_up)
            m = self._meshes.get(key)
            if m is None:
                if p.mesh:
                    m = load_user_mesh(p.mesh, p.size_m, front_axis=p.mesh_front, up_axis=p.mesh_up,
                                       color_rgb=p.color_rgb)
                else:
                    m = furniture_mesh(p.cls, p.size_m, p.color_rgb)
                self._meshes[key] = m
            out.append(RenderObject(m, p.floor_from_object()))
        return out

    def preview_jpeg(self) -> bytes:
        """The photo with the current layout rendered in, at the preview width, as JPEG bytes (cached per version)."""
        if self._preview_cache is not None and self._preview_cache[0] == self.version:
            return self._preview_cache[1]
        from pipeline.composite import composite
        from pipeline.imageio import encode_image
        from pipeline.render import render_objects

        t0 = time.perf_counter()
        rgb, mask, light = self._preview_setup()
        # split: depth at full size without MSAA, colour at half size with it (about half the time on llvmpipe)
        rr = render_objects(self.preview_camera, self._render_objects(self.placements), light=light, ssaa=1, split=True)
        comp = composite(rgb, rr, mask, camera=self.preview_camera)
        data = encode_image(comp, ".jpg", jpeg_quality=88)
        self.last_seconds["preview"] = round(time.perf_counter() - t0, 5)
        self._preview_cache = (self.version, data)
        return data

    def save(self) -> dict:
        """Write ``scene.json`` and every output at full resolution (old files kept as ``*.prev`` until done).

        Returns
        -------
        dict
            ``written`` (file names), ``problems``, ``seconds``.
        """
        from pipeline.rerender import render_edited

        t0 = time.perf_counter()
        timings: dict = {}
        new, _, problems = render_edited(self.scene, list(self.placements), self.rgb, self.mask, self.out_dir,
                                         furniture=self.furniture if self.constraints_checked else None,
                                         timings=timings)
        self.scene = new
        self.saved_version = self.version
        return {"written": sorted(p.name for p in self.out_dir.iterdir() if p.is_file() and not p.name.startswith(".")),
                "problems": list(problems), "seconds": round(time.perf_counter() - t0, 3)}

    def file_path(self, name: str) -> Path:
        """The file ``name`` of the run's folder, refused when it names anything outside it.

        Raises
        ------
        EditRefused
            ``name`` climbs out of the folder, is absolute, hidden, or not a file there.
        """
        if not isinstance(name, str) or not name or "\\" in name or "\x00" in name or name.startswith(("/", ".")):
            raise EditRefused(f"{name!r} is not a file of {self.out_dir.name}/")
        parts = name.split("/")
        if any(part in ("", ".", "..") or part.startswith(".") for part in parts):
            raise EditRefused(f"{name!r} is not a file of {self.out_dir.name}/")
        p = (self.out_dir / name).resolve()
        if not p.is_relative_to(self.out_dir) or not p.is_file():
            raise EditRefused(f"{name!r} is not a file of {self.out_dir.name}/")
        return p


def check_pose(xy_m, yaw_rad) -> tuple[tuple[float, float], float]:
    """A pose from a request: two finite coordinates within a kilometre, a finite yaw; ValueError says which is wrong."""
    if not isinstance(xy_m, (list, tuple)) or len(xy_m) != 2:
        raise ValueError(f"`xy_m` must be two numbers [x, y] in metres, got {xy_m!r}")
    vals = []
    for v in xy_m:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or abs(v) > 1000:
            raise ValueError(f"`xy_m` must be two finite numbers within 1000 m, got {xy_m!r}")
        vals.append(float(v))
    if isinstance(yaw_rad, bool) or not isinstance(yaw_rad, (int, float)) or not math.isfinite(yaw_rad) \
            or abs(yaw_rad) > 1000:
        raise ValueError(f"`yaw_rad` must be a finite number of radians, got {yaw_rad!r}")
    return (vals[0], vals[1]), float(yaw_rad)


def check_id(oid) -> str:
    """A piece id from a request; ValueError when it is not a short plain name."""
    if not isinstance(oid, str) or not _ID_OK.match(oid):
        raise ValueError(f"`id` must be a piece's id (a name of at most 128 characters), got {oid!r}")
    return oid

