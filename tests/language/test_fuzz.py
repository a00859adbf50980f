"""Fuzzing the parser and formatter: for ANY text, ``parse`` returns a module or raises
BTSyntaxError (never another exception), and whatever parses formats to text that parses back
to the same module, with the same comments, and formats to itself."""

from __future__ import annotations

from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from btc import BTSyntaxError
from btc.ast import Leaf, Sequence, TreeDef, breadth_first, replace
from btc.formatter import format
from btc.parser import parse, parse_expr

ROOT = Path(__file__).parents[2]
SEEDS = [p.read_text(encoding="utf-8") for p in sorted((ROOT / "examples").rglob("*.bt"))]
SEEDS.append(
    'import "lib/x.bt"\ntree t: parallel(2, not a, repeat(3) b, f(1.5, -2, "s\\n", true))\n'
)

# Characters the grammar cares about, plus some it rejects.
PIECES = list("()*:,#\"\\ \t\n\r-.e0123456789abxyz_'$\x00\x07\u00e9\u200b")
PIECES += ["tree", "import", "sequence", "fallback*", "selector", "parallel", "not", "true"]
PIECES += ["    ", "\n    ", "\n\t", "# c\n", '"', "\\u00", "1e999", "9" * 5000]


@st.composite
def mutated_examples(draw) -> str:
    """An example file with 1..6 random insertions, deletions and replacements."""
    text = draw(st.sampled_from(SEEDS))
    for _ in range(draw(st.integers(1, 6))):
        where = draw(st.integers(0, max(0, len(text) - 1)))
        action = draw(st.sampled_from(["insert", "delete", "replace", "drop_line"]))
        if action == "insert":
            text = text[:where] + draw(st.sampled_from(PIECES)) + text[where:]
        elif action == "delete":
            text = text[:where] + text[where + draw(st.integers(1, 8)) :]
        elif action == "replace":
            text = text[:where] + draw(st.sampled_from(PIECES)) + text[where + 1 :]
        else:
            lines = text.split("\n")
            del lines[draw(st.integers(0, len(lines) - 1))]
            text = "\n".join(lines)
    return text


def parse_or_syntax_error(text: str):
    try:
        return parse(text, filename="fuzz.bt")
    except BTSyntaxError as e:
        assert isinstance(e.line, int) and e.line >= 1, e.render()
        assert isinstance(e.column, int) and e.column >= 1, e.render()
        assert e.filename == "fuzz.bt"
        e.render()  # rendering never fails either
        return None


def assert_formats_faithfully(module) -> None:
    text = format(module)
    again = parse(text)
    assert again == module
    assert [c.text for c in again.comments] == [c.text for c in module.comments]
    assert format(again) == text


@given(mutated_examples())
def test_mutated_examples_parse_or_raise_a_syntax_error(text):
    module = parse_or_syntax_error(text)
    if module is not None:
        assert_formats_faithfully(module)


def soup(max_pieces: int) -> st.SearchStrategy[str]:
    return st.lists(st.sampled_from(PIECES), max_size=max_pieces).map("".join)


@given(soup(60))
def test_grammar_soup_parses_or_raises_a_syntax_error(text):
    module = parse_or_syntax_error(text)
    if module is not None:
        assert_formats_faithfully(module)


@given(st.text(max_size=200))
def test_arbitrary_text_parses_or_raises_a_syntax_error(text):
    parse_or_syntax_error(text)


@given(soup(40))
def test_parse_expr_of_anything_returns_a_node_or_raises_a_syntax_error(text):
    try:
        node = parse_expr(text)
    except BTSyntaxError:
        return
    assert parse(format(TreeDef("t", node))).trees[0].body == node


@given(st.binary(max_size=100))
def test_decoded_binary_garbage_is_a_syntax_error_or_a_module(data):
    parse_or_syntax_error(data.decode("latin-1"))


@given(st.data())
def test_edited_parsed_modules_format_with_every_comment(data):
    """A parsed module edited like the GP operators do (subtrees swapped, spans from elsewhere
    or none) still formats to text that parses back to it, losing no comment."""
    module = parse(data.draw(st.sampled_from(SEEDS)))
    subtrees = [(address, node) for address, node in breadth_first(module) if address[1:]]
    if not subtrees:
        return
    for _ in range(data.draw(st.integers(1, 3))):
        address, _old = data.draw(st.sampled_from(subtrees))
        _, donor = data.draw(st.sampled_from(subtrees))
        new = data.draw(st.sampled_from([donor, Leaf("fresh"), Sequence([donor, Leaf("x")])]))
        try:
            module = replace(module, address, new)
        except IndexError:  # an earlier edit removed that address
            continue
    text = format(module)
    again = parse(text)
    assert again == module
    assert sorted(c.text for c in again.comments) == sorted(c.text for c in module.comments)


def _both_loops(text: str, start: str = "start"):
    """The parse of ``text`` by btc.parser's written-out LALR loop and by lark's own, each as
    (its value's repr with every node's span, the comments), or the error's type and text."""
    from btc import parser as p
    from btc.ast import walk

    def spans(value):
        trees = value[1] if start == "start" else [value]
        return [(repr(n), n.span) for t in trees for n in walk(getattr(t, "body", t))]

    results = []
    for loop in (lambda: p._drive(p._lark(), text, start), lambda: p._lark().parse(text, start)):
        with p._lock:
            p._comments.clear()
            try:
                value = loop()
                results.append((repr(value), spans(value), list(p._comments)))
            except Exception as e:
                results.append((type(e).__name__,))
            p._comments.clear()
    return results


@given(st.one_of(mutated_examples(), soup(30)))
def test_the_written_out_parser_loop_is_lark_s(text):
    # btc.parser._drive is lark's LALR loop written out: the same value, the same spans and
    # comments on every input it accepts; on the rest, both fail (and parse() then reports
    # lark's error, tested with the messages).
    fast, lark_loop = _both_loops(text + "\n")
    assert fast == lark_loop or (len(fast) == 1 and len(lark_loop) == 1)


def test_the_written_out_parser_loop_agrees_on_the_examples():
    for path in sorted(Path(__file__).parents[2].glob("examples/**/*.bt")):
        fast, lark_loop = _both_loops(path.read_text(encoding="utf-8") + "\n")
        assert fast == lark_loop and len(fast) == 3, path
