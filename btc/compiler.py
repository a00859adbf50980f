"""The compiler: a checked tree becomes plain Python source, compiled once.

In the manner of Jinja2's ``CodeGenerator``: the AST is turned into Python source text, which is
compiled to a code object once and executed to define the tick functions.  The generated code is
what a person would write by hand — nested ``if`` statements, ``and``/``or`` chains for runs of
conditions, early ``return`` of a status — so ticking costs little more than calling the leaves.

How a node becomes code.  Every node is generated *in a context*: three snippets saying what to do
when the node's status is SUCCESS, FAILURE or RUNNING (``return SUCCESS``, ``s = FAILURE``, the
rest of the enclosing sequence, or nothing — fall through).  A sequence in a context whose FAILURE
and RUNNING snippets leave the function simply splices its children one after another; elsewhere
the rest of the sequence is nested under the branch where the child succeeded.  Conditions, and
sequences, fallbacks and ``not`` over conditions, are boolean expressions (they never return
RUNNING), so they compile to ``and``/``or``/``not`` with Python's short-circuit, which is exactly
the paper's semantics.  Snippets are only duplicated when short; a long one is reached through a
status variable instead.

Limits of Python are respected: when nesting would get deep, or a node has state, the subtree
becomes a function of its own; so trees 10,000 levels deep and 100,000 nodes wide compile and
tick.  Leaf functions are reached through generated identifiers (``_L3``), never through their
names, and literal arguments are written with ``repr`` after the checker has typed them, so
nothing in a ``.bt`` file can inject code.

Stateful nodes (``sequence*``, ``fallback*``, ``repeat``, ``retry``, vocabulary decorators) keep
per-instance state.  A stateful node that was not ticked on the previous tick starts afresh, which
is what halting does in BehaviorTree.CPP and py_trees when a higher-priority branch takes over.
"""

from __future__ import annotations

import builtins
import itertools
import linecache
import re
from collections.abc import Callable, Iterable
from typing import Any

from btc import ast
from btc.checker import Program, check
from btc.errors import BTRuntimeError
from btc.recursion import deep_call
from btc.status import FAILURE, RUNNING, SUCCESS, Status
from btc.vocabulary import Vocabulary

__all__ = ["compile", "Tree", "Blueprint", "compile_program"]

#: Deepest ``if`` nesting inside one generated function (CPython allows 100).
MAX_LEVEL = 30
#: Deepest boolean expression (parentheses) generated inline.
MAX_EXPR_DEPTH = 24
#: Most leaves in one inline boolean expression.
MAX_EXPR_LEAVES = 4000

_STATUS_NAME = {SUCCESS: "SUCCESS", FAILURE: "FAILURE", RUNNING: "RUNNING"}
#: Names of the generated namespace that exist before the code runs (safe to bind as defaults).
_BINDABLE = re.compile(r"\b(_[LD]\d+|SUCCESS|FAILURE|RUNNING|_Status|_bad|_clk|_pos|_seen|_ds)\b")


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


def _indent(lines: Iterable[str]) -> list[str]:
    return ["    " + line for line in lines]


def _body(code: Code) -> list[str]:
    return _indent(code.lines) if code.lines else ["    pass"]


class _Generator:
    """Writes the Python source of one program."""

    def __init__(self, program: Program, inline: bool = True) -> None:
        self.program = program
        self.inline = inline
        self.functions: list[list[str]] = []
        self.names: dict[str, Any] = {}  # generated identifier -> object
        self.leaf_ids: dict[tuple[str, int], str] = {}
        self.descriptions: list[str] = []  # leaf descriptions for runtime errors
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

    def describe(self, node: ast.Node) -> int:
        """Index of ``node`` in the table runtime errors name leaves from."""
        self.descriptions.append(node)
        return len(self.descriptions) - 1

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
            if isinstance(n, ast.Sequence | ast.Fallback | ast.Parallel) and n.memory:
                value = True
            elif isinstance(n, ast.Decorator) and n.name not in (
                "not",
                "force_success",
                "force_failure",
            ):
                value = True
            elif isinstance(n, ast.Leaf) and n.name in self.program.trees:
                value = self.stateful(self.program.trees[n.name].body)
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
                return "(" + entry.inline.format(ctx="ctx", **values) + ")"
        fn = self.ref(entry.function, "L")
        args = "".join(", " + repr(a) for a in leaf.args)
        return f"{fn}(ctx{args})"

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
        if isinstance(node, ast.Leaf):
            leaves[0] += 1
            if leaves[0] > MAX_EXPR_LEAVES:
                return None
            kind = self.kind(node)
            if kind == "condition":
                return self.call(node)
            if kind == "tree":
                return self._bool_expr(self.program.trees[node.name].body, depth + 1, leaves)
            return None
        if isinstance(node, ast.Decorator):
            if node.name not in ("not", "force_success", "force_failure"):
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
        if isinstance(node, ast.Sequence | ast.Fallback):
            # Memory makes no difference to children that are never RUNNING.
            if not node.children:
                return "True" if isinstance(node, ast.Sequence) else "False"
            parts = []
            for child in node.children:
                part = self._bool_expr(child, depth + 1, leaves)
                if part is None:
                    return None
                parts.append(part)
            if len(parts) == 1:
                return parts[0]
            joiner = " and " if isinstance(node, ast.Sequence) else " or "
            return "(" + joiner.join(parts) + ")"
        return None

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
        self.define(name, lambda: self.gen(node, RET[SUCCESS], RET[FAILURE], RET[RUNNING], 1))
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

    def dispatch_call(
        self, expr: str, cs: Code, cf: Code, cr: Code, check: int | None
    ) -> list[str]:
        """Code that evaluates ``expr`` (a status) and runs the snippet for its value.

        ``check`` (the index of a leaf description) asks for a check that a user's function
        really returned a Status; it is placed on the paths that return, where it is free."""
        own = [cs is RET[SUCCESS], cf is RET[FAILURE], cr is RET[RUNNING]]
        checked = f"s if s.__class__ is _Status else _bad(s, {check})" if check is not None else "s"
        if all(own):
            if check is None:
                return [f"return {expr}"]
            return [f"s = {expr}", f"return {checked}"]
        if cs is ASSIGN[SUCCESS] and cf is ASSIGN[FAILURE] and cr is ASSIGN[RUNNING]:
            lines = [f"s = {expr}"]
            if check is not None:
                lines.append(f"if s.__class__ is not _Status: _bad(s, {check})")
            return lines
        return [f"s = {expr}"] + self.dispatch_var(cs, cf, cr, check)

    def dispatch_var(self, cs: Code, cf: Code, cr: Code, check: int | None = None) -> list[str]:
        """Branch on the status in ``s``."""
        checked = f"s if s.__class__ is _Status else _bad(s, {check})" if check is not None else "s"
        items = [(SUCCESS, cs), (FAILURE, cf), (RUNNING, cr)]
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
        if not empty and check is not None:
            lines += ["else:", f"    _bad(s, {check})"]
        return lines

    def gen_bool(self, expr: str, cs: Code, cf: Code) -> list[str]:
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

    def gen(self, node: ast.Node, cs: Code, cf: Code, cr: Code, level: int) -> list[str]:
        """Lines (relative indentation) that tick ``node`` and then run the snippet for its
        status (or leave the function, when the snippet does)."""
        expr = self.bool_expr(node)
        if expr is not None:
            return self.gen_bool(expr, cs, cf)
        if level > MAX_LEVEL:
            return self.dispatch_call(f"{self.function_for(node)}(ctx)", cs, cf, cr, None)
        if isinstance(node, ast.Leaf):
            if self.kind(node) == "tree":
                body = self.program.trees[node.name].body
                fn = self.function_for(body)
                return self.dispatch_call(f"{fn}(ctx)", cs, cf, cr, None)
            return self.dispatch_call(self.call(node), cs, cf, cr, self.describe(node))
        if isinstance(node, ast.Decorator):
            if node.name == "not":
                return self.gen(node.child, cf, cs, cr, level)
            if node.name in ("force_success", "force_failure"):
                target = cs if node.name == "force_success" else cf
                if not target.small:
                    return self.via_variable(node, cs, cf, cr, level)
                return self.gen(node.child, target, target, cr, level)
            return self.dispatch_call(f"{self.decorator_function(node)}(ctx)", cs, cf, cr, None)
        if isinstance(node, ast.Sequence | ast.Fallback):
            if node.memory:
                fn = self.memory_function(node)
                return self.dispatch_call(f"{fn}(ctx)", cs, cf, cr, None)
            is_seq = isinstance(node, ast.Sequence)
            # The snippets for the statuses that stop early may be copied once per child.
            stops = (cf, cr) if is_seq else (cs, cr)
            if not all(c.small for c in stops):
                return self.via_variable(node, cs, cf, cr, level)
            return self.gen_chain(node.children, 0, is_seq, cs, cf, cr, level)
        if isinstance(node, ast.Parallel) and node.memory:
            fn = self.parallel_memory_function(node)
            return self.dispatch_call(f"{fn}(ctx)", cs, cf, cr, None)
        if isinstance(node, ast.Parallel):
            return self.gen_parallel(node, cs, cf, cr, level)
        raise TypeError(f"cannot compile {type(node).__name__}")

    def via_variable(self, node, cs, cf, cr, level) -> list[str]:
        """Tick ``node`` into ``s``, then branch once on it (keeps long snippets single)."""
        lines = self.gen(node, ASSIGN[SUCCESS], ASSIGN[FAILURE], ASSIGN[RUNNING], level)
        return lines + self.dispatch_var(cs, cf, cr)

    def gen_chain(self, children, start, is_seq, cs, cf, cr, level) -> list[str]:
        """Children of a reactive sequence (``is_seq``) or fallback from ``start`` on.

        For a sequence the child status that continues is SUCCESS and the one that stops is
        FAILURE; for a fallback it is the other way round.  RUNNING always stops."""
        go, stop_code = (SUCCESS, cf) if is_seq else (FAILURE, cs)
        done_code = cs if is_seq else cf  # every child continued
        lines: list[str] = []
        i = start
        n = len(children)
        if n == 0:
            return list(done_code.lines)
        while True:
            child = children[i]
            if i == n - 1:
                return lines + self.gen(child, cs, cf, cr, level)
            if stop_code.exits and cr.exits:
                # Splice: stopping leaves the function, continuing falls through to the next child.
                if is_seq:
                    lines += self.gen(child, EMPTY, cf, cr, level)
                else:
                    lines += self.gen(child, cs, EMPTY, cr, level)
                i += 1
                continue
            if level >= MAX_LEVEL:
                name = f"_n{next(self.counter)}"
                self.define(
                    name,
                    lambda start=i: self.gen_chain(
                        children, start, is_seq, RET[SUCCESS], RET[FAILURE], RET[RUNNING], 1
                    ),
                )
                return lines + self.dispatch_call(f"{name}(ctx)", cs, cf, cr, None)
            # Nest the rest of the chain under the branch where the child continued.
            exprs = []
            j = i
            while j < n - 1 and len(exprs) < 64:
                e = self.bool_expr(children[j])
                if e is None:
                    break
                exprs.append(e)
                j += 1
            if exprs:
                test = " and ".join(exprs) if is_seq else "not (" + " or ".join(exprs) + ")"
                if len(exprs) == 1 and not is_seq:
                    test = f"not {exprs[0]}"
                rest = self.gen_chain(children, j, is_seq, cs, cf, cr, level + 1)
                lines += [f"if {test}:"] + (_indent(rest) if rest else ["    pass"])
                if stop_code:
                    lines += ["else:"] + _body(stop_code)
                return lines
            rest_lines = self.gen_chain(children, i + 1, is_seq, cs, cf, cr, level + 1)
            rest = Code(rest_lines, exits=False, small=False)
            if is_seq:
                return lines + self.gen(child, rest, cf, cr, level + 1)
            return lines + self.gen(child, cs, rest, cr, level + 1)

    def gen_parallel(self, node: ast.Parallel, cs, cf, cr, level) -> list[str]:
        k = self.parallels
        self.parallels += 1
        ok, ko = f"_ok{k}", f"_ko{k}"
        lines = [f"{ok} = 0", f"{ko} = 0"]
        count_s = Code([f"{ok} += 1"])
        count_f = Code([f"{ko} += 1"])
        for child in node.children:
            lines += self.gen(child, count_s, count_f, EMPTY, level)
        n = len(node.children)
        m = node.threshold
        lines += [f"if {ok} >= {m}:"] + _body(cs)
        lines += [f"elif {ko} > {n - m}:"] + _body(cf)
        if cr:
            lines += ["else:"] + _body(cr)
        return lines

    # -- stateful nodes ------------------------------------------------------------------------

    def slot(self) -> int:
        self.slots += 1
        return self.slots - 1

    def memory_function(self, node: ast.Sequence | ast.Fallback) -> str:
        """``sequence*`` / ``fallback*``: resume at the child that was RUNNING."""
        k = self.slot()
        name = f"_n{next(self.counter)}"
        is_seq = isinstance(node, ast.Sequence)
        prologue = [
            "t = _clk[0]",
            f"if _seen[{k}] < t - 1:",
            f"    _pos[{k}] = 0",
            f"_seen[{k}] = t",
            f"i = _pos[{k}]",
        ]

        def body() -> list[str]:
            lines: list[str] = []
            final = "SUCCESS" if is_seq else "FAILURE"
            for j, child in enumerate(node.children):
                running = Code([f"_pos[{k}] = {j}", "return RUNNING"], exits=True)
                if is_seq:
                    stop = Code([f"_pos[{k}] = 0", "return FAILURE"], exits=True)
                    inner = self.gen(child, EMPTY, stop, running, 2)
                else:
                    stop = Code([f"_pos[{k}] = 0", "return SUCCESS"], exits=True)
                    inner = self.gen(child, stop, EMPTY, running, 2)
                lines += [f"if i <= {j}:"] + (_indent(inner) if inner else ["    pass"])
            return lines + [f"_pos[{k}] = 0", f"return {final}"]

        self.define(name, body, prologue)
        return name

    # BehaviorTree.CPP's forms (docs/semantics.md; btc.interpreter has the plain version).

    def parallel_memory_function(self, node: ast.Parallel) -> str:
        """``parallel*``: finished children are remembered in a bit mask (slot k), successes
        and failures counted in slots k+1 and k+2; deciding halts the children still running,
        i.e. marks the slots of their subtrees as not ticked, so they start afresh."""
        name = f"_n{next(self.counter)}"
        k = self.slot()
        self.slot()
        self.slot()
        n = len(node.children)
        m = node.threshold
        prologue = [
            "t = _clk[0]",
            f"if _seen[{k}] < t - 1:",
            f"    _pos[{k}] = _pos[{k + 1}] = _pos[{k + 2}] = 0",
            f"_seen[{k}] = t",
        ]

        def body() -> list[str]:
            children, halt = [], []
            for i, c in enumerate(node.children):
                first = self.slots
                children.append(self.function_for(c))
                last = self.slots
                if last > first:  # halt the children still running: they start afresh
                    halt += [
                        f"if not _pos[{k}] & {1 << i}:",
                        f"    _seen[{first}:{last}] = (-2,) * {last - first}",
                    ]
            halt.append(f"_pos[{k}] = _pos[{k + 1}] = _pos[{k + 2}] = 0")
            lines: list[str] = []
            for i, child in enumerate(children):
                bit = 1 << i
                lines += [
                    f"if not _pos[{k}] & {bit}:",
                    f"    s = {child}(ctx)",
                    "    if s is SUCCESS:",
                    f"        _pos[{k}] |= {bit}",
                    f"        _pos[{k + 1}] += 1",
                    "    elif s is FAILURE:",
                    f"        _pos[{k}] |= {bit}",
                    f"        _pos[{k + 2}] += 1",
                    f"if _pos[{k + 1}] >= {m}:",
                    *_indent(halt),
                    "    return SUCCESS",
                    f"if {n} - _pos[{k + 2}] < {m} or _pos[{k + 2}] == {n - m + 1}:",
                    *_indent(halt),
                    "    return FAILURE",
                ]
            return lines + ["return RUNNING"]

        self.define(name, body, prologue)
        return name

    def repeat_same_tick_function(self, node: ast.Decorator) -> str:
        """``repeat*`` / ``retry*``: the count in slot k; slot k+1 holds 1 + the tick on which
        the child last returned RUNNING (0: it is idle)."""
        name = f"_n{next(self.counter)}"
        k = self.slot()
        self.slot()
        child = self.function_for(node.child)
        (limit,) = node.args
        win, lose = ("SUCCESS", "FAILURE") if node.name == "repeat*" else ("FAILURE", "SUCCESS")
        prologue = [
            "t = _clk[0]",
            f"if _seen[{k}] < t - 1:",
            f"    _pos[{k}] = _pos[{k + 1}] = 0",
            f"_seen[{k}] = t",
        ]
        done = (
            [f"    if _pos[{k}] >= {limit}:", f"        _pos[{k}] = 0", f"        return {win}"]
            if limit != -1
            else []
        )
        body = [
            "while True:",
            f"    w = _pos[{k + 1}] == t",
            f"    s = {child}(ctx)",
            "    if s is RUNNING:",
            f"        _pos[{k + 1}] = t + 1",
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
        self.define(name, lambda: body, prologue)
        return name

    def decorator_function(self, node: ast.Decorator) -> str:
        if node.name in ("repeat*", "retry*"):
            return self.repeat_same_tick_function(node)
        name = f"_n{next(self.counter)}"
        k = self.slot()
        child = self.function_for(node.child)
        prologue = ["t = _clk[0]", f"if _seen[{k}] < t - 1:"]
        if node.name in ("repeat", "retry"):
            (count,) = node.args
            prologue += [f"    _pos[{k}] = 0", f"_seen[{k}] = t"]
            win, lose = ("SUCCESS", "FAILURE") if node.name == "repeat" else ("FAILURE", "SUCCESS")
            body = [
                f"s = {child}(ctx)",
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
        else:
            entry = self.program.entries[node.name]
            fn = self.ref(entry.function, "D")
            args = "".join(", " + repr(a) for a in node.args)
            check = self.describe(node)
            prologue += [f"    _ds[{k}].clear()", f"_seen[{k}] = t"]
            body = [
                f"s = {fn}(ctx, lambda: {child}(ctx), _ds[{k}]{args})",
                f"return s if s.__class__ is _Status else _bad(s, {check})",
            ]
        self.define(name, lambda: body, prologue)
        return name

    # -- program -------------------------------------------------------------------------------

    def generate(self) -> str:
        root = self.program.root.body

        def body() -> list[str]:
            lines = self.gen(root, RET[SUCCESS], RET[FAILURE], RET[RUNNING], 1)
            # The clock that tells stateful nodes whether they were ticked on the previous tick.
            return (["_clk[0] += 1"] if self.slots else []) + lines

        self.define("_tick", body)
        header = [
            "# Generated by btc from "
            + repr(self.program.module.filename or "<string>")
            + ", tree "
            + repr(self.program.root.name),
        ]
        return "\n".join(header + [line for fn in self.functions for line in fn]) + "\n"


class Blueprint:
    """The compiled code of one program: instantiate it for each independent tree."""

    def __init__(self, program: Program, inline: bool = True) -> None:
        self.program = program
        gen = _Generator(program, inline)
        depth = max(ast.depth(t.body) for t in program.trees.values())
        self.source = deep_call(gen.generate, depth=depth // 4)
        self.slots = gen.slots
        self.descriptions = gen.descriptions
        self.names = gen.names
        filename = f"<btc {program.module.filename or 'string'}:{program.root.name}>"
        linecache.cache[filename] = (len(self.source), None, self.source.splitlines(True), filename)
        self.code = deep_call(builtins.compile, self.source, filename, "exec")

    def instantiate(self) -> dict[str, Any]:
        descriptions = self.descriptions

        def bad(value: Any, index: int) -> Status:
            node = descriptions[index]
            raise BTRuntimeError(
                f"'{node.name}' returned {value!r}, not a btc.Status "
                "(actions return Status.SUCCESS, FAILURE or RUNNING)"
            )

        ns: dict[str, Any] = {
            "__builtins__": {},
            "SUCCESS": SUCCESS,
            "FAILURE": FAILURE,
            "RUNNING": RUNNING,
            "_Status": Status,
            "_bad": bad,
            "_clk": [0],
            "_pos": [0] * self.slots,
            "_seen": [0] * self.slots,
            "_ds": [{} for _ in range(self.slots)],
        }
        ns.update(self.names)
        exec(self.code, ns)
        return ns


class Tree:
    """A compiled behavior tree.  ``tree.tick(ctx)`` ticks the root once and returns its status;
    ``tree.reset()`` forgets all memory (memory nodes, repeat/retry counters)."""

    def __init__(self, blueprint: Blueprint) -> None:
        self.blueprint = blueprint
        self._ns = blueprint.instantiate()
        # The generated function itself: no wrapper between the caller and the tree.
        self.tick: Callable[[Any], Status] = self._ns["_tick"]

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
    def source(self) -> str:
        """The generated Python source (for reading; it is already compiled)."""
        return self.blueprint.source

    def reset(self) -> None:
        ns = self._ns
        ns["_clk"][0] = 0
        ns["_pos"][:] = [0] * self.blueprint.slots
        ns["_seen"][:] = [0] * self.blueprint.slots
        for d in ns["_ds"]:
            d.clear()

    def copy(self) -> Tree:
        """An independent tree with the same code and fresh state."""
        return Tree(self.blueprint)

    def __repr__(self) -> str:
        size = ast.size(self.root.body)
        return f"<btc.Tree {self.root.name!r} of {size} nodes>"

    def _repr_svg_(self) -> str | None:  # Jupyter: the picture of the whole program
        try:
            from btc.render import to_svg

            return to_svg(self)
        except Exception:  # no dot binary: Jupyter falls back to repr
            return None


def compile_program(program: Program, *, inline: bool = True) -> Tree:
    """Compile an already checked program."""
    return Tree(Blueprint(program, inline))


def compile(
    source: str | ast.Module | ast.Node,
    vocabularies: Iterable[Vocabulary] = (),
    *,
    tree: str | None = None,
    filename: str | None = None,
    base_path: str | None = None,
    inline: bool = True,
) -> Tree:
    """Parse (if given text), check and compile a tree.

    ``source`` is ``.bt`` text, a :class:`btc.ast.Module`, or a bare node (compiled as a tree
    named ``main``).  ``vocabularies`` are in scope whether or not the text imports them.
    ``tree`` picks the root tree.  Raises :class:`btc.BTSyntaxError` or
    :class:`btc.BTCheckError` (with ``.diagnostics``) on bad input.
    """
    module = as_module(source, filename)
    program = check(module, vocabularies, base_path=base_path, tree=tree).raise_for_errors()
    return compile_program(program, inline=inline)


def as_module(source: str | ast.Module | ast.Node, filename: str | None = None) -> ast.Module:
    """``source`` as a Module: parse text, wrap a bare node or tree definition."""
    if isinstance(source, str):
        from btc.parser import parse

        return parse(source, filename=filename or "<string>")
    if isinstance(source, ast.Module):
        return source
    if isinstance(source, ast.TreeDef):
        return ast.Module((), (source,), filename=filename)
    if isinstance(source, ast.Node):
        return ast.Module((), (ast.TreeDef("main", source),), filename=filename)
    raise TypeError("compile() takes .bt text, a btc.ast.Module or a btc.ast node")
