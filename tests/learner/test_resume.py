"""Rule candidates resumed from T's checkpoints (issue 8, "cheaper episodes, exactly"): the same
outcome and trace as a replay from the start, and the same learning run, with fewer ticks."""

from __future__ import annotations

from pathlib import Path

import pytest
from btc.stdlib.learner.fitness import Budget, Evaluator
from btc.stdlib.learner.learner import Learner, Settings, compose
from btc.stdlib.platformer.task import PlatformerTask

from btc.ast import Leaf, Sequence

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def first_tick(trace, cond: Leaf) -> int | None:
    bit = 1 << trace.conditions.index(cond)
    return next((t for t, m in enumerate(trace.masks) if m & bit), None)


@pytest.mark.parametrize("name", ["testbed2", "testbed3"])
def test_a_resumed_rule_candidate_plays_its_whole_episode(name):
    task = PlatformerTask([EXAMPLES / f"{name}.yaml"])
    base = compose(
        [Leaf("obstacle", (1, 0))], Sequence([Leaf("jump"), Leaf("right")]), Leaf("right")
    )
    trace = task.trace(base, 0)
    checked = 0
    for cond in trace.conditions[::3]:
        tick = first_tick(trace, cond)
        if not tick:
            continue
        for acts in (Leaf("jump"), Sequence([Leaf("right"), Leaf("shoot")]), Leaf("left")):
            candidate = compose([cond], acts, base)
            whole = task.trace(candidate, 0)
            resumed = task.trace(candidate, 0, resume=(base, tick))
            assert resumed.outcome.fitness == whole.outcome.fitness
            assert resumed.outcome.ticks == whole.outcome.ticks
            assert resumed.outcome.status == whole.outcome.status
            assert (resumed.xs, resumed.masks, resumed.effects) == (
                whole.xs,
                whole.masks,
                whole.effects,
            )
            assert resumed.outcome.cost <= whole.outcome.cost
            run = task.run(candidate, 0, resume=(base, tick))
            assert (run.fitness, run.ticks, run.status) == (
                whole.outcome.fitness,
                whole.outcome.ticks,
                whole.outcome.status,
            )
            checked += 1
    assert checked >= 5


def test_resuming_changes_no_learning_result_only_the_ticks_simulated():
    def learn(resumable: bool):
        task = PlatformerTask([EXAMPLES / "testbed2.yaml"])
        task.resumable = resumable
        with Evaluator(task, budget=Budget(episodes=400)) as ev:
            result = Learner(ev, Settings(seed=2, antibloat=False)).run()
            return result.tree, result.fitness, ev.episodes, ev.ticks

    plain, resumed = learn(False), learn(True)
    assert resumed[:3] == plain[:3]
    assert resumed[3] < plain[3]
