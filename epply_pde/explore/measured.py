"""Measured data dropped on the page, read by the package's readers, and the CSV
the page offers for download; no web library, no model."""

from __future__ import annotations

import csv
import dataclasses
import io
import os
import re
import tempfile
from collections.abc import Iterable, Mapping

import numpy as np

from .errors import ExploreError
from .format import num

#: the largest file the page reads (bytes, as the browser counts a "MB"): a
#: rheometer's export of a few curves is well under 1 MB; 20 MB is ~1e6 rows
MAX_BYTES = 20_000_000
#: the points of a measured curve the page compares and draws; a longer curve
#: keeps this many, evenly spaced in log x (what a log axis shows)
MAX_POINTS = 5000


def size_text(nbytes: int) -> str:
    """A file size in MB at its significant digits ("20 MB")."""
    return f"{num(nbytes / 1e6, 3)} MB"


def check_size(filename: str, nbytes: int) -> None:
    """Refuse a file above :data:`MAX_BYTES` in one line, before reading it."""
    if nbytes > MAX_BYTES:
        msg = (
            f"{os.path.basename(filename)} is {size_text(nbytes)}, above the "
            f"explorer's limit of {size_text(MAX_BYTES)}: drop a shorter export "
            "(one curve, fewer rows), or fit it with `epply fit`"
        )
        raise ExploreError(msg, None)


def thinned(x: np.ndarray, most: int = MAX_POINTS) -> np.ndarray | None:
    """The indices (in the data's order) of at most `most` points evenly spaced
    in log x (linearly in x where some x <= 0); None if all are kept."""
    n = len(x)
    if n <= most:
        return None
    order = np.argsort(x, kind="stable")
    xs = x[order]
    if xs[0] > 0:
        targets = np.geomspace(xs[0], xs[-1], most)
        pick = np.unique(np.searchsorted(xs, targets).clip(0, n - 1))
    else:
        pick = np.unique(np.linspace(0, n - 1, most).round().astype(int))
    return np.sort(order[pick])


@dataclasses.dataclass(frozen=True)
class Measured:
    """A measured curve read by the package's readers, in SI units.

    Attributes:
        kind: "reading" (time [s], stress or G(t) [Pa]) or "flow" (rate [1/s],
            stress [Pa])
        x, y: the data
        quantity: for a reading, "stress" or "modulus"
        name: the file name and the curve
        note: what the reader assumed (units), for the page
    """

    kind: str
    x: np.ndarray
    y: np.ndarray
    quantity: str
    name: str
    note: str


def _page_message(message: str, path: str, filename: str) -> str:
    """A reader's message as the page says it: the file by its dropped name, and
    the fix a page can take (it has no column flags: rename the column)."""
    message = message.replace(path, os.path.basename(filename))
    return re.sub(
        r"name it with --[\w-]+ NAME", "rename that column in the file", message
    )


def read_measured(filename: str, content: bytes, kind: str) -> Measured:
    """Read a dropped file with :func:`epply_pde.datafiles.read_relaxation`
    (kind "reading") or :func:`~epply_pde.datafiles.read_flow_curve` ("flow").
    A file with several curves gives its first; the package's message otherwise.
    A file above :data:`MAX_BYTES` is refused before it is read; a curve of more
    than :data:`MAX_POINTS` points keeps that many (:func:`thinned`), and says so.
    """
    from ..datafiles import DataFileError, curves, read_flow_curve, read_relaxation

    check_size(filename, len(content))
    suffix = os.path.splitext(filename)[1] or ".csv"
    field = f"data_{kind}"
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, os.path.basename(filename) or f"data{suffix}")
        with open(path, "wb") as fh:
            fh.write(content)
        try:
            which = "relaxation" if kind == "reading" else "flow_curve"
            found = curves(path, which)
            sample = found[0] if len(found) > 1 else None
            if kind == "reading":
                d = read_relaxation(path, sample=sample)
                x, y, q = d.times, d.values, d.kind
            else:
                d = read_flow_curve(path, sample=sample)
                x, y, q = d.rates, d.stress, "stress"
        except (DataFileError, ValueError) as err:
            raise ExploreError(_page_message(str(err), path, filename), field) from None
    label = os.path.basename(filename) + (f" [{d.sample}]" if d.sample else "")
    note = ""
    if len(found) > 1:
        more = ", ..." if len(found) > 4 else ""
        note = f"the first of {len(found)} curves ({', '.join(found[:4])}{more})"
    if d.assumed_units:
        note += (
            "; " if note else ""
        ) + f"no unit given for {', '.join(d.assumed_units)}: SI assumed"
    x, y = np.asarray(x, float), np.asarray(y, float)
    keep = thinned(x)
    if keep is not None:
        note += ("; " if note else "") + (
            f"{len(keep)} of its {len(x)} points kept, evenly spaced in log "
            + ("time" if kind == "reading" else "rate")
        )
        x, y = x[keep], y[keep]
    return Measured(kind, x, y, q, label, note)


def csv_text(columns: Mapping[str, object], comments: Iterable[str] = ()) -> str:
    """A CSV of equal-length columns, every digit of each number."""
    buf = io.StringIO()
    for c in comments:
        buf.write(f"# {c}\n")
    w = csv.writer(buf, lineterminator="\n")
    names = list(columns)
    w.writerow(names)
    cols = [np.asarray(columns[n]).ravel() for n in names]
    for row in zip(*cols):
        w.writerow(
            [repr(float(v)) if isinstance(v, float | np.floating) else v for v in row]
        )
    return buf.getvalue()


__all__ = [
    "MAX_BYTES",
    "MAX_POINTS",
    "Measured",
    "check_size",
    "csv_text",
    "read_measured",
    "size_text",
    "thinned",
]
