"""The networks installed into the user's model folder, for the command line (``arlayout models``).

``cli.py`` imports only :mod:`pipeline`; the work is done by :mod:`models.installed`.
"""

from __future__ import annotations

from models.installed import KNOWN_MODELS, find_installed, install_model, list_installed, models_dir

__all__ = ["KNOWN_MODELS", "find_installed", "install_model", "list_installed", "models_dir"]
