"""The planning agent, ``btc play`` and demo files (docs/demos.md)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from btc.stdlib.platformer.agents.astar import AStarAgent
from btc.stdlib.platformer.agents.human import Controls, HumanAgent, TerminalKeys
from btc.stdlib.platformer.agents.scripted import ScriptAgent
from btc.stdlib.platformer.demo import DemoError, load_demo
from btc.stdlib.platformer.engine import DOWN, JUMP, LEFT, RIGHT, SPEED
from btc.stdlib.platformer.episode import run_episode
from btc.stdlib.platformer.levels import load_level, load_spec
from btc.stdlib.platformer.play import PLAY_STALL_TICKS, play
from btc.stdlib.platformer.script import parse_script

from btc.cli import main
from btc.errors import BTError

ROOT = Path(__file__).resolve().parents[2]
MARIO = str(ROOT / "examples" / "mario.bt")
TESTBED1 = str(ROOT / "examples" / "testbed1.yaml")
GEN2 = str(ROOT / "examples" / "generated" / "testbed2.yaml")


def cli(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = main(["play", *argv])
    except SystemExit as e:  # argparse usage errors
        code = e.code
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def keys_of(agent, level, **kw) -> tuple[bytes, object]:
    keys = bytearray()
    result = play(agent, level, on_tick=lambda w, ctx: keys.append(ctx.keys), **kw)
    return bytes(keys), result


# -- the planning agent ------------------------------------------------------------------------


def test_astar_is_deterministic():
    level = load_spec(f"{GEN2}@3")
    first = keys_of(AStarAgent(150), level, max_ticks=80)
    second = keys_of(AStarAgent(150), level, max_ticks=80)
    assert first == second
    assert len(first[0]) == 80
    # reset() makes a used agent play like a new one
    agent = AStarAgent(150)
    keys_of(agent, level, max_ticks=30)
    assert keys_of(agent, level, max_ticks=80) == first


def test_astar_a_winning_node_is_the_best_there_is(tmp_path):
    """A win clamps x to the exit and zeroes xa; by the Java cost alone a node still running a
    tile short of the exit looked closer (original/lvl-9 was lost in front of the flag)."""
    from btc.stdlib.platformer.agents import astar

    rows = ["-" * 40] * 12 + ["-" * 35 + "F" + "-" * 4, "--M" + "-" * 32 + "#" + "-" * 4]
    path = tmp_path / "flag.txt"
    path.write_text("\n".join(rows + ["X" * 40] * 2) + "\n")
    world = load_level(path).world()
    while world.mario.x < 30 * 16:  # run right up to the block under the flag
        world.step(RIGHT | SPEED)
    agent = AStarAgent(budget=4000)
    agent._start_search(world.__deepcopy__({}))
    agent._search(4000)
    assert agent.best.world.status == "WIN"
    assert agent.best.cost() == astar._WIN_COST
    assert all(n.cost() > astar._WIN_COST for _, _, n in agent.pool if n.world is not None)


def test_astar_does_not_change_the_world_it_plans_in():
    level = load_level(TESTBED1)
    world = level.world()
    before = world.state()
    AStarAgent(100).act(world)
    assert world.state() == before


def test_astar_advise_is_a_fresh_search_from_the_state_given(tmp_path):
    path = tmp_path / "gap.txt"
    path.write_text(GAP_MAP + "\n")
    world = load_level(path).world()
    while world.mario.x < 17 * 16:  # run right up to the gap
        world.step(RIGHT | SPEED)
    before = world.state()
    used = AStarAgent(100)
    play(used, load_level(TESTBED1), max_ticks=20)  # an episode in progress is forgotten
    keys = used.advise(world)
    assert keys == AStarAgent(100).advise(world)
    assert world.state() == before
    assert 0 < used.nodes <= 100
    advice = []  # running on into the gap, the planner would jump before it
    while world.mario.x < 20 * 16:
        advice.append(used.advise(world))
        world.step(RIGHT | SPEED)
    assert any(k & JUMP for k in advice)


def test_astar_wins_an_easy_generated_level():
    level = load_spec(f"{GEN2}@5")  # walking enemies, no gaps
    agent = AStarAgent(200)
    result = play(agent, level)
    assert result.status == "win"
    assert result.hurts == 0
    assert agent.nodes > 0


def test_astar_budget_bounds_the_simulations_per_tick():
    level = load_level(TESTBED1)
    agent = AStarAgent(7)
    result = play(agent, level, max_ticks=20)
    assert 0 < agent.nodes <= 7 * result.ticks
    with pytest.raises(ValueError):
        AStarAgent(0)


GAP_MAP = "\n".join(["-" * 60] * 13 + ["--M" + "-" * 54 + "F--", "X" * 20 + "-" * 4 + "X" * 36])


def test_astar_jumps_the_gap_that_running_right_falls_into(tmp_path):
    path = tmp_path / "gap.txt"
    path.write_text(GAP_MAP + "\n")
    level = load_level(path)
    blind = play(ScriptAgent([RIGHT | SPEED] * 300), level)
    assert blind.status == "dead"
    planned = play(AStarAgent(100), level)
    assert planned.status == "win" and planned.hurts == 0


#: A passage one tile high under a wall up to the top of the map: a large Mario gets through
#: only by sliding under it ducked (original/lvl-2 has one).
PASSAGE_MAP = "\n".join(
    ["-" * 20 + "X" * 2 + "-" * 18] * 13 + ["--M" + "-" * 32 + "F" + "-" * 4, "X" * 40, "X" * 40]
)


def test_astar_slides_under_a_passage_one_tile_high_once_stalled(tmp_path):
    path = tmp_path / "passage.txt"
    path.write_text(PASSAGE_MAP + "\n")
    level = load_level(path)
    keys, result = keys_of(AStarAgent(200), level, stall_ticks=200)
    assert result.status == "win" and result.hurts == 0
    assert DOWN in keys


def test_astar_without_ducking_is_stuck_at_a_passage_one_tile_high(tmp_path):
    path = tmp_path / "passage.txt"
    path.write_text(PASSAGE_MAP + "\n")
    keys, result = keys_of(AStarAgent(200, duck_after=None), load_level(path), stall_ticks=200)
    assert result.stalled
    assert not any(k & DOWN for k in keys)


def test_astar_plays_the_java_actions_until_it_is_stalled():
    """Ducking is only tried once Mario has not got further for ``duck_after`` ticks."""
    level = load_spec(f"{GEN2}@3")
    assert keys_of(AStarAgent(150), level, max_ticks=120) == keys_of(
        AStarAgent(150, duck_after=None), level, max_ticks=120
    )
    with pytest.raises(ValueError):
        AStarAgent(10, duck_after=-1)


# -- play --------------------------------------------------------------------------------------


def test_play_ends_an_episode_without_progress_as_a_stall():
    level = load_level(TESTBED1)
    result = play(ScriptAgent(parse_script("R*10")), level, stall_ticks=40)
    assert result.stalled and result.status == "timeout"
    assert result == run_episode(ScriptAgent(parse_script("R*10")), level, stall_ticks=40)


#: Mario walled in: a wall up to the top of the map, nothing to slide under.
WALLED_MAP = "\n".join(["-" * 12 + "X" * 2 + "-" * 16] * 14 + ["--M" + "-" * 24 + "F--", "X" * 30])


def test_btc_play_ends_a_stuck_planner_within_the_default_stall_bound(capsys, tmp_path):
    """The planner used to spend its budget on every tick of the 3000-tick clock here."""
    path = tmp_path / "walled.txt"
    path.write_text(WALLED_MAP + "\n")
    code, out, _ = cli(capsys, str(path), "--agent", "astar:20", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["stalled"] is True and data["status"] == "timeout"
    # Mario gets no further than the wall within 200 ticks; the clock had 3000
    assert PLAY_STALL_TICKS <= data["ticks"] <= PLAY_STALL_TICKS + 200
    assert data["nodes"] <= 20 * data["ticks"]


def test_btc_play_stall_ticks_option(capsys, tmp_path):
    code, out, _ = cli(capsys, TESTBED1, "--agent", "keys:R*10", "--stall-ticks", "25", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["stalled"] is True
    level = load_level(TESTBED1)
    assert data["ticks"] == run_episode(ScriptAgent([RIGHT] * 10), level, stall_ticks=25).ticks
    code, _, err = cli(capsys, TESTBED1, "--stall-ticks", "0")
    assert code == 2 and "--stall-ticks" in err


def test_play_of_a_tree_is_run_episode():
    from btc.stdlib.platformer.play import load_tree

    level = load_spec(f"{GEN2}@2")
    tree = load_tree(MARIO, record=False)
    ours = play(tree, level, record=True)
    theirs = run_episode(tree, level, trace=True)
    assert ours == theirs
    assert ours.trace == theirs.trace


def test_recording_does_not_change_what_the_agent_does():
    level = load_level(TESTBED1)
    plain = keys_of(AStarAgent(60), level, max_ticks=50)
    recorded = keys_of(AStarAgent(60), level, max_ticks=50, record=True)
    assert plain[0] == recorded[0]
    assert plain[1] == recorded[1]


def test_script_agent_plays_like_the_script():
    level = load_level(TESTBED1)
    script = parse_script("R*20,RJ*8,-*3,LS*5")
    keys, result = keys_of(ScriptAgent(script), level, max_ticks=40)
    assert list(keys) == script + [0] * (40 - len(script))
    assert result.ticks == 40


# -- btc play and demo files -------------------------------------------------------------------


def test_play_record_round_trip(capsys, tmp_path):
    demo_path = tmp_path / "demos" / "d.jsonl"
    demo_path.parent.mkdir()
    script = "R*30,RJ*10,R*20"
    code, out, _ = cli(capsys, TESTBED1, "--agent", f"keys:{script}", "--record", str(demo_path))
    assert code == 0 and "wrote" in out
    demo = load_demo(demo_path)
    level = load_level(TESTBED1)
    # (the script ends after 60 ticks: the episode ends as a stall, btc play's default bound)
    expected = run_episode(
        ScriptAgent(parse_script(script)), level, trace=True, stall_ticks=PLAY_STALL_TICKS
    )
    assert expected.stalled
    assert demo.agent == f"keys:{script}"
    assert demo.keys == expected.trace.keys
    assert demo.masks == expected.trace.conditions
    assert list(demo.xs) == list(expected.trace.xs)
    assert demo.result == json.loads(json.dumps(expected.to_json()))
    assert len(demo.conditions) == 52 and demo.conditions[-2:] == ("can_jump", "can_shoot")
    assert demo.values(0)["can_jump"] == bool(expected.trace.conditions[0] >> 50 & 1)
    # the level path is relative to the demo's folder and loads the same level
    assert not os.path.isabs(demo.level_path)
    assert demo.level().rows == level.rows


def test_play_record_with_a_generator_seed_and_astar(capsys, tmp_path):
    demo_path = tmp_path / "a.jsonl"
    code, out, _ = cli(
        capsys, f"{GEN2}@4", "--agent", "astar:40", "--max-ticks", "30", "--record", str(demo_path)
    )
    assert code == 0
    demo = load_demo(demo_path)
    assert demo.seed == 4 and demo.agent == "astar:40" and len(demo) == 30
    assert demo.result["status"] == "timeout" and demo.result["ticks"] == 30
    assert demo.level().rows == load_spec(f"{GEN2}@4").rows


def test_play_json_and_gif(capsys, tmp_path):
    gif = tmp_path / "o.gif"
    code, out, _ = cli(
        capsys,
        TESTBED1,
        "--agent",
        f"tree:{MARIO}",
        "--json",
        "--gif",
        str(gif),
        "--max-ticks",
        "20",
    )
    assert code == 0
    data = json.loads(out)
    assert data["agent"] == f"tree:{MARIO}" and data["ticks"] == 20
    assert gif.stat().st_size > 0


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--agent", "robot"], "unknown agent"),
        (["--agent", "astar:0"], "bad node budget"),
        (["--agent", "astar:x"], "bad node budget"),
        (["--agent", "astar:" + "9" * 5000], "bad node budget"),  # over int()'s 4,300 digits
        (["--agent", "keys:R*" + "9" * 20], "longer than 1,000,000 ticks"),  # [mask] * 10**20
        (["--agent", "keys:R*" + "9" * 5000], "longer than 1,000,000 ticks"),
        (["--agent", "keys:RQ"], "unknown key"),
        (["--agent", "keys:@/no/such/file"], "no such file"),
        (["--agent", "tree:/no/such.bt"], "no such file"),
        (["--record", "/no/such/folder/d.jsonl"], "folder does not exist"),
    ],
)
def test_play_bad_input_exits_2(capsys, argv, message):
    code, _, err = cli(capsys, TESTBED1, *argv)
    assert code == 2
    assert message in err


def test_play_bad_level_exits_2(capsys, tmp_path):
    code, _, err = cli(capsys, str(tmp_path / "none.txt"))
    assert code == 2 and "no such file" in err


def test_play_human_needs_a_terminal(capsys, monkeypatch, tmp_path):
    with open(tmp_path / "in.txt", "w+") as stdin:
        monkeypatch.setattr("sys.stdin", stdin)
        code, _, err = cli(capsys, TESTBED1, "--agent", "human")
    assert code == 2 and "needs a terminal" in err


# -- demo validation ---------------------------------------------------------------------------


@pytest.fixture
def demo_lines(tmp_path) -> list[str]:
    path = tmp_path / "ok.jsonl"
    assert (
        main(["play", TESTBED1, "--agent", "keys:R*5", "--max-ticks", "8", "--record", str(path)])
        == 0
    )
    return path.read_text().splitlines()


def _broken(tmp_path, lines: list[str]) -> Path:
    path = tmp_path / "bad.jsonl"
    path.write_text("".join(line + "\n" for line in lines))
    return path


def _edit(line: str, **changes) -> str:
    obj = json.loads(line)
    obj.update(changes)
    return json.dumps(obj)


def _bad(tmp_path, lines, line: int, message: str) -> None:
    with pytest.raises(DemoError) as e:
        load_demo(_broken(tmp_path, lines))
    assert e.value.line == line
    assert message in str(e.value)


def test_a_valid_demo_loads(demo_lines, tmp_path):
    demo = load_demo(_broken(tmp_path, demo_lines))
    assert len(demo) == len(demo_lines) - 2


def test_demo_errors_name_the_line(demo_lines, tmp_path):
    lines = demo_lines
    _bad(tmp_path, [], 1, "empty demo")
    _bad(tmp_path, ["{}"] + lines[1:], 1, "not a demo file")
    _bad(tmp_path, [_edit(lines[0], version=2)] + lines[1:], 1, "unsupported demo version 2")
    _bad(tmp_path, [_edit(lines[0], extra=1)] + lines[1:], 1, "unknown field 'extra'")
    _bad(tmp_path, [_edit(lines[0], mode="tiny")] + lines[1:], 1, "mode must be")
    _bad(tmp_path, [_edit(lines[0], conditions=["can_jump"])] + lines[1:], 1, "conditions must")
    _bad(tmp_path, lines[:2] + ["not json"] + lines[3:], 3, "not JSON")
    _bad(tmp_path, lines[:2] + [""] + lines[3:], 3, "blank line")
    _bad(tmp_path, lines[:2] + [_edit(lines[2], tick=7)] + lines[3:], 3, "out of order")
    _bad(tmp_path, lines[:2] + [_edit(lines[2], keys="RX")] + lines[3:], 3, "bad key 'X'")
    _bad(tmp_path, lines[:2] + [_edit(lines[2], keys="JR")] + lines[3:], 3, "in the order")
    _bad(tmp_path, lines[:2] + [_edit(lines[2], conditions="01")] + lines[3:], 3, "52 characters")
    _bad(tmp_path, lines[:2] + [_edit(lines[2], x="far")] + lines[3:], 3, "x must be a number")
    _bad(tmp_path, lines[:-1], len(lines), "missing result line")
    _bad(tmp_path, lines + [lines[1]], len(lines) + 1, "after the result")
    _bad(tmp_path, lines[:-2] + lines[-1:], len(lines) - 1, "tick lines")  # last tick dropped
    result = json.loads(lines[-1])["result"]
    result["status"] = "lost"
    _bad(tmp_path, lines[:-1] + [json.dumps({"result": result})], len(lines), "status must be")


def _with_tick(lines: list[str], text: str) -> list[str]:
    """The demo with its first tick line replaced by ``text``."""
    return lines[:1] + [text] + lines[2:]


def test_a_demo_line_nested_3000_deep_is_an_error_of_its_line(demo_lines, tmp_path):
    # json.loads would recurse 3,000 times (RecursionError)
    _bad(tmp_path, _with_tick(demo_lines, "[" * 3000 + "]" * 3000), 2, "must be a JSON object")


def test_a_field_nested_3000_deep_is_named_by_its_kind(demo_lines, tmp_path):
    deep = "[" * 3000 + "]" * 3000
    line = demo_lines[1].replace('"keys": "R"', '"keys": ' + deep)
    assert line != demo_lines[1]
    _bad(tmp_path, _with_tick(demo_lines, line), 2, "keys must be a string, got a JSON array")


def test_a_310_digit_number_in_a_demo_is_an_error_of_its_line(demo_lines, tmp_path):
    # beyond a float (OverflowError converting it)
    huge = int("9" * 310)
    tick = _edit(demo_lines[1], x=huge)
    _bad(tmp_path, _with_tick(demo_lines, tick), 2, "x must be finite, got an integer of 310")
    result = json.loads(demo_lines[-1])["result"]
    result["distance"] = huge
    last = demo_lines[:-1] + [json.dumps({"result": result})]
    _bad(tmp_path, last, len(demo_lines), "result distance must be finite")


def test_an_integer_of_over_4300_digits_in_a_demo_is_an_error_of_its_line(demo_lines, tmp_path):
    line = demo_lines[1].replace('"tick": 0', '"tick": ' + "9" * 5000)
    assert line != demo_lines[1]
    _bad(tmp_path, _with_tick(demo_lines, line), 2, "an integer of 5,000 digits")


def test_a_lone_surrogate_in_a_demo_string_is_an_error_of_its_line(demo_lines, tmp_path):
    # json reads "\ud800" as a str that no UTF-8 file (the learned tree's comments) can hold
    header = demo_lines[0].replace('"agent": "keys:R*5"', '"agent": "\\ud800"')
    assert header != demo_lines[0]
    _bad(tmp_path, [header] + demo_lines[1:], 1, "agent holds a lone surrogate")


def test_learn_from_a_hostile_demo_is_a_clear_error(demo_lines, tmp_path, capsys):
    demo = _broken(tmp_path, _with_tick(demo_lines, "[" * 3000 + "]" * 3000))
    code = main(["learn", "--demo", str(demo), "-o", str(tmp_path / "l.bt")])
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.startswith(f"{demo}:2: error: ") and "internal error" not in err


def test_demo_level_must_be_the_recorded_one(demo_lines, tmp_path):
    header = json.loads(demo_lines[0])
    header["level"]["digest"] = "0" * 64
    header["level"]["path"] = TESTBED1
    path = _broken(tmp_path, [json.dumps(header)] + demo_lines[1:])
    with pytest.raises(DemoError, match="digest differs"):
        load_demo(path).level()


# -- the terminal player -----------------------------------------------------------------------


def test_controls_hold_keys_the_way_the_module_says():
    c = Controls()
    c.feed("d")
    assert c.keys() == RIGHT
    c.feed("w")  # jump held 8 ticks, direction stays
    held = [c.keys() for _ in range(9)]
    assert held[:8] == [RIGHT | JUMP] * 8 and held[8] == RIGHT
    c.feed("\x1b[D")  # left arrow
    assert c.keys() == LEFT
    c.feed("r")
    assert c.keys() == LEFT | SPEED
    c.feed("f")  # fire: release SPEED one tick, press it the next
    assert [c.keys(), c.keys(), c.keys()] == [LEFT, LEFT | SPEED, LEFT | SPEED]
    c.feed("x")
    c.feed("s")
    assert c.keys() == DOWN | SPEED
    c.feed("\x1b")  # an escape sequence cut between two reads
    c.feed("[C")
    assert c.keys() & RIGHT
    assert not c.quit
    c.feed("q")
    assert c.quit


class _Typed:
    """A key reader that types one string per tick."""

    def __init__(self, per_tick: list[str]) -> None:
        self.per_tick = list(per_tick)

    def read(self) -> str:
        return self.per_tick.pop(0) if self.per_tick else ""


def test_human_agent_plays_what_is_typed_and_quits(tmp_path):
    import io

    level = load_level(TESTBED1)
    screen = io.StringIO()
    agent = HumanAgent(_Typed(["d", "", "w"] + [""] * 10 + ["q"]), out=screen, tick_seconds=0)
    keys, result = keys_of(agent, level, record=True)
    assert result.ticks == 13 and result.status == "timeout"
    assert keys[:2] == bytes([RIGHT, RIGHT]) and keys[2] == RIGHT | JUMP
    assert "q quit" in screen.getvalue()


def test_terminal_keys_read_a_pty():
    pty = pytest.importorskip("pty")
    leader, follower = pty.openpty()
    try:
        with open(follower, closefd=False) as stream, TerminalKeys(stream) as keys:
            assert keys.read() == ""
            os.write(leader, b"dw")
            import time

            for _ in range(100):
                text = keys.read()
                if text:
                    break
                time.sleep(0.01)
            assert text == "dw"
    finally:
        os.close(leader)
        os.close(follower)


def test_terminal_keys_refuse_a_file(tmp_path):
    with open(tmp_path / "f", "w+") as f, pytest.raises(BTError, match="needs a terminal"):
        with TerminalKeys(f):
            pass


def test_play_human_on_a_terminal_quits_and_records(capsys, monkeypatch, tmp_path):
    pty = pytest.importorskip("pty")
    leader, follower = pty.openpty()
    try:
        with open(follower, closefd=False) as stdin:
            monkeypatch.setattr("sys.stdin", stdin)
            os.write(leader, b"q")
            demo_path = tmp_path / "me.jsonl"
            code, out, _ = cli(
                capsys, TESTBED1, "--agent", "human", "--tick-ms", "1", "--record", str(demo_path)
            )
    finally:
        os.close(leader)
        os.close(follower)
    assert code == 0
    assert "the player quit" in out
    demo = load_demo(demo_path)
    assert demo.agent == "human" and len(demo) == 0 and demo.result["status"] == "timeout"
