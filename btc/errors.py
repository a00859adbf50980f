"""Errors a user can cause.

Every error a user can cause is a :class:`BTError`: it carries the file, the 1-based line and
column, and a message, and :meth:`BTError.render` prints it the way compilers do::

    examples/bad.bt:3:9: error: unknown action 'jupm' (did you mean 'jump'?)
        jupm
        ^

The CLI prints that and never a traceback.
"""

from __future__ import annotations

import functools
import os

__all__ = [
    "BTError",
    "BTSyntaxError",
    "BTCheckError",
    "BTImportError",
    "BTRuntimeError",
    "Diagnostic",
]


class BTError(Exception):
    """Base of every error a user can cause (bad source, bad level, bad file).

    ``line`` and ``column`` are 1-based.  ``key`` names a key of a structured file (a YAML or
    JSON path such as ``mario.mode``) when there is no better position.  ``source`` is the text
    of the file, used to show the offending line with a caret.
    """

    severity = "error"

    def __init__(
        self,
        message: str,
        *,
        filename: str | None = None,
        line: int | None = None,
        column: int | None = None,
        key: str | None = None,
        source: str | None = None,
        end_column: int | None = None,
    ) -> None:
        super().__init__(message)
        self.message = message
        self.filename = filename
        self.line = line
        self.column = column
        self.end_column = end_column
        self.key = key
        self.source = source

    def location(self) -> str:
        """``FILE:LINE:COL`` (as much of it as is known)."""
        parts = [self.filename or "<input>"]
        if self.line is not None:
            parts.append(str(self.line))
            if self.column is not None:
                parts.append(str(self.column))
        return ":".join(parts)

    def render(self, prog: str = "btc") -> str:
        """The message as the CLI prints it: location, severity, message, source line, caret.

        An error without a file is a problem with the command line itself (a flag's value): it
        is headed by ``prog``, as argparse heads a usage error (the CLI passes ``btc VERB``)."""
        where = self.location() if self.filename is not None else prog
        head = f"{where}: {self.severity}: "
        if self.key is not None and self.line is None and self.key not in self.message:
            head += f"key '{_bounded_key(self.key)}': "
        text = head + _bounded(self.message)
        snippet = self._snippet()
        return text + ("\n" + snippet if snippet else "")

    def without_text(self, summary: str, reason: str) -> BTError:
        """This error as it is shown for a file whose text must not be quoted
        (:func:`btc.files.quote_refusal` gave ``reason``): the same class, file, line and
        column, no excerpt and no key path, and ``summary`` (which must quote nothing of the
        file) as the message."""
        error = type(self).__new__(type(self))
        error.__dict__.update(self.__dict__)
        error.message = f"{summary} (its text is not shown: {reason})"
        Exception.__init__(error, error.message)
        error.source = None
        error.end_column = None
        error.key = None  # a key path can hold a name from the file (an unknown key)
        return error

    def _snippet(self) -> str:
        if self.source is None or self.line is None:
            return ""
        if self.filename is not None and _system_file(self.filename):
            return ""  # a belt to quote_refusal's braces: never a line of /proc/self/environ
        lines = _lines_of(self.source)
        if not 1 <= self.line <= len(lines):
            return ""
        raw = lines[self.line - 1]
        col = max(1, self.column or 1)
        # Show at most 120 characters around the column, so a 1 MB line stays readable.
        start = max(0, col - 60)
        shown = raw[start : start + 120]
        shown = "".join(ch if ch.isprintable() else "?" for ch in shown)
        caret_at = col - 1 - start
        width = 1
        if self.end_column is not None and self.end_column > col:
            width = min(self.end_column - col, len(shown) - caret_at)
        prefix = "..." if start else ""
        return f"    {prefix}{shown}\n    {' ' * (len(prefix) + caret_at)}{'^' * max(1, width)}"

    def __str__(self) -> str:
        return f"{self.location()}: {_bounded(self.message)}"


#: Longest message printed: a message that quotes input (a name, a value) must not echo a
#: 200 kB string back.
MAX_MESSAGE = 600


def _bounded(message: str) -> str:
    if len(message) <= MAX_MESSAGE:
        return message
    return message[: MAX_MESSAGE - 60] + f"... [{len(message):,} characters in all]"


#: Folders whose files are never quoted in an error message, whoever names them: the kernel's
#: views of processes, devices and settings (``/proc/self/environ`` is the environment).  The
#: rule for what a message may quote is :func:`btc.files.quote_refusal`.
SYSTEM_FOLDERS = ("/proc", "/sys", "/dev")


@functools.lru_cache(maxsize=256)
def _system_file(filename: str) -> bool:
    try:
        real = os.path.realpath(filename)
    except (OSError, ValueError):
        return True
    return any(real == f or real.startswith(f + os.sep) for f in SYSTEM_FOLDERS)


#: Longest key path printed whole: a path into a 10,000-deep JSON tree is 60 kB of
#: ``.child.child...``; its start and end say where it is.
MAX_KEY = 160


def _bounded_key(key: str) -> str:
    if len(key) <= MAX_KEY:
        return key
    return f"{key[:80]}...{key[-60:]} [{len(key):,} characters in all]"


_last_split: tuple = (None, ())


def _lines_of(source: str) -> list[str] | tuple:
    """``source.splitlines()``, kept for the last source: 20,000 warnings of one file split it
    once, not 20,000 times (issue 13: 23 s)."""
    global _last_split
    cached, lines = _last_split  # one read: another thread may replace the pair
    if cached is not source:
        lines = source.splitlines()
        _last_split = (source, lines)
    return lines


class BTSyntaxError(BTError):
    """The text is not valid ``.bt`` source."""


class BTCheckError(BTError):
    """The source parses but does not check: unknown names, arities, types, references."""


class BTImportError(BTError):
    """An ``import`` names no registered vocabulary or readable ``.bt`` file."""


class BTRuntimeError(BTError):
    """A tree misbehaved while ticking (a leaf returned something that is not a status)."""


class Diagnostic(BTError):
    """A problem found by the checker; ``severity`` is ``"error"`` or ``"warning"``.

    ``related`` holds the other places the message speaks of (the first definition of a tree
    defined twice, the leaf that gave a blackboard key its type, the trees of a recursive
    cycle), each ``(filename, line, column, end_column, what)``: an editor shows them beside
    the diagnostic (``btc lsp``); the text output names them in the message already."""

    def __init__(
        self,
        message: str,
        *,
        severity: str = "error",
        related: tuple[tuple[str | None, int | None, int | None, int | None, str], ...] = (),
        **kwargs,
    ) -> None:
        super().__init__(message, **kwargs)
        self.severity = severity
        self.related = related
