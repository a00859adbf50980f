"""btc.jsontext: Python's json, both ways, without recursion (issue 13).

The explicit-stack writer and reader are compared with ``json.dumps`` / ``json.loads`` on random
data, on random damage to valid text (same value, or the same error message at the same
position), and on every example tree; then on data 10,000 levels deep, which ``json`` cannot
take at Python's default recursion limit.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import modules

from btc import jsontext
from btc.convert.json import from_json, module_to_data, to_json
from btc.jsontext import SHALLOW, _dumps, _loads, dumps, loads, shallow
from btc.parser import parse_file

ROOT = Path(__file__).resolve().parents[2]

scalars = (
    st.none()
    | st.booleans()
    | st.integers()
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text()
)
data = st.recursive(
    scalars, lambda inner: st.lists(inner) | st.dictionaries(st.text(), inner), max_leaves=30
)
indents = st.sampled_from([None, 0, 2, 4, "\t"])


def reference(value, indent) -> str:
    return json.dumps(value, indent=indent, ensure_ascii=False, allow_nan=False)


def outcome(load, text: str):
    """What loading ``text`` gives: its value, or the error's message and position."""
    try:
        return ("value", load(text))
    except json.JSONDecodeError as e:
        return ("error", e.msg, e.pos, e.lineno, e.colno)
    except ValueError as e:
        return ("ValueError", str(e))


@given(data, indents)
def test_the_writer_gives_json_dumps_bytes(value, indent):
    assert _dumps(value, indent) == reference(value, indent)
    assert dumps(value, indent=indent) == reference(value, indent)
    assert dumps(value, indent=indent, depth=SHALLOW) == reference(value, indent)


@given(data, indents, st.sampled_from([(",", ":"), (", ", ": "), (";", "=")]))
def test_the_writer_takes_json_dumps_separators(value, indent, separators):
    expected = json.dumps(
        value, indent=indent, separators=separators, ensure_ascii=False, allow_nan=False
    )
    assert _dumps(value, indent, separators) == expected
    assert dumps(value, indent=indent, separators=separators, depth=SHALLOW) == expected


def test_the_writer_keys_and_refusals_are_json_dumps_ones():
    value = {3: "a", 2.5: "b", True: "c", None: "d", "e": [1.0, -0.0, 1e300, "\u00f1\ud800"]}
    for indent in (None, 2):
        assert _dumps(value, indent) == reference(value, indent)
    for bad in (float("nan"), float("inf"), [float("-inf")]):
        with pytest.raises(ValueError, match="Out of range float"):
            _dumps(bad, None)
    with pytest.raises(TypeError, match="not JSON serializable"):
        _dumps({"a": object()}, None)


@given(data, indents)
def test_the_reader_gives_json_loads_values(value, indent):
    text = reference(value, indent)
    assert outcome(_loads, text) == outcome(json.loads, text)
    assert outcome(loads, text) == outcome(json.loads, text)
    reached: list[int] = []
    _loads(text, reached=reached)
    assert reached == [_depth(value)] == [jsontext.depth(value)]
    assert shallow(text) == (_depth(value) <= SHALLOW)


damage = st.sampled_from(list('[]{}",: \n\t\\0-1eE.+tfnNIa\ufeff\x01'))


@given(data, st.data(), st.sampled_from([0, SHALLOW - 2, SHALLOW + 1]))
def test_damaged_text_fails_as_json_loads_fails(value, draw, wrap):
    """Same value or same error (message, line, column); and text found shallow never makes
    json nest deeper than SHALLOW (wrapped in arrays around the bound)."""
    text = json.dumps(value, indent=draw.draw(st.sampled_from([None, 1])))
    chars = list("[" * wrap + text + "]" * wrap)
    for _ in range(draw.draw(st.integers(1, 3))):
        i = draw.draw(st.integers(0, len(chars)))
        op = draw.draw(st.sampled_from(["delete", "insert", "replace"]))
        if op == "insert":
            chars.insert(i, draw.draw(damage))
        elif i < len(chars):
            if op == "delete":
                del chars[i]
            else:
                chars[i] = draw.draw(damage)
    text = "".join(chars)
    reached: list[int] = []
    found = outcome(lambda t: _loads(t, reached=reached), text)
    assert found == outcome(json.loads, text)
    if shallow(text):
        assert max(reached, default=0) <= SHALLOW  # (none: the text starts with a BOM)
    assert outcome(loads, text) == found


def _depth(value) -> int:
    best, stack = 0, [(value, 0)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict | list):
            d += 1
            stack.extend((c, d) for c in (v.values() if isinstance(v, dict) else v))
        best = max(best, d)
    return best


def test_constants_are_refused_by_both_paths():
    def refuse(name):
        raise ValueError(f"{name} refused")

    shallow = '{"a": [NaN]}'
    deep = "[" * (SHALLOW + 1) + "-Infinity" + "]" * (SHALLOW + 1)
    for text, word in ((shallow, "NaN"), (deep, "-Infinity")):
        with pytest.raises(ValueError, match=f"{word} refused"):
            loads(text, parse_constant=refuse)


def test_every_example_tree_writes_and_reads_as_json_does():
    files = sorted((ROOT / "examples").rglob("*.bt"))
    assert files
    for path in files:
        value = module_to_data(parse_file(path))
        for indent in (None, 2):
            text = reference(value, indent)
            assert _dumps(value, indent) == text, path
            assert _loads(text) == json.loads(text), path


def _nested(levels: int) -> tuple[object, str]:
    """A node object nested ``levels`` deep (two JSON levels each) and its json.dumps text,
    built without recursion."""
    root: dict = {"type": "sequence"}
    node = root
    for _ in range(levels - 1):
        child: dict = {"type": "sequence"}
        node["children"] = [child]
        node = child
    node["children"] = []
    text = '{"type": "sequence", "children": [' * (levels - 1)
    text += '{"type": "sequence", "children": []' + "}]" * (levels - 1) + "}"
    return root, text


def test_data_10000_levels_deep_both_ways_at_the_default_recursion_limit():
    value, text = _nested(10_000)
    assert not shallow(text)
    reached: list[int] = []
    _loads(text, reached=reached)
    assert reached == [2 * 10_000]  # an object and an array per level
    with pytest.raises(RecursionError):
        json.loads(text)  # what the module is for
    assert dumps(value) == text
    back = loads(text)
    assert dumps(back) == text  # (== on the dicts would recurse)
    # errors deep inside come at json's place: the missing bracket at the end
    with pytest.raises(json.JSONDecodeError, match="Expecting ',' delimiter") as e:
        loads(text[:-1])
    assert e.value.pos == len(text) - 1


def test_the_shallow_path_is_taken_only_below_the_bound(monkeypatch):
    calls = []
    monkeypatch.setattr(jsontext, "_loads", lambda *a: calls.append(1) or _loads(*a))
    loads("[" * SHALLOW + "]" * SHALLOW)
    loads("[" + "[], " * 1000 + "[]]")  # many brackets, little depth
    assert not calls
    # brackets inside strings do not count, escaped quotes do not end a string
    assert shallow('["' + "[" * 500 + '"]')
    assert shallow('["\\"' + "[" * 500 + '"]')
    assert shallow('"\\"' + "[" * 500)  # one unterminated string: json stops in it
    assert not shallow("[" * 300 + '"\\\\"' + "]" * 300)  # an escaped backslash ends nothing
    assert not shallow("[" * 300)  # never closed: json would still recurse
    assert not shallow("{" * 150 + "[" * 150 + "]" * 150 + "}" * 150)
    assert shallow("[{" * (SHALLOW // 2) + "}]" * (SHALLOW // 2) + "[]" * 500)
    loads("[" * (SHALLOW + 1) + "]" * (SHALLOW + 1))
    assert calls


@given(modules())
def test_modules_round_trip_through_the_deep_path(module):
    text = to_json(module)
    assert _dumps(module_to_data(module), 2) + "\n" == text
    assert from_json(text) == module
    assert _loads(text) == json.loads(text)
