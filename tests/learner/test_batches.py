"""Minibatches (``btc learn --batch B``): each rule searched on B training levels drawn by the
run's seed, drawn anew after every rule and when a search on them fails; the result over every
level."""

from __future__ import annotations

import re

import pytest
from btc.stdlib.learner.fitness import Budget, Evaluator
from btc.stdlib.learner.learner import Learner, Settings
from toy import ToyTask

from btc.cli import main

MAPS = [
    "...#.....E....#..E....#.",
    "..E...#...#..E...E...",
    "....#...E...",
    ".#..#..E..#.",
    "..E.#...#...E.",
    "...E...#..#..",
]


class Spying(Evaluator):
    """Keeps every set of active levels the learner chose."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.actives: list[list[int]] = []

    def set_active(self, levels):
        super().set_active(levels)
        self.actives.append(list(self.active))


def _learn(batch, seed=1, budget=4000):
    evaluator = Spying(ToyTask(MAPS), budget=Budget(episodes=budget))
    result = Learner(evaluator, Settings(tau=3, batch=batch, seed=seed)).run()
    return result, evaluator


def test_each_search_runs_on_a_batch_of_that_many_levels():
    result, evaluator = _learn(2)
    everything = list(range(len(MAPS)))
    chosen = [a for a in evaluator.actives if a != everything]
    batches = [a for a in chosen if len(a) == 2]
    assert len(batches) >= 2  # drawn again as learning went on
    assert len({tuple(b) for b in batches}) >= 2
    # the others are the check samples of 2B other levels a new rule must not do worse on
    checks = [(i, a) for i, a in enumerate(chosen) if len(a) != 2]
    assert checks and all(len(a) == 4 for _, a in checks)
    for i, check in checks:
        assert not set(check) & set(chosen[i - 1])  # none of the batch the rule was found on
        assert chosen[i + 1] == chosen[i - 1]  # and back to that batch
    assert all(a == sorted(set(a)) for a in chosen)
    # the run ends over every level, and the figures are over every level
    assert evaluator.actives[-1] == everything
    assert len(result.per_level) == len(MAPS)


def test_batches_are_drawn_by_the_seed():
    a, ev_a = _learn(2, seed=3)
    b, ev_b = _learn(2, seed=3)
    assert (a.tree, a.fitness, ev_a.actives, ev_a.episodes) == (
        b.tree,
        b.fitness,
        ev_b.actives,
        ev_b.episodes,
    )
    _, ev_c = _learn(2, seed=4)
    assert ev_c.actives != ev_a.actives


def test_a_batch_as_large_as_the_level_set_is_learning_on_all_levels():
    plain, ev_plain = _learn(0)
    whole, ev_whole = _learn(len(MAPS))
    assert (plain.tree, plain.fitness, ev_plain.episodes) == (
        whole.tree,
        whole.fitness,
        ev_whole.episodes,
    )


def test_batches_and_a_curriculum_are_refused_together():
    with pytest.raises(ValueError, match="batch and curriculum"):
        Settings(batch=2, curriculum=1)


def test_the_command_line_refuses_both_with_exit_2(capsys):
    code = main(["learn", "examples/generated/testbed3.yaml@1-3", "--batch", "2",
                 "--curriculum", "1", "-o", "never.bt"])  # fmt: skip
    assert code == 2
    assert "batch and curriculum" in capsys.readouterr().err


def test_workers_do_not_change_a_batched_run(tmp_path):
    outs = []
    for workers in ("1", "2"):
        out = tmp_path / f"w{workers}.bt"
        code = main(["learn", "-q", "examples/generated/testbed3.yaml@1-5", "--batch", "2",
                     "--budget", "400", "--seed", "2", "--workers", workers, "--no-timing",
                     "-o", str(out)])  # fmt: skip
        assert code in (0, 1)
        outs.append(re.sub(r"^# command: .*$", "", out.read_text(), flags=re.M))
    assert outs[0] == outs[1]
    assert "--batch 2" in (tmp_path / "w1.bt").read_text().splitlines()[1]
