"""Import fixes found by reading BehaviorTree.CPP's own files (issue 12): tree IDs that are no
.bt names, the main tree of a file with <include>, and `_` attributes (pre/post conditions)."""

from __future__ import annotations

import pytest

import btc
from btc.convert import dumps
from btc.convert.xml import RESERVED_ATTRIBUTES, bt_name, from_xml, to_xml, xml_id


def xml_bt_xml(text: str, **kw) -> tuple[str, str]:
    """The .bt text of an XML text, and the XML written back from that .bt text."""
    bt = dumps(from_xml(text, **kw), "bt")
    return bt, to_xml(btc.parse(bt))


# -- tree IDs that are no .bt names ----------------------------------------------------------

ODD_IDS = ["Main Tree", "Main.Tree", "", "Türöffner", "检查门", "sequence", "__x", "a_b c"]


@pytest.mark.parametrize("tree_id", ODD_IDS)
def test_any_tree_id_gets_a_bt_name_and_comes_back(tree_id):
    text = (
        f'<root BTCPP_format="4" main_tree_to_execute="{tree_id}">'
        f'<BehaviorTree ID="{tree_id}"><Sequence><SubTree ID="{tree_id}!"/><A/></Sequence>'
        f'</BehaviorTree><BehaviorTree ID="{tree_id}!"><B/></BehaviorTree></root>'
    )
    bt, back = xml_bt_xml(text)
    assert btc.parse(bt).root.name == bt_name(tree_id)
    assert f'main_tree_to_execute="{tree_id}"' in back
    assert f'<BehaviorTree ID="{tree_id}">' in back
    assert f'<SubTree ID="{tree_id}!"/>' in back and f'<BehaviorTree ID="{tree_id}!">' in back


def test_the_mangling_is_documented_and_reversible():
    assert bt_name("Main Tree") == "__xMain_20_Tree"
    assert bt_name("") == "__x"
    assert bt_name("检查门") == "__x_68c0__67e5__95e8_"
    assert bt_name("main") == "main" and bt_name("a_b") == "a_b"
    # a name that already looks mangled is mangled again, so the two never meet
    assert bt_name("__xMain_20_Tree") != "__xMain_20_Tree"
    for name in [*ODD_IDS, "__xMain_20_Tree", "x_", "_", "__", "a__b_1f_"]:
        assert xml_id(bt_name(name)) == name


def test_node_ids_that_are_no_xml_tag_names_are_written_in_the_explicit_form():
    module = from_xml(
        '<root BTCPP_format="4"><BehaviorTree ID="T">'
        '<Action ID="go home" speed="1"/></BehaviorTree></root>'
    )
    bt = dumps(module, "bt")
    assert "__xgo_20_home(1)" in bt
    back = to_xml(btc.parse(bt))
    assert '<Action ID="go home" speed="1"/>' in back


# -- the main tree of a file with <include> ---------------------------------------------------


def test_the_files_own_tree_is_main_when_it_includes_others(tmp_path):
    (tmp_path / "lib.xml").write_text(
        '<root BTCPP_format="4"><BehaviorTree ID="Helper"><A/></BehaviorTree></root>',
        encoding="utf-8",
    )
    # the included tree comes first, and sorts first: BehaviorTree.CPP still runs "Top"
    main = tmp_path / "main.xml"
    main.write_text(
        '<root BTCPP_format="4"><include path="lib.xml"/>'
        '<BehaviorTree ID="Top"><SubTree ID="Helper"/></BehaviorTree></root>',
        encoding="utf-8",
    )
    module = btc.convert.load(main)
    assert module.root.name == "Top"
    assert 'main_tree_to_execute="Top"' in to_xml(module)


def test_an_empty_main_tree_to_execute_names_the_tree_with_the_empty_id():
    text = (
        '<root BTCPP_format="4" main_tree_to_execute="">'
        '<BehaviorTree ID="A"><X/></BehaviorTree><BehaviorTree ID=""><Y/></BehaviorTree></root>'
    )
    assert from_xml(text).root.name == "__x"


# -- "_" attributes: pre/post conditions, _autoremap, _description ----------------------------


def tree_xml(body: str, extra: str = "") -> str:
    return f'<root BTCPP_format="4"><BehaviorTree ID="T">{body}</BehaviorTree>{extra}</root>'


def test_a_reserved_attribute_on_a_node_btc_maps_to_its_own_is_kept():
    bt, back = xml_bt_xml(tree_xml('<Inverter _skipIf="true"><A/></Inverter>'))
    assert 'tree T: _skipIf("true") not A' in bt
    assert '<Inverter _skipIf="true">' in back


@pytest.mark.parametrize("attribute", RESERVED_ATTRIBUTES)
def test_every_reserved_attribute_comes_back_exactly_and_never_as_a_port(attribute):
    text = tree_xml(
        f'<Sequence><A p="1" {attribute}="x &lt; 2 &amp;&amp; y"/><A p="2"/></Sequence>'
    )
    bt, back = xml_bt_xml(text)
    assert "# xml A: action(p)" in bt  # the attribute is no port of A
    assert f'<A p="1" {attribute}="x &lt; 2 &amp;&amp; y"/>' in back
    assert '<A p="2"/>' in back  # not filled in as an empty script on the other instance
    assert f'name="{attribute}"' not in back  # and not declared in TreeNodesModel


def test_autoremap_on_a_subtree_is_not_a_subtree_port():
    text = tree_xml(
        '<SubTree ID="S" _autoremap="true"/>', '<BehaviorTree ID="S"><A/></BehaviorTree>'
    )
    bt, back = xml_bt_xml(text)
    assert "subtree" not in bt  # no directive: S has no ports
    assert '<SubTree ID="S" _autoremap="true"/>' in back


def test_several_attributes_keep_their_order_and_their_text():
    text = tree_xml('<Sequence _description="go" _while="true"><A/></Sequence>')
    bt, back = xml_bt_xml(text)
    assert '_description("go") _while("true") sequence*' in bt
    assert '<Sequence _description="go" _while="true">' in back


def test_a_bt_attribute_decorator_exports_as_the_attribute_of_its_child():
    xml = to_xml(btc.parse('tree main: _onFailure("n += 1") sequence(a, _skipIf("done") b)'))
    assert '<ReactiveSequence _onFailure="n += 1">' in xml
    assert '<b _skipIf="done"/>' in xml
    assert "_skipIf" not in xml.split("<TreeNodesModel>")[1]


@pytest.mark.parametrize(
    ("attribute", "what"),
    [("_skipIf", "pre-condition"), ("_onHalted", "post-condition"), ("_private", "attribute")],
)
def test_btc_refuses_to_run_a_reserved_attribute_instead_of_dropping_it(attribute, what):
    module = from_xml(tree_xml(f'<Inverter {attribute}="true"><AlwaysSuccess/></Inverter>'))
    with pytest.raises(btc.BTError, match=f"{attribute} {what}.*btc cannot run it"):
        btc.compile(module)
