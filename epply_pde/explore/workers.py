"""The explorer's worker processes: where the package computes, off the server.

Three lanes, one worker process each, shared by the browser sessions of one
server: "reading" (the reading of every step, which every change needs first),
"views" (the flow curve, P(l) and the kymograph, then the residuals against
data) and "data" (reading a dropped file, whose cost grows with the file). The
server's event loop only moves widgets and arrays, so every page answers while
the package computes, the GIL included.

The workers keep no results: a session hands its own caches to the job that
uses them (:mod:`.state`). The pools are started on first use from a fork server
that has imported the package once (no fork of the threaded web server), and
end with the server.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor

__all__ = ["LANES", "reset_all", "reset_worker", "warm_up", "worker"]

#: every lane; "reading" and "views" run each change, "data" each dropped file
LANES = ("reading", "views", "data")
_POOLS: dict[str, ProcessPoolExecutor] = {}
_POOLS_LOCK = threading.Lock()


def _worker_init(server_pid: int) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C stops the server only
    parent = os.getppid()  # the fork server

    def orphaned():  # however the server ends, its workers end with it
        while os.getppid() == parent:
            try:
                os.kill(server_pid, 0)
            except OSError:
                break
            time.sleep(1.0)
        os._exit(0)

    threading.Thread(target=orphaned, daemon=True).start()


def worker(lane: str) -> ProcessPoolExecutor:
    """The worker process of `lane` (one of :data:`LANES`), started on first use."""
    if lane not in LANES:
        raise ValueError(f"unknown lane {lane!r}; the lanes are {', '.join(LANES)}")
    with _POOLS_LOCK:
        if lane not in _POOLS:
            ctx = multiprocessing.get_context("forkserver")
            ctx.set_forkserver_preload(["epply_pde.explore.compute"])
            _POOLS[lane] = ProcessPoolExecutor(
                max_workers=1,
                mp_context=ctx,
                initializer=_worker_init,
                initargs=(os.getpid(),),
            )
        return _POOLS[lane]


def reset_worker(lane: str) -> None:
    """Drop a lane's pool (a broken or crashed one): the next job starts anew."""
    with _POOLS_LOCK:
        pool = _POOLS.pop(lane, None)
    if pool is not None:
        pool.shutdown(wait=False, cancel_futures=True)


def reset_all() -> None:
    """Drop every pool (the server stops)."""
    for lane in list(_POOLS):
        reset_worker(lane)


def warm_up() -> None:
    """Start the workers and compile what the default page computes."""
    from . import compute as C

    s = C.default_settings()
    worker("reading").submit(C.reading, s)
    for fn in (C.flow, C.states):
        worker("views").submit(fn, s)
    worker("data").submit(os.getpid)  # started, with the package imported
