"""Levels: framework maps, level.yaml settings and their errors, the generator, the testbeds."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from btc.stdlib.platformer.generator import ENEMY_SETS, HEIGHT, generate
from btc.stdlib.platformer.levels import FitnessWeights, LevelError, load_level
from hypothesis import given, settings
from hypothesis import strategies as st

from btc.errors import BTError

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
SAMPLES = ROOT.parent / "shared" / "platformer" / "levels" / "mario-ai-framework"
SAMPLE_FILES = sorted(SAMPLES.glob("*/*.txt")) if SAMPLES.is_dir() else []

GROUND = "X" * 8
SMALL_MAP = ["--------", "--M---F-", GROUND]


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def yaml_level(tmp_path: Path, body: str, rows: list[str] = SMALL_MAP) -> Path:
    """A level.yaml with ``body`` and an inline literal map block at the end."""
    block = "".join(f"  {row}\n" for row in rows)
    return write(tmp_path, "level.yaml", body + "map_text: |\n" + block)


def error_of(path: Path) -> LevelError:
    with pytest.raises(LevelError) as info:
        load_level(path)
    return info.value


# -- framework maps ----------------------------------------------------------------------------


@pytest.mark.skipif(not SAMPLE_FILES, reason="the shared sample levels are not on this machine")
@pytest.mark.parametrize("path", SAMPLE_FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_sample_level_loads_and_builds_a_world(path):
    level = load_level(path)
    assert level.height in (15, 16)
    assert all(len(row) == level.width for row in level.rows)
    world = level.world()
    assert world.status == "RUNNING"


def test_a_txt_map_gets_the_default_settings(tmp_path):
    level = load_level(write(tmp_path, "flat.txt", "\n".join(SMALL_MAP) + "\n"))
    assert (level.name, level.mode, level.time_limit, level.radius) == ("flat", 2, 3000, 2)
    assert level.rows == tuple(SMALL_MAP)
    assert level.fitness == FitnessWeights()


def test_an_unknown_character_in_a_txt_map_names_its_line_and_column(tmp_path):
    err = error_of(write(tmp_path, "bad.txt", "--------\n--M-Z-F-\n" + GROUND + "\n"))
    assert (err.line, err.column) == (2, 5)
    assert "'Z'" in err.message
    assert err.filename.endswith("bad.txt")


def test_a_space_in_a_map_is_refused_rather_than_read_as_empty(tmp_path):
    err = error_of(write(tmp_path, "bad.txt", "--------\n--M -F--\n" + GROUND + "\n"))
    assert (err.line, err.column) == (2, 4)
    assert "space" in err.message


def test_a_short_row_names_the_row_and_where_it_ends(tmp_path):
    err = error_of(write(tmp_path, "ragged.txt", "--------\n--M--\n" + GROUND + "\n"))
    assert (err.line, err.column) == (2, 6)
    assert "5 tiles" in err.message and "8" in err.message


def test_a_long_row_points_at_its_first_extra_tile(tmp_path):
    err = error_of(write(tmp_path, "ragged.txt", "--------\n--M-----XX\n" + GROUND + "\n"))
    assert (err.line, err.column) == (2, 9)


def test_a_map_without_ground_is_refused(tmp_path):
    err = error_of(write(tmp_path, "sky.txt", "--------\n--M---F-\n--------\n"))
    assert "no ground" in err.message


def test_an_empty_map_is_refused(tmp_path):
    err = error_of(write(tmp_path, "empty.txt", "\n\n"))
    assert "no rows" in err.message


def test_two_mario_starts_are_refused(tmp_path):
    err = error_of(write(tmp_path, "two.txt", "--------\n-M-M--F-\n" + GROUND + "\n"))
    assert (err.line, err.column) == (2, 4)


def test_a_missing_level_file_is_a_bt_error_naming_it(tmp_path):
    with pytest.raises(BTError) as info:
        load_level(tmp_path / "nowhere.txt")
    assert "nowhere.txt" in info.value.render()


# -- level.yaml --------------------------------------------------------------------------------


def test_a_yaml_level_reads_every_setting(tmp_path):
    path = yaml_level(
        tmp_path,
        "name: demo\nmario: {mode: small}\ntime_limit: 500\nobservation: {radius: 1}\n"
        "fitness: {hurt_penalty: 0.1, death_penalty: 0.2, kill_bonus: 0.01, epsilon: 0.05}\n",
    )
    level = load_level(path)
    assert (level.name, level.mode, level.time_limit, level.radius) == ("demo", 0, 500, 1)
    assert level.fitness == FitnessWeights(0.1, 0.2, 0.01, 0.05)
    assert level.rows == tuple(SMALL_MAP)
    assert level.world().time_left_ms == 30 * 500  # at tick 0


def test_a_yaml_map_file_is_read_relative_to_the_yaml(tmp_path):
    (tmp_path / "maps").mkdir()
    write(tmp_path / "maps", "m.txt", "\n".join(SMALL_MAP) + "\n")
    path = write(tmp_path, "level.yaml", "map: maps/m.txt\n")
    assert load_level(path).rows == tuple(SMALL_MAP)


def test_a_missing_map_file_names_the_map_key(tmp_path):
    err = error_of(write(tmp_path, "level.yaml", "name: x\nmap: maps/none.txt\n"))
    assert err.line == 2 and "maps/none.txt" in err.message and err.key == "map"


def test_an_error_in_a_map_file_names_the_map_file(tmp_path):
    write(tmp_path, "m.txt", "--------\n--M--?-Z\n" + GROUND + "\n")
    err = error_of(write(tmp_path, "level.yaml", "map: m.txt\n"))
    assert err.filename.endswith("m.txt") and (err.line, err.column) == (2, 8)


def test_an_unknown_key_suggests_the_nearest_one(tmp_path):
    err = error_of(yaml_level(tmp_path, "mario:\n  mdoe: fire\n"))
    assert err.key == "mario.mdoe"
    assert (err.line, err.column) == (2, 3)
    assert "did you mean 'mode'" in err.message


def test_an_unknown_top_level_key_is_refused(tmp_path):
    err = error_of(yaml_level(tmp_path, "time_limt: 30\n"))
    assert err.key == "time_limt" and "time_limit" in err.message


def test_a_bad_mode_names_the_key(tmp_path):
    err = error_of(yaml_level(tmp_path, "mario: {mode: huge}\n"))
    assert err.key == "mario.mode" and err.line == 1 and "'huge'" in err.message


def test_a_mode_may_be_given_as_its_number(tmp_path):
    assert load_level(yaml_level(tmp_path, "mario: {mode: 1}\n")).mode == 1


def test_a_time_limit_of_the_wrong_type_names_the_key(tmp_path):
    err = error_of(yaml_level(tmp_path, "time_limit: soon\n"))
    assert err.key == "time_limit" and (err.line, err.column) == (1, 13)
    assert "integer" in err.message


@pytest.mark.parametrize("key", ["name", "description", "map"])
def test_a_lone_surrogate_in_a_level_string_names_the_key(tmp_path, key):
    # YAML reads "\ud800" as a str no file name or UTF-8 output can hold (a map path of it
    # was an internal error, a name went on into learned trees and demo files)
    body = f'{key}: "x\\ud800"\n'
    path = write(tmp_path, "level.yaml", body) if key == "map" else yaml_level(tmp_path, body)
    err = error_of(path)
    assert err.key == key and (err.line, err.column) == (1, len(key) + 3)
    assert "lone surrogate" in err.message


def test_a_map_path_with_an_undecodable_byte_is_read(tmp_path):
    # "\udcff" is how Python's os functions name the byte 0xff of a file name
    folder = tmp_path / os.fsdecode(b"d\xff")
    folder.mkdir()
    write(folder, "m.txt", "\n".join(SMALL_MAP) + "\n")
    level = load_level(write(tmp_path, "level.yaml", 'map: "d\\udcff/m.txt"\n'))
    assert level.rows == tuple(SMALL_MAP)


def test_a_400_digit_time_limit_is_a_whole_number_like_any_other(tmp_path):
    level = load_level(yaml_level(tmp_path, f"time_limit: {'9' * 400}\n"))
    assert level.time_limit == int("9" * 400)


def test_a_boolean_is_not_an_integer(tmp_path):
    err = error_of(yaml_level(tmp_path, "time_limit: true\n"))
    assert err.key == "time_limit"


def test_a_negative_radius_is_refused(tmp_path):
    err = error_of(yaml_level(tmp_path, "observation: {radius: -1}\n"))
    assert err.key == "observation.radius"


def test_an_epsilon_of_zero_is_refused_because_non_wins_must_stay_below_one(tmp_path):
    err = error_of(yaml_level(tmp_path, "fitness: {epsilon: 0}\n"))
    assert err.key == "fitness.epsilon"


def test_a_section_that_is_not_a_mapping_is_refused(tmp_path):
    err = error_of(yaml_level(tmp_path, "mario: fire\n"))
    assert err.key == "mario" and "mapping" in err.message


def test_a_key_given_twice_is_refused(tmp_path):
    err = error_of(yaml_level(tmp_path, "time_limit: 10\ntime_limit: 20\n"))
    assert err.line == 2 and "twice" in err.message


def test_malformed_yaml_reports_its_line_and_column(tmp_path):
    err = error_of(write(tmp_path, "level.yaml", "name: x\nmario: {mode: fire\ntime_limit: 3\n"))
    assert err.line is not None and err.line >= 2 and err.column is not None
    assert "malformed YAML" in err.message


def test_a_yaml_file_that_is_a_list_is_refused(tmp_path):
    err = error_of(write(tmp_path, "level.yaml", "- a\n- b\n"))
    assert "mapping" in err.message


def test_an_empty_yaml_file_is_refused(tmp_path):
    assert "empty" in error_of(write(tmp_path, "level.yaml", "")).message


def test_a_yaml_level_needs_a_map(tmp_path):
    err = error_of(write(tmp_path, "level.yaml", "name: nothing\n"))
    assert "map" in err.message


def test_two_map_sources_are_refused(tmp_path):
    err = error_of(yaml_level(tmp_path, "generate: {seed: 1}\n"))
    assert err.key == "map_text" and "keep one" in err.message


def test_a_bad_character_in_map_text_is_located_in_the_yaml(tmp_path):
    path = yaml_level(tmp_path, "name: x\n", ["--------", "--M-?-F@", "XXXXX~XX"])
    err = error_of(path)
    # line 1 name, line 2 "map_text: |", rows on lines 3..5, indented by 2
    assert (err.line, err.column) == (5, 8)
    assert "~" in err.render()


def test_a_ragged_map_text_row_is_located_in_the_yaml(tmp_path):
    err = error_of(yaml_level(tmp_path, "", ["--------", "--M---", GROUND]))
    assert (err.line, err.column) == (3, 9)


def test_generate_options_are_checked(tmp_path):
    err = error_of(write(tmp_path, "level.yaml", "generate: {seed: 1, enemies: dragons}\n"))
    assert err.key == "generate.enemies" and "walking" in err.message
    err = error_of(write(tmp_path, "level.yaml", "generate: {seed: 1, gaps: maybe}\n"))
    assert err.key == "generate.gaps"
    err = error_of(write(tmp_path, "level.yaml", "generate: {seed: 1, difficulty: 9}\n"))
    assert err.key == "generate.difficulty"
    err = error_of(write(tmp_path, "level.yaml", "generate: {sede: 1}\n"))
    assert "did you mean 'seed'" in err.message


def test_a_generated_yaml_level_matches_the_generator(tmp_path):
    path = write(
        tmp_path,
        "level.yaml",
        "generate: {seed: 5, length: 90, difficulty: 2, enemies: flying, gaps: true}\n",
    )
    expected = generate(seed=5, length=90, difficulty=2, enemies="flying", gaps=True)
    assert load_level(path).rows == tuple(expected)


def test_the_receptive_field_of_radius_two_has_the_papers_52_conditions(tmp_path):
    level = load_level(yaml_level(tmp_path, ""))
    assert len(level.conditions) == 52
    assert len(set(level.conditions)) == 52


def test_the_error_renders_file_line_column_and_caret(tmp_path):
    err = error_of(write(tmp_path, "bad.txt", "--------\n--M-Z-F-\n" + GROUND + "\n"))
    first, shown, caret = err.render().splitlines()
    assert first.startswith(f"{tmp_path / 'bad.txt'}:2:5: error:")
    assert shown.strip() == "--M-Z-F-" and caret.index("^") == shown.index("Z")


# -- the generator -----------------------------------------------------------------------------

options = st.fixed_dictionaries(
    {
        "seed": st.integers(0, 10_000),
        "length": st.integers(40, 260),
        "difficulty": st.integers(0, 4),
        "enemies": st.sampled_from(ENEMY_SETS),
        "gaps": st.booleans(),
        "pipes": st.booleans(),
        "blocks": st.booleans(),
    }
)


@settings(max_examples=40, deadline=None)
@given(options)
def test_generated_levels_are_valid_maps_with_a_start_and_a_finish(kw):
    rows = generate(**kw)
    assert len(rows) == HEIGHT and {len(r) for r in rows} == {kw["length"]}
    text = "\n".join(rows)
    assert text.count("M") == 1 and text.count("F") == 1
    from btc.stdlib.platformer.levels import level_from_text

    level_from_text(text)  # every character is legal and there is ground


@settings(max_examples=15, deadline=None)
@given(options)
def test_the_generator_is_deterministic_by_seed(kw):
    assert generate(**kw) == generate(**kw)


def test_different_seeds_give_different_levels():
    assert generate(seed=1, length=150) != generate(seed=2, length=150)


@settings(max_examples=25, deadline=None)
@given(options)
def test_generated_options_are_respected(kw):
    rows = generate(**kw)
    text = "".join(rows)
    if kw["enemies"] == "none":
        assert not set(text) & set("gGkKrRyYTBb")
    if kw["enemies"] == "walking":
        assert not set(text) & set("GKRY")
    if kw["enemies"] == "flying":
        assert not set(text) & set("gkry")
    if not kw["gaps"]:
        assert "-" not in rows[-1]  # the bottom row is ground all along
    if not kw["pipes"]:
        assert not set(text) & set("tTBb")
    if not kw["blocks"]:
        assert not set(text) & set("SCQ?#%|")


def test_a_gap_level_has_gaps_and_floors_never_climb_more_than_three_tiles():
    rows = generate(seed=11, length=250, difficulty=3, gaps=True)
    tops = []
    for x in range(len(rows[0])):
        column = [rows[y][x] for y in range(HEIGHT)]
        tops.append(
            next(
                (
                    y
                    for y in range(HEIGHT)
                    if column[y] == "X" and all(c == "X" for c in column[y:])
                ),
                None,
            )
        )
    assert None in tops
    solid = [t for t in tops if t is not None]
    assert all(a - b <= 3 for a, b in zip(solid, solid[1:], strict=False))


# -- the testbeds ------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["testbed1", "testbed2", "testbed3"])
def test_the_testbeds_load_in_fire_mode_with_150_to_250_tiles(name):
    level = load_level(EXAMPLES / f"{name}.yaml")
    assert level.mode == 2
    assert 150 <= level.width <= 250


def test_testbed1_has_no_enemies_and_no_cliffs():
    level = load_level(EXAMPLES / "testbed1.yaml")
    assert not set("".join(level.rows)) & set("gGkKrRyYTBb*")
    assert "-" not in level.rows[-1]


def test_testbed2_has_walking_enemies_and_no_cliffs():
    level = load_level(EXAMPLES / "testbed2.yaml")
    text = "".join(level.rows)
    assert set(text) & set("gkr") and not set(text) & set("GKRY")
    assert "-" not in level.rows[-1]


def test_testbed3_has_flying_enemies_and_cliffs():
    level = load_level(EXAMPLES / "testbed3.yaml")
    assert set("".join(level.rows)) & set("GKR")
    assert "-" in level.rows[-1]
