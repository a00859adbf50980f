"""Every code block of README.md and docs/*.md runs, and shows the output it really prints.

Each page is read top to bottom, as a reader would follow it, in one fresh scratch folder that
stands for a checkout: a copy of the repository's ``examples/`` (so the files the text names are
there, with their project settings, and files a block writes are there for the next block of
the page) and a ``.git`` folder marking its top, so no settings file above it applies.  Nothing
else is set up for the page: no ``PYTHONPATH``, no package of ``examples/`` installed -- what a
newcomer types must work as typed (issue 24).  A fence's info string says what the block is:

``python``
    a script, run with this interpreter in the scratch folder (``python _block_N.py``).
``output``
    what the last ``python`` or ``sh`` block before it printed (compared; several output
    blocks may show parts of one output, with ``...`` for the rest).
``console``
    commands after ``$ `` (a line ending in ``\\`` continues), each followed by the output it
    prints (stdout and stderr, as a terminal shows them), compared.
``sh``, ``bash``
    commands run with ``bash -e``: each must succeed.
``bt``
    written to a file and checked with ``btc check``.
``json``, ``yaml``, ``toml``
    parsed; JSON in btc's form is read with ``btc.convert.json``, a YAML level is loaded.
``text``
    not code (a grammar sketch, a formula, a picture): not run.

The commands run through the installed ``btc`` (this interpreter's scripts folder comes first on
``PATH``, and ``.venv`` in the scratch folder is this interpreter's virtualenv).  Shown output is
compared after normalising: the scratch folder's path is removed, a duration (``0.4 s``,
``12 ms``) matches any other, trailing spaces are ignored, a line ``...`` stands for any number
of lines and ``...`` inside a line for any text.

An HTML comment on the line before a fence qualifies the block:

``<!-- file: PATH -->``
    the block is the whole of the repository file PATH (compared), and is run as that file.
``<!-- excerpt: PATH -->``
    the block's lines are lines of PATH, in order (``...`` stands for lines left out, and
    end-of-line comments may differ); a fragment is not run (PATH is), a ``bt`` excerpt is
    still checked.
``<!-- check: ARGS -->``
    extra ``btc check`` arguments for a ``bt`` block (``--vocab FILE.py:vocabulary``).
``<!-- requires: MODULE -->``
    run only where MODULE can be imported (an optional extra, e.g. ``gymnasium``); skipped with
    a warning elsewhere.
``<!-- no-run: REASON -->``
    not run, for what cannot run in a test (an interactive player, a long install); say why.
"""

from __future__ import annotations

import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
PAGES = ["README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md"))]

#: The info strings a block may have, and what happens to it (the module docstring).
LANGUAGES = {"python", "output", "console", "sh", "bash", "bt", "json", "yaml", "toml", "text"}
#: The markers a block may carry.
MARKERS = {"file", "excerpt", "check", "requires", "no-run"}
#: Seconds one block may take; the docs keep their examples small.
TIMEOUT = 300


@dataclass
class Block:
    page: str
    line: int  # of the opening fence, 1-based
    language: str
    text: str
    markers: dict[str, str] = field(default_factory=dict)

    @property
    def where(self) -> str:
        return f"{self.page}:{self.line}"


_FENCE = re.compile(r"^(\s*)```(.*)$")
_MARKER = re.compile(r"^<!--\s*([a-z-]+):\s*(.*?)\s*-->$")


def blocks(page: str) -> list[Block]:
    """The fenced code blocks of a page, with their markers."""
    lines = (ROOT / page).read_text(encoding="utf-8").split("\n")
    found: list[Block] = []
    i = 0
    while i < len(lines):
        match = _FENCE.match(lines[i])
        if match is None:
            i += 1
            continue
        indent, info = match.group(1), match.group(2).strip()
        end = i + 1
        while end < len(lines) and not lines[end].startswith(indent + "```"):
            end += 1
        body = [line[len(indent) :] for line in lines[i + 1 : end]]
        markers: dict[str, str] = {}
        j = i - 1
        while j >= 0 and (marker := _MARKER.match(lines[j].strip())):
            markers[marker.group(1)] = marker.group(2)
            j -= 1
        found.append(Block(page, i + 1, info, "\n".join(body) + "\n", markers))
        i = end + 1
    return found


ALL_BLOCKS = [block for page in PAGES for block in blocks(page)]


@pytest.mark.parametrize("block", ALL_BLOCKS, ids=lambda b: b.where)
def test_every_block_says_what_it_is(block: Block):
    assert block.language in LANGUAGES, (
        f"{block.where}: a code block needs one of the info strings {sorted(LANGUAGES)}"
    )
    assert set(block.markers) <= MARKERS, f"{block.where}: unknown marker {block.markers}"
    if "no-run" in block.markers:
        assert block.markers["no-run"], f"{block.where}: no-run needs a reason"


def test_no_run_is_rare():
    skipped = [b.where for b in ALL_BLOCKS if "no-run" in b.markers]
    assert len(skipped) <= 4, skipped


# -- running ----------------------------------------------------------------------------------


def test_pages_run_without_the_checkout_on_the_import_path(tmp_path, monkeypatch):
    """A page runs as a newcomer types it: btc installed, nothing of examples/ on the import
    path (the tutorial needed PYTHONPATH=examples/robot that no reader had set, issue 24)."""
    monkeypatch.setenv("PYTHONPATH", str(ROOT / "examples" / "robot"))
    assert "PYTHONPATH" not in _environment(tmp_path)


def _environment(work: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    # As a newcomer's shell has it: nothing of the checkout on the import path (issue 24: the
    # tutorial failed at section 4 when typed without `pip install ./examples/robot`).
    env.pop("PYTHONPATH", None)
    env.pop("BTC_DEBUG", None)
    return env


_DURATION = re.compile(r"\b\d+(?:\.\d+)?\s?(?:ms|s)\b")


def normalise(text: str, work: Path) -> str:
    text = text.replace(str(work) + os.sep, "").replace(str(work), ".")
    text = _DURATION.sub("<duration>", text)
    lines = [line.rstrip() for line in text.rstrip("\n").split("\n")]
    return "\n".join(lines) + "\n"


def matches(expected: str, actual: str) -> bool:
    """Does ``actual`` show ``expected``, reading ``...`` as any lines or any text?"""
    pattern = []
    for line in expected.rstrip("\n").split("\n"):
        if line.strip() == "...":
            pattern.append(r"(?:[^\n]*\n)*?")
        else:
            pattern.append(re.escape(line).replace(re.escape("..."), r"[^\n]*") + r"\n")
    return re.fullmatch("".join(pattern), actual) is not None


def _show(expected: str, actual: str) -> str:
    return f"--- shown in the docs\n{expected}--- printed\n{actual}"


def console_session(text: str) -> list[tuple[str, str]]:
    """``$ command`` / output pairs of a console block."""
    session: list[tuple[str, str]] = []
    lines = text.rstrip("\n").split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        if not line.startswith("$ "):
            raise AssertionError(f"a console block starts each command with '$ ': {line!r}")
        command = line[2:]
        while command.endswith("\\") and i + 1 < len(lines):
            i += 1
            command = command[:-1] + "\n" + lines[i]
        i += 1
        output = []
        while i < len(lines) and not lines[i].startswith("$ "):
            output.append(lines[i])
            i += 1
        session.append((command, "\n".join(output) + "\n" if output else ""))
    return session


def _code(line: str) -> str:
    """A line without its indentation and its end-of-line comment (excerpts comment freely)."""
    return re.sub(r"(^|\s+)#(\s.*)?$", "", line).strip()


class Page:
    """Runs the blocks of one page in order, in one scratch folder."""

    def __init__(self, work: Path):
        self.work = work
        self.env = _environment(work)
        self.last_output: str | None = None  # of the last python or sh block
        self.skipped_before = False  # the last block was not run: its module is missing

    def run(self, block: Block) -> None:
        if "no-run" in block.markers:
            return
        required = block.markers.get("requires")
        if required and importlib.util.find_spec(required) is None:
            warnings.warn(f"{block.where} not run: {required} is not installed", stacklevel=1)
            self.skipped_before = True  # the output block shown after it is not compared
            return
        if "excerpt" in block.markers:
            self.excerpt(block)
            if block.language != "bt":  # a fragment; a bt excerpt is still a whole file
                return
        if "file" in block.markers:
            path = ROOT / block.markers["file"]
            assert path.is_file(), f"{block.markers['file']} is not in the repository"
            assert path.read_text(encoding="utf-8") == block.text, (
                f"the block is not the text of {block.markers['file']}"
            )
        handler = getattr(self, "run_" + block.language, None)
        if handler is not None:
            handler(block)
        self.skipped_before = False

    def _shell(self, command: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            ["bash", "-e", "-c", command],
            cwd=self.work,
            env=self.env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            timeout=TIMEOUT,
        )

    def run_python(self, block: Block) -> None:
        script = self.work / f"_block_{block.line}.py"
        script.write_text(block.text, encoding="utf-8")
        done = subprocess.run(
            [sys.executable, script.name],
            cwd=self.work,
            env=self.env,
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
        )
        script.unlink()
        assert done.returncode == 0, f"exit {done.returncode}\n{done.stdout}{done.stderr}"
        self.last_output = done.stdout

    def run_output(self, block: Block) -> None:
        if self.skipped_before:
            return  # the block it shows the output of was not run (a module is missing)
        assert self.last_output is not None, "an output block follows a python or sh block"
        actual = normalise(self.last_output, self.work)
        expected = normalise(block.text, self.work)
        assert matches(expected, actual), _show(expected, actual)

    def run_console(self, block: Block) -> None:
        for command, shown in console_session(block.text):
            done = self._shell(command)
            actual = normalise(done.stdout, self.work) if done.stdout else ""
            expected = normalise(shown, self.work) if shown else ""
            assert matches(expected, actual) if expected else actual == "", (
                f"$ {command}\n" + _show(expected, actual)
            )

    def run_sh(self, block: Block) -> None:
        done = self._shell(block.text)
        assert done.returncode == 0, f"exit {done.returncode}\n{done.stdout}"
        self.last_output = done.stdout

    run_bash = run_sh

    def run_bt(self, block: Block) -> None:
        if "file" in block.markers:
            path = str(self.work / block.markers["file"])
        else:
            path = f"_block_{block.line}.bt"
            (self.work / path).write_text(block.text, encoding="utf-8")
        done = self._shell(f"btc check -q {block.markers.get('check', '')} {path}")
        assert done.returncode == 0, done.stdout

    def run_json(self, block: Block) -> None:
        data = json.loads(block.text)
        if isinstance(data, dict) and data.get("format") == "btc":
            from btc.convert.json import from_json

            from_json(block.text)

    def run_yaml(self, block: Block) -> None:
        data = yaml.safe_load(block.text)
        if isinstance(data, dict) and {"map", "map_text", "generate"} & set(data):
            from btc.stdlib.platformer import load_level

            path = self.work / "examples" / f"_block_{block.line}.yaml"
            path.write_text(block.text, encoding="utf-8")
            load_level(str(path))

    def run_toml(self, block: Block) -> None:
        tomllib = pytest.importorskip("tomllib")
        tomllib.loads(block.text)

    def excerpt(self, block: Block) -> None:
        path = ROOT / block.markers["excerpt"]
        assert path.is_file(), f"{block.markers['excerpt']} is not in the repository"
        source = [_code(line) for line in path.read_text(encoding="utf-8").split("\n")]
        at = 0
        for line in block.text.split("\n"):
            wanted = _code(line)
            if not wanted or wanted == "...":
                continue
            try:
                at = source.index(wanted, at) + 1
            except ValueError:
                raise AssertionError(
                    f"not a line of {block.markers['excerpt']} (after its line {at}): {wanted!r}"
                ) from None


@pytest.mark.parametrize("page", PAGES)
def test_the_code_blocks_of_the_page_run(page: str, tmp_path: Path):
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    (tmp_path / ".git").mkdir()  # the top of the checkout: settings above it do not apply
    if sys.prefix != sys.base_prefix:  # the README's `.venv/bin/btc` is the btc under test
        (tmp_path / ".venv").symlink_to(sys.prefix)
    runner = Page(tmp_path)
    failures = []
    for block in blocks(page):
        try:
            runner.run(block)
        except (AssertionError, Exception) as error:  # report every block of the page
            failures.append(f"{block.where} ({block.language}): {error}")
    if failures and shutil.which("dot") is None and any("graphviz" in f for f in failures):
        pytest.skip(f"{page} draws pictures, and graphviz's dot is missing (make test installs it)")
    assert not failures, "\n\n".join(failures)
