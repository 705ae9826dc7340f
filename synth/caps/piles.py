"""Dependency tracking for piles (section 3.4.4).

Every placed object records what it rests on (``under``: every object its
base touches) and what rests on it (``over``). A *pile* is an object and
everything that transitively depends on it; moving a supporting object moves
its piles rigidly, removing an object re-settles what depended on it.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["dependents", "rigid_motion"]


def dependents(over: dict[str, set], roots) -> list[str]:
    """Every object that transitively rests on ``roots`` (roots excluded).

    Parameters
    ----------
    over : dict of str to set of str
        Object id -> ids of the objects resting on it.
    roots : iterable of str

    Returns
    -------
    list of str, in breadth-first order

    >>> dependents({"a": {"b"}, "b": {"c"}, "c": set()}, ["a"])
    ['b', 'c']
    """
    roots = list(roots)
    seen = set(roots)
    out = []
    frontier = roots
    while frontier:
        nxt = []
        for r in frontier:
            for d in sorted(over.get(r, ())):
                if d not in seen:
                    seen.add(d)
                    out.append(d)
                    nxt.append(d)
        frontier = nxt
    return out


def rigid_motion(xy: np.ndarray, yaw_rad: np.ndarray, old_pose, new_pose) -> tuple[np.ndarray, np.ndarray]:
    """Carry points and yaws along with a supporting object's move.

    Parameters
    ----------
    xy : ndarray of shape (n, 2)
    yaw_rad : ndarray of shape (n,)
    old_pose, new_pose : (x, y, yaw_rad)
        The supporting object's footprint centre and yaw before and after.

    Returns
    -------
    (ndarray (n, 2), ndarray (n,))

    >>> p, y = rigid_motion(np.array([[1.0, 0.0]]), np.zeros(1), (0, 0, 0), (5, 0, math.pi / 2))
    >>> np.round(p, 9).tolist(), round(float(y[0]), 6)
    ([[5.0, 1.0]], 1.570796)
    """
    d = float(new_pose[2]) - float(old_pose[2])
    c, s = math.cos(d), math.sin(d)
    rel = np.asarray(xy, dtype=np.float64).reshape(-1, 2) - np.asarray(old_pose[:2], dtype=np.float64)
    moved = rel @ np.array([[c, s], [-s, c]]) + np.asarray(new_pose[:2], dtype=np.float64)
    return moved, np.asarray(yaw_rad, dtype=np.float64) + d
