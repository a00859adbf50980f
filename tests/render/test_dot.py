"""The DOT text of trees: the paper's glyphs, order, ids, escaping, links, expansion, colours."""

from __future__ import annotations

import re

import pytest

import btc
from btc.ast import Decorator, Fallback, Leaf, Module, Parallel, Sequence, TreeDef
from btc.errors import BTError
from btc.render import STATUS_COLOURS, load_statuses, node_id, to_dot
from btc.vocabulary import Vocabulary

MARIO = """\
tree main:
    fallback:
        sequence:
            enemy(1, 0)
            shoot
        avoid_gap
        right
tree avoid_gap:
    sequence:
        not obstacle(1, -1)
        jump
        right
"""


def statement(dot: str, nid: str) -> str:
    """The node statement of ``nid`` in ``dot``."""
    match = re.search(rf'^\s*"{re.escape(nid)}" \[(.*)\];$', dot, re.M)
    assert match, f"no node {nid} in\n{dot}"
    return match.group(1)


def edges(dot: str) -> list[tuple[str, str]]:
    return re.findall(r'^\s*"([^"]*)" -> "([^"]*)"', dot, re.M)


@pytest.fixture
def vocab() -> Vocabulary:
    v = Vocabulary("mini")

    @v.condition
    def enemy(ctx, dx: int, dy: int) -> bool:
        return False

    @v.condition
    def obstacle(ctx, dx: int, dy: int) -> bool:
        return False

    for name in ("shoot", "jump", "right"):
        v.add("action", lambda ctx: btc.SUCCESS, name=name)
    return v


def test_fallback_is_a_box_labelled_question_mark():
    dot = to_dot(Fallback([Leaf("a")]))
    assert 'label="?", shape=box' in statement(dot, ":")


def test_sequence_is_labelled_arrow_and_memory_adds_a_star():
    assert 'label="→"' in statement(to_dot(Sequence([Leaf("a")])), ":")
    assert 'label="→*"' in statement(to_dot(Sequence([Leaf("a")], memory=True)), ":")
    assert 'label="?*"' in statement(to_dot(Fallback([Leaf("a")], memory=True)), ":")


def test_parallel_shows_its_threshold():
    dot = to_dot(Parallel(2, [Leaf("a"), Leaf("b"), Leaf("c")]))
    assert 'label="⇉ 2"' in statement(dot, ":")


def test_decorator_is_a_diamond_labelled_with_its_policy():
    dot = to_dot(Decorator("repeat", (3,), Decorator("not", (), Leaf("a"))))
    assert 'label="repeat(3)", shape=diamond' in statement(dot, ":")
    assert 'label="not", shape=diamond' in statement(dot, ":0")


def test_conditions_are_ellipses_and_actions_boxes(vocab):
    module = btc.parse(MARIO)
    dot = to_dot(module, vocabularies=[vocab])
    assert "shape=ellipse" in statement(dot, "main:0.0")  # enemy(1, 0)
    assert "shape=box" in statement(dot, "main:0.1")  # shoot


def test_leaf_of_unknown_kind_is_drawn_as_an_action_box():
    dot = to_dot(btc.parse("tree main: sequence(mystery(1), other)"))
    assert 'label="mystery(1)", shape=box' in statement(dot, "main:0")


def test_root_is_an_empty_set_symbol_above_the_root_tree():
    dot = to_dot(btc.parse(MARIO))
    assert 'label="∅"' in statement(dot, "main:root")
    assert ("main:root", "main:") in edges(dot)


def test_children_are_written_left_to_right_with_ordering_out():
    dot = to_dot(btc.parse(MARIO))
    assert "ordering=out" in dot.splitlines()[1]
    from_root = [child for parent, child in edges(dot) if parent == "main:"]
    assert from_root == ["main:0", "main:1", "main:2"]


def test_node_ids_are_tree_name_and_child_indices():
    assert node_id("main", ()) == "main:"
    assert node_id("main", (0, 1)) == "main:0.1"
    dot = to_dot(btc.parse(MARIO))
    assert 'label="obstacle(1, -1)"' in statement(dot, "avoid_gap:0.0")


def test_same_input_gives_the_same_text():
    assert to_dot(btc.parse(MARIO)) == to_dot(btc.parse(MARIO))


def test_tree_reference_links_to_the_cluster_of_the_referenced_tree():
    dot = to_dot(btc.parse(MARIO))
    assert 'subgraph "cluster_avoid_gap"' in dot
    assert "dashed" in statement(dot, "main:1")
    assert re.search(r'"main:1" -> "avoid_gap:" \[.*lhead="cluster_avoid_gap"', dot)


def test_expand_draws_the_referenced_tree_in_place():
    dot = to_dot(btc.parse(MARIO), expand=True)
    assert "cluster_avoid_gap" not in dot
    assert ("main:", "main:1>avoid_gap:") in edges(dot)
    assert 'label="not"' in statement(dot, "main:1>avoid_gap:0")


def test_expand_stops_at_a_recursive_reference_and_links_back():
    module = btc.parse("tree main: fallback(done, again)\ntree again: sequence(step, main)\n")
    dot = to_dot(module, expand=True)
    assert 'label="main"' in statement(dot, "main:1>again:1")
    assert re.search(r'"main:1>again:1" -> "main:" \[style=dashed', dot)


def test_tree_option_draws_that_tree_and_the_trees_it_uses():
    module = btc.parse("tree main: a\ntree t: sequence(u, b)\ntree u: c\n")
    dot = to_dot(module, tree="t")
    assert "cluster_t" in dot and "cluster_u" in dot and "cluster_main" not in dot
    assert 'label="∅"' in statement(dot, "t:root")


def test_unknown_tree_option_is_an_error_listing_the_trees():
    with pytest.raises(BTError, match="no tree named 'nope'.*main"):
        to_dot(btc.parse(MARIO), tree="nope")


@pytest.mark.parametrize(
    ("text", "shown"),
    [
        ('say("a\\"b")', r"say(\"a\\\"b\")"),
        # the label is the .bt literal "back\\slash"; DOT doubles each backslash again
        ('say("back\\\\slash")', r"say(\"back\\\\slash\")"),
        ('say("<b>&</b>")', r"say(\"<b>&</b>\")"),
        ('say("ünï 中")', r"say(\"ünï 中\")"),
        ('say("line\\nbreak")', r"say(\"line\\nbreak\")"),
    ],
)
def test_labels_escape_quotes_backslashes_and_keep_unicode(text, shown):
    dot = to_dot(btc.parse(f"tree main: {text}"))
    assert f'label="{shown}"' in statement(dot, "main:")


def test_highlight_colours_nodes_by_status_and_greys_the_rest():
    dot = to_dot(btc.parse(MARIO), statuses={"main:": "success", "main:0": "failure"})
    assert STATUS_COLOURS["success"] in statement(dot, "main:")
    assert STATUS_COLOURS["failure"] in statement(dot, "main:0")
    assert "#e6e6e6" in statement(dot, "main:2")


def test_highlight_of_a_reference_uses_the_referenced_body_when_the_leaf_is_absent():
    dot = to_dot(btc.parse(MARIO), statuses={"avoid_gap:": "running"})
    assert STATUS_COLOURS["running"] in statement(dot, "main:1")
    assert "rounded,dashed" in statement(dot, "main:1")


def test_expanded_body_takes_the_statuses_of_its_own_tree():
    dot = to_dot(btc.parse(MARIO), expand=True, statuses={"avoid_gap:0": "failure"})
    assert STATUS_COLOURS["failure"] in statement(dot, "main:1>avoid_gap:0")


def test_load_statuses_picks_the_last_tick_by_default():
    run = {
        "trace": [
            {"tick": 0, "nodes": {"main:": "running"}},
            {"tick": 1, "nodes": {"main:": "success"}},
        ]
    }
    assert load_statuses(run) == {"main:": "success"}
    assert load_statuses(run, 0) == {"main:": "running"}


def test_load_statuses_rejects_a_missing_tick_naming_the_range():
    run = {"trace": [{"tick": 3, "nodes": {}}, {"tick": 4, "nodes": {}}]}
    with pytest.raises(BTError, match="no tick 9.*3..4"):
        load_statuses(run, 9)


@pytest.mark.parametrize(
    "text",
    [
        "[]",
        '{"trace": []}',
        '{"trace": [{"tick": 0}]}',
        '{"trace": [{"nodes": {"a": "maybe"}}]}',
        "{",
    ],
)
def test_load_statuses_rejects_malformed_runs_with_a_bterror(text):
    with pytest.raises(BTError):
        load_statuses(text, filename="run.json")


def test_a_compiled_tree_is_drawn_through_its_module():
    class Compiled:
        module = btc.parse(MARIO)

    assert to_dot(Compiled()) == to_dot(btc.parse(MARIO))


def test_a_tree_definition_is_drawn_as_a_one_tree_module():
    dot = to_dot(TreeDef("solo", Sequence([Leaf("a")])))
    assert 'label="→"' in statement(dot, "solo:")


def test_a_deep_tree_is_drawn_without_recursion_errors():
    node = Leaf("x")
    for _ in range(5000):
        node = Decorator("not", (), node)
    dot = to_dot(Module((), (TreeDef("main", node),)))
    assert dot.count("shape=diamond") == 5000


def test_deep_nodes_are_drawn_and_coloured_under_the_ids_a_trace_records():
    # Past names.MAX_ADDRESS (100) levels a node's id is its preorder number in its tree.
    node = Leaf("x")
    for _ in range(300):
        node = Decorator("not", (), node)
    module = Module((), (TreeDef("main", Sequence([Leaf("a"), node])), TreeDef("sub", node)))
    statuses = {"main:~250": "success", "sub:~300": "failure"}
    dot = to_dot(module, statuses=statuses)
    assert STATUS_COLOURS["success"] in statement(dot, "main:~250")  # 249 levels down
    assert STATUS_COLOURS["failure"] in statement(dot, "sub:~300")  # the leaf x
    assert 'label="x"' in statement(dot, "main:~302")
    assert "#e6e6e6" in statement(dot, "main:~251")
    assert statement(dot, "main:1" + ".0" * 99)  # the deepest address id
    assert not re.search(r'"main:1(\.0){100}"', dot)
    uses = Module((), (TreeDef("main", Sequence([Leaf("a"), Leaf("sub")])), TreeDef("sub", node)))
    expanded = to_dot(uses, expand=True, statuses=statuses)
    assert STATUS_COLOURS["failure"] in statement(expanded, "main:1>sub:~300")


def test_a_replay_file_of_a_deep_tree_colours_its_deep_nodes(tmp_path):
    from btc.trace import Recorder

    v = Vocabulary("deep")
    v.action(lambda ctx: btc.RUNNING, name="go")
    source = "tree main: " + "sequence*(" * 250 + "go" + ")" * 250 + "\n"
    tree = btc.compile(source, [v], trace=True)
    replay = tmp_path / "run.jsonl"
    with Recorder(str(replay)) as recorder:
        tree.observe(recorder)
        tree.tick(None)
    statuses = load_statuses(replay.read_text(), filename=str(replay))
    assert len(statuses) == 251 and "main:~250" in statuses  # the leaf, 250 levels down
    dot = to_dot(btc.parse(source), statuses=statuses)
    assert STATUS_COLOURS["running"] in statement(dot, "main:~250")
    assert STATUS_COLOURS["running"] in statement(dot, "main:~101")
    assert "#e6e6e6" not in dot
