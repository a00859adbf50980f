"""``btc play LEVEL --agent AGENT``: play a level with any agent, and record what it did.

    btc play lvl-4.txt --agent astar                        # the planning agent
    btc play lvl-4.txt --agent astar:2000 --gif out.gif     # ... with a node budget of 2000
    btc play gen.yaml@7 --agent keys:R*30,RJ*8,R*100        # a key script (or keys:@FILE)
    btc play testbed1.yaml --agent tree:examples/mario.bt --record demo.jsonl
    btc play testbed1.yaml --agent human --record me.jsonl  # a person at the terminal

``--record`` writes a demo file (docs/demos.md).  The loop is ``run_episode``'s (keys cleared,
the agent called with the context, the world stepped), so a tree plays here exactly as under
``btc run``; recording observes the conditions without changing the world, so it never changes
what the agent does.  Exit 0 when the episode was played, whatever its outcome; 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable
from typing import Any

from btc.stdlib.platformer.cli import _positive, add_episode_options
from btc.stdlib.platformer.engine import GAME_LOSE, GAME_RUNNING, GAME_WIN

from btc.errors import BTError
from btc.files import check_writable, read_text

__all__ = ["configure", "execute", "play", "make_agent", "AGENT_HELP"]

AGENT_HELP = (
    "astar[:BUDGET] (the planning agent, BUDGET node simulations per tick), keys:SCRIPT or "
    "keys:@FILE (a key script, e.g. R*30,RJ*8), tree:FILE (a .bt file), human (the keyboard)"
)


def play(
    agent: Any,
    level: Any,
    *,
    record: bool = False,
    max_ticks: int | None = None,
    on_tick: Callable[[Any, Any], None] | None = None,
) -> Any:
    """Play ``level`` with ``agent`` (``agent(ctx)`` sets ``ctx.keys``; ``agent.reset()`` if it
    has one, or a tree with ``.tick``) and return the
    :class:`~btc.stdlib.platformer.episode.EpisodeResult`, with its ``trace`` when ``record``.

    The same loop and result as :func:`~btc.stdlib.platformer.episode.run_episode`, and one
    more way to end: an agent raising :class:`~.agents.human.QuitGame` stops the episode there
    (a time-out).
    """
    from btc.stdlib.platformer.agents.human import QuitGame
    from btc.stdlib.platformer.context import observe
    from btc.stdlib.platformer.episode import Trace, _scorer, episode_result
    from btc.stdlib.platformer.vocabulary import PlatformerContext

    if hasattr(agent, "reset"):
        agent.reset()
    act = agent.tick if hasattr(agent, "tick") else agent
    world = level.world()
    ctx = PlatformerContext(world)
    start_x = world.start_x
    best_x = world.mario.x
    score = _scorer(level.fitness, world.exit_x - start_x)
    masks: list[int] = []
    keys_seen = bytearray()
    xs: list[float] = []
    ys: list[float] = []
    gammas: list[float] = []
    radius = level.radius
    limit = -1 if max_ticks is None else max_ticks
    while world.status == GAME_RUNNING and world.tick != limit:
        ctx.keys = 0
        mask = observe(ctx, radius) if record else 0
        try:
            act(ctx)
        except QuitGame:
            break
        world.step(ctx.keys)
        x = world.mario.x
        if x > best_x:
            best_x = x
        if record:
            masks.append(mask)
            keys_seen.append(ctx.keys)
            xs.append(x)
            ys.append(world.mario.y)
            status = world.status
            gammas.append(
                score(
                    best_x - start_x,
                    world.hits,
                    world.kills,
                    status == GAME_WIN,
                    status == GAME_LOSE,
                )
            )
        if on_tick is not None:
            on_tick(world, ctx)
    trace = None
    if record:
        trace = Trace(
            level.conditions, tuple(masks), bytes(keys_seen), tuple(xs), tuple(ys), tuple(gammas)
        )
    return episode_result(world, best_x - start_x, score, trace=trace)


def make_agent(spec: str, *, tick_seconds: float = 0.04, out: Any = None) -> tuple[Any, str]:
    """The agent of an ``--agent`` value, and its canonical name for a demo header
    (``astar`` -> ``astar:1000``, with the default budget made explicit).  Bad values raise a
    :class:`BTError` naming ``--agent``."""
    kind, colon, arg = spec.partition(":")
    if kind == "astar":
        from btc.stdlib.platformer.agents.astar import DEFAULT_BUDGET, AStarAgent

        budget = DEFAULT_BUDGET
        if colon:
            if not arg.isdigit() or not arg.isascii() or int(arg) < 1:
                raise BTError(
                    f"bad node budget {arg!r} (expected astar:N with N >= 1)", key="--agent"
                )
            budget = int(arg)
        return AStarAgent(budget), f"astar:{budget}"
    if kind == "keys" and colon:
        from btc.stdlib.platformer.agents.scripted import ScriptAgent
        from btc.stdlib.platformer.script import parse_script

        if arg.startswith("@"):
            path = arg[1:]
            text = read_text(path)
            return ScriptAgent(parse_script(" ".join(text.split()), filename=path)), spec
        return ScriptAgent(parse_script(arg, filename="--agent keys:")), spec
    if kind == "tree" and colon and arg:
        from btc.stdlib.platformer.cli import _load_tree

        return _load_tree(arg, record=False), spec
    if spec == "human":
        from btc.stdlib.platformer.agents.human import HumanAgent, TerminalKeys

        keys = TerminalKeys()
        view = out if out is not None else sys.stdout
        return HumanAgent(keys, out=view, tick_seconds=tick_seconds), "human"
    raise BTError(f"unknown agent {spec!r}; expected {AGENT_HELP}", key="--agent")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "level", metavar="LEVEL", help="a level.yaml, a framework .txt map, or GEN.yaml@SEED"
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
        "--tick-ms",
        type=_positive,
        default=40,
        metavar="MS",
        help="--agent human: milliseconds per tick (default 40, 25 ticks a second)",
    )


def execute(args: argparse.Namespace) -> int:
    from btc.stdlib.platformer.demo import write_demo
    from btc.stdlib.platformer.frames import FrameRecorder
    from btc.stdlib.platformer.levels import MODES, load_level, split_seed

    level_path, seed = split_seed(args.level)
    level = load_level(level_path, seed=seed)
    changes: dict[str, Any] = {}
    if args.mode is not None:
        changes["mode"] = MODES[args.mode]
    if args.time_limit is not None:
        changes["time_limit"] = args.time_limit
    if changes:
        level = level.replace(**changes)
    for path in (args.gif, args.record):
        if path:
            check_writable(path)
    human = args.agent == "human"
    # The human player's view goes to the terminal; the summary after it.
    agent, name = make_agent(args.agent, tick_seconds=args.tick_ms / 1000.0)

    ascii_out = None
    if args.ascii and not human:
        ascii_out = sys.stderr if args.json else sys.stdout
    recorder = FrameRecorder(gif=bool(args.gif), ascii_out=ascii_out, step=args.frame_step)
    watching = recorder.gif or recorder.ascii_out is not None

    started = time.perf_counter()
    if human:
        with agent.reader:  # the terminal in cbreak mode, restored after
            result = play(
                agent,
                level,
                record=bool(args.record),
                max_ticks=args.max_ticks,
                on_tick=recorder if watching else None,
            )
    else:
        result = play(
            agent,
            level,
            record=bool(args.record),
            max_ticks=args.max_ticks,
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
        from btc.stdlib.platformer.cli import _summary

        summary = _summary(result, level.name)
        if human and agent.controls.quit:
            summary = summary.replace("stopped at --max-ticks", "stopped: the player quit")
        print(summary)
        rate = result.ticks / seconds if seconds > 0 else 0.0
        print(f"  agent {name}, {rate:.0f} ticks/s")
        if args.gif:
            print(f"wrote {args.gif} ({len(recorder.frames)} frames)")
        if args.record:
            print(f"wrote {args.record} ({result.ticks} ticks)")
    return 0
