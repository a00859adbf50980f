"""SubTree port remapping, _autoremap and _description (issue 11 and 12): a Nav2-style tree
imports, runs in btc, exports back unchanged, and ticks the same in BehaviorTree.CPP (that
last part needs the differential driver, bench/btcpp/harness.py, and skips without it)."""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import pytest

import btc
from btc.ast import Leaf, Ref
from btc.convert import dumps, load
from btc.convert.xml import BTXMLWarning, from_xml, to_xml

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench" / "btcpp"))

import harness  # noqa: E402

NAV = Path(__file__).parent / "xml" / "nav2_subtrees.xml"


def _answer(ctx: harness.Ctx, name: str, condition: bool = False) -> btc.Status:
    # the differential driver's status function (driver.cpp: leafStatus)
    count = ctx.counts.get(name, 0)
    ctx.counts[name] = count + 1
    ctx.log.append(("tick", name))
    return harness.leaf_status(name, condition, ctx.tick, count, ctx.seed)


def nav_vocabulary() -> btc.Vocabulary:
    """Nav2's node types, answering the driver's statuses; ComputePathToPose writes {path}
    and FollowPath reads it, so the ports really carry values between the trees."""
    vocab = btc.Vocabulary("nav")

    class Leaf_(btc.StatefulAction):
        name = ""

        def halt(self, ctx) -> None:
            ctx.log.append(("halt", self.name))

    @vocab.action
    class ComputePathToPose(Leaf_):
        name = "ComputePathToPose"

        def tick(self, ctx, goal: str, path: btc.Output[str], planner_id: str) -> btc.Status:
            path.set(f"{planner_id} path to {goal}")
            return _answer(ctx, self.name)

    @vocab.action
    class FollowPath(Leaf_):
        name = "FollowPath"

        def tick(self, ctx, path: str, controller_id: str) -> btc.Status:
            ctx.followed.append((path, controller_id))
            return _answer(ctx, self.name)

    @vocab.action
    class ClearEntireCostmap(Leaf_):
        name = "ClearEntireCostmap"

        def tick(self, ctx, service_name: str) -> btc.Status:
            return _answer(ctx, self.name)

    @vocab.action
    class Spin(Leaf_):
        name = "Spin"

        def tick(self, ctx, spin_dist: float) -> btc.Status:
            return _answer(ctx, self.name)

    @vocab.action
    class Wait(Leaf_):
        name = "Wait"

        def tick(self, ctx, wait_duration: int) -> btc.Status:
            return _answer(ctx, self.name)

    @vocab.action
    class BackUp(Leaf_):
        name = "BackUp"

        def tick(self, ctx, backup_dist: float, backup_speed: float) -> btc.Status:
            return _answer(ctx, self.name)

    @vocab.condition
    def GoalUpdated(ctx) -> bool:  # noqa: N802 - Nav2's name
        return _answer(ctx, "GoalUpdated", condition=True) is btc.SUCCESS

    return vocab


def run_btc(module, *, compiled: bool, seed: int, ticks: int = harness.TICKS):
    vocab = nav_vocabulary()
    tree = btc.compile(module, [vocab]) if compiled else btc.Interpreter(module, [vocab])
    tree.blackboard["goal"] = "kitchen"
    tree.blackboard["path"] = "none"
    tree.blackboard["controller"] = "FollowPath"
    ctx = harness.Ctx(seed)
    ctx.followed = []
    out = []
    for t in range(1, ticks + 1):
        ctx.tick, ctx.log = t, []
        out.append((tree.tick(ctx).name, tuple(ctx.log)))
    return out, ctx.followed


def test_subtree_ports_become_tree_parameters_and_references_bind_them():
    module = load(NAV)
    trees = {t.name: t for t in module.trees}
    assert trees["ComputePath"].params == ("goal", "path")
    assert trees["Follow"].params == ()
    text = dumps(module, "bt")
    assert "tree ComputePath(goal, path):" in text
    assert 'sequence(ComputePath({goal}, {path}), _autoremap("true") Follow)' in text
    assert '_autoremap("true") _description("clear, spin, wait, back up") RecoveryActions' in text


def test_the_nav2_style_tree_runs_in_btc_with_values_through_the_ports():
    module = load(NAV)
    for compiled in (False, True):
        followed = []
        for seed in range(10):
            _, got = run_btc(module, compiled=compiled, seed=seed)
            followed += got
        # FollowPath read the path ComputePathToPose wrote through the SubTree's remapped
        # {path}, and the caller's {controller} through _autoremap
        assert ("GridBased path to kitchen", "FollowPath") in followed


def test_the_nav2_style_tree_exports_back_unchanged():
    original = NAV.read_text(encoding="utf-8")
    module = btc.parse(dumps(load(NAV), "bt"))
    xml = to_xml(module)

    def trees(text: str) -> str:
        body = text.split("<BehaviorTree", 1)[1].split("<TreeNodesModel>")[0]
        return "\n".join(line.strip() for line in body.splitlines() if line.strip())

    assert trees(xml) == trees(original)
    assert (
        '<output_port name="path" type="std::string"/>'
        in xml.split('<SubTree ID="ComputePath">')[1]
    )


def test_bt_tree_parameters_export_as_subtree_ports():
    module = btc.parse(
        'tree main: visit("home", {pose})\ntree visit(place, at): go({place}, {at})\n'
    )
    xml = to_xml(module)
    assert '<SubTree ID="visit" place="home" at="{pose}"/>' in xml
    back = from_xml(xml)
    assert back.trees[0].body == Leaf("visit", ("home", Ref("pose")))
    assert back.trees[1].params == ("place", "at")


def test_a_subtree_that_leaves_a_port_unremapped_binds_the_key_of_that_name():
    text = (
        '<root BTCPP_format="4" main_tree_to_execute="main"><BehaviorTree ID="main"><Sequence>'
        '<SubTree ID="s" goal="{target}"/><SubTree ID="s"/></Sequence></BehaviorTree>'
        '<BehaviorTree ID="s"><go to="{goal}"/></BehaviorTree></root>'
    )
    body = from_xml(text).trees[0].body
    assert body.children[0] == Leaf("s", (Ref("target"),))
    assert body.children[1] == Leaf("s", (Ref("goal"),))


def test_export_warns_when_a_subtree_would_not_see_keys_btc_shares():
    module = btc.parse(
        'tree main: sequence(sub, _autoremap("true") sub2)\n'
        "tree sub: go({goal})\ntree sub2: go({goal})\n"
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", BTXMLWarning)
        to_xml(module, guessed=lambda guess: None)  # 'go' is in no vocabulary: not this test
    messages = [str(w.message) for w in caught]
    assert len(messages) == 1 and "tree 'sub' uses {goal}" in messages[0]


def test_description_and_autoremap_are_checked():
    bad = [
        ('tree main: _autoremap("true") go\n', "applies to a tree reference"),
        ('tree main: _autoremap("maybe") s\ntree s: go\n', "must be"),
        ('tree main: _autoremap("false") s\ntree s: go({k})\n', "its own keys"),
        ("tree main: _description(1) go\n", "takes one string"),
    ]
    vocab = btc.Vocabulary("v")

    @vocab.action
    def go(ctx, k: str = "") -> btc.Status:
        return btc.SUCCESS

    for source, message in bad:
        report = btc.check(btc.parse(source), [vocab])
        assert any(message in d.message for d in report.errors), (source, report.errors)
    twice = btc.parse(
        'tree main: sequence(_autoremap("true") s, _autoremap("true") go)\ntree s: go\n'
    )
    report = btc.check(twice, [vocab])
    assert [d.message for d in report.errors] == [
        "'_autoremap' applies to a tree reference (a SubTree in XML)"
    ]
    ok = btc.parse('tree main: _description("d") _autoremap("false") s\ntree s: go\n')
    assert btc.compile(ok, [vocab]).tick(None) is btc.SUCCESS
    assert btc.Interpreter(ok, [vocab]).tick(None) is btc.SUCCESS


def test_metadata_decorators_are_nodes_of_the_running_tree_so_traces_match_the_source():
    vocab = btc.Vocabulary("v")

    @vocab.action
    class go(btc.StatefulAction):  # noqa: N801 - a leaf name
        def tick(self, ctx) -> btc.Status:
            ctx.append("tick")
            return btc.RUNNING if len(ctx) == 1 else btc.SUCCESS

        def halt(self, ctx) -> None:
            ctx.append("halt")

    source = 'tree main: fallback(c, _description("d") go)\n'

    @vocab.condition
    def c(ctx) -> bool:
        return len(ctx) >= 1

    for compiled in (False, True):
        module = btc.parse(source)
        tree = (
            btc.compile(module, [vocab], trace=True)
            if compiled
            else btc.Interpreter(module, [vocab])
        )
        records = []
        tree.observe(records.append)
        log: list[str] = []
        assert tree.tick(log) is btc.RUNNING
        assert tree.tick(log) is btc.SUCCESS  # c succeeds: go is halted through the decorator
        assert log == ["tick", "halt"]
        assert "main:1" in records[0].statuses  # the decorator, at its source address


@pytest.fixture(scope="module")
def driver():
    try:
        return harness.build_driver()
    except harness.Unavailable as e:
        pytest.skip(f"BehaviorTree.CPP differential test: {e}")


def test_the_nav2_style_tree_ticks_the_same_in_behaviortree_cpp(driver, tmp_path):
    text = NAV.read_text(encoding="utf-8")
    spec = harness.leaf_spec(text, harness._builtin_names())
    module = load(NAV)
    back = tmp_path / "back.xml"
    back.write_text(to_xml(btc.parse(dumps(module, "bt"))), encoding="utf-8")
    seeds = range(8)
    jobs = [harness.Job(path, spec, seed=s) for path in (NAV, back) for s in seeds]
    results = harness.run_driver(driver, jobs)
    assert all("error" not in r for r in results), results[0]
    halts = 0
    for i, seed in enumerate(seeds):
        cpp = harness.events(results[i])
        assert harness.events(results[len(seeds) + i]) == cpp  # the re-exported XML
        for compiled in (False, True):
            mine, _ = run_btc(module, compiled=compiled, seed=seed)
            assert mine == cpp, (seed, compiled, harness._first_difference(mine, cpp))
        halts += sum(1 for _, log in cpp for e, _ in log if e == "halt")
    assert halts > 0  # preemption took part


def test_the_equals_shorthand_remaps_the_key_of_the_ports_name():
    text = (
        '<root BTCPP_format="4" main_tree_to_execute="main"><BehaviorTree ID="main">'
        '<SubTree ID="s" goal="{=}"/></BehaviorTree>'
        '<BehaviorTree ID="s"><go to="{goal}"/></BehaviorTree></root>'
    )
    module = from_xml(text)
    assert module.trees[0].body == Leaf("s", (Ref("goal"),))
    assert '<SubTree ID="s" goal="{goal}"/>' in to_xml(module)
