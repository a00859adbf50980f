"""Episodes: play a level with a tree and score it.

One tick = one game frame = one BT tick (DESIGN.md section 6)::

    keys = 0;  tree.tick(ctx);  world.step(keys)

until the game leaves RUNNING, ``max_ticks`` ticks have been played, or (``stall_ticks``) Mario's
best x has not improved for that many ticks: a hopeless episode ends early as a time-out with
``stalled=True``.

**Fitness** (the paper's gamma in [0, 1], 1 exactly when the level is completed)::

    gamma = 1                                                   on a win
    gamma = clamp(progress * (1 - hurt_penalty) ** hurts
                  * (1 - death_penalty * dead)
                  + kill_bonus * kills, 0, 1) * (1 - epsilon)          otherwise

with ``progress = distance / length``: ``distance`` = best x - start x (px), ``length`` = the
finish line's x - start x; ``hurts`` counts real hits (not the ones absorbed by invulnerability),
``dead`` is 1 when Mario died.  The weights come from the level's ``fitness:`` key
(:class:`~btc.stdlib.platformer.levels.FitnessWeights`); ``epsilon > 0`` keeps every non-win
below 1.

The penalties *scale* the progress instead of being subtracted from it, so that the fitness is
never flat where Mario makes progress: a subtracted death penalty clamps every early death to 0
(a gap at the start of a level gave every first candidate γ = 0 and the learner no direction),
while a scaled one still ranks two deaths by how far Mario got.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from btc.stdlib.platformer.context import Scorer as _Scorer
from btc.stdlib.platformer.context import play_episode
from btc.stdlib.platformer.engine import GAME_LOSE, GAME_RUNNING, GAME_TIME_OUT, GAME_WIN
from btc.stdlib.platformer.levels import MODE_NAMES, FitnessWeights, Level
from btc.stdlib.platformer.snapshot import snapshot
from btc.stdlib.platformer.vocabulary import PlatformerContext

__all__ = [
    "run_episode",
    "EpisodeResult",
    "Trace",
    "Checkpoint",
    "fitness",
    "KEY_LETTERS",
    "key_letters",
]

#: The trace script's key letters (LEFT, RIGHT, DOWN, SPEED, JUMP = bits 1, 2, 4, 8, 16).
KEY_LETTERS = "LRDSJ"

#: An episode's outcome (EpisodeResult.status): Mario reached the exit, died, or the time (or
#: the tick limit) ran out.  Not a tree's status (btc.Status), nor the world's (engine.GAME_*).
WIN = "win"
DEAD = "dead"
TIMEOUT = "timeout"
OUTCOMES = (WIN, DEAD, TIMEOUT)

#: The outcome of an episode the world's status ended (or a tick limit stopped: RUNNING).
_STATUS = {GAME_WIN: WIN, GAME_LOSE: DEAD, GAME_TIME_OUT: TIMEOUT, GAME_RUNNING: TIMEOUT}


def key_letters(keys: int) -> str:
    """``"RJ"`` for RIGHT|JUMP, ``"-"`` for no key (the traces' script syntax)."""
    return "".join(ch for i, ch in enumerate(KEY_LETTERS) if keys >> i & 1) or "-"


@dataclass(frozen=True)
class Trace:
    """Per-tick record of an episode; entry i describes tick i (0-based).

    ``conditions[i]`` is the bitmask of ``names`` observed **before** tick i (what the tree saw),
    ``keys[i]`` the keys the tree pressed, ``xs[i]``, ``ys[i]`` Mario's position and
    ``fitness[i]`` the fitness so far **after** the world stepped.
    """

    names: tuple  # tuple[Leaf, ...]: the level's receptive field, bit i = names[i]
    conditions: tuple[int, ...]
    keys: bytes
    xs: tuple[float, ...]
    ys: tuple[float, ...]
    fitness: tuple[float, ...]

    def __len__(self) -> int:
        return len(self.keys)

    def values(self, tick: int) -> dict[str, bool]:
        """The conditions of one tick by their source text (``"enemy(1, 0)"``)."""
        mask = self.conditions[tick]
        return {_leaf_text(leaf): bool(mask >> i & 1) for i, leaf in enumerate(self.names)}


def _leaf_text(leaf) -> str:
    return f"{leaf.name}({', '.join(map(repr, leaf.args))})" if leaf.args else leaf.name


@dataclass(frozen=True)
class EpisodeResult:
    """The outcome of one episode (MECHANICS.md section 8's measures, and gamma)."""

    status: str  # one of OUTCOMES
    fitness: float
    distance: float  # px: best x - start x
    ticks: int
    kills: int
    kills_by: dict[str, int]
    hurts: int
    mode: str  # "small" | "large" | "fire", at the end
    time_left: int  # ticks left on the clock
    stalled: bool = False
    coins: int = 0
    trace: Trace | None = field(default=None, compare=False, repr=False)

    def to_json(self) -> dict[str, Any]:
        """The result as JSON-ready data: status, fitness, distance, ticks, kills, hurts, mode,
        time_left, then kills_by, stalled and coins."""
        return {
            "status": self.status,
            "fitness": self.fitness,
            "distance": self.distance,
            "ticks": self.ticks,
            "kills": self.kills,
            "hurts": self.hurts,
            "mode": self.mode,
            "time_left": self.time_left,
            "kills_by": dict(self.kills_by),
            "stalled": self.stalled,
            "coins": self.coins,
        }


def fitness(
    weights: FitnessWeights,
    *,
    won: bool,
    dead: bool,
    distance: float,
    length: float,
    hurts: int,
    kills: int,
) -> float:
    """The paper's gamma, with the formula of this module's docstring."""
    return _scorer(weights, length)(distance, hurts, kills, won, dead)


def _make_scorer(weights: FitnessWeights, length: float) -> _Scorer:
    """:func:`fitness` for one level of ``length`` px, its constants bound (context.Scorer
    holds the formula; the compiled episode loop takes the object)."""
    inverse = 1.0 / length if length > 0 else 0.0
    scale = 1.0 - weights.epsilon
    return _Scorer(inverse, weights.hurt_penalty, weights.death_penalty, weights.kill_bonus, scale)


def _scorer(weights: FitnessWeights, length: float) -> Callable[..., float]:
    """``score(distance, hurts, kills, won, dead)``: :func:`fitness` for one level (the trace
    scores every tick)."""
    return _make_scorer(weights, length).score


@dataclass(frozen=True)
class Checkpoint:
    """An episode stopped before a tick: an exact copy of the world and the episode's own
    bookkeeping (best x so far and when), so that :func:`run_episode` can go on from there
    exactly as the uninterrupted episode would (the engine is deterministic)."""

    world: Any  # engine.World, never stepped (resuming steps a copy of it)
    best_x: float
    best_tick: int


def run_episode(
    tree: Any,
    level: Level,
    *,
    trace: bool = False,
    stall_ticks: int | None = None,
    max_ticks: int | None = None,
    on_tick: Callable[[Any, PlatformerContext], None] | None = None,
    start: Checkpoint | None = None,
    checkpoints: list[Checkpoint] | None = None,
    every: int = 25,
) -> EpisodeResult:
    """Play ``level`` with ``tree`` from the start and return the result.

    ``tree`` has ``.tick(ctx)`` and ``.reset()`` (a compiled :class:`btc.Tree` or an
    interpreter), or is a plain callable ``f(ctx)``.  ``on_tick(world, ctx)`` is called after
    every step (drawing frames, recording node statuses).

    ``start`` resumes an episode at a :class:`Checkpoint` (from tick ``start.world.tick``) instead
    of playing from tick 0: the result is the whole episode's, provided the ticks before the
    checkpoint are the ones ``tree`` would have played (the caller's proof; the learner's rule
    candidates play like T until their rule first fires).  With ``trace``, only the ticks from
    the checkpoint on are recorded.  ``checkpoints``, when given, receives a checkpoint before
    every ``every``-th tick of this episode.
    """
    if hasattr(tree, "tick"):
        if hasattr(tree, "reset"):
            tree.reset()
        tick = tree.tick
    elif callable(tree):
        tick = tree
    else:
        raise TypeError("run_episode needs a tree with .tick(ctx) or a callable f(ctx)")

    if start is None:
        world = level.world()
        best_x = world.mario.x
        best_tick = 0
    else:
        world = snapshot(start.world)
        best_x, best_tick = start.best_x, start.best_tick
    ctx = PlatformerContext(world)
    start_x = world.start_x
    scorer = _make_scorer(level.fitness, world.exit_x - start_x)
    score = scorer.score
    # masks, keys, xs, ys, gammas: filled in by the loop (compiled with the engine)
    recorded_lists: list[Any] | None = [[], bytearray(), [], [], []] if trace else None
    keep = None
    if checkpoints is not None:
        store = checkpoints

        def keep(w: Any, bx: float, bt: int) -> None:
            store.append(Checkpoint(snapshot(w), bx, bt))

    best_x, stalled = play_episode(
        world,
        ctx,
        tick,
        max_ticks if max_ticks is not None else -1,
        stall_ticks,
        on_tick,
        scorer,
        level.radius,
        recorded_lists,
        best_x,
        best_tick,
        keep,
        every,
        level.derived,
    )

    recorded = None
    if recorded_lists is not None:
        masks, keys_seen, xs, ys, gammas = recorded_lists
        recorded = Trace(
            level.conditions, tuple(masks), bytes(keys_seen), tuple(xs), tuple(ys), tuple(gammas)
        )
    return episode_result(world, best_x - start_x, score, stalled=stalled, trace=recorded)


def episode_result(
    world: Any,
    distance: float,
    score: Callable[..., float],
    *,
    stalled: bool = False,
    trace: Trace | None = None,
) -> EpisodeResult:
    """The :class:`EpisodeResult` of ``world`` as it stands, Mario having got ``distance`` px
    past the start at best; ``score`` is the level's :func:`_scorer` (every way of playing an
    episode — :func:`run_episode`, ``btc play``, the Gymnasium env — reports through this)."""
    status = _STATUS[world.status]
    return EpisodeResult(
        status=status,
        fitness=score(distance, world.hits, world.kills, status == WIN, status == DEAD),
        distance=distance,
        ticks=world.tick,
        kills=world.kills,
        kills_by=dict(world.kills_by),
        hurts=world.hits,
        mode=MODE_NAMES[world.mario.mode],
        time_left=max(0, world.time_left_ms) // 30,
        stalled=stalled,
        coins=world.coins,
        trace=trace,
    )
