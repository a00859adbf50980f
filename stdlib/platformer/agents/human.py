"""A person at the keyboard (``btc play LEVEL --agent human``): a terminal player.

A terminal reports key presses, not key releases, so the controls are made for that:

=================  ===========================================================================
``d`` or →         walk right, until another direction key (sticky)
``a`` or ←         walk left, until another direction key (sticky)
``x``              stand still (no direction)
``w``, ↑, space    jump: JUMP is held for the next 8 ticks (a full-height jump, MECHANICS 2);
                   pressing it again while held goes on holding
``s`` or ↓         crouch: DOWN for the next 4 ticks
``r``              run: SPEED on / off (sticky)
``f``              fire: SPEED released for one tick and pressed on the next (a fireball in
                   fire mode, MECHANICS 5), then back to the run setting
``q``              quit: the episode ends (recorded as a time-out)
=================  ===========================================================================

The game runs in real time (``tick_seconds`` per tick, 40 ms by default, the framework's 25
frames a second) and draws the ASCII view after every tick.  Key reading is a separate object
(:class:`TerminalKeys` for a real terminal; anything with ``read() -> str`` in tests), so that
the player's logic is tested without a terminal.
"""

from __future__ import annotations

import os
import select
import sys
import time
from typing import Any, TextIO

from btc.stdlib.platformer.engine import DOWN, JUMP, LEFT, RIGHT, SPEED

from btc.errors import BTError

__all__ = ["HumanAgent", "TerminalKeys", "Controls", "QuitGame"]

_JUMP_HOLD = 8  # ticks: jump_time starts at 7 and JUMP must be held that long (MECHANICS 2)
_DOWN_HOLD = 4

# Arrow keys send ESC [ A..D (or ESC O A..D in application mode).
_ARROWS = {"A": "w", "B": "s", "C": "d", "D": "a"}


class QuitGame(Exception):
    """The player pressed q."""


class Controls:
    """The keys held, from the characters typed (see the module's table)."""

    def __init__(self) -> None:
        self.direction = 0  # LEFT, RIGHT or 0
        self.run = False
        self.jump_left = 0  # ticks JUMP is still held
        self.down_left = 0
        self.fire_phase = 0  # 2: release SPEED this tick, 1: press it, 0: no fire pending
        self.quit = False
        self._pending = ""  # an escape sequence cut between two reads

    def feed(self, text: str) -> None:
        """Take the characters typed since the last tick."""
        text = self._pending + text
        self._pending = ""
        i = 0
        while i < len(text):
            ch = text[i]
            if ch == "\x1b":
                if i + 2 >= len(text):
                    self._pending = text[i:]
                    break
                if text[i + 1] in "[O" and text[i + 2] in _ARROWS:
                    self._key(_ARROWS[text[i + 2]])
                i += 3
                continue
            self._key(ch)
            i += 1

    def _key(self, ch: str) -> None:
        ch = ch.lower()
        if ch == "d":
            self.direction = RIGHT
        elif ch == "a":
            self.direction = LEFT
        elif ch == "x":
            self.direction = 0
        elif ch in "w ":
            self.jump_left = _JUMP_HOLD
        elif ch == "s":
            self.down_left = _DOWN_HOLD
        elif ch == "r":
            self.run = not self.run
        elif ch == "f":
            self.fire_phase = 2
        elif ch == "q":
            self.quit = True

    def keys(self) -> int:
        """The keys of this tick (and the held counts move on by one tick)."""
        keys = self.direction
        speed = self.run
        if self.fire_phase == 2:
            speed = False
            self.fire_phase = 1
        elif self.fire_phase == 1:
            speed = True
            self.fire_phase = 0
        if speed:
            keys |= SPEED
        if self.jump_left > 0:
            keys |= JUMP
            self.jump_left -= 1
        if self.down_left > 0:
            keys |= DOWN
            self.down_left -= 1
        return keys


class TerminalKeys:
    """Non-blocking key reading from a terminal in cbreak mode (no echo, no line buffering);
    a context manager that restores the terminal's settings."""

    def __init__(self, stream: TextIO | None = None) -> None:
        self.stream = stream if stream is not None else sys.stdin
        self._saved: Any = None

    def __enter__(self) -> TerminalKeys:
        try:
            fd = self.stream.fileno()
        except (AttributeError, OSError, ValueError):
            fd = -1
        if fd < 0 or not os.isatty(fd):
            raise BTError("--agent human needs a terminal: the standard input is not one")
        import termios
        import tty

        self.fd = fd
        self._saved = termios.tcgetattr(fd)
        tty.setcbreak(fd, termios.TCSANOW)  # keep keys typed ahead (TCSAFLUSH drops them)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._saved is not None:
            import termios

            termios.tcsetattr(self.fd, termios.TCSADRAIN, self._saved)
            self._saved = None

    def read(self) -> str:
        """Everything typed since the last call (``""`` if nothing), without waiting."""
        out = []
        while select.select([self.fd], [], [], 0)[0]:
            data = os.read(self.fd, 1024)
            if not data:
                break
            out.append(data.decode("utf-8", "replace"))
        return "".join(out)


class HumanAgent:
    """``agent(ctx)``: read the keys typed, show the view, wait for the tick's time."""

    def __init__(
        self,
        keys: Any,
        *,
        out: TextIO | None = None,
        tick_seconds: float = 0.04,
        clock: Any = time.monotonic,
        sleep: Any = time.sleep,
    ) -> None:
        self.reader = keys
        self.out = out
        self.tick_seconds = tick_seconds
        self.clock = clock
        self.sleep = sleep
        self.reset()

    def reset(self) -> None:
        self.controls = Controls()
        self._next = None

    def __call__(self, ctx: Any) -> None:
        from btc.stdlib.platformer.frames import ascii_frame

        if self.tick_seconds > 0:
            now = self.clock()
            if self._next is not None and now < self._next:
                self.sleep(self._next - now)
            self._next = max(now, self._next or now) + self.tick_seconds
        self.controls.feed(self.reader.read())
        if self.controls.quit:
            raise QuitGame
        ctx.keys = self.controls.keys()
        if self.out is not None:
            # Home the cursor and clear: the view redraws in place.
            self.out.write("\x1b[H\x1b[2J" + ascii_frame(ctx.world, ctx.keys) + "\n")
            self.out.write("d/a walk  w jump  s crouch  r run  f fire  x stop  q quit\n")
            self.out.flush()
