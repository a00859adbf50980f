"""Export: a btc :class:`~btc.ast.Module` to BehaviorTree.CPP XML (format 4).  Iterative (any
depth) and linear in the size of the module."""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import NamedTuple
from xml.sax.saxutils import escape

from btc.ast import (
    Decorator,
    Fallback,
    Leaf,
    Module,
    Node,
    Parallel,
    Ref,
    Sequence,
    TreeDef,
    Value,
    walk,
)
from btc.convert.xml.directives import _comment_safe, _json_string, parse_directives
from btc.convert.xml.model import (
    _BTC_NODES,
    _EXPORT_DECORATORS,
    BTXMLError,
    _builtin_kind,
    _cpp_type,
    _needs_explicit,
    port_text,
)
from btc.convert.xml.names import _XML_TAG, is_attribute_decorator, xml_id
from btc.errors import BTError, Diagnostic
from btc.kinds import vocabulary_entries
from btc.vocabulary import Entry, Vocabulary

#: Nesting levels that are indented in exported XML; deeper levels stay at this indentation.
_MAX_INDENT = 100


def _attr(text: str) -> str:
    """An attribute value in double quotes; line breaks and tabs as character references, so
    attribute-value normalisation (XML 1.0 section 3.3.3) does not turn them into spaces."""
    return '"' + escape(text, {'"': "&quot;", "\n": "&#10;", "\r": "&#13;", "\t": "&#9;"}) + '"'


def _a(kind: str) -> str:
    return ("an " if kind[0] in "aeiou" else "a ") + kind


# ---------------------------------------------------------------------------------------------
# Export


class _Exporter:
    def __init__(
        self,
        module: Module,
        vocabularies: Iterable[Vocabulary],
        base_path: str | None,
        warn: Callable[[str], None],
    ) -> None:
        self.module = module
        #: leaves and decorators whose kind or port names were guessed, by name, in the order
        #: first met (export never loses silently: :func:`to_xml` reports each, issue 24)
        self.guesses: dict[str, Guess] = {}
        self.current_file = module.filename
        self.trees = {t.name for t in module.trees}
        self.vocabularies = tuple(vocabularies)
        self.entries = vocabulary_entries(module, self.vocabularies)
        self.directives = parse_directives(module.comments)
        if module.filename:
            self.folder = os.path.dirname(module.filename) or "."
        else:
            self.folder = base_path or "."
        # name -> (kind, argument values by position) gathered while writing, for the model
        self.used: dict[str, tuple[str, list[list[Value]]]] = {}
        self.btc_nodes: dict[str, str] = {}  # BtcParallel, ... used: their kinds
        self.pending = ""  # "_" attributes for the next element (take_attributes)
        self.warn = warn
        self.imported = self.imported_trees()
        # tree -> its parameters, which a SubTree remaps as ports of the same names
        self.tree_params = {t.name: t.params for _, t in self.imported}
        self.tree_params.update({t.name: t.params for t in module.trees})
        self.tree_bodies = {t.name: t.body for _, t in self.imported}
        self.tree_bodies.update({t.name: t.body for t in module.trees})
        self.warned_isolation: set[str] = set()
        # the vocabularies of imported .bt files name leaves of their trees too
        self.imported_entries: dict[str, Entry] = {}
        for imported in reversed(self.imported_modules):
            self.imported_entries.update(vocabulary_entries(imported, self.vocabularies))

    def kind(self, name: str) -> str | None:
        """What the leaf ``name`` is: "tree", a vocabulary kind, or None (unknown: exported
        as an action).  The checker's answer (btc.kinds.leaf_kinds) without checking every
        leaf, so a 100,000-leaf file exports in linear time."""
        if name in self.tree_params:
            return "tree"
        entry = self.entries.get(name) or self.imported_entries.get(name)
        return entry.kind if entry is not None else None

    def port_names(self, name: str, count: int) -> list[str]:
        names: list[str] = []
        if self.tree_params.get(name):
            names = [xml_id(p) for p in self.tree_params[name]]
        elif name in self.directives:
            names = self.directives[name].port_names()
        else:
            entry = self.entries.get(name) or self.imported_entries.get(name)
            if entry is not None:
                names = [p.name for p in entry.params]
        return names[:count] + [f"arg{i}" for i in range(len(names), count)]

    def known_ports(self, name: str) -> int:
        """How many port names of ``name`` are known (a tree's parameters, a directive, the
        vocabulary); beyond them, :meth:`port_names` makes up ``argN``."""
        if self.tree_params.get(name):
            return len(self.tree_params[name])
        if name in self.directives:
            return len(self.directives[name].ports)
        entry = self.entries.get(name) or self.imported_entries.get(name)
        return len(entry.params) if entry is not None else 0

    def ports(self, name: str, args: tuple[Value, ...]) -> str:
        return "".join(
            f" {p}={_attr(port_text(v))}"
            for p, v in zip(self.port_names(name, len(args)), args, strict=True)
        )

    def guess(self, node: Leaf | Decorator, kind: str | None) -> None:
        """Note that ``node`` is written with a guessed ``kind`` (None: its kind is known) or
        made-up port names (``argN``), if either is so."""
        known = self.known_ports(node.name)
        made_up = [f"arg{i}" for i in range(known, len(node.args))]
        if kind is None and not made_up:
            return
        found = self.guesses.get(node.name)
        if found is not None:
            self.guesses[node.name] = found._replace(
                uses=found.uses + 1,
                kind=found.kind or kind,
                ports=found.ports if len(found.ports) >= len(made_up) else tuple(made_up),
            )
            return
        span = node.span
        self.guesses[node.name] = Guess(
            node.name,
            kind,
            tuple(made_up),
            "decorator" if isinstance(node, Decorator) else kind or "leaf",
            self.current_file,
            span.line if span is not None else None,
            span.column if span is not None else None,
            span.end_column if span is not None and span.end_line == span.line else None,
            1,
        )

    def note(self, name: str, kind: str, args: tuple[Value, ...]) -> None:
        first_kind, uses = self.used.setdefault(name, (kind, []))
        if first_kind != kind:
            # One XML node type has one kind: TreeNodesModel could not declare both.
            raise BTXMLError(
                f"{name!r} is used both as {_a(first_kind)} and as {_a(kind)};"
                " BehaviorTree.CPP XML gives a node type one kind",
                filename=self.module.filename,
            )
        for i, a in enumerate(args):
            while len(uses) <= i:
                uses.append([])
            uses[i].append(a)

    def take_attributes(self) -> str:
        """The ``_`` attributes of the element written next (from decorators over it)."""
        text, self.pending = self.pending, ""
        return text

    def write_tree(self, body: Node, out: list[str]) -> None:
        """Write ``body`` at tree level.  Iterative: :meth:`write` yields each child to write
        (with its indentation) instead of calling itself, so no depth overflows the stack."""
        stack = [self.write(body, out, "    ")]
        while stack:
            step = next(stack[-1], None)
            if step is None:
                stack.pop()
            else:
                stack.append(self.write(step[0], out, step[1]))

    def write(self, node: Node, out: list[str], indent: str) -> Iterator[tuple[Node, str]]:
        pad = indent
        if (
            isinstance(node, Decorator)
            and is_attribute_decorator(node.name)
            and len(node.args) == 1
            and not isinstance(node.args[0], Ref)
        ):
            attribute = xml_id(node.name)
            if f" {attribute}=" in self.pending:
                # one XML element cannot carry an attribute twice (XML 1.0, 3.1)
                raise BTXMLError(
                    f"two {attribute} on one node: its XML element can carry the attribute once",
                    filename=self.module.filename,
                )
            self.pending += f" {attribute}={_attr(port_text(node.args[0]))}"
            yield node.child, indent
            return
        if isinstance(node, Sequence | Fallback):
            tag = "Sequence" if isinstance(node, Sequence) else "Fallback"
            tag = tag if node.memory else "Reactive" + tag
            yield from self.block(tag, "", node.children, out, pad)
        elif isinstance(node, Parallel) and node.memory:
            n = len(node.children)
            attrs = f' success_count="{node.threshold}" failure_count="{n - node.threshold + 1}"'
            yield from self.block("Parallel", attrs, node.children, out, pad)
        elif isinstance(node, Parallel):
            # BehaviorTree.CPP's Parallel skips finished children: btc's parallel is not it.
            self.own("parallel", "BtcParallel", "control")
            attrs = f' success_count="{node.threshold}"'
            yield from self.block("BtcParallel", attrs, node.children, out, pad)
        elif isinstance(node, Decorator):
            yield from self.decorator(node, out, pad)
        elif isinstance(node, Leaf):
            self.leaf(node, out, pad)
        else:
            raise TypeError(f"a {type(node).__name__} cannot stand inside a tree")

    def block(
        self, tag: str, attrs: str, children, out: list[str], pad: str
    ) -> Iterator[tuple[Node, str]]:
        attrs += self.take_attributes()
        if not children:
            out.append(f"{pad}<{tag}{attrs}/>")
            return
        out.append(f"{pad}<{tag}{attrs}>")
        # Indentation stops growing at _MAX_INDENT levels: indenting every level would make
        # the text of a tree n deep O(n^2) (800 MB for 20,000 levels, issue 13).
        inner = pad + "  " if len(pad) < 2 * _MAX_INDENT else pad
        for c in children:
            yield c, inner
        out.append(f"{pad}</{tag}>")

    def decorator(self, node: Decorator, out: list[str], pad: str) -> Iterator[tuple[Node, str]]:
        builtin = _EXPORT_DECORATORS.get(node.name)
        if builtin is not None and len(node.args) == (0 if builtin[1] is None else 1):
            tag, port = builtin
            if tag in _BTC_NODES:
                self.own(node.name, tag, "decorator")
            attrs = f" {port}={_attr(port_text(node.args[0]))}" if port else ""
            yield from self.block(tag, attrs, (node.child,), out, pad)
            return
        model = self.directives.get(node.name)
        kind = "control" if model is not None and model.kind == "control" else "decorator"
        self.guess(node, None)
        attrs = self.ports(node.name, node.args)
        self.note(node.name, kind, node.args)
        if kind == "control" and isinstance(node.child, Sequence) and not node.child.memory:
            children = node.child.children  # the sequence that holds a foreign control's children
        else:
            children = (node.child,)
        name = xml_id(node.name)
        if _needs_explicit(name, kind) or not _XML_TAG.match(name):
            # A decorator named like a built-in node type (the explicit form keeps it ours),
            # or whose ID is no XML tag name.
            tag = kind.capitalize()
            yield from self.block(tag, f" ID={_attr(name)}{attrs}", children, out, pad)
        else:
            yield from self.block(name, attrs, children, out, pad)

    def leaf(self, node: Leaf, out: list[str], pad: str) -> None:
        kind = self.kind(node.name)
        model = self.directives.get(node.name)
        if kind == "tree" or (model is not None and model.kind == "subtree"):
            self.guess(node, None)
            attrs = self.ports(node.name, node.args)
            if node.args:
                self.note(node.name, "subtree", node.args)
            if " _autoremap=" not in self.pending:
                self.isolation_warning(node.name)
            attrs += self.take_attributes()
            out.append(f"{pad}<SubTree ID={_attr(xml_id(node.name))}{attrs}/>")
            return
        if model is not None and model.kind in ("action", "condition"):
            kind = model.kind
        if kind not in ("action", "condition") and _builtin_kind(xml_id(node.name)) in (
            "action",
            "condition",
        ):
            kind = _builtin_kind(xml_id(node.name))  # one of BehaviorTree.CPP's own (AlwaysSuccess)
        if kind in ("action", "condition"):
            self.guess(node, None)
        else:
            kind = "action"  # nobody says what it is: the guess is reported
            self.guess(node, kind)
        self.note(node.name, kind, node.args)
        attrs = self.ports(node.name, node.args) + self.take_attributes()
        name = xml_id(node.name)
        if _needs_explicit(name, kind) or not _XML_TAG.match(name):
            # A leaf named like a built-in node type (the explicit form keeps it a leaf), or
            # whose ID is no XML tag name.
            out.append(f"{pad}<{kind.capitalize()} ID={_attr(name)}{attrs}/>")
        else:
            out.append(f"{pad}<{name}{attrs}/>")

    def isolation_warning(self, tree: str) -> None:
        """Warn (once per tree) when a SubTree without ``_autoremap`` names a tree that uses
        keys which are not its parameters: btc shares them with the caller, BehaviorTree.CPP
        gives the SubTree a blackboard of its own (docs/formats.md)."""
        if tree in self.warned_isolation:
            return
        self.warned_isolation.add(tree)
        body = self.tree_bodies.get(tree)
        params = set(self.tree_params.get(tree, ()))
        if body is None:
            return
        own = sorted(
            {
                a.key
                for n in walk(body)
                for a in getattr(n, "args", ())
                if isinstance(a, Ref) and a.key not in params
            }
        )
        if own:
            keys = ", ".join("{" + k + "}" for k in own)
            self.warn(
                f"tree '{tree}' uses {keys}, which are not its parameters: btc shares them with"
                f' the caller, BehaviorTree.CPP gives <SubTree ID="{xml_id(tree)}"> its own'
                ' blackboard; write _autoremap("true") before the reference, or make them'
                " parameters"
            )

    def own(self, word: str, tag: str, kind: str) -> None:
        """Note a btc node BehaviorTree.CPP has no node for: written as the custom node ``tag``
        (declared in TreeNodesModel), with a warning, once per node type."""
        if tag in self.btc_nodes:
            return
        self.btc_nodes[tag] = kind
        star = word + "*"
        self.warn(
            f"{word} has no BehaviorTree.CPP equivalent: written as the custom node <{tag}>, "
            f"which a BehaviorTree.CPP program must register (its BehaviorTree.CPP form is {star})"
        )

    def imported_trees(self) -> list[tuple[str, TreeDef]]:
        """The trees of ``import "file.bt"`` files (transitively), which SubTrees may name.
        Files that cannot be read are left out: the checker reports them."""
        from btc.parser import parse_file

        found: list[tuple[str, TreeDef]] = []
        self.imported_modules: list[Module] = []
        self.imported_files: dict[int, str] = {}  # id of an imported tree -> its file
        names = set(self.trees)
        seen: set[str] = set()
        todo = [(self.module, self.folder)]
        while todo:
            module, folder = todo.pop(0)
            for imp in module.imports:
                if not imp.is_file:
                    continue
                path = Path(folder) / imp.target
                key = os.path.abspath(path)
                if key in seen:
                    continue
                seen.add(key)
                try:
                    imported = parse_file(path)
                except BTError:
                    continue
                self.imported_modules.append(imported)
                for t in imported.trees:
                    if t.name not in names:
                        names.add(t.name)
                        found.append((imp.target, t))
                        self.imported_files[id(t)] = os.fspath(path)
                todo.append((imported, path.parent))
        return found

    def model_xml(self) -> list[str]:
        lines = []
        for tag in sorted(self.btc_nodes):
            kind, port = self.btc_nodes[tag], _BTC_NODES[tag]
            lines.append(f"    <{kind.capitalize()} ID={_attr(tag)}>")
            lines.append(f'      <input_port name="{port}" type="int"/>')
            lines.append(f"    </{kind.capitalize()}>")
        for name in sorted(self.used):
            kind, uses = self.used[name]
            if _builtin_kind(xml_id(name)) == kind:
                continue  # BehaviorTree.CPP knows its own node types
            tag = {"subtree": "SubTree"}.get(kind, kind.capitalize())
            model = self.directives.get(name)
            # every port the model declares, used or not (an output port often is not)
            count = max(len(uses), len(model.ports) if model is not None else 0)
            uses = uses + [[] for _ in range(count - len(uses))]
            names = self.port_names(name, count)
            declared = {p.name: p for p in model.ports} if model is not None else {}
            entry = self.entries.get(name) or self.imported_entries.get(name)
            params = {p.name: p for p in entry.params} if entry is not None else {}
            ports = []
            for port, values in zip(names, uses, strict=True):
                direction, cpp_type = "input", None
                if port in declared:
                    direction, cpp_type = declared[port].direction, declared[port].type
                elif port in params:
                    cpp_type = _cpp_type(params[port].type())
                    if getattr(params[port], "direction", "in") == "out":
                        direction = "output"  # a vocabulary's btc.Output[T] parameter
                else:
                    types = {_cpp_type(v) for v in values}
                    if types <= {"int", "double"} and "double" in types:
                        types = {"double"}
                    cpp_type = types.pop() if len(types) == 1 else None
                attr = f" name={_attr(port)}" + (f" type={_attr(cpp_type)}" if cpp_type else "")
                ports.append(f"      <{direction}_port{attr}/>")
            if ports:
                lines.append(f"    <{tag} ID={_attr(xml_id(name))}>")
                lines.extend(ports)
                lines.append(f"    </{tag}>")
            else:
                lines.append(f"    <{tag} ID={_attr(xml_id(name))}/>")
        return lines

    def document(self) -> str:
        out = [
            '<?xml version="1.0" encoding="UTF-8"?>',
            f'<root BTCPP_format="4" main_tree_to_execute={_attr(xml_id(self.module.root.name))}>',
        ]
        for imp in self.module.imports:
            target = _json_string(imp.target) if imp.is_file else imp.target
            out.append(f"  <!-- btc import {_comment_safe(target)} -->")
        for t in self.module.trees:
            out.append(f"  <BehaviorTree ID={_attr(xml_id(t.name))}>")
            self.write_tree(t.body, out)
            out.append("  </BehaviorTree>")
        for path, t in self.imported:
            out.append(f"  <!-- btc from {_comment_safe(_json_string(path))} -->")
            out.append(f"  <BehaviorTree ID={_attr(xml_id(t.name))}>")
            self.current_file = self.imported_files.get(id(t), path)
            self.write_tree(t.body, out)
            out.append("  </BehaviorTree>")
        for t in self.module.trees:
            if t.params and t.name not in self.used:
                # declared even when nothing refers to it, so the parameters come back
                self.used[t.name] = ("subtree", [[] for _ in t.params])
        out.append("  <TreeNodesModel>")
        out.extend(self.model_xml())
        out.append("  </TreeNodesModel>")
        out.append("</root>")
        return "\n".join(out) + "\n"


class BTXMLWarning(UserWarning):
    """A btc node written as a custom node BehaviorTree.CPP must be given (docs/formats.md)."""


class Guess(NamedTuple):
    """A node type written with a guessed kind or made-up port names: no vocabulary given, no
    ``# xml`` directive says what it is (issue 24).  ``file``, ``line``, ``column`` are its
    first use; ``uses`` counts them."""

    name: str
    #: the kind it was written as when the kind was guessed ("action"), else None
    kind: str | None
    #: the port names made up for it (``arg0``, ...), in order
    ports: tuple[str, ...]
    #: what it is known to be: "action", "condition", "decorator", "tree" or "leaf"
    what: str
    file: str | None
    line: int | None
    column: int | None
    end_column: int | None
    uses: int

    def message(self, strict: bool = False) -> str:
        """What was guessed (``strict``: what would have been)."""
        verb = "it would be exported" if strict else "exported"
        ports = ", ".join(self.ports)
        if self.kind is not None:
            text = (
                f"'{self.name}' is in no vocabulary btc was given: {verb} as {_a(self.kind)}"
                " (it may be a condition)"
            )
            text += f", with made-up ports {ports}" if ports else ""
        else:
            text = (
                f"the port names of {self.what} '{self.name}' are unknown: {verb} with made-up"
                f" ports {ports}"
            )
        return text + (f" ({self.uses} uses)" if self.uses > 1 else "")

    def diagnostic(self, strict: bool = False) -> Diagnostic:
        """The guess as ``FILE:LINE:COL: warning: ...`` (``error`` under ``--strict``)."""
        return Diagnostic(
            self.message(strict),
            severity="error" if strict else "warning",
            filename=self.file,
            line=self.line,
            column=self.column,
            end_column=self.end_column,
        )


#: How to say what guessed node types are (after the guesses of a file).
GUESS_HINT = (
    "name their vocabulary (--vocab MODULE:ATTR, or vocab in btc.toml or pyproject.toml"
    " [tool.btc]) or describe them in '# xml NAME: KIND(PORT, ...)' lines (docs/formats.md)"
)


class BTXMLGuessWarning(BTXMLWarning):
    """A node type exported with a guessed kind or port names (:class:`Guess`)."""


def _warn(message: str) -> None:
    warnings.warn(message, BTXMLWarning, stacklevel=4)


def _warn_guess(guess: Guess) -> None:
    warnings.warn(str(guess.diagnostic()), BTXMLGuessWarning, stacklevel=4)


def to_xml(
    module: Module,
    vocabularies: Iterable[Vocabulary] = (),
    *,
    base_path: str | os.PathLike | None = None,
    warn: Callable[[str], None] | None = None,
    guessed: Callable[[Guess], None] | None = None,
) -> str:
    """BehaviorTree.CPP v4 XML for ``module`` (Groot2 opens it).

    btc nodes BehaviorTree.CPP has no node for (``parallel``, ``repeat``, ``retry``) are written
    as custom nodes declared in TreeNodesModel; ``warn`` (default: :func:`warnings.warn` with
    :class:`BTXMLWarning`) is told once per such node type.

    A leaf no vocabulary and no ``# xml`` directive describes is written as an action, and
    arguments without a known parameter name as ports ``arg0``, ``arg1``, ...: ``guessed``
    (default: :func:`warnings.warn` with :class:`BTXMLGuessWarning`) is told of each such node
    type once, at its first use, after the document is made (issue 24: export never loses
    silently)."""
    if not isinstance(module, Module):
        raise TypeError("to_xml() takes a btc.ast.Module")
    if not module.trees:
        raise BTXMLError("there is no tree to export", filename=module.filename)
    base = os.fspath(base_path) if base_path else None
    exporter = _Exporter(module, vocabularies, base, warn or _warn)
    text = exporter.document()
    for guess in exporter.guesses.values():
        (guessed or _warn_guess)(guess)
    return text
