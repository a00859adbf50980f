"""The language verbs of the CLI: ``btc check`` and ``btc fmt``.

``btc check FILE...`` parses and checks every file and prints each problem as
``FILE:LINE:COL: error: MESSAGE`` with the line and a caret; exit 0 when clean, 1 when problems
were found (``--strict`` counts warnings too), 2 when a file cannot be read or does not parse.

``btc fmt FILE...`` prints the canonical formatting; ``-i`` rewrites the files in place
(atomically, only those that change), ``--check`` changes nothing and exits 1 if any file would
change, ``--diff`` shows what would change.  ``-`` reads standard input.
"""

from __future__ import annotations

import argparse
import difflib
import sys

from btc.errors import BTError
from btc.files import MAX_INPUT_BYTES, read_text, write_atomic
from btc.vocabulary import add_vocab_option, vocabularies_from

__all__ = ["configure_check", "execute_check", "configure_fmt", "execute_fmt"]


def _read(path: str) -> str:
    if path == "-":
        stream = getattr(sys.stdin, "buffer", None)
        if stream is None:  # a text stream put in place of stdin (tests, embedding)
            return sys.stdin.read(MAX_INPUT_BYTES)
        data = stream.read(MAX_INPUT_BYTES + 1)
        if len(data) > MAX_INPUT_BYTES:
            raise BTError(
                f"is over the input limit of {MAX_INPUT_BYTES:,} bytes", filename="<stdin>"
            )
        try:
            return data.decode("utf-8")
        except UnicodeDecodeError as e:
            raise BTError(
                f"not UTF-8 text (byte 0x{data[e.start]:02x})", filename="<stdin>"
            ) from None
    return read_text(path)


def configure_check(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE", help=".bt files ('-' for stdin)")
    parser.add_argument("--strict", action="store_true", help="treat warnings as problems (exit 1)")
    parser.add_argument("--tree", metavar="NAME", help="check with NAME as the root tree")
    parser.add_argument("-q", "--quiet", action="store_true", help="print errors only")
    add_vocab_option(parser)


def execute_check(args: argparse.Namespace) -> int:
    from btc.checker import check
    from btc.parser import parse

    vocabularies = vocabularies_from(args)
    problems = 0
    unreadable = 0
    for path in args.files:
        name = "<stdin>" if path == "-" else path
        try:
            text = _read(path)
        except BTError as e:
            print(e.render(), file=sys.stderr)
            unreadable += 1
            continue
        try:
            module = parse(text, filename=name)
        except BTError as e:  # malformed: unreadable input, exit 2 (docs/cli.md)
            print(e.render(), file=sys.stderr)
            unreadable += 1
            continue
        report = check(module, vocabularies, tree=args.tree)
        for d in report.diagnostics:
            if d.severity == "warning" and args.quiet:
                continue
            print(d.render(), file=sys.stderr)
        if report.errors or (args.strict and report.warnings):
            problems += 1
    if unreadable:
        return 2
    return 1 if problems else 0


def configure_fmt(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("files", nargs="+", metavar="FILE", help=".bt files ('-' for stdin)")
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("-i", "--in-place", action="store_true", help="rewrite the files")
    mode.add_argument(
        "--check", action="store_true", help="change nothing; exit 1 if a file would change"
    )
    mode.add_argument("--diff", action="store_true", help="print a diff of what would change")
    parser.add_argument(
        "--width", type=int, default=88, metavar="N", help="line width (default: 88)"
    )


def execute_fmt(args: argparse.Namespace) -> int:
    from btc.formatter import format as format_node
    from btc.parser import parse

    if args.width < 20:
        raise BTError(f"--width {args.width}: must be at least 20")
    changed = 0
    failed = 0
    for path in args.files:
        name = "<stdin>" if path == "-" else path
        try:
            text = _read(path)
            formatted = format_node(parse(text, filename=name), width=args.width)
        except BTError as e:
            print(e.render(), file=sys.stderr)
            failed += 1
            continue
        if formatted != text:
            changed += 1
        if args.check:
            if formatted != text:
                print(f"would reformat {name}", file=sys.stderr)
        elif args.diff:
            sys.stdout.writelines(
                difflib.unified_diff(
                    text.splitlines(True), formatted.splitlines(True), name, name + " (formatted)"
                )
            )
        elif args.in_place and path != "-":
            if formatted != text:
                try:
                    write_atomic(path, formatted)
                except BTError as e:  # report it and go on with the other files
                    print(e.render(), file=sys.stderr)
                    failed += 1
        else:
            sys.stdout.write(formatted)
    if failed:
        return 2
    if args.check and changed:
        return 1
    return 0
