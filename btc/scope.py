"""The names in scope of a module: its trees, its file imports' trees, and vocabulary entries.

What a leaf name means is decided here, and only here (DESIGN.md section 3: the parser cannot
tell an action from a condition or a tree reference).  The checker checks a module against a
:class:`Scope` (``btc.checker``); the renderer and the graph statistics label leaves from one
without checking every node (``btc.kinds``).

The rules, in the order they apply:

- Vocabularies passed in are in scope first, then each ``import NAME`` of the module, and of the
  files it imports, in the order the imports are read (depth first); an ``import NAME`` naming
  a vocabulary passed in uses that one rather than resolving the name again.
- The first vocabulary to define a name gives its entry; a later one defining the same name
  with another entry makes the name ambiguous (the checker reports it at every use; its kind is
  still the first entry's).
- ``import "file.bt"`` is read relative to the importing file (the ``base_path`` folder for a
  module without a file name), each file once however often it is imported (diamonds, cycles).
- Problems in an imported file that may not be quoted (:func:`btc.files.quote_refusal`: a
  symlink to ``/proc/self/environ``, a file reached through ``..`` out of the checked file's
  folder) are reported at their place, with a message that quotes nothing of the file.
- Trees of the module and of every imported file are in scope; the first definition of a name
  counts.  A name that is a tree is a tree reference, whatever a vocabulary says.
"""

from __future__ import annotations

import difflib
import os
from collections.abc import Callable, Iterable
from pathlib import Path

from btc import ast
from btc.errors import BTError, Diagnostic
from btc.files import quote_refusal
from btc.vocabulary import Entry, Vocabulary, available, resolve

__all__ = ["Scope", "suggest"]


class Scope:
    """Everything a module's names can mean, and what went wrong finding it.

    After :meth:`load`, :attr:`entries` holds the vocabulary entry each name stands for,
    :attr:`trees` every tree in scope (with :attr:`tree_module`, the module it was defined
    in), and :attr:`diagnostics` the problems met on the way (an unknown vocabulary, a file
    that cannot be read or parsed, a tree defined twice), in the order they were met."""

    def __init__(
        self,
        module: ast.Module,
        vocabularies: Iterable[Vocabulary],
        base_path: str | None,
        read: Callable[[Path], ast.Module] | None = None,
    ) -> None:
        self.module = module
        self.given = list(vocabularies)
        self.base = base_path
        #: reads and parses an imported file (default :func:`btc.parser.parse_file`); the
        #: language server passes one that returns an open editor's text, parsed once per edit
        self.read = read
        self.diagnostics: list[Diagnostic] = []
        self.vocabs: list[Vocabulary] = []
        self.entries: dict[str, Entry] = {}
        #: name -> the vocabularies that define it with different entries
        self.ambiguous: dict[str, list[str]] = {}
        self.trees: dict[str, ast.TreeDef] = {}
        self.tree_module: dict[str, ast.Module] = {}
        #: the module and every file it imports, in the order they were read
        self.modules: list[ast.Module] = []
        #: an ``import NAME`` failed: unknown names may be that vocabulary's, so the checker
        #: does not report them (one error, not one per leaf)
        self.missing_vocabulary = False
        #: the folder tree imported files are quoted from: the checked file's folder
        top = module.filename
        named = top and top not in ("<string>", "<stdin>")
        self.root = (os.path.dirname(top) or ".") if named else (base_path or ".")
        #: id of an imported module whose text may not be quoted -> why (quote_refusal)
        self.unquoted: dict[int, str] = {}
        if named and os.path.lexists(top):
            # a symlink out of its folder, a file under /proc: named, still not quoted (a
            # module parsed from text under a name that is no file quotes its text)
            reason = quote_refusal(top)
            if reason is not None:
                self.unquoted[id(module)] = reason

    def kind(self, name: str) -> str | None:
        """``"tree"``, the kind of the name's vocabulary entry (``"action"``, ``"condition"``,
        ``"decorator"``), or None for a name nothing in scope defines."""
        if name in self.trees:
            return "tree"
        entry = self.entries.get(name)
        return entry.kind if entry is not None else None

    # -- reporting -----------------------------------------------------------------------------

    def report(
        self,
        message: str,
        node: ast.Node | None,
        module: ast.Module,
        severity: str = "error",
        related: Iterable[tuple[ast.Node, ast.Module, str]] = (),
    ) -> None:
        """Report ``message`` at ``node`` of ``module``; ``related`` names the other places it
        speaks of, ``(node, its module, what it is)`` (:attr:`btc.errors.Diagnostic.related`)."""
        span = node.span if node is not None else None
        reason = self.unquoted.get(id(module))
        places = []
        for other, where, what in related:
            if other.span is None or id(where) in self.unquoted:
                continue  # no place, or a file whose text (a name in ``what``) is not quoted
            s = other.span
            end = s.end_column if s.end_line == s.line else None
            places.append((where.filename, s.line, s.column, end, what))
        if reason is not None:
            # the message may hold names of the file's text: say only what kind of problem
            kind = "a warning" if severity == "warning" else "an error"
            which = "the file" if module is self.module else "the imported file"
            message = f"{which} has {kind} here (its text is not shown: {reason})"
            places = []
        self.diagnostics.append(
            Diagnostic(
                message,
                severity=severity,
                filename=module.filename,
                line=span.line if span else None,
                column=span.column if span else None,
                end_column=span.end_column if span and span.end_line == span.line else None,
                source=module.source if reason is None else None,
                related=tuple(places),
            )
        )

    # -- loading -------------------------------------------------------------------------------

    def load(self) -> Scope:
        """Bring the given vocabularies, the module's imports and its trees into scope."""
        for vocab in self.given:
            self.add_vocabulary(vocab)
        seen: set[str] = set()
        if self.module.filename:
            seen.add(os.path.realpath(self.module.filename))
        self.load_imports(self.module, seen)
        return self

    def add_vocabulary(self, vocab: Vocabulary) -> None:
        if any(v is vocab for v in self.vocabs):
            return
        self.vocabs.append(vocab)
        for entry in vocab:
            other = self.entries.get(entry.name)
            if other is not None and other is not entry:
                self.ambiguous.setdefault(entry.name, [other.vocabulary]).append(vocab.name)
            else:
                self.entries[entry.name] = entry

    def load_imports(self, module: ast.Module, seen: set[str]) -> None:
        self.modules.append(module)
        for imp in module.imports:
            if not imp.is_file:
                vocab = next((v for v in self.given if v.name == imp.target), None)
                if vocab is None:
                    try:
                        vocab = resolve(imp.target)
                    except Exception as e:  # a broken vocabulary module
                        self.report(f"vocabulary '{imp.target}' failed to load: {e}", imp, module)
                        self.missing_vocabulary = True
                        continue
                if vocab is None:
                    names = available() + [v.name for v in self.given]
                    close = suggest(imp.target, names)  # the hint stays with a did-you-mean
                    hint = (f"{close[:-1]} or " if close else " (") + (
                        "a Python vocabulary: pass it with --vocab MODULE:ATTR, give it to"
                        " btc.compile, or install it under the 'btc.vocabularies' entry point;"
                        " see docs/language.md)"
                    )
                    self.report(f"unknown vocabulary '{imp.target}'{hint}", imp, module)
                    self.missing_vocabulary = True
                    continue
                self.add_vocabulary(vocab)
                continue
            self.load_file(imp, module, seen)
        for tree in module.trees:
            if tree.name in self.trees:
                first = self.tree_module[tree.name]
                where = "" if first is module else f" (first defined in {first.filename})"
                self.report(
                    f"tree '{tree.name}' is defined twice{where}",
                    tree,
                    module,
                    related=[
                        (self.trees[tree.name], first, f"the first definition of '{tree.name}'")
                    ],
                )
                continue
            self.trees[tree.name] = tree
            self.tree_module[tree.name] = module

    def load_file(self, imp: ast.Import, module: ast.Module, seen: set[str]) -> None:
        if not imp.target.endswith(".bt"):
            self.report(
                f'import "{imp.target}": only .bt files can be imported by path', imp, module
            )
            return
        if "\0" in imp.target:
            self.report(f"import {imp.target!r}: a file name cannot contain NUL", imp, module)
            return
        base = self.base
        if module.filename and module.filename not in ("<string>", "<stdin>"):
            base = os.path.dirname(module.filename)
        path = Path(base or ".") / imp.target
        key = os.path.realpath(path)
        if key in seen:
            return  # already loaded (diamond or cycle of imports): trees are not doubled
        seen.add(key)
        if not path.is_file():
            what = "not a regular file" if path.exists() else "no such file"
            self.report(f'import "{imp.target}": {what} ({path})', imp, module)
            return
        reason = quote_refusal(path, within=self.root, kinds=(".bt",))
        try:
            if self.read is not None:
                imported = self.read(path)
            else:
                from btc.parser import parse_file  # only for imported files: lark stays unloaded

                imported = parse_file(path)
        except BTError as e:
            if reason is not None and e.filename == os.fspath(path):
                e = e.without_text("not valid .bt source", reason)
            self.diagnostics.append(
                Diagnostic(
                    e.message,
                    filename=e.filename,
                    line=e.line,
                    column=e.column,
                    source=e.source,
                )
            )
            return
        if reason is not None:
            imported = ast.Module(
                imported.imports,
                imported.trees,
                filename=imported.filename,
                comments=imported.comments,
                source=None,  # nothing downstream (runtime errors, traces) quotes it
                span=imported.span,
            )
            self.unquoted[id(imported)] = reason
        self.load_imports(imported, seen)


def suggest(name: str, candidates: Iterable[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``candidates``, or an empty string."""
    close = difflib.get_close_matches(name, sorted(set(candidates)), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""
