"""BehaviorTree.CPP XML: export names, import of v3/v4 files, errors pointing at the XML line."""

from __future__ import annotations

from pathlib import Path

import pytest
from btcpp_rules import violations

import btc
from btc.ast import Decorator, Fallback, Leaf, Module, Parallel, Ref, Sequence, TreeDef
from btc.convert import dumps, load
from btc.convert.xml import BTXMLError, BTXMLWarning, from_xml, load_xml, to_xml
from btc.errors import BTError
from btc.vocabulary import Vocabulary

XML = Path(__file__).parent / "xml"
FILES = sorted(XML.rglob("*.xml"))


def one_tree(body_xml: str, extra: str = "") -> str:
    return (
        f'<root BTCPP_format="4" main_tree_to_execute="T"><BehaviorTree ID="T">{body_xml}'
        f"</BehaviorTree>{extra}</root>"
    )


def body(text: str):
    return from_xml(text).trees[0].body


# -- export ------------------------------------------------------------------------------------


def test_export_declares_format_4_and_the_main_tree():
    xml = to_xml(btc.parse("tree helper: a\ntree main: helper\n"))
    assert '<root BTCPP_format="4" main_tree_to_execute="main">' in xml
    assert '<BehaviorTree ID="helper">' in xml and '<BehaviorTree ID="main">' in xml


def test_memoryless_nodes_export_as_reactive_and_memory_nodes_as_plain():
    xml = to_xml(btc.parse("tree main: sequence(fallback(a), sequence*(b), fallback*(c))"))
    for tag in ("<ReactiveSequence>", "<ReactiveFallback>", "<Sequence>", "<Fallback>"):
        assert tag in xml


def test_parallel_star_exports_success_count_and_the_matching_failure_count():
    xml = to_xml(btc.parse("tree main: parallel*(2, a, b, c, d)"))
    # FAILURE once more than N - m = 2 children fail, i.e. when 3 have failed
    assert '<Parallel success_count="2" failure_count="3">' in xml


@pytest.mark.parametrize(
    ("source", "tag", "kind", "port"),
    [
        ("parallel(1, a, b)", '<BtcParallel success_count="1">', "Control", "success_count"),
        ("repeat(3) a", '<BtcRepeat num_cycles="3">', "Decorator", "num_cycles"),
        ("retry(2) a", '<BtcRetry num_attempts="2">', "Decorator", "num_attempts"),
    ],
)
def test_btc_nodes_without_a_behaviortree_cpp_equivalent_export_as_declared_custom_nodes(
    source, tag, kind, port
):
    told: list[str] = []
    xml = to_xml(btc.parse(f"tree main: {source}"), warn=told.append)
    assert tag in xml
    name = tag.split()[0][1:]
    assert f'<{kind} ID="{name}">\n      <input_port name="{port}" type="int"/>' in xml
    assert len(told) == 1 and f"<{name}>" in told[0] and "no BehaviorTree.CPP equivalent" in told[0]
    # and they come back as btc's own nodes
    assert from_xml(xml).root.body == btc.parse(f"tree main: {source}").root.body


def test_the_warning_defaults_to_a_python_warning():
    with pytest.warns(BTXMLWarning, match="BtcRepeat"):
        to_xml(btc.parse("tree main: repeat(2) a"))


@pytest.mark.parametrize(
    ("source", "tag"),
    [
        ("not a", "<Inverter>"),
        ("force_success a", "<ForceSuccess>"),
        ("force_failure a", "<ForceFailure>"),
        ("repeat*(3) a", '<Repeat num_cycles="3">'),
        ("retry*(2) a", '<RetryUntilSuccessful num_attempts="2">'),
        ("retry*(-1) a", '<RetryUntilSuccessful num_attempts="-1">'),
        ("sub", '<SubTree ID="sub"/>'),
    ],
)
def test_decorators_and_references_export_under_behaviortree_cpp_names(source, tag):
    assert tag in to_xml(btc.parse(f"tree main: {source}\ntree sub: x\n"))


def test_leaf_ports_are_named_after_the_vocabulary_parameters():
    vocab = Vocabulary("v")

    @vocab.condition
    def enemy(ctx, dx: int, dy: int) -> bool:
        return False

    xml = to_xml(btc.parse("tree main: enemy(1, -2)"), [vocab])
    assert '<enemy dx="1" dy="-2"/>' in xml
    assert '<Condition ID="enemy">' in xml and '<input_port name="dx" type="int"/>' in xml


def test_leaf_ports_without_a_vocabulary_are_arg0_arg1():
    xml = to_xml(btc.parse('tree main: say("hi", 2.5, true)'))
    assert '<say arg0="hi" arg1="2.5" arg2="true"/>' in xml
    assert '<input_port name="arg1" type="double"/>' in xml


def test_a_leaf_named_like_a_builtin_node_type_uses_the_explicit_form():
    xml = to_xml(Module((), (TreeDef("main", Sequence([Leaf("Sequence"), Leaf("Inverter")])),)))
    assert '<Action ID="Sequence"/>' in xml and '<Action ID="Inverter"/>' in xml
    assert from_xml(xml).trees[0].body == Sequence([Leaf("Sequence"), Leaf("Inverter")])


def test_attribute_values_are_escaped():
    xml = to_xml(btc.parse('tree main: say("<a href=\\"x\\">&\\n")'))
    assert 'arg0="&lt;a href=&quot;x&quot;&gt;&amp;&#10;"' in xml
    assert body(xml) == Leaf("say", ('<a href="x">&\n',))


def test_characters_xml_cannot_carry_are_an_error():
    with pytest.raises(BTXMLError, match="U\\+0001"):
        to_xml(Module((), (TreeDef("main", Leaf("say", ("\x01",))),)))


def test_a_name_used_as_leaf_and_as_decorator_is_an_error():
    module = Module((), (TreeDef("main", Sequence([Leaf("x"), Decorator("x", (), Leaf("y"))])),))
    with pytest.raises(BTXMLError, match="both as an action and as a decorator"):
        to_xml(module)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_reexported_test_files_follow_behaviortree_cpp_rules(path):
    assert violations(to_xml(load_xml(path))) == []


def test_exported_examples_follow_behaviortree_cpp_rules():
    root = Path(__file__).parent.parent.parent
    for source in [*root.glob("examples/*.bt"), *root.glob("examples/features/*.bt")]:
        assert violations(to_xml(btc.parse_file(source))) == [], source


# -- import ------------------------------------------------------------------------------------


def test_v4_compact_form_imports_leaves_with_their_ports_as_arguments():
    tree = body(
        one_tree('<ReactiveSequence><Go speed="0.5" where="home"/><Stop/></ReactiveSequence>')
    )
    assert tree == Sequence([Leaf("Go", (0.5, "home")), Leaf("Stop")])


def test_explicit_action_and_condition_forms_import_as_leaves():
    tree = body(one_tree('<Fallback><Condition ID="Ok" level="3"/><Action ID="Fix"/></Fallback>'))
    assert tree == Fallback([Leaf("Ok", (3,)), Leaf("Fix")], memory=True)


def test_v3_file_without_format_imports_old_names():
    module = load_xml(XML / "v3_patrol.xml")
    assert [t.name for t in module.trees] == ["Patrol", "Report"]
    patrol = module.trees[0].body
    assert isinstance(patrol, Sequence) and patrol.memory  # SequenceStar
    assert patrol.children[1] == Decorator("retry*", (3,), Leaf("MoveBase", ("1;2;3",)))
    assert patrol.children[2] == Parallel(
        2, [Leaf("Scan", (0.5,)), Leaf("Listen"), Decorator("not", (), Leaf("Alarm"))]
    )
    # SubTreePlus; its __autoremap is BehaviorTree.CPP 4's _autoremap, kept as a decorator
    assert patrol.children[3] == Decorator("_autoremap", ("true",), Leaf("Report"))


def test_include_paths_are_relative_to_the_including_file():
    module = load_xml(XML / "v4_door.xml")
    assert [t.name for t in module.trees] == ["MainTree", "CloseDoor"]
    assert "RetryUntilSuccessful" not in dumps(module, "bt")


def test_tree_nodes_model_types_decide_argument_types():
    main = load_xml(XML / "v4_door.xml").trees[0].body
    # label="007" is a std::string port; speed a double, careful a bool
    assert main.children[1].child == Leaf("PassThroughDoor", (0.8, True, "007"))


def test_undeclared_ports_read_as_numbers_only_when_spelled_like_btc_literals():
    tree = body(one_tree('<X a="1" b="1.5" c="1.50" d="true" e="True" f="{bb}" g="-0"/>'))
    assert tree == Leaf("X", (1, 1.5, "1.50", True, "True", Ref("bb"), "-0"))


def test_main_tree_to_execute_becomes_the_root():
    text = (
        '<root BTCPP_format="4" main_tree_to_execute="B">'
        '<BehaviorTree ID="A"><AlwaysSuccess/></BehaviorTree>'
        '<BehaviorTree ID="B"><SubTree ID="A"/></BehaviorTree></root>'
    )
    assert from_xml(text).root.name == "B"


def test_unknown_controls_keep_their_name_ports_and_children():
    module = load_xml(XML / "nav_replanning.xml")
    top = module.trees[0].body
    assert top.name == "RecoveryNode" and top.args == (4,)
    assert isinstance(top.child, Sequence) and len(top.child.children) == 2
    assert "# xml RecoveryNode: control(number_of_retries)" in dumps(module, "bt")


def test_xml_to_bt_to_xml_keeps_every_node_and_port():
    for path in FILES:
        first = to_xml(load_xml(path))
        bt_text = dumps(load_xml(path), "bt")
        again = to_xml(btc.parse(bt_text, filename="x.bt"))
        assert again == first, path


def test_output_ports_survive_in_the_model():
    bt_text = dumps(load_xml(XML / "v4_door.xml"), "bt")
    assert "out passed: int" in bt_text
    assert '<output_port name="passed" type="int"/>' in to_xml(btc.parse(bt_text))


# -- errors ------------------------------------------------------------------------------------


def error_of(text: str, filename: str = "t.xml") -> BTError:
    with pytest.raises(BTError) as info:
        from_xml(text, filename)
    return info.value


def test_malformed_xml_names_the_line_and_column():
    err = error_of('<root BTCPP_format="4">\n  <BehaviorTree ID="T">\n    <Go>\n</root>')
    assert err.line == 4 and err.column == 3 and "mismatched tag" in err.message
    assert err.render().startswith("t.xml:4:3: error: malformed XML")


def test_missing_subtree_points_at_the_subtree_line():
    err = error_of(one_tree('\n<Sequence>\n<SubTree ID="Nope"/>\n</Sequence>'))
    assert err.line == 3 and "Nope" in err.message


def test_decorator_without_a_child_is_an_error_at_its_line():
    err = error_of(one_tree("<Sequence>\n<Inverter/>\n</Sequence>"))
    assert err.line == 2 and "exactly one child" in err.message


def test_decorator_with_two_children_is_an_error():
    err = error_of(one_tree("<Repeat num_cycles='2'><A/><B/></Repeat>"))
    assert "exactly one child, it has 2" in err.message


def test_recursive_subtrees_are_an_error_naming_the_cycle():
    text = (
        '<root BTCPP_format="4"><BehaviorTree ID="A"><SubTree ID="B"/></BehaviorTree>\n'
        '<BehaviorTree ID="B">\n<Sequence><SubTree ID="A"/></Sequence></BehaviorTree></root>'
    )
    err = error_of(text)
    assert "recursive subtrees: A -> B -> A" in err.message and err.line == 3


def test_entity_declarations_are_refused():
    text = '<?xml version="1.0"?>\n<!DOCTYPE root [<!ENTITY x "boom">]>\n<root>&x;</root>'
    assert "entity declarations are not allowed" in error_of(text).message


def test_external_entities_are_never_loaded(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("SECRET", encoding="utf-8")
    text = (
        f'<?xml version="1.0"?>\n<!DOCTYPE root [<!ENTITY x SYSTEM "file://{secret}">]>\n'
        '<root BTCPP_format="4"><BehaviorTree ID="T"><Go a="&x;"/></BehaviorTree></root>'
    )
    err = error_of(text)
    assert "SECRET" not in err.render()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("<tree/>", "expected a <root> element"),
        ('<root BTCPP_format="5"/>', 'BTCPP_format="5" is not supported'),
        ("<root/>", "no <BehaviorTree>"),
        ('<root><BehaviorTree ID="T"/></root>', "exactly one child node"),
        ('<root><BehaviorTree ID="T"><A/></BehaviorTree><Junk/></root>', "unexpected <Junk>"),
        (
            '<root main_tree_to_execute="Z"><BehaviorTree ID="T"><A/></BehaviorTree></root>',
            "names no",
        ),
        ("", "malformed XML"),
        ('<root><include path="missing.xml"/></root>', "cannot include missing.xml"),
    ],
)
def test_bad_files_give_clear_errors(text, message, tmp_path):
    with pytest.raises(BTError, match=message):
        from_xml(text, str(tmp_path / "t.xml"))


def test_an_include_cycle_is_an_error(tmp_path):
    (tmp_path / "a.xml").write_text('<root><include path="b.xml"/></root>', encoding="utf-8")
    (tmp_path / "b.xml").write_text('<root><include path="a.xml"/></root>', encoding="utf-8")
    with pytest.raises(BTError, match="includes itself"):
        load(tmp_path / "a.xml")
