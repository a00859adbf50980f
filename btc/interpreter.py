"""The reference interpreter: the paper's semantics, written as plainly as possible.

It walks the checked AST on every tick.  It is the oracle the compiler is tested against (the two
must agree on every tick of every tree), and it can record the status every node returned on the
last tick (``record=True``), which ``btc run --trace`` and ``btc render --highlight`` use.

Node ids in :attr:`Interpreter.last_statuses` are ``"<tree>:<i>.<j>..."``: the tree's name and the
path of child indices inside its body (``"main:"`` is the root body, ``"main:0.1"`` its first
child's second child).  A referenced tree records under its own name.

Semantics (DESIGN.md section 3, and for the stateful nodes, what the compiler documents):

- sequence: the first child FAILURE or RUNNING is returned, else SUCCESS; fallback: the first
  SUCCESS or RUNNING, else FAILURE; ``sequence*`` / ``fallback*`` resume at the child that was
  RUNNING on the previous tick.
- parallel(m) over N: tick all; SUCCESS if at least m succeed, FAILURE if more than N - m fail,
  else RUNNING.
- not swaps SUCCESS and FAILURE; force_success / force_failure map both to one (RUNNING stays).
- repeat(n): one child tick per tick; each SUCCESS counts, the n-th returns SUCCESS, earlier ones
  RUNNING; FAILURE returns FAILURE and resets the count.  retry(n) is the mirror image (counting
  FAILUREs), as in py_trees' ``Repeat`` and ``Retry``.
- Halting (docs/semantics.md): a reactive sequence or fallback that stops at a child halts
  the children after it; a parallel that completes halts its children; a vocabulary decorator
  that completes halts its child; ``halt()`` halts the whole tree.  Only RUNNING nodes are
  halted, children before parents, left to right.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from btc import ast
from btc.checker import Program, check
from btc.display import svg
from btc.errors import BTRuntimeError
from btc.names import node_id
from btc.parser import as_module
from btc.recursion import deep_call
from btc.runtime import (
    ActionRunner,
    Blackboard,
    DecoratorRunner,
    FunctionDecoratorRunner,
    Place,
    Port,
    bad_status,
    read_port,
    runtime_error,
)
from btc.status import FAILURE, RUNNING, SUCCESS, Status
from btc.vocabulary import Vocabulary

__all__ = ["Interpreter", "interpret"]


class Interpreter:
    """Ticks a checked program by walking its AST.  Same interface as :class:`btc.Tree`."""

    def __init__(
        self,
        source: str | ast.Module | ast.Node | Program,
        vocabularies: Iterable[Vocabulary] = (),
        *,
        tree: str | None = None,
        filename: str | None = None,
        base_path: str | None = None,
        record: bool = False,
    ) -> None:
        if isinstance(source, Program):
            program = source
        else:
            module = as_module(source, filename)
            program = check(module, vocabularies, base_path=base_path, tree=tree).raise_for_errors()
        self.program = program
        self.record = record
        self.last_statuses: dict[str, Status] = {}
        # State of the stateful nodes, by path: counters and positions ([value]), and the
        # runners of stateful leaves and vocabulary decorators.
        self._state: dict[tuple, list[int]] = {}
        self._runners: dict[tuple, Any] = {}
        #: paths of the stateful nodes that returned RUNNING and were not halted since
        self._active: set[tuple] = set()
        self._ids: dict[tuple, str] = {}
        #: what the tree's ``{key}`` ports read and write
        self.blackboard = Blackboard(program.key_types)
        self._path: list = []
        self._trees: list[tuple[str, int]] = [(program.root.name, 0)]
        self._observers: list[Any] = []
        self._ticks = 0
        self._halted: list[str] = []
        #: the :class:`btc.trace.TickRecord` of the last tick (when observed or recording)
        self.last_record: Any = None
        depth = max([program.expanded[2]] + [ast.depth(t.body) for t in program.trees.values()])
        self._depth = depth * 4  # a few frames per level

    @property
    def module(self) -> ast.Module:
        return self.program.module

    @property
    def root(self) -> ast.TreeDef:
        return self.program.root

    def _repr_svg_(self) -> str | None:  # Jupyter: the picture of the whole program
        return svg(self.program.module, kinds=self.program.kind)

    def __repr__(self) -> str:
        return f"<btc.Interpreter {self.program.root.name!r} of {ast.size(self.root.body)} nodes>"

    def reset(self) -> None:
        for runner in self._runners.values():
            runner.reset()
        self._state.clear()
        self._active.clear()
        self.last_statuses = {}
        self.last_record = None
        self._ticks = 0

    def observe(self, observer: Any) -> Any:
        """Call ``observer(record)`` after every tick with a :class:`btc.trace.TickRecord`."""
        self._observers.append(observer)
        self.record = True
        return observer

    def tick(self, ctx: Any) -> Status:
        if self.record:
            self.last_statuses = {}
        self._halted = []
        root = self.program.root
        # The path of child indices from the root ("ref" marks entering a referenced tree), and
        # for each tree entered, its name and where its part of the path starts.
        self._path = []
        self._trees = [(root.name, 0)]
        status = deep_call(self._tick, root.body, ctx, depth=self._depth)
        self._ticks += 1
        if self.record:
            from btc.trace import TickRecord

            self.last_record = TickRecord(self._ticks, status, self.last_statuses, self._halted)
            for observer in self._observers:
                observer(self.last_record)
        return status

    def halt(self, ctx: Any = None) -> None:
        """Halt every node that is RUNNING (children before parents, left to right)."""
        self._halted = []
        self._halt_under((), ctx)
        if self._observers:
            from btc.trace import TickRecord

            record = TickRecord(self._ticks, None, {}, self._halted)
            for observer in self._observers:
                observer(record)

    # -- halting -------------------------------------------------------------------------------

    def _halt_under(self, prefix: tuple, ctx: Any) -> None:
        """Halt the RUNNING stateful nodes at or below ``prefix``, in post-order (a node's
        children, left to right, before the node itself: docs/semantics.md)."""
        n = len(prefix)
        doomed = [key for key in self._active if key[:n] == prefix]
        doomed.sort(key=_post_order)
        for key in doomed:
            self._active.discard(key)
            runner = self._runners.get(key)
            if runner is not None and runner.halt(ctx):
                self._halted.append(self._ids[key])
            state = self._state.get(key)
            if state is not None:
                state[:] = [0] * len(state)

    def _halt_children(self, node: ast.Node, first: int, ctx: Any) -> None:
        if not self._active:
            return
        for j in range(first, len(node.children)):
            self._halt_under((*self._path, j), ctx)

    def _done(self, status: Status) -> Status:
        """Record whether the stateful node at the current path is RUNNING."""
        key = tuple(self._path)
        if status is RUNNING:
            self._active.add(key)
        else:
            self._active.discard(key)
        return status

    # -- ticking -------------------------------------------------------------------------------

    def _tick(self, node: ast.Node, ctx: Any) -> Status:
        status = self._evaluate(node, ctx)
        if self.record:
            self.last_statuses[self._node_id()] = status
        return status

    def _node_id(self) -> str:
        name, start = self._trees[-1]
        return node_id(name, self._path[start:])

    def _child(self, node: ast.Node, i: int, ctx: Any) -> Status:
        self._path.append(i)
        try:
            return self._tick(node.children[i], ctx)
        finally:
            self._path.pop()

    def _counter(self, size: int = 1) -> list[int]:
        key = tuple(self._path)
        state = self._state.get(key)
        if state is None:
            state = self._state[key] = [0] * size
        return state

    def _place(self, node: ast.Leaf | ast.Decorator, kind: str) -> Place:
        return Place.of(node, kind, self.program.module_of(self._trees[-1][0]))

    def _runner(self, make: Any) -> Any:
        key = tuple(self._path)
        runner = self._runners.get(key)
        if runner is None:
            runner = self._runners[key] = make()
            self._ids[key] = self._node_id()
        return runner

    def _args(self, node: ast.Leaf | ast.Decorator, entry: Any, kind: str) -> tuple:
        """The arguments to call with: literals, the values of input ports, output ports."""
        if not any(isinstance(a, ast.Ref) for a in node.args):
            return node.args
        place = self._place(node, kind)
        out = []
        for param, value in zip(entry.params, node.args, strict=False):
            if not isinstance(value, ast.Ref):
                out.append(value)
            elif param.direction == "out":
                out.append(Port(self.blackboard, value.key, param.type, place))
            else:
                out.append(read_port(self.blackboard, value.key, place))
        return tuple(out)

    def _evaluate(self, node: ast.Node, ctx: Any) -> Status:
        if isinstance(node, ast.Leaf):
            kind = self.program.kind(node.name)
            if kind == "tree":
                body = self.program.body_of(node)
                self._path.append("ref")
                self._trees.append((node.name, len(self._path)))
                try:
                    return self._tick(body, ctx)
                finally:
                    self._trees.pop()
                    self._path.pop()
            entry = self.program.entries[node.name]
            if entry.stateful:
                place = self._place(node, "action")
                runner = self._runner(lambda: ActionRunner(entry.function, place))
                return self._done(runner(ctx, *self._args(node, entry, "action")))
            args = self._args(node, entry, kind)
            try:
                result = entry.function(ctx, *args)
            except BTRuntimeError:
                raise
            except Exception as e:
                raise runtime_error(
                    self._place(node, kind), f"raised {type(e).__name__}: {e}"
                ) from e
            if kind == "condition":
                if isinstance(result, Status):
                    raise bad_status(self._place(node, kind), result)
                return SUCCESS if result else FAILURE
            if not isinstance(result, Status):
                raise bad_status(self._place(node, kind), result)
            return result

        if isinstance(node, ast.Sequence | ast.Fallback):
            go = SUCCESS if isinstance(node, ast.Sequence) else FAILURE
            n = len(node.children)
            if not node.memory:
                for i in range(n):
                    status = self._child(node, i, ctx)
                    if status is not go:
                        self._halt_children(node, i + 1, ctx)
                        return status
                return go
            # Only the child at the remembered position can be RUNNING, and it is ticked
            # first: a memory node never halts a child while ticking.
            state = self._counter()
            for i in range(state[0], n):
                status = self._child(node, i, ctx)
                if status is RUNNING:
                    state[0] = i
                    return self._done(RUNNING)
                if status is not go:
                    state[0] = 0
                    return self._done(status)
            state[0] = 0
            return self._done(go)

        if isinstance(node, ast.Parallel) and node.memory:
            return self._parallel_memory(node, ctx)

        if isinstance(node, ast.Parallel):
            n = len(node.children)
            ok = ko = 0
            for i in range(n):
                status = self._child(node, i, ctx)
                if status is SUCCESS:
                    ok += 1
                elif status is FAILURE:
                    ko += 1
            result = RUNNING
            if ok >= node.threshold:
                result = SUCCESS
            elif ko > n - node.threshold:
                result = FAILURE
            if result is not RUNNING:
                self._halt_children(node, 0, ctx)
            return result

        if isinstance(node, ast.Decorator):
            name = node.name
            if name in ast.STATELESS_DECORATORS:
                status = self._child(node, 0, ctx)
                if status is RUNNING:
                    return RUNNING
                if name == "not":
                    return FAILURE if status is SUCCESS else SUCCESS
                return SUCCESS if name == "force_success" else FAILURE
            if name in ("repeat*", "retry*"):
                return self._repeat_same_tick(node, ctx)
            if name in ("repeat", "retry"):
                state = self._counter()
                status = self._child(node, 0, ctx)
                win, lose = (SUCCESS, FAILURE) if name == "repeat" else (FAILURE, SUCCESS)
                if status is win:
                    state[0] += 1
                    if state[0] >= node.args[0]:
                        state[0] = 0
                        return self._done(win)
                    return self._done(RUNNING)
                if status is lose:
                    state[0] = 0
                return self._done(status)
            entry = self.program.entries[name]
            place = self._place(node, "decorator")
            if entry.stateful:
                runner = self._runner(lambda: DecoratorRunner(entry.function, place))
            else:
                runner = self._runner(lambda: FunctionDecoratorRunner(entry.function, place))
            args = self._args(node, entry, "decorator")
            status = runner(ctx, lambda: self._child(node, 0, ctx), *args)
            if status is not RUNNING:
                self._halt_children(node, 0, ctx)
            return self._done(status)

        raise TypeError(f"cannot interpret {type(node).__name__}")

    # BehaviorTree.CPP's forms (docs/semantics.md, "BehaviorTree.CPP's forms").

    def _parallel_memory(self, node: ast.Parallel, ctx: Any) -> Status:
        """``parallel*``: BehaviorTree.CPP 4's ``ParallelNode::tick`` (src/controls/
        parallel_node.cpp) with success_count m and failure_count N - m + 1.  Its state is
        [bit mask of the finished children, successes, failures], zeroed when it is halted."""
        n = len(node.children)
        m = node.threshold
        state = self._counter(3)
        for i in range(n):
            bit = 1 << i
            if not state[0] & bit:
                status = self._child(node, i, ctx)
                if status is SUCCESS:
                    state[0] |= bit
                    state[1] += 1
                elif status is FAILURE:
                    state[0] |= bit
                    state[2] += 1
            ok, ko = state[1], state[2]
            decided = SUCCESS if ok >= m else FAILURE if n - ko < m or ko == n - m + 1 else None
            if decided is not None:
                # resetChildren: the children still running are halted, left to right (the
                # ones that finished only lose their status, which btc does not keep)
                mask = state[0]
                state[:] = [0, 0, 0]
                if self._active:
                    for j in range(n):
                        if not mask & (1 << j):
                            self._halt_under((*self._path, j), ctx)
                return self._done(decided)
        return self._done(RUNNING)

    def _repeat_same_tick(self, node: ast.Decorator, ctx: Any) -> Status:
        """``repeat*(n)`` / ``retry*(n)``: BehaviorTree.CPP 4's ``RepeatNode`` / ``RetryNode``
        (src/decorators/repeat_node.cpp, retry_node.cpp): a child that completes after being
        RUNNING is ticked again in the same tick; one that completes at once yields RUNNING.
        Its state is [count, 1 if the child is RUNNING], zeroed when it is halted."""
        win, lose = (SUCCESS, FAILURE) if node.name == "repeat*" else (FAILURE, SUCCESS)
        limit = node.args[0]
        state = self._counter(2)
        while True:
            was_running = state[1]
            status = self._child(node, 0, ctx)
            if status is RUNNING:
                state[1] = 1
                return self._done(RUNNING)
            state[1] = 0  # resetChild: the child is IDLE again
            if status is lose:
                state[0] = 0
                return self._done(lose)
            state[0] += 1
            if limit != -1 and state[0] >= limit:
                state[0] = 0
                return self._done(win)
            if not was_running:
                # BehaviorTree.CPP yields after a child that completed at once
                return self._done(RUNNING)


def _post_order(key: tuple) -> tuple:
    # Children before their parent, siblings left to right; "ref" (entering a referenced
    # tree) is the only child of its leaf.
    return (*(-1 if step == "ref" else step for step in key), float("inf"))


def interpret(
    source: str | ast.Module | ast.Node,
    vocabularies: Iterable[Vocabulary] = (),
    **options: Any,
) -> Interpreter:
    """An :class:`Interpreter` for ``source`` (the oracle for :func:`btc.compile`)."""
    return Interpreter(source, vocabularies, **options)
