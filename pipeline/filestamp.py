"""What identifies a file: the stamp a per-process cache of its parsed contents is keyed on, and its sha256."""

from __future__ import annotations

import hashlib
import os


def file_stamp(path) -> tuple:
    """``(real path, modification time in ns, size)`` of ``path``; ``(path, None)`` when it cannot be read.

    Two equal stamps mean the file has not been replaced or rewritten in between (to the
    file system's time resolution), so what was parsed from it can be reused.
    """
    try:
        st = os.stat(path)
    except OSError:
        return (str(path), None)
    return (os.path.realpath(path), st.st_mtime_ns, st.st_size)


def file_sha256(path) -> str:
    """Hex sha256 of the file's bytes, read in 1 MiB chunks; ``OSError`` when it cannot be read."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()
