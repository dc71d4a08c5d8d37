"""The docs run (issue 22): every shell command and Python block of README.md
and docs/**/*.md runs as written, in a copy of the project with the project's
environment first on PATH; the sample outputs a page prints are what the
command beside them prints; every file a page names exists; every ``--help``
states its defaults.

How a page marks what is slow or not run, and how a printed output is compared,
is in ``docs_blocks.py``. The Python blocks of one page run in order in one
interpreter (later blocks use the names of earlier ones).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from docs_blocks import (
    ROOT,
    RUN,
    SHELL,
    commands,
    doc_pages,
    line_matches,
    matches,
    parse_blocks,
    rel,
)

PAGES = doc_pages()
BLOCKS = {page: parse_blocks(page) for page in PAGES}
#: inputs that pages name as placeholders (flow.csv, sweep.csv, ...), shipped
INPUTS = ROOT / "tests" / "data" / "docs"
BIN = Path(sys.executable).parent
SKIP = {".git", ".venv", "__pycache__", ".pytest_cache", ".hypothesis", ".ruff_cache"}
TIMEOUT = 3600
#: placeholder names the pages use, and the shipped file each stands for
PLACEHOLDERS = {
    "export.txt": "tests/data/trios_multi_technique.txt",  # an instrument export
    "data.csv": "tests/data/docs/flow.csv",  # a flow curve
    "foam.tsv": "examples/data/shaving_foam_relaxation.tsv",  # a relaxation
    "g_t.csv": "tests/data/real/laponite_relaxation_tw1200.csv",  # G(t)
    "probe.toml": "tests/data/docs/my_scene.toml",  # a scene whose protocol is a probe
}
#: pages whose every block is slow unless it says otherwise (each fit takes from
#: tens of seconds to minutes on 2 cores)
SLOW_PAGES = {"docs/fitting.md"}


def _shell_params():
    out = []
    for page in PAGES:
        for block in BLOCKS[page]:
            if block.language not in SHELL:
                continue
            for cmd in commands(block):
                slow, norun = block.marks(cmd.text)
                slow |= rel(page) in SLOW_PAGES
                first = cmd.text.splitlines()[0][:60]
                marks = [pytest.mark.slow] if slow else []
                if norun:
                    marks = [pytest.mark.skip(reason=f"norun: {norun}")]
                out.append(
                    pytest.param(cmd, id=f"{rel(page)}:{cmd.line} {first}", marks=marks)
                )
    return out


def _python_params():
    """One item per page with Python blocks: its fast blocks; and, if any block
    is slow, a slow item running all of them."""
    out = []
    for page in PAGES:
        runnable = [
            b for b in BLOCKS[page] if b.language == "python" and b.marks()[1] is None
        ]
        fast = [b for b in runnable if not b.marks()[0]]
        if rel(page) in SLOW_PAGES:
            fast = []
        if fast:
            out.append(pytest.param(fast, id=rel(page)))
        if len(fast) < len(runnable):
            out.append(
                pytest.param(runnable, id=f"{rel(page)} all", marks=pytest.mark.slow)
            )
    return out


def project_copy(tmp_path: Path, source: bool = False) -> Path:
    """A copy of the project with the shipped placeholder inputs at its root:
    pages run from the repository root. Without ``source`` the package itself
    is left out, so that Python imports the installed one (with its compiled
    cache), as a user's would."""
    work = tmp_path / "project"
    skip = SKIP if source else SKIP | {"epply_pde"}

    def ignore(folder, names):
        return [n for n in names if n in skip or n.endswith(".egg-info")]

    shutil.copytree(ROOT, work, ignore=ignore)
    for f in INPUTS.iterdir():
        if f.suffix != ".py" and f.name != "README.md":
            shutil.copy(f, work / f.name)
    for name, source in PLACEHOLDERS.items():
        shutil.copy(ROOT / source, work / name)
    return work


def environment(work: Path, make_venv: bool) -> dict[str, str]:
    """The project's environment first on PATH; unless the command makes its own
    venv, ``.venv/bin`` in the copy holds wrappers for python and epply (not
    pip: nothing may install into the project's environment)."""
    if not make_venv:
        wrappers = work / ".venv" / "bin"
        wrappers.mkdir(parents=True)
        for name in ("python", "python3", "epply"):
            w = wrappers / name
            w.write_text(f'#!/bin/sh\nexec "{BIN / name}" "$@"\n')
            w.chmod(0o755)
    env = dict(os.environ, MPLBACKEND="Agg", COLUMNS="100")
    env["PATH"] = os.pathsep.join([str(BIN), env.get("PATH", "")])
    env.pop("PYTHONPATH", None)
    return env


def normalise(text: str, work: Path) -> list[str]:
    """Output lines with the copy's own path written as the repository root."""
    return text.replace(str(work) + "/", "").replace(str(work), ".").splitlines()


@pytest.mark.parametrize("cmd", _shell_params())
def test_shell_command_runs_as_written(cmd, tmp_path):
    """Each command of a bash/console block exits 0 from the repository root;
    where the page prints its output, the output says that."""
    make_venv = "-m venv" in cmd.text
    if "pip install" in cmd.text and not make_venv:
        pytest.fail(f"{cmd.block.where}: would install into the project's environment")
    work = project_copy(tmp_path, source=make_venv)
    proc = subprocess.run(
        ["bash", "-e", "-o", "pipefail", "-c", cmd.text],
        cwd=work,
        env=environment(work, make_venv),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=TIMEOUT,
    )
    where = f"{rel(cmd.block.page)}:{cmd.line}"
    assert proc.returncode == 0, (
        f"{where}: exit {proc.returncode}\n{proc.stdout[-3000:]}"
    )
    if cmd.shown:
        why = matches(cmd.shown, normalise(proc.stdout, work))
        tail = proc.stdout[-3000:]
        assert why is None, f"{where}: the page shows other output:\n{why}\n{tail}"


DRIVER = textwrap.dedent(
    """
    import json, sys
    namespace = {"__name__": "__main__"}
    for where, line, code in json.load(open(sys.argv[1])):
        print("\\0block " + where, flush=True)
        exec(compile("\\n" * (line - 1) + code, where.split(":")[0], "exec"), namespace)
    print("\\0block end", flush=True)
    """
)


@pytest.mark.parametrize("blocks", _python_params())
def test_python_blocks_run_in_order(blocks, tmp_path):
    """A page's Python blocks run in order in one interpreter, from the
    repository root; a block followed by a text block prints that."""
    work = project_copy(tmp_path)
    script = tmp_path / "blocks.json"
    script.write_text(json.dumps([(b.where, b.line, b.text) for b in blocks]))
    proc = subprocess.run(
        [sys.executable, "-c", DRIVER, str(script)],
        cwd=work,
        env=environment(work, False),
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )
    assert proc.returncode == 0, proc.stderr[-4000:]
    parts = proc.stdout.split("\0block ")[1:]
    printed = dict((*part.split("\n", 1), "")[:2] for part in parts)
    for b in blocks:
        if b.output is not None:
            why = matches(
                b.output.text.rstrip("\n").splitlines(),
                normalise(printed[b.where], work),
            )
            assert why is None, (
                f"{b.where}: the page's output is not what it prints:\n{why}"
            )


# ------------------------------------------------------------ the pages' form


def test_every_block_names_its_language():
    """An untagged block could hide a command that never runs."""
    bare = [b.where for page in PAGES for b in BLOCKS[page] if not b.language]
    assert not bare, f"fenced blocks without a language: {bare}"


def test_annotations_are_meant():
    """A norun says why, and an annotation's command prefixes name commands of
    its block (a renamed command must not slip out of the run unnoticed)."""
    for page in PAGES:
        for b in BLOCKS[page]:
            for a in b.annotations:
                assert b.language in RUN, f"{b.where}: {a.kind} on a {b.language} block"
                if a.kind == "norun":
                    assert a.reason.strip(), f"{b.where}: norun without a reason"
                texts = [c.text for c in commands(b)] if b.language in SHELL else []
                for prefix in a.prefixes:
                    assert any(t.startswith(prefix) for t in texts), (b.where, prefix)


def test_output_matcher_catches_a_changed_number():
    """The comparison fails a changed digit, word or missing line, and allows
    `...`, round-off zeros and one unit of the last printed digit."""
    assert (
        line_matches("stress 12.8027 Pa in ... s", "stress 12.8028 Pa in 0.31 s")
        is None
    )
    assert line_matches("stress 12.8027 Pa", "stress 12.8047 Pa") is not None
    assert line_matches("stress 12.8027 Pa", "strain 12.8027 Pa") is not None
    assert line_matches("at 2.2e+05 s, 8.7e-15", "at 2.2e5 s, -3.1e-16") is None
    assert matches(["a 1", "...", "c 3"], ["a 1", "b 2", "b 2", "c 3"]) is None
    assert matches(["a 1", "c 3"], ["a 1", "b 2", "c 3"]) is not None
    assert matches(["a 1"], ["a 1", "b"]) is not None


# ----------------------------------------------------- every named file exists

_ROOTS = ("tests", "benchmarks", "examples", "epply_pde", "docs", "validation", ".ci")
_PATH = re.compile(
    r"(?<![\w/.-])((?:" + "|".join(re.escape(r) for r in _ROOTS) + r")/[\w./-]*\w/?)"
)
_LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
_PACKAGE_FILE = re.compile(r"`((?:\w+/)+\w+\.py)`")


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading."""
    text = re.sub(r"[`*_]", "", heading.strip().lower())
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def _anchors(page: Path) -> set[str]:
    heads = re.findall(r"^#+\s+(.*)$", page.read_text(), re.M)
    return {_slug(h) for h in heads}


def named_files(page: Path) -> list[tuple[str, Path, str]]:
    """(as written, where it must be, anchor or "") for every path and link."""
    text = page.read_text()
    out = []
    for m in _PATH.finditer(text):
        if "<" not in m.group(1):
            out.append((m.group(1), ROOT / m.group(1), ""))
    for m in _LINK.finditer(text):
        target = m.group(1)
        if re.match(r"[a-z]+:", target):
            continue
        path, _, anchor = target.partition("#")
        out.append((target, (page.parent / path) if path else page, anchor))
    if page.name == "architecture.md":  # the code map names modules in the package
        for m in _PACKAGE_FILE.finditer(text):
            if not m.group(1).startswith(_ROOTS):
                out.append((m.group(1), ROOT / "epply_pde" / m.group(1), ""))
    return out


@pytest.mark.parametrize("page", PAGES, ids=rel)
def test_every_file_a_page_names_exists(page):
    """tests/..., benchmarks/..., examples/..., epply_pde/..., docs/... paths and
    relative links (with their #anchors) point at what exists."""
    missing = []
    for written, path, anchor in named_files(page):
        if not path.exists():
            missing.append(written)
        elif anchor and path.suffix == ".md" and anchor not in _anchors(path):
            missing.append(f"{written} (no such heading)")
    assert not missing, f"{rel(page)} names what does not exist: {missing}"


def test_the_path_scan_finds_paths():
    """The scan sees paths in prose, code and links (so an empty scan is not a
    pass)."""
    found = {w for page in PAGES for w, _, _ in named_files(page)}
    for want in (
        "tests/test_long_steps.py",
        "benchmarks/plugin_speed.py",
        "plugins.md",
    ):
        assert want in found


# ------------------------------------------------- every --help, its defaults


def _parsers():
    import argparse

    from epply_pde.cli import build_parser

    todo = [("epply", build_parser())]
    while todo:
        name, p = todo.pop(0)
        yield name, p
        for action in p._actions:
            if isinstance(action, argparse._SubParsersAction):
                todo += [(f"{name} {n}", sub) for n, sub in action.choices.items()]


def test_every_help_states_its_defaults(capsys):
    """`epply ... --help` of every command and subcommand prints "(default: X)"
    for each option that has a default (not an off flag, not 'not given')."""
    from epply_pde.cli import main

    gaps, seen = [], 0
    for name, p in _parsers():
        with pytest.raises(SystemExit) as stop:
            main([*name.split()[1:], "--help"])
        assert stop.value.code == 0, name
        entries = re.split(r"\n(?=\s{2,}-)", capsys.readouterr().out)
        for action in p._actions:
            d = action.default
            if (
                action.dest == "accuracy"
                and d is None
                and "--preset" not in action.option_strings
            ):
                if (
                    "(default" not in action.help
                ):  # None: the level comes from elsewhere
                    gaps.append(f"{name} --accuracy (no level stated)")
            if action.option_strings and action.help is None:
                gaps.append(f"{name} {action.option_strings[0]} (no help text)")
            if not action.option_strings or d in (None, False, [], "==SUPPRESS=="):
                continue
            seen += 1
            flag = action.option_strings[0]
            entry = [e for e in entries if re.match(rf"\s*{re.escape(flag)}\b", e)]
            if len(entry) != 1 or "(default" not in " ".join(entry[0].split()):
                gaps.append(f"{name} {flag}")
    assert seen > 50 and not gaps, f"--help without the default: {gaps}"


def test_the_help_states_the_wells_own_defaults(capsys):
    """`--nu`, `--eps`, `--tau`, `--width` left out take the well's defaults:
    the help's "default: the well's, X" is the built-in well's field default."""
    import dataclasses

    from epply_pde.cli import main
    from epply_pde.wells import get_well

    with pytest.raises(SystemExit):
        main(["rsp", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    wells = {
        "nu": "power_law",
        "eps": "power_law",
        "tau": "top_hat",
        "width": "smoothed",
    }
    for name, well in wells.items():
        stated = re.search(
            rf"--{name} \S+ [^(]*\([^)]*default: the well's, ([^)]+)\)", text
        )
        assert stated, name
        (field,) = [f for f in dataclasses.fields(get_well(well)) if f.name == name]
        assert float(stated.group(1)) == field.default, (name, well)


def test_every_scene_a_page_shows_loads():
    """A TOML block with a [material] and a [protocol] is a whole scene: it loads
    (every key checked)."""
    from epply_pde.scenes import load_scene

    scenes = [
        b
        for page in PAGES
        for b in BLOCKS[page]
        if b.language == "toml" and "[material]" in b.text and "[protocol]" in b.text
    ]
    assert scenes
    for b in scenes:
        load_scene(b.text)


def test_a_page_is_read_as_written(tmp_path):
    """Annotations, console commands with their outputs, continuations and a
    text block after a command are read as docs_blocks.py says."""
    page = tmp_path / "p.md"
    page.write_text(
        "<!-- slow `epply fit` -->\n<!-- norun `epply explore`: a server -->\n"
        "```bash\nepply materials  # list\n# a comment\nepply fit a \\\n    --b\n"
        "epply explore\n```\n\n```text\nshown\n```\n\n"
        "```console\n$ epply inspect f\nline 1\n...\n$ epply run x\n```\n"
    )
    bash, text, console = parse_blocks(page)
    assert bash.output is text and console.output is None
    cmds = commands(bash)
    assert [c.text for c in cmds] == [
        "epply materials  # list",
        "epply fit a \\\n    --b",
        "epply explore",
    ]
    assert [bash.marks(c.text) for c in cmds] == [
        (False, None),
        (True, None),
        (False, "a server"),
    ]
    assert cmds[-1].shown == ["shown"] and cmds[0].shown is None
    inspect, run = commands(console)
    assert inspect.shown == ["line 1", "..."] and run.shown is None
