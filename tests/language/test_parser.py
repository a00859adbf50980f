"""The parser: source text to AST (grammar/bt.lark, btc/parser.py)."""

from __future__ import annotations

import pytest
from hypothesis import given
from strategies import modules

from btc import BTSyntaxError
from btc.ast import (
    Comment,
    Decorator,
    Fallback,
    Import,
    Leaf,
    Module,
    Parallel,
    Sequence,
    Span,
    TreeDef,
    depth,
    size,
)
from btc.parser import parse, parse_expr, parse_file

DESIGN_EXAMPLE = """\
import platformer
tree main:
    fallback:
        sequence:
            enemy(1, 0)
            shoot
        avoid_gap          # reference to another tree
        right
tree avoid_gap:
    sequence:
        not obstacle(1, -1)
        jump
        right
tree compact: fallback(sequence(enemy(1, 0), shoot), right)
"""


def leaf(name, *args):
    return Leaf(name, args)


def body(text: str):
    return parse(text).trees[0].body


def test_design_example_parses_to_the_expected_ast():
    module = parse(DESIGN_EXAMPLE)
    main = Fallback(
        [Sequence([leaf("enemy", 1, 0), leaf("shoot")]), leaf("avoid_gap"), leaf("right")]
    )
    avoid = Sequence([Decorator("not", (), leaf("obstacle", 1, -1)), leaf("jump"), leaf("right")])
    compact = Fallback([Sequence([leaf("enemy", 1, 0), leaf("shoot")]), leaf("right")])
    assert module == Module(
        [Import("platformer")],
        [TreeDef("main", main), TreeDef("avoid_gap", avoid), TreeDef("compact", compact)],
    )


def test_block_and_compact_forms_give_the_same_ast():
    module = parse(DESIGN_EXAMPLE)
    assert module.tree("main").body.children[0] == module.tree("compact").body.children[0]


def test_selector_is_an_alias_of_fallback():
    assert body("tree t: selector(a, b)") == Fallback([leaf("a"), leaf("b")])
    assert body("tree t:\n    selector:\n        a\n") == Fallback([leaf("a")])


def test_star_marks_memory_variants():
    assert body("tree t: sequence*(a)") == Sequence([leaf("a")], memory=True)
    assert body("tree t: fallback*(a)") == Fallback([leaf("a")], memory=True)
    assert body("tree t: selector*(a)") == Fallback([leaf("a")], memory=True)
    assert body("tree t:\n    sequence*:\n        a\n") == Sequence([leaf("a")], memory=True)


def test_parallel_takes_its_threshold_first():
    expected = Parallel(2, [leaf("a"), leaf("b"), leaf("c")])
    assert body("tree t: parallel(2, a, b, c)") == expected
    assert body("tree t:\n    parallel(2):\n        a\n        b\n        c\n") == expected


def test_parallel_without_children_is_allowed_in_compact_form():
    assert body("tree t: parallel(1)") == Parallel(1, [])


def test_empty_controls_are_allowed():
    assert body("tree t: sequence()") == Sequence([])
    assert body("tree t: fallback*()") == Fallback([], memory=True)


def test_literal_arguments_of_every_type():
    node = body('tree t: f(3, -2, 1.5, -0.25, 1e3, 2.5E-3, "s", true, false)')
    assert node.args == (3, -2, 1.5, -0.25, 1000.0, 0.0025, "s", True, False)
    assert [type(a) for a in node.args] == [int, int, float, float, float, float, str, bool, bool]


def test_string_escapes_are_decoded():
    node = body(r'tree t: say("q\" b\\ n\n t\t r\r u\u00e9\u4e2d")')
    assert node.args == ('q" b\\ n\n t\t r\r u\u00e9\u4e2d',)


def test_a_surrogate_pair_escape_is_the_character_it_encodes():
    # as JSON reads "\ud83d\ude00"; a lone surrogate is a syntax error (test_syntax_errors.py)
    node = body(r'tree t: say("a\ud83d\ude00b\uDBFF\uDFFF")')
    assert node.args == ("a\U0001f600b\U0010ffff",)


def test_unicode_characters_are_allowed_inside_strings():
    assert body('tree t: say("héllo 😀")').args == ("héllo 😀",)


def test_leaf_with_empty_parentheses_is_a_plain_leaf():
    assert body("tree t: jump()") == leaf("jump")


def test_decorator_prefixes_apply_to_the_following_node():
    assert body("tree t: not x") == Decorator("not", (), leaf("x"))
    assert body("tree t: not not x") == Decorator("not", (), Decorator("not", (), leaf("x")))
    assert body("tree t: repeat(3) jump") == Decorator("repeat", (3,), leaf("jump"))
    assert body("tree t: force_success sequence(a, b)") == Decorator(
        "force_success", (), Sequence([leaf("a"), leaf("b")])
    )


def test_any_name_can_be_a_decorator():
    assert body("tree t: timeout(5) jump") == Decorator("timeout", (5,), leaf("jump"))


def test_invert_is_stored_as_not():
    assert body("tree t: invert x") == Decorator("not", (), leaf("x"))


def test_decorator_prefix_on_a_block_statement():
    node = body("tree t:\n    not sequence:\n        a\n        b\n")
    assert node == Decorator("not", (), Sequence([leaf("a"), leaf("b")]))


def test_decorator_in_block_form_takes_one_child():
    node = body("tree t:\n    repeat(2):\n        sequence(a, b)\n")
    assert node == Decorator("repeat", (2,), Sequence([leaf("a"), leaf("b")]))


def test_compact_forms_may_span_lines_inside_parentheses():
    text = "tree t: fallback(\n    a,\n        b,   # odd indentation is ignored here\n)\n"
    assert body(text) == Fallback([leaf("a"), leaf("b")])


def test_trailing_commas_are_allowed():
    assert body("tree t: sequence(a, b,)") == Sequence([leaf("a"), leaf("b")])
    assert body("tree t: f(1, 2,)") == leaf("f", 1, 2)


def test_any_consistent_indentation_is_accepted():
    text = "tree t:\n  sequence:\n     a\n     fallback:\n      b\n     c\n"
    assert body(text) == Sequence([leaf("a"), Fallback([leaf("b")]), leaf("c")])


def test_imports_of_vocabularies_and_files():
    module = parse('import platformer\nimport "lib/moves.bt"\ntree t: a\n')
    assert module.imports == (Import("platformer"), Import("lib/moves.bt", is_file=True))


def test_blank_lines_and_comments_are_ignored_everywhere():
    text = (
        "# top\n\nimport a  # why\n\n\n# before\ntree t:  # head\n\n    # inside\n"
        "    sequence:\n        x  # end\n\n        # last\n\ntree u: y\n# eof"
    )
    module = parse(text)
    assert module == Module(
        [Import("a")], [TreeDef("t", Sequence([leaf("x")])), TreeDef("u", leaf("y"))]
    )


def test_comments_are_collected_with_positions():
    module = parse("# one\ntree t: a  # two\n")
    assert module.comments == (Comment(1, 1, "# one"), Comment(2, 12, "# two"))


def test_crlf_line_endings_are_accepted():
    text = "tree t:\r\n    sequence:\r\n        a # c\r\n        b\r\n"
    assert body(text) == Sequence([leaf("a"), leaf("b")])
    assert parse(text).comments == (Comment(3, 11, "# c"),)


def test_a_leading_byte_order_mark_is_ignored():
    module = parse("\ufefftree t: a  # c\n")
    assert module.trees[0].body == leaf("a")
    assert module.trees[0].span.column == 1 and module.comments[0].column == 12


def test_file_without_final_newline_parses():
    assert body("tree t:\n    sequence:\n        a") == Sequence([leaf("a")])


def test_keyword_prefix_in_a_name_is_a_name():
    assert body("tree t: sequence_done") == leaf("sequence_done")
    assert body("tree t: treetop") == leaf("treetop")


def test_module_keeps_filename_and_source():
    text = "tree t: a\n"
    module = parse(text, filename="x.bt")
    assert module.filename == "x.bt" and module.source == text


def test_spans_are_one_based_and_end_exclusive():
    module = parse("tree t:\n    sequence:\n        enemy(1, 0)\n        jump\n")
    tree = module.trees[0]
    seq = tree.body
    assert tree.span == Span(1, 1, 4, 13)
    assert seq.span == Span(2, 5, 4, 13)
    assert seq.children[0].span == Span(3, 9, 3, 20)
    assert seq.children[1].span == Span(4, 9, 4, 13)


def test_compact_spans_cover_the_parentheses():
    node = body("tree t: not fallback(a, b)")
    assert node.span == Span(1, 9, 1, 27)
    assert node.child.span == Span(1, 13, 1, 27)


def test_parse_expr_parses_one_compact_node():
    node = parse_expr("fallback(sequence(enemy(1, 0), shoot), right)")
    assert node == Fallback([Sequence([leaf("enemy", 1, 0), leaf("shoot")]), leaf("right")])


def test_parse_expr_allows_surrounding_blank_lines():
    assert parse_expr("\n  not x\n\n") == Decorator("not", (), leaf("x"))


def test_parse_expr_rejects_two_expressions():
    with pytest.raises(BTSyntaxError):
        parse_expr("a\nb")


def test_parse_file_reads_and_names_the_file(tmp_path):
    path = tmp_path / "t.bt"
    path.write_text("tree t: a\n", encoding="utf-8")
    module = parse_file(path)
    assert module.filename == str(path) and module.trees[0].body == leaf("a")


def test_parse_file_of_a_missing_file_is_a_bt_error(tmp_path):
    from btc import BTError

    with pytest.raises(BTError):
        parse_file(tmp_path / "missing.bt")


def test_parse_is_exported_from_the_package():
    import btc

    assert btc.parse("tree t: a\n").trees[0].body == leaf("a")


def test_ten_thousand_nested_decorators_parse():
    text = "tree t: " + "not " * 10_000 + "x\n"
    assert depth(parse(text).trees[0].body) == 10_001


def test_ten_thousand_nested_sequences_parse():
    text = "tree t: " + "sequence(" * 10_000 + "x" + ")" * 10_000 + "\n"
    assert depth(parse(text).trees[0].body) == 10_001


def test_hundred_thousand_node_file_parses():
    leaves = ", ".join(f"a{i}" for i in range(100_000))
    module = parse(f"tree t: sequence({leaves})\n")
    assert size(module.trees[0].body) == 100_001


# -- the lexer -------------------------------------------------------------------------------


def _lexed(lexer_class, text: str) -> list[tuple]:
    """Every token of ``text`` with its whole position, from a lexer of btc's grammar."""
    from lark.lexer import LexerState

    from btc.parser import _lark

    lexer = lexer_class(_lark().lexer_conf)
    try:
        from lark.utils import TextSlice

        state = LexerState(TextSlice.cast_from(text))
    except ImportError:  # lark < 1.3 lexes the text itself
        state = LexerState(text)
    fields = ("type", "value", "start_pos", "line", "column", "end_line", "end_column", "end_pos")
    return [tuple(getattr(t, f) for f in fields) for t in lexer.lex(state, None)]


_TRICKY = [
    'tree main:\n    sequence*(a(1, -2.5e3, "x\\"y"), {k})  # note\n\n\n    b\n',
    "import platformer\ntree t: fallback*(repeat*(2) x, retry(3) y, parallel*(1, z))\n",
    "tree treex: selector(sequences, tree_, true, false, -0, 1.0, 1e5)\r\n  # c\r\n",
    'tree t: say("ñ \\u00e9 \\t")\n#last',
]


@pytest.mark.parametrize("text", _TRICKY)
def test_btc_lexer_gives_lark_tokens(text):
    from lark.lexer import BasicLexer

    from btc.parser import _Lexer

    assert _lexed(_Lexer, text) == _lexed(BasicLexer, text)


@given(modules())
def test_btc_lexer_gives_lark_tokens_on_formatted_modules(module):
    from lark.lexer import BasicLexer

    from btc.formatter import format
    from btc.parser import _Lexer

    text = format(module)
    assert _lexed(_Lexer, text) == _lexed(BasicLexer, text)


def test_btc_lexer_stops_where_lark_stops_and_raises_its_error():
    from lark.exceptions import UnexpectedCharacters
    from lark.lexer import BasicLexer

    from btc.parser import _Lexer

    errors = []
    for lexer_class in (_Lexer, BasicLexer):
        with pytest.raises(UnexpectedCharacters) as info:
            _lexed(lexer_class, "tree t: a(1)\ntree u: b('x')\n")
        errors.append((info.value.line, info.value.column, info.value.char))
    assert errors[0] == errors[1] == (2, 11, "'")
