"""JSON text both ways without recursion proportional to nesting (issue 13).

Python's ``json`` module recurses once per level of nesting, in C, both ways: ``json.loads``
and ``json.dumps`` of a tree 10,000 levels deep (20,000 nested objects and arrays) exceed
Python's default recursion limit.  :func:`dumps` and :func:`loads` give exactly what
``json.dumps(data, indent=indent, ensure_ascii=False, allow_nan=False)`` and
``json.loads(text)`` give -- the same text, the same values, the same
:class:`json.JSONDecodeError` message and position -- at any depth, on the calling thread:

* shallow data (at most :data:`SHALLOW` levels of nesting) goes straight to ``json``, which is
  fast and needs little stack at that depth;
* deeper data is written and read from an explicit stack.  The reader handles objects and
  arrays itself and leaves every scalar (string, number, ``true``...) and every key to the
  ``json`` module's own scanner (``JSONDecoder.scan_once`` and ``scanstring``, in C), following
  the C decoder's steps (CPython Modules/_json.c, ``_parse_object_unicode`` and
  ``_parse_array_unicode``) so that errors come at the same place with the same words.

How deep text is, is found by counting brackets outside strings; the count is never below the
depth ``json.loads`` would reach, even in malformed text (a string is matched as ``json`` reads
one, up to where ``json`` would stop at an error).
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from itertools import accumulate
from json.decoder import scanstring
from json.encoder import encode_basestring
from typing import Any

__all__ = ["dumps", "loads", "nesting", "SHALLOW"]

#: Nesting (objects and arrays inside each other) up to which the ``json`` module is used as it
#: is: its C code takes one level of Python's recursion limit (1,000 by default) per level and
#: a few hundred bytes of C stack, so 200 levels leave room for the caller even on a thread with
#: a 256 KB stack (tests/language/test_no_recursion.py runs every command on one).
SHALLOW = 200

_WS = re.compile(r"[ \t\n\r]*")
#: What is not a bracket outside strings: a string as far as it goes (the unrolled form of
#: "(?:[^"\\]|\\.)*", with the closing quote optional: an unterminated string runs to the end,
#: where json.loads stops too), or a run of other characters.  One pass, no backtracking.
_NOT_BRACKET = re.compile(r'"[^"\\]*(?:\\.[^"\\]*)*"?|[^\[\]{}"]+', re.DOTALL)
_STEP = {"[": 1, "{": 1, "]": -1, "}": -1}


def nesting(text: str) -> int:
    """An upper bound of how deep ``json.loads(text)`` would nest: the number of opening
    brackets when that is at most :data:`SHALLOW`, else the deepest run of open brackets
    outside strings (exact for valid JSON)."""
    opened = text.count("[") + text.count("{")
    if opened <= SHALLOW:
        return opened  # no deeper than the brackets opened (the common case: no regex pass)
    skeleton = _NOT_BRACKET.sub("", text)
    return max(max(accumulate(map(_STEP.__getitem__, skeleton)), default=0), 0)


# ---------------------------------------------------------------------------------------------
# Writing


def _float(value: float) -> str:
    if value != value or value in (float("inf"), float("-inf")):
        # json.dumps(allow_nan=False)'s words
        raise ValueError("Out of range float values are not JSON compliant: " + repr(value))
    return float.__repr__(value)


def _scalar(value: Any) -> str | None:
    """The JSON text of a scalar, as ``json.dumps`` writes it; None for a container."""
    if isinstance(value, str):
        return encode_basestring(value)
    if value is None:
        return "null"
    if value is True:
        return "true"
    if value is False:
        return "false"
    if isinstance(value, int):
        return int.__repr__(value)
    if isinstance(value, float):
        return _float(value)
    return None


_CONSTANT_KEYS = {True: '"true"', False: '"false"', None: '"null"'}


def _key(key: Any) -> str:
    """A dict key as ``json.dumps`` writes it (non-string keys become strings)."""
    if isinstance(key, str):
        return encode_basestring(key)
    if isinstance(key, float):
        return encode_basestring(_float(key))
    if key is True or key is False or key is None:
        return _CONSTANT_KEYS[key]
    if isinstance(key, int):
        return encode_basestring(int.__repr__(key))
    raise TypeError(f"keys must be str, int, float, bool or None, not {type(key).__name__}")


def dumps(data: Any, *, indent: int | str | None = None, depth: int | None = None) -> str:
    """``json.dumps(data, indent=indent, ensure_ascii=False, allow_nan=False)``, at any depth.

    ``depth``, when the caller knows it, is an upper bound of ``data``'s nesting: at most
    :data:`SHALLOW`, ``json.dumps`` writes it; unknown or deeper, the explicit-stack writer."""
    if depth is not None and depth <= SHALLOW:
        return json.dumps(data, indent=indent, ensure_ascii=False, allow_nan=False)
    return _dumps(data, indent)


def _dumps(data: Any, indent: int | str | None) -> str:
    if indent is None:
        item_sep, newline, step = ", ", "", ""
    else:
        step = " " * indent if isinstance(indent, int) else indent
        item_sep, newline = ",", "\n"
    out: list[str] = []
    write = out.append
    # A stack of values to write (with their level) and of literal text (level None).
    stack: list[tuple[Any, int | None]] = [(data, 0)]
    pop, push = stack.pop, stack.append
    while stack:
        value, level = pop()
        if level is None:
            write(value)
            continue
        text = _scalar(value)
        if text is not None:
            write(text)
            continue
        if isinstance(value, dict):
            if not value:
                write("{}")
                continue
            inner = level + 1
            pad = newline + step * inner if newline else ""
            push((newline + step * level + "}" if newline else "}", None))
            items = list(value.items())
            for i in range(len(items) - 1, -1, -1):
                key, item = items[i]
                push((item, inner))
                push(((item_sep if i else "{") + pad + _key(key) + ": ", None))
        elif isinstance(value, list | tuple):
            if not value:
                write("[]")
                continue
            inner = level + 1
            pad = newline + step * inner if newline else ""
            push((newline + step * level + "]" if newline else "]", None))
            for i in range(len(value) - 1, -1, -1):
                push((value[i], inner))
                push(((item_sep if i else "[") + pad, None))
        else:
            raise TypeError(f"Object of type {type(value).__name__} is not JSON serializable")
    return "".join(out)


# ---------------------------------------------------------------------------------------------
# Reading


def loads(text: str, *, parse_constant: Callable[[str], Any] | None = None) -> Any:
    """``json.loads(text, parse_constant=parse_constant)``, at any depth."""
    if nesting(text) <= SHALLOW:
        if parse_constant is None:
            return json.loads(text)
        return json.loads(text, parse_constant=parse_constant)
    return _loads(text, parse_constant)


def _loads(text: str, parse_constant: Callable[[str], Any] | None = None) -> Any:
    """The explicit-stack reader (json.decoder.JSONDecoder.decode's steps around it)."""
    if text.startswith("\ufeff"):
        raise json.JSONDecodeError("Unexpected UTF-8 BOM (decode using utf-8-sig)", text, 0)
    decoder = json.JSONDecoder(parse_constant=parse_constant)
    value, end = _value(text, _WS.match(text, 0).end(), decoder.scan_once, decoder.strict)
    end = _WS.match(text, end).end()
    if end != len(text):
        raise json.JSONDecodeError("Extra data", text, end)
    return value


def _value(s: str, idx: int, scan_once: Callable, strict: bool) -> tuple[Any, int]:
    """The value starting at ``s[idx]`` and the index after it.

    A stack of the open containers: ``[container, key]`` (key None for an array).  Each turn
    reads one value at ``idx``: a scalar (through ``scan_once``) or the start of a container;
    then, while a container is open, the delimiter after the value, closing containers as
    their brackets come."""
    ws = _WS.match
    error = json.JSONDecodeError
    stack: list[list[Any]] = []
    n = len(s)
    while True:
        # A value at idx (whitespace before it already skipped).
        char = s[idx : idx + 1]
        if char == "{":
            idx = ws(s, idx + 1).end()
            if s[idx : idx + 1] == "}":
                value: Any = {}
                idx += 1
            else:
                if s[idx : idx + 1] != '"':
                    raise error("Expecting property name enclosed in double quotes", s, idx)
                key, idx = scanstring(s, idx + 1, strict)
                idx = ws(s, idx).end()
                if s[idx : idx + 1] != ":":
                    raise error("Expecting ':' delimiter", s, idx)
                stack.append([{}, key])
                idx = ws(s, idx + 1).end()
                continue
        elif char == "[":
            idx = ws(s, idx + 1).end()
            if s[idx : idx + 1] == "]":
                value = []
                idx += 1
            else:
                stack.append([[], None])
                continue
        else:
            try:
                value, idx = scan_once(s, idx)
            except StopIteration as err:
                raise error("Expecting value", s, err.value) from None
        # The value is complete: store it, then read delimiters until the next value.
        while True:
            if not stack:
                return value, idx
            top = stack[-1]
            container, key = top
            if key is None:
                container.append(value)
                close = "]"
            else:
                container[key] = value
                close = "}"
            idx = ws(s, idx).end()
            char = s[idx] if idx < n else ""
            if char == close:
                stack.pop()
                value = container
                idx += 1
                continue
            if char != ",":
                raise error("Expecting ',' delimiter", s, idx)
            idx = ws(s, idx + 1).end()
            if key is not None:
                if s[idx : idx + 1] != '"':
                    raise error("Expecting property name enclosed in double quotes", s, idx)
                key, idx = scanstring(s, idx + 1, strict)
                idx = ws(s, idx).end()
                if s[idx : idx + 1] != ":":
                    raise error("Expecting ':' delimiter", s, idx)
                top[1] = key
                idx = ws(s, idx + 1).end()
            break
