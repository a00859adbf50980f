"""Python vocabularies on the command line (--vocab MODULE:ATTR) and in pictures."""

from __future__ import annotations

import pytest

import btc
from btc.checker import check
from btc.cli import main

VOCAB = """
import btc

vocab = btc.Vocabulary("robot")


@vocab.condition
def battery_low(ctx) -> bool:
    return False


@vocab.action
def dock(ctx) -> btc.Status:
    return btc.SUCCESS
"""
TREE = "import robot\n\ntree main: fallback(battery_low, dock)\n"


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def files(tmp_path):
    (tmp_path / "robot_vocab.py").write_text(VOCAB)
    (tmp_path / "robot.bt").write_text(TREE)
    return tmp_path


def test_check_without_the_vocabulary_reports_one_error_and_says_how(capsys, files):
    code, _, err = run(capsys, "check", str(files / "robot.bt"))
    assert code == 1
    assert err.count("error:") == 1
    assert "unknown vocabulary 'robot'" in err and "--vocab" in err


def test_check_with_vocab_from_a_file_is_clean(capsys, files):
    spec = f"{files / 'robot_vocab.py'}:vocab"
    assert run(capsys, "check", "--vocab", spec, str(files / "robot.bt"))[0] == 0


def test_check_with_vocab_from_a_module(capsys, files, monkeypatch):
    monkeypatch.syspath_prepend(str(files))
    assert run(capsys, "check", "--vocab", "robot_vocab:vocab", str(files / "robot.bt"))[0] == 0


def test_real_mistakes_are_still_reported_with_the_vocabulary(capsys, files):
    (files / "robot.bt").write_text("import robot\n\ntree main: fallback(battery_low, dokc)\n")
    code, _, err = run(
        capsys, "check", "--vocab", f"{files / 'robot_vocab.py'}:vocab", str(files / "robot.bt")
    )
    assert code == 1 and "did you mean 'dock'" in err


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ("nosuchmodule_xyz:v", "cannot import nosuchmodule_xyz"),
        ("{dir}/robot_vocab.py:nope", "has no attribute 'nope'"),
        ("{dir}/robot_vocab.py:btc", "is not a btc.Vocabulary"),
        ("{dir}/missing.py:v", "no such file"),
    ],
)
def test_bad_vocab_options_exit_2_without_a_traceback(capsys, files, spec, message):
    code, _, err = run(capsys, "check", "--vocab", spec.format(dir=files), str(files / "robot.bt"))
    assert code == 2 and message in err and "Traceback" not in err


@pytest.mark.parametrize("verb", ["render", "convert", "stats"])
def test_every_verb_that_resolves_names_takes_vocab(capsys, files, verb):
    spec = f"{files / 'robot_vocab.py'}:vocab"
    src = str(files / "robot.bt")
    if verb == "render":
        argv = ["render", src, "-o", str(files / "r.dot"), "--vocab", spec]
    elif verb == "convert":
        argv = ["convert", src, "-o", str(files / "r.xml"), "--vocab", spec]
    else:
        argv = ["stats", src, "--json", "--vocab", spec]
    code, out, _ = run(capsys, *argv)
    assert code == 0
    if verb == "render":
        assert "ellipse" in (files / "r.dot").read_text()  # battery_low drawn as a condition
    elif verb == "convert":
        assert '<Condition ID="battery_low"' in (files / "r.xml").read_text()
    else:
        assert '"condition": 1' in out


def test_unknown_vocabulary_gives_no_follow_on_errors():
    report = check(btc.parse("import robot\ntree main: fallback(a, b(1), not c)\n"))
    assert [d.message.split(" (")[0] for d in report.errors] == ["unknown vocabulary 'robot'"]


def vocab():
    v = btc.Vocabulary("drawn")

    @v.condition
    def seen(ctx) -> bool:
        return True

    @v.action
    def act(ctx) -> btc.Status:
        return btc.SUCCESS

    return v


@pytest.mark.skipif(not __import__("shutil").which("dot"), reason="graphviz's dot is not installed")
@pytest.mark.parametrize("make", [btc.compile, btc.Interpreter])
def test_pictures_of_trees_use_the_trees_own_vocabularies(make):
    tree = make("tree main: fallback(seen, act)\n", [vocab()])
    svg = tree._repr_svg_()
    assert svg is not None and "<ellipse" in svg  # seen is a condition
