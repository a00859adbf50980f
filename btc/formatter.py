"""Canonical ``.bt`` source for any AST node: one visitor that writes text, like ``ast.unparse``.

Layout, decided here and nowhere else (docs/language.md, "Canonical format"):

* 4-space indentation; imports first, then a blank line, then the trees separated by one blank
  line; a file ends with one newline.
* A node is printed in compact form (``fallback(sequence(a, b), c)``) when that text fits in the
  remaining width and holds no comments; otherwise in block form, its children one per line.
  A leaf, or a decorator chain ending in a leaf or an empty control, has no block form and is
  always one line.  Past ``width`` columns of indentation nothing fits, so deeper nodes stay
  compact (this keeps the output of a 10,000-deep tree linear in its size).
* Decorator prefixes stay on the line of the node they decorate (``not sequence:``).
* Canonical spellings: ``fallback`` (never ``selector``), ``not`` (never ``invert``),
  ``sequence*`` / ``fallback*``, ``true``/``false``, ints in decimal, floats by ``repr`` (which
  round-trips exactly), strings in double quotes with ``\\" \\\\ \\n \\t \\r`` and ``\\uXXXX``
  for other unprintable characters.

Comments of a parsed :class:`~btc.ast.Module` survive: an own-line comment stays before the
statement that follows it (at that statement's indentation), a comment at the end of a line stays
at the end of that line, and a comment after the last statement of a block, indented deeper than
the block's header, stays at the end of that block; a node holding a comment is printed in block
form, and comments inside a leaf's parentheses move before its line.  Comments are matched to
nodes by source spans; none is ever dropped (in an edited AST whose nodes lost their spans, a
comment is written at the next place that has one, or at the end of the file).

Nothing here recurses in proportion to a tree's depth (issue 13): compact lengths are measured
bottom-up and compact text is expanded from explicit stacks, and block form is written from a
stack of statements and block ends, on the calling thread at Python's default recursion limit.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from btc.ast import (
    STARRED_DECORATORS,
    Comment,
    Control,
    Decorator,
    Fallback,
    Import,
    Leaf,
    Module,
    Node,
    NodeVisitor,
    Parallel,
    Ref,
    Sequence,
    TreeDef,
    Value,
)
from btc.names import is_name

__all__ = ["format", "format_value", "INDENT", "WIDTH"]

#: Spaces per indentation level.
INDENT = 4
#: Default line width (black's default).
WIDTH = 88

_SHORT_ESCAPES = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\t": "\\t", "\r": "\\r"}
_INFINITY = (1 << 62, 0)  # a position after every comment


def format(node: Node, *, width: int = WIDTH) -> str:
    """Canonical source of ``node``.

    A :class:`Module` gives the whole file (with a trailing newline and its comments); a
    :class:`TreeDef` its definition; any other node its compact form if it fits in ``width``,
    else its block form at indentation 0.  Only a module ends with a newline.
    """
    if not isinstance(node, Node):
        raise TypeError(f"format() needs a btc.ast node, not {type(node).__name__}")
    writer = _Writer(width, node.comments if isinstance(node, Module) else ())
    writer.measure(node)
    return writer.write(node)


def format_value(value: Value) -> str:
    """The canonical literal for an argument value (``true``, ``-2``, ``1e-05``, ``"a\\n"``,
    ``{key}``)."""
    if isinstance(value, Ref):
        return "{" + value.key + "}"
    if value is True:
        return "true"
    if value is False:
        return "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"{value!r} has no literal form (arguments are finite numbers)")
        return repr(value)
    if isinstance(value, str):
        return _quote(value)
    raise TypeError(f"{value!r} is not an int, float, str or bool literal")


def _quote(text: str) -> str:
    if text.isprintable() and '"' not in text and "\\" not in text:
        return '"' + text + '"'
    out = []
    for ch in text:
        short = _SHORT_ESCAPES.get(ch)
        if short is not None:
            out.append(short)
        elif ch.isprintable() or ord(ch) > 0xFFFF:
            # Characters beyond the BMP have no \u escape; the parser accepts them as they are.
            out.append(ch)
        else:
            out.append(f"\\u{ord(ch):04x}")
    return '"' + "".join(out) + '"'


def _keyword(node: Sequence | Fallback | Parallel) -> str:
    """``sequence``, ``fallback*``, ``parallel``, ...: the class's keyword, starred for memory."""
    return node.keyword + "*" if node.memory else node.keyword


def _core(node: Node) -> Node:
    """The node under a chain of decorator prefixes."""
    while isinstance(node, Decorator):
        node = node.child
    return node


def _breakable(node: Node) -> bool:
    """Whether ``node`` has a block form (a control with children, maybe under prefixes)."""
    core = _core(node)
    return isinstance(core, Control) and bool(core.children)


def _start(node: Node) -> tuple[int, int] | None:
    span = node.span
    return None if span is None else (span.line, span.column)


def _end(node: Node) -> tuple[int, int] | None:
    span = node.span
    return None if span is None else (span.end_line, span.end_column)


def _content_end(node: Node) -> tuple[int, int] | None:
    """Where the last leaf (or childless node) of ``node`` ends: what follows it up to the end
    of ``node`` is closing parentheses only."""
    while node.children:
        node = node.children[-1]
    return _end(node)


def _pos(comment: Comment) -> tuple[int, int]:
    return (comment.line, comment.column)


class _Pieces(NodeVisitor):
    """The compact form of one node as text pieces and child nodes, left to right
    (``sequence(a, b)`` is ``["sequence(", a, ", ", b, ")"]``): measuring adds up the pieces'
    lengths, writing expands the children in place, both with an explicit stack, so neither
    recurses.  Modules, trees and imports have no compact form (``None``)."""

    def __init__(self, call: Callable[[str, tuple[Value, ...]], str]) -> None:
        self.call = call  # the text of ``name(args)``, names checked (_Writer._call)
        #: id(node) -> the text of a leaf or decorator: measured once, then written
        self.texts: dict[int, str] = {}

    def generic_visit(self, node: Node) -> None:
        return None

    def _text(self, node: Leaf | Decorator) -> str:
        text = self.texts.get(id(node))
        if text is None:
            text = self.texts[id(node)] = self.call(node.name, node.args)
        return text

    def visit_Leaf(self, node: Leaf) -> list[str | Node]:
        return [self._text(node)]

    def visit_Decorator(self, node: Decorator) -> list[str | Node]:
        return [self._text(node) + " ", node.child]

    def visit_Sequence(self, node: Sequence) -> list[str | Node]:
        return self._control(node, _keyword(node) + "(")

    visit_Fallback = visit_Sequence

    def visit_Parallel(self, node: Parallel) -> list[str | Node]:
        opening = _keyword(node) + "(" + str(node.threshold) + (", " if node.children else "")
        return self._control(node, opening)

    @staticmethod
    def _control(node: Control, opening: str) -> list[str | Node]:
        out: list[str | Node] = [opening]
        for i, child in enumerate(node.children):
            if i:
                out.append(", ")
            out.append(child)
        out.append(")")
        return out


class _Head(NodeVisitor):
    """The keyword part of a control node's block header: ``sequence*:``, ``parallel(2):``."""

    def visit_Sequence(self, node: Sequence) -> str:
        return _keyword(node) + ":"

    visit_Fallback = visit_Sequence

    def visit_Parallel(self, node: Parallel) -> str:
        return f"{_keyword(node)}({node.threshold}):"

    def generic_visit(self, node: Node) -> str:
        raise TypeError(f"{type(node).__name__} has no block form")


_HEAD = _Head()


class _Writer(NodeVisitor):
    """Writes one node; holds the output lines and the comments not yet placed.

    As a visitor it writes whole statements: a module, a tree definition, an import, and any
    other node as a statement at indentation 0 (:meth:`generic_visit`)."""

    def __init__(self, width: int, comments: tuple[Comment, ...]) -> None:
        self.width = width
        self.lines: list[str] = []
        self.comments = sorted(comments)
        self.next_comment = 0  # index of the first comment not yet written
        self.lengths: dict[int, int] = {}  # id(node) -> length of its compact form
        self.names: set[str] = set()  # names already checked
        self.pieces = _Pieces(self._call)

    # measuring --------------------------------------------------------------------------

    def measure(self, root: Node) -> None:
        """Compute the compact length of every node, children first (iteratively)."""
        lengths = self.lengths
        stack: list[tuple[Node, bool]] = [(root, False)]
        while stack:
            node, done = stack.pop()
            if id(node) in lengths:
                continue
            children = node.children
            if not done and children:
                stack.append((node, True))
                stack.extend((c, False) for c in children)
                continue
            lengths[id(node)] = self._length(node)

    def _length(self, node: Node) -> int:
        pieces = self.pieces.visit(node)
        if pieces is None:
            return 0  # modules, trees and imports are never printed compact
        lengths = self.lengths
        total = 0
        for p in pieces:
            total += len(p) if type(p) is str else lengths[id(p)]
        return total

    # text pieces ------------------------------------------------------------------------

    def _name(self, name: str) -> str:
        if name not in self.names:
            if not is_name(name):
                raise ValueError(f"{name!r} is not a valid .bt name")
            self.names.add(name)
        return name

    def _call(self, name: str, args: tuple[Value, ...]) -> str:
        if name not in STARRED_DECORATORS:
            name = self._name(name)
        if not args:
            return name
        return name + "(" + ", ".join(format_value(a) for a in args) + ")"

    def compact(self, node: Node) -> str:
        """The one-line form of ``node``, built without recursion."""
        out: list[str] = []
        stack: list[str | Node] = [node]
        while stack:
            item = stack.pop()
            if isinstance(item, str):
                out.append(item)
                continue
            pieces = self.pieces.visit(item)
            if pieces is None:
                raise TypeError(f"{type(item).__name__} has no compact form")
            stack.extend(reversed(pieces))
        return "".join(out)

    def header(self, node: Node) -> str:
        """``not repeat(2) sequence*:`` -- the prefixes and keyword of a block-form node."""
        prefix = []
        while isinstance(node, Decorator):
            prefix.append(self._call(node.name, node.args) + " ")
            node = node.child
        return "".join(prefix) + _HEAD.visit(node)

    # comments ---------------------------------------------------------------------------

    def _peek(self) -> Comment | None:
        if self.next_comment < len(self.comments):
            return self.comments[self.next_comment]
        return None

    def _take(self) -> Comment:
        comment = self.comments[self.next_comment]
        self.next_comment += 1
        return comment

    def _emit_comments_before(self, position: tuple[int, int] | None, indent: int) -> None:
        """Write, on their own lines, the pending comments that come before ``position``."""
        if position is None:
            return
        while (c := self._peek()) is not None and (c.line, c.column) < position:
            self.lines.append(" " * indent + self._take().text)

    def _header_comment(self, node: Node, first: Node) -> str:
        """The pending comment on ``node``'s first line, before ``first`` (its first child),
        formatted to end ``node``'s block header."""
        c = self._peek()
        start = _start(first)
        if node.span is None or c is None or c.line != node.span.line:
            return ""
        if start is not None and _pos(c) >= start:
            return ""
        return "  " + self._take().text

    def _trailing(self, line: int | None) -> str:
        """The pending comment on source line ``line``, formatted to end an output line."""
        c = self._peek()
        if line is not None and c is not None and c.line == line:
            return "  " + self._take().text
        return ""

    def _holds_comments(self, node: Node, stop: tuple[int, int]) -> bool:
        """Whether ``node`` must be printed in block form to keep its comments in place.

        It must if a pending comment lies inside its content (before the end of its last
        leaf), or, past its trailing comments (:meth:`_one_line`), on a later line before
        ``stop`` and indented deeper than ``node`` -- a comment at the end of its block.
        """
        span = node.span
        if span is None or self.next_comment >= len(self.comments):
            return False
        content_end = _content_end(node)
        if content_end is None:
            return False
        comments = self.comments
        index = self.next_comment
        if index < len(comments) and _pos(comments[index]) < content_end:
            return True
        limit = min((span.end_line + 1, 0), stop)
        while index < len(comments) and _pos(comments[index]) < limit:
            index += 1  # trailing comments
        if index >= len(comments):
            return False
        c = comments[index]
        breakable = isinstance(node, TreeDef) or _breakable(node)
        return breakable and _pos(c) < stop and c.column > span.column

    def _take_before(self, position: tuple[int, int] | None) -> list[Comment]:
        """Take the pending comments that come before ``position``."""
        taken = []
        while position is not None and (c := self._peek()) is not None and _pos(c) < position:
            taken.append(self._take())
        return taken

    def _one_line(self, node: Node, text: str, indent: int, stop: tuple[int, int]) -> None:
        """Write ``text``, the one-line form of ``node``, with its comments.

        Comments inside the content of a node that has no block form go before the line.
        The first comment after its last leaf, up to the end of its last source line, ends the
        line; any others stay pending and follow as own-line comments.  (Moving an inner
        comment to the end of the line instead would let it escape its node on the next run.)
        """
        pad = " " * indent
        if self.next_comment >= len(self.comments):  # the common case: nothing to place
            self.lines.append(pad + text)
            return
        inside = self._take_before(_content_end(node))
        trailing = None
        c = self._peek()
        if node.span is not None and c is not None:
            if _pos(c) < min((node.span.end_line + 1, 0), stop):
                trailing = self._take()
        self.lines.extend(pad + c.text for c in inside)
        self.lines.append(pad + text + ("  " + trailing.text if trailing else ""))

    def _emit_block_end(self, owner: Node, indent: int, stop: tuple[int, int]) -> None:
        """Write the comments that close ``owner``'s block (see :meth:`_holds_comments`)."""
        if owner.span is None:
            return
        column = owner.span.column
        while (c := self._peek()) is not None and (c.line, c.column) < stop and c.column > column:
            self.lines.append(" " * indent + self._take().text)

    # writing ----------------------------------------------------------------------------

    def write(self, node: Node) -> str:
        end = self.visit(node)
        return "\n".join(self.lines) + end

    # Each visit writes its lines and returns what ends the text: only a file ends in a newline.

    def visit_Module(self, module: Module) -> str:
        self.module(module)
        return "\n"

    def visit_TreeDef(self, tree: TreeDef) -> str:
        self.tree(tree, _INFINITY)
        return ""

    def visit_Import(self, imp: Import) -> str:
        self.import_(imp)
        return ""

    def generic_visit(self, node: Node) -> str:
        self.statement(node, 0, _INFINITY)
        return ""

    def module(self, module: Module) -> None:
        statements = module.imports + module.trees
        if statements:
            self._emit_file_header(statements[0])
        for imp in module.imports:
            self._emit_comments_before(_start(imp), 0)
            self.import_(imp)
        trees = module.trees
        for i, tree in enumerate(trees):
            if i > 0 or module.imports:
                self.lines.append("")
            self._emit_comments_before(_start(tree), 0)
            stop = (_start(trees[i + 1]) if i + 1 < len(trees) else None) or _INFINITY
            self.tree(tree, stop)
        if self._peek() is not None and self.lines:
            self.lines.append("")  # comments at the end of the file, after a blank line
        while self._peek() is not None:
            self.lines.append(self._take().text)

    def _emit_file_header(self, first: Node) -> None:
        """The comments before the first statement; a blank line after them stays (a file's
        header comment is usually set apart from the code)."""
        position = _start(first)
        if position is None:
            return
        last = None
        while (c := self._peek()) is not None and (c.line, c.column) < position:
            last = self._take()
            self.lines.append(last.text)
        if last is not None and position[0] > last.line + 1:
            self.lines.append("")

    def import_(self, imp: Import) -> None:
        target = _quote(imp.target) if imp.is_file else self._name(imp.target)
        line = imp.span.line if imp.span is not None else None
        self.lines.append("import " + target + self._trailing(line))

    def tree(self, tree: TreeDef, stop: tuple[int, int]) -> None:
        params = ""
        if tree.params:
            params = "(" + ", ".join(self._name(p) for p in tree.params) + ")"
        head = "tree " + self._name(tree.name) + params + ":"
        body = tree.body
        holds = self._holds_comments(tree, stop)
        if not holds and len(head) + 1 + self.lengths[id(body)] <= self.width:
            self._one_line(tree, head + " " + self.compact(body), 0, stop)
            return
        self.lines.append(head + self._header_comment(tree, body))
        self.statement(body, INDENT, stop)
        self._emit_block_end(tree, INDENT, stop)

    def statement(self, node: Node, indent: int, stop: tuple[int, int]) -> None:
        """Write ``node`` as a statement of a block at ``indent`` (followed in the source by
        whatever starts at ``stop``).

        Iterative (issue 13): the work is a stack of statements to write and of blocks to
        close (``None`` in a tuple's last place marks a block's end), so a tree whose comments
        force block form 10,000 levels deep needs no recursion."""
        lines = self.lines
        lengths = self.lengths
        width = self.width
        work: list[tuple[Node, int, tuple[int, int], Node | None]] = [(node, indent, stop, node)]
        while work:
            node, indent, stop, open_ = work.pop()
            if open_ is None:  # the end of node's block, its statements written at indent
                self._emit_block_end(node, indent, stop)
                continue
            self._emit_comments_before(_start(node), indent)
            holds = self._holds_comments(node, stop)
            fits = indent + lengths[id(node)] <= width
            if not _breakable(node) or (not holds and (fits or indent >= width)):
                self._one_line(node, self.compact(node), indent, stop)
                continue
            children = _core(node).children
            lines.append(" " * indent + self.header(node) + self._header_comment(node, children[0]))
            inner = indent + INDENT
            work.append((node, inner, stop, None))
            for i in range(len(children) - 1, -1, -1):
                child_stop = stop
                if i + 1 < len(children):
                    child_stop = _start(children[i + 1]) or stop
                child = children[i]
                work.append((child, inner, child_stop, child))
