"""The reference interpreter: the paper's semantics, written as plainly as possible.

It walks the checked AST on every tick.  It is the oracle the compiler is tested against (the two
must agree on every tick of every tree), and it can record the status every node returned on the
last tick (``record=True``), which ``btc run --trace`` and ``btc render --highlight`` use.

Node ids in :attr:`Interpreter.last_statuses` are ``"<tree>:<i>.<j>..."``: the tree's name and the
path of child indices inside its body (``"main:"`` is the root body, ``"main:0.1"`` its first
child's second child), or ``"<tree>:~<n>"`` for a node more than ``btc.names.MAX_ADDRESS``
levels deep, its preorder number in the body (:mod:`btc.names`).  A referenced tree records
under its own name.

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

How it walks (issue 13: no recursion proportional to the tree's depth).  A tick is a loop over
an explicit stack.  Each control node and decorator is ticked by a generator method named after
its class, ``visit_<ClassName>`` as in :class:`ast.NodeVisitor`: it yields a child to tick and
receives that child's status, and its frame keeps what the recursive form kept on the call
stack (the child index reached, a parallel's counts).  The loop in :meth:`Interpreter._run`
holds the generators of the nodes being ticked, innermost last, and only ever resumes the top
one, so the Python stack stays a few frames deep however deep the tree is.  Leaves are called
directly by their visitor.  A vocabulary decorator is the one exception: its Python function
calls its child itself, so ticking that child starts a nested loop; the Python stack grows with
the number of vocabulary decorators nested on one path (not with depth), and past
``NESTED_DECORATORS`` of them the rest runs on a big stack (btc.recursion), up to
``MAX_NESTED_DECORATORS``, past which ticking is a BTRuntimeError.

Each node instance (a node at one place of the expanded tree: a tree referenced twice has two)
gets an integer key the first time it is ticked; per key the interpreter keeps the keys of its
children, the status it last returned, and for stateful nodes their counters and runners.  A
node's descendants can only be RUNNING if the node itself last returned RUNNING (every node that
completes has completed or halted everything below it), so halting walks down the RUNNING keys
only, children before parents, left to right.
"""

from __future__ import annotations

from collections.abc import Callable, Generator, Iterable
from typing import Any

from btc import ast, names
from btc.checker import Program, check
from btc.display import svg
from btc.errors import BTRuntimeError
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

__all__ = ["Interpreter", "interpret", "NESTED_DECORATORS", "MAX_NESTED_DECORATORS"]

#: Vocabulary decorators nested on one path (each one's Python function calls its child, a few
#: Python frames a level) past which their children tick on a big stack (btc.recursion).
NESTED_DECORATORS = 30
#: Most vocabulary decorators nested on one path: past this a tick is a BTRuntimeError naming
#: the decorator (issue 13: a clear error where recursion must stay).  Six Python frames a level
#: (the runner, the function, its child callback, the nested loop) keep 10,000 of them well
#: inside the big stack's raised recursion limit (btc.recursion: 200,000 frames).
MAX_NESTED_DECORATORS = 10_000

#: What a visitor gives the loop: a status, or the generator of a node that ticks children
#: (it yields ``(child, key)`` and is sent the child's status; it returns its own status).
Visit = Status | Generator[tuple[ast.Node, int], Status, Status]

_REF = -1  # the step of a referenced tree's body below its leaf (the leaf's only "child")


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
        # Node instances by integer key (0: the root tree's body), allocated on first tick: the
        # parent's key, the step from it (child index, or _REF), the tree the node is written
        # in, the children's keys, and the status the node last returned.
        self._parent: list[int] = [-1]
        self._step: list[int] = [0]
        self._tree: list[str] = [program.root.name]
        self._kids: list[list[int] | None] = [None]
        self._last: list[Status | None] = [None]
        # ... and the depth below its tree's body, and the node of each instance that has
        # children (the preorder numbers of deep ids are found from it: _number).
        self._depth: list[int] = [0]
        self._node: list[ast.Node | None] = [None]
        # State of the stateful nodes by key: counters and positions, and the runners of
        # stateful leaves and vocabulary decorators.
        self._state: dict[int, list[int]] = {}
        self._runners: dict[int, Any] = {}
        #: keys of the stateful nodes that returned RUNNING and were not halted since
        self._active: set[int] = set()
        #: node ids (``"<tree>:<path>"``) by key, built once per instance when first asked for
        self._ids: dict[int, str] = {0: f"{program.root.name}:"}
        #: preorder numbers by key, for the ids of nodes deeper than names.MAX_ADDRESS
        self._numbers: dict[int, int] = {0: 0}
        self._numbering = ast.Numbering()
        #: what the tree's ``{key}`` ports read and write
        self.blackboard = Blackboard(program.key_types)
        self._observers: list[Any] = []
        self._ticks = 0
        self._halted: list[str] = []
        self._nested = 0  # vocabulary decorators whose function is ticking its child now
        #: the :class:`btc.trace.TickRecord` of the last tick (when observed or recording)
        self.last_record: Any = None
        self._visitors: dict[type, Callable[[Any, int, Any], Visit]] = {}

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
        self._last[:] = [None] * len(self._last)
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
        status = self._run(self.program.root.body, 0, ctx)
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
        if self._last[0] is RUNNING:
            self._halt_at(0, ctx)
        if self._observers:
            from btc.trace import TickRecord

            record = TickRecord(self._ticks, None, {}, self._halted)
            for observer in self._observers:
                observer(record)

    # -- the loop ------------------------------------------------------------------------------

    def _run(self, node: ast.Node, key: int, ctx: Any) -> Status:
        """Tick ``node`` (instance ``key``) and everything it ticks, on an explicit stack."""
        visitors = self._visitors
        last = self._last
        record = self.record
        #: generators of the nodes waiting for a child's status, with their keys
        stack: list[tuple[Generator, int]] = []
        visit = visitors.get(node.__class__) or self._visitor(node.__class__)
        result = visit(node, key, ctx)
        try:
            while True:
                if result.__class__ is Status:  # the node at `key` is done
                    last[key] = result
                    if record:
                        self.last_statuses[self._id(key)] = result
                    if not stack:
                        return result  # type: ignore[return-value]
                    sent: Status | None = result  # type: ignore[assignment]
                else:  # a node that ticks children: its generator asks for the first one
                    stack.append((result, key))  # type: ignore[arg-type]
                    sent = None
                gen, key = stack[-1]
                try:
                    node, key = gen.send(sent)
                except StopIteration as done:  # the generator returned its node's status
                    stack.pop()
                    result = done.value
                    continue
                visit = visitors.get(node.__class__) or self._visitor(node.__class__)
                result = visit(node, key, ctx)
        except BaseException:
            # Ticking stopped half way: the nodes still being ticked may have RUNNING nodes
            # below them now; so that halt() finds those, they count as RUNNING (a node marked
            # RUNNING that is not only makes halting look under it).
            for _, waiting in stack:
                last[waiting] = RUNNING
            last[key] = RUNNING
            raise

    def _visitor(self, cls: type) -> Callable[[Any, int, Any], Visit]:
        """The ``visit_<ClassName>`` method for a node class (or its nearest base's)."""
        for base in cls.__mro__:
            method = getattr(self, "visit_" + base.__name__, None)
            if method is not None:
                self._visitors[cls] = method
                return method
        raise TypeError(f"cannot interpret {cls.__name__}")

    def _kids_of(self, key: int, node: ast.Node, count: int, tree: str | None = None) -> list[int]:
        """The keys of the ``count`` children of instance ``key`` of ``node`` (allocated the
        first time); ``tree``: the one child is the body of that referenced tree."""
        kids = self._kids[key]
        if kids is None:
            first = len(self._parent)
            kids = self._kids[key] = list(range(first, first + count))
            self._parent.extend([key] * count)
            if tree is None:
                self._step.extend(range(count))
                self._tree.extend([self._tree[key]] * count)
                self._depth.extend([self._depth[key] + 1] * count)
                self._node[key] = node
            else:
                self._step.append(_REF)
                self._tree.append(tree)
                self._depth.append(0)
            self._node.extend([None] * count)
            self._kids.extend([None] * count)
            self._last.extend([None] * count)
        return kids

    def _id(self, key: int) -> str:
        """``"<tree>:<i>.<j>..."`` (:func:`btc.names.node_id`): the tree the node is written in,
        and the path of child indices from that tree's body — built from the parent's id —, or
        ``"<tree>:~<n>"`` (:func:`btc.names.numbered_id`) deeper than ``names.MAX_ADDRESS``, so
        that the ids of a deep tree are short and cost time linear in its size."""
        ids = self._ids
        text = ids.get(key)
        if text is not None:
            return text
        if self._depth[key] > names.MAX_ADDRESS:
            text = ids[key] = names.numbered_id(self._tree[key], self._number(key))
            return text
        # Up to the nearest instance of the same tree whose id is known, or the tree's body
        # (its ancestors are in another tree, and may have numbered ids).
        parent, steps = self._parent, self._step
        pending = []
        while key not in ids and steps[key] != _REF:
            pending.append(key)
            key = parent[key]
        text = ids.get(key)
        if text is None:  # the body of a referenced tree
            text = ids[key] = f"{self._tree[key]}:"
        for key in reversed(pending):
            step = steps[key]
            text = f"{text}{step}" if text[-1] == ":" else f"{text}.{step}"
            ids[key] = text
        return text

    def _number(self, key: int) -> int:
        """The preorder number of instance ``key`` in its tree's body (btc.ast.Numbering),
        from the nearest instance above it whose number is known."""
        numbers, parent, steps, node = self._numbers, self._parent, self._step, self._node
        pending = []
        while key not in numbers and steps[key] != _REF:
            pending.append(key)
            key = parent[key]
        number = numbers.setdefault(key, 0)  # a referenced tree's body is 0 of its tree
        for key in reversed(pending):
            number += self._numbering.offsets(node[parent[key]])[steps[key]]  # type: ignore[arg-type]
            numbers[key] = number
        return number

    # -- halting -------------------------------------------------------------------------------

    def _halt_at(self, top: int, ctx: Any) -> None:
        """Halt the RUNNING stateful nodes at or below instance ``top``, in post-order (a
        node's children, left to right, before the node itself: docs/semantics.md).  Only
        nodes that last returned RUNNING can have RUNNING nodes below them."""
        last, kids_of = self._last, self._kids
        stack = [(top, 0)]
        while stack:
            key, j = stack.pop()
            kids = kids_of[key]
            if kids is not None:
                n = len(kids)
                while j < n and last[kids[j]] is not RUNNING:
                    j += 1
                if j < n:
                    stack.append((key, j + 1))
                    stack.append((kids[j], 0))
                    continue
            last[key] = None
            if key in self._active:
                self._active.discard(key)
                runner = self._runners.get(key)
                if runner is not None and runner.halt(ctx):
                    self._halted.append(self._id(key))
                state = self._state.get(key)
                if state is not None:
                    state[:] = [0] * len(state)

    def _halt_kids(self, kids: list[int], first: int, ctx: Any) -> None:
        """Halt the children ``first, first + 1, ...`` (their RUNNING nodes)."""
        if not self._active:
            return
        last = self._last
        for j in range(first, len(kids)):
            if last[kids[j]] is RUNNING:
                self._halt_at(kids[j], ctx)

    def _done(self, key: int, status: Status) -> Status:
        """Record whether the stateful node ``key`` is RUNNING."""
        if status is RUNNING:
            self._active.add(key)
        else:
            self._active.discard(key)
        return status

    # -- node state ----------------------------------------------------------------------------

    def _counter(self, key: int, size: int = 1) -> list[int]:
        state = self._state.get(key)
        if state is None:
            state = self._state[key] = [0] * size
        return state

    def _place(self, node: ast.Leaf | ast.Decorator, kind: str, key: int) -> Place:
        return Place.of(node, kind, self.program.module_of(self._tree[key]))

    def _runner(self, key: int, make: Any) -> Any:
        runner = self._runners.get(key)
        if runner is None:
            runner = self._runners[key] = make()
        return runner

    def _args(self, node: ast.Leaf | ast.Decorator, entry: Any, kind: str, key: int) -> tuple:
        """The arguments to call with: literals, the values of input ports, output ports."""
        if not any(isinstance(a, ast.Ref) for a in node.args):
            return node.args
        place = self._place(node, kind, key)
        out = []
        for param, value in zip(entry.params, node.args, strict=False):
            if not isinstance(value, ast.Ref):
                out.append(value)
            elif param.direction == "out":
                out.append(Port(self.blackboard, value.key, param.type, place))
            else:
                out.append(read_port(self.blackboard, value.key, place))
        return tuple(out)

    # -- the visitors: one per node class ------------------------------------------------------

    def visit_Leaf(self, node: ast.Leaf, key: int, ctx: Any) -> Visit:
        kind = self.program.kind(node.name)
        if kind == "tree":
            body = self.program.body_of(node)
            return _tick_one(body, self._kids_of(key, node, 1, node.name)[0])
        entry = self.program.entries[node.name]
        if entry.stateful:
            place = self._place(node, "action", key)
            runner = self._runner(key, lambda: ActionRunner(entry.function, place))
            return self._done(key, runner(ctx, *self._args(node, entry, "action", key)))
        args = self._args(node, entry, kind, key)
        try:
            result = entry.function(ctx, *args)
        except BTRuntimeError:
            raise
        except Exception as e:
            raise runtime_error(
                self._place(node, kind, key), f"raised {type(e).__name__}: {e}"
            ) from e
        if kind == "condition":
            if isinstance(result, Status):
                raise bad_status(self._place(node, kind, key), result)
            return SUCCESS if result else FAILURE
        if not isinstance(result, Status):
            raise bad_status(self._place(node, kind, key), result)
        return result

    def visit_Sequence(self, node: ast.Sequence | ast.Fallback, key: int, ctx: Any) -> Visit:
        go = SUCCESS if isinstance(node, ast.Sequence) else FAILURE
        children = node.children
        n = len(children)
        kids = self._kids_of(key, node, n)
        if not node.memory:
            for i in range(n):
                status = yield children[i], kids[i]
                if status is not go:
                    self._halt_kids(kids, i + 1, ctx)
                    return status
            return go
        # Only the child at the remembered position can be RUNNING, and it is ticked
        # first: a memory node never halts a child while ticking.
        state = self._counter(key)
        for i in range(state[0], n):
            status = yield children[i], kids[i]
            if status is RUNNING:
                state[0] = i
                return self._done(key, RUNNING)
            if status is not go:
                state[0] = 0
                return self._done(key, status)
        state[0] = 0
        return self._done(key, go)

    visit_Fallback = visit_Sequence

    def visit_Parallel(self, node: ast.Parallel, key: int, ctx: Any) -> Visit:
        if node.memory:
            return self._parallel_memory(node, key, ctx)
        return self._parallel(node, key, ctx)

    def _parallel(self, node: ast.Parallel, key: int, ctx: Any) -> Visit:
        children = node.children
        n = len(children)
        kids = self._kids_of(key, node, n)
        ok = ko = 0
        for i in range(n):
            status = yield children[i], kids[i]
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
            self._halt_kids(kids, 0, ctx)
        return result

    def visit_Decorator(self, node: ast.Decorator, key: int, ctx: Any) -> Visit:
        name = node.name
        if name in ast.STATELESS_DECORATORS:
            return self._invert(node, key)
        if name in ("repeat*", "retry*"):
            return self._repeat_same_tick(node, key)
        if name in ("repeat", "retry"):
            return self._repeat(node, key)
        entry = self.program.entries[name]
        place = self._place(node, "decorator", key)
        if entry.stateful:
            runner = self._runner(key, lambda: DecoratorRunner(entry.function, place))
        else:
            runner = self._runner(key, lambda: FunctionDecoratorRunner(entry.function, place))
        args = self._args(node, entry, "decorator", key)
        kids = self._kids_of(key, node, 1)
        child, kid = node.child, kids[0]
        # The decorator's function calls its child when it wants: a nested loop ticks it.
        status = runner(ctx, lambda: self._run_nested(child, kid, ctx, place), *args)
        if status is not RUNNING:
            self._halt_kids(kids, 0, ctx)
        return self._done(key, status)

    def _run_nested(self, node: ast.Node, key: int, ctx: Any, place: Place) -> Status:
        self._nested += 1
        try:
            if self._nested > MAX_NESTED_DECORATORS:
                raise runtime_error(
                    place,
                    f"is nested under more than {MAX_NESTED_DECORATORS:,} vocabulary "
                    "decorators on one path (each one's Python function calls its child; "
                    "docs/semantics.md)",
                )
            if self._nested > NESTED_DECORATORS:
                return deep_call(self._run, node, key, ctx)
            return self._run(node, key, ctx)
        finally:
            self._nested -= 1

    def _invert(self, node: ast.Decorator, key: int) -> Visit:
        """``not`` / ``force_success`` / ``force_failure``: RUNNING passes through."""
        status = yield node.child, self._kids_of(key, node, 1)[0]
        if status is RUNNING:
            return RUNNING
        if node.name == "not":
            return FAILURE if status is SUCCESS else SUCCESS
        return SUCCESS if node.name == "force_success" else FAILURE

    def _repeat(self, node: ast.Decorator, key: int) -> Visit:
        """``repeat(n)`` / ``retry(n)``: one child tick per tick, counting wins."""
        state = self._counter(key)
        status = yield node.child, self._kids_of(key, node, 1)[0]
        win, lose = (SUCCESS, FAILURE) if node.name == "repeat" else (FAILURE, SUCCESS)
        if status is win:
            state[0] += 1
            if state[0] >= node.args[0]:
                state[0] = 0
                return self._done(key, win)
            return self._done(key, RUNNING)
        if status is lose:
            state[0] = 0
        return self._done(key, status)

    # BehaviorTree.CPP's forms (docs/semantics.md, "BehaviorTree.CPP's forms").

    def _parallel_memory(self, node: ast.Parallel, key: int, ctx: Any) -> Visit:
        """``parallel*``: BehaviorTree.CPP 4's ``ParallelNode::tick`` (src/controls/
        parallel_node.cpp) with success_count m and failure_count N - m + 1.  Its state is
        [bit mask of the finished children, successes, failures], zeroed when it is halted."""
        children = node.children
        n = len(children)
        m = node.threshold
        kids = self._kids_of(key, node, n)
        state = self._counter(key, 3)
        for i in range(n):
            bit = 1 << i
            if not state[0] & bit:
                status = yield children[i], kids[i]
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
                        if not mask & (1 << j) and self._last[kids[j]] is RUNNING:
                            self._halt_at(kids[j], ctx)
                return self._done(key, decided)
        return self._done(key, RUNNING)

    def _repeat_same_tick(self, node: ast.Decorator, key: int) -> Visit:
        """``repeat*(n)`` / ``retry*(n)``: BehaviorTree.CPP 4's ``RepeatNode`` / ``RetryNode``
        (src/decorators/repeat_node.cpp, retry_node.cpp): a child that completes after being
        RUNNING is ticked again in the same tick; one that completes at once yields RUNNING.
        Its state is [count, 1 if the child is RUNNING], zeroed when it is halted."""
        win, lose = (SUCCESS, FAILURE) if node.name == "repeat*" else (FAILURE, SUCCESS)
        limit = node.args[0]
        state = self._counter(key, 2)
        child, kid = node.child, self._kids_of(key, node, 1)[0]
        while True:
            was_running = state[1]
            status = yield child, kid
            if status is RUNNING:
                state[1] = 1
                return self._done(key, RUNNING)
            state[1] = 0  # resetChild: the child is IDLE again
            if status is lose:
                state[0] = 0
                return self._done(key, lose)
            state[0] += 1
            if limit != -1 and state[0] >= limit:
                state[0] = 0
                return self._done(key, win)
            if not was_running:
                # BehaviorTree.CPP yields after a child that completed at once
                return self._done(key, RUNNING)


def _tick_one(node: ast.Node, key: int) -> Generator[tuple[ast.Node, int], Status, Status]:
    """A node whose status is its one child's: a tree reference ticking the tree's body."""
    return (yield node, key)


def interpret(
    source: str | ast.Module | ast.Node,
    vocabularies: Iterable[Vocabulary] = (),
    **options: Any,
) -> Interpreter:
    """An :class:`Interpreter` for ``source`` (the oracle for :func:`btc.compile`)."""
    return Interpreter(source, vocabularies, **options)
