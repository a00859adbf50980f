"""What each leaf name of a module means: an action, a condition, or a tree reference.

The parser cannot tell (DESIGN.md section 3: a leaf is an action, a condition or a tree
reference); the checker decides.  Renderers and converters need the answer even for files that
do not check (a vocabulary is missing, a name is misspelt), so :func:`leaf_kinds` asks the
checker when it can and otherwise falls back, in order, on: the trees of the module (a name that
is a tree of the module is always a reference), the vocabularies given, and the vocabularies the
module imports by name.  A name nobody knows is ``None`` (drawn and exported as an action).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable

from btc.ast import Module
from btc.checker import Report, check
from btc.errors import BTError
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
    report = _checker_report(module, vocabularies, base_path)

    def kind(name: str) -> str | None:
        if name in trees:
            return "tree"
        if report is not None:
            try:
                answer = report.kind(name)
            except Exception:
                answer = None
            if answer is not None:
                return answer
        entry = entries.get(name)
        return entry.kind if entry is not None else None

    return kind


def _checker_report(module: Module, vocabularies: tuple, base_path) -> Report | None:
    try:
        return check(module, vocabularies=vocabularies, base_path=base_path)
    except BTError:
        return None
    except Exception:  # a checker bug must not stop a picture being drawn; fall back
        return None
