"""``btc plot RUN.jsonl -o CURVE.png``: draw the learning curve of a ``btc learn --log`` file
(:func:`btc.stdlib.learner.plot.draw_curve` draws it)."""

from __future__ import annotations

import argparse
import os

from btc.stdlib.learner.plot import PlotError, draw_curve, read_log

from btc.cli.common import ExitCode
from btc.files import check_writable, write_atomic

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("log", metavar="RUN.jsonl", help="a `btc learn --log` file")
    parser.add_argument("-o", "--output", required=True, metavar="CURVE.png", help="the picture")
    parser.add_argument("--title", default=None, help="title (default: the log's name)")


def execute(args: argparse.Namespace) -> int:
    if not str(args.output).lower().endswith(".png"):
        raise PlotError("the output must be a .png file", filename=args.output)
    check_writable(args.output)
    events = read_log(args.log)
    title = args.title or f"learning curve: {os.path.basename(args.log)}"
    write_atomic(args.output, draw_curve(events, title))
    return ExitCode.OK
