"""What ``btc lsp`` knows of ``.bt`` documents, without the protocol (docs/editors.md).

A :class:`Project` holds the open documents (their editor text wins over the file on disk) and
answers the editor's questions about them.  Every position here is 0-based, lines and
*character* columns of the text (Python string indices); :mod:`btc.lsp.server` converts them to
the editor's encoding.  A :data:`Range` is ``(line, column, end line, end column)``, the end
exclusive.

- Diagnostics are :func:`btc.checker.check`'s (and the parser's) messages, each at the range the
  checker gives (``FILE:LINE:COL`` to ``end_column``; to the end of the word when the node spans
  several lines), with the places it names as related locations.  A problem in an imported file
  is shown at the ``import`` line that leads to it, with the place itself as related location.
- Parsing is once per change of a document: imported files are parsed once per version (open
  documents) or per modification time and size (files on disk), and a document is checked again
  only when it or a file it read changed.
- Names are resolved by the checker's :class:`btc.scope.Scope`: the trees of the file and of
  its imports, the vocabularies given (``--vocab``, the editor's settings) and imported
  (registered, standard library, ``btc.vocabularies`` entry points), as ``btc check`` does.
"""

from __future__ import annotations

import difflib
import gc
import inspect
import os
import re
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from btc import ast
from btc.checker import Report, check
from btc.errors import BTError
from btc.files import MAX_INPUT_BYTES, quote_refusal, read_text
from btc.names import is_name
from btc.scope import Scope
from btc.vocabulary import Entry, Vocabulary, available, resolve

__all__ = [
    "Range",
    "Place",
    "Problem",
    "Edit",
    "Item",
    "Symbol",
    "Files",
    "Analysis",
    "Project",
    "RenameError",
]

#: ``(line, column, end line, end column)``, 0-based, in characters, the end exclusive.
Range = tuple[int, int, int, int]


@dataclass(frozen=True)
class Place:
    """A range of a file (an absolute path)."""

    path: str
    range: Range


@dataclass(frozen=True)
class Edit:
    """Replace ``range`` by ``text``."""

    range: Range
    text: str


@dataclass(frozen=True)
class Problem:
    """One diagnostic: a checker's or the parser's message at its range."""

    range: Range
    severity: str  # "error" or "warning"
    message: str
    #: the other places the message speaks of: (place, what it is)
    related: tuple[tuple[Place, str], ...] = ()
    #: the did-you-mean of the message: (the range of the wrong word, the suggestion)
    fix: tuple[Range, str] | None = None


@dataclass(frozen=True)
class Item:
    """One completion: ``label`` inserted as ``insert`` (a snippet with ``${1:dx}`` holes when
    ``snippet``); ``kind`` is ``keyword``, ``decorator``, ``action``, ``condition``, ``tree``,
    ``vocabulary``, ``file`` or ``key``."""

    label: str
    kind: str
    detail: str = ""
    documentation: str = ""
    insert: str | None = None
    snippet: bool = False


@dataclass(frozen=True)
class Symbol:
    """A tree of a document: its whole range and the range of its name."""

    name: str
    detail: str
    range: Range
    selection: Range


class RenameError(Exception):
    """A rename that cannot be done (not a tree, not a name, a clash); the message says why."""


#: A name in source, with the ``*`` of ``repeat*``, ``sequence*``, ...
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\*?")
_TREE_LINE = re.compile(r"tree[ \t]+([A-Za-z_][A-Za-z0-9_]*)")
_IMPORT_LINE = re.compile(r'import[ \t]+(?:([A-Za-z_][A-Za-z0-9_]*)|"((?:[^"\\\n]|\\.)*)")')
_DID_YOU_MEAN = re.compile(r"'([^']*)'.*\(did you mean '([^']*)'\?[) ]")

#: What the built-in decorators and the keywords do, for hover and completion.
BUILTIN_DOCS: dict[str, str] = {
    "not": "`not CHILD`: success when the child fails, failure when it succeeds",
    "invert": "`invert CHILD`: another spelling of `not`",
    "force_success": "`force_success CHILD`: success when the child completes",
    "force_failure": "`force_failure CHILD`: failure when the child completes",
    "repeat": "`repeat(n) CHILD`: tick the child until it has succeeded n times; fails when it"
    " fails",
    "retry": "`retry(n) CHILD`: tick the child until it succeeds, at most n times",
    "repeat*": "`repeat*(n) CHILD`: BehaviorTree.CPP's Repeat (-1: forever)",
    "retry*": "`retry*(n) CHILD`: BehaviorTree.CPP's RetryUntilSuccessful (-1: forever)",
}
KEYWORD_DOCS: dict[str, str] = {
    "tree": "`tree NAME:` defines a tree; `main`, else the first, is the root",
    "import": '`import NAME` brings in a vocabulary, `import "file.bt"` the trees of a file',
    "sequence": "`sequence` (→): ticks its children in order while they succeed",
    "sequence*": "`sequence*`: a sequence with memory (resumes at the running child)",
    "fallback": "`fallback` (?): ticks its children in order until one does not fail",
    "fallback*": "`fallback*`: a fallback with memory (resumes at the running child)",
    "selector": "`selector`: another spelling of `fallback`",
    "selector*": "`selector*`: another spelling of `fallback*`",
    "parallel": "`parallel(m)` (⇉): ticks every child; succeeds when m of them succeed",
    "parallel*": "`parallel*(m)`: BehaviorTree.CPP's Parallel",
    "true": "the boolean literal true",
    "false": "the boolean literal false",
}


def _norm(path: str | os.PathLike) -> str:
    return os.path.normpath(os.path.abspath(os.fspath(path)))


class Files:
    """The text of every file the server reads: an open document's editor text, else the file
    on disk (:func:`btc.files.read_text`: regular files only, at most 64 MiB), and its parse,
    kept until the text changes (a new version, or another modification time or size)."""

    def __init__(self) -> None:
        #: normalised absolute path -> (change count, text) of the open documents
        self.open: dict[str, tuple[int, str]] = {}
        self._changes = 0
        #: path as read -> (stamp, the module or the error reading it)
        self._parsed: dict[str, tuple[object, ast.Module | BTError]] = {}

    def set(self, path: str, text: str) -> None:
        self._changes += 1
        self.open[_norm(path)] = (self._changes, text)

    def close(self, path: str) -> None:
        self.open.pop(_norm(path), None)

    def stamp(self, path: str | os.PathLike) -> object:
        """What changes when the text of ``path`` does."""
        key = _norm(path)
        if key in self.open:
            return ("open", self.open[key][0])
        try:
            st = os.stat(path)
        except (OSError, ValueError):
            return None
        return (st.st_mtime_ns, st.st_size, st.st_ino)

    def text(self, path: str | os.PathLike) -> str:
        key = _norm(path)
        if key in self.open:
            return self.open[key][1]
        return read_text(path)

    def read(self, path: str | os.PathLike) -> ast.Module:
        """The module of the file ``path`` (as :func:`btc.parser.parse_file` reads it); raises
        its :class:`btc.BTError`.  Parsed once per stamp."""
        from btc.parser import parse, unquoted

        name = os.fspath(path)
        stamp = self.stamp(path)
        cached = self._parsed.get(name)
        if cached is not None and cached[0] == stamp and stamp is not None:
            result = cached[1]
        else:
            try:
                text = self.text(path)
                result = parse(text, filename=name)
            except BTError as e:
                result = unquoted(e, name)
            self._parsed[name] = (stamp, result)
        if isinstance(result, BTError):
            raise result
        return result


#: A line that starts a tree definition: where a file is cut into pieces parsed on their own.
#: (A string cannot hold a line break, and ``tree`` is a keyword, so inside a definition no line
#: starts so, not even a continuation line of a compact form.)
_TREE_START = re.compile(r"tree[ \t]")


class Pieces:
    """The parse of one document, reused piece by piece across its versions.

    The text is cut before every line that starts with ``tree``: the first piece holds the
    imports and the first tree, each other piece one tree and the comments after it.  Each
    piece is parsed on its own, preceded by as many line breaks as there are lines above it so
    that the parser gives every node its place in the whole file, and kept by its text: a
    change re-parses the pieces whose text changed, and a piece that only moved (lines added
    or removed above it) has its nodes' lines shifted instead.  Whenever a piece does not
    parse, two pieces define the same tree, or the text has a byte-order mark, the whole text
    is parsed as ``btc check`` parses it, so the errors (and the module) are the same."""

    #: more pieces to parse than this: the whole text is parsed at once (each piece parsed on
    #: its own lexes the line breaks above it) and cut into pieces afterwards
    MOST = 8

    def __init__(self) -> None:
        #: piece text -> [(its first line, its module)]
        self._cache: dict[str, list[tuple[int, ast.Module]]] = {}
        #: pieces parsed by the last :meth:`parse` (for tests and benchmarks)
        self.parsed = 0

    def parse(self, text: str, filename: str) -> ast.Module:
        from btc.parser import parse

        lines = text.split("\n")
        starts = [i for i, line in enumerate(lines) if _TREE_START.match(line)]
        if text.startswith("\ufeff") or not starts:
            self._cache.clear()
            return parse(text, filename=filename)
        bounds = [0] + starts[1:] + [len(lines)]
        pieces = ["\n".join(lines[a:b]) for a, b in zip(bounds, bounds[1:], strict=False)]
        missing = sum(1 for piece in pieces if piece not in self._cache)
        if missing > self.MOST:
            return self._whole(text, filename, lines, bounds, pieces)
        cache, self._cache = self._cache, {}
        self.parsed = 0
        imports: list[ast.Import] = []
        trees: list[ast.TreeDef] = []
        comments: list[ast.Comment] = []
        names: set[str] = set()
        for first, piece in zip(bounds, pieces, strict=False):
            module = None
            for i, (line, old) in enumerate(cache.get(piece, ())):
                module = old if line == first else _shifted(old, first - line)
                del cache[piece][i]
                break
            if module is None:
                self.parsed += 1
                try:
                    module = parse("\n" * first + piece, filename=filename)
                except BTError:
                    self._cache.clear()
                    return parse(text, filename=filename)
            self._cache.setdefault(piece, []).append((first, module))
            if any(t.name in names for t in module.trees):
                self._cache.clear()
                return parse(text, filename=filename)  # the parser's "already defined"
            names.update(t.name for t in module.trees)
            imports += module.imports
            trees += module.trees
            comments += module.comments
        return ast.Module(
            imports,
            trees,
            filename=filename,
            comments=comments,
            source=text,
            span=ast.Span(1, 1, len(lines), len(lines[-1]) + 1),
        )

    def _whole(
        self, text: str, filename: str, lines: list[str], bounds: list[int], pieces: list[str]
    ) -> ast.Module:
        """Parse the whole text, and keep it cut into the pieces ``bounds`` delimit."""
        from btc.parser import parse

        self._cache = {}
        self.parsed = len(pieces)
        module = parse(text, filename=filename)  # raises the error btc check gives
        trees: list[list[ast.TreeDef]] = [[] for _ in pieces]
        comments: list[list[ast.Comment]] = [[] for _ in pieces]
        k = 0
        for tree in module.trees:
            line = tree.span.line - 1 if tree.span else 0
            while k + 1 < len(pieces) and bounds[k + 1] <= line:
                k += 1
            trees[k].append(tree)
        k = 0
        for comment in module.comments:
            while k + 1 < len(pieces) and bounds[k + 1] <= comment.line - 1:
                k += 1
            comments[k].append(comment)
        for i, (first, piece) in enumerate(zip(bounds, pieces, strict=False)):
            part = ast.Module(
                module.imports if i == 0 else (), trees[i], filename=filename, comments=comments[i]
            )
            self._cache.setdefault(piece, []).append((first, part))
        return module


#: How each slot of a node class is copied by :func:`_shifted`: 0 as it is, 1 a child node,
#: 2 a tuple of child nodes, 3 the span, 4 the comments.
_PLAN: dict[type, tuple[tuple[str, int], ...]] = {}
_CHILD_SLOTS = {"child": 1, "body": 1, "_children": 2, "imports": 2, "trees": 2}


def _plan(cls: type) -> tuple[tuple[str, int], ...]:
    found = _PLAN.get(cls)
    if found is None:
        names: list[str] = []
        for klass in cls.__mro__:
            for name in getattr(klass, "__slots__", ()):
                if name not in names:
                    names.append(name)
        kinds = {"span": 3, "comments": 4, **_CHILD_SLOTS}
        found = _PLAN[cls] = tuple((name, kinds.get(name, 0)) for name in names)
    return found


def _shifted(module: ast.Module, delta: int) -> ast.Module:
    """``module`` with every node and comment ``delta`` lines further down: copies of the nodes
    (same fields, hash and key) with shifted spans, built bottom-up without recursion.  The
    cyclic garbage collector is paused meanwhile, as the parser pauses it: these small acyclic
    objects made it rescan the heap of a large file again and again (10 times slower)."""
    collecting = gc.isenabled()
    gc.disable()
    try:
        return _shift(module, delta)
    finally:
        if collecting:
            gc.enable()


def _shift(module: ast.Module, delta: int) -> ast.Module:
    done: dict[int, ast.Node] = {}
    get, put, Span, Comment = object.__getattribute__, object.__setattr__, ast.Span, ast.Comment
    todo: list[tuple[ast.Node, bool]] = [(module, False)]
    while todo:
        node, ready = todo.pop()
        if not ready:
            todo.append((node, True))
            todo.extend((c, False) for c in node.children)
            continue
        cls = type(node)
        copy = object.__new__(cls)
        for name, kind in _plan(cls):
            try:
                value = get(node, name)
            except AttributeError:
                continue  # a lazily computed slot (_size) not computed yet
            if kind == 3 and value is not None:
                value = Span(
                    value.line + delta, value.column, value.end_line + delta, value.end_column
                )
            elif kind == 1 and value is not None:
                value = done[id(value)]
            elif kind == 2:
                value = tuple([done[id(v)] for v in value])
            elif kind == 4:
                value = tuple([Comment(c.line + delta, c.column, c.text) for c in value])
            put(copy, name, value)
        done[id(node)] = copy
    return done[id(module)]  # type: ignore[return-value]


def _word_end(line: str, column: int) -> int:
    """The end of the word (or the one character) at ``column`` of ``line``."""
    m = _WORD.match(line, column)
    if m:
        return m.end()
    return min(len(line), column + 1)


def _context(line: str, column: int) -> str:
    """``"code"``, ``"string"`` or ``"comment"`` at ``column`` of ``line``."""
    i, in_string = 0, False
    while i < min(column, len(line)):
        ch = line[i]
        if in_string:
            if ch == "\\":
                i += 1
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch == "#":
            return "comment"
        i += 1
    return "string" if in_string else "code"


class Analysis:
    """One document parsed and checked: its problems, and the names it can use."""

    def __init__(
        self,
        path: str,
        text: str,
        vocabularies: Iterable[Vocabulary],
        files: Files,
        pieces: Pieces | None = None,
    ) -> None:
        from btc.parser import parse

        self.path = path
        self.text = text
        self.vocabularies = list(vocabularies)
        self.files = files
        self.lines = text.split("\n")
        #: a byte-order mark: the parser counts columns of line 1 without it
        self.bom = 1 if text.startswith("\ufeff") else 0
        self.module: ast.Module | None = None
        self.error: BTError | None = None
        self.report: Report | None = None
        #: the stamps of the files read while checking (imports): checked again when one changes
        self.read: dict[str, object] = {}
        #: the stamp of the document's own text when it was analysed (Files.stamp)
        self.stamp: object = None
        try:
            if len(text) > MAX_INPUT_BYTES:
                raise BTError(f"is over the input limit of {MAX_INPUT_BYTES:,} bytes")
            if pieces is not None:
                self.module = pieces.parse(text, path)
            elif path not in files.open:
                self.module = files.read(path)  # parsed once per modification
            else:
                self.module = parse(text, filename=path)
        except BTError as e:
            self.error = e
            return
        self.report = check(self.module, self.vocabularies, read=self._read)

    def _read(self, path: Path) -> ast.Module:
        self.read[os.fspath(path)] = self.files.stamp(path)
        return self.files.read(path)

    def current(self) -> bool:
        """Whether every imported file read is as it was."""
        return all(self.files.stamp(p) == s for p, s in self.read.items())

    # -- positions -----------------------------------------------------------------------------

    def line(self, number: int) -> str:
        return self.lines[number] if 0 <= number < len(self.lines) else ""

    def _range(
        self, line: int | None, column: int | None, end_column: int | None, lines=None
    ) -> Range:
        """The range of a btc position (1-based line and column, exclusive end column)."""
        lines = self.lines if lines is None else lines
        if line is None or not 1 <= line <= len(lines):
            first = lines[0] if lines else ""
            return (0, 0, 0, len(first))
        text = lines[line - 1]
        shift = self.bom if (line == 1 and lines is self.lines) else 0
        col = max(0, (column or 1) - 1) + shift
        col = min(col, len(text))
        end = end_column - 1 + shift if end_column is not None else _word_end(text, col)
        return (line - 1, col, line - 1, max(col, min(end, len(text))))

    def _lines_of(self, path: str) -> list[str]:
        if _norm(path) == _norm(self.path):
            return self.lines
        try:
            return self.files.text(path).split("\n")
        except BTError:
            return []

    def _place(self, filename: str | None, line, column, end_column) -> Place:
        path = _norm(filename or self.path)
        lines = self._lines_of(filename) if filename else self.lines
        return Place(path, self._range(line, column, end_column, lines))

    # -- diagnostics ---------------------------------------------------------------------------

    @cached_property
    def problems(self) -> list[Problem]:
        """Every message of the parser or the checker, in the checker's order."""
        if self.error is not None:
            return [self._problem(self.error)]
        assert self.report is not None
        return [self._problem(d) for d in self.report.diagnostics]

    def _problem(self, d: BTError) -> Problem:
        related = tuple(
            (self._place(f, line, col, end), what)
            for f, line, col, end, what in getattr(d, "related", ())
        )
        if d.filename is not None and _norm(d.filename) != _norm(self.path):
            # in an imported file: at the import that leads there
            place = self._place(d.filename, d.line, d.column, d.end_column)
            where = os.path.relpath(d.filename, os.path.dirname(self.path) or ".")
            position = f":{d.line}:{d.column}" if d.line is not None else ""
            return Problem(
                self._import_leading_to(d.filename),
                d.severity,
                f"{where}{position}: {d.message}",
                ((place, f"{d.severity} in {where}"),) + related,
            )
        span = self._range(d.line, d.column, d.end_column)
        return Problem(span, d.severity, d.message, related, self._fix(d.message, span))

    def _fix(self, message: str, span: Range) -> tuple[Range, str] | None:
        """The did-you-mean of ``message``: the wrong word and the suggestion.  The wrong word
        is the first word quoted in the message, or the word at the diagnostic, that is like
        the suggestion (``expected 'tree' or 'import' ... (did you mean 'tree'?)`` at ``tre``),
        found in the code of the diagnostic's line, else of the lines above it (a decorator's
        name before the child the parser stopped at)."""
        m = _DID_YOU_MEAN.search(message)
        if m is None:
            return None
        right = m.group(2)
        words = re.findall(r"'([^']*)'", message[: m.start(2) - len("(did you mean '")])
        at = _WORD.match(self.line(span[0]), span[1])
        if at is not None:
            words.append(at.group())
        for wrong in words:
            if not wrong or wrong == right:
                continue
            if difflib.SequenceMatcher(None, wrong, right).ratio() < 0.5:
                continue
            found = self._find_word(wrong, span[0], span[1])
            if found is not None:
                return found, right
        return None

    def _find_word(self, word: str, line: int, column: int) -> Range | None:
        pattern = re.compile(r"(?<![A-Za-z0-9_])" + re.escape(word) + r"(?![A-Za-z0-9_*])")
        for number in range(line, max(-1, line - 50), -1):
            text = self.line(number)
            candidates = list(pattern.finditer(text))
            if number == line:  # the nearest after the column first
                candidates.sort(key=lambda f: (f.start() < column, abs(f.start() - column)))
            for found in candidates:
                if _context(text, found.start()) == "code":
                    return (number, found.start(), number, found.end())
        return None

    def _import_leading_to(self, filename: str) -> Range:
        """The range of the file import of this document through which ``filename`` was read
        (the first file import, when none is found)."""
        target = _norm(filename)
        module = self.module
        if module is None:
            return (0, 0, 0, 0)
        imports = [i for i in module.imports if i.is_file]
        if not imports:
            return self._range(1, 1, None)
        by_path: dict[str, ast.Module] = {}
        scope = self.report.scope if self.report else None
        for m in scope.modules if scope is not None else ():
            if m.filename:
                by_path[_norm(m.filename)] = m
        base = os.path.dirname(self.path)
        for imp in imports:
            start = _norm(os.path.join(base, imp.target))
            todo, seen = [start], {start}
            while todo:
                here = todo.pop()
                if here == target or os.path.realpath(here) == os.path.realpath(target):
                    return self._import_range(imp)
                m = by_path.get(here)
                if m is None:
                    continue
                for sub in m.imports:
                    if sub.is_file:
                        nxt = _norm(os.path.join(os.path.dirname(here), sub.target))
                        if nxt not in seen:
                            seen.add(nxt)
                            todo.append(nxt)
        return self._import_range(imports[0])

    def _import_range(self, imp: ast.Import) -> Range:
        span = imp.span
        if span is None:
            return (0, 0, 0, 0)
        return self._range(
            span.line, span.column, span.end_column if span.end_line == span.line else None
        )

    # -- names ---------------------------------------------------------------------------------

    @cached_property
    def scope(self) -> Scope:
        """The names in scope: the checker's, or (for text that does not parse) those of its
        ``import`` lines, read as a file of imports alone."""
        if self.report is not None and self.report.scope is not None:
            return self.report.scope
        imports = []
        for number, text in enumerate(self.lines):
            m = _IMPORT_LINE.match(text)
            if m is None:
                continue
            span = ast.Span(number + 1, 1, number + 1, len(text) + 1)
            if m.group(1) is not None:
                imports.append(ast.Import(m.group(1), span=span))
            else:
                imports.append(ast.Import(m.group(2), True, span=span))
        module = ast.Module(imports, (), filename=self.path, source=self.text)
        return Scope(module, self.vocabularies, None, self._read).load()

    @cached_property
    def local_trees(self) -> dict[str, Range]:
        """The trees this document defines (found line by line, so also in text that does not
        parse): name -> the range of the name at its first definition."""
        found: dict[str, Range] = {}
        if self.module is not None:
            for tree in self.module.trees:
                if tree.name not in found and tree.span is not None:
                    found[tree.name] = self._tree_name_range(tree)
            return found
        for number, text in enumerate(self.lines):
            m = _TREE_LINE.match(text)
            if m and m.group(1) not in found:
                found[m.group(1)] = (number, m.start(1), number, m.end(1))
        return found

    def _tree_name_range(self, tree: ast.TreeDef, lines: list[str] | None = None) -> Range:
        lines = self.lines if lines is None else lines
        span = tree.span
        assert span is not None
        number = span.line - 1
        text = lines[number] if 0 <= number < len(lines) else ""
        col = span.column - 1 + (self.bom if number == 0 and lines is self.lines else 0)
        m = _TREE_LINE.match(text, col)
        if m is None:
            return (number, col, number, col)
        return (number, m.start(1), number, m.end(1))

    def word_at(self, line: int, column: int) -> tuple[str, Range, str] | None:
        """The word at (or just before) the position: ``(word, its range, context)``, the
        context ``"code"``, ``"key"`` (inside ``{...}``), ``"string"`` or ``"comment"``."""
        text = self.line(line)
        for m in _WORD.finditer(text):
            if m.start() <= column <= m.end():
                context = _context(text, m.start())
                if context == "code" and m.start() > 0 and text[m.start() - 1] == "{":
                    context = "key"
                return m.group(), (line, m.start(), line, m.end()), context
            if m.start() > column:
                break
        return None

    def import_at(self, line: int, column: int) -> tuple[str, bool, Range] | None:
        """The target of the ``import`` under the position: (target, is a file, its range)."""
        text = self.line(line)
        m = _IMPORT_LINE.match(text)
        if m is None:
            return None
        group = 1 if m.group(1) is not None else 2
        start, end = m.start(group), m.end(group)
        if group == 2:
            start, end = start - 1, end + 1  # the quotes
        if not start <= column <= end:
            return None
        return m.group(group), group == 2, (line, start, line, end)

    def tree_definition(self, name: str) -> Place | None:
        """Where the tree ``name`` in scope of this document is defined."""
        if name in self.local_trees:
            return Place(_norm(self.path), self.local_trees[name])
        scope = self.scope
        tree = scope.trees.get(name)
        if tree is None or tree.span is None:
            return None
        module = scope.tree_module[name]
        if module is self.module or not module.filename:
            return Place(_norm(self.path), self._tree_name_range(tree))
        lines = self._lines_of(module.filename)
        return Place(_norm(module.filename), self._tree_name_range(tree, lines))

    def entry(self, name: str) -> Entry | None:
        return self.scope.entries.get(name)

    # -- the editor's questions ---------------------------------------------------------------

    def definition(self, line: int, column: int) -> list[Place]:
        imp = self.import_at(line, column)
        if imp is not None:
            target, is_file, _ = imp
            if is_file:
                path = Path(os.path.dirname(self.path)) / target
                return [Place(_norm(path), (0, 0, 0, 0))] if path.is_file() else []
            vocab = self._vocabulary(target)
            where = _module_place(vocab) if vocab is not None else None
            return [where] if where else []
        found = self.word_at(line, column)
        if found is None or found[2] != "code":
            return []
        word = found[0]
        place = self.tree_definition(word)
        if place is not None:
            return [place]
        entry = self.entry(word)
        if entry is not None:
            where = _source_place(entry.function)
            return [where] if where else []
        return []

    def _vocabulary(self, name: str) -> Vocabulary | None:
        for v in self.scope.vocabs:
            if v.name == name:
                return v
        try:
            return resolve(name)
        except Exception:
            return None

    def hover(self, line: int, column: int) -> tuple[str, Range] | None:
        """Markdown for the word under the position, and its range."""
        imp = self.import_at(line, column)
        if imp is not None:
            target, is_file, span = imp
            if is_file:
                return self._hover_file(target), span
            vocab = self._vocabulary(target)
            if vocab is None:
                return f"unknown vocabulary `{target}`", span
            kinds = ", ".join(
                f"{len(vocab.names(k))} {k}s" for k in ("action", "condition", "decorator")
            )
            return f"vocabulary **{vocab.name}** ({kinds})\n\n{vocab.doc or ''}".rstrip(), span
        found = self.word_at(line, column)
        if found is None:
            return None
        word, span, context = found
        if context == "key":
            users = sorted(self._key_users(word))
            text = f"blackboard key `{{{word}}}`"
            typed = getattr(self.scope, "keys", {}).get(word)  # the checker's: (type, leaf, module)
            if typed is not None:
                text += f" ({typed[0].__name__})"
            if users:
                text += " used by " + ", ".join(f"`{u}`" for u in users)
            return text, span
        if context != "code":
            return None
        text = self.describe(word)
        return (text, span) if text else None

    def describe(self, word: str) -> str | None:
        """Markdown for a name: a tree's definition, a leaf's signature and docstring."""
        place = self.tree_definition(word)
        if place is not None:
            return self._hover_tree(word, place)
        entry = self.entry(word)
        if entry is not None:
            text = (
                f"```\n{entry.kind} {entry.signature()}\n```\nfrom vocabulary `{entry.vocabulary}`"
            )
            doc = inspect.cleandoc(entry.doc) if entry.doc else ""
            return text + ("\n\n" + doc if doc else "")
        if word in BUILTIN_DOCS:
            return "built-in decorator " + BUILTIN_DOCS[word]
        if word in KEYWORD_DOCS:
            return KEYWORD_DOCS[word]
        return None

    def _hover_tree(self, name: str, place: Place) -> str:
        lines = self._lines_of(place.path)
        number = place.range[0]
        head = lines[number].strip() if 0 <= number < len(lines) else f"tree {name}"
        # the comment lines just above the definition are its documentation
        doc: list[str] = []
        k = number - 1
        while k >= 0 and lines[k].lstrip().startswith("#"):
            doc.insert(0, lines[k].lstrip()[1:].strip())
            k -= 1
        where = os.path.relpath(place.path, os.path.dirname(_norm(self.path)) or ".")
        text = f"```bt\n{head[:200]}\n```\ndefined in `{where}`, line {number + 1}"
        return text + ("\n\n" + "\n".join(doc) if doc else "")

    def _hover_file(self, target: str) -> str:
        path = Path(os.path.dirname(self.path)) / target
        reason = quote_refusal(path, within=os.path.dirname(self.path) or ".", kinds=(".bt",))
        if reason is not None:  # the rule of btc check's messages (docs/cli.md)
            return f"`{target}`: its trees are not shown: {reason}"
        try:
            module = self.files.read(path)
        except BTError as e:
            return f"`{target}`: {e.message}"
        names = ", ".join(f"`{t.name}`" for t in module.trees[:30])
        more = f" and {len(module.trees) - 30} more" if len(module.trees) > 30 else ""
        return f"`{target}`: trees {names}{more}"

    def _key_users(self, key: str) -> set[str]:
        users: set[str] = set()
        if self.module is None:
            return users
        for tree in self.module.trees:
            for node in ast.walk(tree.body):
                args = getattr(node, "args", ())
                if any(isinstance(a, ast.Ref) and a.key == key for a in args):
                    users.add(node.name)
        return users

    def keys(self) -> list[str]:
        """The blackboard keys ``{key}`` the document uses."""
        found: set[str] = set()
        if self.module is not None:
            for tree in self.module.trees:
                for node in ast.walk(tree.body):
                    for a in getattr(node, "args", ()):
                        if isinstance(a, ast.Ref):
                            found.add(a.key)
        else:
            found.update(re.findall(r"\{([A-Za-z_][A-Za-z0-9_]*)\}", self.text))
        return sorted(found)

    def completion(self, line: int, column: int, snippets: bool = True) -> list[Item]:
        """What may be typed at the position: vocabularies after ``import``, files after
        ``import "``, keys after ``{``, else keywords, decorators, leaves and trees."""
        text = self.line(line)[:column]
        if re.match(r'\s*import\s+"[^"]*$', text):
            return self._file_items(text[text.index('"') + 1 :])
        if re.match(r"\s*import\s+[A-Za-z0-9_]*$", text):
            names = set(available()) | {v.name for v in self.vocabularies}
            return [Item(n, "vocabulary", "vocabulary") for n in sorted(names)]
        context = _context(text, len(text))
        if context != "code":
            return []
        if re.search(r"\{[A-Za-z0-9_]*$", text):
            return [Item(k, "key", "blackboard key") for k in self.keys()]
        items: list[Item] = []
        at_top = not text[:1].isspace()
        keywords = ["tree", "import"] if at_top else []
        keywords += ["sequence", "fallback", "parallel", "sequence*", "fallback*", "parallel*"]
        keywords += ["true", "false"] if "(" in text else []
        items += [Item(k, "keyword", KEYWORD_DOCS.get(k, "")) for k in keywords]
        items += [Item(d, "decorator", BUILTIN_DOCS[d], "built-in decorator") for d in BUILTIN_DOCS]
        scope = self.scope
        for name, entry in sorted(scope.entries.items()):
            insert, is_snippet = name, False
            if entry.params and snippets:
                holes = ", ".join(
                    f"${{{i}:{p.name}}}" for i, p in enumerate(entry.params, 1) if p.required
                )
                if holes:
                    insert, is_snippet = f"{name}({holes})", True
            doc = inspect.cleandoc(entry.doc) if entry.doc else ""
            items.append(
                Item(
                    name,
                    entry.kind,
                    f"{entry.kind} {entry.signature()} ({entry.vocabulary})",
                    doc,
                    insert,
                    is_snippet,
                )
            )
        trees = dict.fromkeys(list(self.local_trees) + list(scope.trees))
        for name in trees:
            tree = scope.trees.get(name)
            if tree is not None and tree.params:
                holes = ", ".join(f"${{{i}:{p}}}" for i, p in enumerate(tree.params, 1))
                items.append(
                    Item(
                        name,
                        "tree",
                        f"tree {name}({', '.join(tree.params)})",
                        insert=f"{name}({holes})" if snippets else name,
                        snippet=snippets,
                    )
                )
            else:
                items.append(Item(name, "tree", f"tree {name}"))
        return items

    def _file_items(self, typed: str) -> list[Item]:
        base = Path(os.path.dirname(self.path) or ".")
        folder, _, _ = typed.rpartition("/")
        where = base / folder if folder else base
        items = []
        try:
            names = sorted(os.listdir(where))[:1000]
        except OSError:
            return []
        for name in names:
            if name.startswith("."):
                continue
            full = where / name
            if full.is_dir():
                items.append(Item(name + "/", "file", "folder"))
            elif name.endswith(".bt") and _norm(full) != _norm(self.path):
                items.append(Item(name, "file", ".bt file"))
        return items

    def symbols(self) -> list[Symbol]:
        """The trees of the document, in order."""
        out = []
        if self.module is not None:
            for tree in self.module.trees:
                if tree.span is None:
                    continue
                s = tree.span
                last = self.line(s.end_line - 1)
                whole = (s.line - 1, 0, s.end_line - 1, min(len(last), max(0, s.end_column - 1)))
                params = f"({', '.join(tree.params)})" if tree.params else ""
                out.append(Symbol(tree.name, params, whole, self._tree_name_range(tree)))
            return out
        starts = []
        for number, text in enumerate(self.lines):
            m = _TREE_LINE.match(text)
            if m:
                starts.append((number, m))
        for i, (number, m) in enumerate(starts):
            end = starts[i + 1][0] - 1 if i + 1 < len(starts) else len(self.lines) - 1
            while end > number and not self.line(end).strip():
                end -= 1
            out.append(
                Symbol(
                    m.group(1),
                    "",
                    (number, 0, end, len(self.line(end))),
                    (number, m.start(1), number, m.end(1)),
                )
            )
        return out

    def formatting(self) -> list[Edit] | None:
        """The edit that makes the document ``btc fmt``'s formatting (none when it is
        already); None when the text does not parse."""
        from btc.formatter import format as format_node

        if self.module is None:
            return None
        formatted = format_node(self.module)
        text = self.text[self.bom :]
        if formatted == text:
            return []
        last = len(self.lines) - 1
        return [Edit((0, 0, last, len(self.lines[last])), formatted)]

    def fixes(self, span: Range) -> list[tuple[str, Edit, Problem]]:
        """The did-you-mean fixes of the problems that overlap ``span``: (title, edit, problem)."""
        out = []
        for problem in self.problems:
            if problem.fix is None or not _overlap(problem.range, span):
                continue
            where, right = problem.fix
            wrong = self.line(where[0])[where[1] : where[3]]
            out.append((f"Replace '{wrong}' with '{right}'", Edit(where, right), problem))
        return out

    def occurrences(self, name: str) -> list[Range]:
        """The ranges of the leaves named ``name`` in this document (tree references)."""
        if self.module is None:
            return []
        found = []
        for tree in self.module.trees:
            for node in ast.walk(tree.body):
                if isinstance(node, ast.Leaf) and node.name == name and node.span is not None:
                    s = node.span
                    number = s.line - 1
                    col = s.column - 1 + (self.bom if number == 0 else 0)
                    found.append((number, col, number, col + len(name)))
        found.sort()
        return found


def _overlap(a: Range, b: Range) -> bool:
    return (a[0], a[1]) <= (b[2], b[3]) and (b[0], b[1]) <= (a[2], a[3])


def _source_place(obj: object) -> Place | None:
    """Where a Python function (a vocabulary leaf) is defined."""
    try:
        target = inspect.unwrap(obj)  # type: ignore[arg-type]
        path = inspect.getsourcefile(target)  # type: ignore[arg-type]
        _, number = inspect.getsourcelines(target)  # type: ignore[arg-type]
    except (TypeError, OSError, ValueError):
        return None
    if not path:
        return None
    return Place(_norm(path), (max(0, number - 1), 0, max(0, number - 1), 0))


def _module_place(vocab: Vocabulary) -> Place | None:
    """The Python file of a vocabulary: where its first entry is defined."""
    for entry in vocab:
        place = _source_place(entry.function)
        if place is not None:
            return Place(place.path, (0, 0, 0, 0))
    return None


@dataclass
class Project:
    """The open documents and the folders of the editor's workspace.

    ``vocabularies`` are in scope of every document (``btc lsp --vocab``, the editor's
    ``vocab`` setting); :meth:`vocabularies_for` is the one place that decides them per file,
    where project settings (``[tool.btc]``) can be added later by calling their
    ``find_settings(path)``."""

    vocabularies: list[Vocabulary] = field(default_factory=list)
    roots: list[str] = field(default_factory=list)
    #: project settings: path -> vocabularies of its settings, or None (not yet in btc)
    find_vocabularies: Callable[[str], list[Vocabulary]] | None = None
    #: most .bt files of the workspace folders read for references and renames
    max_workspace_files: int = 2_000
    files: Files = field(default_factory=Files)
    _analyses: dict[str, Analysis] = field(default_factory=dict)
    #: the parse of each open document, piece by piece (:class:`Pieces`)
    _pieces: dict[str, Pieces] = field(default_factory=dict)

    def vocabularies_for(self, path: str) -> list[Vocabulary]:
        found = list(self.vocabularies)
        if self.find_vocabularies is not None:
            found += [v for v in self.find_vocabularies(path) if v not in found]
        return found

    def open(self, path: str, text: str) -> None:
        self.files.set(path, text)

    def close(self, path: str) -> None:
        self.files.close(path)
        self._analyses.pop(_norm(path), None)
        self._pieces.pop(_norm(path), None)

    def is_open(self, path: str) -> bool:
        return _norm(path) in self.files.open

    def analysis(self, path: str) -> Analysis:
        """The document ``path`` parsed and checked (again only when it, or a file it read,
        changed since)."""
        key = _norm(path)
        stamp = self.files.stamp(key)
        cached = self._analyses.get(key)
        if cached is not None and cached.stamp == stamp and stamp is not None and cached.current():
            return cached
        is_open = key in self.files.open
        pieces = self._pieces.setdefault(key, Pieces()) if is_open else None
        text = self.files.text(key)
        result = Analysis(key, text, self.vocabularies_for(key), self.files, pieces)
        result.stamp = stamp
        self._analyses[key] = result  # files on disk too: references read them again
        return result

    def dependents(self, path: str) -> list[str]:
        """The other open documents that read ``path`` when they were checked."""
        key = _norm(path)
        out = []
        for other, analysis in self._analyses.items():
            if other not in self.files.open:
                continue
            if other != key and any(_norm(p) == key for p in analysis.read):
                out.append(other)
        return out

    # -- across files --------------------------------------------------------------------------

    def workspace_files(self) -> Iterator[str]:
        """The open documents, then the ``*.bt`` files of the workspace folders (hidden folders
        skipped; at most :attr:`max_workspace_files`)."""
        seen: set[str] = set()
        for path in list(self.files.open):
            seen.add(path)
            yield path
        count = 0
        for root in self.roots:
            for folder, subfolders, names in os.walk(root):
                subfolders[:] = sorted(d for d in subfolders if not d.startswith("."))
                for name in sorted(names):
                    if not name.endswith(".bt"):
                        continue
                    path = _norm(os.path.join(folder, name))
                    if path in seen:
                        continue
                    seen.add(path)
                    count += 1
                    if count > self.max_workspace_files:
                        return
                    yield path

    def _target(self, path: str, line: int, column: int) -> tuple[str, Place] | None:
        """The tree named at the position, and where it is defined."""
        analysis = self.analysis(path)
        found = analysis.word_at(line, column)
        if found is None or found[2] != "code":
            return None
        place = analysis.tree_definition(found[0])
        return (found[0], place) if place is not None else None

    def references(
        self, path: str, line: int, column: int, declaration: bool = True
    ) -> list[Place]:
        """Every reference to the tree at the position, in every file whose scope has that
        same tree (the open documents, the workspace folders' files and their imports); on a
        file import, every import of that same file."""
        imp = self.analysis(path).import_at(line, column)
        if imp is not None and imp[1]:
            return self._imports_of(os.path.join(os.path.dirname(_norm(path)), imp[0]))
        target = self._target(path, line, column)
        if target is None:
            return []
        name, definition = target
        out = [definition] if declaration else []
        for other in self._users(name, definition):
            out += [Place(other.path, r) for r in other.occurrences(name)]
        return out

    def _imports_of(self, target: str) -> list[Place]:
        """The ``import "..."`` statements of the workspace's files that name the file
        ``target`` (its real path)."""
        real = os.path.realpath(target)
        out = []
        for other in self.workspace_files():
            try:
                analysis = self.analysis(other)
            except BTError:
                continue
            if analysis.module is None:
                continue
            base = os.path.dirname(analysis.path)
            for imp in analysis.module.imports:
                if imp.is_file and os.path.realpath(os.path.join(base, imp.target)) == real:
                    number = imp.span.line - 1 if imp.span else 0
                    m = _IMPORT_LINE.match(analysis.line(number))
                    if m is not None and m.group(2) is not None:  # the quoted file name
                        span = (number, m.start(2) - 1, number, m.end(2) + 1)
                    else:
                        span = analysis._import_range(imp)
                    out.append(Place(analysis.path, span))
        return out

    def _users(self, name: str, definition: Place) -> Iterator[Analysis]:
        for other in self.workspace_files():
            try:
                analysis = self.analysis(other)
            except BTError:
                continue
            if analysis.module is None:
                continue
            if analysis.tree_definition(name) == definition:
                yield analysis

    def rename(self, path: str, line: int, column: int, new: str) -> dict[str, list[Edit]]:
        """The edits, per file, that rename the tree at the position and every reference to
        it; raises :class:`RenameError`."""
        target = self._target(path, line, column)
        if target is None:
            raise RenameError("only a tree can be renamed: put the cursor on a tree's name")
        name, definition = target
        if not is_name(new):
            raise RenameError(f"'{new}' is not a name (a letter or _, then letters, digits, _)")
        if new == name:
            return {}
        edits: dict[str, list[Edit]] = {definition.path: [Edit(definition.range, new)]}
        for other in self._users(name, definition):
            if new in other.scope.trees or new in other.local_trees:
                raise RenameError(f"a tree named '{new}' is in scope of {other.path} already")
            if new in other.scope.entries:
                entry = other.scope.entries[new]
                raise RenameError(
                    f"'{new}' is the {entry.kind} '{new}' of vocabulary '{entry.vocabulary}'"
                )
            for r in other.occurrences(name):
                edits.setdefault(other.path, []).append(Edit(r, new))
        for path_edits in edits.values():
            path_edits.sort(key=lambda e: e.range)
        return edits

    def prepare_rename(self, path: str, line: int, column: int) -> Range | None:
        target = self._target(path, line, column)
        if target is None:
            return None
        found = self.analysis(path).word_at(line, column)
        return found[1] if found else None
