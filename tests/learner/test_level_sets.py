"""`btc learn` on level sets (issue 8): globs, generator seeds, validation, curriculum, and an
output header whose figures are those of the tree written."""

from __future__ import annotations

import re

import pytest
from btc.stdlib.platformer import run_episode, vocabulary
from btc.stdlib.platformer.levels import (
    LevelError,
    expand_levels,
    load_level,
    load_spec,
    parse_seeds,
)

import btc
from btc.cli import main

GEN = """\
name: tiny
generate: {seed: 1, length: 50, difficulty: 1, enemies: none, gaps: false}
mario: {mode: fire}
time_limit: 1200
"""


@pytest.fixture
def gen(tmp_path):
    path = tmp_path / "gen.yaml"
    path.write_text(GEN)
    return str(path)


def test_seed_ranges_lists_and_mixes_parse():
    assert parse_seeds("3") == [3]
    assert parse_seeds("100-103") == [100, 101, 102, 103]
    assert parse_seeds("1-2,9") == [1, 2, 9]


@pytest.mark.parametrize("bad", ["", "a", "5-2", "1-", "1-x"])
def test_bad_seeds_are_errors_naming_the_flag(bad):
    with pytest.raises(LevelError) as e:
        parse_seeds(bad)
    assert e.value.key == "--seeds"


def test_a_generator_spec_expands_to_one_level_per_seed(gen):
    assert expand_levels([f"{gen}@4-6"]) == [f"{gen}@4", f"{gen}@5", f"{gen}@6"]
    assert expand_levels([gen], "7,8") == [f"{gen}@7", f"{gen}@8"]


def test_a_glob_expands_sorted_and_one_that_matches_nothing_is_an_error(tmp_path):
    for name in ("b.txt", "a.txt"):
        (tmp_path / name).write_text("M---F\nXXXXX\n")
    assert expand_levels([str(tmp_path / "*.txt")]) == [
        str(tmp_path / "a.txt"),
        str(tmp_path / "b.txt"),
    ]
    with pytest.raises(LevelError, match="no level matches"):
        expand_levels([str(tmp_path / "*.nothing")])


def test_a_seeded_spec_is_the_generator_with_that_seed(gen):
    a, b = load_spec(f"{gen}@5"), load_spec(f"{gen}@6")
    assert a.rows != b.rows
    assert a.name == "tiny@5"
    assert load_spec(f"{gen}@5").rows == a.rows


def test_a_seed_for_a_level_without_a_generator_is_an_error(tmp_path):
    txt = tmp_path / "m.txt"
    txt.write_text("M---F\nXXXXX\n")
    with pytest.raises(LevelError, match="generate"):
        load_level(txt, seed=3)
    yml = tmp_path / "m.yaml"
    yml.write_text("map_text: |\n  M---F\n  XXXXX\n")
    with pytest.raises(LevelError, match="generate") as e:
        load_level(yml, seed=3)
    assert e.value.key == "map_text"


def header(text: str, key: str) -> list[str]:
    return re.findall(rf"^# {key}: (.*)$", text, re.M)


def test_learning_on_a_level_set_with_validation_reports_both(gen, tmp_path, capsys):
    out = tmp_path / "t.bt"
    code = main(
        ["learn", f"{gen}@1-3", "--validate", f"{gen}@50-52", "-o", str(out), "--workers", "1",
         "--budget", "3000", "--curriculum", "1", "--no-timing"]
    )  # fmt: skip
    text = out.read_text()
    assert header(text, "training") == ["won 3 of 3 levels"] or code == 1
    (validation,) = header(text, "validation")
    won, total = map(int, re.match(r"won (\d+) of (\d+)", validation).groups())
    assert total == 3
    # The figures are the written tree's: replay it on the validation levels.
    tree = btc.compile(text, vocabularies=[vocabulary])
    replayed = sum(run_episode(tree, load_spec(f"{gen}@{s}")).status == "win" for s in (50, 51, 52))
    assert replayed == won
    assert "validation levels" in capsys.readouterr().err


def test_the_header_counts_nodes_of_the_tree_written_and_names_the_method(gen, tmp_path):
    out = tmp_path / "g.bt"
    main(["learn", "-q", f"{gen}@1", "-o", str(out), "--workers", "1", "--budget", "40",
          "--method", "gp", "--no-timing"])  # fmt: skip
    text = out.read_text()
    assert "pure-GP baseline" in text.splitlines()[0]
    module = btc.parse(text)
    size = btc.ast.size(module.trees[0].body)
    (line,) = header(text, "tree size")
    assert line.endswith(f", {size} after")


def test_the_progress_line_counts_equal_the_header_counts(gen, tmp_path, capsys):
    out = tmp_path / "p.bt"
    log = tmp_path / "run.jsonl"
    main(["learn", f"{gen}@1", "-o", str(out), "--workers", "1", "--budget", "300",
          "--no-timing"])  # fmt: skip
    err = capsys.readouterr().err
    done = [line for line in err.splitlines() if line.startswith("done")][-1]
    episodes, hits = re.search(r"episodes (\d+)/\d+ \(\d+%\)\s+hits (\d+)", done).groups()
    (line,) = header(out.read_text(), "episodes")
    assert line.startswith(f"{episodes} (cache hits {hits},")
    assert not log.exists()


def test_with_a_curriculum_each_level_line_is_that_levels_own_figure(tmp_path):
    """The curriculum orders levels easiest first; the header's per-level fitness must still be
    matched to the right level name (it once was not: figures of two levels swapped)."""
    out = tmp_path / "c.bt"
    levels = "examples/generated/testbed3.yaml@100-103"
    main(["learn", "-q", levels, "-o", str(out), "--workers", "1", "--budget", "3000",
          "--curriculum", "2", "--no-timing"])  # fmt: skip
    text = out.read_text()
    tree = btc.compile(text, vocabularies=[vocabulary])
    lines = re.findall(r"^# fitness: ([0-9.]+) on (\S+)", text, re.M)
    assert len(lines) == 4
    fitnesses = [float(f) for f, _ in lines]
    assert len(set(fitnesses)) > 1  # the levels differ, so a permutation would show
    for claimed, spec in lines:
        assert run_episode(tree, load_spec(spec)).fitness == pytest.approx(float(claimed), abs=1e-6)
