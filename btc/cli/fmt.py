"""``btc fmt PATH...``: canonical formatting.

Prints the canonical formatting of one input; ``-i`` rewrites the files in place (atomically,
only those that change), ``--check`` changes nothing and exits 1 if any file would change,
``--diff`` shows what would change and exits 1 if anything would (ruff's convention).  ``-``
reads standard input.  A directory stands for the ``*.bt`` and ``*.md`` files under it, as in
ruff and black (issue 14); ``--check`` ends with a summary line on stderr.

A Markdown file (``.md``) is formatted block by block: each fenced block whose info string is
``bt`` is a ``.bt`` file of its own and gets its canonical formatting, at the fence's
indentation; the rest of the page is left as it is (issue 24: ``btc fmt --check docs``).
"""

from __future__ import annotations

import argparse
import difflib
import os
import re
import sys

from btc.cli.common import (
    ExitCode,
    UsageError,
    expand_paths,
    plural,
    print_error,
    read_input,
    several_inputs,
    warn,
)
from btc.errors import BTError, BTSyntaxError
from btc.files import write_atomic

__all__ = ["configure", "execute", "format_markdown"]

#: The file names fmt reads: ``.bt`` source, and Markdown pages with ``bt`` blocks.
SUFFIXES = (".bt", ".md")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "files",
        nargs="+",
        metavar="PATH",
        help=".bt files, .md files (their ```bt blocks), or folders of them with "
        "-i/--check/--diff; '-' for stdin",
    )
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument(
        "-i", "--in-place", action="store_true", help="rewrite the files ('-': print to stdout)"
    )
    parser.add_argument(
        "--check",
        action="store_true",
        help="change nothing; exit 1 if a file would change (with --diff: and show it)",
    )
    mode.add_argument(
        "--diff", action="store_true", help="print a diff of what would change; exit 1 if any"
    )
    parser.add_argument(
        "--width", type=int, default=88, metavar="N", help="line width (default: 88)"
    )


def _paths(args: list[str]) -> list[str]:
    """The files ``args`` stand for: a folder gives the ``*.bt`` and ``*.md`` files under it,
    recursively and sorted, hidden folders skipped (the rules of
    :func:`btc.cli.common.expand_paths`, which gives the ``*.bt`` files only)."""
    out: list[str] = []
    for path in args:
        if path == "-" or not os.path.isdir(path):
            out.append(path)
            continue
        found = []
        for folder, subfolders, names in os.walk(path):
            subfolders[:] = sorted(d for d in subfolders if not d.startswith("."))
            found.extend(os.path.join(folder, n) for n in names if n.endswith(SUFFIXES))
        if not found:
            warn(f"no .bt or .md files in {path}")
        out.extend(sorted(found))
    return expand_paths(out)  # files named twice once, '-' once


# A fence opens a block: its indentation, its backticks or tildes, its info string.
_FENCE = re.compile(r"^( {0,3}|[ \t]*)(`{3,}|~{3,})(.*)$")


def format_markdown(text: str, filename: str, width: int) -> str:
    """``text``, a Markdown page, with each fenced ``bt`` block formatted as a ``.bt`` file.

    A block's lines lose the fence's indentation before parsing and get it back after; a
    syntax error in a block is reported at its line and column in the page.  Other blocks,
    and a block never closed, are left as they are."""
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        out.append(line)
        i += 1
        opening = _FENCE.match(line)
        if opening is None:
            continue
        indent, fence, info = opening.groups()
        if fence[0] == "`" and "`" in info:
            continue  # an inline code span, not a fence
        closing = re.compile(r"^[ \t]*" + re.escape(fence[0]) + "{" + str(len(fence)) + r",}\s*$")
        start = i
        while i < len(lines) and not closing.match(lines[i]):
            i += 1
        body = lines[start:i]
        words = info.split()
        if i < len(lines) and words and words[0] == "bt":
            body = _format_block(body, indent, start, text, filename, width)
            if line.endswith("\r"):  # a page with CRLF line ends keeps them
                body = [b + "\r" for b in body]
        out.extend(body)
        if i < len(lines):
            out.append(lines[i])  # the closing fence
            i += 1
    return "\n".join(out)


def _format_block(
    body: list[str], indent: str, start: int, text: str, filename: str, width: int
) -> list[str]:
    """The lines of a ``bt`` block formatted: ``body``, after line ``start`` of the page
    ``text``, its fence indented by ``indent``."""
    from btc.formatter import format as format_node
    from btc.parser import parse

    source = "\n".join(_dedent(b, len(indent)) for b in body) + "\n"
    try:
        formatted = format_node(parse(source, filename=filename), width=width)
    except BTSyntaxError as e:
        shift = len(indent)
        raise BTSyntaxError(
            e.message,
            filename=filename,
            line=None if e.line is None else e.line + start,
            column=None if e.column is None else e.column + shift,
            end_column=None if e.end_column is None else e.end_column + shift,
            source=text,
        ) from None
    return [(indent + f) if f else f for f in formatted[:-1].split("\n")]


def _dedent(line: str, width: int) -> str:
    """``line`` without up to ``width`` leading spaces (a fence's indentation, CommonMark)."""
    strip = 0
    while strip < width and strip < len(line) and line[strip] == " ":
        strip += 1
    return line[strip:]


def execute(args: argparse.Namespace) -> int:
    from btc.formatter import format as format_node
    from btc.parser import parse, unquoted

    if args.width < 20:
        raise UsageError(f"--width {args.width}: must be at least 20")
    if args.check and args.in_place:
        raise UsageError("-i and --check cannot be used together (--check changes nothing)")
    printing = not (args.in_place or args.check or args.diff)
    if printing and several_inputs(args.files):
        # black never prints several files to stdout either; unnamed concatenated outputs are
        # no use to anyone (issue 14).
        raise UsageError(
            "several inputs: give one file to print its formatting, or use -i (rewrite), "
            "--check or --diff"
        )
    paths = _paths(args.files)
    changed = 0
    failed = 0
    for path in paths:
        name = "<stdin>" if path == "-" else path
        try:
            text = read_input(path)
            if path.endswith(".md"):
                formatted = format_markdown(text, name, args.width)
            else:
                formatted = format_node(parse(text, filename=name), width=args.width)
        except BTError as e:
            print_error(e if path == "-" else unquoted(e, path))
            failed += 1
            continue
        if formatted != text:
            changed += 1
        if args.check and formatted != text:
            print(f"would reformat {name}", file=sys.stderr)
        if args.diff:
            sys.stdout.writelines(
                difflib.unified_diff(
                    text.splitlines(True), formatted.splitlines(True), name, name + " (formatted)"
                )
            )
        elif args.check:
            pass
        elif args.in_place and path != "-":
            if formatted != text:
                try:
                    write_atomic(path, formatted)
                except BTError as e:  # report it and go on with the other files
                    print_error(e)
                    failed += 1
        else:  # printing, or `-i -`: standard input has no file to rewrite (black prints it)
            sys.stdout.write(formatted)
    if args.check:
        # black's summary line: "2 files would be reformatted, 5 files would be left unchanged."
        parts = [
            f"{plural(changed, 'file')} would be reformatted",
            f"{len(paths) - changed - failed} unchanged",
        ]
        if failed:
            parts.append(f"{failed} could not be formatted")
        print(", ".join(parts), file=sys.stderr)
    if failed:
        return ExitCode.ERROR
    if (args.check or args.diff) and changed:
        return ExitCode.PROBLEMS  # ruff format --diff exits 1 when there is a diff, as --check
    return ExitCode.OK
