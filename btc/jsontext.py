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

Whether text is shallow is found from its brackets outside strings (:func:`shallow`, a few
passes in C), never wrongly so, even in malformed text.
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Callable
from json.decoder import scanstring
from json.encoder import encode_basestring
from typing import Any

__all__ = ["dumps", "loads", "decode", "shallow", "depth", "SHALLOW", "long_integer"]

#: Nesting (objects and arrays inside each other) up to which the ``json`` module is used as it
#: is: its C code takes one level of Python's recursion limit (1,000 by default) per level and
#: a few hundred bytes of C stack, so 200 levels leave room for the caller even on a thread with
#: a 256 KB stack (tests/language/test_no_recursion.py runs every command on one).
SHALLOW = 200

_WS = re.compile(r"[ \t\n\r]*")
_BLANK = frozenset(" \t\n\r")  # ("" is not in it, as it is in the string)
#: A backslash and the character it escapes (in UTF-8 bytes).
_ESCAPE = re.compile(rb"\\.", re.DOTALL)
#: Every byte but brackets and the double quote, deleted by bytes.translate.
_NOT_STRUCTURE = bytes(b for b in range(256) if b not in b'[]{}"')
#: Both kinds of bracket as one: how deep json nests does not depend on which.
_PARENS = bytes.maketrans(b"[]{}", b"()()")


def shallow(text: str) -> bool:
    """Whether ``json.loads(text)`` nests at most :data:`SHALLOW` levels deep; never true when
    it would nest deeper, even in malformed text.

    Linear, in C: when more than SHALLOW brackets open at all, escapes are dropped, then all but
    brackets and quotes, then what lies between quotes (strings), and innermost bracket pairs
    are peeled off SHALLOW times; an opening bracket left means deeper (or never closed).  Up
    to where ``json.loads`` would stop at an error, this skeleton is the one json reads."""
    if text.count("[") + text.count("{") <= SHALLOW:
        return True  # no deeper than the brackets opened (the common case)
    data = text.encode("utf-8", "surrogatepass")
    if b"\\" in data:
        data = _ESCAPE.sub(b"", data)
    outside = data.translate(None, _NOT_STRUCTURE).split(b'"')[::2]  # even pieces: not strings
    data = b"".join(outside).translate(_PARENS)
    for _ in range(SHALLOW):
        peeled = data.replace(b"()", b"")
        if len(peeled) == len(data):
            break
        data = peeled
    return b"(" not in data


def depth(data: Any) -> int:
    """How deeply ``data``'s dicts, lists and tuples nest (0 for a scalar), iteratively: the
    ``depth`` to give :func:`dumps` when data's shape is not known."""
    deepest = 0
    stack = [(data, 1)]
    while stack:
        value, level = stack.pop()
        if isinstance(value, dict):
            value = list(value.values())
        elif not isinstance(value, list | tuple):
            continue
        deepest = max(deepest, level)
        stack.extend((item, level + 1) for item in value)
    return deepest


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


def dumps(
    data: Any,
    *,
    indent: int | str | None = None,
    separators: tuple[str, str] | None = None,
    depth: int | None = None,
) -> str:
    """``json.dumps(data, indent=indent, separators=separators, ensure_ascii=False,
    allow_nan=False)``, at any depth.

    ``depth``, when the caller knows it, is an upper bound of ``data``'s nesting: at most
    :data:`SHALLOW`, ``json.dumps`` writes it; unknown or deeper, the explicit-stack writer."""
    if depth is not None and depth <= SHALLOW:
        return json.dumps(
            data, indent=indent, separators=separators, ensure_ascii=False, allow_nan=False
        )
    return _dumps(data, indent, separators)


def _dumps(data: Any, indent: int | str | None, separators: tuple[str, str] | None = None) -> str:
    if indent is None:
        item_sep, newline, step = ", ", "", ""
    else:
        step = " " * indent if isinstance(indent, int) else indent
        item_sep, newline = ",", "\n"
    key_sep = ": "
    if separators is not None:
        item_sep, key_sep = separators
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
                push(((item_sep if i else "{") + pad + _key(key) + key_sep, None))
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
    if shallow(text):
        if parse_constant is None:
            return json.loads(text)
        return json.loads(text, parse_constant=parse_constant)
    return _loads(text, parse_constant)


def _loads(
    text: str,
    parse_constant: Callable[[str], Any] | None = None,
    reached: list[int] | None = None,
) -> Any:
    """The explicit-stack reader (json.decoder.JSONDecoder.decode's steps around it).
    ``reached`` gets how deep the reading went (as deep as json.loads would), even when it
    fails."""
    if text.startswith("\ufeff"):
        raise json.JSONDecodeError("Unexpected UTF-8 BOM (decode using utf-8-sig)", text, 0)
    decoder = json.JSONDecoder(parse_constant=parse_constant)
    start = _WS.match(text, 0).end()
    value, end = _value(text, start, decoder.scan_once, decoder.strict, reached)
    end = _WS.match(text, end).end()
    if end != len(text):
        raise json.JSONDecodeError("Extra data", text, end)
    return value


def _property_name(s: str, idx: int, strict: bool) -> tuple[str, int]:
    """The property name at ``s[idx]``, its ``:`` and the blanks after it: the name and the
    index of its value (the C decoder's steps, with its messages)."""
    if s[idx : idx + 1] != '"':
        raise json.JSONDecodeError("Expecting property name enclosed in double quotes", s, idx)
    key, idx = scanstring(s, idx + 1, strict)
    if s[idx : idx + 1] in _BLANK:  # one blank, as json writes: no regex call
        idx += 1
        if s[idx : idx + 1] in _BLANK:
            idx = _WS.match(s, idx).end()
    if s[idx : idx + 1] != ":":
        raise json.JSONDecodeError("Expecting ':' delimiter", s, idx)
    idx += 1
    if s[idx : idx + 1] in _BLANK:
        idx += 1
        if s[idx : idx + 1] in _BLANK:
            idx = _WS.match(s, idx).end()
    return key, idx


def _value(
    s: str, idx: int, scan_once: Callable, strict: bool, reached: list[int] | None = None
) -> tuple[Any, int]:
    """The value starting at ``s[idx]`` and the index after it.

    A stack of the open containers: ``[container, key]`` (key None for an array).  Each turn
    reads one value at ``idx``: a scalar (through ``scan_once``) or the start of a container;
    then, while a container is open, the delimiter after the value, closing containers as
    their brackets come.  ``reached`` gets the most containers open at once (how deep
    json.loads would recurse, an empty container counting too), even on an error."""
    ws = _WS.match
    blank = _BLANK
    error = json.JSONDecodeError
    stack: list[list[Any]] = []
    n = len(s)
    deepest = 0
    try:
        while True:
            # A value at idx (whitespace before it already skipped).
            char = s[idx : idx + 1]
            if char == "{" or char == "[":
                if len(stack) >= deepest:
                    deepest = len(stack) + 1
                idx += 1
                if s[idx : idx + 1] in blank:  # one blank, as json writes: no regex call
                    idx += 1
                    if s[idx : idx + 1] in blank:
                        idx = ws(s, idx).end()
                if char == "[":
                    if s[idx : idx + 1] == "]":
                        value: Any = []
                        idx += 1
                    else:
                        stack.append([[], None])
                        continue
                elif s[idx : idx + 1] == "}":
                    value = {}
                    idx += 1
                else:
                    key, idx = _property_name(s, idx, strict)
                    stack.append([{}, key])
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
                if s[idx : idx + 1] in blank:  # one blank, as json writes: no regex call
                    idx += 1
                    if s[idx : idx + 1] in blank:
                        idx = ws(s, idx).end()
                char = s[idx] if idx < n else ""
                if char == close:
                    stack.pop()
                    value = container
                    idx += 1
                    continue
                if char != ",":
                    raise error("Expecting ',' delimiter", s, idx)
                idx += 1
                if s[idx : idx + 1] in blank:  # one blank, as json writes: no regex call
                    idx += 1
                    if s[idx : idx + 1] in blank:
                        idx = ws(s, idx).end()
                if key is not None:
                    top[1], idx = _property_name(s, idx, strict)
                break
    finally:
        if reached is not None:
            reached.append(deepest)


#: A JSON string (skipped) or a JSON number, in reading order.
_STRING_OR_NUMBER = re.compile(r'"(?:[^"\\]|\\.)*"|(-?\d+)(\.\d*)?([eE][-+]?\d*)?')


def long_integer(text: str) -> tuple[int, int, int] | None:
    """(line, column, digits) of the first integer of the JSON ``text`` too long for Python
    to convert (``sys.get_int_max_str_digits()``, 4,300 by default), or None.  ``json.loads``
    refuses one with a ValueError that gives no position; this finds it (on that error path
    only: one linear pass)."""
    limit = getattr(sys, "get_int_max_str_digits", lambda: 0)()
    if not limit:
        return None
    for m in _STRING_OR_NUMBER.finditer(text):
        digits = m.group(1)
        if digits is None or m.group(2) is not None or m.group(3) is not None:
            continue  # a string, or a number with a fraction or exponent (a float)
        count = len(digits) - digits.startswith("-")
        if count > limit:
            start = m.start(1)
            line = text.count("\n", 0, start) + 1
            return line, start - (text.rfind("\n", 0, start) + 1) + 1, count
    return None


def decode(
    text: str,
    *,
    error: Callable[..., Exception],
    filename: str | None,
    line: int | None = None,
    source: str | None = None,
    what: str = "not JSON",
    parse_constant: Callable[[str], Any] | None = None,
) -> Any:
    """:func:`loads` of ``text`` for a reader of a file: malformed JSON, and an integer too
    long for Python to convert, are raised as ``error(message, filename=..., line=...,
    column=..., source=...)`` (a :class:`btc.BTError` class) at their position, ``what:
    json's message`` and ``an integer of N digits (...)``.  ``line`` is the file's line when
    ``text`` is one line of a JSON-lines file (the column is then within it); ``source``, the
    text to quote under the caret, where the caller may quote it.  The one place where btc's
    JSON readers (trees, checkpoints, demos, traces, learning logs) turn json's errors into
    theirs."""
    try:
        return loads(text, parse_constant=parse_constant)
    except json.JSONDecodeError as e:
        at = e.lineno if line is None else line
        raise error(
            f"{what}: {e.msg}", filename=filename, line=at, column=e.colno, source=source
        ) from None
    except ValueError as e:  # an integer over the limit, or what parse_constant refused
        found = long_integer(text)
        if found is None:
            raise error(f"{what}: {e}", filename=filename, line=line, source=source) from None
        at, column, digits = found
        limit = sys.get_int_max_str_digits()
        raise error(
            f"an integer of {digits:,} digits (btc reads no number of over {limit:,} digits)",
            filename=filename,
            line=at if line is None else line,
            column=column,
            source=source,
        ) from None
