"""Issue 24, item 4: the command line's habits are git's and ruff's — the verb's own usage and
the nearest flag, verb, choice or agent on a typo; one exit-code rule (a syntax error is a
problem found); ``--demo`` repeatable and not greedy; one level syntax in every verb that takes
levels."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from btc.cli import build_parser, main

ROOT = Path(__file__).resolve().parent.parent
MARIO = str(ROOT / "examples" / "mario.bt")
TESTBED1 = str(ROOT / "examples" / "testbed1.yaml")
GEN = """\
name: tiny
generate: {seed: 1, length: 50, difficulty: 1, enemies: none, gaps: false}
mario: {mode: fire}
time_limit: 300
"""


def run(capsys, *argv) -> tuple[int, str, str]:
    try:
        code = main([str(a) for a in argv])
    except SystemExit as e:  # argparse's usage errors
        code = e.code
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


@pytest.fixture
def gen(tmp_path) -> str:
    path = tmp_path / "gen.yaml"
    path.write_text(GEN)
    return str(path)


def test_a_misspelt_flag_prints_the_verbs_usage_and_the_nearest_flag(capsys, tmp_path):
    code, _, err = run(capsys, "check", "--strcit", tmp_path / "x.bt")
    assert code == 2
    assert err.startswith("usage: btc check ")
    assert "btc check: error: unrecognized arguments: --strcit (did you mean --strict?)" in err


def test_a_misspelt_flag_of_btc_itself_gets_the_nearest_flag(capsys):
    code, _, err = run(capsys, "--verison")
    assert code == 2 and err.startswith("usage: btc ")
    assert "btc: error: unrecognized arguments: --verison (did you mean --version?)" in err


def test_an_unknown_flag_with_nothing_near_gets_no_guess(capsys, tmp_path):
    code, _, err = run(capsys, "fmt", "--zzzzzz", tmp_path / "x.bt")
    assert code == 2 and err.startswith("usage: btc fmt ")
    assert err.rstrip().endswith("unrecognized arguments: --zzzzzz")


def test_a_misspelt_verb_gets_the_nearest_verb(capsys):
    code, _, err = run(capsys, "lern")
    assert code == 2
    assert "invalid choice: 'lern' (did you mean 'learn'?)" in err


def test_a_misspelt_choice_gets_the_nearest_choice(capsys, tmp_path):
    code, _, err = run(capsys, "check", "--output-format", "jsn", tmp_path / "x.bt")
    assert code == 2
    assert "invalid choice: 'jsn' (did you mean 'json'?)" in err


def test_a_misspelt_agent_gets_the_nearest_agent(capsys):
    code, _, err = run(capsys, "play", TESTBED1, "--agent", "astr:300")
    assert code == 2
    assert "unknown agent 'astr:300' (did you mean 'astar:300'?)" in err


def test_a_syntax_error_in_check_is_a_problem_found_exit_1(capsys, tmp_path):
    path = tmp_path / "broken.bt"
    path.write_text("import platformer\ntree main: sequence(right,\n")
    code, _, err = run(capsys, "check", path)
    assert code == 1
    assert err.splitlines()[-1] == "1 file checked, 1 with problems"


def test_a_missing_file_in_check_is_still_could_not_run_exit_2(capsys, tmp_path):
    code, _, _ = run(capsys, "check", tmp_path / "nope.bt")
    assert code == 2


def test_demo_is_repeatable_and_takes_one_file():
    parser = build_parser("learn")
    args = parser.parse_args(["learn", "--demo", "a.jsonl", "lvl.txt", "-o", "x.bt"])
    assert args.demo == ["a.jsonl"] and args.levels == ["lvl.txt"]
    args = parser.parse_args(["learn", "--demo", "a.jsonl", "--demo", "b.jsonl", "-o", "x.bt"])
    assert args.demo == ["a.jsonl", "b.jsonl"] and args.levels == []


def test_run_takes_generator_seeds_as_learn_does(capsys, gen):
    code, out, _ = run(capsys, "run", MARIO, f"{gen}@1-2", "--json")
    assert code == 0
    assert [r["level"] for r in json.loads(out)] == ["tiny@1", "tiny@2"]


def test_run_of_several_levels_ends_with_a_total(capsys, gen):
    code, out, _ = run(capsys, "run", MARIO, f"{gen}@1-2")
    assert code == 0
    assert out.splitlines()[0].startswith("tiny@1: ")
    assert out.splitlines()[-1].startswith("won ") and " of 2 levels, mean fitness " in out


def test_run_takes_a_glob(capsys, tmp_path):
    for name in ("b.txt", "a.txt"):
        (tmp_path / name).write_text("-" * 30 + "\n--M" + "-" * 24 + "F--\n" + "X" * 30 + "\n")
    code, out, _ = run(capsys, "run", MARIO, tmp_path / "*.txt", "--json")
    assert code == 0 and [r["level"] for r in json.loads(out)] == ["a", "b"]


def test_run_refuses_a_gif_of_several_levels(capsys, gen, tmp_path):
    code, _, err = run(capsys, "run", MARIO, f"{gen}@1-2", "--gif", tmp_path / "x.gif")
    assert code == 2 and "give one level" in err


def test_play_takes_a_generator_seed(capsys, gen):
    code, out, _ = run(capsys, "play", f"{gen}@3", "--agent", "keys:R*5", "--json")
    assert code == 0 and json.loads(out)["level"] == "tiny@3"


def test_play_refuses_a_level_set(capsys, gen):
    code, _, err = run(capsys, "play", f"{gen}@1-2", "--agent", "keys:R*5")
    assert code == 2 and "names 2 levels; btc play plays one" in err


def test_an_unknown_vocabulary_keeps_its_vocab_hint_with_a_did_you_mean(capsys, tmp_path):
    path = tmp_path / "v.bt"
    path.write_text("import platfomer\ntree main: right\n")
    code, _, err = run(capsys, "check", path)
    assert code == 1
    assert "(did you mean 'platformer'? or a Python vocabulary: pass it with --vocab" in err
