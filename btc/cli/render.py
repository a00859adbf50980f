"""``btc render PATH... -o OUT``: pictures of trees (:mod:`btc.render` draws them).

    btc render mario.bt -o mario.svg --highlight run.json --tick 120
    btc render examples/ -o pictures/          # pictures/NAME.svg for each .bt file
    btc render mario.bt -o - --format dot      # DOT text on standard output

One input keeps ``-o FILE`` (the extension picks the format) or ``-o -``; several inputs, or a
folder, need ``-o DIR/`` and get one picture each, named after the input (issue 14).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from btc.cli.common import (
    ExitCode,
    UsageError,
    Vocabularies,
    add_vocab_option,
    expand_inputs,
    is_folder_output,
    load_module,
    make_folders,
    output_paths,
    plural,
    print_error,
    several_inputs,
    write_stdout,
)
from btc.errors import BTError
from btc.files import check_writable, read_text
from btc.render import FORMATS, load_statuses, picture, render, to_dot

__all__ = ["configure", "execute"]

#: The format of ``-o DIR/`` and ``-o -`` when ``--format`` does not say.
DEFAULT_FORMAT = "svg"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "files",
        nargs="+",
        metavar="PATH",
        help="a .bt file (or BehaviorTree.CPP .xml, btc .json), several, or folders of .bt files;"
        " '-' reads .bt source from stdin",
    )
    parser.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help="the picture (OUT.dot, OUT.svg, OUT.png or OUT.pdf), '-' for stdout, or a folder"
        " (DIR/: one picture per input, needed for several inputs)",
    )
    parser.add_argument(
        "--format",
        choices=FORMATS,
        help=f"the picture format for -o DIR/ and -o - (default {DEFAULT_FORMAT}; with -o FILE"
        " the extension decides)",
    )
    parser.add_argument("--tree", metavar="NAME", help="draw this tree (and the trees it uses)")
    parser.add_argument(
        "--expand", action="store_true", help="draw referenced trees in place instead of linking"
    )
    parser.add_argument(
        "--highlight",
        metavar="RUN.json",
        help="colour nodes by the status they returned: a replay file (btc.trace.Recorder) or"
        " the output of 'btc run --json --trace'",
    )
    parser.add_argument(
        "--tick", type=int, metavar="K", help="the tick to show with --highlight (default: last)"
    )
    add_vocab_option(parser)


def execute(args: argparse.Namespace) -> int:
    if args.tick is not None and args.highlight is None:
        raise UsageError("--tick needs --highlight RUN.json")
    output = os.fspath(args.output)
    named = output != "-" and not is_folder_output(output)
    if named and args.format is not None:
        ext = Path(output).suffix.lower().lstrip(".")
        if ext != args.format:
            raise UsageError(
                f"--format {args.format} and -o {output} disagree; the extension of -o FILE "
                "is the format"
            )
    fmt = args.format or DEFAULT_FORMAT
    several = several_inputs(args.files)
    inputs = expand_inputs(args.files)
    targets = output_paths(inputs, output, fmt, several=several)
    if not named and output != "-":
        make_folders(targets)
    for target in targets:
        if target != "-":
            check_writable(target)  # every output before any work: exit 2 at once
    vocabularies = Vocabularies(args)
    statuses = None
    if args.highlight is not None:
        statuses = load_statuses(
            read_text(args.highlight), args.tick, filename=os.fspath(args.highlight)
        )
    failed = 0
    for item, target in zip(inputs, targets, strict=True):
        try:
            module, base = load_module(item)
            options = dict(
                tree=args.tree,
                expand=args.expand,
                statuses=statuses,
                base_path=base,
                vocabularies=vocabularies.for_file(item.path),
            )
            if target == "-":
                write_stdout(
                    to_dot(module, **options) if fmt == "dot" else picture(module, fmt, **options)
                )
            else:
                render(module, target, **options)
        except BTError as e:
            if not several:
                raise
            if vocabularies.first_report(e):
                print_error(e)  # report it and go on with the other files
            failed += 1
    if several:
        summary = f"{plural(len(inputs) - failed, 'picture')} written to {output}"
        if failed:
            summary += f", {failed} could not be drawn"
        print(summary, file=sys.stderr)
    return ExitCode.ERROR if failed else ExitCode.OK
