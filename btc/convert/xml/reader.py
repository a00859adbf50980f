"""Import: BehaviorTree.CPP XML (formats 3 and 4) to a btc :class:`~btc.ast.Module`.

The reader uses :mod:`xml.parsers.expat` directly, so every element knows its line and column;
document type declarations with entities are refused, and external entities are never loaded.
Import is iterative (any depth) and linear in the size of the file."""

from __future__ import annotations

import os
import re
import stat
from collections.abc import Generator
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat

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
    TreeDef,
    Value,
)
from btc.convert.xml.directives import (
    _FROM_COMMENT,
    _IMPORT_COMMENT,
    _comment_string,
    _port_problem,
    directive_lines,
)
from btc.convert.xml.model import (
    _BUILTIN_KINDS,
    _DECORATOR_MAP,
    _MODEL_TAGS,
    _NATIVE_MAPPED,
    _PORT_TAGS,
    BTXMLError,
    NodeModel,
    Port,
    _as_int,
    _builtin_kind,
    _is_port,
    _shown,
    gc_paused,
    port_value,
)
from btc.convert.xml.names import NAME_PATTERN, bt_name
from btc.errors import BTError
from btc.files import quote_refusal, read_text
from btc.names import KEYWORDS

# ---------------------------------------------------------------------------------------------
# Reading XML with positions


@dataclass
class _Element:
    tag: str
    attrs: dict[str, str]
    line: int
    column: int
    children: list[_Element] = field(default_factory=list)
    source: _Source | None = None  # the file it is in (set for the nodes of trees)


class _Source:
    """One XML file: its name, text and the errors that point into it."""

    def __init__(
        self, text: str, filename: str | None, *, show: bool = True, refusal: str | None = None
    ) -> None:
        self.text = text
        self.filename = filename
        # Whether errors may quote the text: not for an included file until it is known to be
        # a BehaviorTree.CPP document (<include path="/etc/shadow"/> must not print a line).
        self.show = show
        # Why errors must never quote it (btc.files.quote_refusal: an include out of the top
        # file's folder tree, a file under /proc), or None.
        self.refusal = refusal

    @property
    def excerpt_source(self) -> str | None:
        return self.text if self.show and self.refusal is None else None

    def _why_not_shown(self) -> str:
        return "" if self.refusal is None else f" (its text is not shown: {self.refusal})"

    def _said(self, message: str) -> str:
        if self.refusal is None:
            return message
        return f"an error in the included file (its text is not shown: {self.refusal})"

    def error(self, message: str, element: _Element | None = None) -> BTXMLError:
        return BTXMLError(
            self._said(message),
            filename=self.filename,
            line=element.line if element else None,
            column=element.column if element else None,
            source=self.excerpt_source,
        )

    def parse(self) -> tuple[_Element, int, list[tuple[int, str]]]:
        """The root element, the depth of the element tree, and the comments inside <root>."""
        # The text is already decoded (btc.files.read_text): tell expat it is UTF-8, whatever
        # the XML declaration says.
        parser = expat.ParserCreate("UTF-8")
        # Never load anything from outside the file, and refuse entity declarations (the
        # "billion laughs" expansion): BehaviorTree.CPP files have no DTD.
        parser.SetParamEntityParsing(expat.XML_PARAM_ENTITY_PARSING_NEVER)
        stack: list[_Element] = []
        roots: list[_Element] = []
        deepest = [0]
        comments: list[tuple[int, str]] = []

        def entity(*_args) -> None:
            raise self.error_here(parser, "entity declarations are not allowed")

        def start(tag: str, attrs: dict[str, str]) -> None:
            # expat hands each element a dict of its own: no copy
            element = _Element(tag, attrs, parser.CurrentLineNumber, parser.CurrentColumnNumber + 1)
            (stack[-1].children if stack else roots).append(element)
            stack.append(element)
            deepest[0] = max(deepest[0], len(stack))

        def end(_tag: str) -> None:
            stack.pop()

        def comment(text: str) -> None:
            if len(stack) == 1:  # inside <root>: remember which child it precedes
                comments.append((len(stack[0].children), text.strip()))

        parser.EntityDeclHandler = entity
        parser.StartElementHandler = start
        parser.EndElementHandler = end
        parser.CommentHandler = comment
        try:
            parser.Parse(self.text, True)
        except expat.ExpatError as e:
            message = expat.errors.messages.get(e.code, str(e)) if e.code else str(e)
            raise BTXMLError(
                # expat's messages are fixed texts: they quote nothing of the file
                f"malformed XML: {message}" + self._why_not_shown(),
                filename=self.filename,
                line=e.lineno,
                column=e.offset + 1,
                source=self.excerpt_source,
            ) from None
        if not roots:
            raise self.error("no XML element found")
        return roots[0], deepest[0], comments

    def error_here(self, parser, message: str) -> BTXMLError:
        return BTXMLError(
            self._said(message),
            filename=self.filename,
            line=parser.CurrentLineNumber,
            column=parser.CurrentColumnNumber + 1,
            source=self.excerpt_source,
        )


# ---------------------------------------------------------------------------------------------
# Import

#: The largest file ``<include>`` reads (BehaviorTree.CPP's biggest own file is 20 KB).
MAX_INCLUDE_BYTES = 16 * 1024 * 1024


def _read_include(path: Path) -> str:
    """The text of an included file: a regular file (a FIFO or device would block or never
    end, issue 13) of at most MAX_INCLUDE_BYTES, as UTF-8; errors never quote it."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise BTError("no such file") from None
    except OSError as e:
        raise BTError(f"cannot read it: {e.strerror or e}") from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise BTError("not a regular file")
        if info.st_size > MAX_INCLUDE_BYTES:
            raise BTError(f"larger than {MAX_INCLUDE_BYTES // (1024 * 1024)} MB")
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(MAX_INCLUDE_BYTES + 1)
    except OSError as e:
        raise BTError(f"cannot read it: {e.strerror or e}") from None
    finally:
        os.close(fd)
    if len(data) > MAX_INCLUDE_BYTES:
        raise BTError(f"larger than {MAX_INCLUDE_BYTES // (1024 * 1024)} MB")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise BTError(f"not UTF-8 text (at byte {e.start})") from None


@dataclass
class _TreeSource:
    element: _Element
    source: _Source


class _Importer:
    def __init__(self) -> None:
        self.trees: dict[str, _TreeSource] = {}
        self.models: dict[str, NodeModel] = {}
        self.main: str | None = None
        self.loading: list[str] = []
        self.usage: dict[str, list[_Element]] = {}  # tag -> instances, for kinds and ports
        self.child_counts: dict[str, set[int]] = {}  # tag -> child counts of its instances (0-2)
        self.max_depth = 0
        self.root = "."  # the folder tree included files are quoted from (the top file's)
        self.imports: list[Import] = []
        self.hidden: set[str] = set()  # trees btc exported from an imported .bt file
        self.foreign_names: set[str] = set()  # node types imported as btc has no word for them
        # per node type, once the files are read (issue 13: per-element work stays cheap)
        self.kinds: dict[tuple[str, str | None], str] = {}
        self.bt_names: dict[str, str] = {}

    # -- files ---------------------------------------------------------------------------------

    def load_text(self, text: str, filename: str | None, folder: Path | None, top: bool) -> None:
        refusal = None
        if top:
            self.root = os.fspath(folder or ".")
        elif filename is not None:
            refusal = quote_refusal(filename, within=self.root, kinds=(".xml",))
        source = _Source(text, filename, show=top, refusal=refusal)
        root, tree_depth, comments = source.parse()
        self.max_depth = max(self.max_depth, tree_depth)
        if root.tag != "root":
            # an included file that is no tree file is not quoted, not even its tag
            found = f", found <{_shown(root.tag)}>" if top else ""
            raise source.error(f"expected a <root> element{found}", root)
        source.show = True
        version = root.attrs.get("BTCPP_format", "3")
        if version not in ("3", "4"):
            raise source.error(f'BTCPP_format="{version}" is not supported (3 or 4)', root)
        if top:
            self.main = root.attrs.get("main_tree_to_execute")
            if self.main is None:
                # BehaviorTree.CPP runs the file's only <BehaviorTree ID> even when included
                # files add more (BehaviorTree.CPP 4.x, src/bt_factory.cpp, detectMainTreeId).
                own = [e for e in root.children if e.tag == "BehaviorTree"]
                if len(own) == 1 and "ID" in own[0].attrs:
                    self.main = own[0].attrs["ID"]
            for _, text in comments:
                m = _IMPORT_COMMENT.match(text)
                if m is not None:
                    name, path = m.groups()
                    if path is not None:
                        target = _comment_string(path)
                        if target is None:
                            raise source.error(
                                f"the comment 'btc import \"{_shown(path)}\"' holds no file name"
                                " (a JSON string without control characters)",
                                root,
                            )
                        self.imports.append(Import(target, True))
                    else:
                        self.imports.append(Import(name))
        unnamed = [e for e in root.children if e.tag == "BehaviorTree" and "ID" not in e.attrs]
        from_import = {i for i, text in comments if _FROM_COMMENT.match(text)}
        for index, element in enumerate(root.children):
            if element.tag == "BehaviorTree" and index in from_import and top:
                self.hidden.add(element.attrs.get("ID", ""))
            if element.tag == "include":
                self.include(element, source, folder)
            elif element.tag == "BehaviorTree":
                self.add_tree(element, source, single=len(unnamed) == 1 and len(root.children) == 1)
            elif element.tag == "TreeNodesModel":
                self.read_model(element, source)
            else:
                raise source.error(
                    f"unexpected <{element.tag}> in <root> (expected <BehaviorTree>, <include> or"
                    " <TreeNodesModel>)",
                    element,
                )

    def include(self, element: _Element, source: _Source, folder: Path | None) -> None:
        if "ros_pkg" in element.attrs:
            raise source.error("<include ros_pkg=...> needs ROS; give a plain path", element)
        path = element.attrs.get("path")
        if not path:
            raise source.error('<include> needs a path="..." attribute', element)
        full = (folder or Path(".")) / path
        key = os.path.abspath(full)
        if key in self.loading:
            raise source.error(
                f"{path} includes itself (through {' -> '.join(self.loading)})", element
            )
        try:
            text = _read_include(full)
        except BTError as e:
            raise source.error(f"cannot include {path}: {e.message}", element) from None
        self.loading.append(key)
        try:
            self.load_text(text, os.fspath(full), full.parent, top=False)
        finally:
            self.loading.pop()

    def add_tree(self, element: _Element, source: _Source, single: bool) -> None:
        name = element.attrs.get("ID")
        if name is None:
            if not single:
                raise source.error('<BehaviorTree> needs an ID="..." attribute', element)
            name = "main"
        if name in self.trees:
            raise source.error(f'a second <BehaviorTree ID="{name}">', element)
        if len(element.children) != 1:
            raise source.error(
                f'<BehaviorTree ID="{name}"> must have exactly one child node, it has'
                f" {len(element.children)}",
                element,
            )
        self.trees[name] = _TreeSource(element, source)
        self.collect_usage(element.children[0], source)

    def read_model(self, element: _Element, source: _Source) -> None:
        for node in element.children:
            kind = _MODEL_TAGS.get(node.tag)
            if kind is None:
                raise source.error(f"unexpected <{node.tag}> in <TreeNodesModel>", node)
            node_id = node.attrs.get("ID")
            if not node_id:
                raise source.error(f'<{node.tag}> needs an ID="..." attribute', node)
            ports = []
            for p in node.children:
                direction = _PORT_TAGS.get(p.tag)
                if direction is None:
                    continue  # <description>, <metadata>: not ports
                if "name" not in p.attrs:
                    raise source.error(f'<{p.tag}> needs a name="..." attribute', p)
                port = Port(p.attrs["name"], direction, p.attrs.get("type"), p.attrs.get("default"))
                problem = _port_problem(port)
                if problem is not None:
                    raise source.error(problem, p)
                ports.append(port)
            self.models[node_id] = NodeModel(kind, ports)

    def collect_usage(self, element: _Element, source: _Source) -> None:
        stack = [element]
        while stack:
            e = stack.pop()
            e.source = source
            name = self.type_of(e)
            self.usage.setdefault(name, []).append(e)
            # how many children its instances have, for kind_of (kept per name, so telling
            # the kind of every node is linear in the file, issue 13)
            self.child_counts.setdefault(name, set()).add(min(len(e.children), 2))
            stack.extend(e.children)

    def source_of(self, e: _Element) -> _Source:
        if e.source is not None:
            return e.source
        return next(iter(self.trees.values())).source

    @staticmethod
    def type_of(e: _Element) -> str:
        if e.tag in ("Action", "Condition", "Control", "Decorator") and "ID" in e.attrs:
            return e.attrs["ID"]
        return e.tag

    # -- kinds and ports of the node types btc has no word for --------------------------------

    def kind_of(self, name: str, explicit: str | None) -> str:
        """The kind of node type ``name`` (``explicit``: the tag of ``<Action ID=name>`` and
        the like), computed once per type: the models and usage are complete by then."""
        key = (name, explicit)
        kind = self.kinds.get(key)
        if kind is None:
            kind = self.kinds[key] = self._kind_of(name, explicit)
        return kind

    def _kind_of(self, name: str, explicit: str | None) -> str:
        if name in self.models:
            return self.models[name].kind
        if explicit in ("Action", "Condition", "Control", "Decorator"):
            return explicit.lower()
        if name == "Parallel":
            return "control"
        if name in _DECORATOR_MAP:
            return "decorator"
        if name in _BUILTIN_KINDS:
            return _BUILTIN_KINDS[name]
        counts = self.child_counts.get(name, set())
        if 2 in counts:  # counts are capped at 2 (collect_usage)
            return "control"
        if 1 in counts:
            return "decorator"
        return "action"

    def ports_of(self, name: str) -> list[Port]:
        """The ports of a node type: the model's, then any others its instances use."""
        ports = list(self.models[name].ports) if name in self.models else []
        known = {p.name for p in ports}
        for e in self.usage.get(name, ()):
            for attr in e.attrs:
                if _is_port(attr) and attr not in known:
                    problem = _port_problem(Port(attr))
                    if problem is not None:
                        raise self.source_of(e).error(problem, e)
                    ports.append(Port(attr))
                    known.add(attr)
        return ports

    def used_models(self) -> dict[str, NodeModel]:
        """The models worth keeping as directives: every node type whose kind or port names
        btc could not otherwise recover."""
        out: dict[str, NodeModel] = {}
        for name, instances in self.usage.items():
            if name in ("SubTree", "SubTreePlus"):
                continue
            explicit = instances[0].tag if instances[0].tag != name else None
            kind = self.kind_of(name, explicit)
            ports = self.ports_of(name)
            if kind == "action" and not ports:
                continue
            out[name] = NodeModel(kind, ports)
        for name, instances in self.usage.items():
            if name not in ("SubTree", "SubTreePlus"):
                continue
            for e in instances:
                tree = e.attrs.get("ID", "")
                declared = self.models.get(tree)
                if declared is not None and declared.kind == "subtree":
                    out.setdefault(tree, NodeModel("subtree", list(declared.ports)))
                ports = [Port(a) for a in e.attrs if _is_port(a)]
                for port in ports:
                    problem = _port_problem(port)
                    if problem is not None:
                        raise self.source_of(e).error(problem, e)
                if ports and tree not in out:
                    out[tree] = NodeModel("subtree", ports)
                elif ports:
                    known = {p.name for p in out[tree].ports}
                    out[tree].ports.extend(p for p in ports if p.name not in known)
        for name, declared in self.models.items():
            # a declared SubTree model names a tree's ports even when no SubTree refers to it
            if declared.kind == "subtree" and name in self.trees and declared.ports:
                out.setdefault(name, NodeModel("subtree", list(declared.ports)))
        return dict(sorted(out.items()))

    # -- elements to nodes ---------------------------------------------------------------------

    def build(self) -> Module:
        if not self.trees:
            raise BTXMLError("the file has no <BehaviorTree>")
        self.kinds.clear()  # every file is read: kinds are final now
        self.models_for_args = self.used_models()
        self.check_references()
        main = self.main
        # The tree to execute is the file's own, whatever comment precedes it.
        self.hidden.discard(main)
        names = [n for n in self.trees if n not in self.hidden]
        if not names:
            first = next(iter(self.trees.values()))
            raise first.source.error(
                "every <BehaviorTree> here follows a <!-- btc from ... --> comment (trees btc"
                " exported from imported .bt files): there is no tree of this file to convert",
                first.element,
            )
        if main is not None:
            if main not in self.trees:
                first = next(iter(self.trees.values()))
                raise first.source.error(
                    f'main_tree_to_execute="{main}" names no <BehaviorTree>', None
                )
            # btc's root is the tree called main, else the first: move the main tree to the
            # front only when that rule would not already pick it.
            if main != "main" and names[0] != main:
                names.remove(main)
                names.insert(0, main)
        trees = []
        for name in names:
            ts = self.trees[name]
            body = self.node(ts.element.children[0], ts.source)
            trees.append(TreeDef(bt_name(name), body, self.params_of(name)))
        kept = {
            bt_name(name): model
            for name, model in self.models_for_args.items()
            if _builtin_kind(name) is None or name in self.foreign_names
        }
        lines = directive_lines(kept)
        comments = [Comment(i + 1, 1, line) for i, line in enumerate(lines)]
        return Module(self.imports, trees, comments=comments)

    def params_of(self, tree: str) -> list[str]:
        """The parameters of tree ``tree``: the ports its SubTrees remap (and TreeNodesModel
        declares), in order; BehaviorTree.CPP's SubTree remapping is btc's tree parameters
        (docs/language.md, "Blackboard and ports")."""
        model = self.models_for_args.get(tree)
        if model is None or model.kind != "subtree" or tree == self.main:
            return []
        return [bt_name(p.name) for p in model.ports]

    def check_references(self) -> None:
        """Every SubTree names a tree, and no tree reaches itself (BehaviorTree.CPP would
        expand it forever)."""
        refs: dict[str, list[tuple[str, _Element, _Source]]] = {}
        for name, ts in self.trees.items():
            stack = [ts.element]
            while stack:
                e = stack.pop()
                if e.tag in ("SubTree", "SubTreePlus"):
                    target = e.attrs.get("ID")
                    if not target:
                        raise ts.source.error(f'<{e.tag}> needs an ID="..." attribute', e)
                    if target not in self.trees:
                        known = ", ".join(self.trees)
                        raise ts.source.error(
                            f'no <BehaviorTree ID="{target}"> for this <{e.tag}> (trees: {known})',
                            e,
                        )
                    refs.setdefault(name, []).append((target, e, ts.source))
                stack.extend(reversed(e.children))
        state: dict[str, int] = {}  # 1 on the path, 2 done

        for start in self.trees:
            if state.get(start):
                continue
            path: list[str] = [start]
            iters = [iter(refs.get(start, ()))]
            state[start] = 1
            while iters:
                step = next(iters[-1], None)
                if step is None:
                    state[path.pop()] = 2
                    iters.pop()
                    continue
                target, e, source = step
                if state.get(target) == 1:
                    cycle = path[path.index(target) :] + [target]
                    raise source.error(f"recursive subtrees: {' -> '.join(cycle)}", e)
                if not state.get(target):
                    state[target] = 1
                    path.append(target)
                    iters.append(iter(refs.get(target, ())))

    def args_of(self, e: _Element, name: str, source: _Source) -> tuple[Value, ...]:
        model = self.models_for_args.get(name)
        ports = model.ports if model is not None else [Port(a) for a in e.attrs if _is_port(a)]
        present = [i for i, p in enumerate(ports) if p.name in e.attrs]
        subtree = model is not None and model.kind == "subtree"
        if subtree and ports:
            present = [len(ports) - 1]  # a reference binds every parameter of its tree
        if not present:
            return ()
        args: list[Value] = []
        for p in ports[: present[-1] + 1]:
            if subtree and e.attrs.get(p.name) == "{=}" and NAME_PATTERN.match(p.name):
                # BehaviorTree.CPP's shorthand for the caller's key of the port's name
                # (src/xml_parsing.cpp: "{=}" -> "{port}")
                args.append(Ref(p.name))
            elif p.name in e.attrs:
                args.append(port_value(e.attrs[p.name], p.type))
            elif p.default is not None:  # positional arguments cannot skip a port
                args.append(port_value(p.default, p.type))
            elif subtree and NAME_PATTERN.match(p.name):
                # a port this SubTree does not remap: the caller's key of that name, which
                # is what BehaviorTree.CPP's _autoremap does (btc shares unremapped keys)
                args.append(Ref(p.name))
            else:
                args.append("")
        for p, a in zip(ports, args, strict=False):
            if isinstance(a, Ref) and a.key in KEYWORDS:
                raise self.keyword_key(e, p.name, a.key, source)
        return tuple(args)

    @staticmethod
    def keyword_key(e: _Element, port: str, key: str, source: _Source) -> BTXMLError:
        """The error for a blackboard key that is a ``.bt`` keyword (``{sequence}``): ``.bt``
        has no way to write it, so it is refused at the attribute that gives it (or at the
        element, for a key implied by a SubTree's port name)."""
        line, column = _attribute_position(source.text, e, port)
        return BTXMLError(
            source._said(
                f"{port}=\"{e.attrs.get(port, '{' + key + '}')}\": the blackboard key '{key}'"
                " is a .bt keyword, which .bt"
                " cannot write as a key; rename the key (e.g. {" + key + "_})"
            ),
            filename=source.filename,
            line=line,
            column=column,
            source=source.excerpt_source,
        )

    def node(self, e: _Element, source: _Source) -> Node:
        """The btc node of element ``e``.  Iterative: :meth:`build_node` yields each child
        element and is sent its node back, so no depth overflows the stack."""
        stack = [self.build_node(e, source)]
        value: Node | None = None
        while True:
            try:
                child = stack[-1].send(value)
            except StopIteration as done:
                stack.pop()
                if not stack:
                    return done.value
                value = done.value
                continue
            stack.append(self.build_node(child, source))
            value = None

    def children_of(self, e: _Element) -> Generator[_Element, Node, list[Node]]:
        children = []
        for c in e.children:
            children.append((yield c))
        return children

    def build_node(self, e: _Element, source: _Source) -> _Build:
        attrs = e.attrs
        reserved = [(k, v) for k, v in attrs.items() if k[0] == "_"] if attrs else None
        if reserved:
            # <X _skipIf="c"> is the decorator _skipIf("c") over X: kept, never a port, and
            # written back as the attribute (the checker refuses what btc cannot run).
            plain = {k: v for k, v in e.attrs.items() if not k.startswith("_")}
            node = yield _Element(e.tag, plain, e.line, e.column, e.children)
            for k, v in reversed(reserved):
                # BehaviorTree.CPP 3's __autoremap is 4's _autoremap (btc writes format 4)
                k = "_autoremap" if k == "__autoremap" else k
                node = Decorator(bt_name(k), (v,), node)
            return node
        tag = e.tag
        if tag in ("Action", "Condition", "Control", "Decorator"):
            if not e.attrs.get("ID"):
                raise source.error(f'<{tag}> needs an ID="..." attribute (not empty)', e)
            name = e.attrs["ID"]
            builtin_kind = "Decorator" if name in _DECORATOR_MAP else "Control"
            if name in (_NATIVE_MAPPED | {"Parallel"}) and tag == builtin_kind:
                tag = name  # <Control ID="Sequence">: the explicit form of a built-in
            else:
                return (yield from self.foreign(e, name, source))
        children = yield from self.children_of(e)
        if tag in ("SubTree", "SubTreePlus"):
            if children:
                raise source.error(f"<{tag}> cannot have child nodes", e)
            name = e.attrs["ID"]
            return Leaf(bt_name(name), self.args_of(e, name, source))
        if tag in ("Sequence", "SequenceStar", "ReactiveSequence"):
            return Sequence(children, memory=tag != "ReactiveSequence")
        if tag in ("Fallback", "ReactiveFallback"):
            return Fallback(children, memory=tag == "Fallback")
        if tag == "BtcParallel":  # btc's own parallel, as btc writes it
            m = _as_int(e.attrs.get("success_count", ""))
            if m is not None and set(e.attrs) <= {"success_count", "name"}:
                return Parallel(m, children)
            return self.foreign_built(e, tag, source, children)
        if tag == "Parallel":
            parallel = self.parallel(e, children, source)
            if parallel is not None:
                return parallel
            return self.foreign_built(e, tag, source, children)
        if tag in _DECORATOR_MAP:
            btc_name, count_port = _DECORATOR_MAP[tag]
            if len(children) != 1:
                raise source.error(
                    f"the decorator <{tag}> must have exactly one child, it has {len(children)}",
                    e,
                )
            if count_port is None:
                return Decorator(btc_name, (), children[0])
            count = _as_int(e.attrs.get(count_port, ""))
            # -1 is "forever" in BehaviorTree.CPP's Repeat and RetryUntilSuccessful only
            if count is None or count < 1 and not (count == -1 and btc_name.endswith("*")):
                # e.g. num_cycles="{n}": keep the port
                return self.foreign_built(e, tag, source, children)
            return Decorator(btc_name, (count,), children[0])
        return self.foreign_built(e, tag, source, children)

    def parallel(self, e: _Element, children: list[Node], source: _Source) -> Parallel | None:
        n = len(children)
        if "threshold" in e.attrs:  # BehaviorTree.CPP 3
            m = _as_int(e.attrs["threshold"])
            return (
                Parallel(m, children)
                if m is not None and set(e.attrs) <= {"threshold", "name"}
                else None
            )
        success = _as_int(e.attrs.get("success_count", "-1"))
        failure = _as_int(e.attrs.get("failure_count", "1"))
        if success is None or failure is None:
            return None
        # Negative counts count from the end: -1 means all N children (ParallelNode, v4).
        m = success if success >= 0 else n + success + 1
        f = failure if failure >= 0 else n + failure + 1
        if f != n - m + 1:
            return None
        return Parallel(m, children, memory=True)

    def foreign(self, e: _Element, name: str, source: _Source) -> _Build:
        """A node type btc has no word for, kept with its name and ports."""
        explicit = e.tag if e.tag != name else None
        kind = self.kind_of(name, explicit)
        if kind == "decorator" and len(e.children) != 1:
            raise source.error(
                f"the decorator <{name}> must have exactly one child, it has {len(e.children)}",
                e,
            )
        if kind not in ("control", "decorator") and e.children:
            raise source.error(f"the {kind} <{name}> cannot have child nodes", e)
        children = yield from self.children_of(e)
        return self.foreign_built(e, name, source, children)

    def foreign_built(self, e: _Element, name: str, source: _Source, children: list[Node]) -> Node:
        """:meth:`foreign` once the children are built."""
        explicit = e.tag if e.tag != name else None
        kind = self.kind_of(name, explicit)
        args = self.args_of(e, name, source)
        self.foreign_names.add(name)
        btc_name = self.bt_names.get(name)
        if btc_name is None:
            btc_name = self.bt_names[name] = bt_name(name)
        if kind == "control":
            return Decorator(btc_name, args, Sequence(children))
        if kind == "decorator":
            if len(children) != 1:
                raise source.error(
                    f"the decorator <{name}> must have exactly one child, it has {len(children)}",
                    e,
                )
            return Decorator(btc_name, args, children[0])
        if children:
            raise source.error(f"the {kind} <{name}> cannot have child nodes", e)
        return Leaf(btc_name, args)


#: What :meth:`_Importer.build_node` is: it yields child elements and is sent their nodes.
_Build = Generator[_Element, Node, Node]


_TAG_START = re.compile(r"<[^\s/>]+")
_ATTRIBUTE = re.compile(r"""\s+([^\s=/>]+)\s*=\s*(?:"[^"]*"|'[^']*')""")


def _attribute_position(text: str, e: _Element, name: str) -> tuple[int, int]:
    """1-based (line, column) of the attribute ``name`` of element ``e`` in ``text`` (expat
    gives only the element's position), or the element's own if it is not found there."""
    index = 0
    for _ in range(e.line - 1):
        index = text.find("\n", index) + 1
        if index == 0:
            return e.line, e.column
    index += e.column - 1
    tag = _TAG_START.match(text, index)
    if tag is None:
        return e.line, e.column
    index = tag.end()
    while (m := _ATTRIBUTE.match(text, index)) is not None:
        if m.group(1) == name:
            at = m.start(1)
            return text.count("\n", 0, at) + 1, at - (text.rfind("\n", 0, at) + 1) + 1
        index = m.end()
    return e.line, e.column


def from_xml(
    text: str, filename: str | None = None, *, base_path: str | os.PathLike | None = None
) -> Module:
    """The module of a BehaviorTree.CPP XML text; ``<include path>`` is relative to
    ``base_path`` (default: the folder of ``filename``)."""
    folder = (
        Path(base_path) if base_path is not None else (Path(filename).parent if filename else None)
    )
    importer = _Importer()
    if filename:
        importer.loading.append(os.path.abspath(filename))
    with gc_paused():
        importer.load_text(text, filename, folder, top=True)
        module = importer.build()  # iterative: any depth
    return Module(module.imports, module.trees, comments=module.comments, filename=filename)


def load_xml(path: str | os.PathLike) -> Module:
    """The module of a BehaviorTree.CPP XML file."""
    return from_xml(read_text(path), os.fspath(path))
