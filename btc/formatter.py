"""Canonical ``.bt`` source for any AST node: one visitor that writes text, like ``ast.unparse``.

Layout, decided here and nowhere else (docs/language.md, "Canonical format"):

* 4-space indentation; imports first, then a blank line, then the trees separated by one blank
  line; a file ends with one newline.
* The author's layout is kept (issue 24), read from the source text of a parsed module: a node
  written as a block stays a block; a compact node written with a comma after its last child
  stays exploded, one child per line in its parentheses (black's "magic trailing comma");
  one-line trees written on consecutive lines stay together.
* Any other node (and every node of a tree built in code) is printed in compact form
  (``fallback(sequence(a, b), c)``) when that text fits in the remaining width and holds no
  comments; otherwise in block form, its children one per line (exploded, inside an exploded
  node's parentheses).  A leaf, or a decorator chain ending in a leaf or an empty control, has
  no block form and is always one line.  Past ``width`` columns of indentation nothing fits, so
  deeper nodes stay compact (this keeps the output of a 10,000-deep tree linear in its size).
* Decorator prefixes stay on the line of the node they decorate (``not sequence:``); a
  decorator's block form (``retry(3):`` and its child below) is kept, never produced.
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
comment is written at the next place that has one, or at the end of the file).  End-of-line
comments keep their columns: a run of consecutive lines whose comments stood in one column stays
aligned, moving right as one when code reaches it (:meth:`_Writer._aligned`).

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
    if isinstance(node, Module):
        writer = _Writer(width, node.comments, node.source)
    else:
        writer = _Writer(width, (), None)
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


class _Source:
    """The text a parsed module was read from, to tell how its author laid a node out: the
    AST holds the same tree for every layout, the spans say where each node stands, and a
    look at the characters there says which form it was written in (docs/language.md,
    "Canonical format").  Every look is bounded by a gap between tokens or a call's literal
    arguments, so reading the layout of a whole file stays linear in its size."""

    def __init__(self, text: str) -> None:
        self.text = text
        starts = [0]
        find = text.find
        at = find("\n")
        while at >= 0:
            starts.append(at + 1)
            at = find("\n", at + 1)
        self.starts = starts

    def offset(self, line: int, column: int) -> int:
        return self.starts[line - 1] + column - 1

    def _skip_call(self, at: int) -> int:
        """The offset after the name (``sequence*``, ``retry``) and parenthesised literals
        (``(3)``, ``("a)", 2)``) of the call starting at ``at``, and the blanks after them."""
        text = self.text
        n = len(text)
        while at < n and (text[at].isalnum() or text[at] in "_*"):
            at += 1
        at = self._skip_blanks(at)
        if at < n and text[at] == "(":
            depth = 0
            while at < n:
                ch = text[at]
                if ch == '"':  # a string literal: up to its closing quote, escapes skipped
                    at += 1
                    while at < n and text[at] != '"':
                        at += 2 if text[at] == "\\" else 1
                elif ch == "(":
                    depth += 1
                elif ch == ")":
                    depth -= 1
                    if depth == 0:
                        break
                at += 1
            at = self._skip_blanks(at + 1)
        return at

    def _skip_blanks(self, at: int) -> int:
        """Past spaces, tabs, line breaks and comments (the text between two tokens)."""
        text = self.text
        n = len(text)
        while at < n:
            ch = text[at]
            if ch in " \t\r\n":
                at += 1
            elif ch == "#":
                end = text.find("\n", at)
                at = n if end < 0 else end
            else:
                break
        return at

    def has_colon_after_call(self, node: Node) -> bool:
        """Whether the call or keyword that ``node`` starts with is followed by ``:`` (the
        header of a block: ``sequence:``, ``parallel(2):``, ``retry(3):``)."""
        at = self._skip_call(self.offset(node.span.line, node.span.column))
        return at < len(self.text) and self.text[at] == ":"

    def has_trailing_comma(self, node: Control) -> bool:
        """Whether a compact ``node`` has a comma after its last child (``fallback(a, b,)``)."""
        last = node.children[-1].span
        start = self.offset(last.end_line, last.end_column)
        end = self.offset(node.span.end_line, node.span.end_column) - 1  # its ')'
        at = self._skip_blanks(start)
        # Only blanks may follow the comma: a node whose children were edited (its span kept,
        # the last child gone) must not read the comma before a removed child as its own.
        return at < end and self.text[at] == "," and self._skip_blanks(at + 1) == end


# The forms of a statement (_Writer._form).
_LINE, _BLOCK, _PARENS = "line", "block", "parens"
# What a work item of _Writer.statement is.
_STATEMENT, _END_BLOCK, _END_PARENS = 0, 1, 2


class _Writer(NodeVisitor):
    """Writes one node; holds the output lines and the comments not yet placed.

    As a visitor it writes whole statements: a module, a tree definition, an import, and any
    other node as a statement at indentation 0 (:meth:`generic_visit`).  ``source`` is the
    text a parsed module was read from: with it, the author's layout is kept (:meth:`_form`);
    without it (a tree built in code) every node takes the form that fits."""

    def __init__(self, width: int, comments: tuple[Comment, ...], source: str | None) -> None:
        self.width = width
        self.lines: list[str] = []
        #: per output line, the comment that ends it (aligned by :meth:`write`), or None
        self.ends: list[Comment | None] = []
        self.comments = sorted(comments)
        self.next_comment = 0  # index of the first comment not yet written
        self.lengths: dict[int, int] = {}  # id(node) -> length of its compact form
        self.names: set[str] = set()  # names already checked
        self.pieces = _Pieces(self._call)
        self.source = _Source(source) if source is not None else None

    def _add(self, text: str, comment: Comment | None = None) -> None:
        """One output line: its code, and the comment at its end."""
        self.lines.append(text)
        self.ends.append(comment)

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

    # the author's layout ----------------------------------------------------------------

    def _written_as_block(self, node: Node) -> bool:
        """Whether ``node`` was written as a block (``fallback:``, ``not sequence*:``,
        ``retry(3):`` followed by indented lines): then it stays one."""
        source = self.source
        if source is None:
            return False
        while isinstance(node, Decorator):
            if self._decorator_block(node):
                return True
            node = node.child
        if not isinstance(node, Control) or not node.children or node.span is None:
            return False
        # A block ends with its last child; a compact form with its ')'.
        return _end(node) == _end(node.children[-1]) and source.has_colon_after_call(node)

    def _decorator_block(self, node: Decorator) -> bool:
        """Whether the decorator ``node`` was written as a block, ``retry(3):`` with its child
        on the indented line below (a prefix has its child on its own line)."""
        source = self.source
        span, child = node.span, node.child.span
        return (
            source is not None
            and span is not None
            and child is not None
            and child.line > span.line
            and source.has_colon_after_call(node)
        )

    def _block_parts(self, node: Node) -> tuple[str, tuple[Node, ...]]:
        """The header (``not repeat(2) sequence*:``, ``retry(3):``) and the statements of
        ``node`` in block form: a control's children, or the child of the decorator that
        was written as a block."""
        prefix = []
        while isinstance(node, Decorator):
            call = self._call(node.name, node.args)
            if self._decorator_block(node):
                return "".join(prefix) + call + ":", (node.child,)
            prefix.append(call + " ")
            node = node.child
        return "".join(prefix) + _HEAD.visit(node), node.children

    def _magic_comma(self, node: Node) -> bool:
        """Whether ``node``'s control (under its prefixes) was written in parentheses with a
        comma after its last child: black's "magic trailing comma", which keeps it exploded,
        one child per line."""
        if self.source is None:
            return False
        core = _core(node)
        if not isinstance(core, Control) or not core.children:
            return False
        last = core.children[-1].span
        if core.span is None or last is None or _end(core) <= (last.end_line, last.end_column):
            return False
        return self.source.has_trailing_comma(core)

    def _form(self, node: Node, indent: int, stop: tuple[int, int], in_parens: bool, extra: int):
        """How to write ``node`` as a statement at ``indent``: on one line (``_LINE``), as a
        block (``_BLOCK``) or exploded in parentheses, one child per line (``_PARENS``).

        A node written as a block stays a block; one written exploded with a trailing comma
        stays exploded; any other is one line if it fits (``extra`` more columns are taken on
        its line) and holds no comments, else a block (exploded inside parentheses, where no
        block can stand).  A leaf is always one line."""
        if not in_parens and self._written_as_block(node):
            return _BLOCK
        if not _breakable(node):
            return _LINE
        if self._magic_comma(node):
            return _PARENS
        holds = self._holds_comments(node, stop, in_parens)
        fits = indent + extra + self.lengths[id(node)] <= self.width
        if not holds and (fits or indent >= self.width):
            return _LINE
        return _PARENS if in_parens else _BLOCK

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

    def opening(self, node: Node) -> str:
        """``not fallback(`` -- the prefixes and keyword of a node exploded in parentheses."""
        prefix = []
        while isinstance(node, Decorator):
            prefix.append(self._call(node.name, node.args) + " ")
            node = node.child
        return "".join(prefix) + _keyword(node) + "("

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
            self._add(" " * indent + self._take().text)

    def _header_comment(self, node: Node, first: Node) -> Comment | None:
        """The pending comment on ``node``'s first line, before ``first`` (its first child),
        to end ``node``'s block header."""
        c = self._peek()
        start = _start(first)
        if node.span is None or c is None or c.line != node.span.line:
            return None
        if start is not None and _pos(c) >= start:
            return None
        return self._take()

    def _trailing(self, line: int | None, stop: tuple[int, int] = _INFINITY) -> Comment | None:
        """The pending comment on source line ``line`` (before ``stop``), to end an output
        line."""
        c = self._peek()
        if line is not None and c is not None and c.line == line and _pos(c) < stop:
            return self._take()
        return None

    def _holds_comments(self, node: Node, stop: tuple[int, int], in_parens: bool = False) -> bool:
        """Whether ``node`` must be printed in block form to keep its comments in place.

        It must if a pending comment lies inside its content (before the end of its last
        leaf), or, past its trailing comments (:meth:`_one_line`), on a later line before
        ``stop`` and indented deeper than ``node`` -- a comment at the end of its block (not
        inside parentheses, where such a comment ends the parentheses' block instead).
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
        if in_parens:
            return False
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

    def _one_line(
        self, node: Node, text: str, indent: int, stop: tuple[int, int], suffix: str = ""
    ) -> None:
        """Write ``text``, the one-line form of ``node``, and ``suffix`` (a comma in
        parentheses), with its comments.

        Comments inside the content of a node that has no block form go before the line.
        The first comment after its last leaf, up to the end of its last source line, ends the
        line; any others stay pending and follow as own-line comments.  (Moving an inner
        comment to the end of the line instead would let it escape its node on the next run.)
        """
        pad = " " * indent
        if self.next_comment >= len(self.comments):  # the common case: nothing to place
            self._add(pad + text + suffix)
            return
        inside = self._take_before(_content_end(node))
        trailing = None
        c = self._peek()
        if node.span is not None and c is not None:
            if _pos(c) < min((node.span.end_line + 1, 0), stop):
                trailing = self._take()
        for c in inside:
            self._add(pad + c.text)
        self._add(pad + text + suffix, trailing)

    def _emit_block_end(self, owner: Node, indent: int, stop: tuple[int, int]) -> None:
        """Write the comments that close ``owner``'s block (see :meth:`_holds_comments`)."""
        if owner.span is None:
            return
        column = owner.span.column
        while (c := self._peek()) is not None and (c.line, c.column) < stop and c.column > column:
            self._add(" " * indent + self._take().text)

    # writing ----------------------------------------------------------------------------

    def write(self, node: Node) -> str:
        end = self.visit(node)
        return "\n".join(self._aligned()) + end

    def _aligned(self) -> list[str]:
        """The output lines with their end-of-line comments placed.

        A run of consecutive lines whose comments stood in one column of the source stays
        aligned: at that column if every line's code ends two spaces before it, else two
        spaces after the longest line of the run.  A comment in no such run keeps its column
        if its line is as the author wrote it (and two spaces are left), else it follows its
        code after two spaces.  (Aligned again, every comment is where it is: formatting is
        idempotent.)"""
        lines, ends = self.lines, self.ends
        out = list(lines)
        i, n = 0, len(lines)
        while i < n:
            comment = ends[i]
            if comment is None:
                i += 1
                continue
            j = i + 1
            while j < n and (end := ends[j]) is not None and end.column == comment.column:
                j += 1
            longest = max(len(lines[k]) for k in range(i, j))
            column = comment.column - 1  # the characters before the '#'
            if j - i == 1 and not self._as_written(lines[i], comment):
                column = 0
            column = max(column, longest + 2)
            for k in range(i, j):
                out[k] = lines[k].ljust(column) + ends[k].text
            i = j
        return out

    def _as_written(self, code: str, comment: Comment) -> bool:
        """Whether ``code`` is the text before ``comment`` on its source line."""
        if self.source is None or comment.line > len(self.source.starts):
            return False
        start = self.source.starts[comment.line - 1]
        return self.source.text[start : start + comment.column - 1].rstrip() == code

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
        previous_one_line = False
        for i, tree in enumerate(trees):
            blank = len(self.lines)
            if i > 0 or module.imports:
                self._add("")
            self._emit_comments_before(_start(tree), 0)
            stop = (_start(trees[i + 1]) if i + 1 < len(trees) else None) or _INFINITY
            first = len(self.lines)
            self.tree(tree, stop)
            one_line = len(self.lines) == first + 1
            if i > 0 and previous_one_line and one_line and self._adjacent(trees[i - 1], tree):
                # One-line trees written on consecutive lines stay together.
                del self.lines[blank], self.ends[blank]
            previous_one_line = one_line
        if self._peek() is not None and self.lines:
            self._add("")  # comments at the end of the file, after a blank line
        while self._peek() is not None:
            self._add(self._take().text)

    def _adjacent(self, before: TreeDef, after: TreeDef) -> bool:
        """Whether ``after`` starts on the line after the end of ``before`` in the source."""
        if self.source is None or before.span is None or after.span is None:
            return False
        return after.span.line == before.span.end_line + 1

    def _emit_file_header(self, first: Node) -> None:
        """The comments before the first statement; a blank line after them stays (a file's
        header comment is usually set apart from the code)."""
        position = _start(first)
        if position is None:
            return
        last = None
        while (c := self._peek()) is not None and (c.line, c.column) < position:
            last = self._take()
            self._add(last.text)
        if last is not None and position[0] > last.line + 1:
            self._add("")

    def import_(self, imp: Import) -> None:
        target = _quote(imp.target) if imp.is_file else self._name(imp.target)
        line = imp.span.line if imp.span is not None else None
        self._add("import " + target, self._trailing(line))

    def tree(self, tree: TreeDef, stop: tuple[int, int]) -> None:
        params = ""
        if tree.params:
            params = "(" + ", ".join(self._name(p) for p in tree.params) + ")"
        head = "tree " + self._name(tree.name) + params + ":"
        body = tree.body
        written_as_block = (
            self.source is not None
            and tree.span is not None
            and body.span is not None
            and body.span.line > tree.span.line
        )
        if not written_as_block:
            if self._magic_comma(body):
                self.statement(body, 0, stop, head + " ")
                return
            fits = len(head) + 1 + self.lengths[id(body)] <= self.width
            if fits and not self._holds_comments(tree, stop):
                self._one_line(tree, head + " " + self.compact(body), 0, stop)
                return
        self._add(head, self._header_comment(tree, body))
        self.statement(body, INDENT, stop)
        self._emit_block_end(tree, INDENT, stop)

    def statement(self, node: Node, indent: int, stop: tuple[int, int], prefix: str = "") -> None:
        """Write ``node`` as a statement of a block at ``indent`` (followed in the source by
        whatever starts at ``stop``), its first line after ``prefix``.

        Iterative (issue 13): the work is a stack of statements to write and of blocks and
        parentheses to close, so a tree whose comments force block form 10,000 levels deep
        needs no recursion."""
        work: list[tuple] = [(_STATEMENT, node, indent, stop, False, prefix, "")]
        while work:
            item = work.pop()
            what = item[0]
            if what == _END_BLOCK:  # the end of a block, its statements written at indent
                _, owner, indent, stop = item
                self._emit_block_end(owner, indent, stop)
                continue
            if what == _END_PARENS:  # the ')' of an exploded node written at indent
                _, owner, indent, stop, suffix = item
                end = _end(owner)
                for c in self._take_before(end):  # after its last child, inside the ')'
                    self._add(" " * (indent + INDENT) + c.text)
                line = owner.span.end_line if owner.span is not None else None
                self._add(" " * indent + ")" + suffix, self._trailing(line, stop))
                continue
            _, node, indent, stop, in_parens, prefix, suffix = item
            self._emit_comments_before(_start(node), indent)
            form = self._form(node, indent, stop, in_parens, len(prefix) + len(suffix))
            pad = " " * indent
            if form == _LINE:
                self._one_line(node, prefix + self.compact(node), indent, stop, suffix)
                continue
            if form == _BLOCK:
                head, children = self._block_parts(node)
                self._add(pad + prefix + head, self._header_comment(node, children[0]))
                work.append((_END_BLOCK, node, indent + INDENT, stop))
                child_in_parens = False
                child_suffix = ""
                last_stop = stop
            else:
                core = _core(node)
                children = core.children
                self._add(
                    pad + prefix + self.opening(node), self._header_comment(node, children[0])
                )
                work.append((_END_PARENS, node, indent, stop, suffix))
                child_in_parens = True
                child_suffix = ","
                last_stop = _end(core) or stop
            inner = indent + INDENT
            for i in range(len(children) - 1, -1, -1):
                child_stop = last_stop
                if i + 1 < len(children):
                    child_stop = _start(children[i + 1]) or last_stop
                child = children[i]
                work.append(
                    (_STATEMENT, child, inner, child_stop, child_in_parens, "", child_suffix)
                )
            if form == _PARENS and isinstance(core, Parallel):
                self._add(" " * inner + str(core.threshold) + ",")
