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
- A stateful node that was not ticked on the previous tick starts afresh (it was halted).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from btc import ast
from btc.checker import Program, check
from btc.errors import BTRuntimeError
from btc.recursion import deep_call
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
            from btc.compiler import as_module

            module = as_module(source, filename)
            program = check(module, vocabularies, base_path=base_path, tree=tree).raise_for_errors()
        self.program = program
        self.record = record
        self.last_statuses: dict[str, Status] = {}
        self._clock = 0
        self._state: dict[tuple, list[Any]] = {}
        depth = max(ast.depth(t.body) for t in program.trees.values())
        self._depth = depth * max(1, len(program.trees))

    @property
    def module(self) -> ast.Module:
        return self.program.module

    @property
    def root(self) -> ast.TreeDef:
        return self.program.root

    def reset(self) -> None:
        self._clock = 0
        self._state.clear()
        self.last_statuses = {}

    def tick(self, ctx: Any) -> Status:
        self._clock += 1
        if self.record:
            self.last_statuses = {}
        root = self.program.root
        # The path of child indices from the root ("ref" marks entering a referenced tree), and
        # for each tree entered, its name and where its part of the path starts.
        self._path: list = []
        self._trees: list[tuple[str, int]] = [(root.name, 0)]
        return deep_call(self._tick, root.body, ctx, depth=self._depth)

    def _tick(self, node: ast.Node, ctx: Any) -> Status:
        status = self._evaluate(node, ctx)
        if self.record:
            name, start = self._trees[-1]
            self.last_statuses[f"{name}:{'.'.join(map(str, self._path[start:]))}"] = status
        return status

    def _child(self, node: ast.Node, i: int, ctx: Any) -> Status:
        self._path.append(i)
        try:
            return self._tick(node.children[i], ctx)
        finally:
            self._path.pop()

    def _fresh_state(self, initial: Any) -> list[Any]:
        """The [seen, value] state of the stateful node at the current path, reset if it was
        not ticked on the previous tick (it was halted)."""
        key = tuple(self._path)
        state = self._state.get(key)
        if state is None or state[0] < self._clock - 1:
            state = [self._clock, initial() if callable(initial) else initial]
            self._state[key] = state
        state[0] = self._clock
        return state

    def _evaluate(self, node: ast.Node, ctx: Any) -> Status:
        if isinstance(node, ast.Leaf):
            kind = self.program.kind(node.name)
            if kind == "tree":
                body = self.program.trees[node.name].body
                self._path.append("ref")
                self._trees.append((node.name, len(self._path)))
                try:
                    return self._tick(body, ctx)
                finally:
                    self._trees.pop()
                    self._path.pop()
            entry = self.program.entries[node.name]
            result = entry.function(ctx, *node.args)
            if kind == "condition":
                return SUCCESS if result else FAILURE
            if not isinstance(result, Status):
                raise BTRuntimeError(
                    f"'{node.name}' returned {result!r}, not a btc.Status "
                    "(actions return Status.SUCCESS, FAILURE or RUNNING)"
                )
            return result

        if isinstance(node, ast.Sequence | ast.Fallback):
            go = SUCCESS if isinstance(node, ast.Sequence) else FAILURE
            n = len(node.children)
            if not node.memory:
                for i in range(n):
                    status = self._child(node, i, ctx)
                    if status is not go:
                        return status
                return go
            state = self._fresh_state(0)
            for i in range(state[1], n):
                status = self._child(node, i, ctx)
                if status is RUNNING:
                    state[1] = i
                    return RUNNING
                if status is not go:
                    state[1] = 0
                    return status
            state[1] = 0
            return go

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
            if ok >= node.threshold:
                return SUCCESS
            if ko > n - node.threshold:
                return FAILURE
            return RUNNING

        if isinstance(node, ast.Decorator):
            name = node.name
            if name in ("not", "force_success", "force_failure"):
                status = self._child(node, 0, ctx)
                if status is RUNNING:
                    return RUNNING
                if name == "not":
                    return FAILURE if status is SUCCESS else SUCCESS
                return SUCCESS if name == "force_success" else FAILURE
            if name in ("repeat*", "retry*"):
                return self._repeat_same_tick(node, ctx)
            if name in ("repeat", "retry"):
                state = self._fresh_state(0)
                status = self._child(node, 0, ctx)
                win, lose = (SUCCESS, FAILURE) if name == "repeat" else (FAILURE, SUCCESS)
                if status is win:
                    state[1] += 1
                    if state[1] >= node.args[0]:
                        state[1] = 0
                        return win
                    return RUNNING
                if status is lose:
                    state[1] = 0
                return status
            entry = self.program.entries[name]
            state = self._fresh_state(dict)
            result = entry.function(ctx, lambda: self._child(node, 0, ctx), state[1], *node.args)
            if not isinstance(result, Status):
                raise BTRuntimeError(f"decorator '{name}' returned {result!r}, not a btc.Status")
            return result

        raise TypeError(f"cannot interpret {type(node).__name__}")

    # BehaviorTree.CPP's forms (docs/semantics.md, "BehaviorTree.CPP's forms").

    def _halt(self, i: int) -> None:
        """Halt child ``i`` of the node at the current path, which is running: everything
        below it starts afresh (BehaviorTree.CPP's ``haltChild``)."""
        prefix = tuple(self._path) + (i,)
        k = len(prefix)
        for key in [key for key in self._state if key[:k] == prefix]:
            del self._state[key]

    def _parallel_memory(self, node: ast.Parallel, ctx: Any) -> Status:
        """``parallel*``: BehaviorTree.CPP 4's ``ParallelNode::tick`` (src/controls/
        parallel_node.cpp) with success_count m and failure_count N - m + 1."""
        n = len(node.children)
        m = node.threshold
        state = self._fresh_state(lambda: [set(), 0, 0])  # finished children, successes, failures
        done = state[1][0]
        for i in range(n):
            if i not in done:
                status = self._child(node, i, ctx)
                if status is SUCCESS:
                    done.add(i)
                    state[1][1] += 1
                elif status is FAILURE:
                    done.add(i)
                    state[1][2] += 1
            ok, ko = state[1][1], state[1][2]
            decided = SUCCESS if ok >= m else FAILURE if n - ko < m or ko == n - m + 1 else None
            if decided is not None:
                # resetChildren: the children still running are halted (the ones that finished
                # only lose their status, which btc does not keep)
                for j in range(n):
                    if j not in done:
                        self._halt(j)
                state[1] = [set(), 0, 0]
                return decided
        return RUNNING

    def _repeat_same_tick(self, node: ast.Decorator, ctx: Any) -> Status:
        """``repeat*(n)`` / ``retry*(n)``: BehaviorTree.CPP 4's ``RepeatNode`` / ``RetryNode``
        (src/decorators/repeat_node.cpp, retry_node.cpp): a child that completes after being
        RUNNING is ticked again in the same tick; one that completes at once yields RUNNING."""
        win, lose = (SUCCESS, FAILURE) if node.name == "repeat*" else (FAILURE, SUCCESS)
        limit = node.args[0]
        state = self._fresh_state(lambda: [0, None])  # count, tick the child was last RUNNING
        while True:
            was_running = state[1][1] == self._clock - 1
            status = self._child(node, 0, ctx)
            if status is RUNNING:
                state[1][1] = self._clock
                return RUNNING
            state[1][1] = None  # resetChild: the child is IDLE again
            if status is lose:
                state[1][0] = 0
                return lose
            state[1][0] += 1
            if limit != -1 and state[1][0] >= limit:
                state[1][0] = 0
                return win
            if not was_running:
                return RUNNING  # BehaviorTree.CPP yields after a child that completed at once


def interpret(
    source: str | ast.Module | ast.Node,
    vocabularies: Iterable[Vocabulary] = (),
    **options: Any,
) -> Interpreter:
    """An :class:`Interpreter` for ``source`` (the oracle for :func:`btc.compile`)."""
    return Interpreter(source, vocabularies, **options)
