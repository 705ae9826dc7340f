"""Shape primitives the furniture builders are made of: closed triangle meshes in metres, z up.

Each function returns a new :class:`trimesh.Trimesh` (no colours, no
materials) placed by its lower and upper corner or by its axis, so a builder
reads as a list of parts with their extents:

- :func:`bevel_box`: a box whose edges are rounded (``segments >= 2``) or
  chamfered (``segments = 1``), optionally puffed like a cushion;
- :func:`cylinder` and :func:`lathe`: solids of revolution about z (legs,
  poles, pots, vases, mugs, lamp shades);
- :func:`tube`: a swept circle along a polyline (mug handles, bed and chair
  frames made of bent tube);
- :func:`blob`: a noisy ellipsoid (foliage).

>>> m = bevel_box((0, 0, 0), (1.0, 0.5, 0.2), radius=0.02)
>>> m.is_watertight, np.round(m.bounds, 9).tolist()
(True, [[0.0, 0.0, 0.0], [1.0, 0.5, 0.2]])
"""

from __future__ import annotations

import numpy as np
import trimesh

__all__ = ["bevel_box", "cylinder", "lathe", "tube", "blob", "transformed"]


def _axis_grid(half: float, radius: float, segments: int, inner: int) -> np.ndarray:
    """Grid coordinates along one axis of a bevelled box: ``segments`` steps round each edge, ``inner`` between."""
    core = half - radius
    arc = [-core - radius * (1 - k / segments) for k in range(segments)] if radius > 0 else []
    mid = np.linspace(-core, core, inner + 1)
    return np.unique(np.round(np.concatenate([arc, mid, [-a for a in arc]]), 12))


def bevel_box(lo, hi, *, radius: float = 0.0, segments: int = 1, inner: int = 1, puff_m: float = 0.0,
              puff_faces: str = "z") -> trimesh.Trimesh:
    """A closed box from corner ``lo`` to corner ``hi`` with rounded or chamfered edges.

    Parameters
    ----------
    lo, hi : (float, float, float)
        Opposite corners, metres (the box's bounds before any puff).
    radius : float
        Edge radius, metres; clipped to just under half of the shortest side.
        0 gives a sharp box.
    segments : int
        Steps round each edge: 1 is a 45-degree chamfer, 2 or more a round.
    inner : int
        Subdivisions of the flat middle of each face (more for a puffed cushion).
    puff_m : float
        How far the middle of the faces named in ``puff_faces`` bulges out,
        metres (a cushion); the bulge is 0 at the edges. The result is scaled
        back into ``lo``..``hi``.
    puff_faces : str
        Axes whose faces bulge (``"z"``, ``"yz"``...).

    Returns
    -------
    trimesh.Trimesh
        Watertight, outward normals, bounds exactly ``lo``..``hi``.
    """
    lo = np.asarray(lo, np.float64)
    hi = np.asarray(hi, np.float64)
    half = (hi - lo) / 2
    r = float(min(max(radius, 0.0), 0.98 * half.min()))
    grids = [_axis_grid(half[a], r, max(1, int(segments)), max(1, int(inner))) for a in range(3)]
    verts, faces, base = [], [], 0
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        gb, gc = np.meshgrid(grids[b], grids[c], indexing="ij")
        nb, nc = gb.shape
        for sign in (-1.0, 1.0):
            p = np.zeros((nb * nc, 3))
            p[:, a] = sign * half[a]
            p[:, b] = gb.ravel()
            p[:, c] = gc.ravel()
            idx = np.arange(nb * nc).reshape(nb, nc) + base
            q = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], -1).reshape(-1, 4)
            tri = np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]])
            if sign < 0:  # (b, c, a) is right-handed: counter-clockwise seen from +a; flip for the -a face
                tri = tri[:, ::-1]
            verts.append(p)
            faces.append(tri)
            base += nb * nc
    m = trimesh.Trimesh(np.concatenate(verts), np.concatenate(faces), process=True)  # merges the shared edges
    v = m.vertices.copy()
    if r > 0:  # round: each point moves onto the sphere of radius r about its nearest core point
        core = np.clip(v, -(half - r), half - r)
        off = v - core
        n = np.linalg.norm(off, axis=1, keepdims=True)
        v = core + np.where(n > 0, off / np.maximum(n, 1e-12) * r, 0.0)
    if puff_m > 0:
        t = np.clip(np.abs(v) / np.maximum(half - r, 1e-9), 0, 1)
        for ch in puff_faces:
            a = "xyz".index(ch)
            others = [k for k in range(3) if k != a]
            bulge = puff_m * (1 - t[:, others[0]] ** 2) * (1 - t[:, others[1]] ** 2)
            v[:, a] += np.sign(v[:, a]) * bulge * (np.abs(v[:, a]) > 0.5 * half[a])
        ext = v.max(0) - v.min(0)
        v = (v - v.min(0)) / ext * (2 * half) - half
    m.vertices = v + (lo + hi) / 2
    return m


def lathe(profile_rz, *, sections: int = 24, center_xy=(0.0, 0.0), z0: float = 0.0) -> trimesh.Trimesh:
    """A solid of revolution about z from a ``(radius, z)`` profile, bottom to top, closed on the axis.

    The profile is closed by points on the axis at its first and last height,
    so the result is watertight; ``center_xy`` and ``z0`` move it.

    >>> m = lathe([(0.5, 0.0), (0.5, 1.0)], sections=32)
    >>> m.is_watertight, round(float(m.volume), 2)
    (True, 0.78)
    """
    pr = np.asarray(profile_rz, np.float64)
    if pr[0, 0] > 0:
        pr = np.vstack([[0.0, pr[0, 1]], pr])
    if pr[-1, 0] > 0:
        pr = np.vstack([pr, [0.0, pr[-1, 1]]])
    m = trimesh.creation.revolve(pr, sections=int(sections))
    if m.volume < 0:
        m.invert()
    m.apply_translation((center_xy[0], center_xy[1], z0))
    return m


def cylinder(center_xy, radius: float, z0: float, z1: float, *, sections: int = 16, radius_top: float | None = None,
             bevel_m: float = 0.0) -> trimesh.Trimesh:
    """A vertical cylinder (or frustum with ``radius_top``) from ``z0`` to ``z1``, optionally with bevelled rims."""
    rt = radius if radius_top is None else radius_top
    b = min(bevel_m, 0.3 * min(radius, rt), 0.3 * (z1 - z0))
    if b > 0:
        prof = [(radius - b, 0.0), (radius, b), (rt, z1 - z0 - b), (rt - b, z1 - z0)]
    else:
        prof = [(radius, 0.0), (rt, z1 - z0)]
    return lathe(prof, sections=sections, center_xy=center_xy, z0=z0)


def tube(points, radius: float, *, sections: int = 10) -> trimesh.Trimesh:
    """A round tube of ``radius`` along a polyline ``points`` (n, 3), capped at both ends (watertight).

    >>> tube([[0, 0, 0], [0, 0, 1]], 0.1, sections=8).is_watertight
    True
    """
    pts = np.asarray(points, np.float64)
    tang = np.gradient(pts, axis=0)
    tang /= np.linalg.norm(tang, axis=1, keepdims=True)
    ref = np.array([1.0, 0, 0]) if abs(tang[0, 0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(tang[0], ref)
    u /= np.linalg.norm(u)
    ang = np.linspace(0, 2 * np.pi, sections, endpoint=False)
    rings = []
    for k, t in enumerate(tang):  # parallel transport: keep u perpendicular to the tangent without twisting
        u = u - t * (u @ t)
        u /= np.linalg.norm(u)
        w = np.cross(t, u)
        rings.append(pts[k] + radius * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * w))
    n, s = len(pts), sections
    verts = np.concatenate(rings + [pts[:1], pts[-1:]])
    faces = []
    for k in range(n - 1):
        for j in range(s):
            a, b = k * s + j, k * s + (j + 1) % s
            faces += [(a, b, b + s), (a, b + s, a + s)]
    c0, c1 = n * s, n * s + 1
    for j in range(s):
        faces.append((c0, (j + 1) % s, j))
        faces.append((c1, (n - 1) * s + j, (n - 1) * s + (j + 1) % s))
    m = trimesh.Trimesh(verts, np.array(faces), process=True)
    if m.volume < 0:
        m.invert()
    return m


def blob(center, radii, *, subdivisions: int = 2, roughness: float = 0.15, seed: int = 0) -> trimesh.Trimesh:
    """A noisy ellipsoid (foliage, a crumpled duvet corner): an icosphere with its radius jittered, deterministic."""
    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    rng = np.random.default_rng(seed)
    v = m.vertices
    # low-frequency noise: a few random cosines of the direction, so neighbouring vertices move together
    k = rng.normal(size=(6, 3)) * 2.5
    ph = rng.uniform(0, 2 * np.pi, 6)
    noise = np.cos(v @ k.T + ph).mean(1)
    v = v * (1 + roughness * noise)[:, None]
    m.vertices = v * np.asarray(radii) + np.asarray(center)
    return m


def transformed(mesh: trimesh.Trimesh, matrix) -> trimesh.Trimesh:
    """``mesh`` with the 4x4 ``matrix`` applied (in place), returned for chaining."""
    mesh.apply_transform(np.asarray(matrix, np.float64))
    return mesh
