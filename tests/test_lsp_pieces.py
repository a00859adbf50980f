"""``btc lsp`` parses an open document piece by piece (btc.lsp.analysis.Pieces), and the result
is the parse ``btc check`` makes of the whole text: the same module, every node at the same
place, the same comments, and the same error when the text does not parse.  Needs no pygls."""

from __future__ import annotations

import random
from pathlib import Path

import pytest

from btc import ast
from btc.errors import BTError
from btc.lsp.analysis import Pieces
from btc.parser import parse

ROOT = Path(__file__).resolve().parents[1]

FILE = """import platformer
# the root
tree main:
    fallback:
        rule0
        rule1
        rule2

# rule 0
tree rule0:
    sequence:
        can_jump   # a trailing comment
        jump

tree rule1: sequence(obstacle(1, 0),
    jump)

tree rule2:
    not enemy(1, 0)
"""


def whole(text: str):
    try:
        return parse(text, filename="doc.bt")
    except BTError as e:
        return e


def assert_same(got, text: str) -> None:
    expected = whole(text)
    if isinstance(expected, BTError):
        assert isinstance(got, BTError)
        assert (got.message, got.line, got.column) == (
            expected.message,
            expected.line,
            expected.column,
        )
        return
    assert got == expected
    assert got.comments == expected.comments
    assert got.span == expected.span and got.source == expected.source
    for a, b in zip(ast.walk(got), ast.walk(expected), strict=True):
        assert a.span == b.span, (a, a.span, b.span)


def parsed(pieces: Pieces, text: str):
    try:
        return pieces.parse(text, "doc.bt")
    except BTError as e:
        return e


def test_an_edit_inside_one_tree_parses_that_tree_again_only():
    pieces = Pieces()
    pieces.parse(FILE, "doc.bt")
    text = FILE.replace("can_jump", "can_jmp")
    assert_same(parsed(pieces, text), text)
    assert pieces.parsed == 1


def test_a_tree_moved_down_by_new_lines_keeps_its_parse_with_its_lines_shifted():
    pieces = Pieces()
    pieces.parse(FILE, "doc.bt")
    text = FILE.replace("        rule2\n", "        rule2\n        right\n\n\n")
    assert_same(parsed(pieces, text), text)
    assert pieces.parsed == 1


@pytest.mark.parametrize(
    "text",
    [
        FILE.replace("tree rule1", "import nav\ntree rule1"),  # an import after a tree
        FILE.replace("tree rule2", "tree rule0"),  # a tree defined twice
        FILE.replace("jump)", "jump"),  # a parenthesis never closed
        "\ufeff" + FILE,  # a byte-order mark
        FILE.replace("tree rule0:\n", "tree rule0:\n\tx\n"),
    ],
    ids=["import after a tree", "defined twice", "unclosed", "byte-order mark", "a tab"],
)
def test_text_the_pieces_cannot_stand_for_is_parsed_whole(text):
    pieces = Pieces()
    pieces.parse(FILE, "doc.bt")
    assert_same(parsed(pieces, text), text)


def test_random_edits_parse_as_the_whole_text_does():
    rng = random.Random(26)
    sources = [FILE, (ROOT / "examples" / "mario.bt").read_text()]
    words = ["jump", "tree t:", "tree", "    ", "\n", "(", ")", "# c", "right", "x", ":", ","]
    for source in sources:
        pieces = Pieces()
        text = source
        for _ in range(150):
            lines = text.split("\n")
            k = rng.randrange(len(lines))
            action = rng.random()
            if action < 0.3:
                lines.insert(k, rng.choice(["", "# note", "    right", "tree extra: jump"]))
            elif action < 0.5 and len(lines) > 3:
                del lines[k]
            else:
                line = lines[k]
                at = rng.randrange(len(line) + 1)
                lines[k] = line[:at] + rng.choice(words) + line[at + rng.randrange(3) :]
            candidate = "\n".join(lines)
            assert_same(parsed(pieces, candidate), candidate)
            if not isinstance(whole(candidate), BTError) or rng.random() < 0.3:
                text = candidate  # mostly keep text that parses, as a user mostly has
