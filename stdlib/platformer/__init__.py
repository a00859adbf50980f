"""The standard-library platformer: a Python Mario AI engine, its levels and its vocabulary.

    from btc.stdlib.platformer import load_level, run_episode, vocabulary
    level = load_level("examples/testbed1.yaml")
    result = run_episode(tree, level)            # EpisodeResult: status, fitness, distance, ...

    from btc.stdlib.platformer import World, play_script
    world = World(rows, mode=2)                  # raw keys: world.step(keys) per tick

docs/platformer.md describes levels, the vocabulary and episodes; docs/engine.md the engine.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import os
import sys
from pathlib import Path
from typing import Any

# -- the compiled engine and its pure-Python fallback ------------------------------------------
# setup.py compiles engine, sprites, tiles and context with mypyc when it can; the .py sources are
# installed beside them.  Python would import a compiled module before its source, so a finder
# placed first on sys.meta_path loads the sources instead when BTC_PURE_ENGINE is set, or when
# the compiled modules were not built from these very sources (their shared library is named
# after a digest of the sources, as setup.py names it).  Both give identical results
# (tests/platformer/test_compiled.py).

#: The modules setup.py compiles, in the order of the digest.
COMPILED_MODULES = ("engine", "sprites", "tiles", "context")
_HERE = Path(__file__).resolve().parent


def _source_digest() -> str:
    h = hashlib.sha256()
    for name in COMPILED_MODULES:
        h.update((_HERE / f"{name}.py").read_bytes())
    return h.hexdigest()[:16]


def compiled_engine_available() -> bool:
    """Is there a compiled build of these very engine sources (whether in use or not)?"""
    if not all((_HERE / f"{name}.py").exists() for name in COMPILED_MODULES):
        return True  # installed without sources: only the compiled modules are there
    return importlib.util.find_spec(f"btc_platformer_{_source_digest()}__mypyc") is not None


def _use_sources() -> bool:
    if os.environ.get("BTC_PURE_ENGINE", "") not in ("", "0"):
        return True
    return not compiled_engine_available()


class _SourceFinder(importlib.abc.MetaPathFinder):
    """Finds the .py source of the compiled modules, ahead of the compiled ones."""

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> Any:
        package, _, name = fullname.rpartition(".")
        if package != __name__ or name not in COMPILED_MODULES:
            return None
        return importlib.util.spec_from_file_location(fullname, _HERE / f"{name}.py")


if _use_sources():
    sys.meta_path.insert(0, _SourceFinder())


def engine_build() -> str:
    """``"compiled"`` when the engine runs as mypyc-compiled modules, else ``"pure"``."""
    from btc.stdlib.platformer import engine

    return "pure" if engine.__file__.endswith(".py") else "compiled"


def slow_engine_note() -> str | None:
    """What ``btc learn`` says when the engine runs from its Python sources although nobody
    asked for them (``BTC_PURE_ENGINE``): a checkout without a compiled build, or a build of
    other sources.  None when the engine is compiled or the pure one was chosen."""
    if os.environ.get("BTC_PURE_ENGINE", "") not in ("", "0"):
        return None
    if engine_build() == "compiled":
        return None
    return (
        f"warning: the engine is not compiled (running from the source tree at {_HERE}):"
        " about 10x slower; pip install . for the compiled build"
    )


# Imported eagerly: the submodule `vocabulary` would otherwise shadow the Vocabulary object of
# the same name as an attribute of this package.  (After the finder: it imports the engine.)
from btc.stdlib.platformer.vocabulary import (  # noqa: E402
    PlatformerContext,
    receptive_field,
    vocabulary,
)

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
