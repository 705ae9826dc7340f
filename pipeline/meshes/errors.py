"""The errors of :mod:`pipeline.meshes`."""

from __future__ import annotations

from pipeline.errors import RenderError

__all__ = ["MeshError", "MeshLoadError"]


class MeshError(ValueError):
    """A furniture size, colour, material or texture that cannot make a mesh."""


class MeshLoadError(RenderError):
    """A user mesh file that cannot be read, is empty, or has bad axes; the message names the file."""
