"""What a per-process cache of a file's parsed contents is keyed on."""

from __future__ import annotations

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
