"""``btc run TREE LEVEL``: play a platformer level with a tree.

    btc run examples/mario.bt examples/testbed1.yaml            # a human summary
    btc run examples/mario.bt lvl-4.txt --json                  # one JSON object
    btc run examples/mario.bt examples/testbed2.yaml --trace    # + per-tick records (JSON)
    btc run examples/mario.bt examples/testbed2.yaml --gif out.gif --ascii

A bare framework ``.txt`` map plays with the defaults of ``levels.DEFAULTS`` (fire mode, 3000
ticks, radius 2).  Exit 0 when the episode was played, whatever its outcome; 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from btc.stdlib.platformer.cli.options import add_episode_options, with_episode_options
from btc.stdlib.platformer.play import load_tree, summary

from btc.cli.common import ExitCode, positive_int
from btc.files import check_writable

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("tree", metavar="TREE", help="a .bt file (it says 'import platformer')")
    parser.add_argument("level", metavar="LEVEL", help="a level.yaml or a framework .txt map")
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    parser.add_argument(
        "--trace",
        action="store_true",
        help="add per-tick records (x, y, keys, node statuses) to the JSON output",
    )
    add_episode_options(parser)
    parser.add_argument(
        "--stall-ticks",
        type=positive_int,
        metavar="N",
        help="end the episode when Mario has not advanced for N ticks",
    )


def execute(args: argparse.Namespace) -> int:
    from btc.stdlib.platformer.episode import key_letters, run_episode
    from btc.stdlib.platformer.frames import FrameRecorder
    from btc.stdlib.platformer.levels import load_level

    level = load_level(args.level)
    level = with_episode_options(level, args)
    if args.gif:
        check_writable(args.gif)  # before the episode: no run is lost to a bad path

    tree = load_tree(args.tree, record=args.trace)

    records: list[dict[str, Any]] = []
    ascii_out = (sys.stderr if args.json or args.trace else sys.stdout) if args.ascii else None
    recorder = FrameRecorder(gif=bool(args.gif), ascii_out=ascii_out, step=args.frame_step)

    def on_tick(world, ctx) -> None:
        if args.trace:
            mario = world.mario
            records.append(
                {
                    "tick": world.tick,
                    "x": mario.x,
                    "y": mario.y,
                    "keys": key_letters(ctx.keys),
                    "nodes": {node: status.value for node, status in tree.last_statuses.items()},
                }
            )
        if recorder.gif or recorder.ascii_out is not None:
            recorder(world, ctx)

    watching = args.trace or recorder.gif or recorder.ascii_out is not None
    result = run_episode(
        tree,
        level,
        max_ticks=args.max_ticks,
        stall_ticks=args.stall_ticks,
        on_tick=on_tick if watching else None,  # a plain run pays no per-tick callback
    )
    if args.gif:
        recorder.save(args.gif)

    if args.json or args.trace:
        data = result.to_json()
        data["level"] = level.name
        data["tree"] = args.tree
        if args.trace:
            data["trace"] = records
        print(json.dumps(data))
    else:
        print(summary(result, level.name))
        if args.gif:
            print(f"wrote {args.gif} ({len(recorder.frames)} frames)")
    return ExitCode.OK
