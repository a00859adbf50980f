"""The JSON form: its shape, exact literal types, and errors that name the JSON path."""

from __future__ import annotations

import json

import pytest

import btc
from btc.ast import Leaf
from btc.convert.json import from_json, to_json
from btc.errors import BTError


def test_json_form_has_format_version_imports_and_trees():
    data = json.loads(to_json(btc.parse('import platformer\nimport "lib.bt"\ntree main: a\n')))
    assert data == {
        "format": "btc",
        "version": 1,
        "imports": [{"vocabulary": "platformer"}, {"file": "lib.bt"}],
        "trees": [{"name": "main", "root": {"type": "leaf", "name": "a", "args": []}}],
    }


def test_every_node_type_has_its_documented_shape():
    data = json.loads(to_json(btc.parse("tree main: sequence*(parallel(1, not a), fallback())")))
    root = data["trees"][0]["root"]
    assert root["type"] == "sequence" and root["memory"] is True
    assert root["children"][0] == {
        "type": "parallel",
        "threshold": 1,
        "children": [
            {
                "type": "decorator",
                "name": "not",
                "args": [],
                "child": {"type": "leaf", "name": "a", "args": []},
            }
        ],
    }
    assert root["children"][1] == {"type": "fallback", "memory": False, "children": []}


def test_ints_floats_and_bools_keep_their_types():
    module = btc.parse("tree main: f(1, 1.0, true, -0.0, 1e+300)")
    back = from_json(to_json(module)).trees[0].body
    assert back == Leaf("f", (1, 1.0, True, -0.0, 1e300))
    assert [type(a) for a in back.args] == [int, float, bool, float, float]


def test_malformed_json_names_line_and_column():
    with pytest.raises(BTError) as info:
        from_json('{"format": "btc",\n  "trees": [}', "t.json")
    assert (info.value.line, info.value.column) == (2, 13)


@pytest.mark.parametrize(
    ("doc", "key", "message"),
    [
        ({"format": "xml", "trees": []}, "format", 'expected "btc"'),
        ({"format": "btc", "version": 2, "trees": []}, "version", "not supported"),
        ({"format": "btc"}, "(top)", "missing key 'trees'"),
        (
            {
                "format": "btc",
                "trees": [{"name": "m", "root": {"type": "sequence", "children": [1]}}],
            },
            "trees[0].root.children[0]",
            "expected a node object",
        ),
        (
            {"format": "btc", "trees": [{"name": "m", "root": {"type": "loop"}}]},
            "trees[0].root.type",
            "unknown node type",
        ),
        (
            {
                "format": "btc",
                "trees": [{"name": "m", "root": {"type": "leaf", "name": "a", "args": [None]}}],
            },
            "trees[0].root.args[0]",
            "must be a number, string or boolean",
        ),
        (
            {
                "format": "btc",
                "trees": [
                    {"name": "m", "root": {"type": "parallel", "threshold": True, "children": []}}
                ],
            },
            "trees[0].root.threshold",
            "expected an integer",
        ),
        (
            {
                "format": "btc",
                "trees": [{"name": "m", "root": {"type": "leaf", "name": "a", "colour": 1}}],
            },
            "trees[0].root.colour",
            "unknown key",
        ),
        (
            {"format": "btc", "trees": [{"name": "1x", "root": {"type": "leaf", "name": "a"}}]},
            "trees[0].name",
            "not a valid name",
        ),
        (
            {"format": "btc", "imports": [{"file": "a", "vocabulary": "b"}], "trees": []},
            "imports[0]",
            "exactly one",
        ),
    ],
)
def test_wrong_shapes_name_the_json_path(doc, key, message):
    with pytest.raises(BTError, match=message) as info:
        from_json(json.dumps(doc), "t.json")
    assert info.value.key == key


def test_nan_is_not_a_json_number():
    leaf = '{"type": "leaf", "name": "a", "args": [NaN]}'
    doc = '{"format": "btc", "trees": [{"name": "m", "root": ' + leaf + "}]}"
    with pytest.raises(BTError, match="NaN"):
        from_json(doc)
