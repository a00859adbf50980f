"""Names in ``.bt`` and the names of its nodes: one home for each rule.

* what may stand as a name in source (grammar/bt.lark's ``NAME`` less the keywords), which the
  parser, the formatter, the vocabularies and the converters all check against;
* node ids, ``main:`` for the body of ``main`` and ``main:0.1`` below it (a tree's name and an
  address, :mod:`btc.ast`), or ``main:~N`` for a node deeper than :data:`MAX_ADDRESS` (its
  preorder number in the body), which the interpreter and traced trees record, the renderer
  draws and the learner reads back;
* the reversible mangling of any foreign ID (BehaviorTree.CPP's XML) into a name.

It imports nothing from btc: every layer may use it (docs/architecture.md).
"""

from __future__ import annotations

import re
from collections.abc import Iterable

__all__ = [
    "NAME_PATTERN",
    "KEYWORDS",
    "CONTROL_KEYWORDS",
    "is_name",
    "MAX_ADDRESS",
    "node_id",
    "numbered_id",
    "child_id",
    "parse_node_id",
    "MANGLE_PREFIX",
    "bt_name",
    "xml_id",
]

#: Words that cannot be names (docs/language.md, "Lexical structure").
KEYWORDS = frozenset(
    {"tree", "import", "sequence", "fallback", "selector", "parallel", "true", "false"}
)

#: The keywords that introduce control nodes (for "did you mean" hints).
CONTROL_KEYWORDS = ("sequence", "fallback", "selector", "parallel")

#: grammar/bt.lark's ``NAME`` (keywords included: :func:`is_name` excludes them).
NAME_PATTERN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def is_name(text: str) -> bool:
    """True when ``text`` can stand as a name in ``.bt`` source (grammar/bt.lark, ``NAME``; not
    a keyword).  Converters check every name they read with it, so that generated source never
    carries a name the parser would read differently (issue 13: ``"ñ"``, ``"tree"``)."""
    return isinstance(text, str) and bool(NAME_PATTERN.match(text)) and text not in KEYWORDS


# ---------------------------------------------------------------------------------------------
# Node ids


#: Levels below its tree's body down to which a node's id is its address (``main:0.1``); a
#: deeper node's id is its preorder number (``main:~140``).  Address ids grow with depth, so
#: without a bound the ids of a 10,000-deep tree add up to 100 MB per tick (issue 13); 100
#: levels is far beyond hand-written trees (the learner's are at most 6 deep), so their ids
#: are addresses.  Read at each use (tests patch it).
MAX_ADDRESS = 100


def node_id(tree: str, address: Iterable[int]) -> str:
    """The address id of a node: ``main:`` for the body of ``main``, ``main:0.1`` below it (the
    body's child 0's child 1: an address of :mod:`btc.ast` under the tree's body).  It is the
    node's id when the address has at most :data:`MAX_ADDRESS` steps; a deeper node's id is
    :func:`numbered_id`."""
    return f"{tree}:{'.'.join(map(str, address))}"


def numbered_id(tree: str, number: int) -> str:
    """The id of a node deeper than :data:`MAX_ADDRESS` in its tree: ``main:~N``, ``N`` its
    number in a preorder walk of the tree's body (the body is 0, a node comes before its
    children, children left to right; a reference to another tree is one node, a leaf).
    BehaviorTree.CPP numbers nodes the same way (``TreeNode::UID()``: src/xml_parsing.cpp's
    ``createNodeFromXML`` takes ``Tree::getUID()``, a counter, for each node before its
    children), across the whole tree and from 1; btc numbers each tree's body on its own, so
    the id does not change when another tree is edited.  :class:`btc.ast.Numbering` computes
    the numbers."""
    return f"{tree}:~{number}"


def child_id(tree: str, parent: str, index: int, depth: int, number: int) -> str:
    """The id of child ``index`` of the node whose id is ``parent``, the child being ``depth``
    levels below the body of ``tree`` (1 for the body's children) and numbered ``number`` in
    it: :func:`node_id` of its address, built from the parent's id (so that walking a tree
    builds its ids in linear time), down to :data:`MAX_ADDRESS` levels, :func:`numbered_id`
    below.  The interpreter, traced code, status views and pictures all name nodes with it."""
    if depth > MAX_ADDRESS:
        return f"{tree}:~{number}"
    return f"{parent}{'.' if depth > 1 else ''}{index}"


def parse_node_id(text: str) -> tuple[str, tuple[int, ...] | int]:
    """``(tree, address)`` of an address id written by :func:`node_id` (``"main:0.1"`` ->
    ``("main", (0, 1))``), ``(tree, number)`` of a numbered id written by :func:`numbered_id`
    (``"main:~140"`` -> ``("main", 140)``: an int, where an address is a tuple;
    :meth:`btc.ast.Numbering.address` gives its address).  Raises ``ValueError`` on text that
    is neither."""
    tree, colon, path = text.partition(":")
    if not colon:
        raise ValueError(f"{text!r} is not a node id (tree:address or tree:~number)")
    if path.startswith("~"):
        digits = path[1:]
        if not (digits.isascii() and digits.isdigit()):
            raise ValueError(f"{text!r} is not a node id (tree:address or tree:~number)")
        return tree, int(digits)
    try:
        address = tuple(int(i) for i in path.split(".")) if path else ()
    except ValueError:
        raise ValueError(f"{text!r} is not a node id (tree:address or tree:~number)") from None
    if any(i < 0 for i in address):
        raise ValueError(f"{text!r} is not a node id (tree:address or tree:~number)")
    return tree, address


# ---------------------------------------------------------------------------------------------
# Any XML ID as a .bt name, and back

#: Mangled names start with this; an XML ID that starts with it is mangled too, so that
#: every .bt name reads back as one XML ID.
MANGLE_PREFIX = "__x"
_ESCAPE = re.compile(r"_(_|[0-9a-f]+_)")


def bt_name(xml_id: str) -> str:
    """The .bt name of the XML ID ``xml_id``: itself when it is a .bt name (grammar/bt.lark)
    that is no keyword and does not start with ``__x``; else ``__x`` followed by the ID with
    ``_`` doubled and every character other than an ASCII letter or digit written as ``_``,
    its code point in lower-case hex, ``_`` (``Main Tree`` -> ``__xMain_20_Tree``, ``''`` ->
    ``__x``).  :func:`xml_id` undoes it."""
    if is_name(xml_id) and not xml_id.startswith(MANGLE_PREFIX):
        return xml_id
    body = []
    for ch in xml_id:
        if ch == "_":
            body.append("__")
        elif ch.isascii() and ch.isalnum():
            body.append(ch)
        else:
            body.append(f"_{ord(ch):x}_")
    return MANGLE_PREFIX + "".join(body)


def xml_id(name: str) -> str:
    """The XML ID of the .bt name ``name`` (the inverse of :func:`bt_name`)."""
    if not name.startswith(MANGLE_PREFIX):
        return name
    body = name[len(MANGLE_PREFIX) :]
    out, i = [], 0
    while i < len(body):
        if body[i] != "_":
            out.append(body[i])
            i += 1
            continue
        m = _ESCAPE.match(body, i)
        if m is None:  # not written by bt_name: keep it as it is
            return name
        out.append("_" if m.group(1) == "_" else chr(int(m.group(1)[:-1], 16)))
        i = m.end()
    return "".join(out)
