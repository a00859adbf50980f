"""What each leaf name of a module means: an action, a condition, or a tree reference.

The parser cannot tell (DESIGN.md section 3: a leaf is an action, a condition or a tree
reference); the names in scope decide (:mod:`btc.scope`, the rules the checker checks against).
Renderers and the graph statistics need the answer even for files that do not check (a
vocabulary is missing, a name is misspelt), and without checking every node, so
:func:`leaf_kinds` loads the module's scope (its trees, the trees of the files it imports,
the vocabularies given and imported, as :func:`btc.check` does) and asks it, in order: the trees
of the module (a name that is a tree of the module is always a reference), the scope, and then,
should loading the scope fail, the vocabularies given and those the module imports by name.  A
name nobody knows is ``None`` (drawn and exported as an action).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable

from btc.ast import Module
from btc.scope import Scope
from btc.vocabulary import Entry, Vocabulary, resolve

__all__ = ["leaf_kinds", "vocabulary_entries"]


def vocabulary_entries(module: Module, vocabularies: Iterable[Vocabulary] = ()) -> dict[str, Entry]:
    """Entries by name from ``vocabularies`` and the module's ``import NAME`` statements.

    Vocabularies passed explicitly win over imported ones, as in :func:`btc.compile`.
    """
    entries: dict[str, Entry] = {}
    found: list[Vocabulary] = list(vocabularies)
    for imp in module.imports:
        if imp.is_file:
            continue
        try:
            vocab = resolve(imp.target)
        except Exception:  # a broken vocabulary module must not stop a picture being drawn
            vocab = None
        if vocab is not None:
            found.append(vocab)
    for vocab in reversed(found):
        for entry in vocab:
            entries[entry.name] = entry
    return entries


def leaf_kinds(
    module: Module,
    vocabularies: Iterable[Vocabulary] = (),
    base_path: str | os.PathLike | None = None,
) -> Callable[[str], str | None]:
    """A function ``kind(name) -> "action" | "condition" | "decorator" | "tree" | None``."""
    vocabularies = tuple(vocabularies)
    trees = {t.name for t in module.trees}
    entries = vocabulary_entries(module, vocabularies)
    scope = _scope(module, vocabularies, base_path)

    def kind(name: str) -> str | None:
        if name in trees:
            return "tree"
        if scope is not None:
            answer = scope.kind(name)
            if answer is not None:
                return answer
        entry = entries.get(name)
        return entry.kind if entry is not None else None

    return kind


def _scope(module: Module, vocabularies: tuple, base_path) -> Scope | None:
    base = os.fspath(base_path) if base_path is not None else None
    try:
        return Scope(module, vocabularies, base).load()
    except Exception:  # a broken vocabulary or a bug must not stop a picture being drawn
        return None
