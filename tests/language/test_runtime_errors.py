"""Runtime errors name the leaf, its file, line and column, compiled or interpreted."""

from __future__ import annotations

import pytest

import btc
from btc.interpreter import Interpreter

v = btc.Vocabulary("faulty")


@v.condition
def near(ctx, i: int) -> bool:
    return ctx["near"][i]


@v.condition
def habit(ctx) -> bool:
    return btc.SUCCESS  # a py_trees habit: conditions return truth values in btc


@v.condition(inline="{ctx}['cells'][{i}]")
def cell(ctx, i: int) -> bool:
    return ctx["cells"][i]


@v.action
def go(ctx) -> btc.Status:
    return ctx.get("go", btc.SUCCESS)


@v.action
def crash(ctx, why: str) -> btc.Status:
    raise ValueError(why)


@v.decorator
def twice(ctx, child, state) -> btc.Status:
    child()
    return child()


@v.action
class Wander(btc.StatefulAction):
    def tick(self, ctx) -> btc.Status:
        raise KeyError("lost")


v.add("action", Wander, name="wander")

BOTH = [
    pytest.param(
        lambda text, **kw: btc.compile(text, [v], filename="robot.bt", **kw), id="compiled"
    ),
    pytest.param(
        lambda text, **kw: Interpreter(text, [v], filename="robot.bt", **kw), id="interpreted"
    ),
]


def error_of(make, text, ctx):
    tree = make(text)
    with pytest.raises(btc.BTRuntimeError) as info:
        tree.tick(ctx)
    return info.value


@pytest.mark.parametrize("make", BOTH)
def test_condition_returning_a_status_names_the_condition(make):
    e = error_of(
        make,
        "tree main:\n    sequence:\n        near(0)\n        habit\n        go\n",
        {"near": [True]},
    )
    assert "condition 'habit'" in e.message and "Status.SUCCESS" in e.message
    assert (e.filename, e.line, e.column) == ("robot.bt", 4, 9)
    assert "^" in e.render()


@pytest.mark.parametrize("make", BOTH)
def test_action_returning_a_non_status_names_the_action(make):
    e = error_of(make, "tree main: sequence(near(0), go)\n", {"near": [True], "go": 1})
    assert "action 'go' returned 1" in e.message
    assert (e.line, e.column) == (1, 30)


@pytest.mark.parametrize("make", BOTH)
def test_leaf_that_raises_is_named_with_its_place_and_cause(make):
    e = error_of(
        make,
        'tree main:\n    fallback:\n        near(1)\n        crash("boom")\n',
        {"near": [False, False]},
    )
    assert "action 'crash' raised ValueError: boom" in e.message
    assert (e.line, e.column) == (4, 9)
    assert isinstance(e.__cause__, ValueError)


@pytest.mark.parametrize("make", BOTH)
def test_the_leaf_named_is_the_one_that_raised_among_equal_names(make):
    # near(0) is fine, near(5) is out of range: both are in one boolean expression
    e = error_of(make, "tree main: sequence(near(0), near(5), go)\n", {"near": [True]})
    assert "condition 'near' raised IndexError" in e.message
    assert e.column == 30


@pytest.mark.parametrize("make", BOTH)
def test_inline_template_failure_names_the_condition(make):
    e = error_of(make, "tree main: fallback(cell(0), cell(9), go)\n", {"cells": [False]})
    assert "condition 'cell' raised IndexError" in e.message
    assert e.column == 30


@pytest.mark.parametrize("make", BOTH)
def test_leaf_under_a_decorator_is_blamed_not_the_decorator(make):
    e = error_of(make, 'tree main:\n    twice crash("x")\n', {})
    assert "action 'crash'" in e.message and (e.line, e.column) == (2, 11)


@pytest.mark.parametrize("make", BOTH)
def test_stateful_action_that_raises_is_named(make):
    e = error_of(make, "tree main: sequence(go, wander)\n", {})
    assert "action 'wander' raised KeyError" in e.message and e.column == 25


@pytest.mark.parametrize("make", BOTH)
def test_leaf_of_an_imported_file_names_that_file(make, tmp_path):
    (tmp_path / "lib.bt").write_text('tree helper:\n    crash("deep")\n')
    main = tmp_path / "main.bt"
    main.write_text('import "lib.bt"\ntree main: fallback(near(0), helper)\n')
    module = btc.parse(main.read_text(), filename=str(main))
    tree = btc.compile(module, [v]) if make is BOTH[0].values[0] else Interpreter(module, [v])
    with pytest.raises(btc.BTRuntimeError) as info:
        tree.tick({"near": [False]})
    e = info.value
    assert e.filename.endswith("lib.bt") and (e.line, e.column) == (2, 5)


@pytest.mark.parametrize("make", BOTH)
def test_interrupts_pass_through_unchanged(make):
    w = btc.Vocabulary("interrupted")

    @w.action
    def stop(ctx) -> btc.Status:
        raise KeyboardInterrupt

    tree = btc.compile("tree main: stop\n", [w]) if make is BOTH[0].values[0] else None
    tree = tree or Interpreter("tree main: stop\n", [w])
    with pytest.raises(KeyboardInterrupt):
        tree.tick(None)


@pytest.mark.parametrize("make", BOTH)
@pytest.mark.parametrize(
    "body",
    ["sequence*(near(0), go)", "fallback*(not near(0), go)", "parallel(1, go, near(0))"],
)
def test_a_non_status_is_caught_in_memory_controls_and_parallel_too(make, body):
    # These paths branch on FAILURE / RUNNING and let anything else pass as SUCCESS: the
    # compiled tree once did, without an error.
    e = error_of(make, f"tree main: {body}\n", {"near": [True], "go": 1})
    assert "action 'go' returned 1" in e.message
    assert e.filename == "robot.bt" and e.line == 1
