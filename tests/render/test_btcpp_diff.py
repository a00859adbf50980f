"""btc against a real BehaviorTree.CPP 4 build (issue 12): slow, and skipped where there is no
BehaviorTree.CPP install (``BTCPP_PREFIX``) or no g++, or the driver does not build."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench" / "btcpp"))

import harness  # noqa: E402

import btc  # noqa: E402
from btc.status import FAILURE, RUNNING, SUCCESS  # noqa: E402


def test_the_status_function_is_deterministic_and_uses_every_status():
    seen = {harness.leaf_status("a0", False, t, c) for t in range(1, 30) for c in range(5)}
    assert seen == {SUCCESS, FAILURE, RUNNING}
    conds = {harness.leaf_status("c0", True, t, c) for t in range(1, 30) for c in range(5)}
    assert conds == {SUCCESS, FAILURE}
    assert harness.leaf_status("x", False, 3, 1) is harness.leaf_status("x", False, 3, 1)


def test_btc_side_logs_halts_where_behaviortree_cpp_would():
    # fallback(c0, a0): a0 RUNNING, then c0 succeeds -> a0 is halted after c0's tick, the
    # order BehaviorTree.CPP's ReactiveFallback gives (haltChild after the child that stopped it)
    module = btc.parse("import btcpp_diff\ntree main: fallback(c0, a0)\n")
    vocab = harness.random_vocabulary()
    seen = 0
    for seed in range(40):
        for compiled in (False, True):
            run = harness.btc_run(module, vocab, compiled=compiled, seed=seed)
            for (_status, log), (_prev, before) in zip(run[1:], run, strict=False):
                if ("halt", "a0") in log:
                    assert log == (("tick", "c0"), ("halt", "a0"))
                    assert before[-1] == ("tick", "a0")
                    seen += 1
    assert seen > 0


@pytest.fixture(scope="module")
def driver():
    try:
        return harness.build_driver()
    except harness.Unavailable as e:
        pytest.skip(f"BehaviorTree.CPP differential test: {e}")


@pytest.mark.slow
def test_random_trees_tick_the_same_in_behaviortree_cpp(driver):
    outcomes = harness.random_trees(500, driver)
    bad = [(o.name, o.problems) for o in outcomes if o.problems]
    assert not bad, bad[:5]
    # halts took part (the comparison covers them, docs/semantics.md "Who halts whom")
    assert sum(o.halts for o in outcomes) > 100
    # every form btc exports took part
    assert set(harness.REPORTED_FORMS) <= set().union(*(o.forms for o in outcomes))


@pytest.mark.slow
def test_behaviortree_cpp_files_round_trip_through_btc(driver):
    source = harness.find_source(harness.find_prefix())
    if source is None:
        pytest.skip("BehaviorTree.CPP's source tree not found (set BTCPP_SOURCE)")
    outcomes, _refused = harness.source_files(source, driver)
    bad = [(o.name, o.problems) for o in outcomes if o.problems]
    assert not bad, bad[:5]
    # btc ran some of them itself, halts included
    ran = [o for o in outcomes if "(run by btc)" in o.forms]
    assert len(ran) >= 30 and sum(o.halts for o in ran) > 0
