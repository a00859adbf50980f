"""The Language Server Protocol side of ``btc lsp``, on pygls (``pip install 'btc[lsp]'``).

Each request becomes a call of :class:`btc.lsp.analysis.Project`; this module converts
positions between the analysis's character columns and the encoding the editor negotiated
(UTF-16 by default, as the protocol says; UTF-8 and UTF-32 when the editor offers them), and the
analysis's tuples into lsprotocol types.

Diagnostics are pushed (``textDocument/publishDiagnostics``) after each open, change and save.
Changes are coalesced: a change schedules the check of its document after ``debounce`` seconds
(0 by default: after the messages already received are handled), and a newer change of the
same document cancels the check not yet started, so a burst of keystrokes costs one check.  A
check of a document also checks again the open documents that import it.

Options come from the command line (``btc lsp --vocab MODULE:ATTR``) and from the editor's
``initializationOptions``: ``{"vocab": ["MODULE:ATTR", ...], "debounce": SECONDS}``.
"""

from __future__ import annotations

import asyncio
import logging
import os
import sys
from collections.abc import Callable, Sequence
from typing import Any

from lsprotocol import types as lsp
from pygls.exceptions import JsonRpcException, JsonRpcInvalidParams
from pygls.lsp.server import LanguageServer
from pygls.uris import from_fs_path, to_fs_path

import btc
from btc.errors import BTError
from btc.lsp.analysis import Analysis, Item, Place, Problem, Project, Range, RenameError
from btc.vocabulary import Vocabulary, load_spec

__all__ = ["BTServer", "serve"]

log = logging.getLogger("btc.lsp")

_SEVERITY = {"error": lsp.DiagnosticSeverity.Error, "warning": lsp.DiagnosticSeverity.Warning}
_KIND = {
    "keyword": lsp.CompletionItemKind.Keyword,
    "decorator": lsp.CompletionItemKind.Operator,
    "action": lsp.CompletionItemKind.Function,
    "condition": lsp.CompletionItemKind.Property,
    "tree": lsp.CompletionItemKind.Module,
    "vocabulary": lsp.CompletionItemKind.Module,
    "file": lsp.CompletionItemKind.File,
    "key": lsp.CompletionItemKind.Variable,
}


# ---------------------------------------------------------------------------------------------
# columns: characters (the analysis) <-> the editor's code units


def _units(text: str, encoding: str) -> int:
    """The length of ``text`` in the editor's code units."""
    if text.isascii() or encoding == "utf-32":
        return len(text)
    if encoding == "utf-8":
        return len(text.encode("utf-8", "surrogatepass"))
    return len(text.encode("utf-16-le", "surrogatepass")) // 2


def _column(line: str, units: int, encoding: str) -> int:
    """The character column of ``units`` code units into ``line``."""
    if line.isascii() or encoding == "utf-32":
        return min(units, len(line))
    count = 0
    for i, ch in enumerate(line):
        if count >= units:
            return i
        count += _units(ch, encoding)
    return len(line)


class BTServer(LanguageServer):
    """``btc lsp``: a :class:`pygls.lsp.server.LanguageServer` around a
    :class:`~btc.lsp.analysis.Project`."""

    def __init__(self, vocabularies: Sequence[Vocabulary] = ()) -> None:
        super().__init__(
            "btc", btc.__version__, text_document_sync_kind=lsp.TextDocumentSyncKind.Incremental
        )
        self.project = Project(list(vocabularies))
        self.given = list(vocabularies)
        self.debounce = 0.0
        self.snippets = False
        self._pending: dict[str, asyncio.Handle | asyncio.Task] = {}
        #: uri -> the version of the text last checked and published
        self.versions: dict[str, int | None] = {}
        #: normalised path -> the URI the editor opened it under
        self.uris: dict[str, str] = {}
        #: the editor asked to shut down before it said exit (the exit code: 0, else 1)
        self.shut_down = False

    # -- positions -----------------------------------------------------------------------------

    @property
    def encoding(self) -> str:
        value = getattr(self.workspace, "position_encoding", None) or "utf-16"
        return str(getattr(value, "value", value))

    def _lines(self, analysis: Analysis, path: str) -> list[str]:
        return analysis._lines_of(path)

    def to_range(self, lines: list[str], r: Range) -> lsp.Range:
        enc = self.encoding

        def position(line: int, column: int) -> lsp.Position:
            text = lines[line] if 0 <= line < len(lines) else ""
            return lsp.Position(line, _units(text[:column], enc))

        return lsp.Range(position(r[0], r[1]), position(r[2], r[3]))

    def from_position(self, analysis: Analysis, position: lsp.Position) -> tuple[int, int]:
        line = position.line
        return line, _column(analysis.line(line), position.character, self.encoding)

    def location(self, analysis: Analysis, place: Place) -> lsp.Location:
        lines = self._lines(analysis, place.path)
        return lsp.Location(self.uri_of(place.path), self.to_range(lines, place.range))

    def uri_of(self, path: str) -> str:
        """The URI the editor opened ``path`` under (else the file's URI)."""
        return self.uris.get(os.path.normpath(path)) or from_fs_path(path) or path

    # -- documents -----------------------------------------------------------------------------

    def path_of(self, uri: str) -> str:
        path = to_fs_path(uri)
        if not path or not uri.startswith("file:"):
            # an unsaved buffer: its imports are read from the first workspace folder
            root = self.project.roots[0] if self.project.roots else os.getcwd()
            name = "".join(c if c.isalnum() else "_" for c in uri.rpartition("/")[2])
            path = os.path.join(root, f"{name or 'untitled'}.bt")
        return path

    def analysis(self, uri: str) -> Analysis:
        return self.project.analysis(self.path_of(uri))

    def diagnostic(self, analysis: Analysis, problem: Problem) -> lsp.Diagnostic:
        related = [
            lsp.DiagnosticRelatedInformation(self.location(analysis, place), what)
            for place, what in problem.related
        ]
        return lsp.Diagnostic(
            range=self.to_range(analysis.lines, problem.range),
            message=problem.message,
            severity=_SEVERITY.get(problem.severity, lsp.DiagnosticSeverity.Error),
            source="btc",
            related_information=related or None,
        )

    def schedule(self, uri: str) -> None:
        """Check ``uri`` and publish its diagnostics soon (see the module's docstring)."""
        old = self._pending.pop(uri, None)
        if old is not None:
            old.cancel()
        try:
            loop = asyncio.get_running_loop()
        except RuntimeError:
            self.publish(uri)
            return
        self._pending[uri] = loop.call_later(self.debounce, self._run_pending, uri)

    def _run_pending(self, uri: str) -> None:
        self._pending.pop(uri, None)
        self.publish(uri)

    def publish(self, uri: str, dependents: bool = True) -> None:
        try:
            path = self.path_of(uri)
            if not self.project.is_open(path):
                return
            analysis = self.project.analysis(path)
            diagnostics = [self.diagnostic(analysis, p) for p in analysis.problems]
            version = self.versions.get(uri)
            self.text_document_publish_diagnostics(
                lsp.PublishDiagnosticsParams(uri=uri, diagnostics=diagnostics, version=version)
            )
            if dependents:
                for other in self.project.dependents(path):
                    self.publish(self.uri_of(other), dependents=False)
        except Exception as e:  # a bug of btc: say so, and keep serving
            log.exception("btc lsp: internal error checking %s", uri)
            self.window_log_message(
                lsp.LogMessageParams(
                    lsp.MessageType.Error,
                    f"btc lsp: internal error checking {uri}: {type(e).__name__}: {e}",
                )
            )

    def sync(self, uri: str, version: int | None) -> None:
        """Take the document's text from the workspace into the project."""
        document = self.workspace.get_text_document(uri)
        self.versions[uri] = version
        path = self.path_of(uri)
        self.uris[os.path.normpath(os.path.abspath(path))] = uri
        self.project.open(path, document.source)


def _options(server: BTServer, params: lsp.InitializeParams) -> None:
    """The editor's settings (initializationOptions) and workspace folders."""
    roots = [to_fs_path(f.uri) for f in params.workspace_folders or ()]
    if not roots and params.root_uri:
        roots = [to_fs_path(params.root_uri)]
    if not roots and params.root_path:
        roots = [params.root_path]
    server.project.roots = [r for r in roots if r]
    options: Any = params.initialization_options or {}
    if not isinstance(options, dict):
        options = {}
    vocabularies = list(server.given)
    for spec in options.get("vocab") or ():
        if not isinstance(spec, str):
            continue
        module, colon, attr = spec.partition(":")
        if module.endswith(".py") and not os.path.isabs(module) and server.project.roots:
            spec = os.path.join(server.project.roots[0], module) + colon + attr
        try:
            vocabularies += [v for v in load_spec(spec) if v not in vocabularies]
        except BTError as e:
            server.window_show_message(lsp.ShowMessageParams(lsp.MessageType.Error, e.message))
    server.project.vocabularies = vocabularies
    debounce = options.get("debounce")
    if isinstance(debounce, int | float) and not isinstance(debounce, bool) and debounce >= 0:
        server.debounce = min(float(debounce), 10.0)
    caps = params.capabilities.text_document
    completion = caps.completion if caps else None
    item = completion.completion_item if completion else None
    server.snippets = bool(item and item.snippet_support)


def _item(item: Item) -> lsp.CompletionItem:
    return lsp.CompletionItem(
        label=item.label,
        kind=_KIND.get(item.kind),
        detail=item.detail or None,
        documentation=(
            lsp.MarkupContent(lsp.MarkupKind.Markdown, item.documentation)
            if item.documentation
            else None
        ),
        insert_text=item.insert,
        insert_text_format=lsp.InsertTextFormat.Snippet if item.snippet else None,
    )


def build(vocabularies: Sequence[Vocabulary] = ()) -> BTServer:
    """The server, every feature registered."""
    server = BTServer(vocabularies)

    @server.feature(lsp.INITIALIZE)
    def initialize(ls: BTServer, params: lsp.InitializeParams) -> None:
        _options(ls, params)

    @server.feature(lsp.SHUTDOWN)
    def shutdown(ls: BTServer, params: None = None) -> None:
        ls.shut_down = True

    @server.feature(lsp.TEXT_DOCUMENT_DID_OPEN)
    def did_open(ls: BTServer, params: lsp.DidOpenTextDocumentParams) -> None:
        ls.sync(params.text_document.uri, params.text_document.version)
        ls.schedule(params.text_document.uri)

    @server.feature(lsp.TEXT_DOCUMENT_DID_CHANGE)
    def did_change(ls: BTServer, params: lsp.DidChangeTextDocumentParams) -> None:
        ls.sync(params.text_document.uri, params.text_document.version)
        ls.schedule(params.text_document.uri)

    @server.feature(lsp.TEXT_DOCUMENT_DID_SAVE)
    def did_save(ls: BTServer, params: lsp.DidSaveTextDocumentParams) -> None:
        ls.schedule(params.text_document.uri)

    @server.feature(lsp.WORKSPACE_DID_CHANGE_WATCHED_FILES)
    def watched(ls: BTServer, params: lsp.DidChangeWatchedFilesParams) -> None:
        # a file changed on disk (a checkout, another program): the open documents that read
        # it are checked again (the others' analyses are current already)
        for uri in list(ls.versions):
            ls.schedule(uri)

    @server.feature(lsp.TEXT_DOCUMENT_DID_CLOSE)
    def did_close(ls: BTServer, params: lsp.DidCloseTextDocumentParams) -> None:
        uri = params.text_document.uri
        pending = ls._pending.pop(uri, None)
        if pending is not None:
            pending.cancel()
        path = ls.path_of(uri)
        ls.project.close(path)
        ls.versions.pop(uri, None)
        ls.uris.pop(os.path.normpath(os.path.abspath(path)), None)
        ls.text_document_publish_diagnostics(lsp.PublishDiagnosticsParams(uri=uri, diagnostics=[]))

    @server.feature(lsp.TEXT_DOCUMENT_DOCUMENT_SYMBOL)
    def symbols(ls: BTServer, params: lsp.DocumentSymbolParams) -> list[lsp.DocumentSymbol]:
        a = ls.analysis(params.text_document.uri)
        return [
            lsp.DocumentSymbol(
                name=s.name,
                kind=lsp.SymbolKind.Function,
                range=ls.to_range(a.lines, s.range),
                selection_range=ls.to_range(a.lines, s.selection),
                detail=s.detail or None,
            )
            for s in a.symbols()
        ]

    @server.feature(lsp.TEXT_DOCUMENT_FORMATTING)
    def formatting(ls: BTServer, params: lsp.DocumentFormattingParams) -> list[lsp.TextEdit]:
        a = ls.analysis(params.text_document.uri)
        edits = a.formatting()
        if edits is None:
            ls.window_show_message(
                lsp.ShowMessageParams(
                    lsp.MessageType.Warning,
                    "btc: the file does not parse, so it cannot be formatted: "
                    + (a.error.message if a.error else ""),
                )
            )
            return []
        return [lsp.TextEdit(ls.to_range(a.lines, e.range), e.text) for e in edits]

    @server.feature(lsp.TEXT_DOCUMENT_HOVER)
    def hover(ls: BTServer, params: lsp.HoverParams) -> lsp.Hover | None:
        a = ls.analysis(params.text_document.uri)
        found = a.hover(*ls.from_position(a, params.position))
        if found is None:
            return None
        text, r = found
        return lsp.Hover(lsp.MarkupContent(lsp.MarkupKind.Markdown, text), ls.to_range(a.lines, r))

    @server.feature(
        lsp.TEXT_DOCUMENT_COMPLETION,
        lsp.CompletionOptions(trigger_characters=["{", '"', "/"]),
    )
    def completion(ls: BTServer, params: lsp.CompletionParams) -> lsp.CompletionList:
        a = ls.analysis(params.text_document.uri)
        items = a.completion(*ls.from_position(a, params.position), snippets=ls.snippets)
        return lsp.CompletionList(is_incomplete=False, items=[_item(i) for i in items])

    @server.feature(lsp.TEXT_DOCUMENT_DEFINITION)
    def definition(ls: BTServer, params: lsp.DefinitionParams) -> list[lsp.Location]:
        a = ls.analysis(params.text_document.uri)
        return [ls.location(a, p) for p in a.definition(*ls.from_position(a, params.position))]

    @server.feature(lsp.TEXT_DOCUMENT_REFERENCES)
    def references(ls: BTServer, params: lsp.ReferenceParams) -> list[lsp.Location]:
        a = ls.analysis(params.text_document.uri)
        line, column = ls.from_position(a, params.position)
        places = ls.project.references(
            a.path, line, column, declaration=params.context.include_declaration
        )
        return [ls.location(a, p) for p in places]

    @server.feature(lsp.TEXT_DOCUMENT_PREPARE_RENAME)
    def prepare_rename(ls: BTServer, params: lsp.PrepareRenameParams) -> lsp.Range | None:
        a = ls.analysis(params.text_document.uri)
        r = ls.project.prepare_rename(a.path, *ls.from_position(a, params.position))
        return ls.to_range(a.lines, r) if r is not None else None

    @server.feature(lsp.TEXT_DOCUMENT_RENAME)
    def rename(ls: BTServer, params: lsp.RenameParams) -> lsp.WorkspaceEdit:
        a = ls.analysis(params.text_document.uri)
        line, column = ls.from_position(a, params.position)
        try:
            edits = ls.project.rename(a.path, line, column, params.new_name)
        except RenameError as e:
            raise JsonRpcInvalidParams(str(e)) from None
        changes = {}
        for path, path_edits in edits.items():
            lines = a._lines_of(path)
            changes[ls.uri_of(path)] = [
                lsp.TextEdit(ls.to_range(lines, e.range), e.text) for e in path_edits
            ]
        return lsp.WorkspaceEdit(changes=changes)

    @server.feature(
        lsp.TEXT_DOCUMENT_CODE_ACTION,
        lsp.CodeActionOptions(code_action_kinds=[lsp.CodeActionKind.QuickFix]),
    )
    def code_action(ls: BTServer, params: lsp.CodeActionParams) -> list[lsp.CodeAction]:
        uri = params.text_document.uri
        a = ls.analysis(uri)
        start = ls.from_position(a, params.range.start)
        end = ls.from_position(a, params.range.end)
        actions = []
        for title, edit, problem in a.fixes((*start, *end)):
            actions.append(
                lsp.CodeAction(
                    title=title,
                    kind=lsp.CodeActionKind.QuickFix,
                    diagnostics=[ls.diagnostic(a, problem)],
                    is_preferred=True,
                    edit=lsp.WorkspaceEdit(
                        changes={uri: [lsp.TextEdit(ls.to_range(a.lines, edit.range), edit.text)]}
                    ),
                )
            )
        return actions

    return server


class _OneLine(logging.Filter):
    """pygls logs the traceback of every exception a handler raises.  An answer refused on
    purpose (a rename that cannot be done) is no error of the server: not logged.  Any other
    (a bug of btc) is logged in one line, as the CLI says an internal error, unless
    ``BTC_DEBUG`` is set."""

    def filter(self, record: logging.LogRecord) -> bool:
        if not record.exc_info:
            return True
        error = record.exc_info[1]
        if isinstance(error, JsonRpcException):
            return False
        if not os.environ.get("BTC_DEBUG"):
            record.msg = (
                f"internal error: {type(error).__name__}: {error} ({record.getMessage()}); "
                "this is a bug in btc; set BTC_DEBUG=1 to see the traceback"
            )
            record.args = ()
            record.exc_info = None
            record.exc_text = None
        return True


def serve(
    vocabularies: Sequence[Vocabulary] = (),
    find: Callable[[str], list[Vocabulary]] | None = None,
) -> int:
    """Serve the protocol on standard input and output until the editor says ``exit`` (or
    closes standard input); the exit code is 0 after a ``shutdown`` request, else 1, as the
    protocol says.

    Standard output is the protocol's: anything else printed there (a vocabulary module that
    prints when imported) goes to standard error instead."""
    stdin = sys.stdin.buffer
    stdout = sys.__stdout__.buffer if sys.__stdout__ is not None else sys.stdout.buffer
    sys.stdout = sys.stderr
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("btc lsp: %(message)s"))
    handler.addFilter(_OneLine())
    logging.basicConfig(level=logging.WARNING, handlers=[handler])
    server = build(vocabularies)
    # The project settings of each file ([tool.btc], btc.toml), as btc check finds them.
    server.project.find_vocabularies = find
    try:
        server.start_io(stdin, stdout)
    except SystemExit:
        pass
    return 0 if server.shut_down else 1
