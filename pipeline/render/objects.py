"""What a furniture render takes and gives: its lights, the objects (from scene placements), the result."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh


@dataclass(frozen=True)
class Lighting:
    """Lights of a furniture render.

    Parameters
    ----------
    key_dir_floor : (float, float, float)
        Direction the key (directional) light travels, floor frame; need not
        be normalised. The default comes from above, slightly behind the
        board origin.
    key_intensity : float
        Key light intensity (pyrender lux).
    ambient : float
        Ambient light, grey level multiplied by the albedo.
    ambient_rgb, key_rgb : (float, float, float)
        Colour (tint) of the ambient and key light, each channel in [0, 2];
        white by default.
    source : str
        Where the values came from (``"default"``, ``"estimated"``,
        ``"override"``), recorded in ``scene.json``.
    """

    key_dir_floor: tuple[float, float, float] = (0.3, 0.5, -1.0)
    key_intensity: float = 2.5
    ambient: float = 0.5
    ambient_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    key_rgb: tuple[float, float, float] = (1.0, 1.0, 1.0)
    source: str = "default"

    def __post_init__(self):
        d = np.asarray(self.key_dir_floor, dtype=float)
        if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) == 0:
            raise ValueError(f"`key_dir_floor` must be a finite non-zero 3-vector, got {self.key_dir_floor}")
        if d[2] >= 0:
            raise ValueError(f"`key_dir_floor` must point down (negative z) to light the floor, got {self.key_dir_floor}")
        if self.key_intensity < 0 or self.ambient < 0:
            raise ValueError(
                f"light intensities must be >= 0, got key_intensity={self.key_intensity}, ambient={self.ambient}"
            )
        for name in ("ambient_rgb", "key_rgb"):
            c = np.asarray(getattr(self, name), dtype=float)
            if c.shape != (3,) or not np.all(np.isfinite(c)) or np.any(c < 0) or np.any(c > 2):
                raise ValueError(f"`{name}` must be 3 numbers in [0, 2], got {getattr(self, name)}")

    def to_dict(self) -> dict:
        """JSON-ready values (for ``scene.json``'s report)."""
        return {
            "key_dir_floor": [round(float(v), 4) for v in self.key_dir_floor],
            "key_intensity": round(float(self.key_intensity), 4),
            "ambient": round(float(self.ambient), 4),
            "ambient_rgb": [round(float(v), 4) for v in self.ambient_rgb],
            "key_rgb": [round(float(v), 4) for v in self.key_rgb],
            "source": self.source,
        }


DEFAULT_LIGHTING = Lighting()


@dataclass(frozen=True, eq=False)
class RenderObject:
    """One object to render.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        In the object frame: origin at the centre of the base, z up, front +y.
    floor_from_object : ndarray of shape (4, 4)
        Object frame to floor frame (see ``Placement.floor_from_object``).
    color_rgb : (float, float, float) or None
        Base colour in [0, 1] (values over 1 are read as 0..255). None keeps
        the mesh's own vertex or face colours.
    parts : tuple of pipeline.meshes.Part or None
        The procedural piece's parts with their PBR materials
        (:func:`pipeline.meshes.furniture_parts`); when given (and
        ``color_rgb`` is None) they are drawn instead of ``mesh``, which is
        then their union (for the crop, the shadows and the export).
    """

    mesh: trimesh.Trimesh
    floor_from_object: np.ndarray
    color_rgb: tuple[float, float, float] | None = None
    parts: tuple | None = None

    def __post_init__(self):
        T = np.asarray(self.floor_from_object, dtype=np.float64)
        if T.shape != (4, 4):
            raise ValueError(f"`floor_from_object` must have shape (4, 4), got {T.shape}")
        object.__setattr__(self, "floor_from_object", T)


@dataclass(frozen=True, eq=False)
class RenderResult:
    """A furniture render at the camera's resolution.

    Attributes
    ----------
    color : ndarray of shape (H, W, 3) and dtype float32
        Furniture colour in [0, 1], sRGB as rendered, *not* premultiplied
        (0 where ``alpha`` is 0).
    alpha : ndarray of shape (H, W) and dtype float32
        Furniture coverage in [0, 1].
    depth_m : ndarray of shape (H, W) and dtype float32
        Camera z of the furniture, metres (mean over the covered
        supersamples of the pixel); 0 where empty.
    shadow : ndarray of shape (H, W) and dtype float32
        Shadow-catcher ratio on the floor plane: 1 unshadowed, < 1 in the
        key light's shadow of the furniture. 1 where no floor was rendered.
    contact : ndarray of shape (H, W) and dtype float32
        Soft contact (ambient-occlusion-like) darkening of the floor under
        and around each object: 1 none, < 1 darker. Already perspective
        correct; it covers the floor plane only.

    All five maps follow the camera's distortion (see the module notes).
    """

    color: np.ndarray
    alpha: np.ndarray
    depth_m: np.ndarray
    shadow: np.ndarray
    contact: np.ndarray


def objects_from_placements(placements) -> list[RenderObject]:
    """Render objects for scene placements, with :func:`pipeline.meshes.furniture_mesh` shapes.

    Parameters
    ----------
    placements : sequence of pipeline.scene.Placement
        A placement whose ``mesh`` names a mesh file gets that mesh
        (:func:`pipeline.meshes.load_user_mesh`, turned by the placement's
        ``mesh_front`` and ``mesh_up``, which default to glTF's axes for glTF
        files and to z up and front +y for other formats; bounding box fitted
        to ``size_m``); otherwise the procedural shape of its class.

    Returns
    -------
    list of RenderObject
        In the order given; procedural pieces carry their parts and materials (``parts``), user meshes their
        own colours.

    Raises
    ------
    pipeline.meshes.MeshLoadError
        (a RenderError) when a placement's mesh file cannot be read; the message names the file.
    """
    from pipeline.meshes import furniture_mesh, furniture_parts, load_user_mesh, turned_furniture_mesh, turned_furniture_parts

    out = []
    for p in placements:
        if p.mesh:  # a user mesh keeps its own visuals
            m = load_user_mesh(p.mesh, p.size_m, front_axis=p.mesh_front, up_axis=p.mesh_up, color_rgb=p.color_rgb)
            out.append(RenderObject(linear_albedo_mesh(m), p.floor_from_object()))
        elif p.mesh_front or p.mesh_up:  # a procedural shape turned (a book standing on a shelf)
            turn = dict(front_axis=p.mesh_front, up_axis=p.mesh_up)
            parts = turned_furniture_parts(p.cls, p.size_m, p.color_rgb, **turn)
            out.append(RenderObject(turned_furniture_mesh(p.cls, p.size_m, p.color_rgb, **turn), p.floor_from_object(),
                                    parts=parts))
        else:
            parts = furniture_parts(p.cls, p.size_m, p.color_rgb)
            out.append(RenderObject(furniture_mesh(p.cls, p.size_m, p.color_rgb), p.floor_from_object(), parts=parts))
    return out


def linear_albedo_mesh(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """``mesh`` with its face or vertex colours (sRGB, as meshes and files give them) as linear albedo.

    The render is in linear light: pyrender multiplies vertex colours into the
    light as they are. A mesh whose ``metadata["albedo"]`` is ``"linear"``, or
    whose visual is not colours (textured PBR materials are linear already),
    is returned as it is; otherwise a new mesh (the cached one is not touched).
    """
    from pipeline.look import srgb_to_linear_u8

    vis = mesh.visual
    if mesh.metadata.get("albedo") == "linear" or not isinstance(vis, trimesh.visual.ColorVisuals):
        return mesh
    kw = {}
    if vis.kind == "face":
        fc = np.array(vis.face_colors, np.uint8)
        fc[:, :3] = srgb_to_linear_u8(fc[:, :3])
        kw["face_colors"] = fc
    elif vis.kind == "vertex":
        vc = np.array(vis.vertex_colors, np.uint8)
        vc[:, :3] = srgb_to_linear_u8(vc[:, :3])
        kw["vertex_colors"] = vc
    else:
        return mesh
    out = trimesh.Trimesh(mesh.vertices, mesh.faces, process=False, **kw)
    out.metadata.update(mesh.metadata, albedo="linear")
    return out
