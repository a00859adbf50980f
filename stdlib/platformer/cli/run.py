"""``btc run TREE LEVEL...``: play platformer levels with a tree.

    btc run examples/mario.bt examples/testbed1.yaml            # a human summary
    btc run examples/mario.bt lvl-4.txt --json                  # one JSON object
    btc run examples/mario.bt examples/testbed2.yaml --trace    # + per-tick records (JSON)
    btc run examples/mario.bt examples/testbed2.yaml --gif out.gif --ascii
    btc run examples/mario.bt examples/testbed3.yaml@1-20       # 20 generated levels, a total

Levels are named as ``btc learn`` names them (files, globs, ``GEN.yaml@SEEDS``:
:func:`btc.stdlib.platformer.levels.expand_levels`); several levels print one summary each and
a total line (``--json``: a list of the objects).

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
    parser.add_argument(
        "levels",
        nargs="+",
        metavar="LEVEL",
        help="a level.yaml, a framework .txt map, a glob, or GEN.yaml@SEEDS (a generator level "
        "with each seed, e.g. gen.yaml@1-20); several levels are played one after the other",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print the result as one JSON object (a list of them for several levels)",
    )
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
    from btc.stdlib.platformer.levels import expand_levels, load_spec

    from btc.cli.common import UsageError

    specs = expand_levels(list(args.levels))
    several = len(specs) > 1 or len(args.levels) > 1
    if several and (args.gif or args.ascii):
        raise UsageError("--gif and --ascii show one episode; give one level")
    levels = [with_episode_options(load_spec(spec), args) for spec in specs]  # all checked first
    if args.gif:
        check_writable(args.gif)  # before the episode: no run is lost to a bad path

    tree = load_tree(args.tree, record=args.trace)
    results = [_play(tree, level, args) for level in levels]
    if args.json or args.trace:
        print(json.dumps(results if several else results[0]))
    elif several:
        won = sum(r["status"] == "win" for r in results)
        mean = sum(r["fitness"] for r in results) / len(results)
        print(f"won {won} of {len(results)} levels, mean fitness {mean:.4f}")
    return ExitCode.OK


def _play(tree: Any, level: Any, args: argparse.Namespace) -> dict[str, Any]:
    """Play one level; print its summary unless the output is JSON; its JSON object."""
    from btc.stdlib.platformer.episode import key_letters, run_episode
    from btc.stdlib.platformer.frames import FrameRecorder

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

    data = result.to_json()
    data["level"] = level.name
    data["tree"] = args.tree
    if args.trace:
        data["trace"] = records
    if not (args.json or args.trace):
        print(summary(result, level.name))
        if args.gif:
            print(f"wrote {args.gif} ({len(recorder.frames)} frames)")
    return data
