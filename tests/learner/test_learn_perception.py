"""`btc learn --perception NAME`: the conditions the learner sees, written into the learned
file's header, kept by a checkpoint and refused when they cannot be (docs/learning.md)."""

from __future__ import annotations

from pathlib import Path

import pytest
from btc.stdlib.platformer import load_level, run_episode, vocabulary

import btc
from btc import ast
from btc.cli import main

SMALL = """\
name: small
generate: {seed: 1, length: 60, difficulty: 1, enemies: none, gaps: false}
mario: {mode: fire}
time_limit: 1500
"""

COMMON = ["-q", "--workers", "1", "--no-timing", "--budget", "400"]


@pytest.fixture
def folder(tmp_path, monkeypatch):
    (tmp_path / "small.yaml").write_text(SMALL)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def learn(*args: str) -> int:
    return main(["learn", *COMMON, *args])


def body(path: str) -> str:
    """The learned module, without the header comment block."""
    return Path(path).read_text().split("\n\n", 1)[1]


def test_the_header_names_the_perception_and_its_conditions(folder):
    assert learn("small.yaml", "-o", "d.bt", "--perception", "derived") == 0
    text = Path("d.bt").read_text()
    assert "# perception: derived (34 conditions, docs/platformer.md)" in text
    assert "--perception derived" in text.splitlines()[1]  # the command that reproduces it


def test_without_the_flag_the_header_says_the_levels_perception_is_the_papers(folder):
    assert learn("small.yaml", "-o", "p.bt") == 0
    text = Path("p.bt").read_text()
    assert "# perception: paper (52 conditions, docs/platformer.md)" in text
    assert "--perception" not in text


def test_perception_paper_learns_the_tree_of_the_defaults(folder):
    assert learn("small.yaml", "-o", "a.bt") == 0
    assert learn("small.yaml", "-o", "b.bt", "--perception", "paper") == 0
    assert body("a.bt") == body("b.bt")


def test_the_rules_conditions_come_from_the_perception(folder):
    # the τ window's changed conditions are read from the derived perception's trace bits
    assert learn("small.yaml", "-o", "d.bt", "--perception", "derived") == 0
    tree = btc.parse(Path("d.bt").read_text()).trees[0].body
    leaves = {n.name for n in ast.walk(tree) if isinstance(n, ast.Leaf)}
    assert leaves & {"wall_ahead", "gap_ahead", "drop_ahead", "on_ground", "falling"}
    assert not leaves & {"enemy", "obstacle"}


def test_a_tree_learned_with_derived_conditions_wins_when_played_again(folder):
    assert learn("small.yaml", "-o", "d.bt", "--perception", "derived") == 0
    tree = btc.compile(Path("d.bt").read_text(), vocabularies=[vocabulary])
    assert run_episode(tree, load_level("small.yaml")).status == "win"


def test_a_run_with_a_perception_resumes_to_the_same_file(folder):
    assert (
        learn("small.yaml", "-o", "f.bt", "--perception", "field3", "--checkpoint", "f.ckpt") == 0
    )
    assert main(["learn", "-q", "--no-timing", "--resume", "f.ckpt", "-o", "g.bt"]) == 0
    first, second = Path("f.bt").read_text(), Path("g.bt").read_text()
    assert "# perception: field3 (100 conditions" in first
    assert second == first.replace("-o f.bt", "-o g.bt")


def test_resume_refuses_another_perception(folder, capsys):
    assert (
        learn("small.yaml", "-o", "f.bt", "--perception", "field3", "--checkpoint", "f.ckpt") == 0
    )
    code = main(["learn", "-q", "--resume", "f.ckpt", "-o", "g.bt", "--perception", "derived"])
    assert code == 2
    assert "--perception derived is not the checkpoint's field3" in capsys.readouterr().err


def test_an_unknown_perception_is_a_usage_error(folder, capsys):
    with pytest.raises(SystemExit) as info:
        learn("small.yaml", "-o", "x.bt", "--perception", "eyes")
    assert info.value.code == 2
    assert "unknown perception 'eyes'" in capsys.readouterr().err
    assert not Path("x.bt").exists()


def test_levels_observed_with_different_perceptions_need_the_flag(folder, capsys):
    Path("wide.yaml").write_text(SMALL + "observation: {radius: 3}\n")
    assert learn("small.yaml", "wide.yaml", "-o", "x.bt") == 2
    assert "different perceptions (field3, paper)" in capsys.readouterr().err
    assert learn("small.yaml", "wide.yaml", "-o", "x.bt", "--perception", "field3") == 0


def test_a_level_file_perception_is_learned_with_when_no_flag_is_given(folder):
    Path("seen.yaml").write_text(SMALL + "observation: {perception: derived}\n")
    assert learn("seen.yaml", "-o", "s.bt") == 0
    assert "# perception: derived (34 conditions" in Path("s.bt").read_text()
