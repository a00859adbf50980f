"""Directive comments: what a ``.bt`` file keeps for the way back to XML (``# xml NAME:
KIND(PORTS)`` node models), and the ``<!-- btc import ... -->`` / ``<!-- btc from ... -->``
comments that carry btc's imports through an XML file."""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Mapping

from btc.ast import Comment
from btc.convert.xml.model import _NOT_XML, BTXMLError, NodeModel, Port, _shown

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


_DIRECTION_WORDS = {"input": "", "output": "out ", "inout": "inout "}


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
