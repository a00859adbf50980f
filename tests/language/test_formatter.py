"""The formatter: AST to canonical source (btc/formatter.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from smallstack import on_small_stack
from strategies import modules, nodes

from btc.ast import (
    Decorator,
    Fallback,
    Import,
    Leaf,
    Module,
    Parallel,
    Sequence,
    TreeDef,
    depth,
    get,
)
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


# --- the author's layout (issue 24) ---------------------------------------------------------


def test_a_hand_written_block_stays_a_block():
    source = "tree main:\n    fallback:\n        holding\n        sequence*:\n            a\n"
    assert format(parse(source)) == source


def test_a_tree_written_on_one_line_stays_on_one_line():
    assert format(parse("tree main: fallback(a, b)\n")) == "tree main: fallback(a, b)\n"


def test_a_node_written_on_one_line_in_a_block_stays_on_one_line():
    source = "tree main:\n    fallback:\n        sequence(a, b)\n        c\n"
    assert format(parse(source)) == source


def test_a_block_that_would_fit_on_one_line_is_not_joined():
    source = "tree t:\n    sequence:\n        a\n        b\n"
    assert format(parse(source), width=88) == source
    assert format(Module([], [parse(source).trees[0]])) == "tree t: sequence(a, b)\n"  # no source


def test_a_compact_form_too_long_for_the_width_becomes_a_block():
    assert format(parse("tree t: sequence(aaaa, bbbb)\n"), width=24) == (
        "tree t:\n    sequence(aaaa, bbbb)\n"
    )
    assert format(parse("tree t:\n    sequence(aaaa, bbbb)\n"), width=23) == (
        "tree t:\n    sequence:\n        aaaa\n        bbbb\n"
    )


def test_a_compact_form_spanning_lines_without_a_trailing_comma_is_joined():
    assert format(parse("tree t: sequence(a,\n    b)\n")) == "tree t: sequence(a, b)\n"


def test_a_trailing_comma_keeps_a_compact_form_one_child_per_line():
    source = "tree t: fallback(sequence(a, b), c,)\n"
    assert format(parse(source)) == "tree t: fallback(\n    sequence(a, b),\n    c,\n)\n"


def test_children_of_an_exploded_node_that_do_not_fit_are_exploded_too():
    source = "tree t: fallback(sequence(aaaaaaaaaa, bbbbbbbbbb), c,)\n"
    assert format(parse(source), width=30) == (
        "tree t: fallback(\n"
        "    sequence(\n"
        "        aaaaaaaaaa,\n"
        "        bbbbbbbbbb,\n"
        "    ),\n"
        "    c,\n"
        ")\n"
    )


def test_an_exploded_parallel_has_its_threshold_on_a_line_of_its_own():
    source = "tree t:\n    not parallel(2, a, b,)  # vote\n"
    expected = "tree t:\n    not parallel(\n        2,\n        a,\n        b,\n    )  # vote\n"
    assert format(parse(source)) == expected
    assert format(parse(expected)) == expected


def test_comments_inside_an_exploded_node_stay_inside_it():
    source = "tree t: fallback(\n    # first\n    a,  # the a\n    b,\n    # last\n)  # after\n"
    assert format(parse(source)) == source


def test_a_decorator_written_as_a_block_stays_a_block():
    source = "tree t:\n    sequence:\n        retry(3):  # up to three times\n            right\n"
    assert format(parse(source)) == source
    prefixed = "tree t:\n    not retry(3):\n        fallback:\n            a\n            b\n"
    assert format(parse(prefixed)) == prefixed


def test_a_decorator_prefix_stays_a_prefix():
    assert format(parse("tree t:\n    retry(3) right\n")) == "tree t:\n    retry(3) right\n"


def test_one_line_trees_written_together_stay_together():
    source = "tree a: x\ntree b: y\n\n\ntree c: z\n"
    assert format(parse(source)) == "tree a: x\ntree b: y\n\ntree c: z\n"


def test_a_block_tree_is_set_apart_by_a_blank_line():
    source = "tree a: x\ntree b:\n    sequence(p, q)\ntree c: z\n"
    assert format(parse(source)) == "tree a: x\n\ntree b:\n    sequence(p, q)\n\ntree c: z\n"


def test_aligned_end_of_line_comments_stay_aligned():
    source = (
        "import platformer      # the game\n"
        "\n"
        "tree main:             # the root\n"
        "    fallback:          # priorities\n"
        "        right()        # walk\n"
    )
    expected = source.replace("right()        #", "right          #")
    assert format(parse(source)) == expected


def test_a_run_of_aligned_comments_moves_as_one_when_code_reaches_it():
    source = "tree t:\n    sequence:\n        aaa # one\n        b   # two\n"
    assert format(parse(source)) == (
        "tree t:\n    sequence:\n        aaa  # one\n        b    # two\n"
    )


def test_a_lone_comment_on_a_line_as_written_keeps_its_column():
    source = "tree t:\n    sequence:\n        a        # wide\n        b\n"
    assert format(parse(source)) == source


def test_a_lone_comment_on_a_rewritten_line_follows_its_code_after_two_spaces():
    source = "tree t:\n    sequence:\n        a()      # call\n        b\n"
    assert format(parse(source)) == "tree t:\n    sequence:\n        a  # call\n        b\n"


@st.composite
def hand_written(draw):
    """A random module written by hand: each control as a block (where a block may stand),
    on one line, or exploded with a trailing comma; each decorator as a prefix or a block; end-of-
    line comments, some aligned, and own-line comments.  Returns the source, the module and
    the (tree index, address) of every node written as a block or exploded."""
    module = draw(modules(max_trees=2))
    blocks: list[tuple[int, tuple[int, ...]]] = []
    exploded: list[tuple[int, tuple[int, ...]]] = []
    lines: list[str] = [f"import {format(i).split(' ', 1)[1]}" for i in module.imports]
    if lines:
        lines.append("")

    def compact(node):
        return format(node, width=10**9)

    def statement(node, indent, where, address, prefix=""):
        pad = " " * indent
        if isinstance(node, Decorator):
            call = compact(Decorator(node.name, node.args, Leaf("x")))[: -len(" x")]
            if draw(st.booleans()):
                blocks.append((where, address))
                lines.append(pad + prefix + call + ":")
                statement(node.child, indent + INDENT, where, address + (0,))
            else:
                statement(node.child, indent, where, address + (0,), prefix + call + " ")
            return
        core = node.children
        if not core or isinstance(node, Leaf):
            lines.append(pad + prefix + compact(node))
            return
        form = draw(st.sampled_from(["block", "line", "exploded"]))
        keyword = compact(node).split("(", 1)[0]
        if form == "line":
            lines.append(pad + prefix + compact(node))
        elif form == "block":
            blocks.append((where, address))
            head = f"{keyword}({node.threshold}):" if isinstance(node, Parallel) else keyword + ":"
            lines.append(pad + prefix + head)
            for i, child in enumerate(core):
                statement(child, indent + INDENT, where, address + (i,))
        else:
            exploded.append((where, address))
            lines.append(pad + prefix + keyword + "(")
            if isinstance(node, Parallel):
                lines.append(pad + " " * INDENT + f"{node.threshold},")
            for child in core:
                lines.append(pad + " " * INDENT + compact(child) + ",")
            lines.append(pad + ")")

    for where, tree in enumerate(module.trees):
        head = format(TreeDef(tree.name, Leaf("x"), tree.params)).rsplit(" ", 1)[0]
        if where:
            lines.append("")
        lines.append(head)
        statement(tree.body, INDENT, where, ())
    out = []
    column = draw(st.sampled_from([30, 50]))
    for number, line in enumerate(lines):
        if draw(st.integers(0, 4)) == 0:
            out.append(" " * draw(st.integers(0, 12)) + f"# own {number}")
        if line.strip() and draw(st.integers(0, 2)) == 0:
            line = line.ljust(column if draw(st.booleans()) else len(line) + 2) + f"# end {number}"
        out.append(line)
    return "\n".join(out) + "\n", module, blocks, exploded


def _is_block(node):
    """Whether ``node`` of a parsed module stands as a block: a control ending with its last
    child (not with a ')'), or a decorator whose child is on a later line."""
    if isinstance(node, Decorator):
        return node.child.span.line > node.span.line
    last = node.children[-1].span
    return (node.span.end_line, node.span.end_column) == (last.end_line, last.end_column)


@given(hand_written(), st.integers(min_value=20, max_value=120))
def test_hand_written_layouts_are_kept_and_formatting_is_idempotent(case, width):
    source, module, blocks, exploded = case
    parsed = parse(source)
    assert parsed == module
    once = format(parsed, width=width)
    again = parse(once)
    assert again == module
    assert [c.text for c in again.comments] == [c.text for c in parsed.comments]
    assert format(again, width=width) == once
    for where, address in blocks:
        assert _is_block(get(again.trees[where].body, address)), (address, once)
    for where, address in exploded:
        node = get(again.trees[where].body, address)
        assert not _is_block(node) and node.span.end_line > node.span.line, (address, once)


def test_an_edited_node_does_not_take_a_removed_childs_comma_for_a_trailing_comma():
    module = parse("tree t: fallback(a, b, c)\n")
    tree = module.trees[0]
    body = tree.body.with_children(tree.body.children[:2])  # keeps the span of all three
    edited = module.with_children([TreeDef(tree.name, body, span=tree.span)])
    assert format(edited) == "tree t: fallback(a, b)\n"
