"""Reading the JSON and XML forms of deep trees takes memory linear in their depth (issue 21,
item 5: a chain of 10,000 ``not`` decorators read from JSON peaked at 330 MB, 20,000 at 1.2 GB,
its error-location key built as a string per level)."""

from __future__ import annotations

import tracemalloc

import pytest

from btc.convert import loads
from btc.convert.json import BTJSONError, from_json
from btc.convert.xml import to_xml
from btc.parser import parse

HEAD = '{"format": "btc", "version": 1, "trees": [{"name": "t", "root": '
LEAF = '{"type": "leaf", "name": "right"}'


def not_chain(n: int, leaf: str = LEAF) -> str:
    return HEAD + '{"type": "decorator", "name": "not", "child": ' * n + leaf + "}" * n + "}]}"


def peak_bytes(read, text: str) -> int:
    tracemalloc.start()
    try:
        read(text)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_reading_a_json_decorator_chain_takes_memory_linear_in_its_depth():
    small = peak_bytes(from_json, not_chain(5_000))
    large = peak_bytes(from_json, not_chain(10_000))
    assert large < 3 * small  # twice as deep: twice the memory (quadratic was 4 times)


def test_the_error_in_a_deep_json_chain_still_names_its_whole_path():
    with pytest.raises(BTJSONError) as e:
        from_json(not_chain(3, '{"type": "leaf", "name": "9x"}'), "deep.json")
    assert e.value.key == "trees[0].root.child.child.child.name"


def xml_not_chain(n: int) -> str:
    return to_xml(parse("import platformer\ntree t: " + "not " * n + "right\n"))


def test_reading_an_xml_decorator_chain_takes_memory_linear_in_its_depth():
    def read(text: str) -> None:
        loads(text, "xml", "deep.xml")

    small = peak_bytes(read, xml_not_chain(2_500))
    large = peak_bytes(read, xml_not_chain(5_000))
    assert large < 3 * small


def test_the_error_in_a_10000_deep_json_chain_prints_a_bounded_key_path():
    with pytest.raises(BTJSONError) as e:
        from_json(not_chain(10_000, '{"type": "leaf", "name": "9x"}'), "deep.json")
    assert e.value.key.endswith(".child.name") and len(e.value.key) > 60_000
    shown = e.value.render()
    assert len(shown) < 1_000  # was 60 kB of '.child'
    assert "trees[0].root.child" in shown and "child.name" in shown and "characters in all" in shown
