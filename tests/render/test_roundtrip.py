"""Round trips: bt -> json -> bt and bt -> xml -> bt give an equal AST (issue 5, "How well")."""

from __future__ import annotations

import re
from collections import defaultdict

import pytest
from hypothesis import given
from strategies import modules

import btc
from btc.ast import Decorator, Leaf, Module, Ref, walk
from btc.convert import dumps
from btc.convert.json import from_json, to_json
from btc.convert.xml import BTXMLError, from_xml, port_value, to_xml
from btc.convert.xml.model import _NOT_XML


@given(modules())
def test_bt_to_json_to_bt_gives_an_equal_ast(module):
    assert from_json(to_json(module)) == module
    assert btc.parse(btc.format(from_json(to_json(module)))) == module


def xml_can_carry(module: Module) -> bool:
    """What docs/formats.md lists as beyond BehaviorTree.CPP XML: characters XML 1.0 has no
    place for, a name used both as a leaf and as a decorator, and a string argument that reads
    as a number or boolean at a port whose uses disagree on the type."""
    kinds = defaultdict(set)
    types = defaultdict(set)
    ambiguous = set()
    params = {t.name: t.params for t in module.trees}
    if module.root.params:
        return False  # the root takes no parameters (the checker says so)
    for node in walk(module):
        if isinstance(node, Leaf) and node.name in params:
            # a tree's parameters are its SubTree ports: a reference that does not bind each
            # of them (the checker refuses it) comes back binding them all
            if len(node.args) != len(params[node.name]) or module.root.name == node.name:
                return False
            if params[node.name] and not node.args:
                return False
    for node in walk(module):
        if isinstance(node, Leaf | Decorator):
            kinds[node.name].add(type(node))
            for i, a in enumerate(node.args):
                types[node.name, i].add(
                    type(a) if not isinstance(a, int | float) or isinstance(a, bool) else "num"
                )
                if isinstance(a, str):
                    if _NOT_XML.search(a) or isinstance(port_value(a, "std::string"), Ref):
                        return False  # "{key}" is a blackboard port in BehaviorTree.CPP
                    if port_value(a, None) != a or type(port_value(a, None)) is not str:
                        ambiguous.add((node.name, i))
        if getattr(node, "target", None) and _NOT_XML.search(node.target):
            return False
    if any(len(k) > 1 for k in kinds.values()):
        return False
    return not any(len(types[key]) > 1 for key in ambiguous)


def recursive(module: Module) -> bool:
    """Whether a tree reaches itself through references (the checker rejects that too)."""
    trees = {t.name: t for t in module.trees}
    uses = {
        name: {n.name for n in walk(t.body) if isinstance(n, Leaf) and n.name in trees}
        for name, t in trees.items()
    }
    for start in trees:
        todo, seen = list(uses[start]), set()
        while todo:
            name = todo.pop()
            if name == start:
                return True
            if name not in seen:
                seen.add(name)
                todo.extend(uses[name])
    return False


@given(modules())
def test_bt_to_xml_to_bt_gives_an_equal_ast(module):
    if recursive(module):  # refused on import (or earlier, for a string XML cannot carry)
        with pytest.raises(BTXMLError, match="recursive subtrees|cannot carry"):
            from_xml(to_xml(module))
        return
    if not xml_can_carry(module):
        try:
            from_xml(to_xml(module))
        except BTXMLError:
            pass  # refused with a clear error, or written with the documented loss
        return
    back = from_xml(to_xml(module))
    assert back == module
    # and through .bt text, with the directive comments
    assert btc.parse(dumps(back, "bt")) == module


def test_xml_round_trip_of_the_examples():
    from pathlib import Path

    root = Path(__file__).parent.parent.parent
    for source in [*root.glob("examples/*.bt"), *root.glob("examples/features/*.bt")]:
        module = btc.parse_file(source)
        assert from_xml(to_xml(module)) == module, source
        assert re.search(r"<TreeNodesModel>", to_xml(module))
