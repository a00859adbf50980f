"""``btc convert PATH... -o OUT``: between ``.bt``, BehaviorTree.CPP ``.xml`` and ``.json``
(:mod:`btc.convert` converts).

    btc convert nav.xml -o nav.bt              # formats by extension
    btc convert trees/ -o xml/ --to xml        # xml/NAME.xml for each .bt file under trees/
    btc convert - --from xml -o - --to bt      # a filter: XML on stdin, .bt on stdout

One input keeps ``-o FILE`` or ``-o -``; several inputs, or a folder, need ``-o DIR/`` and get
one output each, named after the input (issue 14).
"""

from __future__ import annotations

import argparse
import os
import sys
import warnings
from pathlib import Path

from btc.ast import Module
from btc.cli.common import (
    ExitCode,
    UsageError,
    Vocabularies,
    add_vocab_option,
    expand_inputs,
    is_folder_output,
    make_folders,
    missing_vocabularies,
    note,
    output_paths,
    plural,
    print_error,
    read_input,
    several_inputs,
    write_stdout,
)
from btc.convert import FORMATS, converted, format_of, load, loads
from btc.errors import BTError, Diagnostic
from btc.files import check_writable, write_atomic

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "files",
        nargs="+",
        metavar="PATH",
        help="the files to read (IN.bt, IN.xml or IN.json), or folders of .bt files; '-' for"
        " stdin (--from says its format)",
    )
    parser.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT",
        help="the file to write (OUT.bt, OUT.xml or OUT.json), '-' for stdout, or a folder"
        " (DIR/: one file per input, needed for several inputs; with --to)",
    )
    parser.add_argument(
        "--to",
        choices=FORMATS,
        help="the output format for -o DIR/ and -o - (with -o FILE the extension decides)",
    )
    parser.add_argument(
        "--from",
        dest="from_",
        choices=FORMATS,
        metavar="FORMAT",
        help="the format of standard input: bt (default), xml or json",
    )
    parser.add_argument(
        "--strict",
        action="store_true",
        help="a leaf whose kind or port names must be guessed (no vocabulary or # xml directive"
        " says) is an error: that file is not written (exit 1)",
    )
    add_vocab_option(parser)


def execute(args: argparse.Namespace) -> int:
    from btc.convert.xml import BTXMLWarning
    from btc.convert.xml.model import gc_paused
    from btc.convert.xml.writer import GUESS_HINT

    output = os.fspath(args.output)
    if output == "-" or is_folder_output(output):
        if args.to is None:
            where = "standard output" if output == "-" else f"the folder {output}"
            raise UsageError(f"writing to {where} needs --to bt, --to xml or --to json")
        fmt = args.to
    else:
        fmt = format_of(output, "output")
        if args.to is not None and args.to != fmt:
            raise UsageError(
                f"--to {args.to} and -o {output} disagree; the extension of -o FILE is the format"
            )
    if args.from_ is not None and "-" not in args.files:
        # A file's format is its extension; an option that would silently do nothing is refused.
        raise UsageError("--from is the format of standard input; it needs '-' among the inputs")
    several = several_inputs(args.files)
    inputs = expand_inputs(args.files)
    targets = output_paths(inputs, output, fmt, several=several)
    if output != "-" and is_folder_output(output):
        make_folders(targets)
    for target in targets:
        if target != "-":
            check_writable(target)  # every output before any work: exit 2 at once
    vocabularies = Vocabularies(args)
    failed = problems = 0
    for item, target in zip(inputs, targets, strict=True):
        guesses: list = []
        try:
            with warnings.catch_warnings(record=True) as caught:
                warnings.simplefilter("always", BTXMLWarning)
                try:
                    # one file's objects are made once and freed together: no cyclic
                    # collection in between (issue 13, bench/README.md)
                    vocabs = vocabularies.for_file(item.path)
                    with gc_paused():
                        text, module = _convert_one(
                            item.path, target, fmt, args.from_ or "bt", vocabs, guesses.append
                        )
                finally:
                    _hand_on(caught, BTXMLWarning, item.shown)
            # Export never loses silently (issue 24): each guessed node type is named.
            for guess in guesses:
                print(guess.diagnostic(args.strict).render(), file=sys.stderr)
            if guesses:
                why = missing_vocabularies(module, vocabs)
                note(
                    f"{item.shown}: {plural(len(guesses), 'node type')} guessed{why}; {GUESS_HINT}"
                )
            if guesses and args.strict:
                problems += 1
                continue  # nothing written: the output would hold the guesses
            if target == "-":
                write_stdout(text)
            else:
                write_atomic(target, text)
        except BTError as e:
            if not several:
                raise
            if vocabularies.first_report(e):
                print_error(e)  # report it and go on with the other files
            failed += 1
    if several:
        summary = f"{plural(len(inputs) - failed - problems, 'file')} converted to {output}"
        if problems:
            summary += f", {problems} not written (guessed leaves, --strict)"
        if failed:
            summary += f", {failed} could not be converted"
        print(summary, file=sys.stderr)
    if failed:
        return ExitCode.ERROR
    return ExitCode.PROBLEMS if problems else ExitCode.OK


def _convert_one(
    path: str, target: str, fmt: str, stdin_format: str, vocabularies, guessed
) -> tuple[str, Module]:
    """The converted text of the input ``path``, and its module; ``guessed`` is told of each
    guess."""
    if path == "-":
        module = loads(read_input("-"), stdin_format, "<stdin>", base_path=Path.cwd())
        base = Path.cwd()
    else:
        module = load(path)
        base = Path(path).parent
    source = "<stdin>" if path == "-" else path
    shown_target = "<stdout>" if target == "-" else target
    text = converted(
        module,
        fmt,
        vocabularies,
        source=source,
        target=shown_target,
        base_path=base,
        guessed=guessed,
    )
    return text, module


def _hand_on(caught: list[warnings.WarningMessage], ours: type[Warning], filename: str) -> None:
    """Print the converter's warnings as the checker prints its own, headed by the file they
    concern (``FILE: warning: ...``); hand any other warning on as it came."""
    for w in caught:
        if issubclass(w.category, ours):
            warning = Diagnostic(str(w.message), severity="warning", filename=filename)
            print(warning.render(), file=sys.stderr)
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
