"""The code blocks of the docs, as the docs test runs them (tests/test_docs.py).

A fenced block names its language: ``bash``/``sh``/``shell`` (every line a
command, ``\\`` continues a line), ``console`` (``$ `` lines are commands, the
lines after one its printed output), ``python``; ``text`` right after a command or
Python block (only blank lines between) is the output that block prints (of its
last command). Other languages (``toml``, ``text``) are not run.

Annotations are HTML comments on the lines before a block (invisible on the
rendered page):

* ``<!-- slow -->``: run only with ``-m slow`` (each costs more than a few
  seconds); ``<!-- slow `epply fit` `epply sweep` -->``: only the commands of the
  block that start so;
* ``<!-- norun: REASON -->``: not run, for the reason given (a server, a cluster,
  the whole suite); ``<!-- norun `epply explore`: REASON -->`` for some commands.

In a printed output, ``...`` alone on a line stands for any lines, and within a
line for any text (wall times, paths); every other number must agree with the
printed one to one unit of its last printed digit.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHELL = {"bash", "sh", "shell", "console"}
RUN = SHELL | {"python"}
OUTPUT = "text"

_FENCE = re.compile(r"^(\s*)```(\S*)\s*$")
_ANNOTATION = re.compile(
    r"<!--\s*(slow|norun)((?:\s*`[^`]+`)*)\s*(?::\s*(.*?))?\s*-->", re.S
)
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def doc_pages() -> list[Path]:
    """README.md and every page under docs/, in a stable order."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def rel(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


@dataclasses.dataclass
class Annotation:
    """One ``<!-- slow|norun ... -->`` comment: for the commands starting with
    one of ``prefixes`` (all, if empty)."""

    kind: str
    prefixes: tuple[str, ...]
    reason: str

    def applies(self, command: str) -> bool:
        return not self.prefixes or command.startswith(self.prefixes)


@dataclasses.dataclass
class Block:
    """A fenced block: its page, the line of its first code line, language,
    text, the annotations before it and the output block after it."""

    page: Path
    line: int
    language: str
    text: str
    annotations: list[Annotation]
    output: Block | None = None

    def marks(self, command: str = "") -> tuple[bool, str | None]:
        """(slow, the reason not to run it or None) for one command (or the
        whole block, for Python)."""
        slow, norun = False, None
        for a in self.annotations:
            if a.applies(command):
                slow |= a.kind == "slow"
                norun = a.reason if a.kind == "norun" else norun
        return slow, norun

    @property
    def where(self) -> str:
        return f"{rel(self.page)}:{self.line}"


def parse_blocks(page: Path) -> list[Block]:
    """Every fenced block of a page, with its annotations; a ``text`` block right
    after a runnable one becomes its ``output``."""
    lines = page.read_text().splitlines()
    blocks: list[Block] = []
    i, last_end = 0, -10
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        start, indent, language = i, len(m.group(1)), m.group(2)
        i += 1
        body = []
        while i < len(lines) and lines[i].strip() != "```":
            body.append(lines[i][indent:] if lines[i][:indent].isspace() else lines[i])
            i += 1
        before = _comments_before(lines, start)
        block = Block(page, start + 2, language, "\n".join(body) + "\n", before)
        gap_only_blank = all(not s.strip() for s in lines[last_end + 1 : start])
        if (
            language == OUTPUT
            and blocks
            and blocks[-1].language in RUN
            and gap_only_blank
        ):
            blocks[-1].output = block
        blocks.append(block)
        last_end = i
        i += 1
    return blocks


def _comments_before(lines: list[str], start: int) -> list[Annotation]:
    """The annotation comments directly above line ``start`` (blank lines and
    other comments may lie between)."""
    text = []
    j = start - 1
    while j >= 0 and (not lines[j].strip() or lines[j].strip().endswith("-->")):
        if lines[j].strip():
            k = j
            while k > 0 and "<!--" not in lines[k]:
                k -= 1
            text.insert(0, " ".join(s.strip() for s in lines[k : j + 1]))
            j = k
        j -= 1
    out = []
    for comment in text:
        for kind, prefixes, reason in _ANNOTATION.findall(comment):
            out.append(
                Annotation(kind, tuple(re.findall(r"`([^`]+)`", prefixes)), reason)
            )
    return out


@dataclasses.dataclass
class Command:
    """One shell command of a block, with the output the doc prints for it."""

    block: Block
    line: int
    text: str
    shown: list[str] | None


def commands(block: Block) -> list[Command]:
    """The commands of a shell block (continuations joined), each with the
    output lines a console block shows after it, or the block's text output for
    its last command."""
    out: list[Command] = []
    console = block.language == "console"
    pending = None
    for n, raw in enumerate(block.text.splitlines()):
        line_no = block.line + n
        if pending is not None:
            pending.text += "\n" + raw
            if not raw.rstrip().endswith("\\"):
                pending = None
            continue
        if console and not raw.startswith("$ "):
            if out and raw.strip():
                out[-1].shown = (out[-1].shown or []) + [raw.rstrip()]
            continue
        code = raw[2:] if console else raw
        if not code.strip() or code.lstrip().startswith("#"):
            continue
        out.append(Command(block, line_no, code, None))
        if code.rstrip().endswith("\\"):
            pending = out[-1]
    if block.output is not None and out:
        out[-1].shown = block.output.text.rstrip("\n").splitlines()
    return out


def matches(shown: list[str], actual: list[str]) -> str | None:
    """None if the printed lines ``shown`` are what ``actual`` says (module
    docstring), else the first line that disagrees, with why."""
    return _match(shown, 0, [a.rstrip() for a in actual], 0)


def _match(shown, i, actual, j) -> str | None:
    while i < len(shown):
        if shown[i].strip() == "...":
            if i + 1 == len(shown):
                return None
            first = None
            for k in range(j, len(actual) + 1):
                why = _match(shown, i + 1, actual, k)
                if why is None:
                    return None
                first = first or why
            return first
        if j >= len(actual):
            return f"shown line {shown[i]!r}: the output ended"
        why = line_matches(shown[i], actual[j])
        if why:
            return f"shown {shown[i]!r}\n  printed {actual[j]!r}: {why}"
        i, j = i + 1, j + 1
    return None if j == len(actual) else f"printed more: {actual[j]!r}"


def line_matches(shown: str, actual: str) -> str | None:
    """None if one shown line agrees with one printed line, else why not."""
    parts = re.split(r"(\.\.\.|" + _NUMBER.pattern + ")", shown.rstrip())
    pattern, numbers = "", []
    for k, part in enumerate(parts):
        if k % 2 == 0:
            pattern += re.escape(part)
        elif part == "...":
            pattern += ".*?"
        else:
            pattern += f"({_NUMBER.pattern})"
            numbers.append(part)
    m = re.fullmatch(pattern, actual.rstrip())
    if not m:
        return "the words differ"
    for want, got in zip(numbers, m.groups(), strict=True):
        if not number_agrees(want, got):
            return f"{got} is not {want}"
    return None


def number_agrees(shown: str, printed: str) -> bool:
    """The printed number agrees with the shown one to one unit of the shown
    number's last digit; numbers below 1e-12 are round-off zeros."""
    a, b = float(shown), float(printed)
    if abs(a) < 1e-12 and abs(b) < 1e-12:
        return True
    mantissa, _, exponent = shown.lower().lstrip("+-").partition("e")
    decimals = len(mantissa.partition(".")[2])
    unit = 10.0 ** (int(exponent or 0) - decimals)
    return math.isclose(a, b, rel_tol=0, abs_tol=unit * 1.0000001)
