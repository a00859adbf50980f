"""Button scripts, the syntax of the reference traces: ``R*30,RJ*8,-*5``.

A script is a comma-separated list of items ``KEYS*N``: ``KEYS`` is one or more of ``L`` (left),
``R`` (right), ``D`` (down), ``S`` (speed / fire) and ``J`` (jump) in any order, or ``-`` for
no button; ``N >= 1`` is how many ticks they are held (``*N`` may be left out: 1).  Whitespace
is ignored (``platformer/traces/README.md``, "Action script syntax").  A script holds at most
:data:`MAX_TICKS` ticks: it is expanded to one key mask per tick.
"""

from __future__ import annotations

import os
from collections.abc import Sequence

from btc.errors import BTError
from btc.files import read_text

from .engine import DOWN, GAME_RUNNING, JUMP, LEFT, RIGHT, SPEED, World
from .tiles import split_level_text

__all__ = ["parse_script", "play_script", "format_script", "BTScriptError"]

_KEY_BITS = {"L": LEFT, "R": RIGHT, "D": DOWN, "S": SPEED, "J": JUMP}

#: The most ticks a script may hold (about 8 hours of play at 25 ticks a second; a list of
#: masks of 8 MB): ``R*1000000000`` would take 8 GB, ``R*99999999999999999999`` cannot be made.
MAX_TICKS = 1_000_000


class BTScriptError(BTError):
    """A malformed button script."""


def parse_script(text: str, filename: str | None = None) -> list[int]:
    """The keys (a LEFT|RIGHT|DOWN|SPEED|JUMP bitmask) of every tick of a script.

    >>> parse_script("R*2,RJ,-")
    [2, 2, 18, 0]

    Errors are :class:`BTScriptError` with the column of the offending item.
    """
    if not isinstance(text, str):
        raise BTScriptError("a script must be a string", filename=filename)
    keys: list[int] = []
    if not text.strip():
        return keys
    column = 1
    for raw in text.split(","):
        item = "".join(raw.split())
        where = column + (len(raw) - len(raw.lstrip()))
        column += len(raw) + 1
        if not item:
            raise BTScriptError(
                "empty item in the script", filename=filename, line=1, column=where, source=text
            )
        buttons, star, count_text = item.partition("*")
        count = 1
        if star:
            if not count_text.isdigit() or not count_text.isascii():
                raise BTScriptError(
                    f"bad tick count {count_text!r} in {item!r} (expected an integer >= 1)",
                    filename=filename,
                    line=1,
                    column=where,
                    source=text,
                )
            count = int(count_text) if len(count_text) <= 12 else MAX_TICKS + 1
            if count + len(keys) > MAX_TICKS:
                shown = item if len(item) <= 30 else item[:27] + "..."
                raise BTScriptError(
                    f"the script is longer than {MAX_TICKS:,} ticks at {shown!r}",
                    filename=filename,
                    line=1,
                    column=where,
                    source=text,
                )
            if count < 1:
                raise BTScriptError(
                    f"tick count must be at least 1 in {item!r}",
                    filename=filename,
                    line=1,
                    column=where,
                    source=text,
                )
        mask = 0
        if buttons == "-":
            mask = 0
        elif not buttons:
            raise BTScriptError(
                f"missing keys in {item!r}", filename=filename, line=1, column=where, source=text
            )
        else:
            for c in buttons:
                bit = _KEY_BITS.get(c)
                if bit is None:
                    raise BTScriptError(
                        f"unknown key {c!r} in {item!r} (keys are L, R, D, S, J or -)",
                        filename=filename,
                        line=1,
                        column=where,
                        source=text,
                    )
                if mask & bit:
                    raise BTScriptError(
                        f"key {c!r} repeated in {item!r}",
                        filename=filename,
                        line=1,
                        column=where,
                        source=text,
                    )
                mask |= bit
        keys.extend([mask] * count)
    return keys


def format_script(keys: Sequence[int]) -> str:
    """The shortest script of a key sequence (runs collapsed): the inverse of parse_script."""
    from .engine import keys_to_action

    items: list[str] = []
    i = 0
    while i < len(keys):
        j = i
        while j < len(keys) and keys[j] == keys[i]:
            j += 1
        action = keys_to_action(keys[i])
        items.append(action if j - i == 1 else f"{action}*{j - i}")
        i = j
    return ",".join(items)


def _level_rows(level: Sequence[str] | str | os.PathLike) -> tuple[list[str], str | None]:
    if isinstance(level, (str, os.PathLike)):
        path = os.fspath(level)
        return split_level_text(read_text(path)), path
    return list(level), None


def play_script(
    level: Sequence[str] | str | os.PathLike,
    mode: int,
    script: str | Sequence[int],
    timer_ms: int = 20000,
) -> list[dict]:
    """Play a script on a level and record ``World.state()`` for tick 0 and after every tick.

    ``level`` is a list of rows or the path of a framework ASCII ``.txt`` file; ``script`` is
    script text or a list of key masks.  Recording stops after the tick whose status leaves
    RUNNING, as the traces do.
    """
    rows, filename = _level_rows(level)
    keys = parse_script(script) if isinstance(script, str) else list(script)
    world = World(rows, mode=mode, timer_ms=timer_ms, filename=filename)
    states = [world.state()]
    for k in keys:
        if world.status != GAME_RUNNING:
            break
        world.step(k)
        states.append(world.state())
    return states
