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
