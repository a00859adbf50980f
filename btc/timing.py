"""Decorators over time: ``timeout``, ``delay`` and ``cooldown`` (``import timing``).

::

    import timing

    tree main:
        fallback:
            timeout(30) move_to("bin")       # give up (FAILURE) after 30 time units; halt it
            delay(2) beep                    # wait 2 units, then tick beep
            cooldown(10) wave                # after wave completes, FAILURE for 10 units

Time comes from a **clock**: a function of no arguments returning a number, in whatever unit
the arguments use.  The vocabulary ``timing`` asks the context: ``ctx.clock()`` if the context
has a ``clock`` attribute (or a ``"clock"`` key), else :func:`time.monotonic` (seconds).  Tests
and games that count ticks inject :class:`TickClock` (or any counter, e.g. a game's frame
number); :func:`timing_vocabulary` builds the same decorators over a fixed clock.

Semantics, after BehaviorTree.CPP 4's ``Timeout`` and ``Delay`` decorators (and Unreal's
cooldown decorator, which BT.CPP lacks):

- ``timeout(limit)``: a run starts when the decorator is ticked while not RUNNING; the child is
  ticked and its status returned, until ``limit`` has elapsed since the start: then FAILURE,
  without ticking the child, which btc halts (a completed decorator leaves no RUNNING child).
- ``delay(wait)``: RUNNING, without ticking the child, until ``wait`` has elapsed since the
  start of the run; then the child is ticked and its status returned.  Each run waits again.
- ``cooldown(period)``: ticks the child and returns its status; once the child has completed
  (SUCCESS or FAILURE), FAILURE without ticking it until ``period`` has elapsed.  A halted run
  starts no cooldown.

The time is read once per tick of the decorator; a limit is reached when ``now - start >=
limit`` (so ``timeout(3)`` over a tick clock ticks its child on 3 ticks).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any

from btc.runtime import StatefulDecorator
from btc.status import FAILURE, RUNNING, Status
from btc.vocabulary import Vocabulary

__all__ = ["TickClock", "context_clock", "timing_vocabulary", "vocabulary"]

Clock = Callable[[], float]


class TickClock:
    """A clock that counts ticks: ``clock()`` is the count, ``clock.advance()`` adds one."""

    def __init__(self, start: int = 0) -> None:
        self.now = start

    def __call__(self) -> int:
        return self.now

    def advance(self, ticks: int = 1) -> None:
        self.now += ticks


def context_clock(ctx: Any) -> float:
    """The time of a context: its ``clock()`` (attribute or key), else ``time.monotonic()``."""
    clock = getattr(ctx, "clock", None)
    if clock is None and isinstance(ctx, Mapping):
        clock = ctx.get("clock")
    return clock() if clock is not None else time.monotonic()


def timing_vocabulary(clock: Clock | None = None, name: str = "timing") -> Vocabulary:
    """The decorators ``timeout``, ``delay`` and ``cooldown`` over ``clock`` (default: the
    context's clock, :func:`context_clock`)."""
    now: Callable[[Any], float] = context_clock if clock is None else (lambda ctx: clock())
    vocab = Vocabulary(name, doc="decorators over time: timeout, delay, cooldown")

    @vocab.decorator(name="timeout")
    class Timeout(StatefulDecorator):
        """FAILURE once ``limit`` has elapsed since the run started (the child is halted)."""

        def start(self, ctx: Any, child: Any, limit: float) -> Status:
            self.began = now(ctx)
            return child()

        def tick(self, ctx: Any, child: Any, limit: float) -> Status:
            if now(ctx) - self.began >= limit:
                return FAILURE
            return child()

    @vocab.decorator(name="delay")
    class Delay(StatefulDecorator):
        """RUNNING until ``wait`` has elapsed since the run started, then the child."""

        def start(self, ctx: Any, child: Any, wait: float) -> Status:
            self.began = now(ctx)
            return self.tick(ctx, child, wait)

        def tick(self, ctx: Any, child: Any, wait: float) -> Status:
            if now(ctx) - self.began < wait:
                return RUNNING
            return child()

    @vocab.decorator(name="cooldown")
    class Cooldown(StatefulDecorator):
        """After the child completes, FAILURE for ``period`` without ticking it."""

        def __init__(self) -> None:
            self.ended: float | None = None

        def tick(self, ctx: Any, child: Any, period: float) -> Status:
            t = now(ctx)
            if self.ended is not None and t - self.ended < period:
                return FAILURE
            status = child()
            if status is not RUNNING:
                self.ended = t
            return status

    return vocab


#: ``import timing``: the decorators over the context's clock.
vocabulary = timing_vocabulary()
