"""The blackboard: {key} input and output ports, typed keys, errors with a place."""

from __future__ import annotations

import pytest

import btc
from btc.checker import check
from btc.interpreter import Interpreter

v = btc.Vocabulary("ports")


@v.action
def find(ctx, thing: str, where: btc.Output[str]) -> btc.Status:
    where.set(ctx[thing])
    return btc.SUCCESS


@v.action
def go(ctx, place: str) -> btc.Status:
    ctx["log"].append(place)
    return btc.SUCCESS


@v.action
def lie(ctx, where: btc.Output[str]) -> btc.Status:
    where.set(42)
    return btc.SUCCESS


@v.condition
def near(ctx, distance: float) -> bool:
    return distance < 2


MAKERS = [
    pytest.param(lambda text: btc.compile(text, [v], filename="nav.bt"), id="compiled"),
    pytest.param(lambda text: btc.compile(text, [v], trace=True, filename="nav.bt"), id="traced"),
    pytest.param(lambda text: Interpreter(text, [v], filename="nav.bt"), id="interpreted"),
]


@pytest.mark.parametrize("make", MAKERS)
def test_an_output_port_feeds_an_input_port(make):
    tree = make('tree main: sequence(find("cup", {goal}), go({goal}), go("home"))\n')
    ctx = {"cup": "shelf", "log": []}
    assert tree.tick(ctx) is btc.SUCCESS
    assert ctx["log"] == ["shelf", "home"]
    assert tree.blackboard["goal"] == "shelf"


@pytest.mark.parametrize("make", MAKERS)
def test_inputs_can_be_set_from_python_and_are_typed(make):
    tree = make("tree main: near({distance})\n")
    tree.blackboard["distance"] = 1  # an int is a float
    assert tree.tick({}) is btc.SUCCESS
    with pytest.raises(btc.BTRuntimeError, match="holds a float"):
        tree.blackboard["distance"] = "far"


@pytest.mark.parametrize("make", MAKERS)
def test_reading_a_key_that_has_no_value_names_the_leaf(make):
    tree = make("tree main:\n    go({goal})\n")
    with pytest.raises(btc.BTRuntimeError) as info:
        tree.tick({"log": []})
    e = info.value
    assert "action 'go' reads the blackboard key {goal}, which has no value" in e.message
    assert (e.filename, e.line, e.column) == ("nav.bt", 2, 5)


@pytest.mark.parametrize("make", MAKERS)
def test_writing_a_value_of_the_wrong_type_names_the_leaf(make):
    tree = make("tree main: sequence(lie({goal}), go({goal}))\n")
    with pytest.raises(btc.BTRuntimeError, match="action 'lie' wrote 42 to the blackboard key"):
        tree.tick({"log": []})


def report(text):
    return check(btc.parse(text), [v])


def test_an_output_port_needs_a_key():
    (error,) = report('tree main: find("cup", "goal")\n').errors
    assert "is an output port: pass a blackboard key" in error.message


def test_a_key_has_one_type():
    (error,) = report('tree main: sequence(find("cup", {x}), near({x}))\n').errors
    assert "blackboard key {x} is a str" in error.message and "float" in error.message


def test_int_and_float_uses_of_a_key_agree_as_float():
    w = btc.Vocabulary("counts")

    @w.action
    def count(ctx, n: btc.Output[int]) -> btc.Status:
        n.set(1)
        return btc.SUCCESS

    program = check(btc.parse("tree main: sequence(count({d}), near({d}))\n"), [v, w])
    assert program.ok and program.program.key_types == {"d": float}


def test_builtin_decorators_take_literals_only():
    (error,) = report('tree main: repeat({n}) go("x")\n').errors
    assert "takes an int, got the blackboard key {n}" in error.message


def test_signature_shows_output_ports():
    assert v["find"].signature() == "find(thing: str, where: Output[str])"
    assert v["find"].params[1].direction == "out"


def nav2_vocabulary():
    """Just enough of Nav2's node types to run tests/render/xml/nav_replanning.xml: the
    planner writes {path}, the controller reads it; Nav2's control nodes as pass-through
    decorators over the sequences the import puts under them."""
    nav = btc.Vocabulary("nav2")

    @nav.action
    def ComputePathToPose(ctx, goal: str, path: btc.Output[str], planner_id: str) -> btc.Status:
        path.set(f"{planner_id}:{ctx['start']}->{goal}")
        return btc.SUCCESS

    @nav.action
    def FollowPath(ctx, path: str, controller_id: str) -> btc.Status:
        ctx["followed"].append(path)
        return btc.SUCCESS

    @nav.action
    def ClearEntireCostmap(ctx, service_name: str) -> btc.Status:
        return btc.SUCCESS

    nav.add("action", lambda ctx, x=0.0: btc.SUCCESS, name="Spin")
    nav.add("action", lambda ctx, x=0: btc.SUCCESS, name="Wait")
    nav.add("action", lambda ctx, d="", s=0.0: btc.SUCCESS, name="BackUp")
    nav.add("condition", lambda ctx: False, name="GoalUpdated")
    for name, extra in (("RecoveryNode", 1), ("RateController", 1.0)):
        nav.add("decorator", _passing(extra), name=name)
    nav.add("decorator", lambda ctx, child, state: child(), name="PipelineSequence")
    nav.add("decorator", lambda ctx, child, state: child(), name="RoundRobin")
    return nav


def _passing(example):
    if isinstance(example, int):
        return lambda ctx, child, state, n=1: child()
    return lambda ctx, child, state, hz=1.0: child()


@pytest.mark.parametrize("make", [btc.compile, Interpreter])
def test_a_nav2_style_tree_runs_after_import(make):
    from pathlib import Path

    from btc.convert.xml import from_xml

    xml = Path(__file__).parents[1] / "render" / "xml" / "nav_replanning.xml"
    module = from_xml(xml.read_text(), filename=str(xml))
    tree = make(module, [nav2_vocabulary()])
    tree.blackboard["goal"] = "kitchen"
    ctx = {"start": "dock", "followed": []}
    assert tree.tick(ctx) is btc.SUCCESS
    assert ctx["followed"] == ["GridBased:dock->kitchen"]
    assert tree.blackboard["path"] == "GridBased:dock->kitchen"


SUBTREES = """tree main: sequence(fetch("cup", {goal}), visit({goal}), visit("home"))
tree fetch(thing, pose): find({thing}, {pose})
tree visit(place): sequence(go({place}), go({place}))
"""


@pytest.mark.parametrize("make", MAKERS)
def test_subtree_parameters_take_literals_and_remapped_keys(make):
    tree = make(SUBTREES)
    ctx = {"cup": "shelf", "log": []}
    assert tree.tick(ctx) is btc.SUCCESS
    assert ctx["log"] == ["shelf", "shelf", "home", "home"]
    # {pose} inside fetch is the caller's {goal}; the parameters are not blackboard keys
    assert tree.blackboard.data == {"goal": "shelf"}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("tree main: visit(3)\ntree visit(place): go({place})\n", "must be str, got int 3"),
        ("tree main: visit\ntree visit(place): go({place})\n", "takes 1 argument (place), got 0"),
        (
            'tree main: fetch("cup", "x")\ntree fetch(thing, pose): find({thing}, {pose})\n',
            "is written by the tree: pass a blackboard key",
        ),
        ("tree main(x): go({x})\n", "cannot have parameters"),
        (
            'tree main: sequence(find("a", {k}), visit({k}))\ntree visit(place): near({place})\n',
            "blackboard key {k} is a str",
        ),
    ],
)
def test_subtree_parameters_are_checked(text, message):
    errors = report(text).errors
    assert len(errors) == 1 and message in errors[0].message


def test_parameters_round_trip_through_text_and_json():
    from btc.convert.json import from_json, to_json

    module = btc.parse(SUBTREES)
    assert module.trees[1].params == ("thing", "pose")
    assert btc.parse(btc.format(module)) == module
    assert from_json(to_json(module)) == module


def test_a_parameter_declared_twice_is_a_syntax_error():
    with pytest.raises(btc.BTSyntaxError, match="declared twice"):
        btc.parse("tree t(a, a): x\n")
