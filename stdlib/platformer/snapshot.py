"""Exact copies of a running game (the forward model's snapshot and restore).

A copy plays on exactly like the original: same keys, same ticks, the same states
(tests/platformer/test_snapshot.py replays random key scripts on both).  It is a deep copy of
the world's object graph — the tile map, Mario, every sprite and their links to each other and
to the world — so nothing the copy does reaches the original.
"""

from __future__ import annotations

import copy
from typing import Any

__all__ = ["snapshot"]


def snapshot(world: Any) -> Any:
    """An independent copy of ``world`` (an :class:`~.engine.World`) at its current tick."""
    return copy.deepcopy(world)
