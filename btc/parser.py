"""``.bt`` source text to :mod:`btc.ast` nodes.

The grammar is ``grammar/bt.lark`` (installed as ``btc.grammar``), parsed by lark's LALR(1)
parser.  Two design points keep parsing linear and recursion-free, so that files of 100,000
nodes and trees 10,000 levels deep parse:

* the transformer (:class:`_Builder`, one method per grammar rule, named after the rule's alias)
  is handed to the ``Lark`` constructor, so each AST node is built when its rule is reduced --
  there is no parse tree to walk afterwards;
* :class:`BTIndenter` (lark's ``Indenter`` post-lexer, with its state kept per call) turns
  indentation into ``_INDENT``/``_DEDENT`` tokens and ignores newlines inside parentheses.

For speed, the lexer's loop (:class:`_Lexer`) and the LALR loop (:func:`_drive`) are lark's own
written out, over lark's tables and with lark's callbacks; at a syntax error the text is parsed
again by lark's loop, so errors are exactly lark's (tests/language/test_fuzz.py compares both).

Every malformed input raises :class:`btc.errors.BTSyntaxError` with a 1-based line and column.
Messages are chosen the way lark's docs suggest: :data:`_EXAMPLES` maps a message to examples of
bad input, and the message whose examples fail in the same parser state as the user's text wins
(``UnexpectedInput.match_examples``' rule, with the examples parsed once and cached).
"""

from __future__ import annotations

import difflib
import gc
import importlib.resources
import math
import os
import re
import threading
from collections.abc import Iterator
from typing import Any

from lark import Lark, Token, Transformer
from lark.exceptions import LarkError, UnexpectedCharacters, UnexpectedInput, UnexpectedToken
from lark.indenter import Indenter
from lark.lexer import BasicLexer, LexerState

from btc.ast import (
    Comment,
    Decorator,
    Fallback,
    Import,
    Leaf,
    Module,
    Node,
    Parallel,
    Ref,
    Sequence,
    Span,
    TreeDef,
    Value,
)
from btc.errors import BTError, BTSyntaxError
from btc.files import read_text, refused_quote
from btc.names import CONTROL_KEYWORDS, KEYWORDS, is_name

__all__ = [
    "parse",
    "parse_file",
    "parse_expr",
    "as_module",
    "is_name",
    "KEYWORDS",
    "CONTROL_KEYWORDS",
]


class _Error(Exception):
    """A syntax error found while lexing or building; ``parse`` adds the file name and text."""

    def __init__(self, message: str, line: int, column: int, end_column: int | None = None):
        super().__init__(message)
        self.message = message
        self.line = line
        self.column = column
        self.end_column = end_column


# ---------------------------------------------------------------------------------------------
# Indentation


class BTIndenter(Indenter):
    """lark's ``Indenter`` with btc's rules: tabs in indentation are errors, dedents must return
    to an enclosing level, parentheses must balance.  Comment lines and blank lines produce
    several ``_NL`` tokens in a row; they are merged so the grammar sees one."""

    open_parens: list[Token] = []

    NL_type = "_NL"
    OPEN_PAREN_types = ["LPAR"]
    CLOSE_PAREN_types = ["RPAR"]
    INDENT_type = "_INDENT"
    DEDENT_type = "_DEDENT"
    tab_len = 8

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        # The base class keeps its state on self; a generator with local state lets one cached
        # parser serve every call.
        return self._indent(stream)

    def _indent(self, stream: Iterator[Token]) -> Iterator[Token]:
        levels = [0]
        open_parens: list[Token] = []
        # Kept for error messages: parses run one at a time (under parser._lock).
        self.open_parens = open_parens
        pending: Token | None = None  # the last of a run of _NL tokens
        last: Token | None = None
        for token in stream:
            kind = token.type
            if kind == "_NL":
                if not open_parens:
                    pending = token
                continue
            if pending is not None:
                yield from self._newline(pending, token, levels)
                pending = None
            if kind == "LPAR":
                open_parens.append(token)
            elif kind == "RPAR":
                if not open_parens:
                    raise _Error("unmatched ')'", token.line, token.column)
                open_parens.pop()
            last = token
            yield token
        if open_parens:
            paren = open_parens[-1]
            raise _Error("'(' was never closed", paren.line, paren.column)
        if pending is not None:
            yield pending
            last = pending
        while len(levels) > 1:
            levels.pop()
            yield _at(self.DEDENT_type, "", last)

    def _newline(self, nl: Token, following: Token, levels: list[int]) -> Iterator[Token]:
        yield nl
        indent = nl.value.rsplit("\n", 1)[1]
        line, column = following.line, following.column
        if "\t" in indent:
            raise _Error("tabs are not allowed in indentation", line, indent.index("\t") + 1)
        width = len(indent)
        if width > levels[-1]:
            levels.append(width)
            yield Token(self.INDENT_type, indent, line=line, column=column)
            return
        while width < levels[-1]:
            levels.pop()
            yield Token(self.DEDENT_type, indent, line=line, column=column)
        if width != levels[-1]:
            raise _Error("unindent does not match any outer indentation level", line, column)


class _Lexer(BasicLexer):
    """lark's basic lexer with its inner loop written out (issue 13: lexing was half of parsing
    a 100,000-node file).  The same terminals in the same order, the same keyword and comment
    callbacks, the same token positions; at a character no terminal matches it hands over to
    lark's own loop, which raises the error it always raised."""

    __future_interface__ = 2  # lex(state, parser_state), as lark's own lexers
    _fast: Any = None

    def _compile_fast(self) -> Any:
        scanner = self.scanner  # also builds self.callback (keywords, comments)
        try:
            pattern = "|".join(f"(?P<{t.name}>{t.pattern.to_regexp()})" for t in scanner.terminals)
            regex = self.re.compile(pattern, self.g_regex_flags)
        except (AssertionError, OverflowError, self.re.error):  # too many groups: lark's loop
            return False
        if self.use_bytes:
            return False
        return regex

    def lex(self, state: LexerState, parser_state: Any) -> Iterator[Token]:
        if self._fast is None:
            self._fast = self._compile_fast()
        regex = self._fast
        if regex is False:
            yield from super().lex(state, parser_state)
            return
        ignore, newline_types, callback = self.ignore_types, self.newline_types, self.callback
        counter = state.line_ctr
        text = state.text
        if isinstance(text, str):  # lark < 1.3 hands the text itself
            end = len(text)
        else:
            text, end = text.text, text.end
        pos, line, line_start = counter.char_pos, counter.line, counter.line_start_pos
        match = regex.match
        new = str.__new__
        while pos < end:
            m = match(text, pos, end)
            if m is None:
                break
            kind = m.lastgroup
            value = m.group()
            after = m.end()
            token = new(Token, value)
            token.type = kind
            token.start_pos = pos
            token.value = value
            token.line = line
            token.column = pos - line_start + 1
            if kind in newline_types:
                newlines = value.count("\n")
                if newlines:
                    line += newlines
                    line_start = pos + value.rindex("\n") + 1
            token.end_line = line
            token.end_column = after - line_start + 1
            token.end_pos = after
            pos = after
            handle = callback.get(kind)
            if handle is not None:
                token = handle(token)
            if kind not in ignore:
                state.last_token = token
                yield token
        counter.char_pos, counter.line, counter.line_start_pos = pos, line, line_start
        counter.column = pos - line_start + 1
        if pos < end:  # no terminal matches here: lark's loop raises its error
            yield from super().lex(state, parser_state)


def _at(kind: str, value: str, where: Token | None) -> Token:
    if where is None:
        return Token(kind, value, line=1, column=1)
    return Token(kind, value, line=where.end_line or where.line, column=where.end_column or 1)


# ---------------------------------------------------------------------------------------------
# Literals

#: An escape: a surrogate pair first (\uD83D\uDE00, one character, as JSON reads it), then
#: one \uXXXX, then any other character (refused unless it is one of _SIMPLE_ESCAPES).
_ESCAPE = re.compile(
    r"\\(u[dD][89abAB][0-9A-Fa-f]{2}\\u[dD][c-fC-F][0-9A-Fa-f]{2}|u[0-9A-Fa-f]{4}|.)"
)
_SIMPLE_ESCAPES = {'"': '"', "\\": "\\", "n": "\n", "t": "\t", "r": "\r"}


def _string(token: Token) -> str:
    """Decode a STRING token (the grammar guarantees a backslash is followed by a character)."""
    body = token.value[1:-1]
    if "\\" not in body:
        return body

    def decode(m: re.Match) -> str:
        code = m.group(1)
        simple = _SIMPLE_ESCAPES.get(code)
        if simple is not None:
            return simple
        column = token.column + 1 + m.start()
        if len(code) == 11:  # a high and a low surrogate: the character they encode
            high, low = int(code[1:5], 16), int(code[7:], 16)
            return chr(0x10000 + (high - 0xD800) * 0x400 + (low - 0xDC00))
        if len(code) == 5:
            value = int(code[1:], 16)
            if 0xD800 <= value <= 0xDFFF:
                # Python would hold it, but no UTF-8 file (.json, .xml, fmt's output) can
                raise _Error(
                    f"lone surrogate '\\{code}' in a string: U+{value:04X} is not a character "
                    "(write the character itself, or a high and low surrogate pair)",
                    token.line,
                    column,
                    column + 6,
                )
            return chr(value)
        if code == "u":
            raise _Error(r"\u needs four hex digits (\uXXXX)", token.line, column, column + 2)
        raise _Error(
            f"unknown escape '\\{code}' (use \\\" \\\\ \\n \\t \\r or \\uXXXX)",
            token.line,
            column,
            column + 2,
        )

    return _ESCAPE.sub(decode, body)


def _int(token: Token) -> int:
    try:
        return int(token.value)
    except ValueError:  # beyond Python's int-string limit (4300 digits)
        raise _Error("integer literal too long", token.line, token.column) from None


def _float(token: Token) -> float:
    value = float(token.value)
    if math.isinf(value):
        raise _Error("number too large for a float", token.line, token.column)
    return value


def _span(first: Token | Node | _Call, last: Token | Node) -> Span:
    """From the start of ``first`` to the end of ``last`` (tokens, nodes or calls)."""
    if isinstance(first, Token):
        line, column = first.line, first.column
    else:
        line, column = first.span.line, first.span.column
    if isinstance(last, Token):
        return Span(line, column, last.end_line, last.end_column)
    end = last.span
    return Span(line, column, end.end_line, end.end_column)


class _Call:
    """``NAME`` or ``NAME(literals)`` before we know whether it is a leaf or a decorator."""

    __slots__ = ("name", "args", "span")

    def __init__(self, name: str, args: tuple[Value, ...], span: Span) -> None:
        self.name = name
        self.args = args
        self.span = span


# ---------------------------------------------------------------------------------------------
# The transformer: one method per rule alias of grammar/bt.lark, called as each rule reduces.


class _Builder(Transformer):
    def start(self, children: list) -> tuple[list[Import], list[TreeDef]]:
        imports = [c for c in children if isinstance(c, Import)]
        trees = [c for c in children if isinstance(c, TreeDef)]
        seen: dict[str, TreeDef] = {}
        for tree in trees:
            if tree.name in seen:
                first = seen[tree.name].span
                raise _Error(
                    f"tree '{tree.name}' is already defined at line {first.line}",
                    tree.span.line,
                    tree.span.column,
                )
            seen[tree.name] = tree
        return imports, trees

    def expr_input(self, children: list) -> Node:
        return children[0]

    def import_name(self, children: list) -> Import:
        keyword, name = children
        return Import(name.value, False, span=_span(keyword, name))

    def import_file(self, children: list) -> Import:
        keyword, path = children
        return Import(_string(path), True, span=_span(keyword, path))

    def params(self, children: list) -> tuple[str, ...]:
        names = [t for t in children if t.type == "NAME"]
        seen: set[str] = set()
        for t in names:
            if t.value in seen:
                raise _Error(f"parameter '{t.value}' is declared twice", t.line, t.column)
            seen.add(t.value)
        return tuple(t.value for t in names)

    def tree_compact(self, children: list) -> TreeDef:
        keyword, name, *params, body = children
        params = params[0] if params else ()
        return TreeDef(name.value, body, params, span=_span(keyword, body))

    def tree_block(self, children: list) -> TreeDef:
        keyword, name, *params, body = children
        params = params[0] if params else ()
        if len(body) > 1:
            second = body[1].span
            raise _Error(
                "a tree has one root node; put these in a sequence or fallback",
                second.line,
                second.column,
            )
        return TreeDef(name.value, body[0], params, span=_span(keyword, body[0]))

    def block(self, children: list) -> list[Node]:
        return children

    # statements --------------------------------------------------------------------------

    def prefix_stmt(self, children: list) -> Decorator:
        call, child = children
        return Decorator(call.name, call.args, child, span=_span(call, child))

    prefix_expr = prefix_stmt

    def leaf_stmt(self, children: list) -> Leaf:
        call = children[0]
        return Leaf(call.name, call.args, span=call.span)

    leaf_expr = leaf_stmt

    def decorator_block(self, children: list) -> Decorator:
        call, body = children
        if len(body) != 1:
            hint = ""
            close = difflib.get_close_matches(call.name, CONTROL_KEYWORDS, n=1, cutoff=0.7)
            if close:
                hint = f" (did you mean '{close[0]}'?)"
            second = body[1].span
            raise _Error(
                f"'{call.name}' is a decorator, which has one child{hint}; "
                "put these in a sequence or fallback",
                second.line,
                second.column,
            )
        return Decorator(call.name, call.args, body[0], span=_span(call, body[0]))

    def control_stmt(self, children: list) -> Node:
        return children[0]

    def expr(self, children: list) -> Node:
        return children[0]

    def control_block(self, children: list) -> Node:
        kind, body = children
        return _control(kind, body, _span(kind, body[-1]))

    def parallel_block(self, children: list) -> Parallel:
        keyword, _lpar, threshold, _rpar, body = children
        memory = keyword.type == "PARALLEL_MEM"
        return Parallel(_int(threshold), body, memory, span=_span(keyword, body[-1]))

    # compact forms -----------------------------------------------------------------------

    def control_compact(self, children: list) -> Node:
        kind, rpar = children[0], children[-1]
        return _control(kind, children[2:-1], _span(kind, rpar))

    def parallel_compact(self, children: list) -> Parallel:
        keyword, threshold, rpar = children[0], children[2], children[-1]
        memory = keyword.type == "PARALLEL_MEM"
        return Parallel(_int(threshold), children[3:-1], memory, span=_span(keyword, rpar))

    def kind(self, children: list) -> Token:
        return children[0]

    def call(self, children: list) -> _Call:
        name = children[0]
        if len(children) == 1:
            return _Call(name.value, (), _span(name, name))
        return _Call(name.value, tuple(children[2:-1]), _span(name, children[-1]))

    def literal(self, children: list) -> Value:
        token = children[0]
        kind = token.type
        if kind == "LBRACE":
            return Ref(children[1].value)
        if kind == "INT":
            return _int(token)
        if kind == "FLOAT":
            return _float(token)
        if kind == "STRING":
            return _string(token)
        return kind == "TRUE"


_KINDS = {
    "SEQUENCE": (Sequence, False),
    "SEQUENCE_MEM": (Sequence, True),
    "FALLBACK": (Fallback, False),
    "FALLBACK_MEM": (Fallback, True),
    "SELECTOR": (Fallback, False),
    "SELECTOR_MEM": (Fallback, True),
}


def _control(kind: Token, children: list[Node], span: Span) -> Node:
    cls, memory = _KINDS[kind.type]
    return cls(children, memory, span=span)


# ---------------------------------------------------------------------------------------------
# The cached parser

_lock = threading.RLock()
_comments: list[Comment] = []  # filled by the lexer callback during one parse (under _lock)
_parser: Lark | None = None
_indenter = BTIndenter()


def _collect_comment(token: Token) -> Token:
    _comments.append(Comment(token.line, token.column, token.value.rstrip()))
    return token


def _lark() -> Lark:
    global _parser
    if _parser is None:
        grammar = (importlib.resources.files("btc.grammar") / "bt.lark").read_text("utf-8")
        # expr_input serves parse_expr: one compact node, blank lines around it allowed.
        grammar += "\nexpr_input: _NL? (expr | _INDENT expr _NL? _DEDENT) _NL?\n"
        _parser = Lark(
            grammar,
            parser="lalr",
            # basic, not contextual: that would read keywords as names where a name fits
            lexer=_Lexer,
            postlex=_indenter,
            transformer=_Builder(),
            start=["start", "expr_input"],
            lexer_callbacks={"COMMENT": _collect_comment},
            maybe_placeholders=False,
        )
    return _parser


# ---------------------------------------------------------------------------------------------
# Public API


def parse(text: str, filename: str = "<string>") -> Module:
    """Parse a whole ``.bt`` file.  Raises :class:`BTSyntaxError` for any malformed text."""
    if not isinstance(text, str):
        raise TypeError(f"parse() needs a str, not {type(text).__name__}")
    if text.startswith("\ufeff"):
        # Some editors start UTF-8 files with a byte-order mark; it is invisible to the user,
        # so positions are counted without it.
        text = text[1:]
    with _lock:
        _comments.clear()
        try:
            _precheck(text, module=True)
            imports, trees = _run(text + "\n", "start")
        except _Error as e:
            raise _syntax_error(e, filename, text) from None
        comments = tuple(_comments)
        _comments.clear()
    lines = text.split("\n")
    return Module(
        imports,
        trees,
        filename=filename,
        comments=comments,
        source=text,
        span=Span(1, 1, len(lines), len(lines[-1]) + 1),
    )


def parse_file(path: str | os.PathLike) -> Module:
    """Read (:func:`btc.files.read_text`) and parse a ``.bt`` file.  A syntax error in a file
    that may not be quoted (:func:`btc.files.quote_refusal`) quotes nothing of it."""
    name = os.fspath(path)
    text = read_text(path)
    try:
        return parse(text, filename=name)
    except BTError as e:
        raise unquoted(e, name) from None


def unquoted(error: BTError, path: str) -> BTError:
    """``error``, a syntax error in the file ``path`` the user named, without its text when
    :func:`btc.files.quote_refusal` says the file may not be quoted (a symlink out of its
    folder, a file under /proc)."""
    return refused_quote(error, path, "not valid .bt source")


def as_module(obj: object, filename: str | None = None) -> Module:
    """``obj`` as a :class:`~btc.ast.Module`: ``.bt`` text parsed, a module as it is, a tree
    definition or a bare node wrapped (a bare node as the tree ``main``), and a checked
    :class:`~btc.checker.Program`, a compiled :class:`~btc.Tree` or an interpreter (anything
    with a ``module``) by its module.  ``filename`` names the text, or the wrapped module."""
    if isinstance(obj, str):
        return parse(obj, filename=filename or "<string>")
    if isinstance(obj, Module):
        return obj
    if isinstance(obj, TreeDef):
        return Module((), (obj,), filename=filename)
    if isinstance(obj, Node):
        return Module((), (TreeDef("main", obj),), filename=filename)
    module = getattr(obj, "module", None)
    if isinstance(module, Module):
        return module
    raise TypeError(
        "expected .bt text, a btc.ast node or module, or a checked or compiled tree,"
        f" not {type(obj).__name__}"
    )


def parse_expr(text: str, filename: str = "<string>") -> Node:
    """Parse one node in compact form, e.g. ``"fallback(sequence(enemy(1, 0), shoot), right)"``."""
    if not isinstance(text, str):
        raise TypeError(f"parse_expr() needs a str, not {type(text).__name__}")
    with _lock:
        _comments.clear()
        try:
            _precheck(text, module=False)
            return _run(text, "expr_input")
        except _Error as e:
            raise _syntax_error(e, filename, text) from None
        finally:
            _comments.clear()


def _syntax_error(e: _Error, filename: str, text: str) -> BTSyntaxError:
    return BTSyntaxError(
        e.message,
        filename=filename,
        line=e.line,
        column=e.column,
        end_column=e.end_column,
        source=text,
    )


# Control characters (other than tab, newline and CR before LF), and lone surrogates, never
# belong in source; reject them up front with their position (binary files, pasted garbage).
_FORBIDDEN = re.compile(r"[\x00-\x08\x0b-\x0c\x0e-\x1f\x7f-\x9f\ud800-\udfff\ufeff]|\r(?!\n)")
_LEADING_INDENT = re.compile(r"(?:[ \t]*(?:#[^\n]*)?\r?\n)*([ \t]+)(?=[^\s#])")


def _precheck(text: str, *, module: bool) -> None:
    bad = _FORBIDDEN.search(text)
    if bad is not None:
        char = bad.group()
        line, column = _position(text, bad.start())
        if char == "\ufeff":
            message = "byte order mark (U+FEFF) is only allowed at the start of a file"
        elif char == "\x00":
            message = "NUL byte in source (is this a binary file?)"
        elif char == "\r":
            message = "carriage return (U+000D) without a line feed"
        else:
            message = f"control character U+{ord(char):04X} is not allowed in source"
        raise _Error(message, line, column)
    if module:
        m = _LEADING_INDENT.match(text)
        if m is not None:
            line, _ = _position(text, m.start(1))
            indent = m.group(1)
            if "\t" in indent:
                raise _Error("tabs are not allowed in indentation", line, indent.index("\t") + 1)
            raise _Error("unexpected indentation", line, len(indent) + 1)


def _position(text: str, offset: int) -> tuple[int, int]:
    line = text.count("\n", 0, offset) + 1
    return line, offset - (text.rfind("\n", 0, offset) + 1) + 1


class _Table:
    """lark's LALR(1) table for one start symbol, flattened for :func:`_drive`: per state, per
    token or rule name, ``(True, next state)`` to shift or ``(False, (size, rule name,
    callback))`` to reduce -- so that the loop never hashes lark's ``Rule`` objects (their
    ``__eq__`` is Python code, called once per reduction by lark's own loop)."""

    def __init__(self, parser: Lark, start: str) -> None:
        from lark.parsers.lalr_analysis import Shift

        inner = parser.parser.parser.parser  # ParsingFrontend -> LALR_Parser -> _Parser
        table, callbacks = inner.parse_table, inner.callbacks
        reductions: dict[int, tuple[int, str, Any]] = {}
        self.states: dict[int, dict[str, tuple[bool, Any]]] = {}
        for state, actions in table.states.items():
            row: dict[str, tuple[bool, Any]] = {}
            for key, (action, arg) in actions.items():
                if action is Shift:
                    row[key] = (True, arg)
                else:
                    rule = reductions.setdefault(
                        id(arg), (len(arg.expansion), arg.origin.name, callbacks[arg])
                    )
                    row[key] = (False, rule)
            self.states[state] = row
        self.start = table.start_states[start]
        self.end = table.end_states[start]
        self.token_callbacks = {k: v for k, v in callbacks.items() if isinstance(k, str)}


_tables: dict[str, _Table] = {}


def _drive(parser: Lark, text: str, start: str) -> Any:
    """lark's LALR(1) loop (``ParserState.feed_token``) written out over the flattened table:
    the same shifts, reductions and callbacks, so the same result, in about two thirds of the
    time on large files.  Any trouble (a syntax error) raises; the caller then parses again
    with lark's own loop, whose errors carry the parser state the messages need."""
    table = _tables.get(start)
    if table is None:
        table = _tables[start] = _Table(parser, start)
    states, token_callbacks = table.states, table.token_callbacks
    state_stack = [table.start]
    values: list[Any] = []
    push_state, push_value = state_stack.append, values.append
    token = None
    for token in parser.parser._make_lexer_thread(text).lex(None):
        kind = token.type
        while True:
            shift, arg = states[state_stack[-1]][kind]
            if shift:
                push_state(arg)
                callback = token_callbacks.get(kind)
                push_value(token if callback is None else callback(token))
                break
            size, name, callback = arg
            if size:
                children = values[-size:]
                del state_stack[-size:]
                del values[-size:]
            else:
                children = []
            push_value(callback(children))
            push_state(states[state_stack[-1]][name][1])
    # $END: the same reductions, until the start symbol.  Written out again rather than fed
    # through the loop above, whose every reduction would then test for the end (measured:
    # 4-6% of a 100,000-node parse, with the end token chained onto the lexer's).
    end = Token.new_borrow_pos("$END", "", token) if token else Token("$END", "", 0, 1, 1)
    while True:
        shift, arg = states[state_stack[-1]][end.type]
        if shift:
            raise ValueError("shift on $END")  # not in an LALR table lark built
        size, name, callback = arg
        if size:
            children = values[-size:]
            del state_stack[-size:]
            del values[-size:]
        else:
            children = []
        push_value(callback(children))
        push_state(states[state_stack[-1]][name][1])
        if state_stack[-1] == table.end:
            return values[-1]


def _run(text: str, start: str):
    parser = _lark()
    # The parse allocates millions of small acyclic objects; the cyclic collector would rescan
    # the growing heap again and again (superlinear on 100,000-node files), so pause it.
    collecting = gc.isenabled()
    gc.disable()
    try:
        try:
            return _drive(parser, text, start)
        except _Error:
            raise  # the AST builder's own message, found the same way by lark's loop
        except Exception:
            # A syntax error: parse again with lark's loop, which raises it with the parser
            # state the messages are chosen from (the lexer's comments are collected again).
            _comments.clear()
        return parser.parse(text, start=start)
    except UnexpectedCharacters as e:
        raise _Error(_bad_character(text, e), e.line, e.column) from None
    except UnexpectedToken as e:
        raise _unexpected_token(e, text, start) from None
    except UnexpectedInput as e:  # pragma: no cover - other lark input errors
        line, column = getattr(e, "line", 1), getattr(e, "column", 1)
        if not isinstance(line, int) or not isinstance(column, int):
            line, column = 1, 1
        raise _Error(str(e).split("\n", 1)[0], line, column) from None
    except LarkError as e:  # pragma: no cover - lark internals; still the user's input
        raise _Error(f"cannot parse: {e}", 1, 1) from None
    finally:
        if collecting:
            gc.enable()


def _bad_character(text: str, e: UnexpectedCharacters) -> str:
    char = e.char
    if char == '"':
        return "unterminated string (strings end on the same line with '\"')"
    if char == "\t":
        return "tabs are not allowed in indentation"
    if char == ".":
        return "a float needs digits on both sides of '.' (write 2.0 or 0.5)"
    if char == "'":
        return "strings are written in double quotes"
    if char.isprintable():
        return f"unexpected character '{char}'"
    return f"unexpected character U+{ord(char):04X}"


# Messages for parse errors, chosen by lark's match_examples: each message lists bad inputs that
# fail in the same parser state as the text it describes.  Order matters: the first match wins.
_EXAMPLES: dict[str, list[str]] = {
    "expected a tree (tree NAME: ...)": ["", "# only a comment\n", "import a\n"],
    "imports come before the trees": ["tree a: b\nimport c\n"],
    "expected 'tree' or 'import' at the start of the line": [
        "a\n",
        "tree a: b\nc\n",
        "import a\nb\n",
    ],
    "expected the name of a vocabulary or a \"file.bt\" after 'import'": [
        "import\n",
        "import (\n",
        "import sequence\n",
        "import 3\n",
    ],
    "expected the end of the line after the import": ["import a b\n", "import a(1)\n"],
    "expected the tree's name after 'tree'": [
        "tree\n",
        "tree :\n",
        "tree sequence: a\n",
        "tree 3: a\n",
        "tree (a): b\n",
        "import a\ntree\n",
        "tree a: b\ntree\n",
    ],
    "expected ':' after the tree's name": ["tree a\n", "tree a b\n", "tree a(1): b\n"],
    "expected the tree's body after ':' (on the same line, or an indented block)": [
        "tree a:\n",
        "tree a: :\n",
        "tree a: )\n",
        "tree a: 3\n",
        "tree a:\ntree b: c\n",
    ],
    "expected an indented block": [
        "tree a:\n    sequence:\n",
        "tree a:\n    sequence:\n    b\n",
        "tree a:\n    not:\n",
        "tree a:\n    parallel(1):\n",
        "tree a:\nb\n",
    ],
    "unexpected indentation": ["tree a:\n    b\n        c\n", "import a\n    import b\n"],
    "expected ':' or '(' after the control keyword": [
        "tree a:\n    sequence\n        b\n",
        "tree a: sequence\n",
        "tree a:\n    fallback b\n",
        "tree a: sequence b\n",
    ],
    "'parallel' needs its threshold in parentheses: parallel(M)": [
        "tree a:\n    parallel:\n        b\n",
        "tree a: parallel\n",
        "tree a: parallel()\n",
        "tree a: parallel(b)\n",
        "tree a: parallel(1.5, b)\n",
    ],
    'arguments must be literals (numbers, "strings", true, false) or {keys}': [
        "tree a: b(c)\n",
        "tree a: b(1, c)\n",
        "tree a: b(-)\n",
        "tree a: b(sequence)\n",
    ],
    "expected ',' or ')'": ["tree a: b(1 2)\n", "tree a: sequence(b 1)\n"],
    "expected a node": [
        "tree a: sequence(,)\n",
        "tree a: sequence(b,,)\n",
        "tree a: sequence(1)\n",
        "tree a: parallel(1, 2)\n",
        "tree a:\n    not ,\n",
    ],
    "expected the end of the line": [
        "tree a: b c(1) :\n",
        "tree a:\n    sequence(b) c\n",
        "tree a: sequence(b) c\n",
        "tree a: b(1) )\n",
    ],
    "a tree's body on the same line is one compact node; use an indented block": [
        "tree a: sequence:\n",
        "tree a: not b:\n",
    ],
}


def _unexpected_token(e: UnexpectedToken, text: str, start: str) -> _Error:
    token = e.token
    accepts = e.accepts or e.expected
    open_parens = list(_indenter.open_parens)  # read before match_examples parses again
    message = None
    if open_parens and token.type in ("TREE", "IMPORT", "$END"):
        paren = open_parens[-1]
        if token.type == "$END" or paren.line < token.line:
            return _Error("'(' was never closed", paren.line, paren.column)
    if accepts == {"_INDENT"}:
        message = "expected an indented block"
    elif token.type == "_INDENT":
        message = "unexpected indentation"
    elif start == "start":
        message = _match_example(e.state, accepts, token)
    if message is None:
        message = f"unexpected {_describe(token)}; expected {_expected(accepts)}"
    if token.type in _KEYWORD_TOKENS and "NAME" in accepts:
        message = f"'{token.value}' is a keyword, not a name; {message}"
    if token.type == "NAME" and message.startswith("expected 'tree'"):
        close = difflib.get_close_matches(token.value, ("tree", "import"), n=1, cutoff=0.6)
        if close:
            message += f" (did you mean '{close[0]}'?)"
    end = _end_of_text(text)
    line, column = token.line, token.column
    if token.type == "$END" or (line, column) > end:
        line, column = end
    return _Error(message, line, column)


_example_table: list[tuple[str, object, frozenset, str, str]] | None = None


def _match_example(state: object, accepts: set[str], token: Token) -> str | None:
    """The message of :data:`_EXAMPLES` for an error in ``state`` at ``token``.

    The same rule as lark's ``UnexpectedInput.match_examples(..., use_accepts=True,
    token_type_match_fallback=True)`` -- same state and accepted tokens; an exact token match
    wins, then a token-type match, then the first example in that state -- but the examples
    are parsed once, not at every error (the fuzz tests make thousands of errors).
    """
    global _example_table
    if _example_table is None:
        table = []
        parser = _lark()
        for label, examples in _EXAMPLES.items():
            for example in examples:
                try:
                    parser.parse(example, start="start")
                except UnexpectedToken as ut:
                    accepted = frozenset(ut.accepts or ut.expected)
                    table.append((label, ut.state, accepted, ut.token.type, str(ut.token)))
                except (UnexpectedInput, _Error):  # fails in the lexer, indenter or builder
                    continue
        _example_table = table
    accepts = frozenset(accepts)
    candidate: str | None = None
    typed = False
    for label, ex_state, ex_accepts, ex_type, ex_value in _example_table:
        if ex_state != state or ex_accepts != accepts:
            continue
        if ex_type == token.type:
            if ex_value == str(token):
                return label
            if not typed:
                candidate, typed = label, True
        if candidate is None:
            candidate = label
    return candidate


def _end_of_text(text: str) -> tuple[int, int]:
    stripped = text.rstrip()
    if not stripped:
        return 1, 1
    return _position(stripped, len(stripped) - 1)[0], len(stripped.rsplit("\n", 1)[-1]) + 1


_KEYWORD_TOKENS = {
    "TREE",
    "IMPORT",
    "SEQUENCE",
    "FALLBACK",
    "SELECTOR",
    "PARALLEL",
    "TRUE",
    "FALSE",
}
_KEYWORD_TOKENS |= {"SEQUENCE_MEM", "FALLBACK_MEM", "SELECTOR_MEM", "PARALLEL_MEM", "DECORATOR_MEM"}

_TOKEN_WORDS = {
    "$END": "end of file",
    "_NL": "end of line",
    "_INDENT": "indentation",
    "_DEDENT": "end of block",
    "NAME": "name",
    "INT": "integer",
    "FLOAT": "float",
    "STRING": "string",
    "LPAR": "'('",
    "RPAR": "')'",
    "COMMA": "','",
    "COLON": "':'",
    "DECORATOR_MEM": "'repeat*' or 'retry*'",
}


_EXPECTED_WORDS = {
    **_TOKEN_WORDS,
    "NAME": "a name",
    "INT": "an integer",
    "FLOAT": "a float",
    "STRING": "a string",
}


def _describe(token: Token) -> str:
    kind = token.type
    if kind in ("NAME", "INT", "FLOAT", "STRING"):
        value = token.value if len(token.value) <= 30 else token.value[:27] + "..."
        return f"{_TOKEN_WORDS[kind]} {value!r}" if kind != "STRING" else f"string {value}"
    if kind in _TOKEN_WORDS:
        return _TOKEN_WORDS[kind]
    return f"'{token.value}'"


def _expected(kinds) -> str:
    words = sorted(
        {_EXPECTED_WORDS.get(k, "'" + k.lower().replace("_mem", "*") + "'") for k in kinds}
    )
    if not words:
        return "nothing more"
    if len(words) == 1:
        return words[0]
    return ", ".join(words[:-1]) + " or " + words[-1]
