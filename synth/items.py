"""What a layout request is made of: :class:`LayoutItem` (one object to place), :class:`LayoutInputError`,
and the checks the request types of :mod:`synth.families` share."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

__all__ = ["LayoutInputError", "LayoutItem", "check_weight", "unchecked", "as_pair", "as_members"]


class LayoutInputError(ValueError):
    """A layout request that cannot be solved as given (bad sizes, ids, polygons, walls)."""


@dataclass(frozen=True)
class LayoutItem:
    """One object to place.

    Parameters
    ----------
    id : str
        Unique name in the request.
    cls : str
        Furniture class (``"sofa"``, ``"plant"``, ...); the solver does not read it.
    size_m : (float, float, float)
        (width, depth, height) in metres, all positive; width along the
        object's x, depth along its front axis (+y at yaw 0).
    against_wall : bool
        Put the back (the -y face) against the nearest wall, facing away from it.
    pinned : (x, y, yaw_rad) or None
        Fixed pose: the object does not move (inverse mass 0).
    clearance_front_m : float
        Depth of the free area kept in front of the object (accessibility;
        soft, reported as ``accessibility`` residual).
    priority : float
        Higher is kept longer when not everything fits.
    clearance_m : (back, left, front, right) or None
        Clearance depths on all four faces (Sec. 3.3.8); the front one is
        the larger of this and ``clearance_front_m``.
    facing : str or None
        Id of another item this one turns its front towards (shorthand for
        ``Facing(id, facing)``).
    parallel_to_wall : bool
        Turn the footprint's edges parallel to the nearest wall (eq. 17), its
        back or a side towards it, never its front; for items not ``against_wall``.
    wall_gap_m : (lo, hi) or None
        For ``against_wall`` items: the range of the gap between the back
        and the wall (eq. 13 as an inequality); None: equality at the
        solver's ``margin_m``.
    """

    id: str
    cls: str
    size_m: tuple[float, float, float]
    against_wall: bool = False
    pinned: tuple[float, float, float] | None = None
    clearance_front_m: float = 0.0
    priority: float = 0.0
    clearance_m: tuple[float, float, float, float] | None = None
    facing: str | None = None
    parallel_to_wall: bool = False
    wall_gap_m: tuple[float, float] | None = None

    def __post_init__(self):
        try:
            size = tuple(float(v) for v in self.size_m)
        except (TypeError, ValueError):
            size = ()
        if len(size) != 3 or not all(math.isfinite(v) and v > 0 for v in size):
            raise LayoutInputError(
                f"item {self.id!r}: `size_m` must be three positive numbers (width, depth, height) in metres, "
                f"got {self.size_m!r}"
            )
        object.__setattr__(self, "size_m", size)
        if self.pinned is not None:
            try:
                pin = tuple(float(v) for v in self.pinned)
            except (TypeError, ValueError):
                pin = ()
            if len(pin) != 3 or not all(math.isfinite(v) for v in pin):
                raise LayoutInputError(
                    f"item {self.id!r}: `pinned` must be (x_m, y_m, yaw_rad) with finite values or None, "
                    f"got {self.pinned!r}"
                )
            object.__setattr__(self, "pinned", pin)
        c = float(self.clearance_front_m)
        if not (math.isfinite(c) and c >= 0):
            raise LayoutInputError(
                f"item {self.id!r}: `clearance_front_m` must be a finite number >= 0, got {self.clearance_front_m!r}"
            )
        object.__setattr__(self, "clearance_front_m", c)
        object.__setattr__(self, "priority", float(self.priority))
        if self.clearance_m is not None:
            try:
                cl = tuple(float(v) for v in self.clearance_m)
            except (TypeError, ValueError):
                cl = ()
            if len(cl) != 4 or not all(math.isfinite(v) and v >= 0 for v in cl):
                raise LayoutInputError(
                    f"item {self.id!r}: `clearance_m` must be four numbers >= 0 (back, left, front, right) "
                    f"in metres or None, got {self.clearance_m!r}"
                )
            object.__setattr__(self, "clearance_m", cl)
        if self.wall_gap_m is not None:
            try:
                g = tuple(float(v) for v in self.wall_gap_m)
            except (TypeError, ValueError):
                g = ()
            if len(g) != 2 or not all(math.isfinite(v) for v in g) or not 0 <= g[0] <= g[1]:
                raise LayoutInputError(
                    f"item {self.id!r}: `wall_gap_m` must be (lo, hi) with 0 <= lo <= hi metres or None, "
                    f"got {self.wall_gap_m!r}"
                )
            object.__setattr__(self, "wall_gap_m", g)
        if self.facing is not None and self.facing == self.id:
            raise LayoutInputError(f"item {self.id!r}: `facing` must name another item, not itself")

    def clearances(self) -> tuple[float, float, float, float]:
        """Clearance depths (back, left, front, right) in metres."""
        b, l, f, r = self.clearance_m if self.clearance_m is not None else (0.0, 0.0, 0.0, 0.0)
        return (b, l, max(f, self.clearance_front_m), r)


def check_weight(c, owner):
    try:
        w = float(c.weight)
    except (TypeError, ValueError):
        w = math.nan
    if not (math.isfinite(w) and w > 0):
        raise LayoutInputError(f"{owner}: `weight` must be a positive number, got {c.weight!r}")
    object.__setattr__(c, "weight", w)


_DEFAULTS: dict = {}


def unchecked(cls, **values):
    """An instance of the frozen dataclass ``cls`` (plain defaults only) from values already checked, without
    ``__post_init__``."""
    if cls not in _DEFAULTS:
        _DEFAULTS[cls] = {f.name: f.default for f in dataclasses.fields(cls)}
    obj = object.__new__(cls)
    obj.__dict__.update(_DEFAULTS[cls])
    obj.__dict__.update(values)
    return obj


def as_pair(v, what, owner):
    try:
        t = tuple(float(x) for x in v)
    except (TypeError, ValueError):
        t = ()
    if len(t) != 2 or not all(math.isfinite(x) for x in t):
        raise LayoutInputError(f"{owner}: `{what}` must be two finite numbers (x, y) in metres, got {v!r}")
    return t


def as_members(v, owner, least=1):
    if isinstance(v, str):
        v = (v,)
    t = tuple(v)
    if len(t) < least or not all(isinstance(x, str) for x in t):
        raise LayoutInputError(f"{owner}: `members` must be at least {least} item or group id(s), got {v!r}")
    if len(set(t)) != len(t):
        raise LayoutInputError(f"{owner}: `members` repeats an id: {list(t)}")
    return t
