"""The paper's learner, exactly as DESIGN.md §7 fixes it, and the pure-GP baseline.

Colledanchise, Parasuraman, Ögren, "Learning of Behavior Trees for Autonomous Agents" (IEEE
T-CIAIG 2018), section IV (the algorithm) — in btc's terms:

1. **T0**: each action alone is played from the start; the best one whose fitness beats the
   empty tree's is kept.  If none does, GP over small random trees (:mod:`gp_search`).
2. T is replayed with a trace on the first level it does not win; the **stall tick** (death, or
   τ ticks without progress) and the conditions that changed in the **τ window** before it give
   ``T_cond`` (:mod:`conditions`).
3. **T_acts**: every single action ``a`` is tried as ``fallback(sequence(T_cond, a), T)``; the best
   strict improvement is kept; if none, GP over small action subtrees for that slot.  btc adds
   two fall-backs for when that fails (docs/learning.md): *condition relaxation* (each single
   condition of T_cond with each action) and *earlier windows* (T_cond read with the window
   moved one τ earlier, up to ``retries`` times).  Per window the cheap greedy searches come
   before the GP searches; if nothing improves in any window, learning stops.
4. ``T ← fallback(sequence(T_cond, T_acts), T)``: the newest rule first; the top-level fallback is
   kept flat (the new rule is prepended to T's children) instead of nesting fallbacks.
5. Until γ = 1 or the budget is spent; then the **anti-bloat** pass (:mod:`antibloat`), which is
   not limited by the budget (its cost is bounded by the square of the tree size).

Ties always go to the first candidate in a fixed order (actions in vocabulary order, GP
individuals in population order), and every random choice comes from one ``random.Random(seed)``
consumed in program order, so a seed determines the result whatever the number of workers.
"""

from __future__ import annotations

import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from btc import ast, gp
from btc.ast import Decorator, Fallback, Leaf, Node
from btc.ast import Sequence as Seq

from .antibloat import anti_bloat
from .conditions import rule_conditions
from .fitness import BudgetSpent, Evaluator, Trace, aggregate, tree_size
from .gp_search import GPSettings, evolve

__all__ = ["Settings", "Result", "Learner", "compose"]

METHODS = ("greedy", "gp")


@dataclass(frozen=True)
class Settings:
    """What a learning run does (everything that changes the result; workers do not)."""

    method: str = "greedy"
    seed: int = 0
    tau: int = 10
    retries: int = 3
    max_rules: int = 40
    antibloat: bool = True
    #: GP for T0 and for a rule's action slot (small trees of actions).
    slot_gp: GPSettings = field(default_factory=GPSettings)
    #: GP for the pure-GP baseline (whole trees of actions, conditions and ``not``).
    full_gp: GPSettings = field(
        default_factory=lambda: GPSettings(
            population=40, generations=10_000, max_depth=6, max_size=30, init_depth=4
        )
    )

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}")
        if self.tau < 1:
            raise ValueError("tau must be at least 1")


@dataclass
class Result:
    tree: Node | None
    fitness: float
    per_level: list[float]
    size_before: int
    size_after: int
    rules: int
    complete: bool  # False when stopped by the budget or an interruption
    stopped_by: str = ""
    #: Episodes spent before the anti-bloat pass (learning proper).
    episodes_learning: int = 0


def compose(conditions: Sequence[Node], acts: Node, tree: Node | None) -> Node:
    """``fallback(sequence(T_cond, T_acts), T)``, flat: the rule's sequence absorbs a reactive
    ``acts`` sequence, and a reactive top-level fallback T absorbs the rule as its first child
    (both behaviour-preserving, DESIGN.md §3 semantics)."""
    if isinstance(acts, Seq) and not acts.memory:
        items = list(conditions) + list(acts.children)
    else:
        items = list(conditions) + [acts]
    rule = items[0] if len(items) == 1 else Seq(items)
    if tree is None:
        return rule
    if isinstance(tree, Fallback) and not tree.memory:
        return Fallback([rule, *tree.children])
    return Fallback([rule, tree])


Observer = Callable[[dict[str, Any]], None]


class Learner:
    """One learning run over an :class:`~.fitness.Evaluator`.

    ``observer`` receives one dict per evaluation batch (phase, rule, generation, best, mean,
    episodes, cache hits, ticks, elapsed) — the progress line and the ``--log`` file are built
    from it.  ``best`` / ``best_fitness`` always hold the best whole tree evaluated so far, so an
    interrupted run can still write something useful.
    """

    def __init__(
        self, evaluator: Evaluator, settings: Settings, *, observer: Observer | None = None
    ) -> None:
        self.evaluator = evaluator
        self.settings = settings
        self.observer = observer
        self.rng = random.Random(settings.seed)
        self.best: Node | None = None
        self.best_fitness = float("-inf")
        self.size_before = 0
        self.phase = "start"
        self.rule = 0
        self.generation = 0
        self.actions: list[Leaf] = list(evaluator.task.actions())
        self.action_prims = gp.primitives(self.actions)
        #: (T, level, T's trace there) while a rule is searched, when the task tells effects
        #: and T is stateless: the basis of :meth:`_skip_unchanged`.
        self._basis: tuple[Node, int, Trace] | None = None
        #: Rule candidates played with a trace against the current basis, as
        #: ``(must, must_not, candidate)``: further bases of :meth:`_skip_unchanged`.
        self._played: list[tuple[int, int, Node]] = []
        self._distinct: dict[int, tuple[tuple[int, Any], ...]] = {}
        self._keep: list[Trace] = []

    # -- evaluation with bookkeeping ------------------------------------------------------------

    def evaluate(
        self,
        trees: Sequence[Node | None],
        *,
        enforce_budget: bool = True,
        record: bool = False,
        trace: bool = False,
    ) -> list[float]:
        scores = self.evaluator.fitness(
            trees, enforce_budget=enforce_budget, record=record, trace=trace
        )
        for tree, score in zip(trees, scores, strict=True):
            if score > self.best_fitness:
                self.best, self.best_fitness = tree, score
        self._emit(scores)
        return scores

    def _emit(self, scores: Sequence[float]) -> None:
        if self.observer is None:
            return
        ev = self.evaluator
        self.observer(
            {
                "phase": self.phase,
                "rule": self.rule,
                "generation": self.generation,
                "batch": len(scores),
                "best": self.best_fitness,
                "mean": sum(scores) / len(scores) if scores else 0.0,
                "episodes": ev.episodes,
                "cache_hits": ev.cache_hits,
                "ticks": ev.ticks,
                "elapsed": ev.elapsed,
            }
        )

    def _gp(
        self,
        prims: gp.Primitives,
        settings: GPSettings,
        wrap: Callable[[Node], Node],
        threshold: float,
        conds: Sequence[Node] | None = None,
    ):
        def fitness_of(individuals: Sequence[Node]) -> list[float]:
            trees = [wrap(x) for x in individuals]
            if conds is None:
                return self.evaluate(trees)
            pairs = [(conds, x) for x in individuals]
            self._skip_unchanged(pairs, trees)
            scores = self.evaluate(trees, trace=True)
            self._remember(pairs, trees)
            return scores

        def on_generation(g: int, best: float, mean: float) -> None:
            self.generation = g + 1

        self.generation = 0
        result = evolve(
            prims,
            fitness_of,
            self.rng,
            settings,
            stop=lambda f: f > threshold,
            on_generation=on_generation,
        )
        self.generation = 0
        return result

    # -- the algorithm ---------------------------------------------------------------------------

    def run(self) -> Result:
        """Learn; stop at γ = 1, the budget, or ``max_rules``; prune; return the result."""
        stopped_by = "solved"
        tree: Node | None = None
        fitness = float("-inf")
        try:
            if self.settings.method == "gp":
                tree, fitness = self._pure_gp()
            else:
                tree, fitness, stopped_by = self._greedy()
            if fitness < 1.0 and stopped_by == "solved":
                stopped_by = "stuck"
        except BudgetSpent:
            stopped_by = "budget"
        # The best whole tree seen (T itself unless the budget cut a search short).
        if self.best_fitness > fitness or tree is None:
            tree, fitness = self.best, self.best_fitness
        return self.finish(tree, fitness, stopped_by)

    def finish(self, tree: Node | None, fitness: float, stopped_by: str) -> Result:
        self.size_before = tree_size(tree)
        episodes_learning = self.evaluator.episodes
        if tree is not None and self.settings.antibloat:
            self.phase = "anti-bloat"
            ev = self.evaluator
            # Candidates are played with the recording interpreter when the task can record:
            # an accepted candidate's usage then costs nothing more (its free removals follow).
            recording = ev.can_record
            tree, fitness = anti_bloat(
                tree,
                lambda trees: self.evaluate(trees, enforce_budget=False, record=recording),
                fitness=fitness,
                usage_of=ev.usage if recording else None,
                effectful=ev.task.effectful if recording else None,
                recorded=ev.recorded if recording else None,
                same_as=ev.same_as,
            )
        outcomes = self.evaluator.outcomes([tree], enforce_budget=False)[0]
        return Result(
            tree=tree,
            fitness=aggregate(outcomes),
            per_level=[o.fitness for o in outcomes],
            size_before=self.size_before,
            size_after=tree_size(tree),
            rules=self.rule,
            complete=stopped_by == "solved",
            stopped_by=stopped_by,
            episodes_learning=episodes_learning,
        )

    def _initial(self) -> tuple[Node | None, float]:
        self.phase = "T0"
        (empty,) = self.evaluate([None])
        # With traces: the first rule's trace of T0 is then already there.
        scores = self.evaluate(self.actions, trace=True)
        i = max(range(len(scores)), key=lambda j: (scores[j], -j))
        if scores[i] > empty:
            return self.actions[i], scores[i]
        self.phase = "T0 gp"
        prims = gp.primitives(self.actions + self._conditions())
        result = self._gp(prims, self.settings.slot_gp, lambda x: x, empty)
        if result.fitness > empty:
            return result.best, result.fitness
        return None, empty

    def _conditions(self) -> list[Leaf]:
        conditions = getattr(self.evaluator.task, "conditions", None)
        return list(conditions()) if conditions is not None else []

    def _first_unsolved(self, tree: Node | None) -> int:
        outcomes = self.evaluator.outcomes([tree])[0]
        for level, outcome in enumerate(outcomes):
            if not outcome.won:
                return level
        return 0

    def _greedy(self) -> tuple[Node | None, float, str]:
        tree, fitness = self._initial()
        if tree is None:
            return tree, fitness, "stuck"
        tau = self.settings.tau
        while fitness < 1.0:
            if self.rule >= self.settings.max_rules:
                return tree, fitness, "max_rules"
            self.evaluator.check_budget()
            level = self._first_unsolved(tree)
            self.phase = "trace"
            trace = self.evaluator.trace(tree, level)
            # Traces are kept for one rule: candidates of the next one have another T.
            self.evaluator.forget_traces()
            self._played = []
            self._distinct = {}
            self._keep = []
            effect = getattr(self.evaluator.task, "effect", None)
            self._basis = (
                (tree, level, trace) if trace.effects and effect and _stateless(tree) else None
            )
            # The paper's window first, then windows moved one τ earlier each (the retries).
            windows: list[tuple[Node, ...]] = []
            for attempt in range(self.settings.retries + 1):
                conds, _ = rule_conditions(
                    trace.xs, trace.masks, trace.died, trace.conditions, tau, shift=attempt * tau
                )
                if conds not in windows:
                    windows.append(conds)
            found = self._new_rule(windows, tree, fitness)
            if found is None:
                return tree, fitness, "stuck"
            tree, fitness = found
            self.rule += 1
        return tree, fitness, "solved"

    def _new_rule(
        self, windows: Sequence[Sequence[Node]], tree: Node, fitness: float
    ) -> tuple[Node, float] | None:
        """A strict improvement ``fallback(sequence(conds, acts), T)``, or None.

        ``windows`` are the candidate T_cond, the paper's window first.  For each, the paper's
        step 3: every single action behind all its conditions.  *Condition relaxation* (btc's
        addition, docs/learning.md) when it has several conditions: each single condition with
        each single action — a rule whose trigger needs every condition of the window often
        stops firing one tick later (Mario moved, the window's cells shifted), which releases
        the jump key too early.  Per window: greedy (all conditions), greedy (relaxed), GP for
        the slot behind all conditions, GP behind the best single condition; then the next
        window.
        """
        number = self.rule + 1
        for w, conds in enumerate(windows):
            where = f" (window {w + 1})" if w else ""
            searches = [("", [[(list(conds), a) for a in self.actions]])]
            if len(conds) > 1:
                # One batch per condition, so that later conditions' candidates can be proved
                # to play like earlier ones (:meth:`_skip_unchanged`); the choice is the same
                # as from one batch of all pairs: the best, ties to the first.
                searches.append(("relaxed ", [[([c], a) for a in self.actions] for c in conds]))
            slots: list[tuple[str, list[Node]]] = []
            for label, batches in searches:
                self.phase = f"rule {number} {label}greedy{where}"
                best: tuple[float, Node, list[Node]] | None = None
                for pairs in batches:
                    candidates = [compose(c, a, tree) for c, a in pairs]
                    self._skip_unchanged(pairs, candidates)
                    scores = self.evaluate(candidates, trace=True)
                    self._remember(pairs, candidates)
                    for (c, _), candidate, score in zip(pairs, candidates, scores, strict=True):
                        if best is None or score > best[0]:
                            best = (score, candidate, c)
                assert best is not None
                if best[0] > fitness:
                    return best[1], best[0]
                slots.append((f"{label}gp{where}", best[2]))
            for label, chosen in slots:
                self.phase = f"rule {number} {label}"
                result = self._gp(
                    self.action_prims,
                    self.settings.slot_gp,
                    lambda acts, c=chosen: compose(c, acts, tree),
                    fitness,
                    conds=chosen,
                )
                if result.fitness > fitness:
                    return compose(chosen, result.best, tree), result.fitness
        return None

    def _skip_unchanged(
        self, pairs: Sequence[tuple[Sequence[Node], Node]], candidates: Sequence[Node]
    ) -> None:
        """Give each candidate ``fallback(sequence(conds, acts), T)`` that provably plays an
        episode already played — T's on its traced level, or an earlier rule candidate's — that
        episode's outcome, without a simulation.

        T's trace has the condition values and the keys T pressed on every tick.  Until the
        first tick where ``conds`` all hold, the candidate ticks the same conditions (which only
        read the world) and then T's rules: the same keys.  On a tick where they hold it ticks
        ``acts`` instead of T's rules; if ``acts`` is a stateless tree of actions that always
        succeeds (``Task.effect`` is its keys) and those are the keys T pressed on that tick,
        the world steps the same way again, and T, stateless, is not changed by being skipped.
        So if that is true on every tick where ``conds`` hold, every tick is the same (by
        induction), and so is the outcome.

        The same holds against the trace of an earlier candidate X =
        ``fallback(sequence(C1, a1), T)`` (same T): on a tick where C1 does not hold, X pressed
        T's keys.  If on every tick of X's episode C1 ⇒ conds (where X did not tick T, the
        candidate does not either) and, where conds hold, ``acts``'s keys are the keys X
        pressed, the candidate presses X's keys on every tick: X's episode.  T is the case
        where C1 never holds.
        """
        if self._basis is None:
            return
        tree, level, trace = self._basis
        effect = self.evaluator.task.effect  # type: ignore[attr-defined]
        ev = self.evaluator
        for (conds, acts), candidate in zip(pairs, candidates, strict=True):
            keys = effect(acts)
            masks = self._masks(conds, trace.conditions)
            if keys is None or masks is None:
                continue
            must, must_not = masks
            if self._plays_like(trace, 0, -1, must, must_not, keys):
                ev.same_as(candidate, tree, levels=[level])
            for must1, must_not1, other in self._played:
                for lv in range(ev.task.n_levels):
                    seen = ev.trace_of(other, lv)
                    if seen is not None and self._plays_like(
                        seen, must1, must_not1, must, must_not, keys
                    ):
                        ev.same_as(candidate, other, levels=[lv])

    @staticmethod
    def _masks(conds: Sequence[Node], conditions: Sequence[Leaf]) -> tuple[int, int] | None:
        """``conds`` as (bits that must be set, bits that must be clear), or None when one of
        them is not a receptive-field condition or its ``not``."""
        bits = {leaf: 1 << i for i, leaf in enumerate(conditions)}
        must = must_not = 0
        for c in conds:
            if isinstance(c, Leaf) and c in bits:
                must |= bits[c]
            elif isinstance(c, Decorator) and c.name == "not" and c.child in bits:
                must_not |= bits[c.child]
            else:
                return None
        return must, must_not

    def _plays_like(
        self, seen: Trace, must1: int, must_not1: int, must: int, must_not: int, keys: Any
    ) -> bool:
        """Whether a rule (must, must_not) → keys, before X's T, plays the episode ``seen`` of
        X = rule (must1, must_not1) before the same T (``must1 = -1``: X is T itself)."""
        pairs = self._distinct.get(id(seen))
        if pairs is None:
            pairs = tuple(dict.fromkeys(zip(seen.masks, seen.effects, strict=True)))
            self._distinct[id(seen)] = pairs
            self._keep.append(seen)  # keep id() unique while it is a key
        for mask, pressed in pairs:
            holds = mask & must == must and not mask & must_not
            held = must1 != -1 and mask & must1 == must1 and not mask & must_not1
            if (held and not holds) or (holds and pressed != keys):
                return False
        return True

    def _remember(
        self, pairs: Sequence[tuple[Sequence[Node], Node]], candidates: Sequence[Node]
    ) -> None:
        """Keep the candidates just played with a trace as bases for :meth:`_skip_unchanged`."""
        if self._basis is None:
            return
        conditions = self._basis[2].conditions
        for (conds, _), candidate in zip(pairs, candidates, strict=True):
            masks = self._masks(conds, conditions)
            if masks is not None and any(
                self.evaluator.trace_of(candidate, lv) is not None
                for lv in range(self.evaluator.task.n_levels)
            ):
                self._played.append((*masks, candidate))

    def _pure_gp(self) -> tuple[Node | None, float]:
        self.phase = "gp"
        prims = gp.primitives(
            self.actions + self._conditions(),
            controls=("sequence", "fallback"),
            decorators=("not",),
        )
        # Leaves are grouped: actions and conditions drawn equally often (see gp.Primitives).
        prims = gp.Primitives(
            {"action": tuple(self.actions), "condition": tuple(self._conditions())}
            if self._conditions()
            else {"action": tuple(self.actions)},
            prims.controls,
            prims.decorators,
            prims.max_children,
        )
        result = self._gp(prims, self.settings.full_gp, lambda x: x, 1.0 - 1e-12)
        return result.best, result.fitness


def _stateless(tree: Node) -> bool:
    """No node of ``tree`` keeps state between ticks (memory controls, repeat, retry, or a
    vocabulary decorator, which may)."""
    for node in ast.walk(tree):
        if isinstance(node, Seq | Fallback) and node.memory:
            return False
        if isinstance(node, Decorator) and node.name not in (
            "not",
            "force_success",
            "force_failure",
        ):
            return False
    return True
