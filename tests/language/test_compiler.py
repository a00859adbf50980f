"""The compiled tree agrees with the reference interpreter, tick by tick and call by call."""

from __future__ import annotations

import random
import shutil

import pytest
from hypothesis import given
from hypothesis import strategies as st
from treegen import KEYS, Ctx, contexts, nodes, vocab

import btc
from btc import ast, compiler
from btc.compiler import MAX_LEVEL, compile
from btc.interpreter import Interpreter
from btc.status import FAILURE, RUNNING, SUCCESS

L = ast.Leaf


def run_both(node, ticks):
    tree = compile(node, [vocab])
    oracle = Interpreter(node, [vocab])
    for i, key in enumerate(KEYS):
        tree.blackboard[key] = oracle.blackboard[key] = i
    for ctx in ticks:
        twin = Ctx(ctx.conditions, ctx.actions)
        assert tree.tick(ctx) is oracle.tick(twin)
        assert ctx.log == twin.log
    return tree, oracle


@given(nodes(), st.integers(0, 2**32 - 1))
def test_compiled_tree_agrees_with_interpreter(node, seed):
    run_both(node, contexts(seed, 12))


@given(nodes(), st.integers(0, 2**32 - 1), st.integers(1, 11))
def test_reset_forgets_memory_like_a_fresh_tree(node, seed, cut):
    ticks = contexts(seed, 12)
    tree = compile(node, [vocab])
    for i, key in enumerate(KEYS):
        tree.blackboard[key] = i
    for ctx in ticks[:cut]:
        tree.tick(ctx)
    tree.reset()
    fresh = compile(node, [vocab])
    fresh.blackboard.data.update(tree.blackboard.data)  # reset() leaves the blackboard alone
    for ctx in ticks[cut:]:
        a, b = Ctx(ctx.conditions, ctx.actions), Ctx(ctx.conditions, ctx.actions)
        assert tree.tick(a) is fresh.tick(b)
        assert a.log == b.log


#: The classes a tree's body is made of (TreeDef, Import and Module are not in bodies).
BODY_CLASSES = [ast.Leaf, ast.Decorator, ast.Sequence, ast.Fallback, ast.Parallel]


def test_body_classes_are_every_concrete_node_class_of_a_body():
    def subclasses(cls):
        for sub in cls.__subclasses__():
            yield sub
            yield from subclasses(sub)

    found = {c for c in subclasses(ast.Node) if c.__module__ == "btc.ast"}
    assert found - {ast.Control, ast.TreeDef, ast.Import, ast.Module} == set(BODY_CLASSES)


@pytest.mark.parametrize(
    "generator, prefixes",
    [
        (compiler._Generator, ["gen_", "bool_", "prepare_"]),
        (compiler._TracedGenerator, ["function_", "tick_", "body_"]),
    ],
)
def test_every_generator_family_has_a_method_for_every_body_class(generator, prefixes):
    for prefix in prefixes:
        table = ast.method_table(generator, prefix)
        # A traced leaf is ticked inline (tick_Leaf) or as a function of its own
        # (function_Leaf), never the body of a node's function.
        classes = BODY_CLASSES[1:] if prefix == "body_" else BODY_CLASSES
        for cls in classes:
            assert table[cls] is not compiler._unknown, (prefix, cls.__name__)


def test_a_node_no_family_knows_is_refused():
    program = btc.check(btc.parse("tree main: c(0)\n"), [vocab]).raise_for_errors()
    gen = compiler._Generator(program)
    with pytest.raises(TypeError, match="cannot compile TreeDef"):
        gen.gen(program.root, compiler.RETURN)


def test_a_context_derives_its_children_s_and_stays_as_it_was():
    ret = compiler.RETURN
    deeper = ret.deeper()
    assert (deeper.cs, deeper.cf, deeper.cr, deeper.level) == (ret.cs, ret.cf, ret.cr, 2)
    negated = deeper.negated()
    assert (negated.cs, negated.cf, negated.level) == (ret.cf, ret.cs, 2)
    spliced = deeper.but(compiler.EMPTY, ret.cf, ret.cr)
    assert (spliced.cs, spliced.level) == (compiler.EMPTY, 2) and not spliced.returns()
    assert ret.returns() and not ret.assigns() and ret.assigning().assigns()
    assert (ret.cs, ret.cf, ret.cr, ret.level) == (
        compiler.RET[SUCCESS],
        compiler.RET[FAILURE],
        compiler.RET[RUNNING],
        1,
    )


def test_sequence_returns_first_failure_and_skips_the_rest():
    tree = compile(ast.Sequence([L("a", (0,)), L("a", (1,)), L("a", (2,))]), [vocab])
    ctx = Ctx([], [SUCCESS, FAILURE, SUCCESS, SUCCESS])
    assert tree.tick(ctx) is FAILURE
    assert ctx.log == [("a", 0), ("a", 1)]


def test_fallback_returns_first_running_and_skips_the_rest():
    tree = compile(ast.Fallback([L("a", (0,)), L("a", (1,)), L("a", (2,))]), [vocab])
    ctx = Ctx([], [FAILURE, RUNNING, SUCCESS, SUCCESS])
    assert tree.tick(ctx) is RUNNING
    assert ctx.log == [("a", 0), ("a", 1)]


def test_reactive_sequence_restarts_from_the_first_child_every_tick():
    tree = compile(ast.Sequence([L("a", (0,)), L("a", (1,))]), [vocab])
    tree.tick(Ctx([], [SUCCESS, RUNNING, 0, 0]))
    ctx = Ctx([], [SUCCESS, SUCCESS, 0, 0])
    assert tree.tick(ctx) is SUCCESS
    assert ctx.log == [("a", 0), ("a", 1)]


def test_memory_sequence_resumes_at_the_running_child():
    tree = compile(ast.Sequence([L("a", (0,)), L("a", (1,))], memory=True), [vocab])
    tree.tick(Ctx([], [SUCCESS, RUNNING, 0, 0]))
    ctx = Ctx([], [FAILURE, SUCCESS, 0, 0])
    assert tree.tick(ctx) is SUCCESS
    assert ctx.log == [("a", 1)]


def test_memory_node_preempted_by_a_higher_priority_branch_starts_afresh():
    memory = ast.Sequence([L("a", (0,)), L("a", (1,))], memory=True)
    tree = compile(ast.Fallback([L("c", (0,)), memory]), [vocab])
    tree.tick(Ctx([False], [SUCCESS, RUNNING, 0, 0]))  # memory sequence waits at a(1)
    tree.tick(Ctx([True], [0, 0, 0, 0]))  # c(0) takes over: the sequence is halted
    ctx = Ctx([False], [SUCCESS, SUCCESS, 0, 0])
    tree.tick(ctx)
    assert ctx.log == [("c", 0), ("a", 0), ("a", 1)]


def test_parallel_succeeds_at_threshold_and_fails_beyond_n_minus_m():
    node = ast.Parallel(2, [L("a", (0,)), L("a", (1,)), L("a", (2,))])
    tree = compile(node, [vocab])
    assert tree.tick(Ctx([], [SUCCESS, SUCCESS, FAILURE, 0])) is SUCCESS
    assert tree.tick(Ctx([], [FAILURE, FAILURE, SUCCESS, 0])) is FAILURE
    assert tree.tick(Ctx([], [SUCCESS, RUNNING, FAILURE, 0])) is RUNNING


def test_repeat_counts_successes_one_tick_each():
    tree = compile(ast.Decorator("repeat", (3,), L("a", (0,))), [vocab])
    statuses = [tree.tick(Ctx([], [SUCCESS, 0, 0, 0])) for _ in range(4)]
    assert statuses == [RUNNING, RUNNING, SUCCESS, RUNNING]


def test_retry_gives_up_after_n_failures():
    tree = compile(ast.Decorator("retry", (2,), L("a", (0,))), [vocab])
    statuses = [tree.tick(Ctx([], [FAILURE, 0, 0, 0])) for _ in range(3)]
    assert statuses == [RUNNING, FAILURE, RUNNING]


def test_conditions_become_a_boolean_expression():
    node = ast.Fallback([ast.Sequence([L("c", (0,)), L("c", (1,))]), L("c", (2,))])
    tree = compile(node, [vocab])
    assert "and" in tree.source and "or" in tree.source
    assert "_n" not in tree.source.split("def _tick")[1]  # one function, no helpers


def test_action_returning_a_non_status_is_a_runtime_error():
    v = btc.Vocabulary("bad")

    @v.action
    def oops(ctx) -> btc.Status:
        return True

    tree = compile(L("oops"), [v])
    with pytest.raises(btc.BTRuntimeError, match="oops"):
        tree.tick(None)


def test_copies_keep_separate_memory():
    node = ast.Sequence([L("a", (0,)), L("a", (1,))], memory=True)
    one = compile(node, [vocab])
    two = one.copy()
    one.tick(Ctx([], [SUCCESS, RUNNING, 0, 0]))
    ctx = Ctx([], [SUCCESS, SUCCESS, 0, 0])
    two.tick(ctx)
    assert ctx.log == [("a", 0), ("a", 1)]


def test_tree_references_tick_the_referenced_tree():
    module = ast.Module(
        (),
        (
            ast.TreeDef("main", ast.Fallback([L("helper"), L("a", (1,))])),
            ast.TreeDef("helper", ast.Sequence([L("c", (0,)), L("a", (0,))])),
        ),
    )
    run_both(module, contexts(7, 30))


def test_stateful_referenced_tree_has_state_per_reference():
    helper = ast.Sequence([L("a", (0,)), L("a", (1,))], memory=True)
    module = ast.Module(
        (),
        (
            ast.TreeDef("main", ast.Parallel(2, [L("helper"), L("helper")])),
            ast.TreeDef("helper", helper),
        ),
    )
    run_both(module, contexts(11, 40))


def chain(depth: int, kinds=(ast.Sequence, ast.Fallback), deep_first=False) -> ast.Node:
    node: ast.Node = L("a", (0,))
    for i in range(depth):
        pair = [node, L("a", (1,))] if deep_first else [L("a", (1,)), node]
        node = kinds[i % len(kinds)](pair)
    return node


def test_ten_thousand_levels_deep_compile_and_tick():
    run_both(chain(10_000), contexts(3, 3))
    run_both(chain(10_000, deep_first=True), contexts(4, 3))


def test_ten_thousand_nested_decorators_compile_and_tick():
    node: ast.Node = L("c", (0,))
    for _ in range(10_000):
        node = ast.Decorator("not", (), node)
    tree = compile(node, [vocab])
    assert tree.tick(Ctx([True], [])) is SUCCESS


def test_hundred_thousand_wide_fallback_compiles_and_ticks():
    children = [L("c", (i % 3,)) for i in range(100_000)] + [L("a", (0,))]
    tree = compile(ast.Fallback(children), [vocab])
    ctx = Ctx([False, False, False], [RUNNING])
    assert tree.tick(ctx) is RUNNING
    assert len(ctx.log) == 100_001


@given(nodes(), st.integers(0, 2**32 - 1))
def test_wide_loops_agree_with_interpreter_on_small_trees(node, seed):
    # Every sequence and fallback as if it were wide: runs of plain actions become loops.
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(compiler, "WIDE_CHILDREN", 0)
        mp.setattr(compiler, "WIDE_RUN", 1)
        run_both(node, contexts(seed, 12))


def wide_children(n: int, seed: int) -> list[ast.Node]:
    """``n`` children, mostly plain actions, with a condition, a stateful action and a
    sequence among them every few hundred (so loops alternate with unrolled code)."""
    rng = random.Random(seed)
    children: list[ast.Node] = []
    for i in range(n):
        roll = rng.random()
        if roll < 0.002:
            children.append(L("w", (i % 4,)))
        elif roll < 0.004:
            children.append(L("c", (i % 4,)))
        elif roll < 0.005:
            children.append(ast.Sequence([L("a", (0,)), L("w", (1,))]))
        else:
            children.append(L("a", (i % 4,)))
    return children


@pytest.mark.parametrize("kind", [ast.Fallback, pytest.param(ast.Sequence, marks=pytest.mark.slow)])
def test_hundred_thousand_wide_node_ticks_like_the_interpreter(kind):
    node = kind(wide_children(100_000, 13))
    tree, _ = run_both(node, contexts(5, 6))
    assert tree.source.count("\n") < 20_000  # loops, not 300,000 unrolled lines
    # outcomes that let the tick reach the end, so every child is ticked
    go = FAILURE if kind is ast.Fallback else SUCCESS
    run_both(
        node, [Ctx([go is SUCCESS] * 4, [go] * 4), Ctx([True, False] * 2, [go] * 3 + [RUNNING])]
    )


@pytest.mark.parametrize("trace", [False, True])
@pytest.mark.parametrize("leaf", ["ok", "no"])
def test_wide_loop_names_the_leaf_that_failed(leaf, trace):
    bad = btc.Vocabulary("bad")

    @bad.action
    def ok(ctx) -> btc.Status:
        return FAILURE

    @bad.action
    def odd(ctx, i: int) -> btc.Status:
        if i == 2:
            raise ValueError("two")
        return 7 if i == 1 else FAILURE

    @bad.condition
    def no(ctx) -> bool:
        return False

    @bad.condition
    def weird(ctx, i: int) -> bool:
        if i == 2:
            raise ValueError("two")
        return SUCCESS if i == 1 else False

    body = ", ".join([leaf] * (max(compiler.WIDE_CHILDREN, compiler.MAX_EXPR_LEAVES) + 5))
    odd_one = "odd" if leaf == "ok" else "weird"
    kind = "action" if leaf == "ok" else "condition"
    wrong = "returned 7" if leaf == "ok" else "returned Status.SUCCESS"
    for i, text in [(1, f"{kind} '{odd_one}' {wrong}"), (2, f"'{odd_one}' raised ValueError: two")]:
        tree = compile(f"tree main: fallback({body}, {odd_one}({i}), {leaf})\n", [bad], trace=trace)
        assert "for _f" in tree.source
        with pytest.raises(btc.BTRuntimeError) as info:
            tree.tick(None)
        assert text in info.value.message
        assert info.value.column == len("tree main: fallback(") + len(body) + 3


def test_deep_nesting_is_split_into_functions():
    node = chain(4 * MAX_LEVEL, deep_first=True)  # under DEEP_TICK: generated code
    tree = compile(node, [vocab])
    assert tree.source.count("\ndef ") > 1
    run_both(node, contexts(5, 20))


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz's dot is not installed")
def test_compiled_tree_shows_as_svg_in_jupyter():
    tree = compile(ast.Fallback([L("c", (0,)), L("a", (1,))]), [vocab])
    assert "<svg" in tree._repr_svg_()
