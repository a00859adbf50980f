"""Converting trees between ``.bt`` source, BehaviorTree.CPP ``.xml`` and btc's ``.json``.

The format is picked by the file extension (DESIGN.md section 5)::

    btc convert nav.xml -o nav.bt        # BehaviorTree.CPP 3/4 XML -> .bt (through btc.format)
    btc convert mario.bt -o mario.xml    # -> BehaviorTree.CPP 4 XML (Groot2 opens it)
    btc convert mario.bt -o mario.json   # -> the JSON form of docs/formats.md

:func:`load` reads any of the three into a :class:`btc.ast.Module`; :func:`dump` writes one;
:func:`convert` does both.  XML node types btc has no word for travel through ``.bt`` files as
``# xml NAME: KIND(PORTS)`` directive comments (see :mod:`btc.convert.xml`).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable
from pathlib import Path

from btc.ast import Module
from btc.errors import BTError
from btc.files import check_writable, read_text, refused_quote, write_atomic
from btc.kinds import vocabulary_entries
from btc.vocabulary import Vocabulary

__all__ = ["FORMATS", "load", "loads", "dump", "dumps", "converted", "convert", "format_of"]

#: Extensions btc converts between.
FORMATS = ("bt", "xml", "json")


def format_of(path: str | os.PathLike, role: str) -> str:
    """The format (``"bt"``, ``"xml"``, ``"json"``) the extension of ``path`` names; ``role``
    (``"input"``, ``"output"``) words the error for any other extension."""
    ext = Path(path).suffix.lower().lstrip(".")
    if ext not in FORMATS:
        shown = f".{ext}" if ext else "no extension"
        raise BTError(
            f"cannot tell the {role} format from {shown}; use .bt, .xml or .json",
            filename=os.fspath(path),
        )
    return ext


def load(path: str | os.PathLike) -> Module:
    """The module in a ``.bt``, ``.xml`` or ``.json`` file."""
    fmt = format_of(path, "input")
    if fmt == "bt":
        from btc.parser import parse_file

        return parse_file(path)
    try:
        if fmt == "xml":
            from btc.convert.xml import load_xml

            return load_xml(path)
        from btc.convert.json import from_json

        return from_json(read_text(path), os.fspath(path))
    except BTError as e:  # a symlink out of its folder, a file under /proc: nothing quoted
        summary = (
            "not a valid BehaviorTree.CPP XML file"
            if fmt == "xml"
            else "not a valid JSON tree file"
        )
        raise refused_quote(e, path, summary) from None


def loads(
    text: str,
    fmt: str,
    filename: str | None = None,
    *,
    base_path: str | os.PathLike | None = None,
) -> Module:
    """The module in ``text``, in format ``fmt`` (``"bt"``, ``"xml"`` or ``"json"``): what
    :func:`load` gives for a file, for text from elsewhere (standard input).  ``base_path`` is
    where an XML ``<include>`` is found (default: the folder of ``filename``)."""
    if fmt == "bt":
        from btc.parser import parse

        return parse(text, filename=filename or "<string>")
    if fmt == "xml":
        from btc.convert.xml import from_xml

        return from_xml(text, filename, base_path=base_path)
    if fmt == "json":
        from btc.convert.json import from_json

        return from_json(text, filename)
    raise ValueError(f"unknown format {fmt!r}; expected one of {FORMATS}")


def dumps(
    module: Module,
    fmt: str,
    vocabularies: Iterable[Vocabulary] = (),
    base_path: str | os.PathLike | None = None,
    *,
    guessed: Callable | None = None,
) -> str:
    """The text of ``module`` in format ``fmt`` (``"bt"``, ``"xml"`` or ``"json"``).  ``guessed``
    is told of each node type XML export guesses the kind or port names of
    (:func:`btc.convert.xml.to_xml`)."""
    if not module.trees:
        # an empty file would silently replace the output (issue 13)
        raise BTError("there is no tree to write", filename=module.filename)
    if fmt == "bt":
        from btc.convert.xml import directive_lines, parse_directives
        from btc.formatter import format as format_source

        directives = parse_directives(module.comments)
        # Node types a vocabulary of the file already describes need no directive.
        entries = vocabulary_entries(module, vocabularies)
        directives = {
            name: model
            for name, model in directives.items()
            if not _explained(model, entries.get(name))
        }
        if not directives:
            return format_source(module)
        # Node models from XML lead the file; the formatter sees the trees without them.
        bare = Module(module.imports, module.trees, filename=module.filename)
        return "\n".join(directive_lines(directives)) + "\n\n" + format_source(bare)
    if fmt == "xml":
        from btc.convert.xml import to_xml

        return to_xml(module, vocabularies, base_path=base_path, guessed=guessed)
    if fmt == "json":
        from btc.convert.json import to_json

        return to_json(module)
    raise ValueError(f"unknown format {fmt!r}; expected one of {FORMATS}")


def _explained(model, entry) -> bool:
    if entry is None or entry.kind != model.kind:
        return False
    return [p.name for p in model.ports] == [p.name for p in entry.params]


def dump(module: Module, path: str | os.PathLike, vocabularies: Iterable[Vocabulary] = ()) -> None:
    """Write ``module`` to ``path`` in the format its extension names (atomically)."""
    fmt = format_of(path, "output")
    write_atomic(path, dumps(module, fmt, vocabularies, base_path=Path(path).parent))


def converted(
    module: Module,
    fmt: str,
    vocabularies: Iterable[Vocabulary] = (),
    *,
    source: str | None = None,
    target: str | None = None,
    base_path: str | os.PathLike | None = None,
    guessed: Callable | None = None,
) -> str:
    """The text of ``module`` in format ``fmt``, as ``btc convert`` writes it: a module without
    trees is refused (the output would replace a file with one that does not parse), and
    generated ``.bt`` text is parsed again before it is returned.  ``source`` and ``target``
    name the files in errors."""
    if not module.trees:
        raise BTError(f"{source or 'the input'} holds no tree; nothing written", filename=target)
    from btc.convert.xml.model import gc_paused

    with gc_paused():
        text = dumps(module, fmt, vocabularies, base_path=base_path, guessed=guessed)
        if fmt == "bt":
            _verify_bt(text, target or "<output>")
    return text


def convert(
    source: str | os.PathLike, target: str | os.PathLike, vocabularies: Iterable[Vocabulary] = ()
) -> Module:
    """Convert the file ``source`` to ``target``, formats by extension; returns the module."""
    fmt = format_of(target, "output")  # before reading: a bad target is reported first
    check_writable(target)
    module = load(source)
    text = converted(
        module,
        fmt,
        vocabularies,
        source=os.fspath(source),
        target=os.fspath(target),
        base_path=Path(source).parent,
    )
    write_atomic(target, text)
    return module


def _verify_bt(text: str, target: str) -> None:
    """Generated ``.bt`` text must parse: names and strings coming from another format are
    validated or escaped on the way, and this is the last guard against a line that would
    change the meaning of the file (or make it unreadable)."""
    from btc.parser import parse

    try:
        parse(text, filename=target)
    except BTError as e:
        raise BTError(
            f"the converted tree would not be valid .bt source ({e.message}); nothing written",
            filename=target,
        ) from None
