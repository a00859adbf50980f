"""Names: any BehaviorTree.CPP XML ID as a ``.bt`` name, and back (docs/formats.md)."""

from __future__ import annotations

import re

# ---------------------------------------------------------------------------------------------
# Names: any XML ID as a .bt name, and back

# The .bt name rule (grammar/bt.lark, NAME) and its keywords (btc/formatter.py).
_BT_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_BT_KEYWORDS = frozenset(
    {"tree", "import", "sequence", "fallback", "selector", "parallel", "true", "false"}
)
#: Mangled names start with this; an XML ID that starts with it is mangled too, so that
#: every .bt name reads back as one XML ID.
MANGLE_PREFIX = "__x"
_ESCAPE = re.compile(r"_(_|[0-9a-f]+_)")


def bt_name(xml_id: str) -> str:
    """The .bt name of the XML ID ``xml_id``: itself when it is a .bt name (grammar/bt.lark)
    that is no keyword and does not start with ``__x``; else ``__x`` followed by the ID with
    ``_`` doubled and every character other than an ASCII letter or digit written as ``_``,
    its code point in lower-case hex, ``_`` (``Main Tree`` -> ``__xMain_20_Tree``, ``''`` ->
    ``__x``).  :func:`xml_id` undoes it."""
    if (
        _BT_NAME.match(xml_id)
        and xml_id not in _BT_KEYWORDS
        and not xml_id.startswith(MANGLE_PREFIX)
    ):
        return xml_id
    body = []
    for ch in xml_id:
        if ch == "_":
            body.append("__")
        elif ch.isascii() and ch.isalnum():
            body.append(ch)
        else:
            body.append(f"_{ord(ch):x}_")
    return MANGLE_PREFIX + "".join(body)


def xml_id(name: str) -> str:
    """The XML ID of the .bt name ``name`` (the inverse of :func:`bt_name`)."""
    if not name.startswith(MANGLE_PREFIX):
        return name
    body = name[len(MANGLE_PREFIX) :]
    out, i = [], 0
    while i < len(body):
        if body[i] != "_":
            out.append(body[i])
            i += 1
            continue
        m = _ESCAPE.match(body, i)
        if m is None:  # not written by bt_name: keep it as it is
            return name
        out.append("_" if m.group(1) == "_" else chr(int(m.group(1)[:-1], 16)))
        i = m.end()
    return "".join(out)


# XML 1.0 names (a simplification that is never too loose: letters, digits, _ . - and
# non-ASCII word characters, not starting with a digit, '.' or '-'); other IDs are written in
# the explicit form <Action ID="...">.
_XML_TAG = re.compile(r"[^\W\d][\w.-]*\Z")


def is_attribute_decorator(name: str) -> bool:
    """Whether the .bt decorator ``name`` stands for a ``_`` attribute of its child's XML
    element (``_skipIf("x") a`` is ``<a _skipIf="x"/>``)."""
    return xml_id(name).startswith("_")
