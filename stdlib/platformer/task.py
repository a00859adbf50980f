"""The platformer as a learning task: :class:`PlatformerTask` plays ``btc.stdlib.platformer``
episodes for the learner (the :class:`~btc.stdlib.learner.fitness.Task` interface; the learner's
evaluator, cache and workers are in ``stdlib/learner/fitness.py`` and know nothing of the game).

Nothing in the platformer package imports this module: the learner imports it where it plays the
game (``btc learn``), so ``import btc.stdlib.platformer`` does not pull the learner in.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from operator import methodcaller
from typing import Any

from btc.stdlib.learner.antibloat import FAILURE_BIT, RUNNING_BIT, SUCCESS_BIT
from btc.stdlib.learner.fitness import (
    DEFAULT_STALL_TICKS,
    Outcome,
    Trace,
    canonical,
    module_importing,
)
from btc.stdlib.platformer.episode import run_episode
from btc.stdlib.platformer.levels import load_spec, parse_perception
from btc.stdlib.platformer.vocabulary import ACTION_KEYS, vocabulary

import btc
from btc import ast
from btc.ast import Control, Decorator, Fallback, Leaf, Node
from btc.names import parse_node_id
from btc.status import Status

__all__ = ["PlatformerTask", "PURE_DECORATORS"]


#: Decorators whose own tick has no side effect (their child's may): the built-in ones.
PURE_DECORATORS = frozenset(ast.BUILTIN_DECORATORS)

_BITS = {"success": SUCCESS_BIT, "failure": FAILURE_BIT, "running": RUNNING_BIT}

_FAILURE, _SUCCESS = Status.FAILURE, Status.SUCCESS

#: Trees of at least this many nodes are played in two compiled parts when they can be
#: (:meth:`PlatformerTask._composed`); smaller ones compile about as fast as their parts.
COMPOSE_MIN = 8
#: At most this many rules of a tree composed one after the other (:meth:`PlatformerTask._tail`).
COMPOSE_DEPTH = 16


def _idle(ctx: Any) -> None:
    """The empty tree: presses nothing."""


class PlatformerTask:
    """Episodes of the ``platformer`` engine on a list of level files.

    ``resumable``: an episode known to play like a stateless T until some tick resumes from
    T's checkpoints (:meth:`_play`) instead of replaying the prefix.

    Levels are loaded lazily in each process from their paths (a worker receives the paths, not
    the parsed levels).  ``stall_ticks`` is passed to ``run_episode`` (early termination).
    ``names`` are the levels as the user named them, when the paths are not (a resumed run
    finds its levels where they are now, and reports them as they were given).
    ``perception`` (a name, docs/platformer.md "Perceptions") observes every level with those
    conditions instead of its own (``observation:`` in its file; the paper's by default).
    """

    def __init__(
        self,
        paths: Sequence[str],
        *,
        stall_ticks: int | None = DEFAULT_STALL_TICKS,
        names: Sequence[str] | None = None,
        perception: str | None = None,
    ) -> None:
        if perception is not None:
            parse_perception(perception)  # ValueError now, not in a worker
        self.perception = perception
        self.paths = [os.fspath(p) for p in paths]
        self.names = list(names) if names is not None else self.paths
        if len(self.names) != len(self.paths):
            raise ValueError("one name per level path")
        self.stall_ticks = stall_ticks
        self.resumable = True
        self._levels: list[Any] | None = None
        self._compiled: dict[Node, Any] = {}
        self._parts: dict[Any, _Part] = {}
        self._stateless_memo: dict[int, tuple[Node, bool]] = {}
        #: Trees compiled with ``trace=True`` for :meth:`record`.
        self._traced: dict[Node, Any] = {}
        self._effects: dict[int, tuple[Node, int | None]] = {}
        self._field_bits: dict[tuple[Leaf, ...], dict[Leaf, int]] = {}
        #: (T, level) -> (T's traced result, its checkpoints): see :meth:`_play`.
        self._bases: dict[tuple[Node, int], tuple[Any, list[Any]]] = {}

    def __getstate__(self) -> dict[str, Any]:
        return {
            "paths": self.paths,
            "stall_ticks": self.stall_ticks,
            "names": self.names,
            "perception": self.perception,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(
            state["paths"],
            stall_ticks=state["stall_ticks"],
            names=state.get("names"),
            perception=state.get("perception"),
        )

    @property
    def levels(self) -> list[Any]:
        if self._levels is None:
            levels = [load_spec(p) for p in self.paths]
            if self.perception is not None:
                levels = [level.perceived(self.perception) for level in levels]
            self._levels = levels
        return self._levels

    @property
    def n_levels(self) -> int:
        return len(self.paths)

    def actions(self) -> list[Leaf]:
        return vocabulary.instances("action")

    def conditions(self) -> list[Leaf]:
        """The perception's condition leaves (of the first level's perception)."""
        return list(self.levels[0].conditions)

    def _tree(self, node: Node | None) -> Any:
        if node is None:
            return _idle
        tree = self._compiled.get(node)
        if tree is None:
            tree = self._composed(node)
            if tree is None:
                tree = self._compile(node)
            self._keep(node, tree)
        else:
            tree.reset()
        return tree

    def _compile(self, node: Node) -> Any:
        return btc.compile(module_importing(node), vocabularies=[vocabulary])

    def _keep(self, node: Node, tree: Any) -> None:
        if len(self._compiled) > 4096:  # the learner's working set is small; bound memory
            self._compiled.clear()
        self._compiled[node] = tree

    def _composed(self, node: Node, depth: int = 0) -> _Composed | None:
        """``node`` = ``fallback(head, *rest)`` played as its head's compiled code, then, on
        FAILURE, the compiled code of ``fallback(*rest)`` — T, when ``node`` is a rule
        candidate, compiled once for every candidate of the rule instead of once in each
        (compiling a 40-node tree took longer than playing its episode, issue 22).  A head
        ``sequence(conditions..., actions...)`` is itself played in two parts, the
        conditions' code then the actions', so that the candidates of one rule condition
        (one per action set) share its code, and the action sets theirs across rules.

        Only for stateless trees (no memory node, no stateful leaf or decorator, so halting
        a node does nothing): a reactive fallback ticks its children in order until one does
        not fail, a reactive sequence until one does not succeed, which is what the parts do,
        so every tick is the same."""
        if not isinstance(node, Fallback) or node.memory or len(node.children) < 2:
            return None
        if ast.size(node) < COMPOSE_MIN or not self._stateless(node):
            return None
        head, *rest = node.children
        tail = self._tail(rest[0] if len(rest) == 1 else Fallback(rest), depth)
        first = self._split(head) or self._whole(head)
        if tail is None or first is None:
            return None
        return _Composed(first, tail, _FAILURE)

    def _tail(self, node: Node, depth: int) -> Any:
        """The code of a candidate's rest ``fallback(rules..., default)``: composed rule by
        rule the first time it is asked for (an anti-bloat candidate, a GP individual: each
        played once or on a few levels, where compiling its 40 nodes cost more than its
        episodes), compiled whole when asked for again (T, shared by every candidate of a
        rule: one call a tick, however many rules it has).  Every tick is the same either
        way (:meth:`_composed`)."""
        if node not in self._compiled and depth < COMPOSE_DEPTH:
            composed = self._composed(node, depth + 1)
            if composed is not None:
                self._keep(node, composed)
                return composed
        return self._whole(node)

    def _stateless(self, node: Node) -> bool:
        """:func:`btc.ast.is_stateless`, kept per subtree by identity: the candidates of a
        search share T's subtrees, so each is looked at once, not once per candidate."""
        memo = self._stateless_memo
        known = memo.get(id(node))
        if known is not None and known[0] is node:
            return known[1]
        if len(memo) > 200_000:
            memo.clear()
        stack = [node]
        while stack:  # children before their parent, iteratively
            n = stack[-1]
            known = memo.get(id(n))
            if known is not None and known[0] is n:
                stack.pop()
                continue
            pending = [c for c in n.children if (k := memo.get(id(c))) is None or k[0] is not c]
            if pending:
                stack.extend(pending)
                continue
            stack.pop()
            memo[id(n)] = (
                n,
                not ast.keeps_state(n) and all(memo[id(c)][1] for c in n.children),
            )
        return memo[id(node)][1]

    def _split(self, node: Node) -> _Composed | None:
        """A reactive ``sequence`` of conditions, then actions, as two compiled parts."""
        if not isinstance(node, ast.Sequence) or node.memory:
            return None
        kids = node.children
        cut = next((i for i, c in enumerate(kids) if self.effect(c) is not None), 0)
        if cut == 0:
            return None
        conds = kids[0] if cut == 1 else ast.Sequence(kids[:cut])
        acts = kids[cut] if cut == len(kids) - 1 else ast.Sequence(kids[cut:])
        first = self._conjunction(kids[:cut]) or self._whole(conds)
        then = self._pressing(acts) or self._whole(acts)
        if first is None or then is None:
            return None
        return _Composed(first, then, _SUCCESS)

    def _pressing(self, node: Node) -> _Part | None:
        """An action tree (:meth:`effect`) as one ``ctx.press(keys)`` call: what its compiled
        code does on every tick (each action ORs its key into the tick's keys and succeeds),
        without generating and compiling code for it."""
        keys = self.effect(node)
        if keys is None:
            return None
        part = self._parts.get(keys)
        if part is None:
            part = self._parts[keys] = _Part(methodcaller("press", keys))
        return part

    def _conjunction(self, conds: Sequence[Node]) -> _Part | None:
        """A reactive ``sequence`` of conditions and ``not``-conditions of the vocabulary,
        each inlined as ``ctx.NAME(args)``, as a closure over those calls: the compiled code's
        ticks (left to right, stopping at the first that fails), without compiling it.  The
        rule candidates of a search have many condition sets, each played by a few episodes,
        where compiling one cost more than playing it (issue 22).  None for anything else."""
        key = tuple(conds)
        part = self._parts.get(key)
        if part is not None:
            return part
        calls = []
        for c in conds:
            want = True
            if isinstance(c, Decorator) and c.name == "not" and not c.args:
                want, c = False, c.child
            call = _inline_call(c)
            if call is None:
                return None
            calls.append((call, want))
        if len(self._parts) > 4096:
            self._parts.clear()
        part = self._parts[key] = _Part(_all_hold(tuple(calls)))
        return part

    def _whole(self, node: Node) -> Any:
        """``node`` compiled in one piece (kept), or None when its code keeps state."""
        tree = self._compiled.get(node)
        if tree is None or isinstance(tree, _Composed):
            # T is played by every candidate of a rule: compiled whole, once, so that the
            # candidates of the next rule do not chain one call per rule.
            tree = self._compile(node)
            self._keep(node, tree)
        blueprint = tree.blueprint
        if blueprint.deep or blueprint.slots or blueprint.factories:
            return None
        return tree

    def _play(self, node: Node | None, level: int, trace: bool, resume: Any = None):
        """Play an episode; ``resume = (T, tick)`` says that ``node`` plays exactly like the
        stateless tree T before ``tick`` (a rule candidate before its rule first fires), so the
        episode goes on from T's last checkpoint at or before ``tick``.  Returns the result,
        the ticks simulated, and T's trace prefix (or None)."""
        level_ = self.levels[level]
        if resume is None:
            result = run_episode(
                self._tree(node), level_, trace=trace, stall_ticks=self.stall_ticks
            )
            return result, result.ticks, None
        base, tick = resume
        base_result, checkpoints = self._checkpoints(base, level)
        start = None
        for cp in checkpoints:
            if cp.world.tick > tick:
                break
            start = cp
        result = run_episode(
            self._tree(node), level_, trace=trace, stall_ticks=self.stall_ticks, start=start
        )
        begun = start.world.tick if start is not None else 0
        # T's checkpointed episode is counted by the Evaluator, once per T and level whatever
        # the number of workers, so that the counts never depend on them.
        return result, result.ticks - begun, (base_result, begun)

    def _checkpoints(self, base: Node, level: int) -> tuple[Any, list[Any]]:
        """T's checkpoints on ``level`` (played once per process and kept for the last few
        T): ``(T's traced result, checkpoints)``."""
        key = (base, level)
        kept = self._bases.get(key)
        if kept is not None:
            return kept
        checkpoints: list[Any] = []
        result = run_episode(
            self._tree(base),
            self.levels[level],
            trace=True,
            stall_ticks=self.stall_ticks,
            checkpoints=checkpoints,
        )
        if len(self._bases) >= 2 * max(1, self.n_levels):
            self._bases.pop(next(iter(self._bases)))
        self._bases[key] = (result, checkpoints)
        return result, checkpoints

    @staticmethod
    def _outcome(result: Any, cost: int | None = None) -> Outcome:
        return Outcome(
            fitness=float(result.fitness),
            won=result.status == "win",
            ticks=int(result.ticks),
            status=str(result.status),
            distance=float(result.distance),
            simulated=-1 if cost is None or cost == result.ticks else int(cost),
        )

    def run(self, node: Node | None, level: int, resume: Any = None) -> Outcome:
        result, cost, _ = self._play(node, level, False, resume)
        return self._outcome(result, cost)

    def record(self, node: Node | None, level: int) -> tuple[Outcome, dict[tuple[int, ...], int]]:
        """Play ``node`` recording the statuses every node returned on every tick (the usage
        the anti-bloat pass needs): on the compiled tree built with ``trace=True``, whose tick
        records give the node ids and statuses the reference interpreter's
        ``last_statuses`` give, several times faster (a tree past ``DEEP_TICK`` levels runs
        on the interpreter inside it all the same)."""
        if node is None:
            return self.run(None, level), {}
        fast = self._record_from_masks(node, level)
        if fast is not None:
            return fast
        tree = self._traced.get(node)
        if tree is None:
            tree = btc.compile(module_importing(node), vocabularies=[vocabulary], trace=True)
            if len(self._traced) > 256:  # anti-bloat candidates are recorded once each
                self._traced.clear()
            self._traced[node] = tree
        else:
            tree.reset()
        # The ticks' node statuses, each unlike the one before (comparing two dicts is one C
        # call; consecutive ticks mostly tick the same nodes to the same statuses).
        ticks: list[dict[str, Status]] = [{}]
        keep = ticks.append

        def on_tick(world: Any, ctx: Any) -> None:
            record = tree.last_record
            if record is not None and record.statuses != ticks[-1]:
                keep(record.statuses)

        result = run_episode(
            tree, self.levels[level], stall_ticks=self.stall_ticks, on_tick=on_tick
        )
        seen: dict[str, int] = {}
        success, failure = Status.SUCCESS, Status.FAILURE
        for statuses in ticks:
            for name, status in statuses.items():
                bit = (
                    SUCCESS_BIT
                    if status is success
                    else FAILURE_BIT
                    if status is failure
                    else RUNNING_BIT
                )
                seen[name] = seen.get(name, 0) | bit
        usage = {}
        numbering = ast.Numbering()
        for name, bits in seen.items():
            where = parse_node_id(name)[1]
            # a node more than btc.names.MAX_ADDRESS levels deep is named by its number
            address = numbering.address(node, where) if isinstance(where, int) else where
            usage[address] = bits
        return self._outcome(result), usage

    def _record_from_masks(
        self, node: Node, level: int
    ) -> tuple[Outcome, dict[tuple[int, ...], int]] | None:
        """:meth:`record` for a tree of receptive-field conditions, actions, reactive
        ``sequence``/``fallback`` and ``not``/``force_success``/``force_failure``: played as
        compiled code with the engine's trace, whose masks are the values of every such
        condition the tree saw on every tick.  Such a tree keeps no state, an action returns
        SUCCESS and a condition its value, so the statuses of every node on a tick follow from
        that tick's mask: worked out once per distinct mask, they are the statuses the traced
        tree would record (issue 22: recording took a third of a learning run).  None for any
        other tree."""
        conditions = self.levels[level].conditions
        bits = self._field_bits.get(conditions)
        if bits is None:
            bits = self._field_bits[conditions] = {c: 1 << i for i, c in enumerate(conditions)}
        if not _maskable(node, bits):
            return None
        result = run_episode(
            self._tree(node), self.levels[level], trace=True, stall_ticks=self.stall_ticks
        )
        usage: dict[tuple[int, ...], int] = {}
        relevant: dict[tuple[int, ...], int] = {}
        _relevant(node, (), bits, relevant)
        done: dict[tuple[tuple[int, ...], int], int] = {}
        for mask in set(result.trace.conditions):
            _statuses(node, (), mask, bits, usage, relevant, done)
        return self._outcome(result), usage

    def effectful(self, node: Node) -> bool:
        """True unless ticking ``node`` itself provably changes nothing in the world: a
        condition (it only reads), a control node, a built-in decorator."""
        if isinstance(node, Control):
            return False
        if isinstance(node, Decorator):
            return node.name not in PURE_DECORATORS
        return not (node.name in vocabulary and vocabulary[node.name].kind == "condition")

    def trace(self, node: Node | None, level: int, resume: Any = None) -> Trace:
        result, cost, prefix = self._play(node, level, True, resume)
        recorded = result.trace
        xs, masks, keys = recorded.xs, recorded.conditions, recorded.keys
        last_y = recorded.ys[-1] if recorded.ys else None
        if prefix is not None:  # T's ticks before the checkpoint, then the resumed ones
            base, begun = prefix
            before = base.trace
            xs = before.xs[:begun] + xs
            masks = before.conditions[:begun] + masks
            keys = before.keys[:begun] + keys
        return Trace(
            xs=tuple(xs),
            masks=tuple(masks),  # the engine records Python ints
            conditions=tuple(self.levels[level].conditions),
            died=result.status == "dead",
            outcome=self._outcome(result, cost),
            effects=tuple(keys),
            cause=_cause(result.status, result.stalled, last_y, self.levels[level]),
        )

    def shippable(self) -> PlatformerTask:
        """This task as sent to remote workers (``btc learn --cluster``): with its parsed
        levels, as a worker on another machine has btc installed but not the user's level
        files."""
        if type(self) is not PlatformerTask:
            return self
        shipped = _ShippedPlatformerTask.__new__(_ShippedPlatformerTask)
        shipped.__setstate__({**self.__getstate__(), "levels": self.levels})
        return shipped

    def level_name(self, level: int) -> str:
        """How the user named the level (its path, or path@seed)."""
        return self.names[level]

    def canonical(self, node: Node, memo: dict[int, tuple[Node, Node]] | None = None) -> Node:
        """``node`` with its action trees written as the keys they press (:func:`canonical`):
        ``sequence(jump, right)``, ``sequence(right, jump)`` and
        ``fallback(sequence(right, jump), left)`` are one tree to the cache."""
        keys = ACTION_KEYS

        def spell(pressed: int) -> list[Leaf]:
            return [Leaf(name) for name, key in keys.items() if pressed & key]

        return canonical(node, self.effect, spell, lambda a, b: a | b, memo)

    def effect(self, node: Node) -> int | None:
        """The keys ``node`` presses whenever it is ticked, if it is a stateless tree of actions
        that always returns SUCCESS; else None.

        The platformer's actions press their key and return SUCCESS, nothing else
        (``btc.stdlib.platformer.vocabulary``); a reactive or memory ``sequence`` and a
        ``parallel`` of such trees tick every child (all succeed), a ``fallback`` only its first;
        ``force_success`` passes its child's keys on.
        """
        if isinstance(node, Leaf):
            return ACTION_KEYS.get(node.name) if not node.args else None
        # Memoized by identity: canonical() asks at every level of a tree, and the learner's
        # candidates share T's subtrees (issue 22).
        known = self._effects.get(id(node))
        if known is not None and known[0] is node:
            return known[1]
        if len(self._effects) > 200_000:
            self._effects.clear()
        value = self._effect(node)
        self._effects[id(node)] = (node, value)
        return value

    def _effect(self, node: Node) -> int | None:
        effects = [self.effect(c) for c in node.children]
        if isinstance(node, Fallback):
            return effects[0]
        if None in effects:
            return None
        if isinstance(node, ast.Sequence | ast.Parallel) or (
            isinstance(node, Decorator) and node.name == "force_success"
        ):
            keys = 0
            for e in effects:
                keys |= e  # type: ignore[operator]
            return keys
        return None


#: The decorators :meth:`PlatformerTask._record_from_masks` works out: status -> status.
_MASKABLE_DECORATORS = frozenset({"not", "force_success", "force_failure"})

#: Deepest tree worked out from masks (deeper ones are recorded by the traced tree).
_MASKABLE_DEPTH = 60


def _maskable(node: Node, bits: dict[Leaf, int]) -> bool:
    """Whether every node's status on a tick follows from the tick's condition mask."""
    if ast.depth(node) > _MASKABLE_DEPTH:
        return False
    for n in ast.walk(node):
        if isinstance(n, Leaf):
            if n not in bits and not (n.name in ACTION_KEYS and not n.args):
                return False
        elif isinstance(n, Decorator):
            if n.name not in _MASKABLE_DECORATORS or n.args:
                return False
        elif not isinstance(n, ast.Sequence | Fallback) or n.memory or not n.children:
            return False
    return True


def _relevant(
    node: Node, address: tuple[int, ...], bits: dict[Leaf, int], out: dict[tuple[int, ...], int]
) -> int:
    """The condition bits of a :func:`_maskable` tree's leaves, per control or decorator node's
    address in ``out``: all of a mask that node's statuses depend on."""
    if isinstance(node, Leaf):
        return bits.get(node, 0)
    mine = 0
    for i, child in enumerate(node.children):
        mine |= _relevant(child, (*address, i), bits, out)
    out[address] = mine
    return mine


def _statuses(
    node: Node,
    address: tuple[int, ...],
    mask: int,
    bits: dict[Leaf, int],
    usage: dict[tuple[int, ...], int],
    relevant: dict[tuple[int, ...], int],
    done: dict[tuple[tuple[int, ...], int], int],
) -> int:
    """Tick ``node`` (a :func:`_maskable` tree) on a tick whose conditions are ``mask``: its
    status bit, with the status bit of every node ticked ORed into ``usage``.  A control or
    decorator node already ticked on a mask that agrees on its own conditions
    (``relevant``) has ORed all it would into ``usage``: its status comes from ``done``."""
    if isinstance(node, Leaf):
        bit = bits.get(node)
        status = SUCCESS_BIT if bit is None or mask & bit else FAILURE_BIT
        usage[address] = usage.get(address, 0) | status
        return status
    key = (address, mask & relevant[address])
    known = done.get(key)
    if known is not None:
        return known
    if isinstance(node, Decorator):
        child = _statuses(node.child, (*address, 0), mask, bits, usage, relevant, done)
        if node.name == "not":
            status = FAILURE_BIT if child == SUCCESS_BIT else SUCCESS_BIT
        else:
            status = SUCCESS_BIT if node.name == "force_success" else FAILURE_BIT
    else:
        go_on = SUCCESS_BIT if isinstance(node, ast.Sequence) else FAILURE_BIT
        status = go_on
        for i, child in enumerate(node.children):
            status = _statuses(child, (*address, i), mask, bits, usage, relevant, done)
            if status != go_on:
                break
    usage[address] = usage.get(address, 0) | status
    done[key] = status
    return status


def _inline_call(leaf: Node) -> Any:
    """``methodcaller(NAME, *args)`` for a condition leaf whose inline form is
    ``{ctx}.NAME(params...)`` (the generated code's call), else None."""
    if not isinstance(leaf, Leaf) or leaf.name not in vocabulary:
        return None
    entry = vocabulary[leaf.name]
    if entry.kind != "condition" or entry.stateful or len(leaf.args) != len(entry.params):
        return None
    params = ", ".join("{" + p.name + "}" for p in entry.params)
    spelled = "{ctx}." + leaf.name + "(" + params + ")"
    if entry.inline != spelled or not all(type(a) is int for a in leaf.args):
        return None
    return methodcaller(leaf.name, *leaf.args)


def _all_hold(calls: tuple[tuple[Any, bool], ...]) -> Any:
    """A tick that returns SUCCESS when every call is truthy (``want``) or falsy (not
    ``want``), evaluated left to right up to the first that is not, else FAILURE."""
    if len(calls) == 1:
        ((f, want),) = calls
        if want:
            return lambda ctx: _SUCCESS if f(ctx) else _FAILURE
        return lambda ctx: _FAILURE if f(ctx) else _SUCCESS

    def tick(ctx: Any) -> Status:
        for f, want in calls:
            if (not f(ctx)) is want:
                return _FAILURE
        return _SUCCESS

    return tick


class _Part:
    """A stateless part of a rule candidate ticked by a plain callable (no generated code):
    what :class:`_Composed` needs of a compiled tree."""

    __slots__ = ("tick",)

    def __init__(self, tick: Any) -> None:
        self.tick = tick

    def reset(self) -> None:
        pass


class _Composed:
    """Two compiled stateless trees played as one reactive control of them
    (:meth:`PlatformerTask._composed`): ``tick`` ticks the first and, when it returns
    ``go_on`` (FAILURE: a fallback; SUCCESS: a sequence), the second."""

    __slots__ = ("first", "then", "go_on", "tick")

    def __init__(self, first: Any, then: Any, go_on: Status) -> None:
        self.first = first
        self.then = then
        self.go_on = go_on
        if isinstance(first, _Composed) and first.go_on is _SUCCESS and go_on is _FAILURE:
            # fallback(sequence(conditions..., actions...), rest): one call a tick, not two
            # (the learner's rule candidates; the engine calls this on every tick).
            def tick(
                ctx: Any,
                conditions: Any = first.first.tick,
                actions: Any = first.then.tick,
                rest: Any = then.tick,
            ) -> Status:
                status = conditions(ctx)
                if status is _SUCCESS:
                    status = actions(ctx)
                if status is not _FAILURE:
                    return status
                return rest(ctx)

        else:

            def tick(ctx: Any, first: Any = first.tick, then: Any = then.tick) -> Status:
                status = first(ctx)
                if status is not go_on:
                    return status
                return then(ctx)

        self.tick = tick

    def reset(self) -> None:
        self.first.reset()
        self.then.reset()


class _ShippedPlatformerTask(PlatformerTask):
    """A :class:`PlatformerTask` that travels with its parsed levels: a worker on another
    machine has the learner installed but not the user's level files."""

    def __getstate__(self) -> dict[str, Any]:
        return {**super().__getstate__(), "levels": self.levels}

    def __setstate__(self, state: dict[str, Any]) -> None:
        super().__setstate__(state)
        self._levels = list(state["levels"])


def _cause(status: str, stalled: bool, last_y: float | None, level: Any) -> str:
    """What ended a platformer episode, in words (from its status and Mario's last y)."""
    if status == "win":
        return "won"
    if status == "dead":
        if last_y is not None and last_y > len(level.rows) * 16:
            return "fell into a gap"
        return "killed by an enemy"
    if stalled:
        return "blocked: no progress for the stall limit"
    return "ran out of time"
