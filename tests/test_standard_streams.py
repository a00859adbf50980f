"""Standard output and standard error that cannot be written (issue 21, item 4).

A full disk (``>/dev/full``) is a clear error of every verb, ``btc VERB: error: cannot write to
standard output: No space left on device``, exit 2, and never an "internal error" or a
traceback, also when the write fails only at the final flush; a reader that goes away (``|
head``) stays no error; a character stdout's encoding cannot carry is written escaped."""

from __future__ import annotations

import io
import os
import subprocess
import sys
from pathlib import Path

import pytest

from btc.cli import main

ROOT = Path(__file__).resolve().parent.parent
TESTBED = str(ROOT / "examples" / "testbed1.yaml")
FULL = "/dev/full"

needs_dev_full = pytest.mark.skipif(not os.path.exists(FULL), reason="no /dev/full here")


def btc(*argv: str, cwd: Path, stdout=None, stderr=subprocess.PIPE, stdin=None, env=None):
    return subprocess.run(
        [sys.executable, "-m", "btc", *argv],
        cwd=cwd,
        stdin=stdin if stdin is not None else subprocess.DEVNULL,
        stdout=stdout if stdout is not None else subprocess.PIPE,
        stderr=stderr,
        env=env,
        timeout=120,
    )


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    (tmp_path / "u.bt").write_text("import platformer\ntree   main:  right\n")
    (tmp_path / "r.bt").write_text("import platformer\ntree main: right\n")
    return tmp_path


# Every verb that writes to standard output, with a small input (short outputs fail only at the
# final flush, which Python does at exit outside any handler unless btc flushes itself).
STDOUT_COMMANDS = [
    ("fmt", "u.bt"),
    ("fmt", "-"),
    ("fmt", "--diff", "u.bt"),
    ("convert", "u.bt", "--to", "json", "-o", "-"),
    ("convert", "u.bt", "--to", "xml", "-o", "-"),
    ("convert", "u.bt", "--to", "bt", "-o", "-"),
    ("stats", "u.bt"),
    ("stats", "--json", "u.bt"),
    ("check", "--output-format", "json", "r.bt"),
    ("render", "u.bt", "-o", "-"),
    ("render", "u.bt", "--format", "dot", "-o", "-"),
    ("run", "r.bt", TESTBED, "--max-ticks", "5"),
    ("run", "r.bt", TESTBED, "--max-ticks", "5", "--json"),
    ("play", TESTBED, "--agent", "keys:R*5", "--max-ticks", "5"),
    ("play", TESTBED, "--agent", "keys:R*5", "--max-ticks", "5", "--json"),
    ("fmt", "--help"),
]


@needs_dev_full
@pytest.mark.parametrize(
    "argv", STDOUT_COMMANDS, ids=lambda argv: " ".join(argv).replace(TESTBED, "testbed1.yaml")
)
def test_a_full_standard_output_is_a_clear_error(folder, argv):
    with open(FULL, "w") as full, open(folder / "u.bt") as stdin:
        result = btc(*argv, cwd=folder, stdout=full, stdin=stdin)
    err = result.stderr.decode()
    assert result.returncode == 2, err
    assert err.endswith("error: cannot write to standard output: No space left on device\n"), err
    assert err.count("\n") == 1, err  # one line: no traceback, no "Exception ignored" at exit


@needs_dev_full
def test_a_long_output_to_a_full_disk_fails_at_its_first_write(folder):
    # a module far over the stream's buffer: the write itself fails, not the final flush
    body = "".join(f"        a{i}\n" for i in range(20_000))
    (folder / "big.bt").write_text("tree main:\n    sequence:\n" + body)
    with open(FULL, "w") as full:
        result = btc("fmt", "big.bt", cwd=folder, stdout=full)
    assert result.returncode == 2
    assert result.stderr.decode() == (
        "btc fmt: error: cannot write to standard output: No space left on device\n"
    )


@needs_dev_full
def test_help_to_a_full_disk_is_headed_by_its_verb(folder):
    with open(FULL, "w") as full:
        result = btc("fmt", "--help", cwd=folder, stdout=full)
    assert result.returncode == 2
    assert result.stderr.decode().startswith("btc fmt: error: cannot write to standard output")


@needs_dev_full
def test_a_full_standard_error_exits_2_without_a_traceback(folder):
    with open(FULL, "w") as full:
        result = btc("check", "missing.bt", cwd=folder, stderr=full)
    assert result.returncode == 2
    assert result.stdout == b""


@needs_dev_full
def test_a_full_standard_error_fails_a_command_that_has_something_to_say(folder):
    with open(FULL, "w") as full:
        result = btc("fmt", "--check", "u.bt", cwd=folder, stderr=full)
    assert result.returncode == 2  # its "would reformat" line could not be written


def test_a_reader_that_goes_away_is_no_error(folder):
    body = "".join(f"        a{i}\n" for i in range(20_000))
    (folder / "big.bt").write_text("tree main:\n    sequence:\n" + body)
    process = subprocess.Popen(
        [sys.executable, "-m", "btc", "fmt", "big.bt"],
        cwd=folder,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    process.stdout.read(10)
    process.stdout.close()
    err = process.stderr.read().decode()
    assert process.wait(timeout=120) == 0, err
    assert err == ""


def test_a_file_name_stdout_cannot_encode_is_written_escaped(folder):
    # an undecodable byte in a file name is the lone surrogate \udcff in Python's argv; a
    # strict UTF-8 stdout cannot carry it (the C locale's stdout uses surrogateescape instead)
    name = os.fsdecode(b"\xff.bt")
    (folder / name).write_text("tree main: right\n")
    env = {**os.environ, "PYTHONIOENCODING": "utf-8:strict"}
    result = btc("stats", "--json", name, cwd=folder, env=env)
    assert result.returncode == 0, result.stderr.decode()
    assert '"file": "\\udcff.bt"' in result.stdout.decode("utf-8")


def test_the_streams_are_given_back_after_a_command(folder, monkeypatch):
    out, err = io.StringIO(), io.StringIO()
    monkeypatch.setattr(sys, "stdout", out)
    monkeypatch.setattr(sys, "stderr", err)
    monkeypatch.chdir(folder)
    assert main(["fmt", "u.bt"]) == 0
    assert sys.stdout is out and sys.stderr is err
    assert out.getvalue() == "import platformer\n\ntree main: right\n"
