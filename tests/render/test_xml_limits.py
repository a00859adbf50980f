"""BehaviorTree.CPP XML against hostile or huge input (issue 13's XML findings): any depth and
width, nothing from XML breaking out of the .bt text, user mistakes as BTErrors with a line,
<include> of non-files, and no echo of files that are not inputs."""

from __future__ import annotations

import os
import threading

import pytest

import btc
from btc.ast import Decorator, Leaf, Sequence
from btc.cli import main
from btc.convert import convert, dumps, load
from btc.convert.xml import BTXMLError, from_xml, to_xml
from btc.errors import BTError


def one_tree(body_xml: str, extra: str = "") -> str:
    return f'<root BTCPP_format="4"><BehaviorTree ID="main">{body_xml}</BehaviorTree>{extra}</root>'


def including(path: str) -> str:
    return (
        f'<root BTCPP_format="4"><include path="{path}"/>'
        '<BehaviorTree ID="main"><a/></BehaviorTree></root>'
    )


def deep_xml(n: int) -> str:
    return one_tree("<Inverter>" * n + "<a/>" + "</Inverter>" * n)


# -- size ----------------------------------------------------------------------------------------


def test_a_tree_100000_deep_imports_and_exports():
    module = from_xml(deep_xml(100_000))
    node, levels = module.trees[0].body, 0
    while isinstance(node, Decorator):
        node, levels = node.child, levels + 1
    assert levels == 100_000 and node == Leaf("a")
    xml = to_xml(module)
    assert xml.count("<Inverter>") == 100_000
    assert from_xml(xml).trees[0].body == module.trees[0].body


def test_export_indentation_stops_growing_so_the_text_is_linear_in_the_depth():
    xml = to_xml(from_xml(deep_xml(5_000)))
    longest = max(len(line) for line in xml.splitlines())
    assert longest < 2 * 100 + 40  # 100 indented levels, then flat
    assert len(xml) < 5_000 * 2 * (2 * 100 + 20)


def test_a_100000_wide_sequence_imports_with_foreign_node_kinds():
    # every <x> has no children and there is no model: kind_of decides each, once per name
    body = "".join(f'<Thing{i % 5} v="{i}"/>' for i in range(100_000))
    module = from_xml(one_tree(f"<Sequence>{body}</Sequence>"))
    seq = module.trees[0].body
    assert isinstance(seq, Sequence) and len(seq.children) == 100_000
    assert seq.children[7] == Leaf("Thing2", (7,))


# -- nothing from XML breaks out of the .bt text ------------------------------------------------


@pytest.mark.parametrize(
    "port",
    [
        '<input_port name="x" type="int&#10;tree evil: right&#10;#"/>',
        '<input_port name="x&#10;tree evil: right" type="int"/>',
        '<input_port name="x, y" type="int"/>',
        '<input_port name="x:y"/>',
        '<input_port name="x" type="f(int, int)"/>',
        '<input_port name="x" type=""/>',
    ],
)
def test_a_port_name_or_type_that_cannot_be_kept_is_an_error_at_its_line(port):
    text = one_tree(
        '<a x="1"/>', f'\n<TreeNodesModel><Action ID="a">{port}</Action></TreeNodesModel>'
    )
    with pytest.raises(BTXMLError) as e:
        from_xml(text, "t.xml")
    assert e.value.line == 2 and "port" in e.value.message


def test_port_attribute_names_from_instances_are_checked_too():
    with pytest.raises(BTXMLError) as e:
        from_xml(one_tree('\n<a x:y="1"/>'), "t.xml")
    assert e.value.line == 2


def test_cpp_types_with_templates_are_kept():
    model = '<Action ID="a"><input_port name="x" type="std::map&lt;int, std::string&gt;"/></Action>'
    text = dumps(
        from_xml(one_tree('<a x="1"/>', f"<TreeNodesModel>{model}</TreeNodesModel>")), "bt"
    )
    assert "# xml a: action(x: std::map<int, std::string>)" in text


def test_strings_from_xml_stay_strings_in_the_bt_text():
    hostile = "q&quot;\\&#10;tree evil: right&#10;#"
    text = dumps(from_xml(one_tree(f'<a x="{hostile}" _skipIf="c&#10;tree z: y"/>')), "bt")
    module = btc.parse(text)
    assert [t.name for t in module.trees] == ["main"]
    assert module.trees[0].body == Decorator(
        "_skipIf", ("c\ntree z: y",), Leaf("a", ('q"\\\ntree evil: right\n#',))
    )


def test_an_import_comment_that_is_no_json_string_is_an_error():
    for bad in ['"a\\qb"', '"a\nb"']:
        text = (
            f'<root BTCPP_format="4"><!-- btc import {bad} -->'
            '<BehaviorTree ID="main"><a/></BehaviorTree></root>'
        )
        with pytest.raises(BTXMLError, match="holds no file name"):
            from_xml(text, "t.xml")


def test_a_file_of_only_trees_from_imported_files_is_refused_and_the_output_kept(tmp_path):
    src = tmp_path / "in.xml"
    src.write_text(
        '<root BTCPP_format="4"><!-- btc from "x.bt" --><BehaviorTree ID="a"><x/></BehaviorTree>'
        '<!-- btc from "x.bt" --><BehaviorTree ID="b"><y/></BehaviorTree></root>',
        encoding="utf-8",
    )
    out = tmp_path / "out.bt"
    out.write_text("tree main: keep\n", encoding="utf-8")
    assert main(["convert", str(src), "-o", str(out)]) == 2
    assert out.read_text(encoding="utf-8") == "tree main: keep\n"


def test_the_tree_to_execute_is_kept_even_after_a_from_comment():
    text = (
        '<root BTCPP_format="4"><!-- btc from "x.bt" -->'
        '<BehaviorTree ID="main"><a/></BehaviorTree></root>'
    )
    assert [t.name for t in from_xml(text).trees] == ["main"]


def test_a_module_without_trees_is_not_written(tmp_path):
    with pytest.raises(BTError, match="no tree"):
        dumps(btc.ast.Module((), []), "bt")


# -- user mistakes are BTErrors with a position ----------------------------------------------------


def test_non_finite_floats_stay_strings():
    model = (
        '<Action ID="a"><input_port name="x" type="double"/>'
        '<input_port name="y" type="double"/></Action>'
    )
    module = from_xml(
        one_tree('<a x="nan" y="-inf"/>', f"<TreeNodesModel>{model}</TreeNodesModel>")
    )
    assert module.trees[0].body == Leaf("a", ("nan", "-inf"))
    assert btc.parse(dumps(module, "bt")).trees[0].body == Leaf("a", ("nan", "-inf"))
    assert 'x="nan" y="-inf"' in to_xml(module)


def test_integers_longer_than_python_converts_stay_strings():
    digits = "9" * 5000
    module = from_xml(one_tree(f'<a x="{digits}"/>'))
    assert module.trees[0].body == Leaf("a", (digits,))
    assert f'x="{digits}"' in to_xml(module)


@pytest.mark.parametrize("node", ["<my-action/>", '<Action ID="a b"/>', "<é/>", "<a.b/>"])
def test_xml_names_that_are_no_bt_names_round_trip(node):
    module = from_xml(one_tree(node))
    back = from_xml(to_xml(btc.parse(dumps(module, "bt"))))
    assert back.trees[0].body == module.trees[0].body


# -- <include> -------------------------------------------------------------------------------------


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs here")
def test_including_a_fifo_is_an_error_not_a_hang(tmp_path):
    os.mkfifo(tmp_path / "fifo.xml")
    main_xml = tmp_path / "main.xml"
    main_xml.write_text(
        including("fifo.xml"),
        encoding="utf-8",
    )
    result: list[BaseException | None] = []

    def run() -> None:
        try:
            load(main_xml)
            result.append(None)
        except BaseException as e:  # noqa: BLE001 - handed to the test thread
            result.append(e)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(60)
    if thread.is_alive():  # unblock the reader so the test process can end
        fd = os.open(tmp_path / "fifo.xml", os.O_WRONLY | os.O_NONBLOCK)
        os.close(fd)
        pytest.fail("<include> of a FIFO blocked")
    assert isinstance(result[0], BTXMLError) and "not a regular file" in result[0].message


def test_including_a_file_that_is_no_xml_never_quotes_it(tmp_path, capsys):
    secret = tmp_path / "secret.txt"
    secret.write_text("root:SECRET-HASH:19000:0:99999:7:::\n", encoding="utf-8")
    main_xml = tmp_path / "main.xml"
    main_xml.write_text(
        including(str(secret)),
        encoding="utf-8",
    )
    assert main(["convert", str(main_xml), "-o", str(tmp_path / "o.bt")]) == 2
    err = capsys.readouterr().err
    assert "malformed XML" in err and "SECRET" not in err


def test_including_an_xml_file_that_is_not_a_tree_never_quotes_it(tmp_path):
    other = tmp_path / "other.xml"
    other.write_text("<config><password>SECRET</password></config>\n", encoding="utf-8")
    main_xml = tmp_path / "main.xml"
    main_xml.write_text(
        including("other.xml"),
        encoding="utf-8",
    )
    with pytest.raises(BTXMLError) as e:
        convert(main_xml, tmp_path / "o.bt")
    assert "expected a <root>" in e.value.message
    assert "SECRET" not in e.value.render() and "config" not in e.value.render()


def test_an_oversized_include_is_refused(tmp_path, monkeypatch):
    import btc.convert.xml.reader as reader

    monkeypatch.setattr(reader, "MAX_INCLUDE_BYTES", 100)
    big = tmp_path / "big.xml"
    big.write_text('<root BTCPP_format="4">' + " " * 200 + "</root>", encoding="utf-8")
    main_xml = tmp_path / "main.xml"
    main_xml.write_text(
        including("big.xml"),
        encoding="utf-8",
    )
    with pytest.raises(BTXMLError, match="larger than"):
        from_xml(main_xml.read_text(encoding="utf-8"), str(main_xml))


def test_include_still_reads_a_tree_file(tmp_path):
    (tmp_path / "sub.xml").write_text(
        '<root BTCPP_format="4"><BehaviorTree ID="sub"><b/></BehaviorTree></root>', encoding="utf-8"
    )
    text = (
        '<root BTCPP_format="4" main_tree_to_execute="main"><include path="sub.xml"/>'
        '<BehaviorTree ID="main"><SubTree ID="sub"/></BehaviorTree></root>'
    )
    module = from_xml(text, str(tmp_path / "main.xml"))
    assert sorted(t.name for t in module.trees) == ["main", "sub"]


def test_an_empty_id_is_an_error_at_its_line():
    with pytest.raises(BTXMLError, match="needs an ID") as e:
        from_xml(one_tree('\n<Action ID=""/>'), "t.xml")
    assert e.value.line == 2


def test_the_same_attribute_decorator_twice_on_one_node_is_refused():
    # found by the differential test: the XML would carry the attribute twice (malformed)
    module = btc.parse('tree main: _description("a") not _description("b") _description("c") x\n')
    with pytest.raises(BTXMLError, match="two _description on one node"):
        to_xml(module)
    assert '<Inverter _description="a">' in to_xml(
        btc.parse('tree main: _description("a") not x\n')
    )
