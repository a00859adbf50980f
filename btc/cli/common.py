"""What every ``btc`` command shares: the exit codes, the error prefix, paths, ``--vocab``.

The exit codes are one :class:`ExitCode` (docs/cli.md, "Conventions"); every message a command
prints about itself starts with its name, ``btc VERB: error: ...`` or ``btc VERB: warning:
...``, as argparse heads the usage errors of a sub-command.  Problems in a file are headed by the
file instead (``FILE:LINE:COL: error: ...``, :meth:`btc.BTError.render`).

Command modules (``btc.cli.check``, ``btc.stdlib.learner.cli.learn``, ...) import this; library
modules never do.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path
from typing import TYPE_CHECKING, Any

from btc.errors import BTError
from btc.files import MAX_INPUT_BYTES, read_text
from btc.vocabulary import Vocabulary, load_spec

if TYPE_CHECKING:
    from btc.settings import Settings

__all__ = [
    "ExitCode",
    "UsageError",
    "prog",
    "print_error",
    "warn",
    "note",
    "plural",
    "add_vocab_option",
    "vocabularies_from",
    "Vocabularies",
    "missing_vocabularies",
    "positive_int",
    "Input",
    "expand_inputs",
    "expand_paths",
    "several_inputs",
    "read_input",
    "output_paths",
    "is_folder_output",
    "make_folders",
    "write_stdout",
    "running",
]


class ExitCode(IntEnum):
    """The exit status of every ``btc`` command, in the manner of ruff's ``ExitStatus`` and
    black's report codes (docs/cli.md, "Conventions")."""

    #: the command ran, and found nothing wrong
    OK = 0
    #: the command ran and found problems (``check`` errors, syntax errors included, ``fmt
    #: --check`` would reformat, ``learn`` stopped below fitness 1)
    PROBLEMS = 1
    #: the command could not run: bad usage (an unknown flag, a wrong value) or unreadable
    #: input (a missing file; a ``.bt``, level, XML or JSON file a verb other than ``check``
    #: needs and cannot parse); argparse's own usage errors exit 2 too
    ERROR = 2
    #: interrupted (Ctrl-C, SIGTERM is 128 + 15 and not one of these)
    INTERRUPTED = 130


class UsageError(BTError):
    """A command line that cannot work (``-o FILE`` for several inputs, flags that exclude each
    other): exit 2, headed ``btc VERB: error:``."""


_command: list[str] = []


def prog() -> str:
    """``btc VERB`` of the command running (``btc`` outside one): the head of its messages."""
    return f"btc {_command[-1]}" if _command else "btc"


class running:
    """``with running("check"):`` makes :func:`prog` say ``btc check`` (``btc.cli.main``)."""

    def __init__(self, command: str) -> None:
        self.command = command

    def __enter__(self) -> None:
        _command.append(self.command)

    def __exit__(self, *exc: object) -> None:
        _command.pop()


def print_error(e: BTError) -> None:
    """Print ``e`` on stderr the CLI way: ``FILE:LINE:COL: error: ...``, source line, caret;
    ``btc VERB: error: ...`` when it concerns no file."""
    print(e.render(prog()), file=sys.stderr)


def warn(message: str) -> None:
    """``btc VERB: warning: MESSAGE`` on stderr (the exit code is not changed)."""
    print(f"{prog()}: warning: {message}", file=sys.stderr)


def note(message: str) -> None:
    """``btc VERB: MESSAGE`` on stderr: something the user should know that is no problem."""
    print(f"{prog()}: {message}", file=sys.stderr)


def plural(n: int, word: str, words: str | None = None) -> str:
    return f"{n} {word if n == 1 else words or word + 's'}"


# ---------------------------------------------------------------------------------------------
# options


def add_vocab_option(parser: argparse.ArgumentParser) -> None:
    """Add ``--vocab MODULE:ATTR`` (repeatable) and ``--isolated``; read them back with
    :class:`Vocabularies`."""
    parser.add_argument(
        "--vocab",
        action="append",
        default=[],
        metavar="MODULE:ATTR",
        help="a Python vocabulary to use (e.g. robot.vocab:vocabulary or path/to/robot.py:vocab);"
        " repeatable; adds to the project settings' vocab (and replaces one of the same name)",
    )
    parser.add_argument(
        "--isolated",
        action="store_true",
        help="ignore project settings (btc.toml, pyproject.toml [tool.btc])",
    )


def vocabularies_from(args: Any) -> list[Vocabulary]:
    """The vocabularies of the ``--vocab`` options (:func:`btc.vocabulary.load_spec`), without
    project settings (:class:`Vocabularies` adds those, per file)."""
    return [v for spec in getattr(args, "vocab", None) or () for v in load_spec(spec)]


class Vocabularies:
    """The vocabularies each input of a command is read with: those of ``--vocab``, then those
    of the project settings that apply to the file (:func:`btc.settings.find_settings`), unless
    ``--isolated``.  A ``--vocab`` vocabulary replaces a settings vocabulary of the same name
    (docs/cli.md, "Project settings")."""

    def __init__(self, args: Any) -> None:
        self.given = vocabularies_from(args)
        self.isolated = bool(getattr(args, "isolated", False))
        self._folders: dict[Path, Path | None] = {}
        self._reported: set[int] = set()

    def settings(self, path: str) -> Settings:
        """The settings of the input ``path`` (``-``: of the working folder)."""
        from btc.settings import Settings, find_settings

        if self.isolated:
            return Settings()
        return find_settings(path, cache=self._folders)

    def for_file(self, path: str) -> list[Vocabulary]:
        """The vocabularies for the input ``path``; a settings file btc cannot use raises its
        :class:`btc.settings.SettingsError`."""
        found = self.settings(path).vocabularies()
        if not found:
            return self.given
        names = {v.name for v in self.given}
        return self.given + [v for v in found if v.name not in names]

    def first_report(self, e: BTError) -> bool:
        """Whether ``e`` (a settings error) is seen for the first time: the files under one
        bad settings file report it once."""
        from btc.settings import SettingsError

        if not isinstance(e, SettingsError):
            return True
        key = hash((e.filename, e.line, e.message))
        if key in self._reported:
            return False
        self._reported.add(key)
        return True


def missing_vocabularies(module: Any, vocabularies: list[Vocabulary]) -> str:
    """`` (it imports robot, a vocabulary btc was not given)`` when ``module`` imports
    vocabularies that are neither given nor found (:func:`btc.vocabulary.resolve`); else ``""``:
    why leaves' kinds had to be guessed."""
    from btc.vocabulary import resolve

    given = {v.name for v in vocabularies}
    missing = []
    for imp in getattr(module, "imports", ()):
        if imp.is_file or imp.target in given or imp.target in missing:
            continue
        try:
            found = resolve(imp.target)
        except Exception:  # a broken vocabulary package: not found either
            found = None
        if found is None:
            missing.append(imp.target)
    if not missing:
        return ""
    names = ", ".join(missing)
    what = "a vocabulary" if len(missing) == 1 else "vocabularies"
    return f" (it imports {names}, {what} btc was not given)"


def positive_int(text: str) -> int:
    """An argparse type: a whole number of at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a number of at least 1, got {value}")
    return value


# ---------------------------------------------------------------------------------------------
# inputs


@dataclass(frozen=True)
class Input:
    """One file a command reads: ``path`` as given or found, and ``name``, its path relative to
    the folder it was found in (the file name for a file named directly), which names its
    output in an output folder."""

    path: str
    name: str

    @property
    def shown(self) -> str:
        """The name messages give it (``<stdin>`` for ``-``)."""
        return "<stdin>" if self.path == "-" else self.path


def expand_inputs(paths: list[str]) -> list[Input]:
    """The files that ``paths`` stand for: a directory gives the ``*.bt`` files under it,
    recursively and sorted, skipping hidden folders (``.git``, ``.venv``), as ruff and black do
    (issue 14).  Other paths, ``-`` and missing files included, stay as given, so that reading
    them reports the error.  A file named twice is read once; ``-`` may be named once."""
    files: list[Input] = []
    seen: set[str] = set()
    for path in paths:
        if path != "-" and os.path.isdir(path):
            found = []
            for folder, subfolders, names in os.walk(path):
                subfolders[:] = sorted(d for d in subfolders if not d.startswith("."))
                found.extend(os.path.join(folder, n) for n in names if n.endswith(".bt"))
            if not found:
                warn(f"no .bt files in {path}")
            batch = [Input(f, os.path.relpath(f, path)) for f in sorted(found)]
        else:
            if path == "-" and "-" in seen:
                raise UsageError("'-' (standard input) can be given only once")
            batch = [Input(path, "-" if path == "-" else os.path.basename(path))]
        for item in batch:
            key = item.path if item.path == "-" else os.path.normpath(item.path)
            if key not in seen:
                seen.add(key)
                files.append(item)
    return files


def expand_paths(paths: list[str]) -> list[str]:
    """The paths of :func:`expand_inputs`."""
    return [item.path for item in expand_inputs(paths)]


def several_inputs(paths: list[str]) -> bool:
    """Whether the command line names several inputs: more than one path, or a folder.  It is
    decided by what was typed, not by how many files a folder holds, so the form of the output
    (one JSON object or a list, a summary line or none) never depends on a folder's content."""
    return len(paths) > 1 or any(p != "-" and os.path.isdir(p) for p in paths)


def read_input(path: str) -> str:
    """The text of the file ``path``, or of standard input for ``-`` (the same limits as
    :func:`btc.files.read_text`)."""
    if path != "-":
        return read_text(path)
    stream = getattr(sys.stdin, "buffer", None)
    if stream is None:  # a text stream put in place of stdin (tests, embedding)
        return sys.stdin.read(MAX_INPUT_BYTES)
    data = stream.read(MAX_INPUT_BYTES + 1)
    if len(data) > MAX_INPUT_BYTES:
        raise BTError(f"is over the input limit of {MAX_INPUT_BYTES:,} bytes", filename="<stdin>")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise BTError(f"not UTF-8 text (byte 0x{data[e.start]:02x})", filename="<stdin>") from None


def load_module(item: Input) -> tuple[Any, Path]:
    """The module of an input in any format (:func:`btc.convert.load`; ``.bt`` source on
    stdin), and the folder its imports are found from (the working folder for stdin)."""
    from btc.convert import load, loads

    if item.path == "-":
        return loads(read_input("-"), "bt", "<stdin>"), Path.cwd()
    return load(item.path), Path(item.path).parent


# ---------------------------------------------------------------------------------------------
# outputs


def is_folder_output(output: str) -> bool:
    """``-o DIR/`` (a trailing slash) or ``-o DIR`` naming an existing folder."""
    return output != "-" and (output.endswith(("/", os.sep)) or os.path.isdir(output))


def output_paths(
    inputs: list[Input], output: str, ext: str, *, several: bool, option: str = "-o"
) -> list[str]:
    """Where each input's output goes, decided before any work (issue 14): ``-o FILE`` or
    ``-o -`` (standard output) for one input; ``-o DIR/`` puts ``DIR/NAME.EXT`` for each input,
    ``NAME`` its path relative to the folder it was found in, without its extension (``btc
    render a.bt b.bt -o out/`` writes ``out/a.svg`` and ``out/b.svg``).  Several inputs with a
    file or ``-`` as output, standard input into a folder, and two inputs that would write the
    same file are :class:`UsageError` s (exit 2).  The folder is created if missing (its parent
    must exist, so that a mistyped path is not silently made)."""
    if not is_folder_output(output):
        if several:
            what = "standard output" if output == "-" else f"one file ({output})"
            raise UsageError(
                f"several inputs cannot all be written to {what}; give {option} a folder "
                f"({option} DIR/) to write one {ext} file per input"
            )
        return [output] * len(inputs)
    folder = output.rstrip("/" + os.sep) or output
    if not os.path.isdir(folder):
        parent = os.path.dirname(os.path.abspath(folder))
        if not os.path.isdir(parent):
            raise BTError("the folder's parent does not exist", filename=output)
    targets: list[str] = []
    owner: dict[str, str] = {}
    for item in inputs:
        if item.path == "-":
            raise UsageError(
                f"standard input has no name to give its output in {output}; "
                f"give {option} a file or {option} -"
            )
        target = os.path.join(folder, os.path.splitext(item.name)[0] + "." + ext)
        key = os.path.normpath(target)
        if key in owner:
            raise UsageError(
                f"{owner[key]} and {item.path} would both be written to {target}; "
                "give them in separate commands"
            )
        owner[key] = item.path
        targets.append(target)
    return targets


def make_folders(targets: list[str]) -> None:
    """Create the folders ``targets`` go to (an output folder and the subfolders that mirror
    the input folders)."""
    for folder in sorted({os.path.dirname(t) for t in targets}):
        if not folder:
            continue
        try:
            os.makedirs(folder, exist_ok=True)
        except OSError as e:
            raise BTError(f"cannot create the folder: {e.strerror or e}", filename=folder) from None


def write_stdout(data: str | bytes) -> None:
    """Write an output to standard output (bytes to its binary buffer where there is one)."""
    if isinstance(data, str):
        sys.stdout.write(data)
        return
    stream = getattr(sys.stdout, "buffer", None)
    if stream is None:  # a text stream put in place of stdout (tests): bytes as text
        sys.stdout.write(data.decode("utf-8", "replace"))
    else:
        sys.stdout.flush()
        stream.write(data)
        stream.flush()
