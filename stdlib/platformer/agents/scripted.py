"""An agent that presses a key script (``btc play LEVEL --agent keys:R*30,RJ*8``)."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["ScriptAgent"]


class ScriptAgent:
    """Presses ``keys[t]`` on the world's tick ``t`` (script.parse_script's list), no key after
    its end: the same keys as ``play_script`` gives the engine."""

    def __init__(self, keys: Sequence[int]) -> None:
        self.keys = bytes(keys)

    def reset(self) -> None:
        pass  # stateless: the tick number is the world's

    def __call__(self, ctx) -> None:
        t = ctx.world.tick
        ctx.keys = self.keys[t] if t < len(self.keys) else 0
