"""timeout, delay and cooldown over an injected tick clock, compiled and interpreted."""

from __future__ import annotations

import pytest

import btc
from btc.interpreter import Interpreter
from btc.timing import TickClock, context_clock

v = btc.Vocabulary("timed")


@v.action
class walk(btc.StatefulAction):
    def start(self, ctx) -> btc.Status:
        ctx.log.append("start")
        return self.tick(ctx)

    def tick(self, ctx) -> btc.Status:
        ctx.log.append("walk")
        return ctx.outcome

    def halt(self, ctx) -> None:
        ctx.log.append("halt")


class Ctx:
    def __init__(self):
        self.clock = TickClock()
        self.log: list[str] = []
        self.outcome = btc.RUNNING


MAKERS = [
    pytest.param(lambda text: btc.compile(text, [v]), id="compiled"),
    pytest.param(lambda text: btc.compile(text, [v], trace=True), id="traced"),
    pytest.param(lambda text: Interpreter(text, [v]), id="interpreted"),
]


def run(tree, ctx, ticks, outcomes=None):
    statuses = []
    for i in range(ticks):
        if outcomes is not None:
            ctx.outcome = outcomes[i]
        statuses.append(tree.tick(ctx).name[0])
        ctx.clock.advance()
    return "".join(statuses)


@pytest.mark.parametrize("make", MAKERS)
def test_timeout_fails_after_the_limit_and_halts_its_child(make):
    tree = make("import timing\ntree main: timeout(3) walk\n")
    ctx = Ctx()
    assert run(tree, ctx, 5) == "RRRFR"
    assert ctx.log == ["start", "walk", "walk", "walk", "halt", "start", "walk"]


@pytest.mark.parametrize("make", MAKERS)
def test_timeout_passes_a_child_that_completes_in_time(make):
    tree = make("import timing\ntree main: timeout(3) walk\n")
    ctx = Ctx()
    assert run(tree, ctx, 3, [btc.RUNNING, btc.SUCCESS, btc.RUNNING]) == "RSR"
    assert ctx.log == ["start", "walk", "walk", "start", "walk"]


@pytest.mark.parametrize("make", MAKERS)
def test_delay_waits_before_ticking_its_child(make):
    tree = make("import timing\ntree main: delay(2) walk\n")
    ctx = Ctx()
    assert run(tree, ctx, 5, [btc.SUCCESS] * 5) == "RRSRR"
    assert ctx.log == ["start", "walk"]


@pytest.mark.parametrize("make", MAKERS)
def test_cooldown_refuses_its_child_for_a_period_after_it_completes(make):
    tree = make("import timing\ntree main: cooldown(3) walk\n")
    ctx = Ctx()
    assert run(tree, ctx, 6, [btc.SUCCESS] * 6) == "SFFSFF"


@pytest.mark.parametrize("compiled", [True, False])
def test_cooldown_remembers_while_its_parent_skips_it(compiled):
    w = btc.Vocabulary("skip")

    @w.condition
    def busy(ctx) -> bool:
        return ctx.busy

    text = "import timing\ntree main: fallback(busy, cooldown(4) walk)\n"
    tree = btc.compile(text, [v, w]) if compiled else Interpreter(text, [v, w])
    ctx = Ctx()
    ctx.outcome = btc.SUCCESS
    ctx.busy = False
    tree.tick(ctx)  # walk succeeds: the cooldown starts at t=0
    ctx.busy = True
    ctx.clock.advance(2)
    tree.tick(ctx)  # skipped (not RUNNING: not halted, keeps its state)
    ctx.busy = False
    ctx.clock.advance(1)
    assert tree.tick(ctx) is btc.FAILURE  # t=3 < 4
    ctx.clock.advance(1)
    assert tree.tick(ctx) is btc.SUCCESS


def test_the_default_clock_is_monotonic_seconds_and_a_context_may_give_its_own():
    assert isinstance(context_clock(object()), float)
    assert context_clock({"clock": lambda: 7}) == 7


def test_a_fixed_clock_vocabulary():
    from btc.timing import timing_vocabulary

    clock = TickClock()
    tree = btc.compile("import timing\ntree main: timeout(1) walk\n", [v, timing_vocabulary(clock)])
    ctx = Ctx()
    assert tree.tick(ctx) is btc.RUNNING
    clock.advance()
    assert tree.tick(ctx) is btc.FAILURE
