"""to_networkx and btc stats."""

from __future__ import annotations

import json

import networkx as nx

import btc
from btc.graph import children, format_stats, stats, to_networkx

SOURCE = """\
tree main:
    fallback:
        sequence(enemy(1, 0), shoot)
        helper
        sequence(enemy(1, 0), shoot)
        right
tree helper: sequence(jump, right)
tree unused: jump
"""


def test_to_networkx_gives_a_digraph_with_node_attributes():
    g = to_networkx(btc.parse(SOURCE))
    assert isinstance(g, nx.DiGraph)
    assert g.nodes["main:"]["kind"] == "fallback" and g.nodes["main:"]["label"] == "?"
    assert g.nodes["main:0.0"] == {
        "kind": "action",
        "tree": "main",
        "address": (0, 0),
        "name": "enemy",
        "args": (1, 0),
        "label": "enemy(1, 0)",
    }
    assert g.graph["root"] == "main:"


def test_children_order_is_recoverable_from_edge_order():
    g = to_networkx(btc.parse(SOURCE))
    assert children(g, "main:") == ["main:0", "main:1", "main:2", "main:3"]
    assert [g.edges["main:", c]["order"] for c in children(g, "main:")] == [0, 1, 2, 3]


def test_tree_references_carry_their_target():
    g = to_networkx(btc.parse(SOURCE))
    assert g.nodes["main:1"]["kind"] == "tree" and g.nodes["main:1"]["target"] == "helper:"


def test_a_lone_node_becomes_the_tree_main():
    g = to_networkx(btc.parse("tree x: sequence(a, b)").trees[0].body)
    assert g.nodes["main:"]["memory"] is False and g.number_of_nodes() == 3


def test_stats_counts_nodes_by_kind_and_leaves_used():
    s = stats(btc.parse(SOURCE))
    # no vocabulary: the leaves' kind is unknown, and counted so (issue 24), not as actions
    assert s["by_kind"] == {"unknown": 8, "fallback": 1, "sequence": 3, "tree": 1}
    assert s["leaves"]["enemy(1, 0)"] == 2 and s["leaves"]["right"] == 2
    assert s["leaf_names"]["jump"] == 2


def test_stats_reports_depth_with_and_without_references():
    s = stats(btc.parse(SOURCE))
    assert s["depth"] == {"main": 3, "helper": 2, "unused": 1}
    assert s["expanded_depth"] == 3


def test_stats_finds_repeated_subtrees_but_not_their_pieces():
    s = stats(btc.parse(SOURCE))
    assert s["reuse"] == [
        {
            "subtree": "sequence(enemy(1, 0), shoot)",
            "nodes": 3,
            "count": 2,
            "at": ["main:0", "main:2"],
        }
    ]


def test_stats_lists_references_and_unused_trees():
    s = stats(btc.parse(SOURCE))
    assert s["references"]["helper"] == ["main:1"]
    assert s["unused_trees"] == ["unused"]


def test_recursive_references_have_unbounded_expanded_depth():
    s = stats(btc.parse("tree main: fallback(a, again)\ntree again: sequence(b, main)\n"))
    assert s["expanded_depth"] is None
    assert "unbounded (recursive)" in format_stats(s)


def test_stats_text_and_json_agree(tmp_path, capsys):
    path = tmp_path / "t.bt"
    path.write_text(SOURCE, encoding="utf-8")
    from btc.cli import main

    assert main(["stats", str(path), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["nodes"] == 13
    assert main(["stats", str(path)]) == 0
    text = capsys.readouterr().out
    assert "13 nodes" in text and "2x  sequence(enemy(1, 0), shoot)" in text


def test_deep_nodes_carry_their_number_not_a_growing_address(monkeypatch):
    # Past MAX_ADDRESS levels a node's address is None and its preorder number is given, as
    # its id is numbered: a 10,000-deep tree's attributes stay linear in its size.
    from btc import names

    monkeypatch.setattr(names, "MAX_ADDRESS", 2)
    g = to_networkx(btc.parse("tree main: not not not not jump\n"))
    assert g.nodes["main:0.0"]["address"] == (0, 0) and "number" not in g.nodes["main:0.0"]
    deep = g.nodes["main:~3"]
    assert deep["address"] is None and deep["number"] == 3
    assert children(g, "main:0.0") == ["main:~3"] and children(g, "main:~3") == ["main:~4"]
    assert g.nodes["main:~4"]["name"] == "jump"
