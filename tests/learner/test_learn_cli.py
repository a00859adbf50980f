"""`btc learn` and `btc plot` end to end on a small testbed-1 level."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest
from btc.stdlib.learner import session
from btc.stdlib.platformer import load_level, run_episode, vocabulary

import btc
from btc.cli import main

SMALL_TESTBED_1 = """\
name: small-testbed-1
generate: {seed: 1, length: 60, difficulty: 1, enemies: none, gaps: false}
mario: {mode: fire}
time_limit: 1500
"""


@pytest.fixture
def level(tmp_path):
    path = tmp_path / "small.yaml"
    path.write_text(SMALL_TESTBED_1)
    return str(path)


def learn(*args: str) -> int:
    return main(["learn", "-q", *args])


def claimed_fitness(text: str) -> float:
    return float(re.search(r"^# fitness: ([0-9.]+)", text, re.M).group(1))


def test_learn_solves_a_small_testbed_1_level_and_the_output_replays(level, tmp_path):
    out = tmp_path / "mario.bt"
    assert learn(level, "-o", str(out), "--workers", "1", "--budget", "600") == 0
    text = out.read_text()
    assert text.startswith("# Learned by `btc learn`")
    for field in (
        "command:",
        "seed:",
        "levels:",
        "fitness:",
        "episodes:",
        "wall time:",
        "tree size:",
    ):
        assert f"# {field}" in text
    module = btc.parse(text, filename=str(out))
    assert btc.check(module, [vocabulary]).ok
    result = run_episode(btc.compile(module, vocabularies=[vocabulary]), load_level(level))
    assert result.status == "win"
    assert claimed_fitness(text) == pytest.approx(result.fitness, abs=1e-6)


def test_the_same_seed_gives_byte_identical_output_with_one_or_two_workers(level, tmp_path):
    out = tmp_path / "t.bt"
    assert learn(level, "-o", str(out), "--seed", "4", "--workers", "1", "--no-timing") == 0
    one = out.read_bytes()
    assert learn(level, "-o", str(out), "--seed", "4", "--workers", "2", "--no-timing") == 0
    assert out.read_bytes() == one


def _interrupt_after(n: int):
    """A Progress.__call__ that presses Ctrl-C at the n+1-th evaluation batch."""
    left = [n]

    def call(progress, event):
        left[0] -= 1
        if left[0] < 0:
            raise KeyboardInterrupt

    return call


def test_ctrl_c_writes_the_best_tree_so_far_and_exits_130(level, tmp_path, monkeypatch):
    out = tmp_path / "t.bt"
    monkeypatch.setattr(session.Progress, "__call__", _interrupt_after(5))
    assert learn(level, "-o", str(out), "--workers", "1") == 130
    text = out.read_text()
    assert "interrupted" in text
    module = btc.parse(text)
    assert btc.check(module, [vocabulary]).ok
    result = run_episode(btc.compile(module, vocabularies=[vocabulary]), load_level(level))
    assert claimed_fitness(text) == pytest.approx(result.fitness, abs=1e-6)


def test_resume_after_an_interruption_gives_the_uninterrupted_output(level, tmp_path, monkeypatch):
    out, ckpt, log = tmp_path / "t.bt", tmp_path / "run.ckpt", tmp_path / "run.jsonl"
    common = ["-o", str(out), "--workers", "1", "--no-timing", "--seed", "2"]
    assert learn(level, *common, "--log", str(log)) == 0
    uninterrupted = out.read_bytes()
    batches = len(log.read_text().splitlines())
    assert batches >= 4
    with monkeypatch.context() as m:
        m.setattr(session.Progress, "__call__", _interrupt_after(batches // 2))
        assert learn(level, *common, "--checkpoint", str(ckpt)) == 130
    assert ckpt.exists()
    assert learn("--resume", str(ckpt), *common) == 0
    assert out.read_bytes() == uninterrupted


def test_resume_after_an_interruption_in_anti_bloat_gives_the_uninterrupted_output(
    level, tmp_path, monkeypatch
):
    import json

    out, ckpt, log = tmp_path / "t.bt", tmp_path / "run.ckpt", tmp_path / "run.jsonl"
    common = ["-o", str(out), "--workers", "1", "--no-timing", "--seed", "2"]
    assert learn(level, *common, "--log", str(log)) == 0
    uninterrupted = out.read_bytes()
    phases = [json.loads(line)["phase"] for line in log.read_text().splitlines()]
    pruning = [i for i, phase in enumerate(phases) if phase == "anti-bloat"]
    assert len(pruning) >= 2
    with monkeypatch.context() as m:
        m.setattr(session.Progress, "__call__", _interrupt_after(pruning[1]))
        assert learn(level, *common, "--checkpoint", str(ckpt)) == 130
    assert learn("--resume", str(ckpt), *common) == 0
    assert out.read_bytes() == uninterrupted


def test_the_log_has_one_object_per_batch_and_plots(level, tmp_path):
    out, log, png = tmp_path / "t.bt", tmp_path / "run.jsonl", tmp_path / "curve.png"
    assert learn(level, "-o", str(out), "--workers", "1", "--log", str(log)) == 0
    lines = log.read_text().splitlines()
    assert len(lines) > 3
    assert main(["plot", str(log), "-o", str(png)]) == 0
    from PIL import Image

    with Image.open(png) as image:
        assert image.format == "PNG"
        assert image.size == (800, 500)


@pytest.mark.parametrize(
    "flags",
    [
        ["--budget", "lots"],
        ["--budget", "-5"],
        ["--selection", "best"],
        ["--tau", "0"],
        ["--population", "x"],
        ["--method", "magic"],
    ],
)
def test_bad_flags_are_usage_errors(level, tmp_path, flags, capsys):
    with pytest.raises(SystemExit) as info:
        code = learn(level, "-o", str(tmp_path / "t.bt"), *flags)
        raise SystemExit(code)
    assert info.value.code == 2
    assert "Traceback" not in capsys.readouterr().err


def test_an_unreadable_level_is_a_clear_error(tmp_path, capsys):
    missing = tmp_path / "nope.yaml"
    assert learn(str(missing), "-o", str(tmp_path / "t.bt")) == 2
    err = capsys.readouterr().err
    assert str(missing) in err
    assert "Traceback" not in err


def test_a_bad_log_is_a_clear_plot_error(tmp_path, capsys):
    log = tmp_path / "run.jsonl"
    log.write_text('{"episodes": 1, "best": 0.5, "mean": 0.2}\nnot json\n')
    assert main(["plot", str(log), "-o", str(tmp_path / "c.png")]) == 2
    assert f"{log}:2" in capsys.readouterr().err


def test_budget_parsing():
    assert session.parse_budget(["500"]).episodes == 500
    both = session.parse_budget(["2000", "90s"])
    assert (both.episodes, both.seconds) == (2000, 90.0)
    assert session.parse_budget(["2m"]).seconds == 120.0
    assert session.parse_budget(None).episodes == session.DEFAULT_BUDGET_EPISODES


def test_an_unwritable_log_is_a_clear_error(level, tmp_path, capsys):
    log = tmp_path / "no" / "such" / "run.jsonl"
    assert learn(level, "-o", str(tmp_path / "t.bt"), "--log", str(log)) == 2
    err = capsys.readouterr().err
    assert str(log) in err
    assert "internal error" not in err


def test_the_learned_file_is_in_canonical_format(level, tmp_path):
    out = tmp_path / "mario.bt"
    assert learn(level, "-o", str(out), "--workers", "1", "--budget", "600") == 0
    text = out.read_text()
    assert btc.format(btc.parse(text)) == text


def test_a_bad_checkpoint_or_output_path_fails_before_learning_starts(level, tmp_path, capsys):
    out = tmp_path / "t.bt"
    missing = tmp_path / "nowhere" / "run.ckpt"
    assert learn(level, "-o", str(out), "--checkpoint", str(missing), "--budget", "600") == 2
    assert "the folder does not exist" in capsys.readouterr().err
    assert not out.exists()
    assert learn(level, "-o", str(tmp_path), "--budget", "600") == 2
    assert "is a directory" in capsys.readouterr().err


# -- the steps of `btc learn` (stdlib/learner/cli/learn.py, execute) ----------------------------


def test_a_checkpoint_without_settings_is_refused_before_learning(level, tmp_path, capsys):
    from btc.stdlib.learner import checkpoint

    ckpt, out = tmp_path / "run.ckpt", tmp_path / "t.bt"
    checkpoint.save(ckpt, settings={"levels": [level]}, entries=[], elapsed=0.0)
    assert learn("--resume", str(ckpt), "-o", str(out)) == 2
    err = capsys.readouterr().err
    assert "damaged checkpoint: no settings" in err and str(ckpt) in err
    assert not out.exists()


def test_a_cluster_timeout_of_no_time_is_refused_before_any_connection(level, tmp_path, capsys):
    out = tmp_path / "t.bt"
    assert learn(level, "-o", str(out), "--cluster", "local:1", "--cluster-timeout", "0") == 2
    assert "--cluster-timeout must be a positive number of seconds" in capsys.readouterr().err
    assert not out.exists()


def test_the_summary_line_says_what_was_won_and_where_the_tree_went(level, tmp_path, capsys):
    out = tmp_path / "t.bt"
    flags = ["-o", str(out), "--workers", "1", "--budget", "600", "--validate", level]
    assert main(["learn", level, f"{level}@2", *flags]) == 0
    err = capsys.readouterr().err
    summary = (
        r"btc learn: fitness 1\.0000 \(1\.0000, 1\.0000\); won 2 of 2 training levels, "
        r"1 of 1 validation levels; \d+ episodes; \d+ nodes; wrote " + re.escape(str(out))
    )
    assert re.search(summary, err), err
    assert "stuck on" not in err


def test_a_run_that_does_not_win_every_level_exits_1_and_says_where_it_stuck(
    level, tmp_path, capsys
):
    out = tmp_path / "t.bt"
    assert main(["learn", level, "-o", str(out), "--workers", "1", "--budget", "3"]) == 1
    err = capsys.readouterr().err
    assert re.search(r"fitness 0\.\d{4} \(0\.\d{4}\); won 0 of 1 training levels", err), err
    assert re.search(r"stuck on .*small\.yaml", err), err
    assert out.read_text().startswith("# Learned by `btc learn`")
    assert learn(level, "-o", str(out), "--workers", "1", "--budget", "3") == 1  # -q: no line
    assert capsys.readouterr().err == ""


def test_learn_warns_once_when_the_engine_runs_from_the_source_tree(
    level, tmp_path, monkeypatch, capsys
):
    # Issue 22: the uncompiled engine is about 10x slower, and nothing said so.
    import btc.stdlib.platformer as platformer

    monkeypatch.delenv("BTC_PURE_ENGINE", raising=False)
    monkeypatch.setattr(platformer, "engine_build", lambda: "pure")
    assert learn(level, "-o", str(tmp_path / "m.bt"), "--workers", "1", "--budget", "5") in (0, 1)
    err = capsys.readouterr().err
    assert err.count("the engine is not compiled") == 1
    assert "about 10x slower; pip install . for the compiled build" in err


def test_learn_says_nothing_of_the_engine_when_the_pure_one_was_asked_for(
    level, tmp_path, monkeypatch, capsys
):
    import btc.stdlib.platformer as platformer

    monkeypatch.setenv("BTC_PURE_ENGINE", "1")
    monkeypatch.setattr(platformer, "engine_build", lambda: "pure")
    assert learn(level, "-o", str(tmp_path / "m.bt"), "--workers", "1", "--budget", "5") in (0, 1)
    assert "not compiled" not in capsys.readouterr().err


def test_dash_output_writes_the_learned_file_to_standard_output(
    level, tmp_path, monkeypatch, capsys
):
    monkeypatch.chdir(tmp_path)
    assert learn(level, "-o", "-", "--workers", "1", "--no-timing") == 0
    out = capsys.readouterr().out
    assert out.startswith("# Learned by `btc learn`") and "tree main" in out
    assert not (tmp_path / "-").exists()  # was: a file named '-'


def test_a_learning_run_does_not_load_the_bt_parser(level, tmp_path):
    """Its trees are built as btc.ast nodes and compiled as modules, never parsed from text:
    importing btc.parser (and lark, its grammar's regexes and docstrings) was a fixed cost of
    every run (issue 22)."""
    out = tmp_path / "tree.bt"
    script = (
        "import sys\n"
        "from btc.cli import main\n"
        f"code = main(['learn', '-q', {level!r}, '--budget', '40', '-o', {str(out)!r}])\n"
        "print(code, sorted(m for m in sys.modules if m == 'lark' or m == 'btc.parser'))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True
    )
    assert done.stdout.split("\n")[0] == "0 []"
    assert out.read_text().startswith("#")
