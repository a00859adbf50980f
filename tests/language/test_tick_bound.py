"""The bound on the work of one tick (issue 21, item 3): the checker computes the most nodes one
tick of the root can visit, references expanded, and refuses a root over
``max(TICK_FACTOR x source nodes, TICK_VISITS)`` (docs/semantics.md, "The cost of a tick")."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from treegen import KEYS, contexts, nodes, vocab

import btc
from btc import ast
from btc.checker import TICK_FACTOR, TICK_VISITS, tick_limit
from btc.cli import main
from btc.status import RUNNING, SUCCESS

MAP = """map_text: |
  ----------
  M--------F
  XXXXXXXXXX
"""


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def sharing(levels: int, opener: str, uses: int) -> str:
    """``tree t_i: OPENER t_{i+1}, ... uses times)`` over ``levels`` lines: uses^levels leaves
    ticked by one tick when every child is ticked."""
    lines = ["import platformer"]
    for i in range(levels):
        kids = ", ".join([f"t{i + 1}"] * uses)
        lines.append(f"tree t{i}: {opener}{kids})")
    return "\n".join(lines + [f"tree t{levels}: right"]) + "\n"


def visits(source: str, vocabularies=None) -> int:
    from btc.stdlib.platformer import vocabulary

    module = btc.parse(source)
    program = btc.check(module, vocabularies or [vocabulary]).raise_for_errors()
    return program.tick_visits


def refusal(capsys, path):
    code, _, err = run(capsys, "check", str(path))
    assert code == 1, err
    assert "internal error" not in err and "Traceback" not in err
    return err


# -- the three hostile forms of the issue are check errors ------------------------------------


def test_thirty_levels_of_shared_parallels_are_refused_by_check(capsys, tmp_path):
    path = tmp_path / "par.bt"
    path.write_text(sharing(30, "parallel(2, ", 3))
    assert len(path.read_bytes()) < 1_200
    err = refusal(capsys, path)
    assert f"{path}:2:1: error: tree 't0' may visit 3.1e14 nodes in one tick" in err, err
    assert f"at most {TICK_VISITS:,}" in err


def test_thirty_levels_of_shared_sequences_are_refused_by_check(capsys, tmp_path):
    path = tmp_path / "seq.bt"
    path.write_text(sharing(30, "sequence(", 2))
    err = refusal(capsys, path)
    assert "tree 't0' may visit 2.1e9 nodes in one tick" in err, err


def diamonds(folder, levels: int) -> None:
    """Files a_i.bt and b_i.bt that both import a_{i+1}.bt and b_{i+1}.bt (a diamond of
    imports at every level), whose trees use both trees of the level below."""
    for i in range(levels):
        for name, control in (("a", "sequence"), ("b", "fallback")):
            (folder / f"{name}{i}.bt").write_text(
                f'import "a{i + 1}.bt"\nimport "b{i + 1}.bt"\n'
                f"tree {name}{i}: {control}(a{i + 1}, b{i + 1})\n"
            )
    for name in "ab":
        (folder / f"{name}{levels}.bt").write_text(
            f"import platformer\ntree {name}{levels}: right\n"
        )


def test_a_diamond_of_imports_thirty_deep_is_refused_by_check(capsys, tmp_path):
    diamonds(tmp_path, 30)
    err = refusal(capsys, tmp_path / "a0.bt")
    assert f"{tmp_path / 'a0.bt'}:3:1: error: tree 'a0' may visit 2.1e9 nodes" in err, err


def test_run_refuses_the_file_before_its_first_tick(capsys, tmp_path):
    path = tmp_path / "seq.bt"
    path.write_text(sharing(30, "sequence(", 2))
    level = tmp_path / "l.yaml"
    level.write_text(MAP)
    code, _, err = run(capsys, "run", str(path), str(level), "--max-ticks", "1")
    assert code == 2 and "nodes in one tick" in err, err


def test_btc_compile_refuses_naming_the_root_tree():
    from btc.stdlib.platformer import vocabulary

    with pytest.raises(btc.BTCheckError) as caught:
        btc.compile(sharing(30, "sequence(", 2), [vocabulary], filename="seq.bt")
    error = caught.value
    assert (error.filename, error.line, error.column) == ("seq.bt", 2, 1)
    assert "tree 't0' may visit 2.1e9 nodes in one tick (at most 50,000" in error.message


def test_a_count_past_two_to_the_62_is_reported_as_more_than_that(capsys, tmp_path):
    path = tmp_path / "huge.bt"
    path.write_text(sharing(200, "sequence(", 2))
    err = refusal(capsys, path)
    assert "may visit more than 4.6e18 nodes in one tick" in err, err


# -- what is counted ---------------------------------------------------------------------------


def test_every_use_of_a_tree_counts_all_of_its_nodes():
    # 3 uses per level over 8 levels, each node of each use: 1 + 3 + ... + 3^8
    assert visits(sharing(8, "fallback(", 3)) == sum(3**i for i in range(9))


def test_a_file_without_sharing_ticks_at_most_its_own_nodes():
    source = (
        "import platformer\ntree main: fallback(sequence(enemy(1, 0), shoot), not jump, right)\n"
    )
    assert visits(source + "\n") == 7


def test_repeat_and_retry_count_their_child_once():
    # repeat(n)/retry(n) tick their child once per tick (docs/semantics.md)
    assert visits("import platformer\ntree main: repeat(5) retry(7) right\n") == 3


def test_repeat_star_and_retry_star_count_their_child_once_more():
    # a child that completes after RUNNING is ticked again in the same tick, from the start
    assert visits("import platformer\ntree main: repeat*(5) right\n") == 1 + 2 * 1


def test_a_second_tick_from_the_start_visits_each_node_once():
    # nothing under a completed child is RUNNING, so the retry* under the repeat* does not tick
    # its child twice on the repeat*'s second tick: 1 + (2 + 3), not 1 + 2 * (1 + 2)
    assert visits("import platformer\ntree main: repeat*(5) retry*(-1) right\n") == 6


def test_nested_repeat_stars_count_quadratically_not_exponentially():
    source = "import platformer\ntree main: " + "repeat*(2) " * 300 + "right\n"
    assert visits(source) == sum(1 + i for i in range(301)) == 45_451


def test_a_vocabulary_decorator_counts_its_child_once():
    assert visits("import platformer\nimport timing\ntree main: timeout(3) right\n") == 2


# -- the limit ---------------------------------------------------------------------------------


def test_a_tick_of_exactly_the_limit_is_accepted_and_one_more_node_is_refused():
    helper = "tree helper: sequence(" + ", ".join(["right"] * 99) + ")\n"  # 100 nodes

    def root(extra: int) -> str:
        kids = ", ".join(["helper"] * 499 + ["right"] * extra)
        return f"import platformer\ntree main: sequence({kids})\n" + helper

    assert tick_limit(100 + 1 + 499 + 99) == TICK_VISITS == 50_000
    assert visits(root(99)) == 1 + 499 * 100 + 99 == TICK_VISITS
    with pytest.raises(btc.BTCheckError, match="may visit 50,001 nodes in one tick"):
        visits(root(100))


def test_the_limit_grows_with_the_source():
    body = "tree big: sequence(" + ", ".join(["right"] * 10_000) + ")\n"  # 10,001 nodes

    def root(uses: int) -> str:
        return "import platformer\ntree main: sequence(" + ", ".join(["big"] * uses) + ")\n" + body

    # 16 uses of 10,001 nodes: 160,017 visits, over the floor, under 16 x 10,018 source nodes
    assert visits(root(TICK_FACTOR)) == 1 + TICK_FACTOR * 10_001 <= tick_limit(10_018)
    with pytest.raises(btc.BTCheckError, match="may visit 170,018 nodes"):
        visits(root(TICK_FACTOR + 1))


def test_a_hundred_thousand_wide_tree_is_accepted():
    source = "import platformer\ntree t: fallback(" + ", ".join(["right"] * 100_000) + ")\n"
    assert visits(source) == 100_001


def test_a_chain_of_ten_thousand_references_is_accepted():
    lines = ["import platformer"] + [f"tree t{i}: t{i + 1}" for i in range(10_000)]
    assert visits("\n".join(lines + ["tree t10000: right"]) + "\n") == 1


def test_sharing_under_the_limit_compiles_and_ticks_every_use():
    from btc.stdlib.platformer import vocabulary

    class Ctx:
        presses = 0

        def press(self, key):
            self.presses += 1
            return SUCCESS

    source = sharing(14, "sequence(", 2)  # 2^14 uses of the leaf, 32,767 nodes
    tree = btc.compile(source, [vocabulary])
    assert tree.program.tick_visits == 2**15 - 1 <= TICK_VISITS
    ctx = Ctx()
    assert tree.tick(ctx) is SUCCESS and ctx.presses == 2**14


# -- the bound holds on real ticks ---------------------------------------------------------------


def counted(node: ast.Node) -> ast.Node:
    """``node`` with every node wrapped in ``count``, which counts a visit and ticks its child
    once: the calls of ``count`` in a tick are the visits of ``node``'s nodes."""
    if isinstance(node, ast.Decorator):
        node = ast.Decorator(node.name, node.args, counted(node.child))
    elif isinstance(node, ast.Parallel):
        node = ast.Parallel(node.threshold, [counted(c) for c in node.children], node.memory)
    elif isinstance(node, ast.Sequence | ast.Fallback):
        node = type(node)([counted(c) for c in node.children], node.memory)
    return ast.Decorator("count", (), node)


counting = btc.Vocabulary("counting")


@counting.decorator
def count(ctx, child, state):
    ctx.visits += 1
    return child()


def most_visits(node: ast.Node, ticks) -> int:
    tree = btc.compile(counted(node), [vocab, counting])
    for i, key in enumerate(KEYS):
        tree.blackboard[key] = i
    most = 0
    for ctx in ticks:
        ctx.visits = 0
        tree.tick(ctx)
        most = max(most, ctx.visits)
    return most


def test_repeat_star_visits_its_child_twice_in_one_tick():
    from treegen import Ctx

    node = ast.Decorator("repeat*", (3,), ast.Leaf("a", (0,)))
    running, done = Ctx([], [RUNNING]), Ctx([], [SUCCESS])
    assert most_visits(node, [running, done]) == 3 == btc.compile(node, [vocab]).program.tick_visits


@settings(max_examples=150, deadline=None)
@given(nodes(), st.integers(0, 2**32 - 1))
def test_no_tick_visits_more_nodes_than_the_bound(node, seed):
    bound = btc.compile(node, [vocab]).program.tick_visits
    assert most_visits(node, contexts(seed, 12)) <= bound
