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
import os
import sys
from typing import Any

from btc.files import check_writable, read_text

__all__ = ["configure", "execute"]


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a number of at least 1, got {value}")
    return value


def add_episode_options(parser: argparse.ArgumentParser) -> None:
    """The options of an episode that ``btc run`` and ``btc play`` share: pictures, the tick
    limit, Mario's mode and the clock."""
    parser.add_argument("--gif", metavar="OUT.gif", help="write an animation of the episode")
    parser.add_argument("--ascii", action="store_true", help="print frames in the terminal")
    parser.add_argument(
        "--frame-step",
        type=_positive,
        default=2,
        metavar="N",
        help="draw one frame every N ticks for --gif and --ascii (default 2)",
    )
    parser.add_argument("--max-ticks", type=_positive, metavar="N", help="stop after N ticks")
    parser.add_argument(
        "--mode", choices=("small", "large", "fire"), help="Mario's starting mode (overrides)"
    )
    parser.add_argument(
        "--time-limit", type=_positive, metavar="TICKS", help="the game clock, in ticks"
    )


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
        type=_positive,
        metavar="N",
        help="end the episode when Mario has not advanced for N ticks",
    )


def execute(args: argparse.Namespace) -> int:
    from btc.stdlib.platformer.episode import key_letters, run_episode
    from btc.stdlib.platformer.frames import FrameRecorder
    from btc.stdlib.platformer.levels import MODES, load_level

    level = load_level(args.level)
    changes: dict[str, Any] = {}
    if args.mode is not None:
        changes["mode"] = MODES[args.mode]
    if args.time_limit is not None:
        changes["time_limit"] = args.time_limit
    if changes:
        level = level.replace(**changes)
    if args.gif:
        check_writable(args.gif)  # before the episode: no run is lost to a bad path

    tree = _load_tree(args.tree, record=args.trace)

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
        print(_summary(result, level.name))
        if args.gif:
            print(f"wrote {args.gif} ({len(recorder.frames)} frames)")
    return 0


def _load_tree(path: str, *, record: bool):
    """The compiled tree of ``path`` (or the recording interpreter, for ``--trace``)."""
    from btc.stdlib.platformer.vocabulary import vocabulary

    import btc

    text = read_text(path)
    module = btc.parse(text, filename=path)
    base = os.path.dirname(os.path.abspath(path))
    if record:
        from btc.interpreter import Interpreter

        return Interpreter(module, vocabularies=[vocabulary], base_path=base, record=True)
    return btc.compile(module, vocabularies=[vocabulary], filename=path, base_path=base)


def _summary(result, name: str) -> str:
    from btc.stdlib.platformer.episode import DEAD, TIMEOUT, WIN

    outcome = {WIN: "finished", DEAD: "died", TIMEOUT: "ran out of time"}[result.status]
    if result.stalled:
        outcome = "stalled (no progress for --stall-ticks)"
    elif result.status == TIMEOUT and result.time_left > 0:
        outcome = "stopped at --max-ticks"
    by = ", ".join(f"{k} {v}" for k, v in result.kills_by.items() if v)
    kills = f"{result.kills}" + (f" ({by})" if by else "")
    return (
        f"{name}: {outcome} after {result.ticks} ticks, fitness {result.fitness:.4f}\n"
        f"  distance {result.distance:.1f} px, kills {kills}, hurts {result.hurts}, "
        f"mode {result.mode}, time left {result.time_left} ticks, coins {result.coins}"
    )
