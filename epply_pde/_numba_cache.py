"""Where numba caches the package's compiled kernels, read-only installs included.

numba (``cache=True``) writes next to the sources (``__pycache__``), and where
those are not writable, as in a system or read-only install, into the user's
cache folder (``$XDG_CACHE_HOME/numba``, else ``~/.cache/numba``). When neither is
writable, and ``NUMBA_CACHE_DIR`` is not set, it would refuse to import the
kernels at all; :func:`configure` then points it at a per-user folder in the
temporary directory, silently. A ``NUMBA_CACHE_DIR`` you set is always used.
It runs on ``import epply_pde`` (before any kernel is defined) and imports
nothing heavy.
"""

from __future__ import annotations

import os
import sys

PACKAGE = os.path.dirname(os.path.abspath(__file__))


def _writable(folder: str) -> bool:
    """Whether numba could cache into `folder` (it makes it and writes there;
    os.access sees a read-only file system and permissions, at no cost)."""
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError:
        return False
    return os.access(folder, os.W_OK | os.X_OK)


def _user_cache() -> str:
    """numba's user-wide cache folder on this platform (appdirs' rule)."""
    home = os.path.expanduser("~")
    if sys.platform == "win32":
        base = os.environ.get("LOCALAPPDATA") or os.path.join(home, "AppData", "Local")
        return os.path.join(base, "numba", "Cache")
    if sys.platform == "darwin":
        return os.path.join(home, "Library", "Caches", "numba")
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(home, ".cache")
    return os.path.join(base, "numba")


def configure() -> str | None:
    """Give numba a writable cache folder if it has none; return the folder set
    (None: numba's own choice stands)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return None
    if _writable(os.path.join(PACKAGE, "__pycache__")) or _writable(_user_cache()):
        return None
    import tempfile

    user = os.getuid() if hasattr(os, "getuid") else "user"
    folder = os.path.join(tempfile.gettempdir(), f"epply_pde-numba-{user}")
    if _writable(folder):
        os.environ["NUMBA_CACHE_DIR"] = folder
        config = sys.modules.get("numba.core.config")
        if config is not None:  # numba read the environment already
            vars(config)["CACHE_DIR"] = folder
        return folder
    return None
