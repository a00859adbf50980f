"""The standard-library platformer: a Python Mario AI engine, its levels and its vocabulary.

    from btc.stdlib.platformer import load_level, run_episode, vocabulary
    level = load_level("examples/testbed1.yaml")
    result = run_episode(tree, level)            # EpisodeResult: status, fitness, distance, ...

    from btc.stdlib.platformer import World, play_script
    world = World(rows, mode=2)                  # raw keys: world.step(keys) per tick

docs/platformer.md describes levels, the vocabulary and episodes; docs/engine.md the engine.
"""

from __future__ import annotations

import importlib
from typing import Any

# Imported eagerly: the submodule `vocabulary` would otherwise shadow the Vocabulary object of
# the same name as an attribute of this package.
from btc.stdlib.platformer.vocabulary import PlatformerContext, receptive_field, vocabulary

# The rest is loaded on first use.
_LAZY = {
    "World": "btc.stdlib.platformer.engine",
    "play_script": "btc.stdlib.platformer.script",
    "parse_script": "btc.stdlib.platformer.script",
    "load_level": "btc.stdlib.platformer.levels",
    "Level": "btc.stdlib.platformer.levels",
    "LevelError": "btc.stdlib.platformer.levels",
    "FitnessWeights": "btc.stdlib.platformer.levels",
    "generate": "btc.stdlib.platformer.generator",
    "run_episode": "btc.stdlib.platformer.episode",
    "EpisodeResult": "btc.stdlib.platformer.episode",
    "Trace": "btc.stdlib.platformer.episode",
}

__all__ = [
    "EpisodeResult",
    "FitnessWeights",
    "Level",
    "LevelError",
    "PlatformerContext",
    "Trace",
    "World",
    "generate",
    "load_level",
    "parse_script",
    "play_script",
    "receptive_field",
    "run_episode",
    "vocabulary",
]


def __getattr__(name: str) -> Any:
    module_name = _LAZY.get(name)
    if module_name is None:
        raise AttributeError(f"module 'btc.stdlib.platformer' has no attribute {name!r}")
    value = getattr(importlib.import_module(module_name), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
