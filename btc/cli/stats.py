"""``btc stats PATH... [--json]``: node counts, depth, leaves used and subtree reuse
(:func:`btc.graph.stats` computes them).

    btc stats mario.bt
    btc stats examples/ --json       # a JSON list, one object per .bt file

One input prints one report (``--json``: one object); several inputs, or a folder, print one
report each, separated by a blank line (``--json``: a list of objects), and a summary line on
stderr (issue 14).
"""

from __future__ import annotations

import argparse
import json
import sys

from btc.cli.common import (
    ExitCode,
    Vocabularies,
    add_vocab_option,
    expand_inputs,
    load_module,
    missing_vocabularies,
    note,
    plural,
    print_error,
    several_inputs,
)
from btc.errors import BTError, Diagnostic
from btc.graph import format_stats, stats

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "files",
        nargs="+",
        metavar="PATH",
        help="a .bt file (or BehaviorTree.CPP .xml, btc .json), several, or folders of .bt files;"
        " '-' reads .bt source from stdin",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object (a list of them for several inputs)",
    )
    parser.add_argument(
        "--strict",
        action="store_true",
        help="a leaf whose kind is unknown (no vocabulary or # xml directive says) is an error"
        " (exit 1; the report is printed all the same)",
    )
    add_vocab_option(parser)


def execute(args: argparse.Namespace) -> int:
    several = several_inputs(args.files)
    inputs = expand_inputs(args.files)
    vocabularies = Vocabularies(args)
    results = []
    failed = problems = 0
    for item in inputs:
        try:
            module, base = load_module(item)
            vocabs = vocabularies.for_file(item.path)
            result = stats(module, vocabs, base_path=base)
        except BTError as e:
            if not several:
                raise
            if vocabularies.first_report(e):
                print_error(e)  # report it and go on with the other files
            failed += 1
            continue
        result["file"] = item.shown
        if result["unknown_leaves"]:
            why = missing_vocabularies(module, vocabs)
            _report_unknown(result["unknown_leaves"], item.shown, args.strict, why)
            problems += bool(args.strict)
        if not args.json:
            if results:
                sys.stdout.write("\n")
            sys.stdout.write(format_stats(result))
        results.append(result)
    if args.json:
        document = results if several else results[0]
        sys.stdout.write(json.dumps(document, indent=2, ensure_ascii=False) + "\n")
    if several:
        summary = f"{plural(len(results), 'file')} reported"
        if problems:
            summary += f", {problems} with leaves of unknown kind (--strict)"
        if failed:
            summary += f", {failed} could not be read"
        print(summary, file=sys.stderr)
    if failed:
        return ExitCode.ERROR
    return ExitCode.PROBLEMS if problems else ExitCode.OK


def _report_unknown(unknown: list[dict], filename: str, strict: bool, why: str) -> None:
    """Name each leaf whose kind nobody gives (counted as ``unknown``, not as an action)."""
    from btc.convert.xml.writer import GUESS_HINT

    for leaf in unknown:
        uses = f" ({leaf['uses']} uses)" if leaf["uses"] > 1 else ""
        message = (
            f"'{leaf['name']}' is in no vocabulary btc was given: counted as a leaf of unknown"
            f" kind{uses}"
        )
        diagnostic = Diagnostic(
            message,
            severity="error" if strict else "warning",
            filename=filename,
            line=leaf["line"],
            column=leaf["column"],
        )
        print(diagnostic.render(), file=sys.stderr)
    count = plural(len(unknown), "leaf", "leaves")
    note(f"{filename}: {count} of unknown kind{why}; {GUESS_HINT}")
