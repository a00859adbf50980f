"""Issue 24, item 6: ``btc tick TREE --vocab MODULE:ATTR`` ticks a tree of any vocabulary, prints
its statuses and writes the replay file ``btc run --trace``'s records are made of."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from btc.cli import main
from btc.trace import read_replay

ROBOT = Path(__file__).resolve().parent.parent / "examples" / "robot"
VOCAB = f"{ROBOT / 'btc_robot' / 'vocabulary.py'}:vocabulary"
WORLD = f"{ROBOT / 'btc_robot' / 'vocabulary.py'}:World"

BOT = '''\
import btc

vocab = btc.Vocabulary("bot")


@vocab.action
def ok(ctx) -> btc.Status:
    return btc.SUCCESS


@vocab.action
def boom(ctx) -> btc.Status:
    raise RuntimeError("the motor is on fire")


class Counter:
    """A context that is done after three ticks."""

    def __init__(self):
        self.ticks = 0

    def pre_tick(self):
        self.ticks += 1

    def done(self):
        return self.ticks >= 3
'''


def run(capsys, *argv) -> tuple[int, str, str]:
    try:
        code = main([str(a) for a in argv])
    except SystemExit as e:
        code = e.code
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


@pytest.fixture
def bot(tmp_path) -> Path:
    (tmp_path / "bot.py").write_text(BOT)
    return tmp_path


def test_tick_prints_each_ticks_root_status_and_a_last_line(capsys, bot):
    tree = bot / "t.bt"
    tree.write_text("import bot\nimport timing\ntree main: delay(3) ok\n")
    code, out, _ = run(capsys, "tick", tree, "--vocab", f"{bot / 'bot.py'}:vocab")
    assert code == 0
    # the default context's clock counts ticks: delay(3) waits ticks 1-3
    assert out.splitlines() == [
        "tick 1: running",
        "tick 2: running",
        "tick 3: running",
        "tick 4: success",
        "success after 4 ticks",
    ]


def test_tick_plays_the_robot_example_as_its_hand_written_runner_does(capsys):
    code, out, _ = run(capsys, "tick", ROBOT / "pick_and_place.bt", "--vocab", VOCAB,
                       "--context", WORLD, "-q")  # fmt: skip
    assert code == 0
    by_hand = subprocess.run(
        [sys.executable, str(ROBOT / "run.py")], capture_output=True, text=True, check=True
    ).stdout.splitlines()[0]  # "SUCCESS after 38 ticks; cup in the bin, ..."
    assert by_hand.lower().startswith(out.strip())


def test_tick_trace_writes_a_replay_file_that_render_highlight_reads(capsys, tmp_path):
    trace = tmp_path / "run.jsonl"
    code, out, _ = run(capsys, "tick", ROBOT / "pick_and_place.bt", "--vocab", VOCAB,
                       "--context", WORLD, "--trace", trace)  # fmt: skip
    assert code == 0
    records = read_replay(trace.read_text(), filename=str(trace))
    ticks = int(out.splitlines()[-2].split()[2])  # "success after N ticks"
    assert [r["tick"] for r in records] == list(range(1, ticks + 1))
    assert records[-1]["status"] == "success" and records[-1]["nodes"]["main:"] == "success"
    code, _, _ = run(capsys, "render", ROBOT / "pick_and_place.bt", "--vocab", VOCAB,
                     "-o", tmp_path / "t.dot", "--highlight", trace, "--tick", 12)  # fmt: skip
    assert code == 0


def test_tick_json_is_one_object_with_every_ticks_record(capsys, tmp_path):
    trace = tmp_path / "run.jsonl"
    code, out, _ = run(capsys, "tick", ROBOT / "pick_and_place.bt", "--vocab", VOCAB,
                       "--context", WORLD, "--json", "--trace", trace)  # fmt: skip
    assert code == 0
    data = json.loads(out)
    assert data["status"] == "success" and data["root"] == "main" and data["done"] is True
    assert data["trace"] == read_replay(trace.read_text())
    assert data["ticks"] == len(data["trace"])


def test_tick_stops_at_the_first_success_without_a_done_hook(capsys, bot):
    tree = bot / "t.bt"
    tree.write_text("import bot\ntree main: ok\n")
    code, out, _ = run(capsys, "tick", tree, "--vocab", f"{bot / 'bot.py'}:vocab", "-q")
    assert code == 0 and out == "success after 1 tick\n"


def test_tick_keep_going_ticks_every_tick(capsys, bot):
    tree = bot / "t.bt"
    tree.write_text("import bot\ntree main: ok\n")
    code, out, _ = run(capsys, "tick", tree, "--vocab", f"{bot / 'bot.py'}:vocab",
                       "--ticks", 5, "--keep-going", "-q")  # fmt: skip
    assert code == 0 and out == "success after 5 ticks\n"


def test_tick_stops_when_the_contexts_done_says_so(capsys, bot):
    tree = bot / "t.bt"
    tree.write_text("import bot\ntree main: ok\n")
    spec = f"{bot / 'bot.py'}"
    code, out, _ = run(capsys, "tick", tree, "--vocab", f"{spec}:vocab",
                       "--context", f"{spec}:Counter", "-q")  # fmt: skip
    assert code == 0 and out == "success after 3 ticks\n"


def test_tick_says_when_it_ran_out_of_ticks(capsys, bot):
    tree = bot / "t.bt"
    tree.write_text("import bot\nimport timing\ntree main: delay(10) ok\n")
    code, out, _ = run(capsys, "tick", tree, "--vocab", f"{bot / 'bot.py'}:vocab",
                       "--ticks", 2, "-q")  # fmt: skip
    assert code == 0 and out == "running after 2 ticks (not done: stopped at --ticks)\n"


def test_a_leaf_that_raises_is_an_error_at_its_place_exit_2(capsys, bot):
    tree = bot / "t.bt"
    tree.write_text("import bot\ntree main: boom\n")
    code, _, err = run(capsys, "tick", tree, "--vocab", f"{bot / 'bot.py'}:vocab")
    assert code == 2
    assert err.startswith(f"{tree}:2:12: error: ") and "the motor is on fire" in err


def test_a_context_that_cannot_be_loaded_is_an_error_exit_2(capsys, bot):
    tree = bot / "t.bt"
    tree.write_text("import bot\ntree main: ok\n")
    code, _, err = run(capsys, "tick", tree, "--vocab", f"{bot / 'bot.py'}:vocab",
                       "--context", f"{bot / 'bot.py'}:Nope")  # fmt: skip
    assert code == 2 and "--context" in err and "no attribute 'Nope'" in err
