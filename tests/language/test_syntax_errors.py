"""A corpus of malformed inputs: each raises BTSyntaxError with the right line, column and a
message a person understands (never another exception)."""

from __future__ import annotations

import pytest

from btc import BTError, BTSyntaxError
from btc.parser import parse, parse_expr

# (label, source, line, column, words the message must contain)
CORPUS = [
    # empty and truncated files
    ("empty file", "", 1, 1, "expected a tree"),
    ("only blank lines", "\n\n   \n", 1, 1, "expected a tree"),
    ("only a comment", "# nothing here\n", 1, 15, "expected a tree"),
    ("imports but no tree", "import platformer\n", 1, 18, "expected a tree"),
    ("truncated after tree", "tree", 1, 5, "tree's name"),
    ("truncated after name", "tree main", 1, 10, "':'"),
    ("truncated after colon", "tree main:", 1, 11, "indented block"),
    ("truncated block header", "tree main:\n    sequence:", 2, 14, "indented block"),
    ("truncated inside call", "tree main: fallback(a, ", 1, 20, "never closed"),
    ("truncated after comma in args", "tree main: f(1,", 1, 13, "never closed"),
    ("truncated after import", "import", 1, 7, "after 'import'"),
    # indentation
    ("first line indented", "  tree main: a\n", 1, 3, "unexpected indentation"),
    ("unexpected indent", "tree t:\n    a\n        b\n", 3, 9, "unexpected indentation"),
    ("block not indented", "tree t:\n    sequence:\n    a\n", 3, 5, "indented block"),
    (
        "inconsistent dedent",
        "tree t:\n    sequence:\n        a\n      b\n",
        4,
        7,
        "does not match any outer indentation",
    ),
    ("tab indentation", "tree t:\n\tsequence:\n\t\ta\n", 2, 1, "tabs are not allowed"),
    ("tab after spaces", "tree t:\n    sequence:\n    \ta\n", 3, 5, "tabs are not allowed"),
    ("tab before first line", "\ttree t: a\n", 1, 1, "tabs are not allowed"),
    ("two roots", "tree t:\n    a\n    b\n", 3, 5, "one root node"),
    ("decorator with two children", "tree t:\n    not:\n        a\n        b\n", 4, 9, "one child"),
    (
        "typo of a control keyword",
        "tree t:\n    sequnce:\n        a\n        b\n",
        4,
        9,
        "sequence",
    ),
    # keywords and names
    ("keyword as tree name", "tree sequence: a\n", 1, 6, "tree's name"),
    ("keyword as import", "import tree\n", 1, 8, "after 'import'"),
    ("unknown top-level word", "tre main: a\n", 1, 1, "did you mean 'tree'"),
    ("leaf at top level", "tree t: a\nb\n", 2, 1, "'tree' or 'import'"),
    ("import after a tree", "tree t: a\nimport x\n", 2, 1, "imports come before the trees"),
    ("control keyword without colon", "tree t:\n    sequence\n        a\n", 2, 13, "':' or '('"),
    ("parallel without threshold", "tree t:\n    parallel:\n        a\n", 2, 13, "threshold"),
    ("parallel with a float threshold", "tree t: parallel(1.5, a)\n", 1, 18, "threshold"),
    ("duplicate tree", "tree t: a\ntree t: b\n", 2, 1, "already defined at line 1"),
    ("keyword as a leaf", "tree t: sequence(a, tree)\n", 1, 21, "'tree' is a keyword"),
    ("block statement in a compact body", "tree t: sequence:\n", 1, 17, "indented block"),
    # characters and literals
    ("unknown character", "tree t: a $ b\n", 1, 11, "unexpected character '$'"),
    ("unknown character in block", "tree t:\n    sequence:\n        a?\n", 3, 10, "'?'"),
    ("single-quoted string", "tree t: say('a')\n", 1, 13, "double quotes"),
    ("unterminated string", 'tree t: say("abc)\n', 1, 13, "unterminated string"),
    ("string across lines", 'tree t: say("ab\ncd")\n', 1, 13, "unterminated string"),
    ("unknown escape", r'tree t: say("a\qb")' + "\n", 1, 15, "unknown escape"),
    ("short unicode escape", r'tree t: say("\u12")' + "\n", 1, 14, "four hex digits"),
    ("lone high surrogate escape", r'tree t: say("\ud800")' + "\n", 1, 14, "lone surrogate"),
    ("lone low surrogate escape", r'tree t: say("a\uDC00")' + "\n", 1, 15, "lone surrogate"),
    (
        "low surrogate before a high one",
        r'tree t: say("\udc00\ud800")' + "\n",
        1,
        14,
        "lone surrogate",
    ),
    ("high surrogate at the end", r'tree t: say("\ud83d", 1)' + "\n", 1, 14, "lone surrogate"),
    ("float without fraction", "tree t: f(2.)\n", 1, 12, "digits on both sides"),
    ("float without integer part", "tree t: f(.5)\n", 1, 11, "digits on both sides"),
    ("integer too long", "tree t: f(" + "9" * 5000 + ")\n", 1, 11, "too long"),
    ("float out of range", "tree t: f(1e999)\n", 1, 11, "too large"),
    ("name as argument", "tree t: f(x)\n", 1, 11, "literals"),
    ("missing comma", "tree t: f(1 2)\n", 1, 13, "',' or ')'"),
    ("double comma", "tree t: sequence(a,, b)\n", 1, 20, "expected a node"),
    # parentheses
    ("unclosed parenthesis", "tree t: sequence(a, b\ntree u: c\n", 1, 17, "never closed"),
    ("unmatched close", "tree t: sequence(a))\n", 1, 20, "unmatched ')'"),
    ("close at line start", "tree t:\n    a\n)\n", 3, 1, "unmatched ')'"),
    # binary garbage
    ("NUL byte", "tree t: a\x00\n", 1, 10, "NUL"),
    ("control character", "tree t:\n    a\x07b\n", 2, 6, "U+0007"),
    ("escape character in a comment", "# \x1b[31m\ntree t: a\n", 1, 3, "U+001B"),
    ("lone carriage return", "tree t: a\rtree u: b\n", 1, 10, "carriage return"),
    ("byte order mark inside", "tree t: a\ufeff\n", 1, 10, "byte order mark"),
    ("C1 control", "tree t: a\x85\n", 1, 10, "U+0085"),
    ("zero-width space", "tree t: a\u200b\n", 1, 10, "U+200B"),
    ("binary junk", "tree t: \xff\xfe\x00\x01", 1, 11, "NUL"),
]


@pytest.mark.parametrize(
    ("source", "line", "column", "words"),
    [case[1:] for case in CORPUS],
    ids=[case[0] for case in CORPUS],
)
def test_malformed_input_gives_a_positioned_syntax_error(source, line, column, words):
    with pytest.raises(BTSyntaxError) as info:
        parse(source, filename="bad.bt")
    error = info.value
    assert (error.line, error.column) == (line, column), error.render()
    assert words in error.message, error.render()
    assert error.filename == "bad.bt"


@pytest.mark.parametrize("source", [case[1] for case in CORPUS], ids=[c[0] for c in CORPUS])
def test_syntax_errors_render_with_file_position_and_caret(source):
    with pytest.raises(BTSyntaxError) as info:
        parse(source, filename="bad.bt")
    rendered = info.value.render()
    head = rendered.split("\n", 1)[0]
    assert head.startswith(f"bad.bt:{info.value.line}:{info.value.column}: error: ")


def test_syntax_errors_are_bt_errors():
    assert issubclass(BTSyntaxError, BTError)


def test_one_megabyte_line_of_garbage_fails_at_its_position():
    source = "tree t: " + "x" * 1_000_000 + " $\n"
    with pytest.raises(BTSyntaxError) as info:
        parse(source)
    assert (info.value.line, info.value.column) == (1, 1_000_010)
    assert len(info.value.render()) < 400  # the snippet is cut around the column


def test_one_megabyte_comment_is_fine():
    module = parse("# " + "y" * 1_000_000 + "\ntree t: a\n")
    assert len(module.comments[0].text) == 1_000_002


def test_one_megabyte_unterminated_string_fails_at_the_quote():
    with pytest.raises(BTSyntaxError) as info:
        parse('tree t: say("' + "z" * 1_000_000 + "\n")
    assert (info.value.line, info.value.column) == (1, 13)


def test_parse_expr_errors_are_positioned():
    with pytest.raises(BTSyntaxError) as info:
        parse_expr("fallback(a, $)")
    assert (info.value.line, info.value.column) == (1, 13)


def test_parse_rejects_non_text():
    with pytest.raises(TypeError):
        parse(b"tree t: a")  # type: ignore[arg-type]
