"""A web explorer of the residual stress probe: ``epply explore``.

:mod:`.compute` is the explorer's one door into the package (plain Python, no web
library); :mod:`.app` is the page, built with Panel on Bokeh (the optional extra
``pip install "epply-pde[explore]"``), imported only when the page is served.
"""

from __future__ import annotations

from typing import Any

__all__ = ["serve"]


def serve(port: int = 5006, *, open_browser: bool = True, **kwargs: Any) -> None:
    """Serve the explorer on 127.0.0.1:`port` until interrupted (see
    :func:`.app.serve`)."""
    from .app import serve as _serve

    return _serve(port, open_browser=open_browser, **kwargs)
