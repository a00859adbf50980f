"""``btc fmt PATH...``: canonical formatting.

Prints the canonical formatting of one input; ``-i`` rewrites the files in place (atomically,
only those that change), ``--check`` changes nothing and exits 1 if any file would change,
``--diff`` shows what would change (with ``--check``: and exits 1, as black does).  ``-`` reads
standard input.  A directory stands for the ``*.bt`` files under it, as in ruff and black (issue
14); ``--check`` ends with a summary line on stderr.
"""

from __future__ import annotations

import argparse
import difflib
import sys

from btc.cli.common import (
    ExitCode,
    UsageError,
    expand_paths,
    plural,
    print_error,
    read_input,
    several_inputs,
)
from btc.errors import BTError
from btc.files import write_atomic

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "files",
        nargs="+",
        metavar="PATH",
        help=".bt files, or folders of them with -i/--check/--diff; '-' for stdin",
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
    mode.add_argument("--diff", action="store_true", help="print a diff of what would change")
    parser.add_argument(
        "--width", type=int, default=88, metavar="N", help="line width (default: 88)"
    )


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
    paths = expand_paths(args.files)
    changed = 0
    failed = 0
    for path in paths:
        name = "<stdin>" if path == "-" else path
        try:
            text = read_input(path)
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
    if args.check and changed:
        return ExitCode.PROBLEMS
    return ExitCode.OK
