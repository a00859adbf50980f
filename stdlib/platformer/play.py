"""Playing a level with any agent, and recording what it did (``btc play``; its command is
:mod:`btc.stdlib.platformer.cli.play`).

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

import os
import sys
from collections.abc import Callable
from typing import Any

from btc.stdlib.platformer.engine import GAME_LOSE, GAME_RUNNING, GAME_WIN

from btc.errors import BTError
from btc.files import read_text

__all__ = ["play", "make_agent", "load_tree", "summary", "AGENT_HELP", "PLAY_STALL_TICKS"]

#: ``btc play --stall-ticks``'s default: an agent that has not got further for this many ticks
#: (12 s of game time) ends the episode as a stall.  The planning agent's longest stretch
#: without progress in an episode it won was 52 ticks on the 34 real levels of
#: ``bench/planner.py --set all`` (original/lvl-2, before it ducks under the passage) and 65 on
#: 20 more framework levels (ore/lvl-11); a stuck planner spends its whole node budget on every
#: tick, so a 3000-tick clock took minutes.
PLAY_STALL_TICKS = 300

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
    stall_ticks: int | None = None,
    on_tick: Callable[[Any, Any], None] | None = None,
) -> Any:
    """Play ``level`` with ``agent`` (``agent(ctx)`` sets ``ctx.keys``; ``agent.reset()`` if it
    has one, or a tree with ``.tick``) and return the
    :class:`~btc.stdlib.platformer.episode.EpisodeResult`, with its ``trace`` when ``record``.

    The same loop and result as :func:`~btc.stdlib.platformer.episode.run_episode` (with
    ``stall_ticks``, the episode ends as a stall once Mario's best x has not grown for that
    many ticks: a time-out with ``stalled=True``), and one more way to end: an agent raising
    :class:`~.agents.human.QuitGame` stops the episode there (a time-out).
    """
    from btc.stdlib.platformer.agents.human import QuitGame
    from btc.stdlib.platformer.context import perceive
    from btc.stdlib.platformer.episode import Trace, _scorer, episode_result
    from btc.stdlib.platformer.vocabulary import PlatformerContext

    if hasattr(agent, "reset"):
        agent.reset()
    act = agent.tick if hasattr(agent, "tick") else agent
    world = level.world()
    ctx = PlatformerContext(world)
    start_x = world.start_x
    best_x = world.mario.x
    best_tick = 0
    stalled = False
    score = _scorer(level.fitness, world.exit_x - start_x)
    masks: list[int] = []
    keys_seen = bytearray()
    xs: list[float] = []
    ys: list[float] = []
    gammas: list[float] = []
    radius, derived = level.radius, level.derived
    limit = -1 if max_ticks is None else max_ticks
    while world.status == GAME_RUNNING and world.tick != limit:
        ctx.keys = 0
        mask = perceive(ctx, radius, derived) if record else 0
        try:
            act(ctx)
        except QuitGame:
            break
        world.step(ctx.keys)
        x = world.mario.x
        if x > best_x:
            best_x = x
            best_tick = world.tick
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
        if stall_ticks is not None and world.tick - best_tick >= stall_ticks:
            if world.status == GAME_RUNNING:
                stalled = True
                break
    trace = None
    if record:
        trace = Trace(
            level.conditions, tuple(masks), bytes(keys_seen), tuple(xs), tuple(ys), tuple(gammas)
        )
    return episode_result(world, best_x - start_x, score, stalled=stalled, trace=trace)


def make_agent(spec: str, *, tick_seconds: float = 0.04, out: Any = None) -> tuple[Any, str]:
    """The agent of an ``--agent`` value, and its canonical name for a demo header
    (``astar`` -> ``astar:1000``, with the default budget made explicit).  Bad values raise a
    :class:`BTError` naming ``--agent``."""
    kind, colon, arg = spec.partition(":")
    if kind == "astar":
        from btc.stdlib.platformer.agents.astar import DEFAULT_BUDGET, AStarAgent

        budget = DEFAULT_BUDGET
        if colon:
            # (at most 18 digits: 4,300 would be beyond int(); any budget that large is endless)
            if not arg.isdigit() or not arg.isascii() or len(arg) > 18 or int(arg) < 1:
                shown = arg if len(arg) <= 30 else arg[:27] + "..."
                raise BTError(
                    f"bad node budget {shown!r} (expected astar:N with 1 <= N < 10**18)",
                    key="--agent",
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
        return load_tree(arg, record=False), spec
    if spec == "human":
        from btc.stdlib.platformer.agents.human import HumanAgent, TerminalKeys

        keys = TerminalKeys()
        view = out if out is not None else sys.stdout
        return HumanAgent(keys, out=view, tick_seconds=tick_seconds), "human"
    import difflib

    close = difflib.get_close_matches(kind, ["astar", "keys", "tree", "human"], n=1, cutoff=0.6)
    hint = f" (did you mean {close[0] + colon + arg!r}?)" if close and close[0] != kind else ""
    raise BTError(f"unknown agent {spec!r}{hint}; expected {AGENT_HELP}", key="--agent")


def load_tree(path: str, *, record: bool):
    """The compiled tree of the ``.bt`` file ``path``, which imports ``platformer`` (or, with
    ``record``, the interpreter that records every node's status, for ``btc run --trace``)."""
    from btc.stdlib.platformer.vocabulary import vocabulary

    import btc
    from btc.parser import parse_file

    module = parse_file(path)  # a symlink out of its folder: errors quote nothing of it
    base = os.path.dirname(os.path.abspath(path))
    if record:
        from btc.interpreter import Interpreter

        return Interpreter(module, vocabularies=[vocabulary], base_path=base, record=True)
    return btc.compile(module, vocabularies=[vocabulary], filename=path, base_path=base)


def summary(result, name: str) -> str:
    """The human summary ``btc run`` and ``btc play`` print of an episode result."""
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
