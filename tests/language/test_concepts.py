"""Each node concept has one home (issue 14; docs/architecture.md, "One home per concept"), and
the homes say what the rest of btc does: names, node ids, stateless decorators, modules."""

from __future__ import annotations

import json

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import nodes

import btc
from btc import ast, names
from btc.ast import Decorator, Fallback, Leaf, Parallel, Sequence, TreeDef
from btc.convert.json import to_json
from btc.convert.xml import model as xml_model
from btc.errors import BTSyntaxError
from btc.parser import as_module, parse

# -- names ---------------------------------------------------------------------------------------


@pytest.mark.parametrize("word", sorted(names.KEYWORDS))
def test_a_keyword_is_no_name_for_the_parser_either(word):
    assert not names.is_name(word)
    with pytest.raises(BTSyntaxError):
        parse(f"tree {word}: a\n")
    with pytest.raises(BTSyntaxError):
        parse(f"tree main: sequence(a, {word}, b)\n")


@pytest.mark.parametrize("word", ["a", "_x", "Tree", "sequences", "trees2", "not_"])
def test_a_name_is_a_name_for_the_parser(word):
    assert names.is_name(word)
    assert parse(f"tree {word}: {word}\n").root.name == word


def test_the_vocabularies_reserve_every_keyword():
    from btc.vocabulary import RESERVED

    assert names.KEYWORDS <= RESERVED and set(ast.BUILTIN_DECORATORS) <= RESERVED


# -- node ids ------------------------------------------------------------------------------------


@given(st.sampled_from(["main", "sub", "__x"]), st.lists(st.integers(0, 999), max_size=6))
@settings(max_examples=50)
def test_node_ids_read_back(tree, address):
    text = names.node_id(tree, address)
    assert names.parse_node_id(text) == (tree, tuple(address))


@given(st.sampled_from(["main", "sub", "__x"]), st.integers(0, 10**12))
@settings(max_examples=50)
def test_numbered_ids_read_back(tree, number):
    text = names.numbered_id(tree, number)
    assert text == f"{tree}:~{number}"
    assert names.parse_node_id(text) == (tree, number)


@pytest.mark.parametrize(
    "text", ["main", "main:x", "main:0.", "main:-1", "main:0..1", "main:~", "main:~-1", "main:~1.2"]
)
def test_text_that_is_no_node_id_is_refused(text):
    with pytest.raises(ValueError, match="not a node id"):
        names.parse_node_id(text)


def test_the_interpreter_and_the_traced_tree_write_ids_that_address_their_nodes():
    vocab = btc.Vocabulary("ids")
    vocab.condition(lambda ctx: False, name="seen")
    vocab.action(lambda ctx: btc.SUCCESS, name="act")
    source = "tree main: fallback(sequence(seen, act), not seen, act)\n"
    body = parse(source).root.body
    interpreter = btc.Interpreter(source, [vocab], record=True)
    interpreter.tick(None)
    traced = btc.compile(source, vocabularies=[vocab], trace=True)
    records = []
    traced.observe(records.append)
    traced.tick(None)
    for statuses in (interpreter.last_statuses, records[-1].statuses):
        assert "main:0.0" in statuses and "main:" in statuses
        for nid in statuses:
            tree, address = names.parse_node_id(nid)
            assert tree == "main"
            ast.get(body, address)  # the id addresses a node of the tree


def test_nodes_past_max_address_are_numbered_in_preorder_and_the_numbers_find_them(monkeypatch):
    vocab = btc.Vocabulary("ids")
    vocab.condition(lambda ctx: False, name="seen")
    vocab.action(lambda ctx: btc.SUCCESS, name="act")
    shared = parse("tree t: sequence(act, seen)\n").root.body  # fails
    # the same subtree object three times: numbered by position, not by object
    body = Fallback([Sequence([shared, Leaf("act")]), shared, Decorator("not", (), shared)])
    module = ast.Module((), (TreeDef("main", body),))
    monkeypatch.setattr(names, "MAX_ADDRESS", 1)
    interpreter = btc.Interpreter(module, [vocab], record=True)
    interpreter.tick(None)
    traced = btc.compile(module, vocabularies=[vocab], trace=True)
    traced.tick(None)
    numbering = ast.Numbering()
    preorder = [n for n in _preorder(body)]
    assert numbering.size(body) == len(preorder) == 13
    for statuses in (interpreter.last_statuses, traced.last_statuses):
        assert statuses == interpreter.last_statuses
        # depth 1: addresses; below: preorder numbers (main:0.0 is main:~2)
        assert set(statuses) == {"main:", "main:0", "main:1", "main:2"} | {
            f"main:~{n}" for n in (2, 3, 4, 7, 8, 10, 11, 12)
        }
        for nid in statuses:
            tree, where = names.parse_node_id(nid)
            if isinstance(where, int):
                address = numbering.address(body, where)
                assert len(address) > names.MAX_ADDRESS
                assert ast.get(body, address) is preorder[where]
                assert numbering.number(body, address) == where
            else:
                assert len(where) <= names.MAX_ADDRESS


def _preorder(node):
    stack = [node]
    while stack:
        n = stack.pop()
        yield n
        stack.extend(reversed(n.children))


# -- stateless decorators ------------------------------------------------------------------------


def test_the_stateless_decorators_are_built_in_and_the_starred_ones_are_not_names():
    assert ast.STATELESS_DECORATORS < set(ast.BUILTIN_DECORATORS)
    assert ast.STARRED_DECORATORS == {"repeat*", "retry*"}
    assert not any(names.is_name(d) for d in ast.STARRED_DECORATORS)


@pytest.mark.parametrize(
    ("source", "keeps"),
    [
        ("a", False),
        ("sequence(a, b)", False),
        ("sequence*(a, b)", True),
        ("fallback*(a)", True),
        ("parallel*(1, a)", True),
        ("parallel(1, a)", False),
        ("not a", False),
        ("force_success a", False),
        ("force_failure a", False),
        ("repeat(2) a", True),
        ("retry*(2) a", True),
        ("guarded a", True),  # a vocabulary decorator may keep state
    ],
)
def test_keeps_state_by_kind(source, keeps):
    node = btc.parse_expr(source)
    assert ast.keeps_state(node) is keeps


@given(nodes(max_leaves=6))
@settings(max_examples=60, deadline=None)
def test_a_tree_is_stateless_when_no_node_keeps_state(node):
    assert ast.is_stateless(node) == (not any(ast.keeps_state(n) for n in ast.walk(node)))
    if any(isinstance(n, Leaf) for n in ast.walk(node)):
        assert not ast.is_stateless(node, stateful_leaf=lambda leaf: True)


def test_gp_draws_the_built_in_decorators_but_the_starred_forms():
    from btc.gp import DEFAULT_DECORATOR_DOMAINS

    stateless = ["not", "force_success", "force_failure"]
    assert list(DEFAULT_DECORATOR_DOMAINS) == [*stateless, "repeat", "retry"]
    assert DEFAULT_DECORATOR_DOMAINS["repeat"] == ((2,), (3,), (4,), (5,))


# -- modules -------------------------------------------------------------------------------------


def test_as_module_takes_text_modules_trees_nodes_and_checked_or_compiled_trees():
    module = parse("tree main: sequence(a, b)\n")
    assert as_module(module) is module
    assert as_module("tree main: a\n", "x.bt").filename == "x.bt"
    tree = TreeDef("visit", Leaf("go", [ast.Ref("place")]), ["place"])
    assert as_module(tree).trees == (tree,)
    body = Sequence([Leaf("a"), Fallback([Leaf("b")])])
    assert as_module(body).root == TreeDef("main", body)
    vocab = btc.Vocabulary("mods")
    vocab.action(lambda ctx: btc.SUCCESS, name="a")
    vocab.action(lambda ctx: btc.SUCCESS, name="b")
    compiled = btc.compile(module, vocabularies=[vocab])
    assert as_module(compiled) is module
    assert as_module(btc.check(module, [vocab]).program) is module
    assert as_module(btc.Interpreter(module, [vocab])) is module
    with pytest.raises(TypeError, match="not int"):
        as_module(3)


def test_the_json_of_a_tree_definition_keeps_its_parameters():
    tree = TreeDef("visit", Decorator("not", (), Leaf("at", [ast.Ref("place")])), ["place"])
    data = json.loads(to_json(tree))
    assert data["trees"][0]["name"] == "visit" and data["trees"][0]["params"] == ["place"]


def test_render_and_graph_take_what_as_module_takes():
    from btc.graph import to_networkx
    from btc.render import to_dot

    text = "tree main: sequence(a, parallel(1, b))\n"
    assert to_dot(text) == to_dot(parse(text))
    assert len(to_networkx(text)) == len(to_networkx(parse(text))) == 4
    bare = to_dot(Parallel(1, [Leaf("a")]))  # a bare node is drawn without a tree around it
    assert '":0" [label="a"' in bare and "main:" not in bare


# -- XML decorator tags --------------------------------------------------------------------------


def test_the_xml_decorator_tags_read_back_as_they_are_written():
    written = xml_model._EXPORT_DECORATORS
    assert set(written) == set(ast.BUILTIN_DECORATORS)
    for name, (tag, port) in written.items():
        assert xml_model._DECORATOR_MAP[tag] == (name, port)
    extra = set(xml_model._DECORATOR_MAP) - {tag for tag, _ in written.values()}
    assert extra == {"RetryUntilSuccesful"}  # BehaviorTree.CPP 3's spelling, read only


# -- visitors ------------------------------------------------------------------------------------


def test_a_visitor_dispatches_by_class_and_visits_children_generically():
    class Names(ast.NodeVisitor):
        def __init__(self):
            self.seen = []

        def visit_Leaf(self, node):
            self.seen.append(node.name)

        def visit_Control(self, node):  # sequences, fallbacks, parallels
            self.seen.append(node.keyword)
            self.generic_visit(node)

    visitor = Names()
    visitor.visit(parse("tree main: fallback(sequence(a, not b), parallel(1, c))\n"))
    assert visitor.seen == ["fallback", "sequence", "a", "b", "parallel", "c"]


def test_a_method_table_finds_a_family_of_methods_by_prefix_and_class():
    class Sizes:
        generic_visit = None

        def size_Leaf(self, node, extra):
            return 1 + extra

        def size_Control(self, node, extra):
            return 1 + sum(table[type(c)](self, c, extra) for c in node.children)

    table = ast.method_table(Sizes, "size_")
    assert ast.method_table(Sizes, "size_") is table  # kept on the class
    node = parse("tree main: fallback(sequence(a, b), parallel(1, c))\n").trees[0].body
    assert table[type(node)](Sizes(), node, 0) == 6
    assert table[type(node)](Sizes(), node, 1) == 9  # leaves count 2
    assert table[ast.Decorator] is None  # no method: generic_visit


def test_a_transformer_rebuilds_only_what_changed():
    class Rename(ast.NodeTransformer):
        def visit_Leaf(self, node):
            return Leaf("z", node.args) if node.name == "b" else node

    class Drop(ast.NodeTransformer):
        def visit_Leaf(self, node):
            return None if node.name == "b" else node

    tree = btc.parse_expr("fallback(sequence(a, b), c)")
    renamed = Rename().visit(tree)
    assert renamed == btc.parse_expr("fallback(sequence(a, z), c)")
    assert renamed.children[1] is tree.children[1]  # c, untouched, is shared
    assert Drop().visit(tree) == btc.parse_expr("fallback(sequence(a), c)")
    untouched = btc.parse_expr("sequence(a, c)")
    assert Drop().visit(untouched) is untouched
