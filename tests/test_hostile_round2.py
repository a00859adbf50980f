"""Reader details of the second hostile round (issue 21, item 7): every malformed input is an
error naming the file, line and column; inputs other formats accept are accepted here too."""

from __future__ import annotations

from pathlib import Path

import pytest
from btc.stdlib.platformer.levels import LevelError, load_level

from btc.cli import main
from btc.convert.json import BTJSONError, from_json
from btc.convert.xml import BTXMLError, from_xml
from btc.jsontext import long_integer

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
MAP = (EXAMPLES / "maps" / "testbed1.txt").read_text()


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "m.txt").write_text(MAP)
    return tmp_path


def level_error(path: Path) -> LevelError:
    with pytest.raises(LevelError) as info:
        load_level(path)
    return info.value


# -- YAML level files ----------------------------------------------------------------------------


def test_a_nul_byte_in_a_level_yaml_is_named_at_its_line_and_column(folder):
    path = folder / "l.yaml"
    path.write_bytes(b"map: maps/m.txt\nname: a\x00b\n")
    e = level_error(path)
    assert (e.filename, e.line, e.column) == (str(path), 2, 8)
    assert "U+0000" in e.message


def test_lists_nested_1000_deep_are_refused_at_the_first_too_deep_one(folder):
    path = folder / "l.yaml"
    path.write_text("map: maps/m.txt\nname: " + "[" * 1000 + "]" * 1000 + "\n")
    e = level_error(path)
    assert (e.line, e.column) == (2, 7 + 32)  # the 33rd '[' (flow collections: scanned)
    assert "nested more than 32 deep" in e.message


def test_mappings_nested_100000_deep_are_refused_with_a_position(folder):
    # 100,000 levels in 600 kB: refused from the parser's events, before PyYAML composes
    # (and recurses into) anything; a RecursionError would give no position
    path = folder / "l.yaml"
    path.write_text("map: maps/m.txt\nfitness: " + "{a: " * 100_000 + "1" + "}" * 100_000 + "\n")
    e = level_error(path)
    assert e.line == 2 and e.column is not None


def test_block_mappings_nested_deeply_are_refused_at_the_first_too_deep_one(folder):
    path = folder / "l.yaml"
    nested = "".join(" " * i + f"a{i}:\n" for i in range(1, 60))
    path.write_text("map: maps/m.txt\nfitness:\n" + nested + " " * 60 + "x: 1\n")
    e = level_error(path)
    assert (e.line, e.column) == (34, 33)  # the 33rd mapping counting the top one
    assert "nested more than 32 deep" in e.message


def test_a_level_yaml_nested_as_deep_as_real_ones_loads(folder):
    path = folder / "l.yaml"
    path.write_text("map: maps/m.txt\nfitness: {hurt_penalty: 0.1}\nmario: {mode: small}\n")
    assert load_level(path).fitness.hurt_penalty == 0.1


def test_a_list_as_a_key_is_named_as_a_list_at_its_position(folder):
    path = folder / "l.yaml"
    path.write_text("map: maps/m.txt\n? [a, b]\n: 1\n")
    e = level_error(path)
    assert (e.line, e.column) == (2, 3)
    assert "must be a name, not a list" in e.message and "None" not in e.message


def test_a_mapping_as_a_nested_key_is_named_as_a_mapping(folder):
    path = folder / "l.yaml"
    path.write_text("map: maps/m.txt\nmario: {{a: 1}: 2}\n")
    e = level_error(path)
    assert (e.line, e.column) == (2, 9)
    assert "a key of 'mario' must be a name, not a mapping" in e.message


# -- UTF-8 byte-order marks ----------------------------------------------------------------------


def test_a_txt_map_with_a_byte_order_mark_loads_as_without_one(folder):
    plain = folder / "plain.txt"
    plain.write_text(MAP)
    marked = folder / "marked.txt"
    marked.write_bytes(b"\xef\xbb\xbf" + MAP.encode())
    assert load_level(marked).rows == load_level(plain).rows


def test_a_map_file_with_a_byte_order_mark_loads_from_a_level_yaml(folder):
    (folder / "maps" / "marked.txt").write_bytes(b"\xef\xbb\xbf" + MAP.encode())
    path = folder / "l.yaml"
    path.write_text("map: maps/marked.txt\n")
    assert load_level(path).rows == tuple(MAP.splitlines())


def test_columns_of_a_map_with_a_byte_order_mark_are_counted_without_it(folder):
    marked = folder / "marked.txt"
    marked.write_bytes(b"\xef\xbb\xbf--~-\nM-F#\n")
    e = level_error(marked)
    assert (e.line, e.column) == (1, 3)
    assert "'~'" in e.message


# -- JSON tree files -----------------------------------------------------------------------------

JSON_TREE = """\
{
  "format": "btc",
  "version": 1,
  "imports": [],
  "trees": [{"name": "main", "root": {"type": "leaf", "name": "wait", "args": [ARG]}}]
}
"""


def test_a_json_integer_over_4300_digits_is_named_at_its_line_and_column():
    text = JSON_TREE.replace("ARG", "9" * 5000)
    with pytest.raises(BTJSONError) as info:
        from_json(text, "t.json")
    e = info.value
    assert (e.filename, e.line, e.column) == ("t.json", 5, text.splitlines()[4].index("9") + 1)
    assert "5,000 digits" in e.message


def test_a_long_integer_deep_in_nested_json_is_named_at_its_position():
    # past jsontext.SHALLOW the explicit-stack reader is used: the same error
    deep = "[" * 300 + "-" + "7" * 4400 + "]" * 300
    text = JSON_TREE.replace("ARG", deep)
    with pytest.raises(BTJSONError) as info:
        from_json(text, "t.json")
    assert info.value.line == 5 and "4,400 digits" in info.value.message


def test_digits_inside_a_json_string_or_a_float_exponent_are_no_long_integer():
    text = '{"a": "' + "9" * 5000 + '", "b": 1e' + "9" * 5000 + ', "c": ' + "5" * 4301 + "}"
    assert long_integer(text) == (1, text.index('"c": ') + 6, 4301)


# -- XML blackboard keys that are .bt keywords ---------------------------------------------------

XML_KEYWORD_KEY = """\
<root BTCPP_format="4" main_tree_to_execute="M">
  <BehaviorTree ID="M">
    <Sequence>
      <SetBlackboard value="1"
                     output_key="{KEY}"/>
    </Sequence>
  </BehaviorTree>
</root>
"""


@pytest.mark.parametrize("key", ["sequence", "tree"])
def test_an_xml_blackboard_key_that_is_a_keyword_is_refused_at_its_attribute(key):
    text = XML_KEYWORD_KEY.replace("KEY", key)
    with pytest.raises(BTXMLError) as info:
        from_xml(text, "t.xml")
    e = info.value
    assert (e.filename, e.line, e.column) == ("t.xml", 5, 22)
    assert f"the blackboard key '{key}' is a .bt keyword" in e.message


def test_a_subtree_shorthand_for_a_keyword_port_is_refused_at_its_attribute():
    text = XML_KEYWORD_KEY.replace(
        '<SetBlackboard value="1"\n                     output_key="{KEY}"/>',
        '<SubTree ID="S" tree="{=}"/>',
    ).replace("</root>", '  <BehaviorTree ID="S"><Act goal="{tree_}"/></BehaviorTree>\n</root>')
    with pytest.raises(BTXMLError) as info:
        from_xml(text, "t.xml")
    assert (info.value.line, info.value.column) == (4, 23)
    assert 'tree="{=}"' in info.value.message


def test_the_cli_names_the_xml_file_not_the_output_for_a_keyword_key(tmp_path, capsys):
    xml = tmp_path / "t.xml"
    xml.write_text(XML_KEYWORD_KEY.replace("KEY", "sequence"))
    assert main(["convert", str(xml), "-o", str(tmp_path / "t.bt")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{xml}:5:22: error:")
    assert not (tmp_path / "t.bt").exists()
