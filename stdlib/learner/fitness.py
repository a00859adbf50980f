"""Fitness evaluation: what the learner spends its time on.

Three things make it cheap (the paper, section on the learning setup, evaluates every candidate
by replaying the level from the start):

* an **exact cache** keyed by ``(simplify(canonical(tree)), level index)``: the engine is
  deterministic, AST nodes are hashable and equal exactly when they print the same, and both
  rewrites only turn a tree into one that ticks identically — :func:`~.antibloat.simplify`: a
  reactive control of one child is that child, nested reactive controls of one kind are one
  control; ``Task.canonical`` (optional; the platformer's): a stateless tree of actions that
  always succeeds is the set of keys it presses — so neither a tree nor a trivially different
  spelling of it is simulated twice on a level;
* **early termination** of hopeless episodes: ``run_episode(..., stall_ticks=N)`` stops an
  episode once Mario's best x has not improved for N ticks (:data:`DEFAULT_STALL_TICKS`);
* **parallel workers** (``multiprocessing``, ``forkserver`` context where available, else
  ``spawn``): each batch of cache misses is submitted in order and the results are collected in
  submission order, so the number of workers never changes a result.  A ``backend``
  (:class:`~.cluster.Backend`, e.g. a Dask cluster's) replaces the pool, on the same terms.

Several levels are aggregated by the **mean γ** over the levels.  Every level's γ is below 1
unless the level is won, so the mean is 1 exactly when every level is won.

The anti-bloat pass also needs the *usage* of a tree (which statuses each node returned on the
ticks of its episode): ``Task.record`` plays an episode recording them (the platformer's: from
the engine's condition masks, or with the compiled tree built with ``trace=True``; both record
what the reference interpreter ``btc.interpreter.Interpreter(record=True)`` records).  A recorded
episode is a real simulation and counts as one.

A :class:`Task` says how one episode is played.  The platformer's is
``btc.stdlib.platformer.task.PlatformerTask`` (the game's part lives with the game; this module
never imports it); tests use small fake tasks with the same interface.
"""

from __future__ import annotations

import multiprocessing
import signal
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

from btc import ast
from btc.ast import Import, Leaf, Module, Node, TreeDef

from .antibloat import memoized, simplify

__all__ = [
    "DEFAULT_STALL_TICKS",
    "Outcome",
    "Trace",
    "Task",
    "BudgetSpent",
    "Budget",
    "Evaluator",
    "module_importing",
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
    #: Ticks actually simulated to get this outcome, when fewer than ``ticks`` (an episode
    #: resumed from a checkpoint) or more (checkpoints of T recorded first); -1: ``ticks``.
    simulated: int = -1

    @property
    def cost(self) -> int:
        """Ticks simulated for this outcome."""
        return self.ticks if self.simulated < 0 else self.simulated


@dataclass(frozen=True)
class Trace:
    """Per-tick record of one episode, for the τ window (DESIGN.md §7 step 2).

    ``xs[t]`` is Mario's x and ``masks[t]`` the condition values the tree saw at tick t, as an
    int bitmask over ``conditions`` (bit i is ``conditions[i]``); ``died`` tells how it ended.
    ``effects[t]`` is what the tree did to the world at tick t (the platformer: the keys it
    pressed), comparable with ``Task.effect``; empty when the task does not say.
    """

    xs: tuple[float, ...]
    masks: tuple[int, ...]
    conditions: tuple[Leaf, ...]
    died: bool
    outcome: Outcome
    effects: tuple[Any, ...] = ()
    #: What ended the episode, in words ("fell into a gap", "killed by an enemy", ...), when
    #: the task can tell; the learner reports it where it is stuck.
    cause: str = ""


class Task(Protocol):
    """How episodes are played: one picklable object, sent to the workers once."""

    @property
    def n_levels(self) -> int: ...

    def actions(self) -> list[Leaf]: ...

    def run(self, node: Node | None, level: int) -> Outcome: ...

    def trace(self, node: Node | None, level: int) -> Trace: ...

    # Optional (the anti-bloat pass's free removals need both):
    #   record(node, level) -> (Outcome, {address: status bits})  -- the node usage of an episode
    #   effectful(node) -> bool  -- may ticking this one node (not its children) change the world
    # Optional (lets the learner skip candidates that provably play like T):
    #   effect(node) -> hashable | None  -- what a stateless, always-SUCCESS tree does when ticked
    # Optional (btc learn --cluster):
    #   shippable() -> Task  -- the copy sent to remote workers (e.g. with its levels loaded)


def module_importing(node: Node, vocabulary: str = "platformer") -> Module:
    """A bare node as the tree ``main`` of a module that imports ``vocabulary`` (what
    :func:`btc.parser.as_module` does, plus the ``import``, so the module checks on its own)."""
    return Module(imports=[Import(vocabulary)], trees=[TreeDef("main", node)])


def canonical(
    node: Node,
    effect: Callable[[Node], Any],
    spell: Callable[[Any], list[Leaf]],
    union: Callable[[Any, Any], Any],
    memo: dict[int, tuple[Node, Node]] | None = None,
) -> Node:
    """``node`` with every action tree written in one fixed way.

    ``effect(tree)`` is what a stateless tree that always succeeds does when ticked (None when
    that is not so); ``spell(effect)`` the action leaves that do it, in a fixed order.  A
    subtree with an effect becomes its spelling (one leaf, or a ``sequence``); inside a reactive
    ``sequence``, a run of consecutive children with effects becomes one spelling of their
    union (all of them are ticked, all succeed, in any order).  On every tick the result
    returns the same statuses and does the same to the world as ``node``, so it plays
    identically.  (A run does not extend over a condition: ``sequence(jump, c, right)`` presses
    jump even when c fails.)

    ``memo`` (``id(subtree) -> (subtree, result)``, kept by the caller) rewrites each shared
    subtree once (as :func:`~.antibloat.simplify`'s).
    """

    def group(pressed: Any) -> Node:
        leaves = spell(pressed)
        return leaves[0] if len(leaves) == 1 else ast.Sequence(leaves)

    def walk(n: Node) -> Node:
        pressed = effect(n)
        if pressed is not None:
            return group(pressed)
        if not n.children:
            return n
        children = [visit(c) for c in n.children]
        if isinstance(n, ast.Sequence) and not n.memory:
            merged: list[Node] = []
            run: Any = None
            for child in children:
                e = effect(child)
                if e is None:
                    if run is not None:
                        merged.append(group(run))
                        run = None
                    merged.append(child)
                else:
                    run = e if run is None else union(run, e)
            if run is not None:
                merged.append(group(run))
            children = merged
        if len(children) == len(n.children) and all(
            a is b for a, b in zip(children, n.children, strict=True)
        ):
            return n
        return n.with_children(children)

    visit = memoized(walk, memo)
    return visit(node)


#: The process pool plays a batch only when it has at least this many episodes per worker, and
#: the pool or a cluster a traced batch only when it has at least TRACE_BATCH episodes: below
#: that the round trips cost more than the episodes, above all for traces (every tick's x,
#: conditions and keys, pickled back).  Issue 22, measured on notch/lvl-900 with 2 workers:
#: traced batches of 2-63 episodes took 1.4-4.5x their time in the parent, and the whole run
#: with --workers 2 0.95x the episodes per second of --workers 1 (now 1.2x).  Where a batch is
#: played never changes the result.
POOL_BATCH = 2
TRACE_BATCH = 256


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


def _worker_run(job: tuple[Node | None, int, Any]) -> Outcome:
    node, level, resume = job
    if resume is None:
        return _WORKER_TASK.run(node, level)
    return _WORKER_TASK.run(node, level, resume)


def _worker_trace(job: tuple[Node | None, int, Any]) -> Trace:
    node, level, resume = job
    if resume is None:
        return _WORKER_TASK.trace(node, level)
    return _WORKER_TASK.trace(node, level, resume)


def _worker_record(job: tuple[Node | None, int, Any]) -> tuple[Outcome, dict[tuple[int, ...], int]]:
    node, level, _ = job
    return _WORKER_TASK.record(node, level)


class Evaluator:
    """Fitness of candidate trees over all levels of a task, with cache, budget and workers.

    Counters: ``episodes`` (real simulations, trace and usage replays included),
    ``cache_hits``, ``ticks`` (ticks simulated).  ``preload`` entries (from a checkpoint) are
    trusted results of earlier simulations: their first use counts as an episode, exactly as in
    the run that simulated them, so a resumed run reports the same counts as an uninterrupted
    one.  :meth:`same_as` enters outcomes known without a simulation (a tree that provably plays
    like another); they are never counted as episodes and never written to a checkpoint.
    """

    def __init__(
        self,
        task: Task,
        *,
        workers: int = 1,
        budget: Budget | None = None,
        clock: Any = time.monotonic,
        elapsed_offset: float = 0.0,
        backend: Any = None,
    ) -> None:
        self.task = task
        #: Plays the batches instead of the process pool (a :class:`~.cluster.Backend`).
        self.backend = backend
        self.workers = max(1, int(workers))
        self.budget = budget or Budget()
        self.cache: dict[tuple[Node | None, int], Outcome] = {}
        self.preloaded: set[tuple[Node | None, int]] = set()
        self.derived: set[tuple[Node | None, int]] = set()
        #: (exact tree, level) -> usage of that episode (addresses of the tree as given).
        self.usages: dict[tuple[Node | None, int], dict[tuple[int, ...], int]] = {}
        self.episodes = 0
        self.cache_hits = 0
        self.ticks = 0
        self._keys: dict[Node, Node] = {}
        #: The receptive fields of the traces kept, one tuple each (:meth:`_interned`).
        self._fields: dict[tuple[Leaf, ...], tuple[Leaf, ...]] = {}
        #: Subtree memos of :meth:`key`'s rewrites (``id -> (subtree, result)``): candidates
        #: share T's subtrees, so each is rewritten once (issue 22).
        self._memo: dict[int, tuple[Node, Node]] = {}
        self._memo_canonical: dict[int, tuple[Node, Node]] = {}
        self._memo_flat: dict[int, tuple[Node, Node]] = {}
        canonical = getattr(task, "canonical", None)
        self._canonical_memo = canonical is not None and "memo" in _parameters(canonical)
        #: Trees recorded on every level -> the union of their usage, in recording order.
        self._recorded: dict[Node, dict[tuple[int, ...], int]] = {}
        #: (cache key, level) -> the trace of that episode, for episodes played with
        #: ``trace=True`` (or proved equal to one) since :meth:`forget_traces`.
        self.traces: dict[tuple[Node | None, int], Trace] = {}
        #: (tree, level) -> (T, tick): the tree plays like the stateless T before that tick
        #: (set by the learner for rule candidates), so its episode may resume from T's
        #: checkpoints (``Task.run(..., resume=)``; tasks without checkpoints ignore it).
        self.resume: dict[tuple[Node | None, int], tuple[Node, int]] = {}
        #: The levels that count (a curriculum's current set): fitness is the mean γ over
        #: them, and outcomes lists are in this order.  All levels unless :meth:`set_active`.
        self.active: list[int] = list(range(task.n_levels))
        self._bases_counted: set[tuple[Node, int]] = set()
        #: The level that refuted the last :meth:`fitness_at_least` (it is tried first).
        self._refuter: int | None = None
        self._clock = clock
        self._start = clock() - elapsed_offset
        self._pool: Any = None

    # -- lifecycle -----------------------------------------------------------------------------

    def __enter__(self) -> Evaluator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self.backend is not None:
            self.backend.close()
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

    @property
    def can_record(self) -> bool:
        """Whether the task can record node usage (the anti-bloat pass's free removals)."""
        return hasattr(self.task, "record") and hasattr(self.task, "effectful")

    def key(self, node: Node | None) -> Node | None:
        """The cache key of a tree: its simplified form, after the task's ``canonical`` rewrite
        if it has one (both tick identically, see the module docstring)."""
        if node is None:
            return None
        key = self._keys.get(node)
        if key is None:
            if len(self._keys) > 65536:  # bound memory on long runs
                self._keys.clear()
            canonical = getattr(self.task, "canonical", None)
            if len(self._memo) > 200_000:
                self._memo.clear()
                self._memo_canonical.clear()
                self._memo_flat.clear()
            key = simplify(node, self._memo)
            if canonical is not None:  # on the flat form, so runs of actions are seen whole
                if self._canonical_memo:
                    key = canonical(key, memo=self._memo_canonical)
                else:
                    key = canonical(key)
                key = simplify(key, self._memo_flat)
            self._keys[node] = key
        return key

    def preload(self, entries: Iterable[tuple[Node | None, int, Outcome]]) -> None:
        for node, level, outcome in entries:
            key = (self.key(node), level)
            if key not in self.cache:
                self.cache[key] = outcome
                self.preloaded.add(key)

    def entries(self) -> list[tuple[Node | None, int, Outcome]]:
        """Every simulated outcome, for a checkpoint (outcomes from :meth:`same_as` are left
        out: a resumed run derives them again at the same point)."""
        return [(n, lv, o) for (n, lv), o in self.cache.items() if (n, lv) not in self.derived]

    def set_active(self, levels: Iterable[int]) -> None:
        """Count only ``levels`` from now on (in that order)."""
        self.active = list(levels)
        self._recorded.clear()  # usages over another set of levels

    def check_budget(self) -> None:
        if self.budget.spent(self.episodes, self.elapsed):
            raise BudgetSpent()

    # -- evaluation ----------------------------------------------------------------------------

    def _simulate(
        self, jobs: list[tuple[Node | None, int]], record: bool, trace: bool = False
    ) -> list[Any]:
        """Play ``jobs`` in submission order (on the workers when there are several)."""
        hinted = [(node, level, self.resume.get((node, level))) for node, level in jobs]
        for _, level, hint in hinted:
            if hint is not None and (hint[0], level) not in self._bases_counted:
                # T's episode with checkpoints, played once per process before resuming.
                self._bases_counted.add((hint[0], level))
                base = self.cache.get((self.key(hint[0]), level))
                self.ticks += base.ticks if base is not None else 0
        # A small traced batch is played here: its traces cost more to send back than to make.
        here = trace and len(jobs) < TRACE_BATCH
        if self.backend is not None and len(jobs) > 1 and not here:
            return self.backend.map("record" if record else "trace" if trace else "run", hinted)
        if self.workers > 1 and not here and len(jobs) >= POOL_BATCH * self.workers:
            chunk = max(1, len(jobs) // (4 * self.workers))
            worker = _worker_record if record else _worker_trace if trace else _worker_run
            return self._get_pool().map(worker, hinted, chunksize=chunk)
        play = self.task.record if record else self.task.trace if trace else self.task.run
        return [
            play(node, level) if hint is None or record else play(node, level, hint)
            for node, level, hint in hinted
        ]

    def _store(
        self,
        jobs: list[tuple[Node | None, int]],
        results: list[Any],
        record: bool,
        trace: bool = False,
    ):
        for (node, level), result in zip(jobs, results, strict=True):
            if record:
                outcome, usage = result
                self.usages[(node, level)] = usage
                if node is not None:
                    self._complete_usage(node)
            elif trace:
                outcome = result.outcome
                self.traces[(self.key(node), level)] = result = self._interned(result)
            else:
                outcome = result
            key = (self.key(node), level)
            self.cache[key] = outcome
            self.preloaded.discard(key)
            self.derived.discard(key)
            self.episodes += 1
            self.ticks += outcome.cost
            self.resume.pop((node, level), None)

    def _interned(self, trace: Trace) -> Trace:
        """``trace`` with the one ``conditions`` tuple of its level: a trace from a worker
        arrives with a fresh copy, and the learner's lookups of its leaves then compare
        instead of finding them by identity (issue 22: most of ``--workers 2``'s parent)."""
        kept = self._fields.setdefault(trace.conditions, trace.conditions)
        return trace if kept is trace.conditions else replace(trace, conditions=kept)

    def outcomes(
        self,
        nodes: Sequence[Node | None],
        *,
        enforce_budget: bool = True,
        record: bool = False,
        trace: bool = False,
        levels: Sequence[int] | None = None,
    ):
        """Per node, the list of its outcomes on every active level, or on ``levels``
        (simulating cache misses).

        With ``record``, cache misses are simulated by :meth:`Task.record` and their usage is
        kept; a preloaded outcome is then simulated again at its first use (counted once, as
        its first use always is), so a resumed run has the same usages at the same points.
        ``trace`` does the same with :meth:`Task.trace`, keeping the traces in ``traces``."""
        resimulate = record or trace
        if enforce_budget:
            self.check_budget()
        if levels is None:
            levels = self.active
        jobs: list[tuple[Node | None, int]] = []
        queued: set[tuple[Node | None, int]] = set()
        for node in nodes:
            k = self.key(node)
            for level in levels:
                key = (k, level)
                if key in queued:
                    self.cache_hits += 1
                elif key in self.cache:
                    if key in self.preloaded:
                        if resimulate:
                            queued.add(key)
                            jobs.append((node, level))
                            continue
                        self.preloaded.discard(key)
                        self.episodes += 1
                        self.ticks += self.cache[key].cost
                    else:
                        self.cache_hits += 1
                else:
                    queued.add(key)
                    jobs.append((node, level))
        if jobs:
            self._store(jobs, self._simulate(jobs, record, trace), record, trace)
        return [[self.cache[(self.key(node), level)] for level in levels] for node in nodes]

    def fitness(
        self,
        nodes: Sequence[Node | None],
        *,
        enforce_budget: bool = True,
        record: bool = False,
        trace: bool = False,
    ) -> list[float]:
        """Mean γ over the levels, per node (1 exactly when every level is won)."""
        return [
            aggregate(per_level)
            for per_level in self.outcomes(
                nodes, enforce_budget=enforce_budget, record=record, trace=trace
            )
        ]

    def fitness_at_least(
        self, node: Node | None, threshold: float, *, record: bool = False
    ) -> float:
        """``node``'s fitness when it is at least ``threshold``; otherwise a value below
        ``threshold`` (an upper bound of the fitness), found without playing every level.

        γ is at most 1 on a level (:func:`aggregate`), so once the levels played leave the mean
        below ``threshold`` even if every level left were won, the rest are not played: a
        branch-and-bound cut, exact for any test ``fitness >= threshold``.  The levels go in
        groups of 1, 2, 4, ... (fixed sizes, so the episodes played never depend on the
        workers), and the level that refuted the last candidate goes first (the "killer"
        heuristic of game-tree search: the next candidate is most often refuted where the last
        one was).  What is played is cached like any evaluation."""
        levels = self.active
        order = sorted(levels, key=lambda lv: lv != self._refuter)
        total, done, group = 0.0, 0, 1
        while done < len(order):
            chunk = order[done : done + group]
            outcomes = self.outcomes([node], record=record, levels=chunk)[0]
            done += len(chunk)
            total += sum(o.fitness for o in outcomes)
            bound = (total + (len(order) - done)) / len(order)
            # The margin keeps the cut conservative against rounding (the exact figure below
            # sums in another order): a candidate that ties is always played out.
            if bound < threshold - 1e-9:
                self._refuter = min(
                    chunk, key=lambda lv: (self.cache[(self.key(node), lv)].fitness, lv)
                )
                return bound
            group *= 2
        key = self.key(node)
        return aggregate([self.cache[(key, lv)] for lv in levels])  # the exact figure

    def _complete_usage(self, node: Node) -> None:
        if node in self._recorded:
            return
        levels = self.active
        if all((node, level) in self.usages for level in levels):
            total: dict[tuple[int, ...], int] = {}
            for level in levels:
                for address, bits in self.usages[(node, level)].items():
                    total[address] = total.get(address, 0) | bits
            self._recorded[node] = total

    def usage(self, node: Node) -> dict[tuple[int, ...], int]:
        """The usage of ``node`` over all levels (the union of the status bits per address),
        recording the episodes not recorded yet (each a real, counted simulation)."""
        jobs = [(node, lv) for lv in self.active if (node, lv) not in self.usages]
        if jobs:
            self._store(jobs, self._simulate(jobs, True), True)
        return self._recorded[node]

    def recorded(self) -> list[tuple[Node, dict[tuple[int, ...], int]]]:
        """``(tree, usage)`` for every tree recorded on all levels, the newest first."""
        return list(reversed(self._recorded.items()))

    def same_as(
        self, node: Node | None, like: Node | None, levels: Iterable[int] | None = None
    ) -> None:
        """Record that ``node`` plays every level (or those of ``levels``) exactly as ``like``
        does (proved, e.g. by the anti-bloat pass): its outcomes there are ``like``'s, with no
        simulation."""
        k, k_like = self.key(node), self.key(like)
        for level in range(self.task.n_levels) if levels is None else levels:
            key, source = (k, level), (k_like, level)
            if key not in self.cache and source in self.cache and source not in self.preloaded:
                self.cache[key] = self.cache[source]
                self.derived.add(key)
                if source in self.traces:  # the same episode, so the same trace
                    self.traces[key] = self.traces[source]

    def trace_of(self, node: Node | None, level: int) -> Trace | None:
        """The kept trace of ``node``'s episode on ``level``, if it was played with a trace."""
        return self.traces.get((self.key(node), level))

    def forget_traces(self) -> None:
        """Drop the kept traces and the resume hints (both are of one T, one rule's search)."""
        self.traces.clear()
        self.resume.clear()

    def trace(self, node: Node | None, level: int) -> Trace:
        """``node``'s trace on ``level``: the kept one if its episode was played with a trace
        (or proved equal to one), else a replay (one real episode)."""
        key = (self.key(node), level)
        kept = self.traces.get(key)
        if kept is not None and key in self.cache and key not in self.preloaded:
            return kept
        trace = self.task.trace(node, level)
        self.episodes += 1
        self.ticks += trace.outcome.cost
        key = (self.key(node), level)
        self.cache.setdefault(key, trace.outcome)
        self.preloaded.discard(key)  # a trace is a first use too
        return trace


def _parameters(function: Callable[..., Any]) -> Any:
    """The parameter names of ``function`` (a task's optional hooks may predate a keyword)."""
    import inspect

    try:
        return inspect.signature(function).parameters
    except (TypeError, ValueError):
        return {}


def aggregate(outcomes: Sequence[Outcome]) -> float:
    """The fitness of a tree over several levels: the mean γ (1 only if every level is won)."""
    return sum(o.fitness for o in outcomes) / len(outcomes)


def tree_size(node: Node | None) -> int:
    """Nodes of a bare tree body (0 for the empty tree)."""
    return 0 if node is None else ast.size(node)


def __getattr__(name: str) -> Any:
    # The platformer's task lived here before it moved to the platformer package: the old
    # names still work, imported on first use (PEP 562), so this module never imports the game.
    if name == "PlatformerTask":
        from btc.stdlib.platformer.task import PlatformerTask

        return PlatformerTask
    if name == "action_keys":
        from btc.stdlib.platformer.vocabulary import ACTION_KEYS

        return lambda: ACTION_KEYS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
