"""PBR materials by part, the part record, and the vertex arrays a renderer draws them from.

A :class:`Material` is what glTF calls a metallic-roughness material: a
kind (fabric, wood, metal, ceramic, glass, leather, plastic, paper, foliage,
screen), an albedo, metallic and roughness factors, and the name of a
procedural texture (:mod:`pipeline.meshes.textures`) with its repeat in
metres. Colours: ``albedo_srgb`` is **sRGB** (what a furniture list's
``color`` says); :meth:`Material.base_color_factor` converts it to the
**linear** value glTF's ``baseColorFactor`` means (pyrender's shader works in
linear light and gamma-encodes its output), divided by the texture's mean so
the part's mean albedo is the colour asked for.

A :class:`Part` is one named piece of a procedural mesh (a seat cushion, a
leg, a lamp shade) with its material.

>>> m = material("wood", (0.5, 0.4, 0.3))
>>> [round(v, 3) for v in m.base_color_factor()[:3]] != [0.5, 0.4, 0.3]   # linear, not sRGB
True
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import trimesh

from pipeline.meshes.errors import MeshError
from pipeline.meshes.textures import mean_linear, srgb_to_linear

__all__ = ["Material", "Part", "MATERIAL_KINDS", "MAX_ALBEDO_LINEAR", "material", "primitive_arrays", "SMOOTH_ANGLE_DEG"]


@dataclass(frozen=True)
class Material:
    """A metallic-roughness material (glTF 2.0 semantics).

    Parameters
    ----------
    kind : str
        One of :data:`MATERIAL_KINDS`.
    albedo_srgb : (float, float, float)
        Mean albedo of the part, sRGB, each in [0, 1].
    metallic, roughness : float
        glTF factors in [0, 1].
    texture : str or None
        Procedural texture name (:data:`pipeline.meshes.textures.TEXTURE_NAMES`) for the albedo modulation
        and the normal map; None for a plain colour.
    tile_m : float
        Metres of surface one repeat of the texture covers.
    """

    kind: str
    albedo_srgb: tuple[float, float, float]
    metallic: float = 0.0
    roughness: float = 0.8
    texture: str | None = None
    tile_m: float = 0.25

    def base_color_factor(self) -> np.ndarray:
        """glTF ``baseColorFactor``, (4,) float32: the sRGB albedo decoded to **linear** light, over the texture's mean.

        The linear albedo is capped at :data:`MAX_ALBEDO_LINEAR`.

        >>> [round(float(v), 4) for v in material("glass", (1.0, 0.5, 0.0)).base_color_factor()]
        [0.9, 0.214, 0.0, 1.0]
        """
        # real surfaces reflect at most about 90 % (printer paper is about 85 %): brighter sRGB values are clipped
        lin = np.minimum(srgb_to_linear(np.clip(np.asarray(self.albedo_srgb, np.float64), 0, 1)), MAX_ALBEDO_LINEAR)
        if self.texture is not None:
            lin = lin / np.asarray(mean_linear(self.texture))
        return np.array([*lin, 1.0], np.float32)


MAX_ALBEDO_LINEAR = 0.9
"""Largest mean linear albedo a material gets (white sRGB is clipped to it)."""

# kind: (metallic, roughness, texture, tile_m)
MATERIAL_KINDS = {
    "fabric": (0.0, 0.95, "weave", 0.04),
    "wood": (0.0, 0.55, "wood", 0.45),
    "metal": (1.0, 0.35, "brushed", 0.15),
    "ceramic": (0.0, 0.22, None, 1.0),
    "terracotta": (0.0, 0.85, "grain", 0.08),
    "glass": (0.0, 0.05, None, 1.0),
    "leather": (0.0, 0.5, "leather", 0.12),
    "plastic": (0.0, 0.45, "grain", 0.2),
    "paper": (0.0, 0.9, "pages", 0.035),
    "foliage": (0.0, 0.7, "foliage", 0.1),
    "screen": (0.0, 0.12, None, 1.0),
    "rubber": (0.0, 0.8, "grain", 0.05),
}


def material(kind: str, albedo_srgb, **overrides) -> Material:
    """The preset material of ``kind`` in colour ``albedo_srgb`` (sRGB, [0, 1]); ``overrides`` replace fields."""
    if kind not in MATERIAL_KINDS:
        raise MeshError(f"unknown material kind {kind!r}; use one of {sorted(MATERIAL_KINDS)}")
    metallic, roughness, texture, tile = MATERIAL_KINDS[kind]
    fields = dict(metallic=metallic, roughness=roughness, texture=texture, tile_m=tile)
    fields.update(overrides)
    return Material(kind, tuple(float(np.clip(c, 0, 1)) for c in albedo_srgb), **fields)


@dataclass(frozen=True, eq=False)
class Part:
    """One named piece of a procedural mesh.

    Parameters
    ----------
    name : str
        What it is (``"seat_cushion"``, ``"leg"``, ``"shade"``...).
    mesh : trimesh.Trimesh
        Object frame (origin at the base centre, z up, front +y), metres.
    material : Material
    smooth : bool
        Shade with normals averaged across edges gentler than
        :data:`SMOOTH_ANGLE_DEG` (rounded bevels, lathes); False: flat facets.
    """

    name: str
    mesh: trimesh.Trimesh
    material: Material
    smooth: bool = True


SMOOTH_ANGLE_DEG = 50.0
"""Edges between faces meeting at less than this angle are shaded smooth (bevels round, box edges stay crisp)."""


def _corner_arrays(part: Part):
    """Per-corner positions, normals and texture coordinates of one part (each triangle has its own 3 vertices)."""
    m = part.mesh
    faces = np.asarray(m.faces)
    verts = np.asarray(m.vertices, np.float64)
    fn = np.asarray(m.face_normals, np.float64)
    if part.smooth:  # (smooth_shade may reorder the faces: take them, and their normals, from its result)
        sm = trimesh.graph.smooth_shade(m, angle=np.radians(SMOOTH_ANGLE_DEG))
        nrm = np.asarray(sm.vertex_normals, np.float64)[np.asarray(sm.faces)]
        pos = np.asarray(sm.vertices, np.float64)[np.asarray(sm.faces)]
        fn = np.asarray(sm.face_normals, np.float64)
    else:
        pos = verts[faces]
        nrm = np.repeat(fn[:, None, :], 3, axis=1)
    # texture coordinates: each triangle projected on the plane of its dominant normal axis, u along the
    # part's longer side in that plane (wood grain along a leg, a weave square to a cushion), metres / tile
    ext = np.ptp(verts, axis=0)
    axis = np.argmax(np.abs(fn), axis=1)
    uv = np.empty(pos.shape[:2] + (2,), np.float64)
    for a in range(3):
        sel = axis == a
        if not sel.any():
            continue
        b, c = [k for k in range(3) if k != a]
        if ext[c] > ext[b]:
            b, c = c, b
        uv[sel, :, 0] = pos[sel][..., b]
        uv[sel, :, 1] = pos[sel][..., c]
    uv /= part.material.tile_m
    return pos.reshape(-1, 3), nrm.reshape(-1, 3), uv.reshape(-1, 2)


@lru_cache(maxsize=256)
def primitive_arrays(parts: tuple[Part, ...]):
    """Vertex arrays for drawing ``parts``: one entry per material, the parts sharing it merged.

    Parameters
    ----------
    parts : tuple of Part

    Returns
    -------
    tuple of (Material, positions, normals, texcoord, indices)
        ``positions`` and ``normals`` of shape (n, 3) float32 (object frame,
        unit normals), ``texcoord`` (n, 2) float32 (repeats: the textures
        tile), ``indices`` (m, 3) uint32; in order of first use. Cached per
        tuple (the tuples of :func:`pipeline.meshes.furniture_parts` are).
    """
    groups: dict[Material, list] = {}
    for p in parts:
        groups.setdefault(p.material, []).append(_corner_arrays(p))
    out = []
    for mat, arrays in groups.items():
        pos = np.concatenate([a[0] for a in arrays]).astype(np.float32)
        nrm = np.concatenate([a[1] for a in arrays])
        nrm = (nrm / np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-12)).astype(np.float32)
        uv = np.concatenate([a[2] for a in arrays]).astype(np.float32)
        idx = np.arange(len(pos), dtype=np.uint32).reshape(-1, 3)
        for a in (pos, nrm, uv, idx):
            a.setflags(write=False)
        out.append((mat, pos, nrm, uv, idx))
    return tuple(out)
