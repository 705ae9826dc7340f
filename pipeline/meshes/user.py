"""User meshes: a file read through trimesh, turned to the object frame and fitted to the listed size.

A user mesh keeps its own visuals (vertex colours, or the glTF/OBJ materials and textures trimesh reads),
unless the list gives a colour, which paints it flat.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import trimesh

from pipeline.meshes.assembly import fit_meshes
from pipeline.meshes.errors import MeshError, MeshLoadError

__all__ = ["AXES", "MESH_SUFFIXES", "MeshError", "MeshLoadError", "load_user_mesh", "fit_to_size"]


AXES = {"+x": (1, 0, 0), "-x": (-1, 0, 0), "+y": (0, 1, 0), "-y": (0, -1, 0), "+z": (0, 0, 1), "-z": (0, 0, -1)}
"""Axis names for :func:`load_user_mesh`'s ``front_axis`` and ``up_axis``."""

MESH_SUFFIXES = (".glb", ".gltf", ".obj", ".ply", ".stl", ".off")


def load_user_mesh(path, size_m, *, front_axis: str | None = None, up_axis: str | None = None,
                   color_rgb=None) -> trimesh.Trimesh:
    """Read a user mesh (glTF/GLB, OBJ, PLY, STL, OFF through trimesh), turn it to the object frame and fit it to ``size_m``.

    Parameters
    ----------
    path : path
        The mesh file.
    size_m : (float, float, float)
        ``(width, depth, height)`` the mesh's bounding box is scaled to (per axis).
    front_axis, up_axis : str or None
        Which of the file's axes (``"+x"``, ``"-x"``, ``"+y"``, ``"-y"``,
        ``"+z"``, ``"-z"``) is the object's front and its up. Defaults:
        glTF's own convention for ``.glb``/``.gltf`` (up ``+y``, front
        ``+z``), else up ``+z``, front ``+y`` (the object frame).
    color_rgb : (float, float, float) or None
        Paint the whole mesh this colour; None keeps the file's colours.

    Returns
    -------
    trimesh.Trimesh
        Object frame (origin at base centre, z up, front +y), bounds exactly
        ``[-w/2, -d/2, 0]`` to ``[w/2, d/2, h]``.

    Raises
    ------
    MeshLoadError
        When the file is missing, cannot be parsed, holds no triangles, or
        the axes are unknown or not perpendicular.
    MeshError
        When ``size_m`` is not 3 positive numbers.
    """
    p = Path(path)
    s = np.asarray(size_m, dtype=np.float64)
    if s.shape != (3,) or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise MeshError(f"`size_m` must be 3 positive numbers (width, depth, height) in metres, got {size_m}")
    gltf = p.suffix.lower() in (".glb", ".gltf")
    front = front_axis or ("+z" if gltf else "+y")
    up = up_axis or ("+y" if gltf else "+z")
    for name, a in (("front_axis", front), ("up_axis", up)):
        if a not in AXES:
            raise MeshLoadError(f"{p}: `{name}` must be one of {list(AXES)}, got {a!r}")
    f, u = np.array(AXES[front], float), np.array(AXES[up], float)
    if abs(f @ u) > 0:
        raise MeshLoadError(f"{p}: front axis {front} and up axis {up} must be perpendicular; fix the mesh's axes")
    if not p.is_file():
        raise MeshLoadError(f"{p}: mesh file not found; check the `mesh` path in the furniture list")
    try:
        m = trimesh.load(str(p), force="mesh")
    except Exception as e:
        raise MeshLoadError(f"{p}: cannot read the mesh ({type(e).__name__}: {e}); export it again as GLB, OBJ or PLY") from e
    if not isinstance(m, trimesh.Trimesh) or len(m.faces) == 0:
        raise MeshLoadError(f"{p}: the file holds no triangles; export the mesh (not only points or lines)")
    R = np.eye(4)
    R[:3, :3] = np.stack([np.cross(f, u), f, u])  # rows: object x, y (front), z (up) in file axes
    m = m.copy()
    m.apply_transform(R)
    if color_rgb is not None:
        c = np.clip(np.asarray(color_rgb, float) / (255.0 if max(color_rgb) > 1 else 1.0), 0, 1)
        m.visual = trimesh.visual.ColorVisuals(m, face_colors=np.array([*(c * 255), 255]).astype(np.uint8))
    fit_meshes([m], s, separate=False)
    return m


def fit_to_size(mesh: trimesh.Trimesh, size_m) -> trimesh.Trimesh:
    """A copy of ``mesh`` scaled per axis and moved so its bounds are exactly ``[-w/2, -d/2, 0]`` to ``[w/2, d/2, h]``.

    >>> fit_to_size(trimesh.creation.box((2, 2, 2)), (1, 0.5, 0.2)).bounds.tolist()
    [[-0.5, -0.25, 0.0], [0.5, 0.25, 0.2]]
    """
    m = mesh.copy()
    fit_meshes([m], size_m, separate=False)
    return m
