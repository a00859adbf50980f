"""Lifecycle and halting: stateful leaves and decorators, who halts whom, and in which order.

The property tests compare the compiled tree with the reference interpreter on random trees
whose stateful nodes log their whole lifecycle (treegen's ``w`` and ``limit``), including
``halt()`` at a random tick; the unit tests pin down the documented order (docs/semantics.md).
"""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from treegen import KEYS, Ctx, contexts, nodes, vocab

import btc
from btc import ast
from btc.compiler import compile
from btc.interpreter import Interpreter
from btc.status import FAILURE, RUNNING, SUCCESS

L = ast.Leaf
W = [L("w", (i,)) for i in range(4)]


def both(node):
    return prepared(compile(node, [vocab]), Interpreter(node, [vocab]))


def prepared(*trees):
    for tree in trees:
        for i, key in enumerate(KEYS):
            tree.blackboard[key] = i
    return trees


def tick_both(trees, conditions, actions):
    logs = []
    statuses = []
    for tree in trees:
        ctx = Ctx(conditions, actions)
        statuses.append(tree.tick(ctx))
        logs.append(ctx.log)
    assert statuses[0] is statuses[1]
    assert logs[0] == logs[1]
    assert trees[0].blackboard.data == trees[1].blackboard.data
    return statuses[0], logs[0]


def halt_both(trees):
    logs = []
    for tree in trees:
        ctx = Ctx([], [])
        tree.halt(ctx)
        logs.append(ctx.log)
    assert logs[0] == logs[1]
    return logs[0]


@settings(max_examples=150)
@given(nodes(), st.integers(0, 2**32 - 1), st.integers(0, 12))
def test_compiled_and_interpreted_trees_agree_on_every_tick_and_halt(node, seed, cut):
    trees = both(node)
    ticks = contexts(seed, 16)
    for i, ctx in enumerate(ticks):
        if i == cut:
            halt_both(trees)
        tick_both(trees, ctx.conditions, ctx.actions)
    halt_both(trees)
    assert halt_both(trees) == []  # nothing is RUNNING after a halt


@settings(max_examples=60)
@given(st.lists(nodes(max_leaves=6), min_size=2, max_size=3), st.integers(0, 2**32 - 1))
def test_agreement_when_trees_reference_trees(bodies, seed):
    names = [f"t{i}" for i in range(len(bodies))]
    # Each tree but the last references the next one twice: two instances of one tree.
    trees = [
        ast.TreeDef(
            n, ast.Fallback([b, L(names[i + 1]), L(names[i + 1])]) if i + 1 < len(names) else b
        )
        for i, (n, b) in enumerate(zip(names, bodies, strict=True))
    ]
    module = ast.Module((), trees)
    pair = prepared(compile(module, [vocab]), Interpreter(module, [vocab]))
    for ctx in contexts(seed, 10):
        tick_both(pair, ctx.conditions, ctx.actions)
    halt_both(pair)


def test_reactive_fallback_halts_the_running_branch_when_a_higher_priority_one_takes_over():
    trees = both(ast.Fallback([L("c", (0,)), W[0]]))
    assert tick_both(trees, [False], [RUNNING])[1] == [("c", 0), ("w-start", 0), ("w", 0, 1)]
    # c(0) succeeds: it is ticked first, then w(0) is halted, then the fallback returns
    status, log = tick_both(trees, [True], [RUNNING])
    assert status is SUCCESS
    assert log == [("c", 0), ("w-halt", 1)]
    # the next run of w(0) starts afresh (its own state, not the leftover of the last run)
    assert tick_both(trees, [False], [RUNNING])[1] == [("c", 0), ("w-start", 0), ("w", 0, 1)]


def test_reactive_sequence_halts_the_running_child_when_an_earlier_child_fails():
    trees = both(ast.Sequence([L("c", (0,)), W[0]]))
    tick_both(trees, [True], [RUNNING])
    status, log = tick_both(trees, [False], [RUNNING])
    assert status is FAILURE and log == [("c", 0), ("w-halt", 1)]


def test_reactive_sequence_halts_a_later_child_when_an_earlier_one_runs():
    trees = both(ast.Sequence([W[0], W[1]]))
    tick_both(trees, [], [SUCCESS, RUNNING])
    status, log = tick_both(trees, [], [RUNNING, RUNNING])
    assert status is RUNNING
    assert log == [("w-start", 0), ("w", 0, 1), ("w-halt", 1)]


def test_a_running_child_that_is_ticked_again_is_not_halted():
    trees = both(ast.Fallback([L("c", (0,)), W[0]]))
    tick_both(trees, [False], [RUNNING])
    status, log = tick_both(trees, [False], [SUCCESS])
    assert status is SUCCESS and log == [("c", 0), ("w", 0, 2)]


def test_memory_sequence_resumes_and_is_halted_as_a_whole():
    memory = ast.Sequence([W[0], W[1]], memory=True)
    trees = both(ast.Fallback([L("c", (0,)), memory]))
    tick_both(trees, [False], [SUCCESS, RUNNING])
    assert tick_both(trees, [False], [FAILURE, RUNNING])[1] == [("c", 0), ("w", 1, 2)]
    assert tick_both(trees, [True], [0, 0])[1] == [("c", 0), ("w-halt", 2)]
    # halted: it starts again at its first child
    assert tick_both(trees, [False], [RUNNING, 0])[1] == [("c", 0), ("w-start", 0), ("w", 0, 1)]


def test_parallel_halts_the_children_still_running_when_it_completes():
    trees = both(ast.Parallel(1, [W[0], W[1], W[2]]))
    status, log = tick_both(trees, [], [RUNNING, SUCCESS, RUNNING])
    assert status is SUCCESS
    assert log[-2:] == [("w-halt", 1), ("w-halt", 1)]  # w(0) then w(2), left to right


def test_parallel_keeps_running_children_while_it_runs():
    trees = both(ast.Parallel(2, [W[0], W[1]]))
    status, log = tick_both(trees, [], [RUNNING, SUCCESS])
    assert status is RUNNING and ("w-halt", 1) not in log


def test_decorator_that_times_out_halts_its_child_and_the_child_restarts():
    inner = ast.Sequence([W[0], W[1]], memory=True)
    trees = both(ast.Decorator("limit", (2,), inner))
    tick_both(trees, [], [SUCCESS, RUNNING])
    tick_both(trees, [], [SUCCESS, RUNNING])
    status, log = tick_both(trees, [], [SUCCESS, RUNNING])
    assert status is FAILURE
    assert log == [("limit-out", 2), ("w-halt", 2)]
    # the sequence* starts at its first child again, not mid-way
    assert tick_both(trees, [], [RUNNING, 0])[1] == [
        ("limit-start", 2),
        ("w-start", 0),
        ("w", 0, 1),
    ]


def test_halt_order_is_children_first_left_to_right():
    limit = ast.Decorator("limit", (5,), ast.Parallel(2, [W[0], W[1]]))
    trees = both(ast.Sequence([limit]))
    tick_both(trees, [], [RUNNING, RUNNING])
    assert halt_both(trees) == [("w-halt", 1), ("w-halt", 1), ("limit-halt", 1)]


def test_tree_halt_halts_nothing_when_nothing_runs():
    trees = both(ast.Sequence([W[0]]))
    tick_both(trees, [], [SUCCESS])
    assert halt_both(trees) == []


def test_two_instances_of_one_stateful_action_have_their_own_state():
    trees = both(ast.Parallel(2, [W[0], W[0]]))
    tick_both(trees, [], [RUNNING])
    assert tick_both(trees, [], [RUNNING])[1] == [("w", 0, 2), ("w", 0, 2)]


def test_tree_copies_and_references_are_independent_instances():
    module = btc.parse("tree main: parallel(2, sub, sub)\ntree sub: w(0)\n")
    tree = compile(module, [vocab])
    other = tree.copy()
    ctx = Ctx([], [RUNNING])
    tree.tick(ctx)
    tree.tick(ctx)
    fresh = Ctx([], [RUNNING])
    other.tick(fresh)
    assert fresh.log == [("w-start", 0), ("w", 0, 1)] * 2


def test_reset_forgets_state_without_calling_hooks():
    trees = both(ast.Sequence([W[0]]))
    tick_both(trees, [], [RUNNING])
    for tree in trees:
        tree.reset()
    assert halt_both(trees) == []
    assert tick_both(trees, [], [RUNNING])[1] == [("w-start", 0), ("w", 0, 1)]


def test_function_decorator_keeps_its_state_until_it_is_halted():
    # gate(2) fails on odd ticks; when its parent skips it, it keeps its count (it was not
    # RUNNING, so nothing halts it)
    trees = both(ast.Fallback([L("c", (0,)), ast.Decorator("gate", (2,), L("a", (0,)))]))
    assert tick_both(trees, [False], [SUCCESS])[0] is FAILURE  # n = 1
    tick_both(trees, [True], [SUCCESS])  # skipped
    assert tick_both(trees, [False], [SUCCESS])[0] is SUCCESS  # n = 2


def test_stateful_condition_is_refused():
    v = btc.Vocabulary("bad_lifecycle")
    with pytest.raises(TypeError, match="condition"):

        @v.condition
        class near:
            def tick(self, ctx) -> bool:
                return True


def test_stateful_action_parameters_come_from_tick():
    v = btc.Vocabulary("params_lifecycle")

    @v.action
    class move_to(btc.StatefulAction):
        def tick(self, ctx, place: str, speed: float = 1.0) -> btc.Status:
            return btc.SUCCESS

    assert v["move_to"].signature() == "move_to(place: str, speed: float = 1.0)"
    assert v["move_to"].stateful


# -- tracing -------------------------------------------------------------------------------------


def tick_all(trees, conditions, actions):
    results = []
    for tree in trees:
        ctx = Ctx(conditions, actions)
        results.append((tree.tick(ctx), ctx.log))
    assert all(r[0] is results[0][0] and r[1] == results[0][1] for r in results)
    assert all(t.blackboard.data == trees[0].blackboard.data for t in trees)


def records_with_a_halt(trees: list, seed: int, cut: int) -> list[list]:
    """Tick the fast, traced and interpreted ``trees`` 14 times on the same contexts, halting
    all three before tick ``cut`` (their halt logs must agree), and return the records of the
    traced tree and of the interpreter."""
    records: list[list] = [[], []]
    trees[1].observe(records[0].append)
    trees[2].observe(records[1].append)
    for i, ctx in enumerate(contexts(seed, 14)):
        if i == cut:
            logs = []
            for tree in trees:
                halt_ctx = Ctx([], [])
                tree.halt(halt_ctx)
                logs.append(halt_ctx.log)
            assert logs[0] == logs[1] == logs[2]
        tick_all(trees, ctx.conditions, ctx.actions)
    return records


@settings(max_examples=100)
@given(nodes(), st.integers(0, 2**32 - 1), st.integers(0, 12))
def test_traced_compiled_tree_records_what_the_interpreter_records(node, seed, cut):
    trees = prepared(
        compile(node, [vocab]), compile(node, [vocab], trace=True), Interpreter(node, [vocab])
    )
    records = records_with_a_halt(trees, seed, cut)
    assert records[0] == records[1]
    assert [r.tick for r in records[0] if r.status is not None] == list(range(1, 15))
    assert trees[1].last_statuses == trees[2].last_statuses


@settings(max_examples=60)
@given(nodes(), st.integers(0, 2**32 - 1))
def test_traced_wide_loops_record_what_the_interpreter_records(node, seed):
    # Every sequence and fallback as if it were wide: runs of plain leaves become loops.
    from btc import compiler

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(compiler, "WIDE_CHILDREN", 0)
        mp.setattr(compiler, "WIDE_RUN", 1)
        trees = prepared(compile(node, [vocab], trace=True), Interpreter(node, [vocab]))
    records: list[list] = [[], []]
    trees[0].observe(records[0].append)
    trees[1].observe(records[1].append)
    for ctx in contexts(seed, 10):
        tick_all(trees, ctx.conditions, ctx.actions)
    assert records[0] == records[1]


def test_a_wide_traced_node_is_a_loop():
    node = ast.Fallback([L("a", (i % 4,)) for i in range(5_000)] + [L("c", (0,))] * 3_000)
    trees = prepared(compile(node, [vocab], trace=True), Interpreter(node, [vocab], record=True))
    assert trees[0].source.count("\n") < 100 and "for _f" in trees[0].source
    tick_all(trees, [False] * 4, [FAILURE] * 4)
    assert trees[0].last_statuses == trees[1].last_statuses
    assert len(trees[0].last_statuses) == 8_001


def shared_module(body, sub, leafy, control):
    """``main`` uses ``sub`` twice and ``sub`` uses ``leafy`` twice: shared references."""
    make = ast.Sequence if control == "sequence" else ast.Fallback
    return ast.Module(
        (),
        (
            ast.TreeDef("main", make([body, L("sub"), L("c", (1,)), L("sub")])),
            ast.TreeDef("sub", make([L("leafy"), sub, L("leafy")], memory=control == "fallback")),
            ast.TreeDef("leafy", leafy),
        ),
    )


@settings(max_examples=60)
@given(
    nodes(),
    nodes(),
    nodes(memory=False, stateful=False, max_leaves=6),
    st.sampled_from(["sequence", "fallback"]),
    st.integers(0, 2**32 - 1),
    st.integers(0, 12),
)
def test_shared_references_record_and_tick_as_the_interpreter_does(
    body, sub, leafy, control, seed, cut
):
    # leafy has no state: compiled once and called from its four uses, recording under its
    # own name; sub may have state (an instance per use).
    module = shared_module(body, sub, leafy, control)
    trees = prepared(
        compile(module, [vocab]), compile(module, [vocab], trace=True), Interpreter(module, [vocab])
    )
    records = records_with_a_halt(trees, seed, cut)
    assert records[0] == records[1]


@settings(max_examples=80)
@given(
    nodes(),
    nodes(),
    nodes(memory=False, stateful=False, max_leaves=6),
    st.sampled_from(["sequence", "fallback"]),
    st.integers(0, 2**32 - 1),
    st.integers(0, 3),
)
def test_ids_past_max_address_are_the_same_in_traced_code_interpreter_and_status_text(
    body, sub, leafy, control, seed, max_address
):
    # Deep ids (numbered, btc.names) on small trees: MAX_ADDRESS lowered to 0..3 levels.
    from btc import names
    from btc.trace import status_text

    module = shared_module(body, sub, leafy, control)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(names, "MAX_ADDRESS", max_address)
        trees = prepared(compile(module, [vocab], trace=True), Interpreter(module, [vocab]))
        records: list[list] = [[], []]
        trees[0].observe(records[0].append)
        trees[1].observe(records[1].append)
        for ctx in contexts(seed, 8):
            tick_all(trees, ctx.conditions, ctx.actions)
        assert records[0] == records[1]
        # status_text finds every recorded node by the same ids: as many marks as statuses
        text = status_text(trees[1])
        marked = sum(
            line.endswith(("✓", "✕", "*")) or "(halted)" in line for line in text.splitlines()
        )
        assert marked >= len(set(records[1][-1].statuses))


def test_a_shared_tree_without_state_is_one_function_in_traced_code():
    module = shared_module(
        L("c", (0,)), L("a", (0,)), ast.Sequence([L("c", (2,)), L("a", (3,))]), "sequence"
    )
    source = compile(module, [vocab], trace=True).source
    assert source.count("_rec['leafy:0'] = s") == 1  # sub has no state either: shared too
    tree = compile(module, [vocab], trace=True)
    tree.tick(Ctx([True, True, True, True], [SUCCESS] * 4))
    assert {"leafy:", "leafy:0", "leafy:1", "sub:0", "main:1"} <= set(tree.last_statuses)


def test_records_name_every_node_ticked_and_every_halt():
    node = ast.Fallback([L("c", (0,)), ast.Sequence([L("a", (1,)), W[0]], memory=True)])
    tree = compile(node, [vocab], trace=True)
    seen = []
    tree.observe(seen.append)
    tree.tick(Ctx([False], [RUNNING, SUCCESS]))
    tree.tick(Ctx([True], [RUNNING, SUCCESS]))
    first, second = seen
    assert first.statuses == {
        "main:0": FAILURE,
        "main:1.0": SUCCESS,
        "main:1.1": RUNNING,
        "main:1": RUNNING,
        "main:": RUNNING,
    }
    assert second.halted == ["main:1.1"] and second.status is SUCCESS


def test_observe_needs_a_traced_tree():
    with pytest.raises(ValueError, match="trace=True"):
        compile(W[0], [vocab]).observe(print)


def test_status_text_shows_statuses_like_py_trees_unicode_tree():
    from btc.trace import status_text

    module = btc.parse("tree main: fallback(c(0), sub)\ntree sub: sequence*(a(1), w(0))\n")
    tree = Interpreter(module, [vocab], record=True)
    tree.tick(Ctx([False], [RUNNING, SUCCESS]))
    assert status_text(tree) == (
        "tree main\n"
        "└─ fallback  *\n"
        "   ├─ c(0)  ✕\n"
        "   └─ sub  *\n"
        "      └─ sequence*  *\n"
        "         ├─ a(1)  ✓\n"
        "         └─ w(0)  *\n"
    )
    tree.tick(Ctx([True], [RUNNING, SUCCESS]))
    assert "w(0)  - (halted)" in status_text(tree)


def test_recorder_writes_a_replay_that_render_highlights(tmp_path, capsys):
    from btc.cli import main
    from btc.trace import Recorder, read_replay

    source = tmp_path / "t.bt"
    source.write_text("import scripted\ntree main: fallback(c(0), w(1))\n")
    btc.register(vocab)
    tree = btc.compile(btc.parse(source.read_text(), filename=str(source)), trace=True)
    replay = tmp_path / "run.jsonl"
    with Recorder(replay) as recorder:
        tree.observe(recorder)
        tree.tick(Ctx([False], [0, RUNNING]))
        assert not replay.exists()  # written atomically, at the end
        tree.tick(Ctx([True], [0, RUNNING]))
    records = read_replay(replay.read_text())
    assert [r["tick"] for r in records] == [1, 2]
    assert records[1]["halted"] == ["main:1"] and records[1]["nodes"]["main:0"] == "success"
    out = tmp_path / "t.dot"
    args = ["render", str(source), "-o", str(out), "--highlight", str(replay), "--tick", "1"]
    assert main(args) == 0
    assert "#" in out.read_text()  # coloured


def test_a_replay_file_of_one_tick_is_read_as_one_record():
    from btc.trace import read_replay

    line = '{"tick": 1, "status": "success", "nodes": {"main:": "success"}, "halted": []}\n'
    assert read_replay(line) == [
        {"tick": 1, "status": "success", "nodes": {"main:": "success"}, "halted": []}
    ]


def test_a_bad_replay_line_names_its_line(tmp_path):
    from btc.trace import read_replay

    with pytest.raises(btc.BTError) as info:
        read_replay('{"tick": 1, "nodes": {}}\n{oops\n', filename="run.jsonl")
    assert info.value.line == 2


def test_traced_code_of_a_deep_tree_holds_each_long_id_once(monkeypatch):
    # Address ids grow with depth ("main:0.0.0…", up to names.MAX_ADDRESS levels): written at
    # every use they made the source quadratic.  140 levels: deep enough for long ids (and
    # numbered ones past MAX_ADDRESS), shallow enough for generated code (DEEP_TICK).
    import btc.compiler

    node = L("a", (0,))
    for _ in range(140):
        node = ast.Sequence([node], memory=True)
    source = compile(node, [vocab], trace=True).source
    assert source is not None
    assert max(map(len, source.splitlines())) < 120  # no line carries a long id
    monkeypatch.setattr(btc.compiler, "LONG_ID", 10**9)  # every id written where it is used
    unnamed = compile(node, [vocab], trace=True).source
    assert max(map(len, unnamed.splitlines())) > 200
    assert len(source) < 0.75 * len(unnamed)
    monkeypatch.undo()
    trees = prepared(compile(node, [vocab], trace=True), Interpreter(node, [vocab], record=True))
    tick_all(trees, [True] * 4, [RUNNING] * 4)
    tick_all(trees, [True] * 4, [SUCCESS] * 4)
    assert trees[0].last_statuses == trees[1].last_statuses
