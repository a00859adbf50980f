"""Checkpoint files: tree encoding round trip and clear errors on bad files."""

from __future__ import annotations

import random

import pytest
from btc.stdlib.learner import checkpoint
from btc.stdlib.learner.fitness import Outcome
from hypothesis import given, settings
from hypothesis import strategies as st

from btc import gp
from btc.ast import Leaf
from btc.errors import BTError

PRIMS = gp.primitives(
    [Leaf("right"), Leaf("enemy", (1, -2)), Leaf("speed", (0.5,)), Leaf("say", ("hi",))],
    controls=("sequence", "fallback", "sequence*", "fallback*", "parallel"),
    decorators=("not", "repeat"),
)


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_trees_round_trip_through_checkpoint_data(seed):
    tree = gp.generate(PRIMS, random.Random(seed), "grow", max_depth=5, max_size=30)
    assert checkpoint.node_from_data(checkpoint.node_to_data(tree)) == tree


def test_a_checkpoint_round_trips(tmp_path):
    path = tmp_path / "run.ckpt"
    entries = [
        (Leaf("right"), 0, Outcome(0.5, False, 30, "dead", 12.5)),
        (None, 1, Outcome(0.0, False, 3)),
    ]
    checkpoint.save(path, settings={"levels": ["a.yaml"]}, entries=entries, elapsed=2.5)
    saved, loaded, elapsed = checkpoint.load(path)
    assert saved == {"levels": ["a.yaml"]}
    assert loaded == entries
    assert elapsed == 2.5


@pytest.mark.parametrize(
    "text", ["not json", '{"format": "other"}', '{"format": "btc-learn-checkpoint", "version": 1}']
)
def test_a_bad_checkpoint_is_a_clear_error(tmp_path, text):
    path = tmp_path / "bad.ckpt"
    path.write_text(text)
    with pytest.raises(BTError) as info:
        checkpoint.load(path)
    assert str(path) in info.value.render()


def test_a_checkpoint_of_a_tree_10000_levels_deep_needs_no_recursion(tmp_path):
    # issue 13: written and read on a small stack at the default recursion limit
    from smallstack import on_small_stack

    from btc.ast import Decorator, Sequence

    node = Leaf("right")
    for i in range(10_000):
        node = Decorator("not", (), node) if i % 2 else Sequence([node, Leaf("down")], i % 3 == 0)
    path = tmp_path / "deep.ckpt"
    entries = [
        (node, 0, Outcome(0.5, False, 30, "dead", 12.5)),
        (Leaf("x"), 1, Outcome(1.0, True, 2)),
    ]

    def round_trip():
        checkpoint.save(path, settings={"options": {"a": [1, [2]]}}, entries=entries, elapsed=1.0)
        return checkpoint.load(path)

    saved, loaded, elapsed = on_small_stack(round_trip)
    assert loaded == entries and saved == {"options": {"a": [1, [2]]}}
    damaged = path.read_text().replace('["decorator","not",[],', '["decorator","not",[],[', 1)
    assert damaged != path.read_text()
    path.write_text(damaged)  # one bracket never closed, thousands of levels down
    with pytest.raises(BTError, match="not a checkpoint"):
        on_small_stack(lambda: checkpoint.load(path))
