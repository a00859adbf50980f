"""`btc learn --resume` (issue 21): every setting comes back from the checkpoint, from any
folder, for a finished or a killed run; settings read from a checkpoint are checked as their
flags are; two runs cannot share an output; a demo's map is checked against its digest."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from btc.stdlib.learner import checkpoint, session
from btc.stdlib.learner.cli import learn as learn_cli
from btc.stdlib.platformer import load_level, run_episode, vocabulary
from btc.stdlib.platformer.demo import write_demo
from hypothesis import given
from hypothesis import strategies as st

import btc
from btc.cli import build_parser, main

SMALL = """\
name: small
generate: {seed: 1, length: 60, difficulty: 1, enemies: none, gaps: false}
mario: {mode: fire}
time_limit: 1500
"""

FLAT_MAP = "\n".join(["-" * 40] * 13 + ["X" * 40, "X" * 40]) + "\n"


def learn(*args: str) -> int:
    return main(["learn", "-q", *args])


@pytest.fixture
def run_folder(tmp_path, monkeypatch):
    """A folder with a small level (levels/small.yaml), the working folder of the test."""
    folder = tmp_path / "run"
    (folder / "levels").mkdir(parents=True)
    (folder / "levels" / "small.yaml").write_text(SMALL)
    monkeypatch.chdir(folder)
    return folder


# -- the cases, end to end -------------------------------------------------------------


def test_a_run_given_a_budget_resumes_to_the_same_tree(run_folder):
    # issue 21: "damaged checkpoint: setting 'budget' has the wrong type"
    common = ["--workers", "1", "--no-timing"]
    flags = ["levels/small.yaml", "--budget", "600", "--budget", "60m", *common]
    assert learn(*flags, "-o", "l.bt", "--checkpoint", "l.ckpt") == 0
    assert learn("--resume", "l.ckpt", "-o", "l2.bt", *common) == 0
    first, second = Path("l.bt").read_text(), Path("l2.bt").read_text()
    assert second == first.replace("-o l.bt", "-o l2.bt")


def test_a_dagger_run_resumes_to_the_same_tree(run_folder):
    level = load_level("levels/small.yaml", seed=1)
    tree = btc.compile("import platformer\ntree main: right", vocabularies=[vocabulary])
    result = run_episode(tree, level, trace=True)
    write_demo("one.jsonl", level=level, level_path="levels/small.yaml", seed=1,
               agent="tree:right.bt", trace=result.trace, result=result)  # fmt: skip
    common = ["--workers", "1", "--no-timing"]
    flags = ["--budget", "300", "--dagger", "2", "--demo", "one.jsonl", *common]
    assert learn(*flags, "-o", "d.bt", "--checkpoint", "d.ckpt") in (0, 1)
    assert learn("--resume", "d.ckpt", "-o", "d2.bt", *common) in (0, 1)
    first, second = Path("d.bt").read_text(), Path("d2.bt").read_text()
    assert "# dagger: 2 rounds" in first
    assert second == first.replace("-o d.bt", "-o d2.bt")


def test_a_run_resumes_from_another_folder(run_folder, tmp_path, monkeypatch):
    common = ["--workers", "1", "--no-timing"]
    assert learn("levels/small.yaml", "-o", "l.bt", "--checkpoint", "l.ckpt", *common) == 0
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    ckpt = str(run_folder / "l.ckpt")
    assert learn("--resume", ckpt, "-o", "l.bt", *common) == 0
    # the header names the levels as the first run was given them
    assert (elsewhere / "l.bt").read_text() == (run_folder / "l.bt").read_text()


def test_a_run_moved_with_its_checkpoint_resumes_from_the_new_place(run_folder, tmp_path):
    common = ["--workers", "1", "--no-timing"]
    assert learn("levels/small.yaml", "-o", "l.bt", "--checkpoint", "l.ckpt", *common) == 0
    moved = tmp_path / "moved"
    shutil.move(str(run_folder), str(moved))  # the level's absolute path is gone
    os.chdir(tmp_path)
    assert learn("--resume", str(moved / "l.ckpt"), "-o", "again.bt", *common) == 0
    assert (tmp_path / "again.bt").read_text() == (moved / "l.bt").read_text().replace(
        "-o l.bt", "-o again.bt"
    )


def test_a_level_found_nowhere_is_an_error_naming_the_checkpoint_and_both_places(
    run_folder, tmp_path, capsys
):
    common = ["--workers", "1", "--budget", "5"]
    assert learn("levels/small.yaml", "-o", "l.bt", "--checkpoint", "l.ckpt", *common) == 1
    os.remove("levels/small.yaml")
    assert learn("--resume", "l.ckpt", "-o", "l2.bt") == 2
    err = capsys.readouterr().err
    assert err.startswith("l.ckpt: error: cannot find the run's file 'levels/small.yaml'")
    assert str(run_folder / "levels" / "small.yaml") in err
    assert not Path("l2.bt").exists()


def test_resuming_a_finished_run_says_so_and_writes_its_tree_again(run_folder, capsys):
    common = ["--workers", "1", "--no-timing", "--budget", "600"]
    assert learn("levels/small.yaml", "-o", "l.bt", "--checkpoint", "l.ckpt", *common) == 0
    assert json.loads(Path("l.ckpt").read_text())["settings"]["finished"] is True
    capsys.readouterr()
    assert main(["learn", "--resume", "l.ckpt", "-o", "l.bt", "--workers", "1", "--no-timing"]) == 0
    assert "l.ckpt: the run had finished; its tree is written again" in capsys.readouterr().err
    before = Path("l.bt").read_text()
    assert learn("--resume", "l.ckpt", "-o", "l.bt", "--workers", "1", "--no-timing") == 0
    assert Path("l.bt").read_text() == before


@pytest.mark.parametrize(
    ("given", "says"),
    [
        (["--budget", "600"], "--budget 600 is not the checkpoint's 5"),
        (["--seed", "4"], "--seed 4 is not the checkpoint's 2"),
        (
            ["levels/other.yaml"],
            "LEVEL levels/other.yaml is not the checkpoint's levels/small.yaml",
        ),
        (["--no-antibloat"], "--no-antibloat true is not the checkpoint's false"),
    ],
)
def test_a_setting_given_with_resume_that_is_not_the_checkpoints_is_refused(
    run_folder, given, says, capsys
):
    flags = ["--seed", "2", "--budget", "5", "--workers", "1"]
    assert learn("levels/small.yaml", *flags, "-o", "l.bt", "--checkpoint", "l.ckpt") == 1
    assert learn("--resume", "l.ckpt", "-o", "l2.bt", *given) == 2
    assert says in capsys.readouterr().err
    assert not Path("l2.bt").exists()
    assert learn("--resume", "l.ckpt", "-o", "l2.bt", *flags) == 1  # the same settings: taken


def _ticking_clock():
    """A clock one second later at every reading: a time budget that cuts at the same point
    on any machine."""
    readings = iter(range(10**9))
    return lambda: float(next(readings))


def test_a_run_cut_by_a_time_budget_resumes_to_the_tree_it_wrote():
    from btc.stdlib.learner.fitness import Budget
    from btc.stdlib.learner.learner import Learner, Settings
    from toy import ToyTask

    maps = ["...#.....E....#..E....#.", "..E...#...#..E...E..."]
    budget = Budget(seconds=6)
    first = session.ReplayingEvaluator(ToyTask(maps), budget=budget, clock=_ticking_clock())
    result = Learner(first, Settings(tau=3)).run()
    assert result.stopped_by == "budget" and result.fitness < 1
    # resumed with the first run's time spent already, its outcomes and its budget checks
    again = session.ReplayingEvaluator(
        ToyTask(maps), budget=budget, clock=_ticking_clock(), elapsed_offset=first.elapsed
    )
    again.preload(first.entries())
    again.replay(first.checks, first.stops)
    resumed = Learner(again, Settings(tau=3)).run()
    assert (resumed.tree, resumed.stopped_by) == (result.tree, result.stopped_by)
    assert again.stops == first.stops


# -- kill -9 -----------------------------------------------------------------------------------

#: `btc learn` in a child process that kills itself (SIGKILL) at the n-th evaluation batch,
#: after the checkpoint of the batch before (--checkpoint-every 0: one at every batch).
_KILLED_AT = """
import os, signal, sys
from btc.stdlib.learner import session
from btc.cli import main

left = [int(sys.argv[1])]
shown = session.Progress.__call__

def call(progress, event):
    left[0] -= 1
    if left[0] < 0:
        os.kill(os.getpid(), signal.SIGKILL)
    shown(progress, event)

session.Progress.__call__ = call
sys.exit(main(["learn", *sys.argv[2:]]))
"""


def test_a_run_killed_with_sigkill_resumes_to_the_uninterrupted_tree(run_folder):
    common = ["levels/small.yaml", "-q", "--workers", "1", "--no-timing", "--seed", "2"]
    common += ["--budget", "600"]
    assert learn(*common, "-o", "whole.bt", "--log", "run.jsonl") == 0
    batches = len(Path("run.jsonl").read_text().splitlines())
    assert batches >= 4
    killed = subprocess.run(
        [sys.executable, "-c", _KILLED_AT, str(batches // 2), *common, "-o", "t.bt",
         "--checkpoint", "t.ckpt", "--checkpoint-every", "0", "--workers", "2"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert killed.returncode == -signal.SIGKILL, killed.stderr
    assert (
        Path("t.ckpt").exists()
        and not json.loads(Path("t.ckpt").read_text())["settings"]["finished"]
    )
    # the dead run's locks do not block this one (the kernel dropped them; its pool's worker
    # processes never held them)
    assert learn("--resume", "t.ckpt", "-o", "t.bt", "--checkpoint", "t.ckpt", "--workers", "1",
                 "--no-timing") == 0  # fmt: skip
    assert Path("t.bt").read_text() == Path("whole.bt").read_text().replace("whole.bt", "t.bt")
    assert not Path("t.bt.lock").exists() and not Path("t.ckpt.lock").exists()


# -- two runs, one output ----------------------------------------------------------------------


@pytest.mark.parametrize("shared", ["-o", "--checkpoint", "--log"])
def test_a_second_run_writing_a_file_another_run_writes_is_refused(run_folder, shared, capsys):
    paths = {"-o": "t.bt", "--checkpoint": "t.ckpt", "--log": "t.jsonl"}
    with session.locked([paths[shared]]):  # as a run in progress holds it
        flags = [item for flag, path in paths.items() for item in (flag, path)]
        assert learn("levels/small.yaml", *flags, "--budget", "5") == 2
    err = capsys.readouterr().err
    assert err.startswith(f"{paths[shared]}: error: another btc learn run is writing this file")
    assert not Path("t.bt").exists()
    assert learn("levels/small.yaml", *flags, "--budget", "5", "--workers", "1") == 1  # released


#: `btc learn` in a child process that stops at its first evaluation batch (its locks held)
#: and says so by creating the file argv[1].
_PAUSED = """
import sys, time
from pathlib import Path
from btc.stdlib.learner import session
from btc.cli import main

def call(progress, event):
    Path(sys.argv[1]).touch()
    time.sleep(600)

session.Progress.__call__ = call
sys.exit(main(["learn", *sys.argv[2:]]))
"""


def test_a_running_learn_process_holds_its_output_and_checkpoint(run_folder, capsys):
    import time

    running = subprocess.Popen(
        [sys.executable, "-c", _PAUSED, "paused", "levels/small.yaml", "-o", "t.bt",
         "--checkpoint", "t.ckpt", "--workers", "1"],
    )  # fmt: skip
    try:
        while not Path("paused").exists() and running.poll() is None:
            time.sleep(0.05)
        assert running.poll() is None
        assert learn("levels/small.yaml", "-o", "t.bt", "--budget", "5") == 2
        assert "t.bt: error: another btc learn run" in capsys.readouterr().err
        assert learn("levels/small.yaml", "-o", "other.bt", "--checkpoint", "t.ckpt") == 2
        assert "t.ckpt: error: another btc learn run" in capsys.readouterr().err
    finally:
        running.kill()
        running.wait()
    assert learn("levels/small.yaml", "-o", "t.bt", "--checkpoint", "t.ckpt", "--budget", "5",
                 "--workers", "1") == 1  # fmt: skip


def test_the_output_and_the_checkpoint_must_be_two_files(run_folder, capsys):
    assert learn("levels/small.yaml", "-o", "t.bt", "--checkpoint", "t.bt") == 2
    assert "-o and --checkpoint name the same file" in capsys.readouterr().err


def test_the_output_cannot_overwrite_the_checkpoint_it_resumes(run_folder, capsys):
    flags = ["--budget", "5", "--workers", "1"]
    assert learn("levels/small.yaml", "-o", "t.bt", "--checkpoint", "t.ckpt", *flags) == 1
    assert learn("--resume", "t.ckpt", "-o", "t.ckpt") == 2
    assert "-o would overwrite the checkpoint --resume reads" in capsys.readouterr().err
    assert json.loads(Path("t.ckpt").read_text())["format"] == "btc-learn-checkpoint"
    assert learn("--resume", "t.ckpt", "-o", "t.bt", "--checkpoint", "t.ckpt", *flags) == 1


# -- settings read from a checkpoint are checked as their flags are -----------------------------


@pytest.mark.parametrize(
    ("key", "value", "says"),
    [
        ("p_c", 5.0, "expected a number in (0, 1], got 5.0"),
        ("p_c", 0, "expected a number in (0, 1], got 0"),
        ("min_gain", 1.0, "expected a number in [0, 1), got 1.0"),
        ("tau", 0, "expected at least 1, got 0"),
        ("tau", 2.5, "expected a whole number, got '2.5'"),
        ("population", 1, "expected at least 2, got 1"),
        ("curriculum", -1, "expected at least 0, got -1"),
        ("seed", "7", "has the wrong type"),
        ("selection", "best", "must be one of naive, rank, diversity, got 'best'"),
        ("method", "magic", "must be one of greedy, gp"),
        ("guard", "yes", "must be true or false"),
        ("stall_ticks", True, "has the wrong type"),
        ("budget", ["-3"], "--budget '-3' must be positive"),
        ("budget", "500", "must be a list of --budget values"),
    ],
)
def test_an_out_of_range_setting_in_a_checkpoint_is_refused(run_folder, key, value, says, capsys):
    assert learn("levels/small.yaml", "-o", "t.bt", "--checkpoint", "t.ckpt", "--budget", "5",
                 "--workers", "1") == 1  # fmt: skip
    data = json.loads(Path("t.ckpt").read_text())
    data["settings"]["options"][key] = value
    Path("bad.ckpt").write_text(json.dumps(data))
    capsys.readouterr()
    assert learn("--resume", "bad.ckpt", "-o", "r.bt") == 2
    err = capsys.readouterr().err
    assert err.startswith(f"bad.ckpt: error: damaged checkpoint: setting {key!r}")
    assert says in err and "Traceback" not in err
    assert not Path("r.bt").exists()


# -- a property: any combination of settings comes back ------------------------------------------


@pytest.fixture(scope="module")
def property_folder(tmp_path_factory):
    """A run folder: levels/small.yaml (a generator), levels/flat.txt (a framework map), and
    demos/one.jsonl, a demonstration recorded on levels/small.yaml@1."""
    folder = tmp_path_factory.mktemp("property")
    (folder / "levels").mkdir()
    (folder / "demos").mkdir()
    (folder / "levels" / "small.yaml").write_text(SMALL)
    (folder / "levels" / "flat.txt").write_text(FLAT_MAP)
    level = load_level(str(folder / "levels" / "small.yaml"), seed=1)
    tree = btc.compile("import platformer\ntree main: right", vocabularies=[vocabulary])
    result = run_episode(tree, level, trace=True)
    write_demo(str(folder / "demos" / "one.jsonl"), level=level,
               level_path=str(folder / "levels" / "small.yaml"), seed=1, agent="tree:right.bt",
               trace=result.trace, result=result)  # fmt: skip
    return folder


_LEVELS = ["levels/small.yaml", "levels/small.yaml@3", "levels/small.yaml@1-2", "levels/flat.txt",
           "levels/*.yaml"]  # fmt: skip
_BUDGET = st.one_of(
    st.integers(1, 10**7).map(str),
    st.integers(1, 10**5).map(lambda n: f"{n}e"),
    st.tuples(st.integers(1, 999), st.sampled_from("smh")).map(lambda p: f"{p[0]}{p[1]}"),
    st.tuples(st.integers(1, 10**4), st.integers(1, 99)).map(lambda p: f"{p[0]},{p[1]}m"),
)


@st.composite
def learn_commands(draw) -> list[str]:
    """A valid `btc learn` command line (without -o / --checkpoint) of random settings."""
    words = draw(st.lists(st.sampled_from(_LEVELS), max_size=3, unique=True))
    if words and draw(st.booleans()):
        words += ["--seeds", draw(st.sampled_from(["4", "1-2,7"]))]
    for spec in draw(st.lists(st.sampled_from(_LEVELS), max_size=2)):
        words += ["--validate", spec]
    demo = draw(st.booleans())
    if demo:
        words += ["--demo", "demos/one.jsonl"]
        if draw(st.booleans()):
            words.append(f"--dagger={draw(st.integers(0, 9))}")
    else:
        words += ["--method", draw(st.sampled_from(["greedy", "gp"]))]
    for budget in draw(st.lists(_BUDGET, max_size=3)):
        words += ["--budget", budget]
    optional = {
        "--seed": st.integers(-(10**12), 10**12).map(str),
        "--tau": st.integers(1, 400).map(str),
        "--population": st.integers(2, 200).map(str),
        "--generations": st.integers(1, 50).map(str),
        "--selection": st.sampled_from(["naive", "rank", "diversity"]),
        "--p-c": st.floats(0, 1, exclude_min=True).map(repr),
        "--stall-ticks": st.integers(1, 5000).map(str),
        "--max-rules": st.integers(0, 50).map(str),
        "--min-gain": st.floats(0, 1, exclude_max=True).map(repr),
        "--curriculum": st.integers(0, 9).map(str),
        "--batch": st.integers(0, 9).map(str),
    }
    for flag, values in optional.items():
        if draw(st.booleans()):
            words.append(f"{flag}={draw(values)}")
    if any(w.startswith("--curriculum=") and w != "--curriculum=0" for w in words):
        words = [w for w in words if not w.startswith("--batch=")]  # one or the other
    for flag in ("--guard", "--no-antibloat"):
        if draw(st.booleans()):
            words.append(flag)
    return words


def _plan(argv: list[str]):
    args = build_parser("learn").parse_args(["learn", *argv])
    plan = learn_cli._plan(args)
    return plan, learn_cli._check_outputs(args, plan)


@given(words=learn_commands(), moved=st.booleans())
def test_every_combination_of_settings_comes_back_from_a_checkpoint_in_another_folder(
    property_folder, words, moved
):
    with tempfile.TemporaryDirectory() as scratch:
        run = Path(scratch) / "run"
        shutil.copytree(property_folder, run)
        elsewhere = Path(scratch) / "elsewhere"
        elsewhere.mkdir()
        old = os.getcwd()
        try:
            os.chdir(run)
            plan, command = _plan([*words, "-o", "t.bt"])
            ckpt = str(run / "t.ckpt")
            checkpoint.save(  # as _Session.save_checkpoint writes it
                ckpt, settings=learn_cli._saved_settings(plan, ckpt, finished=False),
                entries=[], elapsed=0.0,
            )  # fmt: skip
            if moved:
                run = run.rename(Path(scratch) / "moved")
                ckpt = str(run / "t.ckpt")
            os.chdir(elsewhere)
            again, command_again = _plan(["--resume", ckpt, "-o", "t.bt"])
        finally:
            os.chdir(old)
        assert again.options == plan.options
        assert again.levels == plan.levels and again.validation == plan.validation
        assert again.budget == plan.budget and again.settings == plan.settings
        assert command_again == command
        for specs in (plan.levels, plan.validation):
            # every level found at its place in the (moved) run folder
            assert again.located(specs) == [str(run / spec) for spec in specs]
        assert [(d.digest, d.keys, d.seed) for d in again.demos] == [
            (d.digest, d.keys, d.seed) for d in plan.demos
        ]
