"""Fitness evaluation: what the learner spends its time on.

Three things make it cheap (the paper, section on the learning setup, evaluates every candidate
by replaying the level from the start):

* an **exact cache** keyed by ``(tree, level index)``: the engine is deterministic and AST nodes
  are hashable and equal exactly when they print the same, so a tree is never simulated twice on
  a level;
* **early termination** of hopeless episodes: ``run_episode(..., stall_ticks=N)`` stops an
  episode once Mario's best x has not improved for N ticks (:data:`DEFAULT_STALL_TICKS`);
* **parallel workers** (``multiprocessing``, ``forkserver`` context where available, else
  ``spawn``): each batch of cache misses is submitted in order and the results are collected in
  submission order, so the number of workers never changes a result.

Several levels are aggregated by the **mean γ** over the levels.  Every level's γ is below 1
unless the level is won, so the mean is 1 exactly when every level is won.

A :class:`Task` says how one episode is played.  :class:`PlatformerTask` plays the
``btc.stdlib.platformer`` engine; tests use small fake tasks with the same interface.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from btc import ast
from btc.ast import Import, Leaf, Module, Node, TreeDef

__all__ = [
    "DEFAULT_STALL_TICKS",
    "Outcome",
    "Trace",
    "Task",
    "PlatformerTask",
    "BudgetSpent",
    "Budget",
    "Evaluator",
    "as_module",
]

#: Ticks without progress after which an episode is cut short: 1.8 s of game time (the
#: framework's clock runs 30 ms per tick, MECHANICS.md §1), long enough to wait out an enemy's
#: walk cycle, short enough that a Mario stuck at a pipe costs 60 ticks, not 3000.
DEFAULT_STALL_TICKS = 60


@dataclass(frozen=True)
class Outcome:
    """The summary of one episode that the learner needs (and the cache keeps)."""

    fitness: float
    won: bool
    ticks: int
    status: str = ""
    distance: float = 0.0


@dataclass(frozen=True)
class Trace:
    """Per-tick record of one episode, for the τ window (DESIGN.md §7 step 2).

    ``xs[t]`` is Mario's x and ``masks[t]`` the condition values the tree saw at tick t, as an
    int bitmask over ``conditions`` (bit i is ``conditions[i]``); ``died`` tells how it ended.
    """

    xs: tuple[float, ...]
    masks: tuple[int, ...]
    conditions: tuple[Leaf, ...]
    died: bool
    outcome: Outcome


class Task(Protocol):
    """How episodes are played: one picklable object, sent to the workers once."""

    @property
    def n_levels(self) -> int: ...

    def actions(self) -> list[Leaf]: ...

    def run(self, node: Node | None, level: int) -> Outcome: ...

    def trace(self, node: Node | None, level: int) -> Trace: ...


def as_module(node: Node, vocabulary: str = "platformer") -> Module:
    """Wrap a bare node as a one-tree module that imports ``vocabulary``."""
    return Module(imports=[Import(vocabulary)], trees=[TreeDef("main", node)])


def _idle(ctx: Any) -> None:
    """The empty tree: presses nothing."""


class PlatformerTask:
    """Episodes of the ``platformer`` engine on a list of level files.

    Levels are loaded lazily in each process from their paths (a worker receives the paths, not
    the parsed levels).  ``stall_ticks`` is passed to ``run_episode`` (early termination).
    """

    def __init__(
        self, paths: Sequence[str], *, stall_ticks: int | None = DEFAULT_STALL_TICKS
    ) -> None:
        self.paths = [os.fspath(p) for p in paths]
        self.stall_ticks = stall_ticks
        self._levels: list[Any] | None = None
        self._compiled: dict[Node, Any] = {}

    def __getstate__(self) -> dict[str, Any]:
        return {"paths": self.paths, "stall_ticks": self.stall_ticks}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["paths"], stall_ticks=state["stall_ticks"])

    @property
    def levels(self) -> list[Any]:
        if self._levels is None:
            from btc.stdlib.platformer import load_level

            self._levels = [load_level(p) for p in self.paths]
        return self._levels

    @property
    def n_levels(self) -> int:
        return len(self.paths)

    def actions(self) -> list[Leaf]:
        from btc.stdlib.platformer import vocabulary

        return vocabulary.instances("action")

    def conditions(self) -> list[Leaf]:
        """The receptive field's condition leaves (of the first level's radius)."""
        return list(self.levels[0].conditions)

    def _tree(self, node: Node | None) -> Any:
        if node is None:
            return _idle
        tree = self._compiled.get(node)
        if tree is None:
            from btc.stdlib.platformer import vocabulary

            import btc

            tree = btc.compile(as_module(node), vocabularies=[vocabulary])
            if len(self._compiled) > 4096:  # the learner's working set is small; bound memory
                self._compiled.clear()
            self._compiled[node] = tree
        else:
            tree.reset()
        return tree

    def _play(self, node: Node | None, level: int, trace: bool):
        from btc.stdlib.platformer import run_episode

        return run_episode(
            self._tree(node), self.levels[level], trace=trace, stall_ticks=self.stall_ticks
        )

    @staticmethod
    def _outcome(result: Any) -> Outcome:
        return Outcome(
            fitness=float(result.fitness),
            won=result.status == "win",
            ticks=int(result.ticks),
            status=str(result.status),
            distance=float(result.distance),
        )

    def run(self, node: Node | None, level: int) -> Outcome:
        return self._outcome(self._play(node, level, False))

    def trace(self, node: Node | None, level: int) -> Trace:
        result = self._play(node, level, True)
        xs, masks = _trace_columns(result.trace)
        return Trace(
            xs=xs,
            masks=masks,
            conditions=tuple(self.levels[level].conditions),
            died=result.status == "dead",
            outcome=self._outcome(result),
        )


def _trace_columns(trace: Any) -> tuple[tuple[float, ...], tuple[int, ...]]:
    """``(xs, masks)`` from an EpisodeResult trace: a sequence of per-tick records (objects or
    dicts with ``x`` and ``conditions``), or an object with ``xs`` / ``conditions`` columns."""
    if hasattr(trace, "xs"):
        return tuple(trace.xs), tuple(int(m) for m in trace.conditions)
    xs, masks = [], []
    for record in trace:
        if isinstance(record, dict):
            xs.append(float(record["x"]))
            masks.append(int(record["conditions"]))
        else:
            xs.append(float(record.x))
            masks.append(int(record.conditions))
    return tuple(xs), tuple(masks)


class BudgetSpent(Exception):
    """Raised before a batch when the episode or time budget is used up."""


@dataclass
class Budget:
    """``episodes`` (real simulations, cache hits excluded) and/or ``seconds`` of wall time."""

    episodes: int | None = None
    seconds: float | None = None

    def spent(self, episodes: int, elapsed: float) -> bool:
        if self.episodes is not None and episodes >= self.episodes:
            return True
        return self.seconds is not None and elapsed >= self.seconds


# -- worker side ------------------------------------------------------------------------------

_WORKER_TASK: Any = None


def _worker_init(task: Task) -> None:
    global _WORKER_TASK
    # Ctrl-C is the parent's business: it writes the best tree and stops the pool.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _WORKER_TASK = task


def _worker_run(job: tuple[Node | None, int]) -> Outcome:
    node, level = job
    return _WORKER_TASK.run(node, level)


class Evaluator:
    """Fitness of candidate trees over all levels of a task, with cache, budget and workers.

    Counters: ``episodes`` (real simulations, trace replays included), ``cache_hits``,
    ``ticks`` (ticks simulated).  ``preload`` entries (from a checkpoint) are trusted results of
    earlier simulations: their first use counts as an episode, exactly as in the run that
    simulated them, so a resumed run reports the same counts as an uninterrupted one.
    """

    def __init__(
        self,
        task: Task,
        *,
        workers: int = 1,
        budget: Budget | None = None,
        clock: Any = time.monotonic,
        elapsed_offset: float = 0.0,
    ) -> None:
        self.task = task
        self.workers = max(1, int(workers))
        self.budget = budget or Budget()
        self.cache: dict[tuple[Node | None, int], Outcome] = {}
        self.preloaded: set[tuple[Node | None, int]] = set()
        self.episodes = 0
        self.cache_hits = 0
        self.ticks = 0
        self._clock = clock
        self._start = clock() - elapsed_offset
        self._pool: Any = None

    # -- lifecycle -----------------------------------------------------------------------------

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.terminate()
            self._pool.join()
            self._pool = None

    def _get_pool(self) -> Any:
        if self._pool is None:
            methods = multiprocessing.get_all_start_methods()
            ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
            self._pool = ctx.Pool(self.workers, initializer=_worker_init, initargs=(self.task,))
        return self._pool

    @property
    def elapsed(self) -> float:
        return self._clock() - self._start

    def preload(self, entries: Iterable[tuple[Node | None, int, Outcome]]) -> None:
        for node, level, outcome in entries:
            key = (node, level)
            if key not in self.cache:
                self.cache[key] = outcome
                self.preloaded.add(key)

    def check_budget(self) -> None:
        if self.budget.spent(self.episodes, self.elapsed):
            raise BudgetSpent()

    # -- evaluation ----------------------------------------------------------------------------

    def outcomes(self, nodes: Sequence[Node | None], *, enforce_budget: bool = True):
        """Per node, the list of its outcomes on every level (simulating cache misses)."""
        if enforce_budget:
            self.check_budget()
        levels = range(self.task.n_levels)
        misses: list[tuple[Node | None, int]] = []
        queued: set[tuple[Node | None, int]] = set()
        for node in nodes:
            for level in levels:
                key = (node, level)
                if key in queued:
                    self.cache_hits += 1
                elif key in self.cache:
                    if key in self.preloaded:
                        self.preloaded.discard(key)
                        self.episodes += 1
                        self.ticks += self.cache[key].ticks
                    else:
                        self.cache_hits += 1
                else:
                    queued.add(key)
                    misses.append(key)
        if misses:
            if self.workers > 1 and len(misses) > 1:
                chunk = max(1, len(misses) // (4 * self.workers))
                results = self._get_pool().map(_worker_run, misses, chunksize=chunk)
            else:
                results = [self.task.run(node, level) for node, level in misses]
            for key, outcome in zip(misses, results, strict=True):
                self.cache[key] = outcome
                self.episodes += 1
                self.ticks += outcome.ticks
        return [[self.cache[(node, level)] for level in levels] for node in nodes]

    def fitness(self, nodes: Sequence[Node | None], *, enforce_budget: bool = True) -> list[float]:
        """Mean γ over the levels, per node (1 exactly when every level is won)."""
        return [
            aggregate(per_level)
            for per_level in self.outcomes(nodes, enforce_budget=enforce_budget)
        ]

    def trace(self, node: Node | None, level: int) -> Trace:
        """Replay ``node`` on ``level`` recording the trace (one real episode)."""
        trace = self.task.trace(node, level)
        self.episodes += 1
        self.ticks += trace.outcome.ticks
        key = (node, level)
        self.cache.setdefault(key, trace.outcome)
        return trace


def aggregate(outcomes: Sequence[Outcome]) -> float:
    """The fitness of a tree over several levels: the mean γ (1 only if every level is won)."""
    return sum(o.fitness for o in outcomes) / len(outcomes)


def tree_size(node: Node | None) -> int:
    """Nodes of a bare tree body (0 for the empty tree)."""
    return 0 if node is None else ast.size(node)
