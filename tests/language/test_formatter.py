"""The formatter: AST to canonical source (btc/formatter.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from smallstack import on_small_stack
from strategies import modules, nodes

from btc.ast import Decorator, Fallback, Import, Leaf, Module, Parallel, Sequence, TreeDef, depth
from btc.formatter import INDENT, format, format_value
from btc.parser import parse, parse_expr

EXAMPLES = sorted((Path(__file__).parents[2] / "examples").rglob("*.bt"))


def leaf(name, *args):
    return Leaf(name, args)


# --- canonical layout ---------------------------------------------------------------------


def test_module_layout_imports_blank_line_trees_separated_by_blank_lines():
    module = Module(
        [Import("platformer"), Import("lib/x.bt", is_file=True)],
        [TreeDef("a", leaf("x")), TreeDef("b", leaf("y"))],
    )
    assert format(module) == 'import platformer\nimport "lib/x.bt"\n\ntree a: x\n\ntree b: y\n'


def test_module_without_imports_starts_with_the_first_tree():
    assert format(Module([], [TreeDef("a", leaf("x"))])) == "tree a: x\n"


def test_short_nodes_are_printed_compact():
    node = Fallback([Sequence([leaf("enemy", 1, 0), leaf("shoot")]), leaf("right")])
    assert format(node) == "fallback(sequence(enemy(1, 0), shoot), right)"


def test_long_nodes_are_printed_in_block_form_with_four_space_indentation():
    node = Fallback([Sequence([leaf("enemy", 1, 0), leaf("shoot")]), leaf("right")])
    assert format(node, width=32) == ("fallback:\n    sequence(enemy(1, 0), shoot)\n    right")


def test_block_form_is_chosen_per_node_by_remaining_width():
    inner = Sequence([leaf("a" * 10), leaf("b" * 10)])
    tree = TreeDef("t", Fallback([inner, leaf("c")]))
    inner_line = "        sequence(aaaaaaaaaa, bbbbbbbbbb)"
    assert format(tree, width=len(inner_line)) == f"tree t:\n    fallback:\n{inner_line}\n        c"
    compact = "tree t: fallback(sequence(aaaaaaaaaa, bbbbbbbbbb), c)"
    assert format(tree, width=len(compact)) == compact
    assert format(tree, width=len(compact) - 1) == (
        "tree t:\n    fallback(sequence(aaaaaaaaaa, bbbbbbbbbb), c)"
    )


def test_a_node_exactly_as_wide_as_the_width_is_compact():
    node = Sequence([leaf("a"), leaf("b")])  # "sequence(a, b)" is 14 characters
    assert format(node, width=14) == "sequence(a, b)"
    assert format(node, width=13) == "sequence:\n    a\n    b"


def test_decorator_prefixes_stay_on_the_line_of_the_decorated_node():
    node = Decorator("not", (), Decorator("repeat", (2,), Sequence([leaf("a"), leaf("b")])))
    assert format(node, width=10) == "not repeat(2) sequence:\n    a\n    b"


def test_canonical_spellings():
    node = parse_expr("selector*(invert a, selector(b), sequence*(c))")
    assert format(node) == "fallback*(not a, fallback(b), sequence*(c))"


def test_parallel_prints_its_threshold():
    node = Parallel(2, [leaf("a"), leaf("b")])
    assert format(node) == "parallel(2, a, b)"
    assert format(node, width=5) == "parallel(2):\n    a\n    b"


def test_empty_controls_are_always_compact():
    assert format(Sequence([]), width=1) == "sequence()"
    assert format(Parallel(1, []), width=1) == "parallel(1)"


def test_leaves_too_long_for_the_width_stay_on_one_line():
    assert format(Decorator("not", (), leaf("x" * 50)), width=10) == "not " + "x" * 50


def test_tree_definition_is_compact_when_it_fits():
    assert format(TreeDef("t", Sequence([leaf("a")]))) == "tree t: sequence(a)"


@pytest.mark.parametrize(
    ("value", "text"),
    [
        (True, "true"),
        (False, "false"),
        (0, "0"),
        (-2, "-2"),
        (1.5, "1.5"),
        (1e-05, "1e-05"),
        (1e16, "1e+16"),
        (-0.0, "-0.0"),
        ("a", '"a"'),
        ('q"b\\', '"q\\"b\\\\"'),
        ("\n\t\r", '"\\n\\t\\r"'),
        ("\x00\u2028", '"\\u0000\\u2028"'),
        ("é中😀", '"é中😀"'),
    ],
)
def test_literals_are_normalised(value, text):
    assert format_value(value) == text


def test_invalid_names_are_refused():
    with pytest.raises(ValueError):
        format(Leaf("os.system"))
    with pytest.raises(ValueError):
        format(Leaf("sequence"))


# --- round trips ----------------------------------------------------------------------------


@given(modules())
def test_parse_of_format_is_the_same_module(module):
    assert parse(format(module)) == module


@given(modules())
def test_format_is_stable_after_a_round_trip(module):
    text = format(module)
    assert format(parse(text)) == text


@given(nodes(), st.integers(min_value=10, max_value=100))
def test_trees_round_trip_at_any_width(node, width):
    text = format(TreeDef("t", node), width=width)
    assert parse(text).trees[0].body == node


@given(nodes(), st.integers(min_value=10, max_value=100))
def test_only_unbreakable_lines_exceed_the_width(node, width):
    text = format(TreeDef("t", node), width=width)
    for line in text.split("\n")[1:]:
        stripped = line.strip()
        indent = len(line) - len(stripped)
        if len(line) <= width or stripped.endswith(":") or indent >= width:
            continue
        core = parse_expr(stripped)
        while isinstance(core, Decorator):
            core = core.child
        assert isinstance(core, Leaf) or not core.children, line


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_examples_are_formatted_idempotently(path):
    once = format(parse(path.read_text(encoding="utf-8")))
    assert format(parse(once)) == once


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_examples_keep_their_comments(path):
    module = parse(path.read_text(encoding="utf-8"))
    again = parse(format(module))
    assert [c.text for c in again.comments] == [c.text for c in module.comments]
    assert again == module


# --- comments -------------------------------------------------------------------------------


COMMENTED = """\
# header
import platformer  # the game

# the root
tree main:
    fallback:  # priorities
        # first rule
        sequence:
            enemy(1, 0)
            shoot  # fire
            # end of the sequence
        right
    # end of main

tree multi: fallback(
    a,  # first
    b,
)
# end of file
"""


def test_comments_survive_formatting_in_place():
    assert (
        format(parse(COMMENTED))
        == """\
# header
import platformer  # the game

# the root
tree main:
    fallback:  # priorities
        # first rule
        sequence:
            enemy(1, 0)
            shoot  # fire
            # end of the sequence
        right
    # end of main

tree multi: fallback(
    a,  # first
    b,
)

# end of file
"""
    )


def test_a_node_holding_a_comment_is_printed_in_block_form():
    text = format(parse("tree t: sequence(a,  # why\n b)\n"))
    assert text == "tree t:\n    sequence:\n        a  # why\n        b\n"


def test_comments_inside_a_leaf_go_before_it():
    source = "tree t:\n    sequence:\n        f(1,  # one\n          2,  # two\n 3)\n        g\n"
    expected = (
        "tree t:\n    sequence:\n        # one\n        # two\n        f(1, 2, 3)\n        g\n"
    )
    assert format(parse(source)) == expected


def test_comment_text_is_kept_verbatim():
    text = format(parse("tree t: a  #   spaced   \ttabs\n"))
    assert text == "tree t: a  #   spaced   \ttabs\n"


@st.composite
def commented_sources(draw):
    """Canonical text of a random module with comments inserted at line ends and on their own
    lines (at random indentation, which comments may have anywhere)."""
    module = draw(modules(max_trees=2))
    width = draw(st.integers(min_value=20, max_value=88))
    lines = format(module, width=width).split("\n")
    out = []
    for number, line in enumerate(lines):
        if draw(st.integers(0, 3)) == 0:
            out.append(" " * draw(st.integers(0, 12)) + f"# own {number}")
        if line.strip() and draw(st.integers(0, 2)) == 0:
            line += f"  # end {number}"
        out.append(line)
    return "\n".join(out), width


@given(commented_sources())
def test_comments_survive_and_formatting_stays_idempotent(case):
    source, width = case
    module = parse(source)
    once = format(module, width=width)
    again = parse(once)
    assert again == module
    assert [c.text for c in again.comments] == [c.text for c in module.comments]
    assert format(again, width=width) == once


# --- deep and wide trees -----------------------------------------------------------------


def test_ten_thousand_deep_decorators_format_without_recursion_error():
    node = Leaf("x")
    for _ in range(10_000):
        node = Decorator("not", (), node)
    text = format(TreeDef("t", node))
    assert parse(text).trees[0].body == node


def test_ten_thousand_deep_sequences_format_and_round_trip():
    node = Leaf("x")
    for _ in range(10_000):
        node = Sequence([node, Leaf("y")])
    text = format(Module([], [TreeDef("t", node)]))
    assert depth(parse(text).trees[0].body) == 10_001
    assert parse(text).trees[0].body == node


def test_deep_tree_output_is_linear_in_its_size():
    node = Leaf("x")
    for _ in range(10_000):
        node = Sequence([node])
    assert len(format(node)) < 40 * 10_000


def test_comments_force_block_form_a_thousand_levels_deep_without_recursion():
    # Past the width every node is compact, unless a comment inside keeps it in block form:
    # then each level is a statement of its own, written from a stack (issue 13), here on a
    # thread too small for a recursion per level.
    levels = 1_000
    lines = ["tree t:"]
    for i in range(levels):
        lines.append(" " * INDENT * (i + 1) + f"sequence:  # level {i}")
    lines.append(" " * INDENT * (levels + 1) + "x  # the leaf")
    source = "\n".join(lines) + "\n"
    module = parse(source)
    text = on_small_stack(lambda: format(module))
    assert text == source


def test_a_file_header_comment_keeps_the_blank_line_after_it():
    text = "# header\n# more\n\nimport platformer\n\ntree main: right\n"
    assert format(parse(text)) == text
    joined = "# header\nimport platformer\n\ntree main: right\n"
    assert format(parse(joined)) == joined
