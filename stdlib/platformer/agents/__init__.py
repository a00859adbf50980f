"""Agents that play the platformer without a tree (``btc play LEVEL --agent NAME``).

An agent is a callable ``agent(ctx)`` that sets ``ctx.keys`` (a LEFT|RIGHT|DOWN|SPEED|JUMP
bitmask) for the current tick, with a ``reset()`` called at the start of each episode: the
shape :func:`~btc.stdlib.platformer.episode.run_episode` plays, the same as a compiled tree's.

- :class:`~.astar.AStarAgent`: a forward-model planner in the manner of Robin Baumgarten's A*
  agent (the Mario AI competition 2009 winner), bounded by a node budget.
- :class:`~.scripted.ScriptAgent`: presses a key script.
- :class:`~.human.HumanAgent`: a person at the terminal.
"""

from __future__ import annotations

from btc.stdlib.platformer.agents.astar import AStarAgent
from btc.stdlib.platformer.agents.scripted import ScriptAgent

__all__ = ["AStarAgent", "ScriptAgent"]
