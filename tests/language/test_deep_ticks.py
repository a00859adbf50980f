"""Ticks and halts without recursion proportional to depth (issue 13).

Trees 10,000 levels deep (nested ``sequence*``, nested ``repeat``, a chain of tree references)
tick and halt from a thread with a 256 KiB stack and Python's default recursion limit of 1,000,
with btc.recursion's big-stack helper disabled: any recursion per level would overflow.  The
statuses, logs and halt ids expected are what the recursive code gave before (checked with
main's code on a big stack when these tests were written).  A compiled tree more than
``compiler.DEEP_TICK`` levels deep (references expanded) ticks on the interpreter's
explicit-stack evaluator; the property test at the end lowers the threshold to 0, so that every
random tree crosses it, and compares them with generated code, tick by tick, halt by halt,
record by record.
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from smallstack import on_small_stack
from treegen import KEYS, Ctx, contexts, nodes, vocab

import btc
from btc import ast, compiler, interpreter, names
from btc.interpreter import Interpreter
from btc.status import FAILURE, RUNNING, SUCCESS

L = ast.Leaf
DEEP = 10_000


@pytest.fixture(autouse=True)
def no_big_stack(monkeypatch):
    """Ticking must not escape to btc.recursion's big-stack thread."""

    def refuse(*args, **kwargs):
        raise AssertionError("deep_call used while ticking")

    monkeypatch.setattr(interpreter, "deep_call", refuse)


def nested(depth: int, wrap) -> ast.Node:
    node: ast.Node = L("w", (0,))
    for _ in range(depth):
        node = wrap(node)
    return node


def chain(depth: int, body: ast.Node) -> ast.Module:
    trees = [ast.TreeDef(f"t{i}", L(f"t{i + 1}")) for i in range(depth)]
    return ast.Module((), (*trees, ast.TreeDef(f"t{depth}", body)))


def script(tree, steps, conditions=(False,)):
    """Tick (with a list of the actions' outcomes) or halt ("halt") in turn; each step's
    status (None for a halt) and log."""
    out = []
    for step in steps:
        if step == "halt":
            ctx = Ctx([], [])
            tree.halt(ctx)
            out.append((None, ctx.log))
        else:
            ctx = Ctx(list(conditions), step)
            out.append((tree.tick(ctx), ctx.log))
    return out


def both(source):
    """The interpreter and the compiled tree of ``source`` (the evaluator, or generated code
    when that does not nest deep)."""
    return Interpreter(source, [vocab]), btc.compile(source, [vocab])


RUN, OK, KO = [RUNNING], [SUCCESS], [FAILURE]  # the outcome of a(0) and w(0)


def test_ten_thousand_nested_memory_sequences_tick_and_halt_on_a_small_stack():
    node = nested(DEEP, lambda n: ast.Sequence([n, L("a", (0,))], memory=True))
    for tree in both(node):
        steps = on_small_stack(lambda t=tree: script(t, [RUN, RUN, "halt", OK, "halt"]))
        assert steps[0] == (RUNNING, [("w-start", 0), ("w", 0, 1)])
        assert steps[1] == (RUNNING, [("w", 0, 2)])
        assert steps[2] == (None, [("w-halt", 2)])
        # after the halt every sequence* starts afresh: w runs again, then the 10,000 a(0)s
        assert steps[3][0] is SUCCESS
        assert steps[3][1] == [("w-start", 0), ("w", 0, 1)] + [("a", 0)] * DEEP
        assert steps[4] == (None, [])  # nothing is RUNNING after a SUCCESS


def test_halted_ids_of_a_deep_tree_are_its_paths_then_its_numbers():
    node = nested(DEEP, lambda n: ast.Sequence([n], memory=True))
    tree = btc.compile(node, [vocab], trace=True)
    records = []
    tree.observe(records.append)
    on_small_stack(lambda: script(tree, [RUN, "halt"]))
    # the leaf is DEEP levels down, past names.MAX_ADDRESS: its preorder number, DEEP
    assert records[1].halted == [f"main:~{DEEP}"]
    ids = list(records[0].statuses)
    assert len(ids) == DEEP + 1 and set(records[0].statuses.values()) == {RUNNING}
    deepest_path = "main:" + ".".join(["0"] * names.MAX_ADDRESS)
    assert set(ids) == {"main:" + ".".join(["0"] * d) for d in range(names.MAX_ADDRESS + 1)} | {
        f"main:~{d}" for d in range(names.MAX_ADDRESS + 1, DEEP + 1)
    }
    assert max(map(len, ids)) == len(deepest_path)


def test_ten_thousand_nested_repeats_count_and_halt_on_a_small_stack():
    node = nested(DEEP, lambda n: ast.Decorator("repeat", (2,), n))
    for tree in both(node):
        steps = on_small_stack(lambda t=tree: script(t, [RUN, OK, OK, RUN, "halt", OK, KO, OK]))
        assert steps[0] == (RUNNING, [("w-start", 0), ("w", 0, 1)])
        assert steps[1] == (RUNNING, [("w", 0, 2)])  # innermost repeat: 1 of 2
        assert steps[2] == (RUNNING, [("w-start", 0), ("w", 0, 1)])  # 2 of 2, the next: 1
        assert steps[3] == (RUNNING, [("w-start", 0), ("w", 0, 1)])
        assert steps[4] == (None, [("w-halt", 1)])
        assert steps[5] == (RUNNING, [("w-start", 0), ("w", 0, 1)])
        # a FAILURE goes through every repeat (each resets its count) to the root
        assert steps[6] == (FAILURE, [("w-start", 0), ("w", 0, 1)])
        assert steps[7] == (RUNNING, [("w-start", 0), ("w", 0, 1)])


def test_a_chain_of_ten_thousand_references_ticks_and_halts_on_a_small_stack():
    body = ast.Sequence([L("w", (0,)), L("a", (1,))], memory=True)
    module = chain(DEEP, body)
    for tree in both(module):
        steps = on_small_stack(
            lambda t=tree: script(t, [[RUNNING, SUCCESS], "halt", [SUCCESS, SUCCESS]])
        )
        assert steps == [
            (RUNNING, [("w-start", 0), ("w", 0, 1)]),
            (None, [("w-halt", 1)]),
            (SUCCESS, [("w-start", 0), ("w", 0, 1), ("a", 1)]),
        ]
    traced = btc.compile(module, [vocab], trace=True)
    records = []
    traced.observe(records.append)
    on_small_stack(lambda: script(traced, [[RUNNING, SUCCESS], "halt"]))
    # a referenced tree records under its own name
    assert records[1].halted == [f"t{DEEP}:0"]
    assert records[0].statuses[f"t{DEEP}:0"] is RUNNING
    assert records[0].statuses["t0:"] is RUNNING and len(records[0].statuses) == DEEP + 2


def test_what_ticks_on_the_evaluator_is_every_tree_past_the_threshold():
    # Decided from the depth alone, references expanded (issue 13), so that generating and
    # CPython's compile never see a tree more than DEEP_TICK deep.
    limit = compiler.DEEP_TICK

    def alternating(depth):  # stateless over w: two generated functions a level
        node: ast.Node = L("w", (0,))
        for _ in range(depth):
            node = ast.Sequence([L("a", (1,)), ast.Fallback([node, L("a", (0,))])])
        return node

    evaluated = {
        "memory sequences past the limit": nested(limit, lambda n: ast.Sequence([n], True)),
        "repeats past the limit": nested(limit, lambda n: ast.Decorator("repeat", (2,), n)),
        "stateless, calls past the limit": alternating(limit),
        "10,000 references to a plain action": chain(DEEP, L("a", (0,))),
        "not past the limit": nested(limit, lambda n: ast.Decorator("not", (), n)),
        "10,000 nested not": nested(DEEP, lambda n: ast.Decorator("not", (), n)),
        "10,000 references": chain(DEEP, ast.Sequence([L("w", (0,)), L("a", (1,))])),
    }
    generated = {
        "memory sequences at the limit": nested(limit - 1, lambda n: ast.Sequence([n], True)),
        "stateless, calls under the limit": alternating(limit // 2 - 1),
        "not at the limit": nested(limit - 1, lambda n: ast.Decorator("not", (), n)),
        "references at the limit": chain(limit - 2, ast.Sequence([L("w", (0,)), L("a", (1,))])),
    }
    for name, source in evaluated.items():
        tree = btc.compile(source, [vocab])
        assert tree.blueprint.depth > limit, name
        assert tree.source is None and isinstance(tree._evaluator, Interpreter), name
    for name, source in generated.items():
        tree = btc.compile(source, [vocab])
        assert tree.blueprint.depth <= limit, name
        assert tree.source is not None and tree._evaluator is None, name
        steps = [RUN * 2, "halt", OK * 2]
        assert on_small_stack(lambda t=tree, s=steps: script(t, s)) == script(
            Interpreter(source, [vocab]), steps
        ), name


def test_nested_vocabulary_decorators_go_to_a_big_stack_past_the_limit(monkeypatch):
    monkeypatch.undo()  # this one may (and must) use the big stack
    depth = interpreter.NESTED_DECORATORS * 3
    node = nested(depth, lambda n: ast.Decorator("gate", (1,), n))
    calls = []
    real = interpreter.deep_call
    monkeypatch.setattr(interpreter, "deep_call", lambda *a, **k: calls.append(1) or real(*a, **k))
    oracle = btc.compile(node, [vocab])  # generated code: under DEEP_TICK
    assert oracle.source is not None
    tree = Interpreter(node, [vocab])
    for actions in (RUN, OK, RUN, "halt", KO):
        assert script(tree, [actions]) == script(oracle, [actions])
    assert calls  # the 31st nested decorator's child ran on the big stack


# -- random trees past a lowered threshold -------------------------------------------------------


def prepared(*trees):
    for tree in trees:
        for i, key in enumerate(KEYS):
            tree.blackboard[key] = i
    return trees


@settings(max_examples=100)
@given(nodes(), st.integers(0, 2**32 - 1), st.integers(0, 12), st.booleans())
def test_trees_past_the_threshold_tick_as_generated_code_does(node, seed, cut, traced):
    generated = btc.compile(node, [vocab], trace=traced)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(compiler, "DEEP_TICK", 0)  # every tree's code would be too deep
        evaluated = btc.compile(node, [vocab], trace=traced)
    assert evaluated.source is None
    trees = prepared(generated, evaluated)
    records: list[list] = [[], []]
    if traced:
        for tree, into in zip(trees, records, strict=True):
            tree.observe(into.append)
    for i, ctx in enumerate(contexts(seed, 14)):
        if i == cut:
            assert script(trees[0], ["halt"]) == script(trees[1], ["halt"])
        if i == cut + 3:
            for tree in trees:
                tree.reset()
        one, two = (script(t, [ctx.actions], ctx.conditions) for t in trees)
        assert one == two
        assert trees[0].blackboard.data == trees[1].blackboard.data
        assert trees[0].last_statuses == trees[1].last_statuses
    assert records[0] == records[1]
    copies = prepared(*(t.copy() for t in trees))
    assert script(copies[0], [RUN * 4], [True] * 4) == script(copies[1], [RUN * 4], [True] * 4)
