"""BehaviorTree.CPP XML: export (format 4) and import (formats 3 and 4).

The mapping (DESIGN.md section 8; docs/formats.md has the full table):

==========================  ===========================================================
btc                         BehaviorTree.CPP
==========================  ===========================================================
``sequence`` / ``fallback``  ``ReactiveSequence`` / ``ReactiveFallback`` (memoryless)
``sequence*``/``fallback*``  ``Sequence`` / ``Fallback`` (v3 ``SequenceStar``; v4
                            ``SequenceWithMemory`` stays a foreign control)
``parallel*(m)`` over N     ``Parallel success_count="m" failure_count="N-m+1"``
``parallel(m)``              ``BtcParallel success_count="m"`` (custom, declared, with a warning)
``not``, ``force_success``  ``Inverter``, ``ForceSuccess``, ``ForceFailure``
``repeat*(n)``, ``retry*(n)`` ``Repeat num_cycles``, ``RetryUntilSuccessful num_attempts``
``repeat(n)``, ``retry(n)`` ``BtcRepeat``, ``BtcRetry`` (custom, declared, with a warning)
tree reference              ``SubTree ID`` (v3 ``SubTreePlus``); tree parameters are its ports
                            (``tree visit(place)`` / ``visit({goal})`` is
                            ``<SubTree ID="visit" place="{goal}"/>``)
leaf ``enemy(1, 0)``         ``<enemy dx="1" dy="0"/>``, ports named after the vocabulary's
                            parameters, else ``arg0``, ``arg1``, ...
==========================  ===========================================================

Arguments are port values in port order.  A port's text becomes an int, float or bool when the
``TreeNodesModel`` declares that type (or, undeclared, when the text is exactly how btc writes
that literal: ``1``, ``1.5``, ``true``), and a string otherwise, so the text survives
``xml -> bt -> xml`` unchanged.  Node types btc has no word for keep their name and ports: a leaf
stays a leaf, a decorator a decorator, and a control ``X`` with children becomes the decorator
``X`` over a ``sequence`` of them.  What btc would otherwise forget about them -- the kind, the
port names, directions and types -- is written as directive comments at the top of the ``.bt``
file (``# xml ComputePathToPose: action(goal: geometry_msgs::msg::PoseStamped, out path)``) and
read back on export.  BehaviorTree.CPP's ``_`` attributes (``_skipIf``, ``_onSuccess``,
``_autoremap``, ...) become the decorator ``_skipIf("text")`` over their node and are written
back as attributes (``_description`` and ``_autoremap`` run in btc, docs/formats.md); IDs that
are no ``.bt`` names are mangled reversibly (:func:`bt_name`).  Names, types and strings from
XML are checked or escaped before they reach ``.bt`` text (issue 13).

The reader uses :mod:`xml.parsers.expat` directly, so every element knows its line and column;
document type declarations with entities are refused, and external entities are never loaded.
Import and export are iterative (any depth) and linear in the size of the file.
"""

from __future__ import annotations

import json
import math
import os
import re
import stat
import warnings
from collections.abc import Callable, Generator, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from xml.parsers import expat
from xml.sax.saxutils import escape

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
    walk,
)
from btc.errors import BTError
from btc.files import read_text
from btc.kinds import vocabulary_entries
from btc.names import MANGLE_PREFIX, NAME_PATTERN, bt_name, xml_id  # noqa: F401 (re-exported)
from btc.vocabulary import Entry, Vocabulary

__all__ = [
    "BTXMLError",
    "BTXMLWarning",
    "Port",
    "NodeModel",
    "to_xml",
    "from_xml",
    "load_xml",
    "parse_directives",
    "directive_lines",
    "bt_name",
    "xml_id",
]


#: Nesting levels that are indented in exported XML; deeper levels stay at this indentation.
_MAX_INDENT = 100


class BTXMLError(BTError):
    """An XML file that is malformed or not a BehaviorTree.CPP tree btc can read."""


# ---------------------------------------------------------------------------------------------
# Node models: what BehaviorTree.CPP's TreeNodesModel says about a node type


@dataclass(frozen=True)
class Port:
    name: str
    direction: str = "input"  # input | output | inout
    type: str | None = None  # the C++ type name as written, e.g. "int", "std::string"
    default: str | None = None


@dataclass
class NodeModel:
    kind: str  # action | condition | control | decorator | subtree
    ports: list[Port] = field(default_factory=list)

    def port_names(self) -> list[str]:
        return [p.name for p in self.ports]


_MODEL_TAGS = {
    "Action": "action",
    "Condition": "condition",
    "Control": "control",
    "Decorator": "decorator",
    "SubTree": "subtree",
}
_PORT_TAGS = {"input_port": "input", "output_port": "output", "inout_port": "inout"}
_DIRECTION_WORDS = {"input": "", "output": "out ", "inout": "inout "}

# BehaviorTree.CPP's own node types btc has no word for: their kinds, so they import as the
# right kind of node without a TreeNodesModel (BehaviorTree.CPP 4.x, src/bt_factory.cpp).
_BUILTIN_KINDS: dict[str, str] = {
    **dict.fromkeys(
        # SequenceWithMemory yields after each child that succeeds at once and resumes at a
        # failed child: no btc sequence does that, so it is kept as BehaviorTree.CPP's own.
        [
            "ParallelAll",
            "IfThenElse",
            "WhileDoElse",
            "ManualSelector",
            "FallbackStar",
            "SequenceWithMemory",
        ],
        "control",
    ),
    **{f"Switch{i}": "control" for i in range(2, 7)},
    **dict.fromkeys(
        [
            "KeepRunningUntilFailure",
            "Delay",
            "Timeout",
            "RunOnce",
            "Precondition",
            "SkipUnlessUpdated",
            "WaitValueUpdate",
            "LoopInt",
            "LoopDouble",
            "LoopString",
            "LoopBool",
            "BlackboardCheckInt",
            "BlackboardCheckDouble",
            "BlackboardCheckString",
            "BlackboardCheckBool",
        ],
        "decorator",
    ),
    **dict.fromkeys(["ScriptCondition", "WasEntryUpdated"], "condition"),
    **dict.fromkeys(
        ["AlwaysSuccess", "AlwaysFailure", "Script", "SetBlackboard", "UnsetBlackboard", "Sleep"],
        "action",
    ),
}
# Tags btc maps to its own nodes; a leaf with such a name is written in the explicit form.
_NATIVE = {
    "Sequence",
    "ReactiveSequence",
    "SequenceStar",
    "Fallback",
    "ReactiveFallback",
    "Parallel",
    "Inverter",
    "ForceSuccess",
    "ForceFailure",
    "Repeat",
    "RetryUntilSuccessful",
    "RetryUntilSuccesful",
    "SubTree",
    "SubTreePlus",
    "BehaviorTree",
    "TreeNodesModel",
    "include",
    "root",
    *_MODEL_TAGS,
}
#: Attributes that are not ports: the instance name is dropped (btc nodes have none).
_NOT_PORTS = {"name", "ID"}

#: BehaviorTree.CPP 4's reserved attributes (src/xml_parsing.cpp; docs/formats.md): pre- and
#: post-conditions, _autoremap and _description.  Every attribute that starts with "_" is
#: reserved there; they import as the decorator ``_name("text")`` over their node.
RESERVED_ATTRIBUTES = (
    "_skipIf",
    "_successIf",
    "_failureIf",
    "_while",
    "_onSuccess",
    "_onFailure",
    "_onHalted",
    "_post",
    "_autoremap",
    "_description",
)


def _is_port(attr: str) -> bool:
    # "_" attributes are BehaviorTree.CPP's own (conditions, _autoremap): never ports
    return attr not in _NOT_PORTS and not attr.startswith("_")


def is_attribute_decorator(name: str) -> bool:
    """Whether the .bt decorator ``name`` stands for a ``_`` attribute of its child's XML
    element (``_skipIf("x") a`` is ``<a _skipIf="x"/>``)."""
    return xml_id(name).startswith("_")


_CPP_INT = {"int", "unsigned", "unsigned int", "long", "int64_t", "uint64_t", "int32_t", "size_t"}
_CPP_FLOAT = {"double", "float"}
_CPP_BOOL = {"bool"}
_CPP_STR = {"std::string", "string", "std::basic_string<char>", "BT::StringView"}

_INT_TEXT = re.compile(r"-?(0|[1-9][0-9]*)\Z")


def _cpp_type(value: Value) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "double"
    return "std::string"


def port_text(value: Value) -> str:
    """How a literal is written as a port value (floats as ``repr``, so they read back); a
    blackboard reference as BehaviorTree.CPP writes it, ``{key}``."""
    if isinstance(value, Ref):
        return "{" + value.key + "}"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    try:
        text = str(value)
    except ValueError:  # an int longer than Python writes (sys.get_int_max_str_digits)
        raise BTXMLError(f"an integer of {value.bit_length()} bits is too long to write") from None
    if _PORT_REF.match(text):
        raise BTXMLError(
            f"the string {text!r} would read back as a blackboard port in BehaviorTree.CPP"
        )
    bad = _NOT_XML.search(text)
    if bad is not None:
        raise BTXMLError(
            f"the string {text!r} holds the character U+{ord(bad.group()):04X}, which XML 1.0"
            " cannot carry"
        )
    return text


# Characters XML 1.0 cannot hold, even as character references (XML 1.0 section 2.2).
_NOT_XML = re.compile("[^\t\n\r\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


def _attr(text: str) -> str:
    """An attribute value in double quotes; line breaks and tabs as character references, so
    attribute-value normalisation (XML 1.0 section 3.3.3) does not turn them into spaces."""
    return '"' + escape(text, {'"': "&quot;", "\n": "&#10;", "\r": "&#13;", "\t": "&#9;"}) + '"'


def _json_string(text: str) -> str:
    return json.dumps(text, ensure_ascii=False)


def _comment_string(body: str) -> str | None:
    """The string of a JSON string body from a ``btc import`` / ``btc from`` comment, or None
    when it is no JSON string or holds a control character."""
    try:
        text = json.loads(f'"{body}"')
    except ValueError:
        return None
    if not text or any(not ch.isprintable() for ch in text):
        return None
    return text


def _comment_safe(text: str) -> str:
    # "--" cannot appear inside an XML comment.
    if "--" in text or _NOT_XML.search(text):
        raise BTXMLError(f"the import {text} cannot be written in an XML comment")
    return text


#: Digits of the longest integer read as an int (Python refuses to convert more than 4,300 by
#: default, sys.get_int_max_str_digits; longer digit strings stay strings).
MAX_INT_DIGITS = 4000


def _as_int(text: str) -> int | None:
    # Only the text btc itself writes ("-0" and "007" stay strings).
    if len(text) > MAX_INT_DIGITS or not _INT_TEXT.match(text) or text == "-0":
        return None
    return int(text)


def _as_float(text: str) -> float | None:
    if len(text) > 40:  # longer than any repr of a float
        return None
    try:
        value = float(text)
    except ValueError:
        return None
    # Only the text btc itself writes, so other spellings ("1.50") stay strings; "nan" and
    # "inf" too, as .bt has no literal for them (they stay the strings BehaviorTree.CPP parses).
    return value if repr(value) == text and math.isfinite(value) else None


def _as_bool(text: str) -> bool | None:
    return {"true": True, "false": False}.get(text)


#: A port value that is a blackboard reference, ``{key}`` (BehaviorTree.CPP 4).
_PORT_REF = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)\}\Z")


def port_value(text: str, cpp_type: str | None) -> Value:
    """A port's text as a literal: by the declared type, else by its spelling; ``{key}`` is a
    blackboard reference."""
    ref = _PORT_REF.match(text)
    if ref is not None:
        return Ref(ref.group(1))
    if cpp_type is not None:
        t = cpp_type.strip()
        if t in _CPP_STR:
            return text
        for names, reader in ((_CPP_INT, _as_int), (_CPP_FLOAT, _as_float), (_CPP_BOOL, _as_bool)):
            if t in names:
                value = reader(text)
                if value is not None:
                    return value
    for reader in (_as_int, _as_float, _as_bool):
        value = reader(text)
        if value is not None:
            return value
    return text


# ---------------------------------------------------------------------------------------------
# Names: any XML ID as a .bt name, and back (btc.names.bt_name / xml_id)

# XML 1.0 names (a simplification that is never too loose: letters, digits, _ . - and
# non-ASCII word characters, not starting with a digit, '.' or '-'); other IDs are written in
# the explicit form <Action ID="...">.
_XML_TAG = re.compile(r"[^\W\d][\w.-]*\Z")


# ---------------------------------------------------------------------------------------------
# Directive comments: the node models a .bt file keeps for the way back to XML

# btc's imports ride along in XML comments, which BehaviorTree.CPP ignores.
_IMPORT_COMMENT = re.compile(r'btc import (?:([A-Za-z_][A-Za-z0-9_]*)|"((?:[^"\\]|\\.)*)")\Z')

# Trees of imported .bt files are exported too (BehaviorTree.CPP needs them), marked so.
_FROM_COMMENT = re.compile(r'btc from "((?:[^"\\]|\\.)*)"\Z')

_DIRECTIVE = re.compile(
    r"#\s*xml\s+([A-Za-z_][A-Za-z0-9_]*)\s*:\s*"
    r"(action|condition|control|decorator|subtree)\s*\((.*)\)\s*\Z"
)
_PORT_SPEC = re.compile(r"(?:(in|out|inout)\s+)?([^\s:]+)\s*(?::\s*(.+))?\Z")


def _split_top(text: str) -> list[str]:
    """Split at commas outside ``<...>`` (C++ types such as ``std::map<int, int>``)."""
    parts, level, start = [], 0, 0
    for i, ch in enumerate(text):
        if ch == "<":
            level += 1
        elif ch == ">":
            level = max(0, level - 1)
        elif ch == "," and level == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return [p.strip() for p in parts if p.strip()]


def parse_directives(comments: Iterable[Comment | str]) -> dict[str, NodeModel]:
    """The node models in ``# xml NAME: KIND(PORTS)`` comments (other comments are ignored)."""
    models: dict[str, NodeModel] = {}
    for c in comments:
        text = c.text if isinstance(c, Comment) else c
        m = _DIRECTIVE.match(text.strip())
        if m is None:
            continue
        name, kind, spec = m.groups()
        ports = []
        for part in _split_top(spec):
            pm = _PORT_SPEC.match(part)
            if pm is None:
                continue
            word, port, cpp_type = pm.groups()
            direction = {"out": "output", "inout": "inout"}.get(word or "", "input")
            ports.append(Port(port, direction, cpp_type.strip() if cpp_type else None))
        models[name] = NodeModel(kind, ports)
    return models


#: A port name that survives a ``# xml`` directive (a little looser than BehaviorTree.CPP 4's
#: IsAllowedPortName, src/basic_types.cpp, which wants a letter first and refuses ".").
_PORT_NAME = re.compile(r"[^\W\d][\w.-]*\Z")
#: A C++ type name as TreeNodesModel writes one (``std::vector<std::string>``).
_PORT_TYPE = re.compile(r"[\w:<>,.*&\[\]() ]+\Z")


def _port_problem(port: Port) -> str | None:
    """Why ``port`` cannot be kept in a ``# xml`` directive (None when it can): every name and
    type from XML is checked, so no text of it can break out of the comment line (issue 13)."""
    if not _PORT_NAME.match(port.name):
        return f"the port name {_shown(port.name)!r} is no name (letters, digits, _ . -)"
    if port.type is not None:
        if not _PORT_TYPE.match(port.type) or port.type != port.type.strip():
            return (
                f"the port type {_shown(port.type)!r} is no C++ type name (letters, digits,"
                " spaces and _ : < > , . * & [ ] ( ))"
            )
        line = directive_lines({"x": NodeModel("action", [port])})
        back = parse_directives(line)["x"].ports
        if back != [Port(port.name, port.direction, port.type)]:
            return f"the port type {_shown(port.type)!r} cannot be kept in a .bt comment"
    return None


def directive_lines(models: Mapping[str, NodeModel]) -> list[str]:
    """``# xml ...`` comment lines for ``models`` (the inverse of :func:`parse_directives`)."""
    lines = []
    for name, model in models.items():
        ports = []
        for p in model.ports:
            text = _DIRECTION_WORDS.get(p.direction, "") + p.name
            if p.type:
                text += f": {p.type}"
            ports.append(text)
        lines.append(f"# xml {name}: {model.kind}({', '.join(ports)})")
    return lines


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

    def __init__(self, text: str, filename: str | None, *, show: bool = True) -> None:
        self.text = text
        self.filename = filename
        # Whether errors may quote the text: not for an included file until it is known to be
        # a BehaviorTree.CPP document (<include path="/etc/shadow"/> must not print a line).
        self.show = show

    @property
    def excerpt_source(self) -> str | None:
        return self.text if self.show else None

    def error(self, message: str, element: _Element | None = None) -> BTXMLError:
        return BTXMLError(
            message,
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
            element = _Element(
                tag, dict(attrs), parser.CurrentLineNumber, parser.CurrentColumnNumber + 1
            )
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
                f"malformed XML: {message}",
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
            message,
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


def _shown(text: str, limit: int = 60) -> str:
    """``text`` for an error message: printable, at most ``limit`` characters."""
    text = "".join(ch if ch.isprintable() else "?" for ch in text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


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
        self.imports: list[Import] = []
        self.hidden: set[str] = set()  # trees btc exported from an imported .bt file
        self.foreign_names: set[str] = set()  # node types imported as btc has no word for them

    # -- files ---------------------------------------------------------------------------------

    def load_text(self, text: str, filename: str | None, folder: Path | None, top: bool) -> None:
        source = _Source(text, filename, show=top)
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
        if any(c >= 2 for c in counts):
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
        return tuple(args)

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
        reserved = [(k, v) for k, v in e.attrs.items() if k.startswith("_")]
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
        btc_name = bt_name(name)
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

# btc decorators -> (XML tag, count port).  The starred forms are BehaviorTree.CPP's own nodes;
# btc's repeat and retry tick their child once per tick, which no BehaviorTree.CPP node does, so
# they are written as the custom nodes of _BTC_NODES.
_EXPORT_DECORATORS: dict[str, tuple[str, str | None]] = {
    "not": ("Inverter", None),
    "force_success": ("ForceSuccess", None),
    "force_failure": ("ForceFailure", None),
    "repeat*": ("Repeat", "num_cycles"),
    "retry*": ("RetryUntilSuccessful", "num_attempts"),
    "repeat": ("BtcRepeat", "num_cycles"),
    "retry": ("BtcRetry", "num_attempts"),
}
#: XML tag -> (btc decorator, count port): the inverse of _EXPORT_DECORATORS, and
#: BehaviorTree.CPP 3's spelling ``RetryUntilSuccesful``, read as its 4's.
_DECORATOR_MAP: dict[str, tuple[str, str | None]] = {
    tag: (name, port) for name, (tag, port) in _EXPORT_DECORATORS.items()
}
_DECORATOR_MAP["RetryUntilSuccesful"] = _DECORATOR_MAP["RetryUntilSuccessful"]
#: btc's own nodes as custom BehaviorTree.CPP nodes -> their one (int) port.  A reference
#: implementation of each is in bench/btcpp/driver.cpp.
_BTC_NODES = {"BtcParallel": "success_count", "BtcRepeat": "num_cycles", "BtcRetry": "num_attempts"}

_NATIVE_MAPPED = {
    "Sequence",
    "ReactiveSequence",
    "SequenceStar",
    "Fallback",
    "ReactiveFallback",
    "BtcParallel",
    *_DECORATOR_MAP,
}


def _builtin_kind(name: str) -> str | None:
    """The kind BehaviorTree.CPP gives its own node type ``name`` ("special" for the
    structural tags), or None when ``name`` is not one of its node types."""
    if name in _NATIVE_MAPPED and name not in _DECORATOR_MAP or name == "Parallel":
        return "control"
    if name in _DECORATOR_MAP:
        return "decorator"
    if name in _BUILTIN_KINDS:
        return _BUILTIN_KINDS[name]
    return "special" if name in _NATIVE else None


def _needs_explicit(name: str, kind: str) -> bool:
    """Whether a node of ours called ``name`` must be written ``<Kind ID="name">`` so that it
    is not read back as BehaviorTree.CPP's node type of the same name."""
    builtin = _builtin_kind(name)
    return builtin is not None and builtin != kind


def _a(kind: str) -> str:
    return ("an " if kind[0] in "aeiou" else "a ") + kind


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
    importer.load_text(text, filename, folder, top=True)
    module = importer.build()  # iterative: any depth
    return Module(module.imports, module.trees, comments=module.comments, filename=filename)


def load_xml(path: str | os.PathLike) -> Module:
    """The module of a BehaviorTree.CPP XML file."""
    return from_xml(read_text(path), os.fspath(path))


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
        elif name in self.entries:
            names = [p.name for p in self.entries[name].params]
        return names[:count] + [f"arg{i}" for i in range(len(names), count)]

    def ports(self, name: str, args: tuple[Value, ...]) -> str:
        return "".join(
            f" {p}={_attr(port_text(v))}"
            for p, v in zip(self.port_names(name, len(args)), args, strict=True)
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
        kind = kind if kind in ("action", "condition") else "action"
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
            entry = self.entries.get(name)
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


def _warn(message: str) -> None:
    warnings.warn(message, BTXMLWarning, stacklevel=4)


def to_xml(
    module: Module,
    vocabularies: Iterable[Vocabulary] = (),
    *,
    base_path: str | os.PathLike | None = None,
    warn: Callable[[str], None] | None = None,
) -> str:
    """BehaviorTree.CPP v4 XML for ``module`` (Groot2 opens it).

    btc nodes BehaviorTree.CPP has no node for (``parallel``, ``repeat``, ``retry``) are written
    as custom nodes declared in TreeNodesModel; ``warn`` (default: :func:`warnings.warn` with
    :class:`BTXMLWarning`) is told once per such node type."""
    if not isinstance(module, Module):
        raise TypeError("to_xml() takes a btc.ast.Module")
    if not module.trees:
        raise BTXMLError("there is no tree to export", filename=module.filename)
    base = os.fspath(base_path) if base_path else None
    return _Exporter(module, vocabularies, base, warn or _warn).document()
