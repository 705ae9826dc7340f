"""Write the example user meshes: ``.venv/bin/python examples/meshes/make_meshes.py``.

``lounge_chair.obj`` is a chair (four legs, a seat, a tall back and two
arms) in the axes many modelling tools export: **y up, front along +x**,
width along z, in metres. Drawn as it is, with the defaults for an OBJ file
(z up, front +y), it would lie on its back; ``examples/reading-corner.yaml``
declares ``mesh_front: +x, mesh_up: +y`` so it stands on its legs and faces
where the layout turns it. The file is plain text written here (no
timestamps), so running this again gives the same bytes.
"""

from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent

# boxes as (x0, x1, y0, y1, z0, z1), file axes: x front, y up, z width
LOUNGE_CHAIR = (
    (0.20, 0.26, 0.00, 0.40, -0.30, -0.24),  # front legs
    (0.20, 0.26, 0.00, 0.40, 0.24, 0.30),
    (-0.30, -0.24, 0.00, 0.40, -0.30, -0.24),  # back legs
    (-0.30, -0.24, 0.00, 0.40, 0.24, 0.30),
    (-0.30, 0.26, 0.40, 0.48, -0.30, 0.30),  # seat
    (-0.30, -0.20, 0.48, 1.00, -0.30, 0.30),  # back
    (-0.20, 0.22, 0.48, 0.66, -0.30, -0.25),  # arms
    (-0.20, 0.22, 0.48, 0.66, 0.25, 0.30),
)


def box_obj_lines(boxes, vertex_offset: int = 0) -> list[str]:
    """OBJ ``v`` and ``f`` lines of axis-aligned boxes, faces wound outwards (counter-clockwise seen from outside).

    >>> lines = box_obj_lines([(0, 1, 0, 1, 0, 1)])
    >>> sum(l.startswith("v ") for l in lines), sum(l.startswith("f ") for l in lines)
    (8, 12)
    """
    quads = ((0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5))
    lines = []
    n = vertex_offset
    for x0, x1, y0, y1, z0, z1 in boxes:
        for k in range(8):  # bit 0: x, bit 1: y, bit 2: z
            x, y, z = (x1 if k & 1 else x0), (y1 if k & 2 else y0), (z1 if k & 4 else z0)
            lines.append(f"v {x:.3f} {y:.3f} {z:.3f}")
        for a, b, c, d in quads:
            lines.append(f"f {n + a + 1} {n + b + 1} {n + c + 1}")
            lines.append(f"f {n + a + 1} {n + c + 1} {n + d + 1}")
        n += 8
    return lines


def write_meshes(out_dir: Path = HERE) -> list[Path]:
    """Write every example mesh into ``out_dir``; returns the paths written."""
    p = Path(out_dir) / "lounge_chair.obj"
    text = ["# lounge chair for arlayout's examples: y up, front +x, metres (examples/meshes/make_meshes.py)"]
    p.write_text("\n".join(text + box_obj_lines(LOUNGE_CHAIR)) + "\n")
    return [p]


if __name__ == "__main__":
    for path in write_meshes(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE):
        print(path)
