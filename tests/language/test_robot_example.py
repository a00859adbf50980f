"""The pick-and-place robot of docs/tutorial.md (examples/robot/) works as the tutorial says."""

from __future__ import annotations

import subprocess
import sys
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest

import btc
from btc.cli import main
from btc.interpreter import Interpreter

ROBOT = Path(__file__).resolve().parents[2] / "examples" / "robot"
TREE = ROBOT / "pick_and_place.bt"


@pytest.fixture
def robot(monkeypatch):
    monkeypatch.syspath_prepend(str(ROBOT))
    import btc_robot

    return btc_robot


def play(tree, world_class, ticks=200):
    world = world_class()
    halts = []
    for _ in range(ticks):
        world.time += 1
        status = tree.tick(world)
        record = getattr(tree, "last_record", None)
        if record is not None and record.halted:
            halts.append((world.time, record.halted))
        if status is btc.SUCCESS and world.objects["cup"] == "bin":
            break
    return world, halts


def load(robot, make):
    module = btc.parse(TREE.read_text(), filename=str(TREE))
    return make(module, [robot.vocabulary])


def test_the_robot_delivers_the_cup_after_charging(robot):
    world, halts = play(load(robot, lambda m, v: btc.compile(m, v, trace=True)), robot.World)
    assert world.objects["cup"] == "bin"
    # the low battery preempts the way to the bin: move_to("bin") is halted where it stood
    assert halts == [(12, ["deliver:1"])]
    assert world.log[:5] == ["go shelf", "grip cup", "go bin", "go dock", "stop at 4"]
    # after charging, the delivery starts afresh: a new run of move_to("bin") from the dock
    assert world.log[-3:] == ["charge from 4", "go bin", "drop cup at bin"]
    assert world.time == 38


@pytest.mark.parametrize("make", [btc.compile, Interpreter])
def test_fast_code_and_interpreter_play_the_same_run(robot, make):
    traced, _ = play(load(robot, lambda m, v: btc.compile(m, v, trace=True)), robot.World)
    other, _ = play(load(robot, make), robot.World)
    assert (other.log, other.time, other.battery) == (traced.log, traced.time, traced.battery)


def test_check_with_vocab_option_is_clean(capsys):
    spec = f"{ROBOT / 'btc_robot' / 'vocabulary.py'}:vocabulary"
    assert main(["check", "--strict", "--vocab", spec, str(TREE)]) == 0


def test_the_packages_entry_point_makes_import_robot_work(robot, monkeypatch, capsys):
    tomllib = pytest.importorskip("tomllib")
    project = tomllib.loads((ROBOT / "pyproject.toml").read_text())
    target = project["project"]["entry-points"]["btc.vocabularies"]["robot"]
    point = EntryPoint("robot", target, "btc.vocabularies")

    import importlib.metadata

    from btc import vocabulary as vocab_module

    def entry_points(group=None, **_):
        return [point] if group == "btc.vocabularies" else []

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    monkeypatch.delitem(vocab_module._REGISTRY, "robot", raising=False)
    assert main(["check", "--strict", str(TREE)]) == 0
    vocab_module._REGISTRY.pop("robot", None)


def test_run_script_prints_the_story(tmp_path):
    replay = tmp_path / "run.jsonl"
    done = subprocess.run(
        [sys.executable, str(ROBOT / "run.py"), "--trace", str(replay), "--show", "12"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stderr
    assert 'move_to("bin")  - (halted)' in done.stdout
    assert len(replay.read_text().splitlines()) == 38
