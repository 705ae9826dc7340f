"""Visual balance (eq. 12): the area-weighted mean of the footprints near a centre.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numba

from ..items import check_weight
from .registry import T_BALANCE


@dataclass(frozen=True)
class VisualBalance:
    """Area-weighted mean of the placed footprints near ``centre_m`` (eq. 12).

    ``centre_m`` defaults to the centroid of the free floor.
    """

    centre_m: tuple[float, float] | None = None
    weight: float = 1.0  # multiplies its share of the energy and strengthens its projection (k -> 1 - (1 - k)^w)
    label: str = field(default="", compare=False)  # shown with its residual in the report (e.g. where it was written)

    bucket: ClassVar[str | None] = 'balance'  # problem builder's list this request joins

    def named(self) -> list[str]:
        """The ids this constraint names, in its own order."""
        return []

    def __post_init__(self):
        check_weight(self, "VisualBalance")


#: Request types of this family (what a caller passes in ``constraints=``).
REQUESTS = (VisualBalance,)


@numba.njit(cache=True)
def balance_value(pos, area, centre):
    """``C = 0.5 |m - c|^2`` with ``m`` the area-weighted mean of the centres.

    Returns ``(C, mx - cx, my - cy)``; ``grad_{p_j} C = (a_j / A) (m - c)``.
    """
    tot = area.sum()
    mx = (area * pos[:, 0]).sum() / tot
    my = (area * pos[:, 1]).sum() / tot
    ex = mx - centre[0]
    ey = my - centre[1]
    return 0.5 * (ex * ex + ey * ey), ex, ey


@numba.njit(cache=True)
def project_balance(pos, inv_mass, area, centre, k):
    """Eq. (2)-(3) for the visual balance: shift the movable objects so ``m`` nears ``c``."""
    c, ex, ey = balance_value(pos, area, centre)
    tot = area.sum()
    g2 = 0.0
    for j in range(pos.shape[0]):
        g = area[j] / tot
        g2 += inv_mass[j] * g * g * (ex * ex + ey * ey)
    if c <= 0.0 or g2 <= 0.0:
        return c
    s = k * c / g2
    for j in range(pos.shape[0]):
        g = area[j] / tot
        pos[j, 0] -= s * inv_mass[j] * g * ex
        pos[j, 1] -= s * inv_mass[j] * g * ey
    return c


def counts(P) -> dict:
    """Number of constraints of this family's types in ``P`` (its row is a mass-centre row, see
    :func:`synth.families.mass_centre.rows`)."""
    return {"visual_balance": int((P.mc_type == T_BALANCE).sum())}
