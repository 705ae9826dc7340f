"""Putting a piece's parts together: no coplanar faces between parts, bounds fitted to the size, one coloured mesh.

A builder returns its parts at their nominal size; :func:`fit_parts` keeps
touching parts from sharing a face plane (two parts' coplanar faces z-fight:
blotchy rectangles in a render) and scales the whole so its bounding box is
exactly ``[-w/2, w/2] x [-d/2, d/2] x [0, h]``; :func:`colored_mesh` is the
parts as one trimesh with each face coloured by its part's albedo (sRGB).
"""

from __future__ import annotations

import numpy as np
import trimesh

from pipeline.meshes.materials import Part

__all__ = ["PART_SEPARATION", "fit_parts", "fit_meshes", "colored_mesh"]

PART_SEPARATION = 1e-4
"""Part ``k`` shrinks by ``(1 + k % 16)`` times this times the object's largest extent on every side, so
touching parts never share a coplanar face."""


def _separate(meshes: list[trimesh.Trimesh]) -> None:
    """Shrink each mesh about its own centre as :data:`PART_SEPARATION` says, in place."""
    lo_all = np.min([m.bounds[0] for m in meshes], axis=0)
    hi_all = np.max([m.bounds[1] for m in meshes], axis=0)
    unit = PART_SEPARATION * float(np.max(hi_all - lo_all))
    for k, m in enumerate(meshes):
        lo, hi = m.bounds
        ext = hi - lo
        e = np.minimum(unit * (1 + k % 16), 0.1 * ext)
        scale = np.where(ext > 0, (ext - 2 * e) / np.where(ext > 0, ext, 1.0), 1.0)
        c = (lo + hi) / 2
        m.vertices = (m.vertices - c) * scale + c


def fit_meshes(meshes: list[trimesh.Trimesh], size_m, *, separate: bool = True) -> None:
    """Scale and move ``meshes`` together, in place, so their joint bounds are exactly those of ``size_m``."""
    if separate and len(meshes) > 1:
        _separate(meshes)
    lo = np.min([m.bounds[0] for m in meshes], axis=0)
    hi = np.max([m.bounds[1] for m in meshes], axis=0)
    w, d, h = size_m
    target_lo = np.array([-w / 2, -d / 2, 0.0])
    ext = np.where(hi - lo > 0, hi - lo, 1.0)
    for m in meshes:
        m.vertices = (m.vertices - lo) / ext * [w, d, h] + target_lo


def fit_parts(parts: list[Part], size_m) -> tuple[Part, ...]:
    """The parts (empty ones dropped) separated and fitted to ``size_m`` (see the module notes), in place."""
    parts = [p for p in parts if len(p.mesh.faces)]
    fit_meshes([p.mesh for p in parts], size_m)
    return tuple(parts)


def colored_mesh(parts) -> trimesh.Trimesh:
    """The parts as one new mesh, each face coloured with its part's albedo (sRGB, as uint8 face colours)."""
    verts, faces, colors, base = [], [], [], 0
    for p in parts:
        v = np.asarray(p.mesh.vertices, np.float64)
        f = np.asarray(p.mesh.faces, np.int64)
        verts.append(v)
        faces.append(f + base)
        rgba = np.array([*np.round(np.asarray(p.material.albedo_srgb) * 255), 255], np.uint8)
        colors.append(np.broadcast_to(rgba, (len(f), 4)))
        base += len(v)
    return trimesh.Trimesh(np.concatenate(verts), np.concatenate(faces), face_colors=np.concatenate(colors),
                           process=False)
