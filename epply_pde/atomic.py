"""Atomic output files: a result is written completely or not at all.

Every writer goes to a temporary file in the target folder and is renamed over the
target only when complete, so an interrupted or failed run never leaves a
half-written file and never destroys an earlier result.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import io
import os
import shutil
import tempfile
from pathlib import Path

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Iterable, Sequence

    from matplotlib.figure import Figure


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


class OutputExistsError(FileExistsError):
    """The output exists and overwriting was not allowed."""


def check_writable(
    path: str | os.PathLike[str], *, force: bool = True, probe: bool = False
) -> Path:
    """Return `path` as a Path after checking that it may be written.

    Args:
        path: the output file
        force: whether an existing file may be replaced
        probe: also create (and remove) a temporary file beside it, so that a
            folder that cannot be written (read-only, no permission, a full or
            read-only file system) is found now, not after the work

    Raises:
        OutputExistsError: if it exists and `force` is false
        IsADirectoryError, NotADirectoryError: if it is a folder, or its folder
            is a file
        PermissionError: (probe) if its folder cannot be written, with the fix
    """
    p = Path(path)
    if p.exists() and not force:
        msg = f"{p} exists; pass --force (force=True) to overwrite it"
        raise OutputExistsError(msg)
    if p.is_dir():
        msg = f"{p} is a folder; give a file name"
        raise IsADirectoryError(msg)
    parent = p.parent if str(p.parent) else Path(".")
    if parent.exists() and not parent.is_dir():
        msg = f"{parent} is not a folder"
        raise NotADirectoryError(msg)
    if probe:
        check_folder_writable(parent)
    elif not parent.exists():
        parent.mkdir(parents=True, exist_ok=True)
    return p


def check_folder_writable(folder: str | os.PathLike[str]) -> Path:
    """Create `folder` if needed and check that a file can be written in it (a
    temporary file, removed at once).

    Raises:
        PermissionError: one line naming the folder, why, and the fix
    """
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=TEMP_PREFIX, dir=folder)
        os.close(fd)
        os.unlink(tmp)
    except OSError as err:
        why = err.strerror or type(err).__name__
        msg = (
            f"cannot write in {folder} ({why}); choose an output folder you can "
            "write, or change its permissions"
        )
        raise PermissionError(msg) from None
    return folder


def check_space(
    folder: str | os.PathLike[str], nbytes: float, what: str = "the outputs"
) -> None:
    """Refuse before the work if the file system of `folder` has less free space
    than `nbytes` (with a 10 % and 1 MB margin).

    Raises:
        DiskFullError: (an OSError, ENOSPC) one line with the sizes and the fix
    """
    here = Path(folder).absolute()
    while not here.exists() and here != here.parent:
        here = here.parent
    free = shutil.disk_usage(here).free
    need = 1.1 * float(nbytes) + 2**20
    if need > free:
        msg = (
            f"{what} need about {_size(need)}, but only {_size(free)} is free on "
            f"the file system of {folder}; free some space or write elsewhere"
        )
        raise DiskFullError(errno.ENOSPC, msg)


class DiskFullError(OSError):
    """No room for the outputs (ENOSPC): the message is one line with the fix."""

    def __str__(self) -> str:
        return str(self.strerror)


def _size(nbytes: float) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if nbytes < 1e3 or unit == "GB":
            return f"{nbytes:.3g} {unit}"
        nbytes /= 1e3
    return f"{nbytes:.3g} TB"  # pragma: no cover


FULL = (errno.ENOSPC, errno.EDQUOT)
"""The errors of a full file system (no space; quota exceeded)."""


def full_disk_error(err: OSError, path: str | os.PathLike[str]) -> OSError:
    """The one-line error of a write that found the file system full."""
    msg = (
        f"the file system is full writing {path}; the files written before are "
        "kept as they were; free some space (or write elsewhere) and run again"
    )
    return DiskFullError(err.errno, msg)


TEMP_PREFIX = ".epply-tmp-"
"""Temporary files start with this: short, so that the temporary name of a file
named near the file system's limit still fits, and easy to recognise."""


@contextlib.contextmanager
def atomic_path(
    path: str | os.PathLike[str], *, force: bool = True, suffix: str | None = None
):
    """Yield a temporary path beside `path`; rename it onto `path` on success.

    The data are flushed to disk before the rename, so a crash leaves the old file
    or the new one, never an empty or partial one; on any error (Ctrl-C included)
    the temporary file is removed.
    """
    p = check_writable(path, force=force)
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=TEMP_PREFIX, suffix=(suffix or ".tmp")[:16], dir=p.parent or "."
        )
    except OSError as err:
        if err.errno in FULL:
            raise full_disk_error(err, p) from None
        raise
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give normal modes
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.replace(tmp, p)
    except BaseException as err:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(err, OSError) and err.errno in FULL:
            raise full_disk_error(err, p) from None
        raise


def write_text(path: str | os.PathLike[str], text: str, *, force: bool = True) -> Path:
    """Write `text` to `path` atomically."""
    with atomic_path(path, force=force) as tmp:
        tmp.write_text(text)
    return Path(path)


def write_csv(
    path: str | os.PathLike[str],
    header: Sequence[str],
    rows: Iterable[Sequence[object]],
    *,
    force: bool = True,
    comments: Iterable[str] = (),
) -> Path:
    """Write a CSV (optional leading ``# comment`` lines) atomically."""
    buf = io.StringIO()
    for c in comments:
        buf.write(f"# {c}\n")
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for row in rows:
        w.writerow([f"{v:.12g}" if isinstance(v, float) else v for v in row])
    return write_text(path, buf.getvalue(), force=force)


def figure_format(path: str | os.PathLike[str], what: str = "a figure") -> str:
    """The image format of a figure file, from its suffix (none: png).

    Raises:
        ValueError: for a suffix matplotlib cannot write, naming the formats it can;
            callers check this before they compute, so no run ends in this error
    """
    from matplotlib.backend_bases import FigureCanvasBase

    p = Path(path)
    fmt = p.suffix.lstrip(".").lower() or "png"
    known = FigureCanvasBase.get_supported_filetypes()
    if fmt not in known:
        msg = (
            f"{what} {str(p)!r}: '.{fmt}' is not an image format; give a name ending "
            f"in one of {', '.join('.' + k for k in sorted(known))} (e.g. .png)"
        )
        raise ValueError(msg)
    return fmt


def save_figure(
    fig: Figure, path: str | os.PathLike[str], *, force: bool = True, dpi: int = 130
) -> Path:
    """Save a matplotlib figure atomically (format from the suffix, see
    :func:`figure_format`)."""
    p = Path(path)
    fmt = figure_format(p)
    with atomic_path(p, force=force) as tmp:
        fig.savefig(tmp, dpi=dpi, format=fmt)
    return p
