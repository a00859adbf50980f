"""The compiler: a checked tree becomes plain Python source, compiled once.

In the manner of Jinja2's ``CodeGenerator``: the AST is turned into Python source text, which is
compiled to a code object once and executed to define the tick functions.  The generated code is
what a person would write by hand — nested ``if`` statements, ``and``/``or`` chains for runs of
conditions, early ``return`` of a status — so ticking costs little more than calling the leaves.

How a node becomes code.  Every node is generated *in a context* (``_Context``): three snippets
saying what to do when the node's status is SUCCESS, FAILURE or RUNNING (``return SUCCESS``,
``s = FAILURE``, the rest of the enclosing sequence, or nothing — fall through), and the
nesting of the ``if`` blocks around it.  A sequence in a context whose FAILURE
and RUNNING snippets leave the function simply splices its children one after another; elsewhere
the rest of the sequence is nested under the branch where the child succeeded.  Conditions, and
sequences, fallbacks and ``not`` over conditions, are boolean expressions (they never return
RUNNING), so they compile to ``and``/``or``/``not`` with Python's short-circuit, which is exactly
the paper's semantics.  Snippets are only duplicated when short; a long one is reached through a
status variable instead.

Limits of Python are respected: when nesting would get deep, or a node has state, the subtree
becomes a function of its own, and a node of more than ``WIDE_CHILDREN`` children ticks its runs
of plain leaves in a loop over a table instead of unrolling them; so trees 100,000 nodes wide
compile and tick.  Generated functions call each other (at least once per stateful node on a
path), and generating recurses a few frames per level, so a tree more than ``DEEP_TICK`` levels
deep (references expanded) gets no generated code: it ticks on the reference interpreter's
explicit-stack evaluator (docs/semantics.md, "Very deep trees tick without recursion"), and
trees 10,000 levels deep compile, tick and halt at Python's default recursion limit.  The
generators' recursion is thus bounded by a constant (``DEEP_TICK`` × ``GENERATE_FRAMES``
frames); that is still more than a caller may have left, so a tree more than a dozen levels
deep is generated on btc.recursion's big stack, the one use of it here.  CPython's ``compile``
of the generated source runs on the calling thread: that code nests at most ``MAX_LEVEL``
blocks deep, whatever the tree.  Leaf functions are reached through
generated identifiers (``_L3``), never through their names, and literal arguments are written
with ``repr`` after the checker has typed them, so nothing in a ``.bt`` file can inject code.

A referenced tree without state is compiled once, as a function called from every use (only a
small one is copied into a boolean expression), so sharing a tree exponentially often costs
code linear in the source; a tree with state is an instance of its own at every use, which the
checker bounds (btc.checker, ``check_expansion``).

Stateful nodes (``sequence*``, ``fallback*``, ``repeat``, ``retry``, vocabulary decorators,
stateful actions) keep per-instance state and are reached through functions or runner objects
of their own (btc.runtime); a parent that stops ticking a RUNNING child halts it with the
child's generated halt code (docs/semantics.md).  Trees without stateful nodes generate no halt
code at all, so plain-function trees tick as fast as before lifecycles existed.
"""

from __future__ import annotations

import builtins
import functools
import itertools
import linecache
import re
from collections.abc import Callable, Iterable
from typing import Any

from btc import ast, names
from btc.checker import Program, check
from btc.display import svg
from btc.errors import BTError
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

__all__ = ["compile", "Tree", "Blueprint", "compile_program"]

#: Deepest ``if`` nesting inside one generated function (CPython allows 100).
MAX_LEVEL = 30
#: Deepest boolean expression (parentheses) generated inline.
MAX_EXPR_DEPTH = 24
#: Depth (references expanded) past which a compiled tree ticks on the reference interpreter's
#: explicit-stack evaluator instead of generated code (issue 13: no recursion proportional to
#: depth when compiling or ticking): generated code then takes at most a few frames per level
#: (three for a vocabulary decorator, whose runner and function call its child), within the
#: ~800 frames of Python's default limit of 1,000 that the caller should keep.  Trees this deep
#: are generated or hostile, not hand written (the learner's are at most 6 levels).
DEEP_TICK = 150
#: Most Python frames the generators (_Generator, _TracedGenerator) take per level of a tree:
#: 9 for nested plain ``sequence``/``parallel``, 11 traced (measured on trees DEEP_TICK deep of
#: every kind, tests/language/test_no_recursion.py checks it), rounded up.
GENERATE_FRAMES = 12
#: Most leaves in one inline boolean expression.
MAX_EXPR_LEAVES = 4000
#: Most nodes (references expanded) of a referenced tree copied into a boolean expression at
#: each use; a bigger one is called, so that a tree shared exponentially (``tree t_i:
#: sequence(t_{i+1}, t_{i+1})``) compiles to one small function per tree (issue 13).
INLINE_TREE_NODES = 64
#: Most lines of halting copied where a reactive node stops at a child; past that the halts of
#: the later children are chained through functions (issue 13: quadratic code).
HALT_LINES = 8
#: Node ids longer than this are reached through a name in traced code (key()).
LONG_ID = 40
#: Children past which a sequence or fallback ticks runs of plain actions in a loop over a
#: table built at compile time instead of one ``if`` block each (issue 13: 100,000 unrolled
#: children made 300,000 lines and 22 s of CPython compiling).  Trees this wide are not hand
#: written, so the unrolled code of ordinary trees is unchanged.
WIDE_CHILDREN = 2000
#: Shortest run of plain actions worth a loop in a wide node.
WIDE_RUN = 8
#: The call a wide run's loop makes; Blueprint.locate names the leaf from the loop's ``_k``.
WIDE_CALL = "_f(ctx, *_a)"

_STATUS_NAME = {SUCCESS: "SUCCESS", FAILURE: "FAILURE", RUNNING: "RUNNING"}
#: Names of the generated namespace that exist before the code runs (safe to bind as defaults).
_BINDABLE = re.compile(
    r"\b(_[LADPWI]\d+|SUCCESS|FAILURE|RUNNING|_Status|_bad|_pos|_fail|_Exc|_rd)\b"
)


class Code:
    """A snippet to run for one status: lines, whether it leaves the function, whether it is
    short enough to be copied into several branches."""

    __slots__ = ("lines", "exits", "small")

    def __init__(self, lines: Iterable[str] = (), exits: bool = False, small: bool = True):
        self.lines = tuple(lines)
        self.exits = exits
        self.small = small

    def __bool__(self) -> bool:
        return bool(self.lines)


EMPTY = Code()
RET = {st: Code([f"return {name}"], exits=True) for st, name in _STATUS_NAME.items()}
ASSIGN = {st: Code([f"s = {name}"]) for st, name in _STATUS_NAME.items()}


class _Context:
    """Where :class:`_Generator` writes a node, carried down the tree as Jinja2's code
    generator carries its ``Frame``: the snippet to run when the node's status is SUCCESS
    (``cs``), FAILURE (``cf``) or RUNNING (``cr``), and how deep the ``if`` blocks around it
    nest in the generated function (``level``, kept under ``MAX_LEVEL``).  Never changed once
    made: a child gets a derived context (:meth:`but`, :meth:`deeper`, :meth:`negated`,
    :meth:`assigning`), so nothing a child's generation does can change its parent's."""

    __slots__ = ("cs", "cf", "cr", "level")

    def __init__(self, cs: Code, cf: Code, cr: Code, level: int) -> None:
        self.cs = cs
        self.cf = cf
        self.cr = cr
        self.level = level

    def but(self, cs: Code, cf: Code, cr: Code) -> _Context:
        """Other snippets at the same nesting (a child spliced into its parent's block)."""
        return _Context(cs, cf, cr, self.level)

    def deeper(self) -> _Context:
        """The same snippets one ``if`` deeper."""
        return _Context(self.cs, self.cf, self.cr, self.level + 1)

    def negated(self) -> _Context:
        """``not``: success and failure swapped."""
        return _Context(self.cf, self.cs, self.cr, self.level)

    def assigning(self) -> _Context:
        """Leave the status in ``s`` (the parent branches on it once)."""
        return _Context(ASSIGN[SUCCESS], ASSIGN[FAILURE], ASSIGN[RUNNING], self.level)

    def returns(self) -> bool:
        """Whether every status leaves the function with itself."""
        return self.cs is RET[SUCCESS] and self.cf is RET[FAILURE] and self.cr is RET[RUNNING]

    def assigns(self) -> bool:
        """Whether every status is left in ``s`` (:meth:`assigning`)."""
        return (
            self.cs is ASSIGN[SUCCESS] and self.cf is ASSIGN[FAILURE] and self.cr is ASSIGN[RUNNING]
        )


#: A generated function's body: return the status, at the first level.
RETURN = _Context(RET[SUCCESS], RET[FAILURE], RET[RUNNING], 1)


def _indent(lines: Iterable[str]) -> list[str]:
    return ["    " + line for line in lines]


def _indent2(lines: Iterable[str]) -> list[str]:
    return ["        " + line for line in lines]


def _body(code: Code) -> list[str]:
    return _indent(code.lines) if code.lines else ["    pass"]


def _unknown(self: Any, node: ast.Node, *args: Any) -> Any:
    raise TypeError(f"cannot compile {type(node).__name__}")


class _Generator:
    """Writes the Python source of one program: a visitor over the AST with a family of
    methods per question asked of a node, each found through a per-class table
    (:func:`btc.ast.method_table`, as :class:`btc.ast.NodeVisitor` finds ``visit_``):
    ``gen_<Class>`` writes the code ticking it inline, ``bool_<Class>`` its expression when it
    can never be RUNNING, ``prepare_<Class>`` the call and halt lines of an occurrence with
    state.  What travels down with a node that ``gen_`` writes is a :class:`_Context` (the
    code to run for each of its statuses and the nesting level); the stack of modules names
    are resolved in is the generator's own (:attr:`modules`: ``bool_`` and ``prepare_`` and
    the traced generator resolve names too, with no status to go on)."""

    generic_visit = _unknown

    def __init__(self, program: Program, inline: bool = True) -> None:
        cls = type(self)
        self._gen = ast.method_table(cls, "gen_")
        self._bool = ast.method_table(cls, "bool_")
        self._prepare = ast.method_table(cls, "prepare_")
        self.program = program
        self.inline = inline
        self.functions: list[list[str]] = []
        self.names: dict[str, Any] = {}  # generated identifier -> object
        self.leaf_ids: dict[tuple[str, int], str] = {}
        self.descriptions: list[Place] = []  # leaf places for runtime errors
        #: generated runner name -> factory of a fresh runner (one object per tree instance)
        self.factories: dict[str, Callable[[], Any]] = {}
        #: halt lines of the node gen() generated last (set by every path through gen)
        self.last_halt: list[str] = []
        self.modules = [program.module_of(program.root.name)]
        #: the text of each leaf call in the generated code -> the places it stands for
        self.call_places: dict[str, list[Place]] = {}
        self.later: dict[int, tuple[list, list[list[str]]]] = {}
        self.counter = itertools.count()
        self.slots = 0
        self.parallels = 0
        self.memo_fn: dict[ast.Node, str] = {}
        self.memo_bool: dict[int, str | None] = {}
        self.memo_state: dict[int, bool] = {}
        self.keep: list[ast.Node] = []  # keeps memoised nodes alive (ids stay unique)
        # "(not x)" -> "x", so that a failure test reads `if x:`, not `if not (not x):`
        self.negations: dict[str, str] = {}

    # -- names ---------------------------------------------------------------------------------

    def ref(self, obj: Any, prefix: str) -> str:
        key = (prefix, id(obj))
        name = self.leaf_ids.get(key)
        if name is None:
            name = f"_{prefix}{len(self.leaf_ids)}"
            self.leaf_ids[key] = name
            self.names[name] = obj
        return name

    def place(self, node: ast.Leaf | ast.Decorator) -> Place:
        kind = "decorator" if isinstance(node, ast.Decorator) else self.kind(node)
        return Place.of(node, kind, self.modules[-1])

    def describe(self, node: ast.Node) -> int:
        """Index of ``node`` in the table runtime errors name leaves from."""
        self.descriptions.append(self.place(node))
        return len(self.descriptions) - 1

    def args_text(self, node: ast.Leaf | ast.Decorator) -> str:
        """The arguments of a call after ``ctx``: literals by ``repr``; an input port
        ``{key}`` reads the blackboard (``_rd``), an output port passes a :class:`Port`."""
        if not any(isinstance(a, ast.Ref) for a in node.args):
            return "".join(", " + repr(a) for a in node.args)
        entry = self.program.entries[node.name]
        place = self.place(node)
        index = None
        parts = []
        for param, value in zip(entry.params, node.args, strict=False):
            if not isinstance(value, ast.Ref):
                parts.append(repr(value))
            elif param.direction == "out":
                parts.append(
                    self.runner("P", lambda bb, k=value.key, t=param.type: Port(bb, k, t, place))
                )
            else:
                if index is None:
                    self.descriptions.append(place)
                    index = len(self.descriptions) - 1
                parts.append(f"_rd({value.key!r}, {index})")
        return "".join(", " + p for p in parts)

    def runner(self, prefix: str, factory: Callable[..., Any]) -> str:
        name = f"_{prefix}{len(self.leaf_ids) + len(self.factories)}"
        self.factories[name] = factory
        return name

    # -- classification ------------------------------------------------------------------------

    def kind(self, leaf: ast.Leaf) -> str:
        kind = self.program.kind(leaf.name)
        assert kind is not None, leaf.name
        return kind

    def stateful(self, node: ast.Node) -> bool:
        key = id(node)
        if key in self.memo_state:
            return self.memo_state[key]
        # Iterative post-order, so deep trees do not recurse here.
        order = []
        stack = [node]
        while stack:
            n = stack.pop()
            if id(n) in self.memo_state:
                continue
            order.append(n)
            stack.extend(n.children)
        for n in reversed(order):
            if ast.keeps_state(n):
                value = True
            elif isinstance(n, ast.Leaf) and n.name in self.program.trees:
                value = self.stateful(self.program.body_of(n))
            elif isinstance(n, ast.Leaf):
                entry = self.program.entries.get(n.name)
                value = entry is not None and entry.stateful
            else:
                value = any(self.memo_state.get(id(c), False) for c in n.children)
            self.memo_state[id(n)] = value
            self.keep.append(n)
        return self.memo_state[key]

    def call(self, leaf: ast.Leaf) -> str:
        """The Python expression that evaluates a leaf of a vocabulary."""
        entry = self.program.entries[leaf.name]
        if self.inline and entry.inline and len(leaf.args) <= len(entry.params):
            values = {}
            usable = True
            for i, param in enumerate(entry.params):
                value = leaf.args[i] if i < len(leaf.args) else param.default
                if not isinstance(value, bool | int | float | str):
                    usable = False
                    break
                values[param.name] = repr(value)
            if usable:
                text = entry.inline.format(ctx="ctx", **values)
                self.call_places.setdefault(text, []).append(self.place(leaf))
                return "(" + text + ")"
        fn = self.ref(entry.function, "L")
        args = self.args_text(leaf)
        text = f"{fn}(ctx{args})"
        self.call_places.setdefault(text, []).append(self.place(leaf))
        return text

    def bool_expr(self, node: ast.Node, depth: int = 0) -> str | None:
        """A Python expression true exactly when ``node`` succeeds, if the node can never be
        RUNNING (conditions and and/or/not over them); else None."""
        key = id(node)
        if depth == 0 and key in self.memo_bool:
            return self.memo_bool[key]
        result = self._bool_expr(node, depth, [0])
        if depth == 0:
            self.memo_bool[key] = result
            self.keep.append(node)
        return result

    def _bool_expr(self, node: ast.Node, depth: int, leaves: list[int]) -> str | None:
        if depth > MAX_EXPR_DEPTH:
            return None
        return self._bool[type(node)](self, node, depth, leaves)

    def bool_Leaf(self, node: ast.Leaf, depth: int, leaves: list[int]) -> str | None:
        leaves[0] += 1
        if leaves[0] > MAX_EXPR_LEAVES:
            return None
        kind = self.kind(node)
        if kind == "condition":
            return self.call(node)
        if kind == "tree":
            size = self.program.sizes.get(node.name)
            if size is not None and size[0] > INLINE_TREE_NODES:
                return None  # called: the tree's function is shared by every use
            self.modules.append(self.program.module_of(node.name))
            try:
                return self._bool_expr(self.program.body_of(node), depth + 1, leaves)
            finally:
                self.modules.pop()
        return None

    def bool_Decorator(self, node: ast.Decorator, depth: int, leaves: list[int]) -> str | None:
        if node.name not in ast.STATELESS_DECORATORS:
            return None
        if node.name == "not" and isinstance(node.child, ast.Decorator):
            if node.child.name == "not":  # not not x is x for nodes that never run
                return self._bool_expr(node.child.child, depth + 1, leaves)
        inner = self._bool_expr(node.child, depth + 1, leaves)
        if inner is None:
            return None
        if node.name == "not":
            self.negations[f"(not {inner})"] = inner
            return f"(not {inner})"
        return f"({inner} or True)" if node.name == "force_success" else f"({inner} and False)"

    def bool_Sequence(
        self, node: ast.Sequence | ast.Fallback, depth: int, leaves: list[int]
    ) -> str | None:
        # One method for both (no extra call per node: this runs for most nodes).
        is_seq = node.__class__ is ast.Sequence
        # Memory makes no difference to children that are never RUNNING.
        if not node.children:
            return "True" if is_seq else "False"
        parts = []
        for child in node.children:
            part = self._bool_expr(child, depth + 1, leaves)
            if part is None:
                return None
            parts.append(part)
        if len(parts) == 1:
            return parts[0]
        joiner = " and " if is_seq else " or "
        return "(" + joiner.join(parts) + ")"

    bool_Fallback = bool_Sequence

    def bool_Parallel(self, node: ast.Parallel, depth: int, leaves: list[int]) -> None:
        return None  # it ticks every child: no and/or expression

    # -- functions -----------------------------------------------------------------------------

    def function_for(self, node: ast.Node) -> str:
        """The name of a generated function that ticks ``node`` and returns its status.

        Stateless subtrees that are equal share one function; a stateful one gets its own
        (its state belongs to this occurrence)."""
        shareable = not self.stateful(node)
        if shareable and node in self.memo_fn:
            return self.memo_fn[node]
        name = f"_n{next(self.counter)}"
        if shareable:
            self.memo_fn[node] = name
        self.define(name, lambda: self.gen(node, RETURN))
        return name

    def define(
        self, name: str, body: Callable[[], list[str]], prologue: Iterable[str] = ()
    ) -> None:
        """Add ``def name(ctx): ...``.  The leaf functions and constants it uses are bound as
        default arguments, so the hot path reads locals instead of globals."""
        slot = len(self.functions)
        self.functions.append([])  # keep definition order readable: callers first
        lines = list(prologue) + body()
        used = sorted(set(_BINDABLE.findall("\n".join(lines))))
        params = "".join(f", {n}={n}" for n in used)
        self.functions[slot] = [f"def {name}(ctx{params}):"] + _indent(lines or ["return SUCCESS"])

    def dispatch_call(self, expr: str, context: _Context, check: int | None) -> list[str]:
        """Code that evaluates ``expr`` (a status) and runs the snippet for its value.

        ``check`` (the index of a leaf description) asks for a check that a user's function
        really returned a Status; it is placed on the paths that return, where it is free."""
        if context.returns():
            if check is None:
                return [f"return {expr}"]
            return [f"s = {expr}", f"return s if s.__class__ is _Status else _bad(s, {check})"]
        if context.assigns():
            lines = [f"s = {expr}"]
            if check is not None:
                lines.append(f"if s.__class__ is not _Status: _bad(s, {check})")
            return lines
        return [f"s = {expr}"] + self.dispatch_var(context, check)

    def dispatch_var(self, context: _Context, check: int | None = None) -> list[str]:
        """Branch on the status in ``s`` (the level of ``context`` plays no part)."""
        checked = f"s if s.__class__ is _Status else _bad(s, {check})" if check is not None else "s"
        items = [(SUCCESS, context.cs), (FAILURE, context.cf), (RUNNING, context.cr)]
        full = [(st, c) for st, c in items if c]
        empty = [st for st, c in items if not c]
        if not full:
            return []
        if all(c is RET[st] for st, c in full):
            if len(empty) == 1:
                return [f"if s is not {_STATUS_NAME[empty[0]]}:", f"    return {checked}"]
            if len(empty) == 2:
                st = full[0][0]
                return [f"if s is {_STATUS_NAME[st]}:", f"    return {_STATUS_NAME[st]}"]
        lines: list[str] = []
        for i, (st, code) in enumerate(full):
            keyword = "if" if i == 0 else "elif"
            if i == len(full) - 1 and not empty and check is None:
                lines += ["else:"] + _body(code)
            else:
                lines += [f"{keyword} s is {_STATUS_NAME[st]}:"] + _body(code)
        if check is not None:
            if not empty:
                lines += ["else:", f"    _bad(s, {check})"]
            else:  # the status that goes on (no code) must still be a Status
                lines += ["elif s.__class__ is not _Status:", f"    _bad(s, {check})"]
        return lines

    def gen_bool(self, expr: str, context: _Context) -> list[str]:
        cs, cf = context.cs, context.cf
        if cs is RET[SUCCESS] and cf is RET[FAILURE]:
            return [f"return SUCCESS if {expr} else FAILURE"]
        if cs and cf:
            return [f"if {expr}:"] + _body(cs) + ["else:"] + _body(cf)
        if cs:
            return [f"if {expr}:"] + _body(cs)
        if cf:
            positive = self.negations.get(expr)
            test = positive if positive is not None else f"not {expr}"
            return [f"if {test}:"] + _body(cf)
        return [expr]

    # -- nodes ---------------------------------------------------------------------------------

    def gen(self, node: ast.Node, context: _Context) -> list[str]:
        """Lines (relative indentation) that tick ``node`` and then run the snippet of ``context``
        for its status (or leave the function, when the snippet does).

        Afterwards :attr:`last_halt` holds the lines that halt this occurrence of ``node``
        (empty when halting it can do nothing: it keeps no state and has no hooks)."""
        expr = self.bool_expr(node)
        if expr is not None:
            self.last_halt = []
            return self.gen_bool(expr, context)
        if self.stateful(node) and (context.level > MAX_LEVEL or self.is_atom(node)):
            call, halt = self.prepare(node)
            self.last_halt = halt
            return self.dispatch_call(call, context, None)
        if context.level > MAX_LEVEL:
            self.last_halt = []
            return self.dispatch_call(f"{self.function_for(node)}(ctx)", context, None)
        return self._gen[type(node)](self, node, context)

    def gen_Leaf(self, node: ast.Leaf, context: _Context) -> list[str]:
        self.last_halt = []
        if self.kind(node) == "tree":
            body = self.program.body_of(node)
            self.modules.append(self.program.module_of(node.name))
            try:
                fn = self.function_for(body)
            finally:
                self.modules.pop()
            return self.dispatch_call(f"{fn}(ctx)", context, None)
        return self.dispatch_call(self.call(node), context, self.describe(node))

    def gen_Decorator(self, node: ast.Decorator, context: _Context) -> list[str]:
        if node.name == "not":
            return self.gen(node.child, context.negated())
        # force_success / force_failure (the others are atoms)
        target = context.cs if node.name == "force_success" else context.cf
        if not target.small:
            return self.via_variable(node, context)
        return self.gen(node.child, context.but(target, target, context.cr))

    def gen_Sequence(self, node: ast.Sequence | ast.Fallback, context: _Context) -> list[str]:
        """A sequence or fallback without memory (with memory it is an atom: prepare)."""
        is_seq = node.__class__ is ast.Sequence
        # The snippets for the statuses that stop early may be copied once per child.
        if not (context.cf.small if is_seq else context.cs.small) or not context.cr.small:
            return self.via_variable(node, context)
        prepared = self.prepare_children(node.children)
        lines = self.gen_chain(node.children, 0, is_seq, context, prepared)
        self.last_halt = [line for p in prepared if p for line in p[1]]
        return lines

    gen_Fallback = gen_Sequence

    def is_atom(self, node: ast.Node) -> bool:
        """Nodes with state or hooks of their own: memory nodes, the stateful decorators,
        stateful leaves, and references (a referenced tree is an instance of its own)."""
        return ast.keeps_state(node) or isinstance(node, ast.Leaf)

    def prepare_children(self, children) -> list[tuple[str, list[str]] | None]:
        """For each child that can be halted, the expression ticking it and its halt lines;
        generated before the parent's code, which needs the halt lines of later children."""
        return [
            self.prepare(c) if self.stateful(c) and self.bool_expr(c) is None else None
            for c in children
        ]

    def halts_after(self, prepared: list) -> list[list[str]]:
        """For each child index, the halt lines of the children after it (computed once per
        children list: a 100,000-wide fallback must not cost n² here)."""
        key = id(prepared)
        cached = self.later.get(key)
        if cached is not None and cached[0] is prepared:
            return cached[1]
        out: list[list[str]] = [[] for _ in prepared]
        acc: list[str] = []
        wide = len(prepared) > WIDE_CHILDREN
        for i in range(len(prepared) - 1, -1, -1):
            out[i] = acc
            p = prepared[i]
            if p and p[1]:
                acc = p[1] + acc
                if wide or len(acc) > HALT_LINES:
                    # A function halting some children and calling the next one's: copies of
                    # every later halt at every child would be quadratic (a fallback of 200
                    # sequence* made 11 MB of code; wide nodes chain at every stateful child).
                    name = f"_n{next(self.counter)}_halt"
                    self.define(name, lambda lines=acc: list(lines))
                    acc = [f"{name}(ctx)"]
        self.later[key] = (prepared, out)
        return out

    def prepare(self, node: ast.Node) -> tuple[str, list[str]]:
        """(expression ticking this occurrence of ``node``, lines halting it)."""
        return self._prepare[type(node)](self, node)

    def prepare_Leaf(self, node: ast.Leaf) -> tuple[str, list[str]]:
        if node.name in self.program.trees:
            body = self.program.body_of(node)
            self.modules.append(self.program.module_of(node.name))
            try:
                return self.prepare(body)
            finally:
                self.modules.pop()
        entry = self.program.entries[node.name]
        place = self.place(node)
        name = self.runner("A", lambda cls=entry.function: ActionRunner(cls, place))
        args = self.args_text(node)
        return f"{name}(ctx{args})", [f"{name}.halt(ctx)"]

    def prepare_Sequence(self, node: ast.Sequence | ast.Fallback) -> tuple[str, list[str]]:
        if node.memory:
            return self.prepared(*self.memory_function(node))
        return self.prepare_function(node)

    prepare_Fallback = prepare_Sequence

    def prepare_Parallel(self, node: ast.Parallel) -> tuple[str, list[str]]:
        if node.memory:
            return self.prepared(*self.parallel_memory_function(node))
        return self.prepare_function(node)

    def prepare_Decorator(self, node: ast.Decorator) -> tuple[str, list[str]]:
        if self.is_atom(node):
            return self.prepared(*self.decorator_function(node))
        return self.prepare_function(node)

    def prepare_function(self, node: ast.Node) -> tuple[str, list[str]]:
        """A node without state of its own (some of its children have): a function of its
        inline code and one halting what it halts."""
        name = f"_n{next(self.counter)}"
        halts: list[list[str]] = []

        def body() -> list[str]:
            lines = self.gen(node, RETURN)
            halts.append(self.last_halt)
            return lines

        self.define(name, body)
        return self.prepared(name, self.halt_function(name, halts[0]))

    @staticmethod
    def prepared(name: str, halt: str | None) -> tuple[str, list[str]]:
        return f"{name}(ctx)", ([f"{halt}(ctx)"] if halt else [])

    def halt_function(self, name: str, lines: list[str]) -> str | None:
        """Define ``<name>_halt(ctx)`` running ``lines``; None when there is nothing to halt."""
        if not lines:
            return None
        self.define(f"{name}_halt", lambda: list(lines))
        return f"{name}_halt"

    def via_variable(self, node: ast.Node, context: _Context) -> list[str]:
        """Tick ``node`` into ``s``, then branch once on it (keeps long snippets single)."""
        return self.gen(node, context.assigning()) + self.dispatch_var(context)

    def gen_child(self, child: ast.Node, prepared, context: _Context) -> list[str]:
        if prepared is not None:
            return self.dispatch_call(prepared[0], context, None)
        return self.gen(child, context)

    def gen_chain(
        self, children, start: int, is_seq: bool, context: _Context, prepared
    ) -> list[str]:
        """Children of a reactive sequence (``is_seq``) or fallback from ``start`` on.

        For a sequence the child status that continues is SUCCESS and the one that stops is
        FAILURE; for a fallback it is the other way round.  RUNNING always stops.  Where a
        child stops the node, the children after it are halted (after it was ticked, before
        the node returns: docs/semantics.md)."""
        go, stop_code = (SUCCESS, context.cf) if is_seq else (FAILURE, context.cs)
        done_code = context.cs if is_seq else context.cf  # every child continued
        cr = context.cr
        lines: list[str] = []
        i = start
        n = len(children)
        if n == 0:
            return list(done_code.lines)

        later = self.halts_after(prepared)

        def halted(code: Code, after: int) -> Code:
            halt = later[after]
            if not halt:
                return code
            return Code(halt + list(code.lines), code.exits, code.small and len(halt) <= 2)

        while True:
            if n > WIDE_CHILDREN:
                j = self.wide_run(children, i, prepared)
                if j - i >= WIDE_RUN:
                    lines += self.wide_loop(children[i:j], go)
                    if j == n:
                        return lines + self.dispatch_var(context)
                    stop_j, cr_j = halted(stop_code, j - 1), halted(cr, j - 1)
                    if stop_code.exits and cr.exits:
                        st = (EMPTY, stop_j) if is_seq else (stop_j, EMPTY)
                        lines += self.dispatch_var(context.but(*st, cr_j))
                        i = j
                        continue
                    rest_lines = self.gen_chain(children, j, is_seq, context.deeper(), prepared)
                    rest = Code(rest_lines, exits=False, small=False)
                    st = (rest, stop_j) if is_seq else (stop_j, rest)
                    return lines + self.dispatch_var(context.but(*st, cr_j))
            child = children[i]
            p = prepared[i]
            if i == n - 1:
                return lines + self.gen_child(child, p, context)
            stop_i, cr_i = halted(stop_code, i), halted(cr, i)
            if stop_code.exits and cr.exits:
                # Splice: stopping leaves the function, continuing falls through to the next child.
                if is_seq:
                    lines += self.gen_child(child, p, context.but(EMPTY, stop_i, cr_i))
                else:
                    lines += self.gen_child(child, p, context.but(stop_i, EMPTY, cr_i))
                i += 1
                continue
            if context.level >= MAX_LEVEL:
                name = f"_n{next(self.counter)}"
                self.define(
                    name, lambda start=i: self.gen_chain(children, start, is_seq, RETURN, prepared)
                )
                return lines + self.dispatch_call(f"{name}(ctx)", context, None)
            # Nest the rest of the chain under the branch where the child continued.
            exprs = []
            j = i
            while j < n - 1 and len(exprs) < 64 and prepared[j] is None:
                e = self.bool_expr(children[j])
                if e is None:
                    break
                exprs.append(e)
                j += 1
            if exprs:
                test = " and ".join(exprs) if is_seq else "not (" + " or ".join(exprs) + ")"
                if len(exprs) == 1 and not is_seq:
                    test = f"not {exprs[0]}"
                rest = self.gen_chain(children, j, is_seq, context.deeper(), prepared)
                lines += [f"if {test}:"] + (_indent(rest) if rest else ["    pass"])
                stop_j = halted(stop_code, j - 1)
                if stop_j:
                    lines += ["else:"] + _body(stop_j)
                return lines
            deeper = context.deeper()
            rest = Code(self.gen_chain(children, i + 1, is_seq, deeper, prepared), small=False)
            if is_seq:
                return lines + self.gen_child(child, p, deeper.but(rest, stop_i, cr_i))
            return lines + self.gen_child(child, p, deeper.but(stop_i, rest, cr_i))

    def loopable(self, node: ast.Node) -> str | None:
        """``"action"`` or ``"condition"`` for a plain leaf: no state, literal arguments only,
        so it is called as ``function(ctx, *args)`` with nothing made per tree instance."""
        if not isinstance(node, ast.Leaf) or node.name in self.program.trees:
            return None
        kind = self.kind(node)
        if kind not in ("action", "condition") or self.program.entries[node.name].stateful:
            return None
        return None if any(isinstance(a, ast.Ref) for a in node.args) else kind

    def wide_run(self, children, start: int, prepared: list) -> int:
        """The end of the run of plain leaves of one kind from ``start`` (``start`` if none)."""
        kind = self.loopable(children[start]) if prepared[start] is None else None
        j = start
        if kind is not None:
            while j < len(children) and prepared[j] is None and self.loopable(children[j]) == kind:
                j += 1
        return j

    def wide_loop(self, run: list[ast.Node], go: Status) -> list[str]:
        """Tick ``run`` (plain leaves of one kind) in order until one returns other than
        ``go``; leaves that status in ``s``.  An action's status is checked to be a Status
        like every unrolled call's; a condition's truth value decides as in ``if``."""
        table = []
        for leaf in run:
            entry = self.program.entries[leaf.name]
            table.append((entry.function, tuple(leaf.args), self.describe(leaf)))
        name = self.ref(tuple(table), "W")
        go_name = _STATUS_NAME[go]
        if self.kind(run[0]) == "condition":
            stop = "FAILURE" if go is SUCCESS else "SUCCESS"
            test = f"not {WIDE_CALL}" if go is SUCCESS else WIDE_CALL
            return [
                f"for _f, _a, _k in {name}:",
                f"    if {test}:",
                f"        s = {stop}",
                "        break",
                "else:",
                f"    s = {go_name}",
            ]
        return [
            f"for _f, _a, _k in {name}:",
            f"    s = {WIDE_CALL}",
            f"    if s is not {go_name}:",
            "        if s.__class__ is not _Status:",
            "            _bad(s, _k)",
            "        break",
        ]

    def gen_Parallel(self, node: ast.Parallel, context: _Context) -> list[str]:
        """Every child is ticked; when the node completes, the children still RUNNING are
        halted, left to right (BehaviorTree.CPP's ``Parallel`` does the same)."""
        k = self.parallels
        self.parallels += 1
        ok, ko = f"_ok{k}", f"_ko{k}"
        lines = [f"{ok} = 0", f"{ko} = 0"]
        counting = context.but(Code([f"{ok} += 1"]), Code([f"{ko} += 1"]), EMPTY)
        prepared = self.prepare_children(node.children)
        for child, p in zip(node.children, prepared, strict=True):
            lines += self.gen_child(child, p, counting)
        halt = [line for p in prepared if p for line in p[1]]
        n = len(node.children)
        m = node.threshold
        lines += [f"if {ok} >= {m}:"] + _indent(halt) + _body(context.cs)
        lines += [f"elif {ko} > {n - m}:"] + _indent(halt) + _body(context.cf)
        if context.cr:
            lines += ["else:"] + _body(context.cr)
        self.last_halt = halt
        return lines

    # -- stateful nodes ------------------------------------------------------------------------

    def slot(self) -> int:
        self.slots += 1
        return self.slots - 1

    def memory_function(self, node: ast.Sequence | ast.Fallback) -> tuple[str, str | None]:
        """``sequence*`` / ``fallback*``: resume at the child that was RUNNING.  Only that
        child can be RUNNING, and it is the first one ticked, so ticking never halts; halting
        the node halts its children and sends it back to the first."""
        k = self.slot()
        name = f"_n{next(self.counter)}"
        is_seq = isinstance(node, ast.Sequence)
        prepared = self.prepare_children(node.children)

        def body() -> list[str]:
            lines: list[str] = []
            final = "SUCCESS" if is_seq else "FAILURE"
            for j, (child, p) in enumerate(zip(node.children, prepared, strict=True)):
                running = Code([f"_pos[{k}] = {j}", "return RUNNING"], exits=True)
                if is_seq:
                    stop = Code([f"_pos[{k}] = 0", "return FAILURE"], exits=True)
                    inner = self.gen_child(child, p, _Context(EMPTY, stop, running, 2))
                else:
                    stop = Code([f"_pos[{k}] = 0", "return SUCCESS"], exits=True)
                    inner = self.gen_child(child, p, _Context(stop, EMPTY, running, 2))
                lines += [f"if i <= {j}:"] + (_indent(inner) if inner else ["    pass"])
            return lines + [f"_pos[{k}] = 0", f"return {final}"]

        self.define(name, body, [f"i = _pos[{k}]"])
        halt = [line for p in prepared if p for line in p[1]] + [f"_pos[{k}] = 0"]
        return name, self.halt_function(name, halt)

    def child_call(self, child: ast.Node) -> tuple[str, list[str]]:
        if self.stateful(child) and self.bool_expr(child) is None:
            return self.prepare(child)
        return f"{self.function_for(child)}(ctx)", []

    # BehaviorTree.CPP's forms (docs/semantics.md; btc.interpreter has the plain version).

    def parallel_memory_function(self, node: ast.Parallel) -> tuple[str, str | None]:
        """``parallel*``: finished children are remembered in a bit mask (slot k), successes
        and failures counted in slots k+1 and k+2; deciding zeroes them and halts the
        children still running, left to right; halting the node halts its running children
        and zeroes them too."""
        name = f"_n{next(self.counter)}"
        k = self.slot()
        self.slot()
        self.slot()
        n = len(node.children)
        m = node.threshold
        calls = [self.child_call(c) for c in node.children]
        zero = f"_pos[{k}] = _pos[{k + 1}] = _pos[{k + 2}] = 0"
        halt_running: list[str] = []
        for i, (_, child_halt) in enumerate(calls):
            if child_halt:
                halt_running += [f"if not d & {1 << i}:"] + _indent(child_halt)
        decide = ([f"d = _pos[{k}]"] if halt_running else []) + [zero] + halt_running

        def body() -> list[str]:
            lines: list[str] = []
            for i, (expr, _) in enumerate(calls):
                bit = 1 << i
                lines += [
                    f"if not _pos[{k}] & {bit}:",
                    f"    s = {expr}",
                    "    if s is SUCCESS:",
                    f"        _pos[{k}] |= {bit}",
                    f"        _pos[{k + 1}] += 1",
                    "    elif s is FAILURE:",
                    f"        _pos[{k}] |= {bit}",
                    f"        _pos[{k + 2}] += 1",
                    f"if _pos[{k + 1}] >= {m}:",
                    *_indent(decide),
                    "    return SUCCESS",
                    f"if {n} - _pos[{k + 2}] < {m} or _pos[{k + 2}] == {n - m + 1}:",
                    *_indent(decide),
                    "    return FAILURE",
                ]
            return lines + ["return RUNNING"]

        self.define(name, body)
        # Halting: the running children (post-order: children first), then the counters.
        halt = [f"d = _pos[{k}]"] + halt_running + [zero] if halt_running else [zero]
        return name, self.halt_function(name, halt)

    def repeat_same_tick_function(self, node: ast.Decorator) -> tuple[str, str | None]:
        """``repeat*`` / ``retry*``: the count in slot k; slot k+1 is 1 while the child is
        RUNNING.  The child is never halted while ticking (it completed whenever the node
        stops ticking it); halting the node halts the child and zeroes both slots."""
        name = f"_n{next(self.counter)}"
        k = self.slot()
        self.slot()
        child, child_halt = self.child_call(node.child)
        (limit,) = node.args
        win, lose = ("SUCCESS", "FAILURE") if node.name == "repeat*" else ("FAILURE", "SUCCESS")
        done = (
            [f"    if _pos[{k}] >= {limit}:", f"        _pos[{k}] = 0", f"        return {win}"]
            if limit != -1
            else []
        )
        body = [
            "while True:",
            f"    w = _pos[{k + 1}]",
            f"    s = {child}",
            "    if s is RUNNING:",
            f"        _pos[{k + 1}] = 1",
            "        return RUNNING",
            f"    _pos[{k + 1}] = 0",
            f"    if s is {lose}:",
            f"        _pos[{k}] = 0",
            f"        return {lose}",
            f"    _pos[{k}] += 1",
            *done,
            "    if not w:",
            "        return RUNNING",
        ]
        self.define(name, lambda: body)
        halt = child_halt + [f"_pos[{k}] = _pos[{k + 1}] = 0"]
        return name, self.halt_function(name, halt)

    def decorator_function(self, node: ast.Decorator) -> tuple[str, str | None]:
        if node.name in ("repeat*", "retry*"):
            return self.repeat_same_tick_function(node)
        name = f"_n{next(self.counter)}"
        if node.name in ("repeat", "retry"):
            k = self.slot()
            child, child_halt = self.child_call(node.child)
            (count,) = node.args
            win, lose = ("SUCCESS", "FAILURE") if node.name == "repeat" else ("FAILURE", "SUCCESS")
            body = [
                f"s = {child}",
                f"if s is {win}:",
                f"    _pos[{k}] += 1",
                f"    if _pos[{k}] >= {count}:",
                f"        _pos[{k}] = 0",
                f"        return {win}",
                "    return RUNNING",
                f"if s is {lose}:",
                f"    _pos[{k}] = 0",
                "return s",
            ]
            self.define(name, lambda: body)
            return name, self.halt_function(name, child_halt + [f"_pos[{k}] = 0"])
        entry = self.program.entries[node.name]
        place = self.place(node)
        if entry.stateful:
            runner = self.runner("D", lambda cls=entry.function: DecoratorRunner(cls, place))
        else:
            runner = self.runner("D", lambda fn=entry.function: FunctionDecoratorRunner(fn, place))
        child, child_halt = self.child_call(node.child)
        args = self.args_text(node)
        body = [f"s = {runner}(ctx, lambda: {child}{args})"]
        if child_halt:
            # A decorator that completes leaves no RUNNING child behind (docs/semantics.md).
            body += ["if s is not RUNNING:"] + _indent(child_halt)
        body += ["return s"]
        self.define(name, lambda: body)
        halt = [f"if {runner}.active:"] + _indent(child_halt) + [f"    {runner}.halt(ctx)"]
        return name, self.halt_function(name, halt)

    # -- program -------------------------------------------------------------------------------

    def generate(self) -> str:
        root = self.program.root.body
        halts: list[list[str]] = []

        def body() -> list[str]:
            lines = self.gen(root, RETURN)
            halts.append(self.last_halt)
            # A leaf that raises becomes a BTRuntimeError naming it (try costs nothing until
            # something is raised, CPython >= 3.11).
            return ["try:"] + _indent(lines) + ["except _Exc as e:", "    _fail(e)"]

        self.define("_tick", body)
        self.define("_halt", lambda: halts[0] or ["return None"])
        header = [
            "# Generated by btc from "
            + repr(self.program.module.filename or "<string>")
            + ", tree "
            + repr(self.program.root.name),
        ]
        return "\n".join(header + [line for fn in self.functions for line in fn]) + "\n"


class _Frame:
    """Where the traced generator is in the program: the tree whose node ids it writes and the
    place of the node in that tree's body — its depth, its preorder number and so its id
    (btc.names: the address while at most names.MAX_ADDRESS deep, then the number) — as
    Jinja2's ``Frame`` travels down its code generator.  A referenced tree starts a frame of
    its own (the interpreter records its nodes under the referenced tree's name)."""

    __slots__ = ("tree", "numbering", "depth", "number", "node_id")

    def __init__(
        self,
        tree: str,
        numbering: ast.Numbering,
        depth: int = 0,
        number: int = 0,
        node_id: str | None = None,
    ) -> None:
        self.tree = tree
        self.numbering = numbering
        self.depth = depth
        self.number = number
        # every frame's node records under it
        self.node_id = names.node_id(tree, ()) if node_id is None else node_id

    def child(self, node: ast.Node, index: int) -> _Frame:
        """The frame of child ``index`` of ``node``, the node of this frame."""
        depth = self.depth + 1
        number = self.number + self.numbering.offsets(node)[index]
        node_id = names.child_id(self.tree, self.node_id, index, depth, number)
        return _Frame(self.tree, self.numbering, depth, number, node_id)


class _TracedGenerator(_Generator):
    """The code of a traced tree (``btc.compile(..., trace=True)``): the same rules as the fast
    code and the interpreter, written as plainly as the interpreter (tests compare all three),
    recording each node's status under its node id (``_rec``) and each halted stateful leaf or
    decorator (``_halted``).

    Each control node and decorator is a function; leaves are ticked inline in their parent's
    function, and every status is recorded where it is known (one line), so the code is a few
    lines per node (bench/README.md, "The traced compiler").  A referenced tree without state
    is one function called from every use, recording under the referenced tree's name as the
    interpreter does (btc.interpreter); a tree with state is an instance of its own per use."""

    def __init__(self, program: Program) -> None:
        super().__init__(program, inline=False)
        cls = type(self)
        self._function = ast.method_table(cls, "function_")
        self._tick = ast.method_table(cls, "tick_")
        self._body = ast.method_table(cls, "body_")
        #: (tree name, body) of a referenced tree without state -> its function
        self.shared: dict[tuple[str, int], str] = {}
        self.id_names: dict[str, str] = {}  # long node id -> its name (key())
        self.numbering = ast.Numbering()  # preorder numbers of deep nodes (_Frame)

    def generate(self) -> str:
        root = self.program.root
        fn, halt = self.function(root.body, _Frame(root.name, self.numbering))
        self.define(
            "_tick",
            lambda: ["try:", f"    return {fn}(ctx)", "except _Exc as e:", "    _fail(e)"],
        )
        self.define("_halt", lambda: halt or ["return None"])
        header = ["# Generated by btc (traced) from " + repr(self.program.module.filename)]
        return "\n".join(header + [line for fn in self.functions for line in fn]) + "\n"

    def key(self, node_id: str) -> str:
        """The code for a node id: the string itself, or when it is long (an address id deep in
        a tree: they grow with depth, up to names.MAX_ADDRESS levels) a name of the namespace
        (``_I3``), so that the source of a deep tree holds each id once instead of at every
        use."""
        if len(node_id) <= LONG_ID:
            return repr(node_id)
        name = self.id_names.get(node_id)
        if name is None:
            name = self.id_names[node_id] = f"_I{len(self.id_names)}"
            self.names[name] = node_id
        return name

    def ret(self, node_id: str, value: str) -> list[str]:
        """Record ``value`` (a status) as the node's and return it."""
        return [f"_rec[{self.key(node_id)}] = {value}", f"return {value}"]

    def function(self, node: ast.Node, frame: _Frame) -> tuple[str, list[str]]:
        """(name of a function ticking ``node`` and returning its status, lines halting it)."""
        return self._function[type(node)](self, node, frame)

    def function_Leaf(self, node: ast.Leaf, frame: _Frame) -> tuple[str, list[str]]:
        name = f"_n{next(self.counter)}"
        lines, halt = self.tick_Leaf(node, frame)
        self.define(name, lambda: [*lines, "return s"])
        return name, halt

    def function_Node(self, node: ast.Node, frame: _Frame) -> tuple[str, list[str]]:
        name = f"_n{next(self.counter)}"
        halts: list[list[str]] = []

        def body() -> list[str]:
            lines, halt = self.node_body(node, frame)
            halts.append(halt)
            return lines

        self.define(name, body)
        halt_name = self.halt_function(name, halts[0])
        return name, [f"{halt_name}(ctx)"] if halt_name else []

    def child(self, node: ast.Node, frame: _Frame) -> tuple[list[str], list[str]]:
        """(lines that tick ``node``, leave its status in ``s`` and record it, lines halting
        it).  Leaves are inline; other nodes are calls of their function."""
        return self._tick[type(node)](self, node, frame)

    def tick_Node(self, node: ast.Node, frame: _Frame) -> tuple[list[str], list[str]]:
        # The node's function records it; its key is named here all the same, so that long
        # ids are numbered (_I<n>) in pre-order, parents before their children.
        self.key(frame.node_id)
        fn, halt = self.function(node, frame)
        return [f"s = {fn}(ctx)"], halt

    def tick_Leaf(self, node: ast.Leaf, frame: _Frame) -> tuple[list[str], list[str]]:
        node_id = frame.node_id
        record = f"_rec[{self.key(node_id)}] = s"
        kind = self.kind(node)
        if kind == "tree":
            body = self.program.body_of(node)
            key = (node.name, id(body))
            fn = self.shared.get(key)
            halt: list[str] = []
            if fn is None:
                self.modules.append(self.program.module_of(node.name))
                try:
                    fn, halt = self.function(body, _Frame(node.name, self.numbering))
                finally:
                    self.modules.pop()
                if not self.stateful(body):  # nothing to keep per use: one function for all
                    self.shared[key] = fn
                    self.keep.append(body)
            return [f"s = {fn}(ctx)", record], halt
        entry = self.program.entries[node.name]
        args = self.args_text(node)
        if entry.stateful:
            place = self.place(node)
            runner = self.runner("A", lambda cls=entry.function: ActionRunner(cls, place))
            halt = [f"if {runner}.halt(ctx):", f"    _halted.append({self.key(node_id)})"]
            return [f"s = {runner}(ctx{args})", record], halt
        call = self.call(node)
        d = self.describe(node)
        if kind == "condition":
            return [
                f"v = {call}",
                f"if v.__class__ is _Status: _bad(v, {d})",
                "s = SUCCESS if v else FAILURE",
                record,
            ], []
        return [f"s = {call}", f"if s.__class__ is not _Status: _bad(s, {d})", record], []

    def children(self, node: ast.Node, frame: _Frame) -> list[tuple[list[str], list[str]]]:
        return [self.child(c, frame.child(node, i)) for i, c in enumerate(node.children)]

    def wide_children(self, node: ast.Control, frame: _Frame) -> list[tuple[Any, list[str]]]:
        """As :meth:`children` for a node of more than WIDE_CHILDREN children, except that a
        run of at least WIDE_RUN plain leaves of one kind is ``(end of the run, [])`` at its
        first child and ``([], [])`` at the others: it is ticked by :meth:`traced_loop`."""
        children = node.children
        kids: list[tuple[Any, list[str]]] = []
        i = 0
        while i < len(children):
            kind = self.loopable(children[i])
            j = i
            if kind is not None:
                while j < len(children) and self.loopable(children[j]) == kind:
                    j += 1
            if j - i >= WIDE_RUN:
                kids.append((j, []))
                kids += [([], [])] * (j - i - 1)
                i = j
            else:
                kids.append(self.child(children[i], frame.child(node, i)))
                i += 1
        return kids

    def traced_loop(
        self, node: ast.Control, frame: _Frame, start: int, end: int, go: str
    ) -> list[str]:
        """Tick ``node.children[start:end]`` (plain leaves of one kind) in a loop over a table,
        each status recorded under the leaf's id; the loop's body ends in ``if s is not go:``,
        under which the caller puts what stopping does (as the fast code's wide loops)."""
        children = node.children
        table = []
        for i in range(start, end):
            leaf = children[i]
            entry = self.program.entries[leaf.name]
            node_id = frame.child(node, i).node_id
            table.append((entry.function, tuple(leaf.args), self.describe(leaf), node_id))
        name = self.ref(tuple(table), "W")
        if self.kind(children[start]) == "condition":
            tick = [
                f"    v = {WIDE_CALL}",
                "    if v.__class__ is _Status: _bad(v, _k)",
                "    s = SUCCESS if v else FAILURE",
            ]
        else:
            tick = [f"    s = {WIDE_CALL}", "    if s.__class__ is not _Status: _bad(s, _k)"]
        loop = f"for _f, _a, _k, _i in {name}:"
        return [loop, *tick, "    _rec[_i] = s", f"    if s is not {go}:"]

    @staticmethod
    def halts(kids) -> list[str]:
        return [line for _, h in kids for line in h]

    def halts_after(self, kids) -> list[list[str]]:
        """For each child, the lines halting the children after it; chained through functions
        past HALT_LINES, so that a node of many stateful children is not quadratic."""
        out: list[list[str]] = [[] for _ in kids]
        acc: list[str] = []
        for i in range(len(kids) - 1, -1, -1):
            out[i] = acc
            if kids[i][1]:
                acc = kids[i][1] + acc
                if len(acc) > HALT_LINES:
                    name = f"_n{next(self.counter)}_halt"
                    self.define(name, lambda lines=acc: list(lines))
                    acc = [f"{name}(ctx)"]
        return out

    def node_body(self, node: ast.Node, frame: _Frame) -> tuple[list[str], list[str]]:
        """(body of the function ticking a control node or decorator, lines halting it)."""
        return self._body[type(node)](self, node, frame)

    def body_Sequence(self, node: ast.Sequence, frame: _Frame) -> tuple[list[str], list[str]]:
        return self.body_chain(node, "SUCCESS", frame)

    def body_Fallback(self, node: ast.Fallback, frame: _Frame) -> tuple[list[str], list[str]]:
        return self.body_chain(node, "FAILURE", frame)

    def body_chain(
        self, node: ast.Sequence | ast.Fallback, go: str, frame: _Frame
    ) -> tuple[list[str], list[str]]:
        """A sequence (``go`` is SUCCESS) or fallback (FAILURE), with or without memory."""
        ret = functools.partial(self.ret, frame.node_id)
        if node.memory or len(node.children) <= WIDE_CHILDREN:
            kids = self.children(node, frame)
        else:
            kids = self.wide_children(node, frame)
        lines: list[str] = []
        if not node.memory:
            later = self.halts_after(kids)
            i = 0
            while i < len(kids):
                tick, _ = kids[i]
                if isinstance(tick, int):  # a run of plain leaves up to ``tick``: a loop
                    lines += self.traced_loop(node, frame, i, tick, go)
                    lines += _indent2(later[tick - 1] + ret("s"))
                    i = tick
                    continue
                lines += [*tick, f"if s is not {go}:"]
                lines += _indent(later[i] + ret("s"))
                i += 1
            return lines + ret(go), self.halts(kids)
        k = self.slot()
        lines = [f"i = _pos[{k}]"]
        for j, (tick, _) in enumerate(kids):
            lines += [
                f"if i <= {j}:",
                *_indent(tick),
                "    if s is RUNNING:",
                f"        _pos[{k}] = {j}",
                *_indent2(ret("s")),
                f"    if s is not {go}:",
                f"        _pos[{k}] = 0",
                *_indent2(ret("s")),
            ]
        return lines + [f"_pos[{k}] = 0", *ret(go)], self.halts(kids) + [f"_pos[{k}] = 0"]

    def body_Parallel(self, node: ast.Parallel, frame: _Frame) -> tuple[list[str], list[str]]:
        if not node.memory:
            return self.body_reactive_parallel(node, frame)
        # BehaviorTree.CPP's Parallel (docs/semantics.md): finished children are not ticked
        # again until the node decides.
        ret = functools.partial(self.ret, frame.node_id)
        kids = self.children(node, frame)
        n, m = len(kids), node.threshold
        k = self.slot()
        self.slot()
        self.slot()
        zero = f"_pos[{k}] = _pos[{k + 1}] = _pos[{k + 2}] = 0"
        halt_running = [f"d = _pos[{k}]"]
        for i, (_, h) in enumerate(kids):
            if h:
                halt_running += [f"if not d & {1 << i}:", *_indent(h)]
        lines = []
        for i, (tick, _) in enumerate(kids):
            bit = 1 << i
            lines += [
                f"if not _pos[{k}] & {bit}:",
                *_indent(tick),
                "    if s is SUCCESS:",
                f"        _pos[{k}] |= {bit}",
                f"        _pos[{k + 1}] += 1",
                "    elif s is FAILURE:",
                f"        _pos[{k}] |= {bit}",
                f"        _pos[{k + 2}] += 1",
                "ok, ko = " + f"_pos[{k + 1}], _pos[{k + 2}]",
                f"s = SUCCESS if ok >= {m} else FAILURE if {n} - ko < {m} or ko == {n - m + 1}"
                " else RUNNING",
                "if s is not RUNNING:",
                *_indent(halt_running[:1] + [zero] + halt_running[1:]),
                *_indent(ret("s")),
            ]
        return lines + ret("RUNNING"), halt_running + [zero]

    def body_reactive_parallel(
        self, node: ast.Parallel, frame: _Frame
    ) -> tuple[list[str], list[str]]:
        ret = functools.partial(self.ret, frame.node_id)
        kids = self.children(node, frame)
        n, m = len(kids), node.threshold
        lines = ["ok = 0", "ko = 0"]
        for tick, _ in kids:
            lines += [*tick, "if s is SUCCESS:", "    ok += 1"]
            lines += ["elif s is FAILURE:", "    ko += 1"]
        lines += [f"s = SUCCESS if ok >= {m} else FAILURE if ko > {n - m} else RUNNING"]
        halt = self.halts(kids)
        if halt:
            lines += ["if s is not RUNNING:"] + _indent(halt)
        return lines + ret("s"), halt

    def body_Decorator(self, node: ast.Decorator, frame: _Frame) -> tuple[list[str], list[str]]:
        node_id = frame.node_id
        ret = functools.partial(self.ret, node_id)
        ((tick, child_halt),) = self.children(node, frame)
        halt = list(child_halt)
        if node.name in ast.STATELESS_DECORATORS:
            lines = [*tick, "if s is not RUNNING:"]
            if node.name == "not":
                lines.append("    s = FAILURE if s is SUCCESS else SUCCESS")
            else:
                lines.append("    s = " + node.name.split("_")[1].upper())
            return lines + ret("s"), halt
        if node.name in ("repeat*", "retry*"):
            k = self.slot()
            self.slot()
            win, lose = ("SUCCESS", "FAILURE") if node.name == "repeat*" else ("FAILURE", "SUCCESS")
            limit = node.args[0]
            lines = [
                "while True:",
                f"    w = _pos[{k + 1}]",
                *_indent(tick),
                "    if s is RUNNING:",
                f"        _pos[{k + 1}] = 1",
                *_indent2(ret("s")),
                f"    _pos[{k + 1}] = 0",
                f"    if s is {lose}:",
                f"        _pos[{k}] = 0",
                *_indent2(ret("s")),
                f"    _pos[{k}] += 1",
                f"    if {limit} != -1 and _pos[{k}] >= {limit}:",
                f"        _pos[{k}] = 0",
                *_indent2(ret(win)),
                "    if not w:",
                *_indent2(ret("RUNNING")),
            ]
            return lines, halt + [f"_pos[{k}] = _pos[{k + 1}] = 0"]
        if node.name in ("repeat", "retry"):
            k = self.slot()
            win, lose = ("SUCCESS", "FAILURE") if node.name == "repeat" else ("FAILURE", "SUCCESS")
            lines = [
                *tick,
                f"if s is {win}:",
                f"    _pos[{k}] += 1",
                f"    if _pos[{k}] >= {node.args[0]}:",
                f"        _pos[{k}] = 0",
                *_indent2(ret(win)),
                *_indent(ret("RUNNING")),
                f"if s is {lose}:",
                f"    _pos[{k}] = 0",
                *ret("s"),
            ]
            return lines, halt + [f"_pos[{k}] = 0"]
        entry = self.program.entries[node.name]
        place = self.place(node)
        if entry.stateful:
            runner = self.runner("D", lambda cls=entry.function: DecoratorRunner(cls, place))
        else:
            runner = self.runner("D", lambda f=entry.function: FunctionDecoratorRunner(f, place))
        args = self.args_text(node)
        # The child is ticked from inside the decorator: a function of its own.
        if len(tick) == 1 and tick[0].startswith("s = _n"):
            child_fn = tick[0][4:-5]  # a control node's function, which records itself
        else:
            child_fn = f"_n{next(self.counter)}"
            self.define(child_fn, lambda: [*tick, "return s"])
        lines = [f"s = {runner}(ctx, lambda: {child_fn}(ctx){args})"]
        if halt:
            lines += ["if s is not RUNNING:"] + _indent(halt)
        own = [f"if {runner}.active:"] + _indent(halt)
        own += [f"    if {runner}.halt(ctx):", f"        _halted.append({self.key(node_id)})"]
        return lines + ret("s"), own


class Blueprint:
    """The compiled code of one program: instantiate it for each independent tree."""

    def __init__(self, program: Program, inline: bool = True, trace: bool = False) -> None:
        self.program = program
        self.traced = trace
        # The depth with references expanded (a chain of 10,000 one-node trees is 10,000 deep);
        # generating costs several Python frames per level, ticking about one.
        depth = max([program.expanded[2]] + [ast.depth(t.body) for t in program.trees.values()])
        self.depth = depth
        #: Whether the tree ticks on btc.interpreter's explicit-stack evaluator instead of
        #: generated code: when it is more than DEEP_TICK deep, references expanded, decided
        #: from the depth alone before generating (issue 13), so that the generators, which
        #: recurse a few frames per level, and CPython's compiler only ever see trees at most
        #: DEEP_TICK deep; generated functions then never call each other deeper than that.
        self.deep = depth > DEEP_TICK
        filename = f"<btc {program.module.filename or 'string'}:{program.root.name}"
        self.filename = filename + (" traced>" if trace else ">")
        if self.deep:
            self.source: str | None = None
            self.slots = 0
            self.descriptions: list[Place] = []
            self.names: dict[str, Any] = {}
            self.factories: dict[str, Callable[[], Any]] = {}
            self.call_places: dict[str, list[Place]] = {}
            self.codes: list[Any] = []
            return
        gen = _TracedGenerator(program) if trace else _Generator(program, inline)
        # Bounded recursion, but more than the caller may have left: DEEP_TICK levels take
        # up to ~1,650 frames (GENERATE_FRAMES per level), so deeper than SHALLOW frames the
        # generator runs on btc.recursion's big stack.
        source = deep_call(gen.generate, depth=depth * GENERATE_FRAMES)
        self.source = source
        self.slots = gen.slots
        self.descriptions = gen.descriptions
        self.names = gen.names
        self.factories = gen.factories
        self.call_places = gen.call_places
        filename = self.filename
        linecache.cache[filename] = (len(self.source), None, self.source.splitlines(True), filename)
        # On the calling thread: the generated code nests at most MAX_LEVEL blocks and
        # MAX_EXPR_DEPTH parentheses whatever the tree, a dozen frames of CPython's compiler.
        self.codes = _compile_source(self.source, filename)

    def locate(self, error: BaseException) -> tuple[Place, Any] | None:
        """The leaf an exception raised in this tree's code came from, found from where the
        generated code was when it was raised (its line and column, CPython >= 3.11), and
        the status a condition returned, if that was the trouble (a Status has no truth
        value)."""
        tb = error.__traceback__
        frames = []
        while tb is not None:
            frames.append(tb)
            tb = tb.tb_next
        inside = [i for i, t in enumerate(frames) if t.tb_frame.f_code.co_filename == self.filename]
        if not inside:
            return None
        here = frames[inside[-1]]
        callee = frames[inside[-1] + 1].tb_frame if inside[-1] + 1 < len(frames) else None
        segment = _segment(self.source, here)
        truth = None
        if callee is not None and callee.f_code is Status.__bool__.__code__:
            truth = callee.f_locals.get("self")
        if WIDE_CALL in segment:  # a leaf of a wide node's loop: its description index
            index = here.tb_frame.f_locals.get("_k")
            return (self.descriptions[index], truth) if isinstance(index, int) else None
        candidates = [t for t in self.call_places if segment and t in segment]
        if callee is not None and truth is None:
            named = [
                t
                for t in candidates
                if getattr(self.names.get(t.split("(", 1)[0]), "__code__", None) is callee.f_code
            ]
            candidates = named or candidates
        if not candidates:
            return None
        # The innermost call of the segment: the longest text is the whole expression's.
        text = min(candidates, key=len) if truth is None else candidates[0]
        return self.call_places[text][0], truth

    def instantiate(self) -> dict[str, Any]:
        descriptions = self.descriptions
        blackboard = Blackboard(self.program.key_types)

        def rd(key: str, index: int) -> Any:
            try:
                return blackboard.data[key]
            except KeyError:
                return read_port(blackboard, key, descriptions[index])

        def bad(value: Any, index: int) -> Status:
            raise bad_status(descriptions[index], value)

        def fail(error: BaseException) -> None:
            # A tree too deep for the stack is not a leaf's fault (nor is memory running out).
            if isinstance(error, BTError | RecursionError | MemoryError):
                raise error
            found = self.locate(error)
            if found is None:
                raise error
            place, truth = found
            if isinstance(truth, Status):
                raise bad_status(place, truth) from None
            raise runtime_error(place, f"raised {type(error).__name__}: {error}") from error

        ns: dict[str, Any] = {
            "__builtins__": {},
            "SUCCESS": SUCCESS,
            "FAILURE": FAILURE,
            "RUNNING": RUNNING,
            "_Status": Status,
            "_bad": bad,
            "_fail": fail,
            "_Exc": Exception,
            "_pos": [0] * self.slots,
            "_rec": {},
            "_halted": [],
            "_bb": blackboard,
            "_rd": rd,
        }
        ns.update(self.names)
        for name, factory in self.factories.items():
            ns[name] = factory(blackboard) if name.startswith("_P") else factory()
        for code in self.codes:
            exec(code, ns)
        return ns


class Tree:
    """A compiled behavior tree.

    ``tree.tick(ctx)`` ticks the root once and returns its status; ``tree.halt(ctx)`` halts
    every node that is RUNNING (their ``halt`` hooks run, docs/semantics.md gives the order);
    ``tree.reset()`` forgets all state (memory nodes, counters, stateful nodes' objects) without
    running hooks.

    A tree more than ``DEEP_TICK`` levels deep (references expanded) has no generated code:
    it ticks on the reference interpreter's explicit-stack evaluator (btc.interpreter), which
    needs no recursion proportional to depth; ``source`` is None then."""

    def __init__(self, blueprint: Blueprint) -> None:
        self.blueprint = blueprint
        self._observers: list[Callable[[Any], Any]] = []
        self._ticks = 0
        #: the :class:`btc.trace.TickRecord` of the last tick (traced trees only)
        self.last_record: Any = None
        #: the evaluator a deep tree ticks on (None: the tree runs generated code)
        self._evaluator: Any = None
        if blueprint.deep:
            from btc.interpreter import Interpreter

            self._evaluator = evaluator = Interpreter(blueprint.program, record=blueprint.traced)
            self.tick: Callable[[Any], Status] = evaluator.tick
            self._raw_halt = evaluator.halt
            if blueprint.traced:
                self.tick = self._evaluated_tick
            return
        self._ns = blueprint.instantiate()
        # The generated function itself: no wrapper between the caller and the tree.
        self.tick = self._ns["_tick"]
        self._raw_tick = self._ns["_tick"]
        self._raw_halt = self._ns["_halt"]
        if blueprint.traced:
            self.tick = self._traced_tick

    def observe(self, observer: Callable[[Any], Any]) -> Callable[[Any], Any]:
        """Call ``observer(record)`` after every tick with a :class:`btc.trace.TickRecord`
        (node statuses and halts); needs a tree compiled with ``trace=True``."""
        if not self.blueprint.traced:
            raise ValueError(
                "observe() needs a traced tree: btc.compile(..., trace=True) (the fast code "
                "records nothing, so that plain trees tick at full speed)"
            )
        if self._evaluator is not None:
            return self._evaluator.observe(observer)
        self._observers.append(observer)
        return observer

    @property
    def last_statuses(self) -> dict[str, Status]:
        """Node id -> status on the last tick (traced trees; as ``Interpreter``'s)."""
        return self.last_record.statuses if self.last_record is not None else {}

    def _traced_tick(self, ctx: Any) -> Status:
        from btc.trace import TickRecord

        ns = self._ns
        ns["_rec"] = statuses = {}
        ns["_halted"] = halted = []
        status = self._raw_tick(ctx)
        self._ticks += 1
        self.last_record = record = TickRecord(self._ticks, status, statuses, halted)
        for observer in self._observers:
            observer(record)
        return status

    def _evaluated_tick(self, ctx: Any) -> Status:
        status = self._evaluator.tick(ctx)
        self.last_record = self._evaluator.last_record
        return status

    @property
    def program(self) -> Program:
        return self.blueprint.program

    @property
    def module(self) -> ast.Module:
        return self.blueprint.program.module

    @property
    def root(self) -> ast.TreeDef:
        return self.blueprint.program.root

    @property
    def source(self) -> str | None:
        """The generated Python source (for reading; it is already compiled); None for a tree
        more than ``DEEP_TICK`` levels deep, which ticks on the explicit-stack evaluator."""
        return self.blueprint.source

    @property
    def blackboard(self) -> Blackboard:
        """This tree's blackboard (what its ``{key}`` ports read and write)."""
        if self._evaluator is not None:
            return self._evaluator.blackboard
        return self._ns["_bb"]

    def halt(self, ctx: Any = None) -> None:
        """Halt the nodes that are RUNNING, as a parent halts a child it stops ticking."""
        if not self.blueprint.traced or self._evaluator is not None:
            self._raw_halt(ctx)
            return
        from btc.trace import TickRecord

        self._ns["_halted"] = halted = []
        self._raw_halt(ctx)
        record = TickRecord(self._ticks, None, {}, halted)
        for observer in self._observers:
            observer(record)

    def reset(self) -> None:
        self._ticks = 0
        self.last_record = None
        if self._evaluator is not None:
            self._evaluator.reset()
            return
        ns = self._ns
        ns["_pos"][:] = [0] * self.blueprint.slots
        for name in self.blueprint.factories:
            ns[name].reset()

    def copy(self) -> Tree:
        """An independent tree with the same code and fresh state."""
        return Tree(self.blueprint)

    def __repr__(self) -> str:
        size = ast.size(self.root.body)
        return f"<btc.Tree {self.root.name!r} of {size} nodes>"

    def _repr_svg_(self) -> str | None:  # Jupyter: the picture of the whole program
        return program_svg(self.program)


def program_svg(program: Program) -> str | None:
    """The picture of a checked program, its leaves drawn as what the checker resolved them
    to (with the vocabularies the tree was compiled with), or None without graphviz
    (:mod:`btc.display`)."""
    return svg(program.module, kinds=program.kind)


#: Generated sources longer than this many lines are compiled a piece at a time: CPython's
#: compiler holds the whole module's AST and symbol tables at once (a 10,000-deep tree's 150,000
#: lines peaked at 546 MB), and smaller modules also compile faster.
CHUNK_LINES = 4_000


def _compile_source(source: str, filename: str) -> list[Any]:
    """Code objects that, executed in order in one namespace, define the generated functions.
    Pieces are cut before top-level lines and keep their line numbers (tracebacks locate
    leaves by line, :meth:`Blueprint.locate`)."""
    lines = source.splitlines(True)
    if len(lines) <= CHUNK_LINES:
        return [builtins.compile(source, filename, "exec")]
    # At most ~20 pieces, each padded with the newlines before it (the tokenizer skips them
    # fast; going through ast.parse + increment_lineno instead is 4x slower than one compile).
    size = max(CHUNK_LINES, len(lines) // 20)
    codes = []
    start = 0
    while start < len(lines):
        end = min(start + size, len(lines))
        while end < len(lines) and not lines[end].startswith("def "):
            end += 1
        piece = "\n" * start + "".join(lines[start:end])
        codes.append(builtins.compile(piece, filename, "exec"))
        start = end
    return codes


def _segment(source: str, tb: Any) -> str:
    """The source text of the instruction a traceback entry stopped at."""
    code = tb.tb_frame.f_code
    try:
        positions = list(code.co_positions())
        line, end_line, col, end_col = positions[tb.tb_lasti // 2]
    except (AttributeError, IndexError):  # CPython < 3.11: the whole line
        line, end_line, col, end_col = tb.tb_lineno, tb.tb_lineno, 0, None
    if line is None:
        return ""
    lines = source.splitlines()
    if not 1 <= line <= len(lines):
        return ""
    if end_line == line:
        return lines[line - 1][col:end_col]
    return lines[line - 1][col or 0 :]


def compile_program(program: Program, *, inline: bool = True, trace: bool = False) -> Tree:
    """Compile an already checked program."""
    return Tree(Blueprint(program, inline, trace))


def compile(
    source: str | ast.Module | ast.Node,
    vocabularies: Iterable[Vocabulary] = (),
    *,
    tree: str | None = None,
    filename: str | None = None,
    base_path: str | None = None,
    inline: bool = True,
    trace: bool = False,
) -> Tree:
    """Parse (if given text), check and compile a tree.

    ``source`` is ``.bt`` text, a :class:`btc.ast.Module`, or a bare node (compiled as a tree
    named ``main``).  ``vocabularies`` are in scope whether or not the text imports them.
    ``tree`` picks the root tree.  Raises :class:`btc.BTSyntaxError` or
    :class:`btc.BTCheckError` (with ``.diagnostics``) on bad input.  ``trace=True`` compiles
    code that records every node's status and every halt, for :meth:`Tree.observe`
    (btc.trace); it ticks several times slower than the default code.
    """
    if isinstance(source, ast.Module):
        module = source  # what as_module gives, without importing the parser (and lark)
    else:
        from btc.parser import as_module  # a learning run compiles modules, never text

        module = as_module(source, filename)
    program = check(module, vocabularies, base_path=base_path, tree=tree).raise_for_errors()
    return compile_program(program, inline=inline, trace=trace)
