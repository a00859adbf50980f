"""The language verbs of the CLI: ``btc check`` and ``btc fmt``.

``btc check PATH...`` parses and checks every file and prints each problem as
``FILE:LINE:COL: error: MESSAGE`` with the line and a caret; exit 0 when clean, 1 when problems
were found (``--strict`` counts warnings too), 2 when a file cannot be read or does not parse.
``--output-format json`` prints one JSON document instead (schema in docs/cli.md).

``btc fmt PATH...`` prints the canonical formatting of one input; ``-i`` rewrites the files in
place (atomically, only those that change), ``--check`` changes nothing and exits 1 if any file
would change, ``--diff`` shows what would change (with ``--check``: and exits 1, as black does).
``-`` reads standard input.  A directory stands for the ``*.bt`` files under it, as in ruff and
black (issue 14); both verbs end with a summary line on stderr.
"""

from __future__ import annotations

import argparse
import difflib
import json
import os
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


def expand_paths(paths: list[str]) -> list[str]:
    """The files that ``paths`` stand for: a directory gives the ``*.bt`` files under it,
    recursively and sorted, skipping hidden folders (``.git``, ``.venv``), as ruff and black do
    (issue 14).  Other paths, ``-`` and missing files included, stay as given, so that reading
    them reports the error.  A file named twice is checked once; ``-`` may be named once."""
    files: list[str] = []
    seen: set[str] = set()
    for path in paths:
        if path != "-" and os.path.isdir(path):
            found = []
            for folder, subfolders, names in os.walk(path):
                subfolders[:] = sorted(d for d in subfolders if not d.startswith("."))
                found.extend(os.path.join(folder, n) for n in names if n.endswith(".bt"))
            if not found:
                print(f"btc: warning: no .bt files in {path}", file=sys.stderr)
            batch = sorted(found)
        else:
            if path == "-" and "-" in seen:
                raise BTError("'-' (standard input) can be given only once")
            batch = [path]
        for f in batch:
            key = f if f == "-" else os.path.normpath(f)
            if key not in seen:
                seen.add(key)
                files.append(f)
    return files


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def _record(e: BTError, kind: str, filename: str) -> dict:
    """One diagnostic of ``check --output-format json`` (docs/cli.md gives the schema)."""
    return {
        "file": e.filename or filename,
        "line": e.line,
        "column": e.column,
        "end_column": e.end_column,
        "key": e.key,
        "severity": e.severity,
        "kind": kind,
        "message": e.message,
    }


def configure_check(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "files",
        nargs="+",
        metavar="PATH",
        help=".bt files, or folders of them (searched recursively); '-' for stdin",
    )
    parser.add_argument("--strict", action="store_true", help="treat warnings as problems (exit 1)")
    parser.add_argument(
        "--tree", metavar="NAME", help="check with NAME as the root tree (exit 2 if no such tree)"
    )
    parser.add_argument(
        "-q", "--quiet", action="store_true", help="print errors only (no warnings, no summary)"
    )
    parser.add_argument(
        "--output-format",
        choices=("text", "json"),
        default="text",
        help="text (default: on stderr) or json (one document on stdout, see docs/cli.md)",
    )
    add_vocab_option(parser)


def execute_check(args: argparse.Namespace) -> int:
    from btc.checker import check
    from btc.errors import BTSyntaxError
    from btc.parser import parse

    vocabularies = vocabularies_from(args)
    as_json = args.output_format == "json"
    records: list[dict] = []
    paths = expand_paths(args.files)
    problems = 0
    unreadable = 0

    def emit(e: BTError, kind: str, name: str) -> None:
        if as_json:
            records.append(_record(e, kind, name))
        else:
            print(e.render(), file=sys.stderr)

    for path in paths:
        name = "<stdin>" if path == "-" else path
        try:
            text = _read(path)
        except BTError as e:
            emit(e, "input", name)
            unreadable += 1
            continue
        try:
            module = parse(text, filename=name)
        except BTError as e:  # malformed: unreadable input, exit 2 (docs/cli.md)
            emit(e, "syntax" if isinstance(e, BTSyntaxError) else "input", name)
            unreadable += 1
            continue
        if args.tree is not None and args.tree not in {t.name for t in module.trees}:
            # A root the file does not define is a usage error (exit 2), not a finding (issue 14).
            trees = ", ".join(t.name for t in module.trees) or "none"
            emit(
                BTError(f"--tree {args.tree}: no such tree (the trees are {trees})", filename=name),
                "usage",
                name,
            )
            unreadable += 1
            continue
        report = check(module, vocabularies, tree=args.tree)
        for d in report.diagnostics:
            if d.severity == "warning" and args.quiet:
                continue
            emit(d, "check", name)
        if report.errors or (args.strict and report.warnings):
            problems += 1
    code = 2 if unreadable else 1 if problems else 0
    if as_json:
        document = {
            "version": 1,
            "files": [("<stdin>" if p == "-" else p) for p in paths],
            "diagnostics": records,
            "summary": {
                "files": len(paths),
                "with_problems": problems,
                "not_checked": unreadable,
                "exit_code": code,
            },
        }
        sys.stdout.write(json.dumps(document, indent=2) + "\n")
    if not args.quiet:
        summary = f"{_plural(len(paths), 'file')} checked, {problems} with problems"
        if unreadable:
            summary += f", {unreadable} not checked"
        print(summary, file=sys.stderr)
    return code


def configure_fmt(parser: argparse.ArgumentParser) -> None:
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


def execute_fmt(args: argparse.Namespace) -> int:
    from btc.formatter import format as format_node
    from btc.parser import parse

    if args.width < 20:
        raise BTError(f"--width {args.width}: must be at least 20")
    if args.check and args.in_place:
        raise BTError("-i and --check cannot be used together (--check changes nothing)")
    printing = not (args.in_place or args.check or args.diff)
    if printing and (len(args.files) > 1 or any(p != "-" and os.path.isdir(p) for p in args.files)):
        # black never prints several files to stdout either; unnamed concatenated outputs are
        # no use to anyone (issue 14).
        raise BTError(
            "several inputs: give one file to print its formatting, or use -i (rewrite), "
            "--check or --diff"
        )
    paths = expand_paths(args.files)
    changed = 0
    failed = 0
    for path in paths:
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
                    print(e.render(), file=sys.stderr)
                    failed += 1
        else:  # printing, or `-i -`: standard input has no file to rewrite (black prints it)
            sys.stdout.write(formatted)
    if args.check:
        # black's summary line: "2 files would be reformatted, 5 files would be left unchanged."
        parts = [
            f"{_plural(changed, 'file')} would be reformatted",
            f"{len(paths) - changed - failed} unchanged",
        ]
        if failed:
            parts.append(f"{failed} could not be formatted")
        print(", ".join(parts), file=sys.stderr)
    if failed:
        return 2
    if args.check and changed:
        return 1
    return 0
