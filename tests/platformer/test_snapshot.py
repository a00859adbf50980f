"""Snapshots and checkpoints: a copied world, or an episode resumed from a checkpoint, plays on
exactly like the original (the forward model the learner's resumed episodes rely on)."""

from __future__ import annotations

import random
from pathlib import Path

import pytest
from btc.stdlib.platformer import load_level, run_episode
from btc.stdlib.platformer.snapshot import snapshot

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
LEVELS = [EXAMPLES / "testbed2.yaml", EXAMPLES / "testbed3.yaml"]
KEYS = [2, 2 | 16, 2 | 8, 2 | 8 | 16, 16, 0, 1, 8, 4]


def script(seed: int, n: int = 1500) -> list[int]:
    rng = random.Random(seed)
    out: list[int] = []
    while len(out) < n:
        out += [rng.choice(KEYS)] * rng.randint(1, 12)
    return out[:n]


@pytest.mark.parametrize("path", LEVELS, ids=lambda p: p.stem)
@pytest.mark.parametrize("seed", range(4))
def test_a_snapshot_plays_on_exactly_like_the_original(path, seed):
    keys = script(seed)
    world = load_level(path).world()
    for k in keys[:150]:
        world.step(k)
    copy = snapshot(world)
    for k in keys[150:]:
        assert copy.state() == world.state()
        world.step(k)
        copy.step(k)
    assert copy.state() == world.state()


def test_a_snapshot_is_independent_of_the_original():
    world = load_level(LEVELS[0]).world()
    copy = snapshot(world)
    for _ in range(50):
        world.step(2)
    assert copy.tick == 0 and world.tick == 50
    assert copy.mario.x < world.mario.x


@pytest.mark.parametrize("path", LEVELS, ids=lambda p: p.stem)
@pytest.mark.parametrize("seed", range(3))
def test_an_episode_resumed_from_a_checkpoint_ends_like_the_whole_episode(path, seed):
    keys = script(seed)
    level = load_level(path)

    def play(ctx) -> None:
        ctx.keys = keys[ctx.world.tick % len(keys)]

    checkpoints: list = []
    whole = run_episode(play, level, trace=True, stall_ticks=60, checkpoints=checkpoints, every=7)
    assert len(checkpoints) == (whole.ticks + 6) // 7
    for cp in checkpoints[:: max(1, len(checkpoints) // 6)]:
        resumed = run_episode(play, level, trace=True, stall_ticks=60, start=cp)
        assert resumed == whole  # every field but the trace
        begun = cp.world.tick
        assert resumed.trace.xs == whole.trace.xs[begun:]
        assert resumed.trace.conditions == whole.trace.conditions[begun:]
        assert resumed.trace.keys == whole.trace.keys[begun:]
    assert checkpoints[0].world.tick == 0
