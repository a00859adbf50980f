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

import itertools
import math
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from btc import ast, gp
from btc.ast import Decorator, Fallback, Leaf, Node
from btc.ast import Sequence as Seq

from .antibloat import anti_bloat
from .conditions import rule_conditions
from .fitness import Budget, BudgetSpent, Evaluator, Trace, aggregate, tree_size
from .gp_search import GPSettings, evolve

__all__ = ["Settings", "Result", "Learner", "compose"]

METHODS = ("greedy", "gp")


@dataclass(frozen=True)
class Effort:
    """How wide one search for a rule is (docs/learning.md, "When no rule improves")."""

    #: Windows read, each one τ earlier than the last (the paper's is shift 0).
    shifts: int
    #: Factor on the slot GP's population and generations.
    gp_scale: int


#: Effort 0 is the paper's search; each later one is tried when the one before found nothing.
#: 1: every action set in the slot, more and other windows; 2: the rule placed last too, the
#: default action replaced; 3+: a whole-tree GP restart seeded with T, growing.
EFFORTS = (Effort(3, 1), Effort(8, 2), Effort(8, 2), Effort(12, 3), Effort(16, 4))


#: The final anti-bloat pass may spend this fraction of the budget beyond it.
ANTIBLOAT_GRACE = 0.25


def _grace(budget: Budget) -> Budget:
    """``budget`` with every limit ``ANTIBLOAT_GRACE`` larger."""
    return Budget(
        episodes=None if budget.episodes is None else int(budget.episodes * (1 + ANTIBLOAT_GRACE)),
        seconds=None if budget.seconds is None else budget.seconds * (1 + ANTIBLOAT_GRACE),
    )


def _effort(effort: int) -> Effort:
    """The :data:`EFFORTS` entry of ``effort`` (the last one for every effort past it)."""
    return EFFORTS[min(effort, len(EFFORTS) - 1)]


def _scaled(settings: GPSettings, effort: int) -> GPSettings:
    """``settings`` with population and generations grown for ``effort``."""
    factor = _effort(effort).gp_scale
    if factor == 1:
        return settings
    return replace(
        settings,
        population=settings.population * factor,
        generations=settings.generations * factor,
    )


@dataclass(frozen=True)
class Settings:
    """What a learning run does (everything that changes the result; workers do not)."""

    method: str = "greedy"
    seed: int = 0
    tau: int = 10
    retries: int = 3
    #: Most rules to add; 0 = no limit (learning stops on success or the budget only).
    max_rules: int = 0
    antibloat: bool = True
    #: The smallest gain in fitness that makes a new rule worth keeping (about one tile of
    #: progress on a 200-tile level); and a rule that lowers any training level's fitness is
    #: never kept, whatever it gains elsewhere.
    min_gain: float = 0.002
    #: Curriculum: 0 learns on all levels at once; k > 0 starts with the k easiest levels and
    #: adds k more whenever those are all won or the widest search on them fails.
    curriculum: int = 0
    #: Minibatches: 0 learns on all levels at once; b > 0 (with more than b levels) searches
    #: each rule on b training levels drawn at random (seeded), drawn again after every new
    #: rule and whenever the widest search on them fails (docs/learning.md, "Minibatches").
    batch: int = 0
    #: With validation levels: a new rule must not lower the validation fitness either (the
    #: validation levels then guide the search, and only levels never given to the learner
    #: measure generalisation).
    guard: bool = False
    #: The widest search (:data:`EFFORTS`): when it fails too, the tree is pruned and learning
    #: goes on from there; searches at the widest effort repeat with fresh random GP trees.
    max_effort: int = 4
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
        if self.min_gain < 0:
            raise ValueError("min_gain must not be negative")
        if self.max_rules < 0:
            raise ValueError("max_rules must not be negative")
        if self.batch < 0:
            raise ValueError("batch must not be negative")
        if self.batch and self.curriculum:
            raise ValueError("batch and curriculum are two ways to choose levels: pick one")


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
    #: Where the search was stuck when it stopped below γ = 1, one line per unsolved level.
    stuck: list[str] = field(default_factory=list)
    #: The tree's fitness on the validation levels (None without validation).
    validation: float | None = None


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
        self,
        evaluator: Evaluator,
        settings: Settings,
        *,
        observer: Observer | None = None,
        validate: Callable[[Node], float] | None = None,
        start: Node | None = None,
    ) -> None:
        self.evaluator = evaluator
        #: A tree to start from instead of the paper's T0 (the imitation tree of ``btc learn
        #: --demo``): the greedy loop adds rules to it.
        self.start = start
        #: Held-out validation: ``validate(tree)`` is the tree's fitness on the validation
        #: levels.  Every tree the learner adopts is validated, and the result is the one
        #: best on validation (ties to the later, more trained one).
        self.validate = validate
        self.validated: tuple[float, Node] | None = None
        self.settings = settings
        self.observer = observer
        self.rng = random.Random(settings.seed)
        #: The minibatches' own stream, so that drawing them changes nothing else.
        self._batch_rng = random.Random(f"batch {settings.seed}")
        self.batches = 0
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
        #: ``(must, must_not, keys, candidate, traces)``: rule candidates played with a trace
        #: (``keys`` its action slot's effect, ``traces`` its kept traces by level).
        self._played: list[tuple[int, int, Any, Node, dict[int, Trace]]] = []
        #: ``_played`` by the keys of the action slot, in the same order (only candidates
        #: with the same keys can play like one another).
        self._played_by_keys: dict[Any, list[tuple[int, int, Any, Node, dict[int, Trace]]]] = {}
        self._distinct: dict[int, tuple[tuple[int, Any], ...]] = {}
        self._keep: list[Trace] = []
        #: (id(trace), must1, must_not1) -> whether X's rule fired there, and the AND and OR
        #: of the masks where it did (:meth:`_plays_like`).
        self._held: dict[tuple[int, int, int], tuple[bool, int, int]] = {}
        #: (id(trace), keys) -> the distinct masks of the ticks where the trace's tree pressed
        #: other keys (:meth:`_plays_like`).
        self._pressed_else: dict[tuple[int, Any], tuple[int, ...]] = {}
        #: The receptive field's conditions -> their bits (:meth:`_masks`).
        self._bits: dict[tuple[Leaf, ...], dict[Leaf, int]] = {}
        self._last_bits: tuple[Sequence[Leaf], dict[Leaf, int]] | None = None
        #: The current tree's fitness per level (a new rule may lower none of them).
        self._current_levels: list[float] | None = None
        self._current_validation = 0.0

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

    def evaluate_at_least(self, tree: Node, threshold: float, *, record: bool = False) -> float:
        """``tree``'s fitness if it is at least ``threshold``, else a bound below it
        (:meth:`~.fitness.Evaluator.fitness_at_least`)."""
        score = self.evaluator.fitness_at_least(tree, threshold, record=record)
        if score > self.best_fitness:
            self.best, self.best_fitness = tree, score
        self._emit([score])
        return score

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
        seeds: Sequence[Node] = (),
    ):
        wrapped: dict[int, tuple[Node, Node]] = {}

        def wrapped_tree(x: Node) -> Node:
            # The elites come back every generation: the same tree object for the same
            # individual, so the cache finds it by identity instead of comparing (issue 22).
            known = wrapped.get(id(x))
            if known is None or known[0] is not x:
                known = wrapped[id(x)] = (x, wrap(x))
            return known[1]

        def fitness_of(individuals: Sequence[Node]) -> list[float]:
            trees = [wrapped_tree(x) for x in individuals]
            if conds is None:
                return self.evaluate(trees)
            pairs = [(conds, x) for x in individuals]
            self._skip_unchanged(pairs, trees)
            self._resume_hints(pairs, trees)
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
            stop=lambda f: f >= threshold,
            seeds=seeds,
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
        self._adopted(tree)
        if self.validated is not None and self.validated[1] != tree:
            # The tree best on validation, not the last one; it is pruned like any other.
            tree = self.validated[1]
            fitness = self.evaluate([tree], enforce_budget=False)[0]
        return self.finish(tree, fitness, stopped_by)

    def finish(self, tree: Node | None, fitness: float, stopped_by: str) -> Result:
        """Prune ``tree`` (the anti-bloat pass) and sum up the run, over every level."""
        # Every level, in the task's order: the curriculum's active list is ordered easiest
        # first, so "all levels active" is not enough (the figures would be matched to the
        # wrong level names).
        if list(self.evaluator.active) != list(range(self.evaluator.task.n_levels)):
            self.evaluator.set_active(range(self.evaluator.task.n_levels))
            if tree is not None:
                fitness = self.evaluate([tree], enforce_budget=False)[0]
        self.size_before = tree_size(tree)
        episodes_learning = self.evaluator.episodes
        if tree is not None and self.settings.antibloat:
            self.phase = "anti-bloat"
            ev = self.evaluator
            # The pass may overrun the budget by a quarter (ANTIBLOAT_GRACE), no more: every
            # tree it steps through is as fit as the input, so stopping there is safe.
            budget, ev.budget = ev.budget, _grace(ev.budget)
            pruned = [tree, fitness]

            def step(current: Node, best: float) -> None:
                pruned[:] = [current, best]

            try:
                tree, fitness = self._prune(tree, fitness, on_step=step)
            except BudgetSpent:
                tree, fitness = pruned
            finally:
                ev.budget = budget
        if self.validate is not None and tree is not None:
            self.validated = (self.validate(tree), tree)  # the pruned tree's own figure
        outcomes = self.evaluator.outcomes([tree], enforce_budget=False)[0]
        name = getattr(self.evaluator.task, "level_name", lambda lv: f"level {lv + 1}")
        stuck = []
        if tree is not None:  # where the tree written fails, on each level it does not win
            for lv, outcome in enumerate(outcomes):
                if not outcome.won:
                    trace = self.evaluator.trace(tree, lv)
                    stuck.append(f"{name(lv)}: {where_stuck(trace)}")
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
            stuck=stuck,
            validation=self.validated[0] if self.validated is not None else None,
        )

    def _initial(self) -> tuple[Node | None, float]:
        if self.start is not None:
            self.phase = "T0 given"
            return self.start, self.evaluate([self.start], trace=True)[0]
        self.phase = "T0"
        (empty,) = self.evaluate([None])
        # With traces: the first rule's trace of T0 is then already there.
        scores = self.evaluate(self.actions, trace=True)
        i = max(range(len(scores)), key=lambda j: (scores[j], -j))
        if scores[i] > empty:
            return self.actions[i], scores[i]
        prims = gp.primitives(self.actions + self._conditions())
        for effort in range(self.settings.max_effort + 1):
            self.phase = "T0 gp" + (f" (effort {effort})" if effort else "")
            better = math.nextafter(empty, math.inf)
            result = self._gp(prims, _scaled(self.settings.slot_gp, effort), lambda x: x, better)
            if result.fitness > empty:
                return result.best, result.fitness
        return None, empty

    def _conditions(self) -> list[Leaf]:
        conditions = getattr(self.evaluator.task, "conditions", None)
        return list(conditions()) if conditions is not None else []

    def _unsolved(self, tree: Node | None) -> list[int]:
        """The levels ``tree`` does not win, the worst first (ties in level order)."""
        outcomes = self.evaluator.outcomes([tree])[0]
        lost = [
            (o.fitness, lv)
            for lv, o in zip(self.evaluator.active, outcomes, strict=True)
            if not o.won
        ]
        return [lv for _, lv in sorted(lost)]

    def _greedy(self) -> tuple[Node | None, float, str]:
        """The paper's loop, which widens its search instead of giving up (docs/learning.md,
        "When no rule improves"): a failed search is repeated at the next effort of
        :data:`EFFORTS`; when the widest fails too, the tree is pruned and learning goes on from
        the pruned tree; at the widest effort the GP searches draw new random trees every
        round.  It stops on γ = 1, the budget (:class:`BudgetSpent`), ``max_rules``, or when a
        whole round at the widest effort found no episode not played before ("exhausted")."""
        batched = self._batched()
        if batched:
            self._draw_batch(None)
        tree, fitness = self._initial()
        if tree is None:
            return tree, fitness, "stuck"
        self._adopted(tree)
        waiting = self._curriculum(tree)
        if waiting:
            fitness = self.evaluate([tree])[0]
            self.best, self.best_fitness = tree, fitness
        effort = 0
        pruned: Node | None = None
        widest_failed = False
        while True:
            if batched and (fitness >= 1.0 or widest_failed):
                # A batch won (is every level won?) or one the widest search failed on:
                # learning goes on with another.
                widest_failed = False
                if fitness >= 1.0 and not self._draw_batch(tree):
                    break
                fitness = self._rebatch(tree, draw=fitness < 1.0)
                effort = 0
                continue
            if fitness >= 1.0 or (waiting and widest_failed):
                widest_failed = False
                if not waiting:
                    break
                # The curriculum's next levels: when the current ones are all won, or the
                # widest search on them failed (new levels bring new stall points).
                step = max(1, self.settings.curriculum)
                self.evaluator.set_active([*self.evaluator.active, *waiting[:step]])
                waiting = waiting[step:]
                self.phase = f"curriculum {len(self.evaluator.active)} levels"
                fitness = self.evaluate([tree])[0]
                self.best, self.best_fitness = tree, fitness
                effort = 0
                continue
            self._current_levels = [
                o.fitness for o in self.evaluator.outcomes([tree], enforce_budget=False)[0]
            ]
            if self.settings.guard and self.validate is not None:
                self._current_validation = self.validate(tree)
            if self.settings.max_rules and self.rule >= self.settings.max_rules:
                return tree, fitness, "max_rules"
            self.evaluator.check_budget()
            before = len(self.evaluator.cache)  # distinct episodes known
            found = self._search(tree, fitness, effort)
            if found is not None and batched and not self._holds_elsewhere(tree, found[0]):
                # The rule helps this batch only: search it again on another.
                fitness = self._rebatch(tree)
                effort = 0
                continue
            if found is not None:
                tree, fitness = found
                self.rule += 1
                effort = 0
                self._adopted(tree)
                if batched and fitness < 1.0:
                    # The next rule is searched on other levels (a batch won is checked above).
                    fitness = self._rebatch(tree)
                continue
            if effort < self.settings.max_effort:
                effort += 1
                continue
            if waiting or batched:
                # (A batch is not pruned mid-run: a rule that does nothing on these levels
                # may be what wins others.)
                widest_failed = True
                continue
            if self.settings.antibloat and tree != pruned:
                # Learning goes on after pruning: a rule that helped once may hurt now.
                self.phase = f"rule {self.rule + 1} prune"
                tree, fitness = self._prune(tree, fitness)
                pruned = tree
                effort = 0
                self._adopted(tree)
                continue
            if len(self.evaluator.cache) == before:
                return tree, fitness, "exhausted"  # a whole round found no new episode
        return tree, fitness, "solved"

    def _adopted(self, tree: Node | None) -> None:
        """Validate a tree the learner adopts; keep the best on validation."""
        if self.validate is None or tree is None:
            return
        score = self.validate(tree)
        if self.validated is None or score >= self.validated[0]:
            self.validated = (score, tree)

    def _batched(self) -> bool:
        """Whether this run learns on minibatches (more levels than ``Settings.batch``)."""
        return 0 < self.settings.batch < self.evaluator.task.n_levels

    def _draw_batch(self, tree: Node | None, unwon_first: bool = True) -> bool:
        """Make a new minibatch of ``Settings.batch`` training levels the active ones (in
        level order), drawn by the run's batch stream.  With ``unwon_first`` (the tree won
        its batch), the tree is first played on every level: the levels it does not win are
        drawn first, then the batch is filled with won ones (the no-loss rule guards them);
        returns False when it wins them all (the run is solved)."""
        ev = self.evaluator
        n, b = ev.task.n_levels, self.settings.batch
        everything = list(range(n))
        if tree is not None and unwon_first:
            ev.set_active(everything)
            self.phase = "batch check"
            outcomes = ev.outcomes([tree])[0]
            unwon = [lv for lv in everything if not outcomes[lv].won]
            if not unwon:
                return False
            won = [lv for lv in everything if outcomes[lv].won]
            picked = self._batch_rng.sample(unwon, min(b, len(unwon)))
            picked += self._batch_rng.sample(won, b - len(picked))
        else:
            picked = self._batch_rng.sample(everything, b)
        self.batches += 1
        ev.set_active(sorted(picked))
        self.phase = f"batch {self.batches}"
        return True

    def _rebatch(self, tree: Node, draw: bool = True) -> float:
        """Go on with ``tree`` on a new batch drawn from all training levels (``draw``; else
        the batch :meth:`_draw_batch` just made): its fitness there, now the best known."""
        if draw:
            self._draw_batch(tree, unwon_first=False)
        fitness = self.evaluate([tree])[0]
        self.best, self.best_fitness = tree, fitness
        return fitness

    def _holds_elsewhere(self, tree: Node, new: Node) -> bool:
        """Whether ``new`` (``tree`` with the rule a batch's search found) is at least as fit
        as ``tree`` on a check sample of 2B other training levels (all the others when there
        are fewer), drawn by the batch stream: a rule kept on a batch's evidence must not
        trade those levels for others."""
        ev = self.evaluator
        batch = list(ev.active)
        others = [lv for lv in range(ev.task.n_levels) if lv not in set(batch)]
        if not others:
            return True
        check = self._batch_rng.sample(others, min(2 * self.settings.batch, len(others)))
        ev.set_active(sorted(check))
        phase, self.phase = self.phase, f"batch {self.batches} check"
        try:
            before, after = ev.fitness([tree, new])  # (not the batch's best tree)
        finally:
            ev.set_active(batch)
            self.phase = phase
        return after >= before - 1e-12

    def _curriculum(self, tree: Node) -> list[int]:
        """With ``Settings.curriculum = k`` and more than k levels: make the k easiest levels
        (highest fitness of T0, ties in level order) the active ones and return the others,
        easiest first, to be added k at a time (docs/learning.md, "Curriculum")."""
        k = self.settings.curriculum
        n = self.evaluator.task.n_levels
        if not k or n <= k:
            return []
        outcomes = self.evaluator.outcomes([tree])[0]
        order = sorted(range(n), key=lambda lv: (-outcomes[lv].fitness, lv))
        self.evaluator.set_active(sorted(order[:k]))
        return order[k:]

    def _prune(
        self,
        tree: Node,
        fitness: float,
        on_step: Callable[[Node, float], None] | None = None,
    ) -> tuple[Node, float]:
        """The anti-bloat pass on ``tree`` within the budget.  Candidates are played with the
        task's recording player when the task can record: an accepted candidate's usage then
        costs nothing more (its free removals follow)."""
        ev = self.evaluator
        recording = ev.can_record
        return anti_bloat(
            tree,
            lambda trees: self.evaluate(trees, record=recording),
            fitness=fitness,
            usage_of=ev.usage if recording else None,
            effectful=ev.task.effectful if recording else None,
            recorded=ev.recorded if recording else None,
            same_as=ev.same_as,
            on_step=on_step,
            at_least=lambda candidate, f: self.evaluate_at_least(candidate, f, record=recording),
        )

    def _search(self, tree: Node, fitness: float, effort: int) -> tuple[Node, float] | None:
        """One search for a new rule at ``effort``: the unsolved levels (the worst first; only
        the first at effort 0, as the paper), each traced, its stall tick and τ windows giving
        the rule's conditions."""
        levels = self._unsolved(tree)
        if effort == 0:
            levels = levels[:1]
        for level in levels:
            self.phase = "trace"
            trace = self.evaluator.trace(tree, level)
            # Traces are kept for one rule: candidates of the next one have another T.  T's
            # own is kept for the next search if T stays (a wider search of the same rule).
            self.evaluator.forget_traces()
            self.evaluator.traces[(self.evaluator.key(tree), level)] = trace
            self._played = []
            self._played_by_keys = {}
            self._distinct = {}
            self._held = {}
            self._pressed_else = {}
            self._keep = []
            effect = getattr(self.evaluator.task, "effect", None)
            self._basis = (
                (tree, level, trace)
                if trace.effects and effect and ast.is_stateless(tree)
                else None
            )
            found = self._new_rule(self._windows(trace, effort), tree, fitness, effort)
            if found is not None:
                return found
        return None

    def _windows(self, trace: Trace, effort: int) -> list[tuple[Node, ...]]:
        """The candidate T_cond: the paper's window first, then windows moved one τ earlier
        each (``retries`` of them); from effort 1 on, ``EFFORTS[effort].shifts`` windows and the
        windows of τ/2 and 2τ too."""
        tau = self.settings.tau
        shifts = max(self.settings.retries, _effort(effort).shifts)
        taus = [tau] if effort == 0 else [tau, max(1, tau // 2), 2 * tau]
        windows: list[tuple[Node, ...]] = []
        for attempt in range(shifts + 1):
            for t in taus:
                conds, _ = rule_conditions(
                    trace.xs, trace.masks, trace.died, trace.conditions, t, shift=attempt * tau
                )
                if conds and conds not in windows:
                    windows.append(conds)
        return windows

    def _combos(self) -> list[Node]:
        """Every set of two or more actions as one ``sequence`` (in vocabulary order): with the
        single actions, all that a rule's action slot can do when every action succeeds."""
        combos: list[Node] = []
        for k in range(2, len(self.actions) + 1):
            for group in itertools.combinations(self.actions, k):
                combos.append(Seq(list(group)))
        return combos

    def _new_rule(
        self, windows: Sequence[Sequence[Node]], tree: Node, fitness: float, effort: int = 0
    ) -> tuple[Node, float] | None:
        """A worthwhile improvement ``fallback(sequence(conds, acts), T)``, or None.

        ``windows`` are the candidate T_cond, the paper's window first.  At effort 0, for each:
        the paper's step 3 (every single action behind all its conditions); *condition
        relaxation* (each single condition with each single action — a rule whose trigger needs
        every condition of the window often stops firing one tick later, Mario moved and the
        window's cells shifted, which releases the jump key too early); then GP for the slot
        behind all conditions and behind the best single condition.  From effort 1 on, the
        action slot is searched exhaustively (every set of actions, which is everything a tree
        of always-succeeding actions can do), the rule may also go last (just before T's final
        fallback child) and the final child itself may be replaced; the GP searches grow with
        the effort (:func:`_scaled`).
        """
        number = self.rule + 1
        acts = list(self.actions) if effort == 0 else list(self.actions) + self._combos()
        slots: list[tuple[str, list[Node]]] = []
        for w, conds in enumerate(windows):
            where = f" (window {w + 1})" if w else ""
            tag = f" e{effort}" if effort else ""
            searches = [("", [[(list(conds), a) for a in acts]])]
            if len(conds) > 1:
                # One batch per condition, so that later conditions' candidates can be proved
                # to play like earlier ones (:meth:`_skip_unchanged`); the choice is the same
                # as from one batch of all pairs: the best, ties to the first.
                searches.append(("relaxed ", [[([c], a) for a in acts] for c in conds]))
            for label, batches in searches:
                self.phase = f"rule {number}{tag} {label}greedy{where}"
                best: tuple[float, Node, list[Node]] | None = None
                accepted: tuple[float, Node] | None = None
                for pairs in batches:
                    candidates = [compose(c, a, tree) for c, a in pairs]
                    self._skip_unchanged(pairs, candidates)
                    self._resume_hints(pairs, candidates)
                    scores = self.evaluate(candidates, trace=True)
                    self._remember(pairs, candidates)
                    for (c, _), candidate, score in zip(pairs, candidates, scores, strict=True):
                        if best is None or score > best[0]:
                            best = (score, candidate, c)
                    pick = self._acceptable(candidates, scores, fitness)
                    if pick is not None and (accepted is None or pick[0] > accepted[0]):
                        accepted = pick
                if accepted is not None:
                    return accepted[1], accepted[0]
                assert best is not None
                slots.append((f"{label}gp{where}", best[2]))
            if effort >= 2:
                found = self._elsewhere(conds, acts, tree, fitness, f"rule {number}{tag}{where}")
                if found is not None:
                    return found
            if effort == 0:
                found = self._slot_gp(slots, tree, fitness, number, effort)
                slots = []
                if found is not None:
                    return found
        if effort:
            found = self._slot_gp(slots[:2], tree, fitness, number, effort)
            if found is not None:
                return found
        if effort >= 3:
            return self._restart(tree, fitness, effort)
        return None

    def _slot_gp(
        self,
        slots: Sequence[tuple[str, list[Node]]],
        tree: Node,
        fitness: float,
        number: int,
        effort: int,
    ) -> tuple[Node, float] | None:
        settings = _scaled(self.settings.slot_gp, effort)
        for label, chosen in slots:
            self.phase = f"rule {number}{f' e{effort}' if effort else ''} {label}"
            result = self._gp(
                self.action_prims,
                settings,
                lambda acts, c=chosen: compose(c, acts, tree),
                fitness + self.settings.min_gain,
                conds=chosen,
            )
            candidate = compose(chosen, result.best, tree)
            pick = self._acceptable([candidate], [result.fitness], fitness)
            if pick is not None:
                return pick[1], pick[0]
        return None

    def _elsewhere(
        self, conds: Sequence[Node], acts: Sequence[Node], tree: Node, fitness: float, phase: str
    ) -> tuple[Node, float] | None:
        """Effort 2: the rule with the lowest priority (just before T's final fallback child,
        so it never overrides an earlier rule), and T's final child replaced by each action
        set (the default action T0 chose is often not the one the whole level wants)."""
        if not isinstance(tree, Fallback) or tree.memory:
            return None
        *rules, default = tree.children
        self.phase = phase + " last"
        candidates: list[Node] = []
        for a in acts:
            rule = compose(conds, a, None)
            candidates.append(Fallback([*rules, rule, default]))
        for a in acts:
            if a != default:
                candidates.append(Fallback([*rules, a]))
        scores = self.evaluate(candidates)
        pick = self._acceptable(candidates, scores, fitness)
        return (pick[1], pick[0]) if pick is not None else None

    def _restart(self, tree: Node, fitness: float, effort: int) -> tuple[Node, float] | None:
        """Effort 3 and more: GP over whole trees, seeded with T and the best trees seen (a
        restart from the best tree so far), with a population that grows with the effort."""
        prims = self._full_prims()
        size = max(tree_size(tree) + 6, self.settings.full_gp.max_size)
        base = self.settings.full_gp
        settings = GPSettings(
            population=base.population * (effort - 2),
            generations=10,
            selection=base.selection,
            p_c=base.p_c,
            elite=base.elite,
            max_depth=max(base.max_depth, ast.depth(tree) + 1),
            max_size=size,
            init_depth=base.init_depth,
        )
        self.phase = f"rule {self.rule + 1} e{effort} restart gp"
        result = self._gp(
            prims, settings, lambda x: x, fitness + self.settings.min_gain, seeds=[tree]
        )
        pick = self._acceptable([result.best], [result.fitness], fitness)
        return (pick[1], pick[0]) if pick is not None else None

    def _acceptable(
        self, candidates: Sequence[Node], scores: Sequence[float], fitness: float
    ) -> tuple[float, Node] | None:
        """The best candidate worth keeping, ties to the first: it gains at least
        ``min_gain`` (or wins every level) and loses on no level against the current tree."""
        current = self._current_levels
        checks = 0
        order = sorted(range(len(candidates)), key=lambda i: (-scores[i], i))
        for i in order:
            score = scores[i]
            if score < 1.0 and score < fitness + self.settings.min_gain:
                return None
            if score <= fitness:
                return None
            per_level = self.evaluator.outcomes([candidates[i]], enforce_budget=False)[0]
            if current is None or all(
                o.fitness >= f - 1e-12 for o, f in zip(per_level, current, strict=True)
            ):
                if self.settings.guard and self.validate is not None:
                    checks += 1
                    if self.validate(candidates[i]) < self._current_validation - 1e-12:
                        if checks >= 3:  # the validation levels cost episodes: a few only
                            return None
                        continue
                return score, candidates[i]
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
        cache = ev.cache
        n_levels = ev.task.n_levels
        for (conds, acts), candidate in zip(pairs, candidates, strict=True):
            keys = effect(acts)
            masks = self._masks(conds, trace.conditions)
            if keys is None or masks is None:
                continue
            must, must_not = masks
            # A level whose outcome the candidate already has needs no proof: same_as would
            # leave it as it is.  Once every level is known, nothing is left to look for.
            k = ev.key(candidate)
            known = self._known_levels(k)
            if level not in known and self._plays_like(trace, 0, -1, must, must_not, keys):
                ev.same_as(candidate, tree, levels=[level])
                if (k, level) in cache:
                    known.add(level)
            # Where X's rule fired it pressed keys1; the candidate must press the same there.
            for must1, must_not1, _, other, traces in self._played_by_keys.get(keys, ()):
                if len(known) == n_levels:
                    break
                for lv, seen in traces.items():
                    if lv in known:
                        continue
                    if self._plays_like(seen, must1, must_not1, must, must_not, keys):
                        ev.same_as(candidate, other, levels=[lv])
                        if (k, lv) in cache:
                            known.add(lv)

    def _known_levels(self, key: Node | None) -> set[int]:
        """The levels on which the tree of cache key ``key`` has an outcome already."""
        cache = self.evaluator.cache
        return {lv for lv in range(self.evaluator.task.n_levels) if (key, lv) in cache}

    def _resume_hints(
        self, pairs: Sequence[tuple[Sequence[Node], Node]], candidates: Sequence[Node]
    ) -> None:
        """Tell the evaluator where each rule candidate's episode on T's traced level first
        differs from T's: the first tick where the rule's conditions hold in T's trace.  Until
        then the candidate ticks the same conditions (they only read the world) and then T's
        rules, so it plays T's ticks (the argument of :meth:`_skip_unchanged`), and a task with
        checkpoints resumes there instead of replaying the prefix (docs/learning.md, "Episodes
        that resume")."""
        if self._basis is None or not getattr(self.evaluator.task, "resumable", False):
            return
        tree, level, trace = self._basis
        first: dict[tuple[int, int], int | None] = {}
        for (conds, _), candidate in zip(pairs, candidates, strict=True):
            masks = self._masks(conds, trace.conditions)
            if masks is None:
                continue
            if masks not in first:
                must, must_not = masks
                first[masks] = next(
                    (t for t, m in enumerate(trace.masks) if m & must == must and not m & must_not),
                    None,
                )
            tick = first[masks]
            if tick:  # None: never fires (plays like T); 0: nothing to skip
                self.evaluator.resume[(candidate, level)] = (tree, tick)

    def _masks(self, conds: Sequence[Node], conditions: Sequence[Leaf]) -> tuple[int, int] | None:
        """``conds`` as (bits that must be set, bits that must be clear), or None when one of
        them is not a receptive-field condition or its ``not``."""
        last = self._last_bits
        if last is not None and last[0] is conditions:
            bits = last[1]
        else:
            key = tuple(conditions)
            bits = self._bits.get(key)
            if bits is None:
                bits = self._bits[key] = {leaf: 1 << i for i, leaf in enumerate(conditions)}
            self._last_bits = (conditions, bits)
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
        if must1 != -1:
            # Where X's rule fired, the candidate's must fire too: every such mask has all
            # of ``must`` and none of ``must_not``, i.e. their AND has ``must`` and their OR
            # no bit of ``must_not`` (kept per X and trace, issue 22).
            span = self._held.get((id(seen), must1, must_not1))
            if span is None:
                every, some, fired = -1, 0, False
                for mask, _ in pairs:
                    if mask & must1 == must1 and not mask & must_not1:
                        every, some, fired = every & mask, some | mask, True
                span = self._held[(id(seen), must1, must_not1)] = (fired, every, some)
            fired, every, some = span
            if fired and (every & must != must or some & must_not):
                return False
        # Where the candidate's rule fires, it must press what X pressed: it fires on none of
        # the ticks where X pressed other keys (their masks kept per trace and keys).
        other = self._pressed_else.get((id(seen), keys))
        if other is None:
            other = tuple(dict.fromkeys(mask for mask, pressed in pairs if pressed != keys))
            self._pressed_else[(id(seen), keys)] = other
        for mask in other:
            if mask & must == must and not mask & must_not:
                return False
        return True

    def _remember(
        self, pairs: Sequence[tuple[Sequence[Node], Node]], candidates: Sequence[Node]
    ) -> None:
        """Keep the candidates just played with a trace as bases for :meth:`_skip_unchanged`."""
        if self._basis is None:
            return
        conditions = self._basis[2].conditions
        effect = self.evaluator.task.effect  # type: ignore[attr-defined]
        for (conds, acts), candidate in zip(pairs, candidates, strict=True):
            masks = self._masks(conds, conditions)
            if masks is None:
                continue
            traces = {}
            for lv in range(self.evaluator.task.n_levels):
                seen = self.evaluator.trace_of(candidate, lv)
                if seen is not None:
                    traces[lv] = seen
            if traces:
                played = (*masks, effect(acts), candidate, traces)
                self._played.append(played)
                self._played_by_keys.setdefault(played[2], []).append(played)

    def _full_prims(self) -> gp.Primitives:
        """Primitives of whole trees: actions, conditions, sequence, fallback and ``not``, with
        actions and conditions drawn equally often (see gp.Primitives)."""
        prims = gp.primitives(
            self.actions + self._conditions(),
            controls=("sequence", "fallback"),
            decorators=("not",),
        )
        return gp.Primitives(
            {"action": tuple(self.actions), "condition": tuple(self._conditions())}
            if self._conditions()
            else {"action": tuple(self.actions)},
            prims.controls,
            prims.decorators,
            prims.max_children,
        )

    def _pure_gp(self) -> tuple[Node | None, float]:
        self.phase = "gp"
        prims = self._full_prims()
        result = self._gp(prims, self.settings.full_gp, lambda x: x, 1.0 - 1e-12)
        return result.best, result.fitness


def where_stuck(trace: Trace) -> str:
    """Where and how a tree fails in ``trace``: where Mario died, or where he got furthest
    before the time-out or the stall limit, and what happened, e.g.
    ``"x 1234 (tile 77), tick 420: fell into a gap"``."""
    if not trace.xs:
        return "no ticks played"
    if trace.died:
        tick = len(trace.xs) - 1
    else:
        tick = max(range(len(trace.xs)), key=lambda t: (trace.xs[t], -t))
    x = trace.xs[tick]
    cause = trace.cause or {
        "dead": "died",
        "timeout": "ran out of time",
    }.get(trace.outcome.status, trace.outcome.status or "no progress")
    return f"x {x:.0f} (tile {int(x) // 16}), tick {tick}: {cause}"
