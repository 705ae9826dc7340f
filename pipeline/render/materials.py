"""Render objects as pyrender meshes: PBR materials of procedural parts, colours of user meshes, a cache
per renderer, and the floor quad of the shadow-mapped shadows."""

from __future__ import annotations

import weakref

import numpy as np
import trimesh

from pipeline.render.objects import RenderObject


def _as_unit_rgb(color) -> np.ndarray:
    c = np.asarray(color, dtype=np.float64)
    if c.shape != (3,):
        raise ValueError(f"`color_rgb` must be 3 numbers, got {color}")
    if c.max() > 1.0:
        c = c / 255.0
    return np.clip(c, 0.0, 1.0)


def _pbr_material(pyrender, mat, textures: dict):
    """A pyrender material for a :class:`pipeline.meshes.Material`, its textures shared through ``textures``.

    ``baseColorFactor`` is the part's albedo decoded from sRGB to **linear** (glTF's meaning, and what
    pyrender's shader multiplies in linear light before it writes ``pow(colour, 1 / 2.2)``); the texture is
    an sRGB-encoded modulation around 1 (see :mod:`pipeline.meshes.textures`).
    """
    base_tex = normal_tex = None
    if mat.texture is not None:
        if mat.texture not in textures:
            from pipeline.meshes.textures import texture_maps

            albedo, normal = texture_maps(mat.texture)
            # bilinear within the nearest mipmap level: half the texel reads of trilinear filtering, on a CPU renderer
            # a tenth of the frame's time, and the textures' detail is small anyway
            sampler = pyrender.Sampler(magFilter=0x2601, minFilter=0x2701)  # GL_LINEAR, GL_LINEAR_MIPMAP_NEAREST
            textures[mat.texture] = (pyrender.Texture(source=np.array(albedo), source_channels="RGBA", sampler=sampler),
                                     pyrender.Texture(source=np.array(normal), source_channels="RGBA", sampler=sampler))
        base_tex, normal_tex = textures[mat.texture]
    return pyrender.MetallicRoughnessMaterial(
        baseColorFactor=mat.base_color_factor(), metallicFactor=float(mat.metallic),
        roughnessFactor=float(mat.roughness), baseColorTexture=base_tex, normalTexture=normal_tex,
    )


def _pyrender_mesh(pyrender, obj: RenderObject, textures: dict | None = None):
    mesh = obj.mesh
    if obj.parts is not None and obj.color_rgb is None:  # procedural parts: one primitive per material
        from pipeline.meshes import primitive_arrays

        textures = {} if textures is None else textures
        prims = [pyrender.Primitive(positions=pos, normals=nrm, texcoord_0=uv, indices=idx,
                                    material=_pbr_material(pyrender, mat, textures))
                 for mat, pos, nrm, uv, idx in primitive_arrays(tuple(obj.parts))]
        return pyrender.Mesh(prims)
    if obj.color_rgb is not None:
        c = _as_unit_rgb(obj.color_rgb)
        mat = pyrender.MetallicRoughnessMaterial(
            baseColorFactor=[*c, 1.0], metallicFactor=0.0, roughnessFactor=0.8
        )
        return pyrender.Mesh.from_trimesh(mesh, material=mat, smooth=False)
    # keep the mesh's vertex / face colours
    return pyrender.Mesh.from_trimesh(mesh, smooth=False)


def _cached_pyrender_mesh(renderer, pyrender, obj: RenderObject, textures: dict | None = None):
    """:func:`_pyrender_mesh` of ``obj``, kept per renderer while ``obj.mesh`` (or its cached parts) lives.

    A mesh rendered again (the editor's previews: the same pieces, moved)
    keeps its pyrender mesh, whose buffers then stay in the GL context
    between frames instead of being converted and uploaded anew.
    """
    cache = renderer.__dict__.setdefault("_mesh_cache", {})
    color = None if obj.color_rgb is None else tuple(float(c) for c in obj.color_rgb)
    if obj.parts is not None and obj.color_rgb is None:  # procedural: its parts tuple is cached by pipeline.meshes
        key = ("parts", id(obj.parts))
        hit = cache.get(key)
        if hit is not None and hit[0] is obj.parts:
            return hit[1]
        if len(cache) > 1024:  # the parts are held here: bound what a long editing session keeps
            cache.clear()
        m = _pyrender_mesh(pyrender, obj, textures)
        cache[key] = (obj.parts, m)
        return m
    key = (id(obj.mesh), color)
    hit = cache.get(key)
    if hit is not None and hit[0]() is obj.mesh:
        return hit[1]
    m = _pyrender_mesh(pyrender, obj, textures)
    cache[key] = (weakref.ref(obj.mesh, lambda _, key=key: cache.pop(key, None)), m)
    return m


def _dielectric_colours(mesh, obj: RenderObject) -> None:
    """Colour-only meshes (face or vertex colours, no material of their own) render as the dielectric their
    albedo says: pyrender gives them a metallic factor of 0.2, which darkens the diffuse light by a fifth."""
    if getattr(obj, "parts", None) is None and isinstance(obj.mesh.visual, trimesh.visual.ColorVisuals):
        for prim in mesh.primitives:
            if prim.material is not None and prim.material.baseColorTexture is None:
                prim.material.metallicFactor = 0.0


def _floor_quad(pyrender, x0, y0, x1, y1, albedo=0.5, texture=None):
    """A pyrender floor rectangle at z = 0, normal +z, uv spanning [0, 1]."""
    pos = np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]], dtype=np.float32)
    nrm = np.tile(np.array([0, 0, 1], np.float32), (4, 1))
    uv = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=np.float32)
    idx = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)
    mat = pyrender.MetallicRoughnessMaterial(
        baseColorFactor=[albedo, albedo, albedo, 1.0], metallicFactor=0.0, roughnessFactor=1.0,
        baseColorTexture=texture,
    )
    prim = pyrender.Primitive(positions=pos, normals=nrm, texcoord_0=uv, indices=idx, material=mat)
    return pyrender.Mesh([prim])
