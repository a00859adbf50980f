"""``btc check PATH...``: parse and check ``.bt`` files.

Every problem prints as ``FILE:LINE:COL: error: MESSAGE`` with the line and a caret; exit 0 when
clean, 1 when problems were found (syntax errors included; ``--strict`` counts warnings too),
2 when a file cannot be read.  ``--output-format json`` prints one JSON document instead (schema in
docs/cli.md).  A directory stands for the ``*.bt`` files under it, as in ruff and black (issue
14); ``-`` reads standard input; the last line on stderr is a summary.
"""

from __future__ import annotations

import argparse
import json
import sys

from btc.cli.common import (
    ExitCode,
    Vocabularies,
    add_vocab_option,
    expand_paths,
    plural,
    print_error,
    read_input,
)
from btc.errors import BTError

__all__ = ["configure", "execute"]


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


def configure(parser: argparse.ArgumentParser) -> None:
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


def execute(args: argparse.Namespace) -> int:
    from btc.checker import check
    from btc.errors import BTSyntaxError
    from btc.parser import parse, unquoted

    vocabularies = Vocabularies(args)
    as_json = args.output_format == "json"
    records: list[dict] = []
    paths = expand_paths(args.files)
    problems = 0
    unreadable = 0

    def emit(e: BTError, kind: str, name: str) -> None:
        if not vocabularies.first_report(e):
            return  # the files under one bad settings file report it once
        if as_json:
            records.append(_record(e, kind, name))
        else:
            print_error(e)

    for path in paths:
        name = "<stdin>" if path == "-" else path
        try:
            text = read_input(path)
        except BTError as e:
            emit(e, "input", name)
            unreadable += 1
            continue
        try:
            module = parse(text, filename=name)
        except BTError as e:
            # A syntax error is a problem found (exit 1), as in ruff; input that is not text
            # at all is unreadable (exit 2, docs/cli.md).
            e = e if path == "-" else unquoted(e, path)
            syntax = isinstance(e, BTSyntaxError)
            emit(e, "syntax" if syntax else "input", name)
            if syntax:
                problems += 1
            else:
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
        try:
            vocabs = vocabularies.for_file(path)
        except BTError as e:  # a settings file btc cannot use: this file is not checked
            emit(e, "settings", name)
            unreadable += 1
            continue
        report = check(module, vocabs, tree=args.tree)
        for d in report.diagnostics:
            if d.severity == "warning" and args.quiet:
                continue
            emit(d, "check", name)
        if report.errors or (args.strict and report.warnings):
            problems += 1
    code = ExitCode.ERROR if unreadable else ExitCode.PROBLEMS if problems else ExitCode.OK
    if as_json:
        document = {
            "version": 1,
            "files": [("<stdin>" if p == "-" else p) for p in paths],
            "diagnostics": records,
            "summary": {
                "files": len(paths),
                "with_problems": problems,
                "not_checked": unreadable,
                "exit_code": int(code),
            },
        }
        sys.stdout.write(json.dumps(document, indent=2) + "\n")
    if not args.quiet:
        summary = f"{plural(len(paths), 'file')} checked, {problems} with problems"
        if unreadable:
            summary += f", {unreadable} not checked"
        print(summary, file=sys.stderr)
    return code
