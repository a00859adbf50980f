"""The ``btc`` command line: one verb per job, stable exit codes.

Exit codes are :class:`btc.cli.common.ExitCode`: 0 ok; 1 the command ran and found problems;
2 bad usage or unreadable input; 130 interrupted.  Errors print as ``FILE:LINE:COL: error:
MESSAGE`` with the source line and a caret, or ``btc VERB: error: MESSAGE`` when no file is
concerned (argparse's form for usage errors), never as a traceback.

Each verb is one module, the only place its argparse code lives: ``btc.cli.check``,
``btc.cli.fmt``, ``btc.cli.render``, ``btc.cli.convert``, ``btc.cli.stats``, ``btc.cli.tick``,
and the standard library's ``btc.stdlib.platformer.cli.run`` / ``.play`` and
``btc.stdlib.learner.cli.learn`` / ``.plot`` (named here by string only: the core does not
import the standard library, DESIGN.md).  A verb module offers ``configure(parser)``, which
adds its arguments, and ``execute(args) -> int``, which runs it by calling the library's plain
functions.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import importlib.util
import os
import signal
import sys
import threading
from collections.abc import Sequence
from typing import Any

import btc
from btc.cli.common import ExitCode, running
from btc.errors import BTError

__all__ = ["main", "build_parser", "COMMANDS", "ExitCode"]

#: verb -> (module, one-line help).  Modules are imported only when needed.
COMMANDS: dict[str, tuple[str, str]] = {
    "check": ("btc.cli.check", "parse and check .bt files (exit 1 if problems are found)"),
    "fmt": ("btc.cli.fmt", "format .bt files canonically"),
    "render": ("btc.cli.render", "draw trees as .dot, .svg, .png or .pdf (graphviz)"),
    "convert": ("btc.cli.convert", "convert between .bt, BehaviorTree.CPP .xml and .json"),
    "stats": ("btc.cli.stats", "node counts, depth, leaves used and subtree reuse of trees"),
    "tick": ("btc.cli.tick", "tick a tree of any vocabulary and show its statuses (or trace)"),
    "run": ("btc.stdlib.platformer.cli.run", "play platformer levels with a tree"),
    "play": (
        "btc.stdlib.platformer.cli.play",
        "play a platformer level with any agent (planner, key script, tree, keyboard), record it",
    ),
    "learn": (
        "btc.stdlib.learner.cli.learn",
        "learn a tree from play (the paper's greedy + GP method)",
    ),
    "plot": ("btc.stdlib.learner.cli.plot", "draw a learning curve from a --log file"),
    "lsp": ("btc.cli.lsp", "the language server for editors (needs: pip install 'btc[lsp]')"),
}


#: ``build_parser``'s default: every verb's options.
ALL = "*"


def nearest(word: str, candidates: Sequence[str]) -> str | None:
    """The candidate closest to a misspelt ``word`` (``lern`` -> ``learn``, ``--strcit`` ->
    ``--strict``), or None when none is close: git's and ruff's "did you mean"."""
    close = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    return close[0] if close else None


class Parser(argparse.ArgumentParser):
    """argparse with the manners of git and ruff: an invalid choice (a verb, ``--method``,
    ``--format``) names the nearest one.  Unknown options are refused by :func:`_main` with
    the verb's own usage and the nearest option."""

    def _check_value(self, action: argparse.Action, value: Any) -> None:
        choices = action.choices
        if choices is None or value in choices:
            return
        names = [str(c) for c in choices]
        close = nearest(str(value), names)
        hint = f" (did you mean {close!r}?)" if close else ""
        raise argparse.ArgumentError(
            action, f"invalid choice: {value!r}{hint}; choose from {', '.join(names)}"
        )

    def refuse_unknown(self, words: list[str]) -> None:
        """Exit 2 with this parser's usage: ``words`` are not its options or arguments; the
        first that looks like a misspelt option gets the nearest of this parser's options."""
        options = [o for action in self._actions for o in action.option_strings if len(o) > 2]
        message = f"unrecognized arguments: {' '.join(words)}"
        for word in words:
            if word.startswith("--"):
                close = nearest(word.partition("=")[0], options)
                if close is not None:
                    message += f" (did you mean {close}?)"
                    break
        self.error(message)


def build_parser(verb: str | None = ALL) -> argparse.ArgumentParser:
    """The ``btc`` parser.  Every verb is listed, but only ``verb``'s module is imported and its
    options added (every verb's with :data:`ALL`, none with None): a command starts without
    importing what the other verbs need (the learner's numpy, stats' networkx), as pip and
    Mercurial load one command's code.  A verb whose module is not part of this build is left
    out."""
    parser = Parser(
        prog="btc",
        description="A language and toolkit for behavior trees.",
        epilog="Run 'btc VERB --help' for the options of one verb.",
    )
    parser.add_argument("--version", action="version", version=f"btc {btc.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="VERB")
    for name, (module_name, help_text) in COMMANDS.items():
        module = None
        if verb == ALL or verb == name:
            try:
                module = importlib.import_module(module_name)
            except ModuleNotFoundError as e:
                if e.name is None or not (module_name + ".").startswith(e.name + "."):
                    raise  # a module the verb imports is missing: a real error
                continue  # a verb whose module is not part of this build
        elif importlib.util.find_spec(module_name.partition(".cli")[0]) is None:
            continue  # its package is not part of this build (found without importing it)
        p = sub.add_parser(name, help=help_text, description=help_text)
        if module is not None:
            module.configure(p)
        p.set_defaults(_module=module_name)
    parser.verbs = sub.choices  # type: ignore[attr-defined]  # for _main's refuse_unknown
    return parser


def _verb_of(argv: list[str]) -> str | None:
    """The verb ``argv`` names: its first word that is not an option (``btc`` itself has only
    ``-h`` and ``--version``, which take no value).  None when there is none; a word that is
    not a verb is left for argparse to refuse."""
    for word in argv:
        if word == "--":
            return None
        if not word.startswith("-"):
            return word if word in COMMANDS else None
    return None


class _Terminated(SystemExit):
    """SIGTERM, raised as an exception so that ``finally`` blocks (temporary files) run."""


def _on_term(signum, frame) -> None:
    raise _Terminated(128 + signum)


def _install_signals() -> list[tuple[int, object]]:
    """SIGTERM unwinds like Ctrl-C (temporary files are removed); SIGXFSZ (a file size limit)
    is ignored so that the write fails with EFBIG and becomes a BTError instead of killing the
    process.  Returns the old handlers, restored when ``main`` returns."""
    old = []
    if threading.current_thread() is not threading.main_thread():
        return old
    for name, handler in (("SIGTERM", _on_term), ("SIGXFSZ", signal.SIG_IGN)):
        signum = getattr(signal, name, None)
        if signum is None:
            continue
        try:
            old.append((signum, signal.signal(signum, handler)))
        except (ValueError, OSError):
            pass
    return old


class _StreamError(Exception):
    """Standard output or standard error cannot be written (a full disk, ``>/dev/full``, an
    I/O error): raised by :class:`_Guarded` through any ``except BTError`` of a verb (it is no
    problem of an input) up to :func:`_main`, which says so and exits 2."""

    def __init__(self, stream: str, error: OSError) -> None:
        super().__init__(stream, error)
        self.stream = stream
        self.reason = error.strerror or str(error)


class _Guarded:
    """``sys.stdout`` / ``sys.stderr`` (and their ``buffer``) while a command runs: the one
    place where writing them fails cleanly.  An ``OSError`` becomes :class:`_StreamError`
    (``BrokenPipeError`` stays itself: ``btc ... | head`` is no error); a character the
    stream's encoding cannot carry (a file name with an undecodable byte, ``\\udcff``, on a
    strict UTF-8 stdout) is written backslash-escaped, as Python writes it to stderr.
    Everything else is the stream's own."""

    def __init__(self, stream: Any, name: str) -> None:
        self._stream = stream
        self._name = name

    def __getattr__(self, attr: str) -> Any:
        return getattr(self._stream, attr)

    def _fail(self, error: OSError) -> _StreamError:
        return _StreamError(self._name, error)

    @property
    def buffer(self) -> _Guarded:
        return _Guarded(self._stream.buffer, self._name)

    def write(self, data: Any) -> Any:
        try:
            return self._stream.write(data)
        except BrokenPipeError:
            raise
        except OSError as e:
            raise self._fail(e) from None
        except UnicodeEncodeError:
            if not isinstance(data, str):
                raise
            encoding = getattr(self._stream, "encoding", None) or "utf-8"
            escaped = data.encode(encoding, "backslashreplace").decode(encoding)
            return self.write(escaped)

    def writelines(self, lines: Any) -> None:
        for line in lines:
            self.write(line)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except BrokenPipeError:
            raise
        except OSError as e:
            raise self._fail(e) from None


def _guard_streams() -> tuple[Any, Any]:
    """Put :class:`_Guarded` streams in place; returns the streams to put back."""
    old = sys.stdout, sys.stderr
    if sys.stdout is not None and not isinstance(sys.stdout, _Guarded):
        sys.stdout = _Guarded(sys.stdout, "standard output")
    if sys.stderr is not None and not isinstance(sys.stderr, _Guarded):
        sys.stderr = _Guarded(sys.stderr, "standard error")
    return old


def _restore_streams(old: tuple[Any, Any]) -> None:
    """Put back the streams of :func:`_guard_streams` (unless a handler replaced ours)."""
    if isinstance(sys.stdout, _Guarded):
        sys.stdout = old[0]
    if isinstance(sys.stderr, _Guarded):
        sys.stderr = old[1]


def _discard(stream: Any) -> None:
    """Send what ``stream`` still holds, and anything written to it later (Python's own flush
    at exit), to the null device: the failed write is reported once, never as a traceback at
    exit.  A stream without a file descriptor (a test's StringIO) is left alone."""
    try:
        fd = stream.fileno()
    except (AttributeError, OSError, ValueError):
        return
    try:
        null = os.open(os.devnull, os.O_WRONLY)
    except OSError:
        return
    try:
        os.dup2(null, fd)
    except OSError:
        pass
    finally:
        os.close(null)


def _flush_streams() -> None:
    """Flush stdout and stderr inside the guard: Python's flush at exit is outside it."""
    for stream in (sys.stdout, sys.stderr):
        if stream is not None:
            stream.flush()


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    old_handlers = _install_signals()
    old_streams = _guard_streams()
    try:
        return _main(argv)
    finally:
        _restore_streams(old_streams)
        for signum, handler in old_handlers:
            try:
                signal.signal(signum, handler)
            except (ValueError, OSError, TypeError):
                pass


def _main(argv: list[str]) -> int:
    verb: list[str] = []  # the verb, once known: it heads every message (btc.cli.common.prog)
    named = _verb_of(argv)
    try:
        parser = build_parser(named)
        args, unknown = parser.parse_known_args(argv)
        if unknown:  # refused by the verb's own parser: its usage, the nearest option
            target = parser.verbs.get(args.command, parser) if args.command else parser
            target.refuse_unknown(unknown)
        if args.command is None:
            parser.print_help(sys.stderr)
            return ExitCode.ERROR
        verb.append(args.command)
        with running(args.command):
            module = importlib.import_module(args._module)
            code = int(module.execute(args) or ExitCode.OK)
            _flush_streams()
            return code
    except _StreamError as e:
        return _stream_failed(e, verb or ([named] if named else []))
    except BTError as e:
        return _report(e.render(_head(verb)), verb, ExitCode.ERROR)
    except KeyboardInterrupt:
        return _report(f"{_head(verb)}: interrupted", verb, ExitCode.INTERRUPTED)
    except BrokenPipeError:
        # `btc ... | head`: the reader went away; that is not an error of ours.
        try:
            sys.stdout.flush()
        except (BrokenPipeError, _StreamError):  # it was stdout's pipe: drop what it holds
            _discard(sys.stdout)
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        except OSError:
            pass
        return ExitCode.OK
    except SystemExit:  # argparse's --help and usage errors, SIGTERM
        try:
            _flush_streams()
        except _StreamError as e:
            return _stream_failed(e, verb or ([named] if named else []))  # `btc fmt --help`
        except BrokenPipeError:
            _discard(sys.stdout)
        raise
    except Exception as e:  # an internal error: say so plainly, no traceback unless asked
        if os.environ.get("BTC_DEBUG"):
            raise
        head = _head(verb)
        return _report(
            f"{head}: internal error: {type(e).__name__}: {e}\n"
            f"{head}: this is a bug in btc; set BTC_DEBUG=1 to see the traceback",
            verb,
            ExitCode.ERROR,
        )


def _report(message: str, verb: list[str], code: int) -> int:
    """Print ``message`` on stderr and return ``code`` (2 when stderr cannot be written)."""
    try:
        print(message, file=sys.stderr)
        sys.stderr.flush()
    except _StreamError as e:
        return _stream_failed(e, verb)
    return code


def _stream_failed(e: _StreamError, verb: list[str]) -> int:
    """``btc VERB: error: cannot write to standard output: No space left on device`` on
    stderr (nothing when it is stderr that fails), exit 2."""
    if e.stream == "standard output":
        _discard(sys.stdout)
        try:
            print(f"{_head(verb)}: error: cannot write to {e.stream}: {e.reason}", file=sys.stderr)
            sys.stderr.flush()
        except (_StreamError, BrokenPipeError):
            _discard(sys.stderr)
    else:
        _discard(sys.stderr)
    return ExitCode.ERROR


def _head(verb: list[str]) -> str:
    """``btc VERB`` (or ``btc`` before the verb is known): the head of the CLI's own messages."""
    return f"btc {verb[0]}" if verb else "btc"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
