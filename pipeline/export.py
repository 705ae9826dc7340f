"""``scene.glb``: the furnished scene as a glTF 2.0 binary (opens in Blender).

What is in it:

- ``floor``: the floor polygon (holes included), triangulated, at floor
  height, light grey.
- one node per placement, named by the placement's id, holding the object's
  mesh (procedural or the user's file, fitted to its size, with its face
  colours) in the object frame, and the node's matrix placing it;
- ``camera``: the photo's camera as a glTF perspective camera (vertical
  field of view and aspect ratio from ``K`` and the image size; glTF has no
  principal point, so an off-centre principal point is not carried).

Axes: glTF is y up, metres, a camera looks down its -z with +y up. The
floor frame (z up) maps to glTF by ``(x, y, z) -> (x, z, -y)``
(:data:`GLTF_FROM_FLOOR`), so the floor frame's +y (the board's first column)
becomes glTF's -z.

>>> (GLTF_FROM_FLOOR @ [0, 0, 1, 1]).tolist()   # floor up is glTF up
[0.0, 1.0, 0.0, 1.0]
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import shapely
import shapely.geometry as sg
import trimesh

from pipeline.errors import ArlayoutError
from pipeline.scene import Scene

__all__ = ["GLTF_FROM_FLOOR", "ExportError", "floor_mesh", "scene_to_trimesh", "scene_glb_bytes", "export_scene_glb"]

GLTF_FROM_FLOOR = np.array([[1.0, 0, 0, 0], [0, 0, 1, 0], [0, -1, 0, 0], [0, 0, 0, 1]])
"""Floor frame (z up) to glTF axes (y up)."""

_CV_FROM_GL = np.diag([1.0, -1.0, -1.0, 1.0])


class ExportError(ArlayoutError):
    """A scene that cannot be exported (no placements and no floor, bad geometry)."""


def _triangles(polygon):
    """Triangles covering ``polygon``: its constrained Delaunay triangulation, or, where GEOS cannot make one
    (holes touching the outline at a point, sub-millimetre slivers), the Delaunay triangles of its vertices
    whose centres lie inside it."""
    try:
        return shapely.constrained_delaunay_triangles(polygon)
    except shapely.errors.GEOSException:
        tris = shapely.get_parts(shapely.delaunay_triangles(polygon))
        inside = shapely.contains_xy(polygon, *np.asarray([t.centroid.coords[0] for t in tris]).reshape(-1, 2).T)
        return shapely.GeometryCollection(list(tris[inside]))


def floor_mesh(polygon: sg.Polygon, rgb=(0.78, 0.78, 0.76)) -> trimesh.Trimesh:
    """The floor polygon as triangles at z = 0 (floor frame), normals up.

    Parameters
    ----------
    polygon : shapely Polygon or MultiPolygon
        Floor frame, metres; holes are kept.

    Returns
    -------
    trimesh.Trimesh

    >>> m = floor_mesh(sg.box(0, 0, 2, 1))
    >>> round(float(m.area), 6), m.bounds.tolist()
    (2.0, [[0.0, 0.0, 0.0], [2.0, 1.0, 0.0]])
    """
    tris = _triangles(polygon)
    verts, faces = [], []
    for t in shapely.get_parts(tris):
        c = np.asarray(t.exterior.coords)[:3]
        if abs(shapely.area(t)) < 1e-12:
            continue
        # counter-clockwise seen from above (+z)
        if (c[1, 0] - c[0, 0]) * (c[2, 1] - c[0, 1]) - (c[1, 1] - c[0, 1]) * (c[2, 0] - c[0, 0]) < 0:
            c = c[::-1]
        k = len(verts)
        verts += [(x, y, 0.0) for x, y in c]
        faces.append((k, k + 1, k + 2))
    if not faces:
        raise ExportError("the floor polygon has no area; nothing to export as a floor")
    m = trimesh.Trimesh(np.array(verts), np.array(faces), process=True)
    m.visual.face_colors = np.array([*(np.asarray(rgb) * 255), 255]).astype(np.uint8)
    return m


def _gltf_camera(camera) -> tuple[trimesh.scene.Camera, np.ndarray]:
    w, h = camera.size_wh
    fx, fy = float(camera.K[0, 0]), float(camera.K[1, 1])
    fov_deg = (math.degrees(2 * math.atan(w / (2 * fx))), math.degrees(2 * math.atan(h / (2 * fy))))
    cam = trimesh.scene.Camera(name="camera", resolution=(int(w), int(h)), fov=fov_deg, z_near=0.05, z_far=100.0)
    floor_from_cv = np.linalg.inv(np.asarray(camera.cam_from_floor, float))
    pose = GLTF_FROM_FLOOR @ floor_from_cv @ _CV_FROM_GL  # a glTF camera looks down -z, +y up, like OpenGL
    return cam, pose


def scene_to_trimesh(scene: Scene, *, objects=None) -> trimesh.Scene:
    """The scene as a trimesh Scene in glTF axes (see the module notes).

    Parameters
    ----------
    scene : Scene
        With ``camera``, ``floor`` (optional) and ``placements``.
    objects : sequence of pipeline.render.RenderObject, optional
        The meshes already built for the render (one per placement, same
        order); built from the placements when not given.

    Returns
    -------
    trimesh.Scene
        Geometry and node names: ``floor`` and each placement's id.

    Raises
    ------
    ExportError
        When ``objects`` does not match the placements.
    """
    from pipeline.render import objects_from_placements

    placements = list(scene.placements)
    objs = list(objects) if objects is not None else objects_from_placements(placements)
    if len(objs) != len(placements):
        raise ExportError(f"{len(objs)} meshes for {len(placements)} placements; give one mesh per placement")
    ts = trimesh.Scene()
    if scene.floor is not None:
        ts.add_geometry(floor_mesh(scene.floor.polygon), node_name="floor", geom_name="floor",
                        transform=GLTF_FROM_FLOOR)
    for p, o in zip(placements, objs):
        ts.add_geometry(o.mesh.copy(), node_name=p.id, geom_name=p.id, transform=GLTF_FROM_FLOOR @ o.floor_from_object,
                        metadata={"class": p.cls, "support": p.support})
    if scene.camera is not None:
        cam, pose = _gltf_camera(scene.camera)
        ts.camera = cam
        ts.camera_transform = pose
    return ts


def scene_glb_bytes(scene: Scene, *, objects=None) -> bytes:
    """``scene.glb`` as bytes (see :func:`scene_to_trimesh`)."""
    return trimesh.exchange.gltf.export_glb(scene_to_trimesh(scene, objects=objects), include_normals=True)


def export_scene_glb(scene: Scene, path, *, objects=None) -> Path:
    """Write ``scene.glb`` (atomically) and return its path."""
    from pipeline.imageio import write_bytes_atomic

    return write_bytes_atomic(Path(path), scene_glb_bytes(scene, objects=objects))
