"""Vertical stacking (eq. 18-19): an item stands square on another.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import ClassVar

import numba
import numpy as np

from ..items import LayoutInputError


@dataclass(frozen=True)
class Stack:
    """Item ``top`` stands on item ``bottom`` (eq. 18-19): same floor position, z on top of it."""

    top: str
    bottom: str
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    bucket: ClassVar[str | None] = 'stack'  # problem builder's list this request joins
    items_only: ClassVar[bool] = True  # names items only, not groups

    def named(self) -> list[str]:
        """The ids this constraint names, in its own order."""
        return [self.top, self.bottom]

    def __post_init__(self):
        if self.top == self.bottom:
            raise LayoutInputError(f"Stack({self.top!r}, {self.bottom!r}): an item cannot stand on itself")


#: The report's rows of this family: (key of ``rows``, unit of its value in
#: :func:`synth.pbd.row_values`), in the order row_values returns them.
REPORT_ROWS = (("stack", "m"), ("stack", "rad"))

#: Request types of this family (what a caller passes in ``constraints=``).
REQUESTS = (Stack,)


#: Fields of :class:`synth.pbd.Problem` this family adds: (name, what it holds).
FIELDS = (
    ("stack_idx", "(s, 2) int64: (below, above)"),
)


@numba.njit(cache=True, inline="always")
def stack_value(pos, z, height, i, j):
    """Object j stacked on object i: ``(C_z, C_x, C_y)`` of eq. (18)-(19).

    ``C_z = z_j - (z_i + (h_i + h_j) / 2)`` (centres), ``C_x = x_j - x_i``,
    ``C_y = y_j - y_i`` (signed; the paper's ``|x_j - x_i|`` is their
    magnitude). Each has gradient +1 for j and -1 for i on its coordinate.
    """
    return (z[j] - (z[i] + 0.5 * (height[i] + height[j])), pos[j, 0] - pos[i, 0], pos[j, 1] - pos[i, 1])


@numba.njit(cache=True, inline="always")
def stack_yaw_value(yaw, i, j):
    """Object j stacked on object i lies square on it: ``C = yaw_j - yaw_i`` wrapped to [-pi/2, pi/2).

    Either way round counts (a book may lie reversed on the one below, not
    across it), so a smaller object stays within the footprint of the one
    it stands on. Gradient +1 for j and -1 for i. Not in the paper's eq.
    (18)-(19), which leave the yaw free: a pile of books then turns every
    which way, and the turned ones overhang the one below.
    """
    return (yaw[j] - yaw[i] + 0.5 * math.pi) % math.pi - 0.5 * math.pi


@numba.njit(cache=True, inline="always")
def project_stack(pos, yaw, z, height, inv_mass, z_inv_mass, i, j, k):
    """Eq. (6) on each of the three stacking constraints and on :func:`stack_yaw_value`;
    ``z_inv_mass`` 0 = resting on the floor."""
    cz, cx, cy = stack_value(pos, z, height, i, j)
    cyaw = stack_yaw_value(yaw, i, j)
    wz = z_inv_mass[i] + z_inv_mass[j]
    if wz > 0.0:
        z[i] += k * cz * z_inv_mass[i] / wz
        z[j] -= k * cz * z_inv_mass[j] / wz
    w = inv_mass[i] + inv_mass[j]
    if w > 0.0:
        pos[i, 0] += k * cx * inv_mass[i] / w
        pos[j, 0] -= k * cx * inv_mass[j] / w
        pos[i, 1] += k * cy * inv_mass[i] / w
        pos[j, 1] -= k * cy * inv_mass[j] / w
        yaw[i] += k * cyaw * inv_mass[i] / w
        yaw[j] -= k * cyaw * inv_mass[j] / w
    return cz, cx, cy


def rows(req, pt) -> tuple[dict, dict]:
    """Problem fields of the stacks among the particles ``pt``, from the floor up, and the request behind each."""
    local = pt.local
    st = sorted([c for c in req.cons["stack"] if c.top in local and c.bottom in local],
                key=lambda c: req.stack_depth[c.top])
    fields = dict(stack_idx=np.array([(local[c.bottom], local[c.top]) for c in st], dtype=np.int64).reshape(-1, 2))
    return fields, {"stack": st}


def counts(P) -> dict:
    """Number of constraints of this family's types in ``P``: three offsets and a yaw per stack."""
    return {"stacking": 4 * P.stack_idx.shape[0]}
