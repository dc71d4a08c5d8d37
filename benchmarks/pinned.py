"""Run code against the package as it was at a pinned commit, beside this checkout.

A benchmark that times the old code path checks that commit out in a git worktree
named by its hash (``git worktree add --detach``, kept under the system's temporary
directory and reused), and runs a snippet in a fresh interpreter with that
worktree first on ``sys.path``; the new path runs the same snippet against this
checkout. Both print one JSON line, which :func:`run` returns. No copy of old code
lives in the repository.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def worktree(commit: str) -> Path:
    """A checkout of `commit` (a hash or ref), made once and reused."""
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", commit],
                         check=True, capture_output=True, text=True).stdout.strip()  # fmt: skip
    path = Path(tempfile.gettempdir()) / f"epply-pde-{sha[:12]}"
    if not (path / "epply_pde").is_dir():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach",
                        "--force", str(path), sha], check=True,
                       capture_output=True)  # fmt: skip
    return path


def run(code: str, tree: Path | None = None, timeout: float = 3600) -> dict:
    """The JSON line `code` prints, run in a fresh interpreter against `tree` (a
    worktree from :func:`worktree`; None: this checkout). BLAS is held to one
    thread, so CPU seconds are the fit's own."""
    env = {**os.environ, "PYTHONPATH": str(tree or ROOT), "OPENBLAS_NUM_THREADS": "1",
           "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}  # fmt: skip
    out = subprocess.run([sys.executable, "-c", code], capture_output=True,
                         text=True, env=env, timeout=timeout, cwd=str(tree or ROOT))  # fmt: skip
    if out.returncode != 0:
        raise RuntimeError(out.stderr.strip().splitlines()[-1] if out.stderr else "?")
    return json.loads(out.stdout.strip().splitlines()[-1])
