"""Demonstrations: one recorded episode per ``.jsonl`` file (docs/demos.md, format version 1).

:func:`write_demo` writes an episode played with ``trace=True`` (the conditions observed before
each tick, the keys pressed); :func:`load_demo` reads and validates one, every problem a
:class:`DemoError` naming the file, the line and the field.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from dataclasses import dataclass
from typing import Any

from btc.stdlib.platformer.episode import OUTCOMES

from btc import jsontext
from btc.errors import BTError
from btc.files import read_text, write_atomic

__all__ = [
    "DEMO_FORMAT",
    "DEMO_VERSION",
    "KEY_ORDER",
    "Demo",
    "DemoError",
    "load_demo",
    "write_demo",
    "demo_text",
    "level_digest",
]

DEMO_FORMAT = "btc-demo"
DEMO_VERSION = 1
#: The key letters in bit order (LEFT 1, RIGHT 2, DOWN 4, SPEED 8, JUMP 16; episode.KEY_LETTERS).
KEY_ORDER = ("L", "R", "D", "S", "J")
_STATUSES = OUTCOMES
_MODES = ("small", "large", "fire")
_HEADER_FIELDS = ("format", "version", "level", "agent", "mode", "vocabulary", "keys", "conditions")
_LEVEL_FIELDS = ("path", "seed", "name", "time_limit", "radius", "digest")
_TICK_FIELDS = ("tick", "keys", "conditions", "x", "y")
_RESULT_FIELDS = (
    "status",
    "fitness",
    "distance",
    "ticks",
    "kills",
    "hurts",
    "mode",
    "time_left",
    "kills_by",
    "stalled",
    "coins",
)


class DemoError(BTError):
    """A demo file that is not a valid ``btc-demo`` file."""


def level_digest(rows: Any) -> str:
    """SHA-256 (hex) of a level's map rows joined by ``\\n`` (the header's ``level.digest``)."""
    return hashlib.sha256("\n".join(rows).encode("utf-8")).hexdigest()


def condition_names(radius: int) -> tuple[str, ...]:
    """The receptive field of ``radius`` as ``.bt`` source text, in trace-bit order."""
    from btc.stdlib.platformer.vocabulary import receptive_field

    out = []
    for leaf in receptive_field(radius):
        out.append(f"{leaf.name}({', '.join(map(repr, leaf.args))})" if leaf.args else leaf.name)
    return tuple(out)


def check_recordable(level: Any, level_path: str) -> None:
    """A DemoError unless ``level`` is observed with a receptive field alone (a demo file
    holds the field's conditions, ``condition_names(radius)``)."""
    if level.derived:
        raise DemoError(
            f"a demo records the receptive field of its level, and {level.name} is observed "
            f"with perception {level.perception}: record it with a field (observation: "
            f"{{radius: N}})",
            filename=level_path,
        )


def _key_text(keys: int) -> str:
    return "".join(ch for i, ch in enumerate(KEY_ORDER) if keys >> i & 1) or "-"


@dataclass(frozen=True)
class Demo:
    """One demonstration.  Tick ``t``: ``masks[t]`` the conditions before the keys (bit i =
    ``conditions[i]``), ``keys[t]`` the keys pressed (a LRDSJ bitmask), ``xs[t]``, ``ys[t]``
    Mario's position after the step."""

    path: str  # the demo file
    level_path: str  # as written in the header (relative to the demo file's folder, or absolute)
    seed: int | None
    level_name: str
    time_limit: int
    radius: int
    digest: str
    agent: str
    mode: str
    vocabulary: str
    conditions: tuple[str, ...]
    masks: tuple[int, ...]
    keys: bytes
    xs: tuple[float, ...]
    ys: tuple[float, ...]
    result: dict[str, Any]

    def __len__(self) -> int:
        return len(self.keys)

    def values(self, tick: int) -> dict[str, bool]:
        """The conditions of one tick by their source text."""
        mask = self.masks[tick]
        return {name: bool(mask >> i & 1) for i, name in enumerate(self.conditions)}

    def resolved_level_path(self) -> str:
        """``level.path`` resolved against the demo file's folder."""
        if os.path.isabs(self.level_path):
            return self.level_path
        return os.path.normpath(
            os.path.join(os.path.dirname(os.path.abspath(self.path)), self.level_path)
        )

    def level(self):
        """The :class:`~btc.stdlib.platformer.levels.Level` the demo was played on, with the
        demo's mode and time limit; a :class:`DemoError` if its map is not the recorded one."""
        from btc.stdlib.platformer.levels import MODES, load_level

        # a level the demo names is quoted in errors only inside the demo's folder tree
        folder = os.path.dirname(os.path.abspath(self.path))
        level = load_level(self.resolved_level_path(), seed=self.seed, within=folder)
        if level_digest(level.rows) != self.digest:
            raise DemoError(
                f"the level {self.level_path!r} is not the one the demo was recorded on "
                "(its map digest differs)",
                filename=self.path,
                line=1,
            )
        return level.replace(mode=MODES[self.mode], time_limit=self.time_limit)


def demo_text(
    *,
    level: Any,
    level_path: str,
    seed: int | None,
    demo_path: str,
    agent: str,
    trace: Any,
    result: Any,
) -> str:
    """The text of a demo file for an episode played on ``level`` (loaded from ``level_path``,
    ``seed``) with ``trace=True``: ``trace`` its :class:`~.episode.Trace`, ``result`` its
    :class:`~.episode.EpisodeResult`.  ``demo_path`` is where the file will be (the level path
    is written relative to its folder)."""
    from btc.stdlib.platformer.levels import MODE_NAMES

    check_recordable(level, level_path)
    folder = os.path.dirname(os.path.abspath(demo_path))
    target = os.path.abspath(level_path)
    try:
        written = os.path.relpath(target, folder)
    except ValueError:  # another drive: no relative path
        written = target
    names = condition_names(level.radius)
    header = {
        "format": DEMO_FORMAT,
        "version": DEMO_VERSION,
        "level": {
            "path": written.replace(os.sep, "/"),
            "seed": seed,
            "name": level.name,
            "time_limit": level.time_limit,
            "radius": level.radius,
            "digest": level_digest(level.rows),
        },
        "agent": agent,
        "mode": MODE_NAMES[level.mode],
        "vocabulary": "platformer",
        "keys": list(KEY_ORDER),
        "conditions": list(names),
    }
    n = len(names)
    lines = [json.dumps(header)]
    for t in range(len(trace)):
        mask = trace.conditions[t]
        bits = "".join("1" if mask >> i & 1 else "0" for i in range(n))
        lines.append(
            json.dumps(
                {
                    "tick": t,
                    "keys": _key_text(trace.keys[t]),
                    "conditions": bits,
                    "x": trace.xs[t],
                    "y": trace.ys[t],
                }
            )
        )
    lines.append(json.dumps({"result": result.to_json()}))
    return "\n".join(lines) + "\n"


def write_demo(path: str, **fields: Any) -> None:
    """Write :func:`demo_text` to ``path`` atomically (same keyword arguments but
    ``demo_path``)."""
    write_atomic(path, demo_text(demo_path=path, **fields))


# -- reading -----------------------------------------------------------------------------------


def _shown(value: Any) -> str:
    """A JSON value in a message: its repr, cut to 60 characters; an integer too long for a
    float by its digits, and a container nested deeper than two levels by its kind (the repr
    of a line of 3,000 nested arrays would recurse 3,000 times)."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 1024:
        return f"an integer of {len(str(abs(value)))} digits"
    if isinstance(value, dict | list) and jsontext.depth(value) > 2:
        return "a JSON object" if isinstance(value, dict) else "a JSON array"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


class _Reader:
    def __init__(self, path: str) -> None:
        self.path = path

    def fail(self, line: int, message: str) -> DemoError:
        return DemoError(message, filename=self.path, line=line)

    def fields(self, line: int, obj: Any, allowed: tuple[str, ...], where: str) -> None:
        if not isinstance(obj, dict):
            raise self.fail(line, f"{where} must be a JSON object")
        for name in obj:
            if name not in allowed:
                raise self.fail(line, f"unknown field {name!r} in {where}")
        for name in allowed:
            if name not in obj:
                raise self.fail(line, f"missing field {name!r} in {where}")

    def integer(self, line: int, value: Any, name: str, low: int | None = None) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(line, f"{name} must be an integer, got {_shown(value)}")
        if low is not None and value < low:
            raise self.fail(line, f"{name} must be at least {low}, got {value}")
        return value

    def number(self, line: int, value: Any, name: str) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(line, f"{name} must be a number, got {_shown(value)}")
        try:
            number = float(value)
        except OverflowError:  # an integer of over 308 digits
            raise self.fail(line, f"{name} must be finite, got {_shown(value)}") from None
        if not math.isfinite(number):
            raise self.fail(line, f"{name} must be finite, got {value!r}")
        return number

    def string(self, line: int, value: Any, name: str, *, file_name: bool = False) -> str:
        """A string; a lone surrogate ("\\ud800") is refused, as no UTF-8 output can hold it,
        except, in a ``file_name``, the ones that stand for an undecodable byte of a file name
        ("\\udcff", as Python's os functions read them)."""
        if not isinstance(value, str):
            raise self.fail(line, f"{name} must be a string, got {_shown(value)}")
        try:
            os.fsencode(value) if file_name else value.encode("utf-8")
        except UnicodeEncodeError:
            raise self.fail(line, f"{name} holds a lone surrogate (not Unicode text)") from None
        return value


def load_demo(path: str | os.PathLike) -> Demo:
    """Read and validate a demo file (docs/demos.md); a :class:`DemoError` with the line number
    for anything that is not a valid ``btc-demo`` version 1 file."""
    name = os.fspath(path)
    text = read_text(name)
    r = _Reader(name)
    raw_lines = text.split("\n")
    if raw_lines and raw_lines[-1] == "":
        raw_lines.pop()  # the final line end
    if not raw_lines:
        raise r.fail(1, "empty demo file (expected a btc-demo header)")
    objects = []
    for number, raw in enumerate(raw_lines, start=1):
        if not raw.strip():
            raise r.fail(number, "blank line in a demo file")
        # at any depth without recursion (a line of 3,000 nested arrays is no tick line)
        objects.append(jsontext.decode(raw, error=DemoError, filename=name, line=number))

    header = objects[0]
    if not isinstance(header, dict) or header.get("format") != DEMO_FORMAT:
        raise r.fail(1, f"not a demo file: the first line must be a {DEMO_FORMAT!r} header")
    version = header.get("version")
    if version != DEMO_VERSION:
        raise r.fail(
            1, f"unsupported demo version {_shown(version)} (this btc reads {DEMO_VERSION})"
        )
    r.fields(1, header, _HEADER_FIELDS, "the header")
    level = header["level"]
    r.fields(1, level, _LEVEL_FIELDS, "the header's level")
    level_path = r.string(1, level["path"], "level.path", file_name=True)
    seed = level["seed"]
    if seed is not None:
        seed = r.integer(1, seed, "level.seed")
    level_name = r.string(1, level["name"], "level.name")
    time_limit = r.integer(1, level["time_limit"], "level.time_limit", 1)
    radius = r.integer(1, level["radius"], "level.radius", 1)
    if radius > 8:
        raise r.fail(1, f"level.radius must be at most 8, got {radius}")
    digest = r.string(1, level["digest"], "level.digest")
    agent = r.string(1, header["agent"], "agent")
    mode = header["mode"]
    if mode not in _MODES:
        raise r.fail(1, f"mode must be one of {', '.join(_MODES)}, got {_shown(mode)}")
    if header["vocabulary"] != "platformer":
        vocabulary = _shown(header["vocabulary"])
        raise r.fail(1, f"unknown vocabulary {vocabulary} (expected 'platformer')")
    if header["keys"] != list(KEY_ORDER):
        raise r.fail(1, f"keys must be {list(KEY_ORDER)}, got {_shown(header['keys'])}")
    expected = condition_names(radius)
    if header["conditions"] != list(expected):
        raise r.fail(
            1,
            f"conditions must be the {len(expected)} conditions of the radius-{radius} "
            "receptive field, in trace-bit order (docs/demos.md)",
        )
    n = len(expected)

    masks: list[int] = []
    keys = bytearray()
    xs: list[float] = []
    ys: list[float] = []
    result: dict[str, Any] | None = None
    for number, obj in enumerate(objects[1:], start=2):
        if result is not None:
            raise r.fail(number, "a line after the result line")
        if isinstance(obj, dict) and "result" in obj:
            r.fields(number, obj, ("result",), "the result line")
            result = _check_result(r, number, obj["result"], len(masks))
            continue
        r.fields(number, obj, _TICK_FIELDS, "a tick line")
        tick = r.integer(number, obj["tick"], "tick")
        if tick != len(masks):
            raise r.fail(number, f"tick {tick} out of order (expected {len(masks)})")
        keys.append(_parse_keys(r, number, obj["keys"]))
        bits = r.string(number, obj["conditions"], "conditions")
        if len(bits) != n or bits.strip("01"):
            raise r.fail(
                number, f"conditions must be a string of {n} characters 0 or 1, got {bits!r}"
            )
        masks.append(int(bits[::-1], 2))
        xs.append(r.number(number, obj["x"], "x"))
        ys.append(r.number(number, obj["y"], "y"))
    if result is None:
        raise r.fail(len(objects) + 1, "missing result line at the end of the demo")
    return Demo(
        path=name,
        level_path=level_path,
        seed=seed,
        level_name=level_name,
        time_limit=time_limit,
        radius=radius,
        digest=digest,
        agent=agent,
        mode=mode,
        vocabulary="platformer",
        conditions=expected,
        masks=tuple(masks),
        keys=bytes(keys),
        xs=tuple(xs),
        ys=tuple(ys),
        result=result,
    )


def _parse_keys(r: _Reader, line: int, value: Any) -> int:
    text = r.string(line, value, "keys")
    if text == "-":
        return 0
    mask = 0
    last = -1
    for ch in text:
        if ch not in KEY_ORDER:
            raise r.fail(line, f"bad key {ch!r} in {text!r} (keys are L R D S J, or - for none)")
        i = KEY_ORDER.index(ch)
        if i <= last:
            raise r.fail(line, f"keys {text!r} must be in the order L R D S J, each at most once")
        last = i
        mask |= 1 << i
    if not text:
        raise r.fail(line, "empty keys (write - for no key)")
    return mask


def _check_result(r: _Reader, line: int, result: Any, ticks: int) -> dict[str, Any]:
    r.fields(line, result, _RESULT_FIELDS, "the result")
    if result["status"] not in _STATUSES:
        raise r.fail(
            line,
            f"result status must be one of {', '.join(_STATUSES)}, got {_shown(result['status'])}",
        )
    fitness = r.number(line, result["fitness"], "result fitness")
    if not 0.0 <= fitness <= 1.0:
        raise r.fail(line, f"result fitness must be in [0, 1], got {fitness}")
    r.number(line, result["distance"], "result distance")
    count = r.integer(line, result["ticks"], "result ticks", 0)
    if count != ticks:
        raise r.fail(line, f"result ticks is {count} but the demo has {ticks} tick lines")
    for name in ("kills", "hurts", "time_left", "coins"):
        r.integer(line, result[name], f"result {name}", 0)
    if result["mode"] not in _MODES:
        raise r.fail(line, f"result mode must be one of {', '.join(_MODES)}")
    kills_by = result["kills_by"]
    if not isinstance(kills_by, dict):
        raise r.fail(line, "result kills_by must be a JSON object")
    for key, value in kills_by.items():
        r.integer(line, value, f"result kills_by.{key}", 0)
    if not isinstance(result["stalled"], bool):
        raise r.fail(line, "result stalled must be true or false")
    return dict(result)
