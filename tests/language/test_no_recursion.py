"""No recursion proportional to a tree's depth in any command (issue 13).

A tree 10,000 levels deep (every kind of node on its path) and a chain of 10,000 tree
references go through parse, check, fmt, compile + tick + halt, the interpreter, render, stats
and XML and JSON convert both ways, on a thread with a 256 KiB stack at Python's default
recursion limit, with btc.recursion's big-stack helper refusing any call whose depth is not
bounded by a constant: a recursion per level of the tree would overflow.  What still recurses
is bounded: the compiler's generators on trees at most ``DEEP_TICK`` deep
(``GENERATE_FRAMES`` frames a level, checked here), and vocabulary decorators, whose Python
functions call their children (btc.interpreter.NESTED_DECORATORS).
"""

from __future__ import annotations

import inspect
import sys

import pytest
from smallstack import on_small_stack
from treegen import Ctx, vocab

import btc
from btc import ast, compiler, convert, recursion
from btc.checker import check
from btc.graph import stats
from btc.interpreter import Interpreter
from btc.parser import as_module
from btc.render import to_dot
from btc.status import FAILURE, RUNNING, SUCCESS

DEEP = 10_000
L = ast.Leaf

#: Each level wraps the one below in one of these (``w(0)``'s outcome comes from the context,
#: ``a(1)`` succeeds, ``c(0)`` is false and ``c(1)`` true).
LEVELS = [
    lambda n: ast.Sequence([L("c", (1,)), n], memory=True),
    lambda n: ast.Fallback([L("c", (0,)), n]),
    lambda n: ast.Decorator("not", (), n),
    lambda n: ast.Decorator("repeat", (2,), n),
    lambda n: ast.Parallel(1, [n]),
    lambda n: ast.Sequence([n, L("a", (1,))]),
    lambda n: ast.Decorator("force_success", (), n),
    lambda n: ast.Fallback([n, L("a", (1,))], memory=True),
    lambda n: ast.Decorator("retry", (2,), n),
]


def deep_tree(levels: int) -> ast.Module:
    node: ast.Node = L("w", (0,))
    for i in range(levels - 1):
        node = LEVELS[i % len(LEVELS)](node)
    return ast.Module((ast.Import("scripted"),), (ast.TreeDef("main", node),))


def reference_chain(length: int) -> ast.Module:
    trees = [ast.TreeDef(f"t{i}", L(f"t{i + 1}")) for i in range(length)]
    last = ast.TreeDef(f"t{length}", ast.Sequence([L("c", (1,)), L("w", (0,))], memory=True))
    return ast.Module((ast.Import("scripted"),), (*trees, last))


@pytest.fixture
def bounded(monkeypatch):
    """btc.recursion.deep_call, wherever btc imported it, refusing unbounded depth (None, or
    more frames than the compiler's generators take on a tree DEEP_TICK deep); the depths
    asked for are kept."""
    real = recursion.deep_call
    limit = compiler.DEEP_TICK * compiler.GENERATE_FRAMES
    asked: list[int] = []

    def deep_call(fn, *args, depth=None, **kwargs):
        if depth is None or depth > limit:
            raise AssertionError(f"deep_call({fn.__qualname__}, depth={depth}): unbounded")
        asked.append(depth)
        return real(fn, *args, depth=depth, **kwargs)

    for name, module in list(sys.modules.items()):
        if name.split(".")[0] == "btc" and getattr(module, "deep_call", None) is real:
            monkeypatch.setattr(module, "deep_call", deep_call)
    return asked


def every_command(module: ast.Module) -> dict[str, object]:
    """What each command makes of ``module``, run where recursion per level would fail."""
    out: dict[str, object] = {}
    text = btc.format(module)
    out["parse"] = parsed = btc.parse(text, filename="deep.bt")
    out["fmt"] = btc.format(parsed) == text
    report = check(parsed, [vocab])
    out["check"] = [d.message for d in report.errors]
    tree = btc.compile(parsed, [vocab])
    out["generated"] = tree.source is not None
    interpreter = Interpreter(parsed, [vocab])
    for name, t in (("compiled", tree), ("interpreted", interpreter)):
        log = []
        for step in (RUNNING, "halt", SUCCESS, RUNNING, FAILURE):
            ctx = Ctx([False, True], [] if step == "halt" else [step, SUCCESS])
            log.append((t.halt(ctx) if step == "halt" else t.tick(ctx), ctx.log))
        out[name] = log
    out["render"] = len(to_dot(parsed))
    out["stats"] = stats(parsed, [vocab])["expanded_depth"]
    for fmt in ("json", "xml"):
        written = convert.dumps(parsed, fmt, [vocab])
        out[fmt] = convert.loads(written, fmt, "deep." + fmt) == parsed
    return out


@pytest.mark.parametrize("make", [deep_tree, reference_chain], ids=["10,000 deep", "chain"])
def test_every_command_takes_10000_levels_on_a_small_stack(bounded, make):
    module = make(DEEP)
    out = on_small_stack(lambda: every_command(module))
    assert bounded == []  # no big stack at all
    assert out["parse"] == module
    assert out["fmt"] and out["json"] and out["xml"]
    assert out["check"] == []
    assert out["generated"] is False  # past DEEP_TICK: the explicit-stack evaluator
    assert out["compiled"] == out["interpreted"]
    first, halted = out["compiled"][:2]
    assert first[0] is RUNNING and halted[1] == [("w-halt", 1)]
    assert out["render"] > DEEP
    # references replaced by their trees: the chain's bodies replace each other
    assert out["stats"] == (DEEP if make is deep_tree else 2)


def test_trees_at_the_threshold_compile_on_a_small_stack_with_bounded_recursion(bounded):
    # DEEP_TICK deep: generated code (the generator on the big stack, a bounded depth asked
    # for), CPython's compile on the calling small stack, ticking there too.
    for make in (deep_tree, reference_chain):
        module = deep_tree(compiler.DEEP_TICK) if make is deep_tree else make(148)
        out = on_small_stack(lambda module=module: every_command(module))
        assert out["generated"] is True
        assert out["compiled"] == out["interpreted"]
        assert out["json"] and out["xml"] and out["fmt"]
    assert bounded and max(bounded) <= compiler.DEEP_TICK * compiler.GENERATE_FRAMES


def frames_needed(fn) -> int:
    """The fewest frames above the current ones with which ``fn()`` runs."""
    base = len(inspect.stack(0))
    old = sys.getrecursionlimit()
    low, high = 1, 20_000
    try:
        while low < high:
            middle = (low + high) // 2
            sys.setrecursionlimit(base + middle)
            try:
                fn()
                high = middle
            except RecursionError:
                low = middle + 1
    finally:
        sys.setrecursionlimit(old)
    return low


@pytest.mark.parametrize("traced", [False, True], ids=["plain", "traced"])
def test_the_generators_take_at_most_generate_frames_a_level(traced):
    """What makes the one deep_call left in btc.compiler bounded (its docstring's figure)."""
    shapes = {f"level kind {i}": [make] for i, make in enumerate(LEVELS)}
    shapes["all kinds"] = LEVELS
    shapes["vocabulary decorators"] = [lambda n: ast.Decorator("gate", (1,), n)]
    for name, makers in shapes.items():
        node: ast.Node = L("w", (0,))
        for i in range(compiler.DEEP_TICK - 1):
            node = makers[i % len(makers)](node)
        program = check(as_module(node), [vocab]).raise_for_errors()
        make = compiler._TracedGenerator if traced else compiler._Generator

        def generate(program=program, make=make):
            return make(program).generate()

        needed = frames_needed(generate)
        assert needed <= compiler.DEEP_TICK * compiler.GENERATE_FRAMES, name


def test_vocabulary_decorators_past_their_limit_are_a_clear_error(monkeypatch):
    # Their Python functions call their children: the one recursion left, with a limit.
    from btc import interpreter

    monkeypatch.setattr(interpreter, "MAX_NESTED_DECORATORS", 40)  # 10,000 costs seconds

    def gates(n: int) -> ast.Node:
        node: ast.Node = L("a", (0,))
        for _ in range(n):
            node = ast.Decorator("gate", (1,), node)
        return node

    assert Interpreter(gates(40), [vocab]).tick(Ctx([], [SUCCESS])) is SUCCESS
    with pytest.raises(btc.BTRuntimeError, match="decorator 'gate' is nested under more than 40"):
        Interpreter(gates(41), [vocab]).tick(Ctx([], [SUCCESS]))
