"""``arlayout edit``: rearrange a furnished photo in the browser, the solver and the piles following.

- :mod:`pipeline.edit.session`: the editing state of a run's folder (edits, undo, previews, saving);
- :mod:`pipeline.edit.resolve`: the re-solve after a drop (the dropped piece pinned, piles carried);
- :mod:`pipeline.edit.app`: the Starlette app and its guards (token, ``Host``, ``Origin``, body limits);
- :mod:`pipeline.edit.server`: the token, the socket and uvicorn;
- ``static/``: the page (HTML, CSS and plain JavaScript, no build step, nothing fetched from elsewhere).

Starlette and uvicorn are the optional extra ``arlayout[edit]``; they are
imported only when the server starts.
"""

from pipeline.edit.resolve import EditRefused
from pipeline.edit.session import EditSession

__all__ = ["EditSession", "EditRefused"]
