"""``btc play LEVEL --agent AGENT``: play a level with any agent, and record what it did.

    btc play lvl-4.txt --agent astar                        # the planning agent
    btc play lvl-4.txt --agent astar:2000 --gif out.gif     # ... with a node budget of 2000
    btc play gen.yaml@7 --agent keys:R*30,RJ*8,R*100        # a key script (or keys:@FILE)
    btc play testbed1.yaml --agent tree:examples/mario.bt --record demo.jsonl
    btc play testbed1.yaml --agent human --record me.jsonl  # a person at the terminal

The game is :func:`btc.stdlib.platformer.play.play`; ``--record`` writes a demo file
(docs/demos.md).  Exit 0 when the episode was played, whatever its outcome; 2 on bad input.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import sys
import time

from btc.stdlib.platformer.cli.options import add_episode_options, with_episode_options
from btc.stdlib.platformer.play import AGENT_HELP, PLAY_STALL_TICKS, make_agent, play
from btc.stdlib.platformer.play import summary as episode_summary

from btc.cli.common import ExitCode, positive_int
from btc.files import check_writable

__all__ = ["configure", "execute"]


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "level",
        metavar="LEVEL",
        help="a level.yaml, a framework .txt map, or GEN.yaml@SEED (the level syntax of btc "
        "learn and btc run, naming one level)",
    )
    parser.add_argument(
        "--agent", default="astar", metavar="AGENT", help=f"who plays (default astar): {AGENT_HELP}"
    )
    parser.add_argument(
        "--record", metavar="DEMO.jsonl", help="write a demo file of the episode (docs/demos.md)"
    )
    parser.add_argument("--json", action="store_true", help="print the result as one JSON object")
    add_episode_options(parser)
    parser.add_argument(
        "--stall-ticks",
        type=positive_int,
        metavar="N",
        help="end the episode as a stall when Mario has not advanced for N ticks (default "
        f"{PLAY_STALL_TICKS}; for --agent human only when given)",
    )
    parser.add_argument(
        "--tick-ms",
        type=positive_int,
        default=40,
        metavar="MS",
        help="--agent human: milliseconds per tick (default 40, 25 ticks a second)",
    )


def execute(args: argparse.Namespace) -> int:
    from btc.stdlib.platformer.demo import check_recordable, write_demo
    from btc.stdlib.platformer.frames import FrameRecorder
    from btc.stdlib.platformer.levels import expand_levels, load_level, split_seed

    from btc.cli.common import UsageError

    specs = expand_levels([args.level])  # the level syntax of btc run and btc learn
    if len(specs) != 1:
        raise UsageError(
            f"{args.level} names {len(specs)} levels; btc play plays one (btc run plays several)"
        )
    level_path, seed = split_seed(specs[0])
    level = load_level(level_path, seed=seed)
    level = with_episode_options(level, args)
    for path in (args.gif, args.record):
        if path:
            check_writable(path)
    if args.record:
        check_recordable(level, level_path)  # before the episode, not after it
    human = args.agent == "human"
    stall_ticks = args.stall_ticks
    if stall_ticks is None and not human:
        stall_ticks = PLAY_STALL_TICKS
    # The human player's view goes to the terminal; the summary after it.
    agent, name = make_agent(args.agent, tick_seconds=args.tick_ms / 1000.0)

    ascii_out = None
    if args.ascii and not human:
        ascii_out = sys.stderr if args.json else sys.stdout
    recorder = FrameRecorder(gif=bool(args.gif), ascii_out=ascii_out, step=args.frame_step)
    watching = recorder.gif or recorder.ascii_out is not None

    started = time.perf_counter()
    # The human player's terminal is in cbreak mode while the episode plays, restored after.
    with agent.reader if human else contextlib.nullcontext():
        result = play(
            agent,
            level,
            record=bool(args.record),
            max_ticks=args.max_ticks,
            stall_ticks=stall_ticks,
            on_tick=recorder if watching else None,
        )
    seconds = time.perf_counter() - started

    if args.gif:
        recorder.save(args.gif)
    if args.record:
        write_demo(
            args.record,
            level=level,
            level_path=level_path,
            seed=seed,
            agent=name,
            trace=result.trace,
            result=result,
        )
    if args.json:
        data = result.to_json()
        data["level"] = level.name
        data["agent"] = name
        nodes = getattr(agent, "nodes", None)
        if nodes is not None:
            data["nodes"] = nodes
        print(json.dumps(data))
    else:
        summary = episode_summary(result, level.name)
        if human and agent.controls.quit:
            summary = summary.replace("stopped at --max-ticks", "stopped: the player quit")
        print(summary)
        rate = result.ticks / seconds if seconds > 0 else 0.0
        print(f"  agent {name}, {rate:.0f} ticks/s")
        if args.gif:
            print(f"wrote {args.gif} ({len(recorder.frames)} frames)")
        if args.record:
            print(f"wrote {args.record} ({result.ticks} ticks)")
    return ExitCode.OK
