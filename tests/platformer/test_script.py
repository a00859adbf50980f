"""The traces' button-script syntax (traces/README.md, "Action script syntax")."""

from __future__ import annotations

import pytest
from btc.stdlib.platformer.engine import DOWN, JUMP, LEFT, RIGHT, SPEED
from btc.stdlib.platformer.script import MAX_TICKS, format_script, parse_script, play_script
from hypothesis import given, settings
from hypothesis import strategies as st

from btc.errors import BTError


def test_items_repeat_their_keys_for_n_ticks() -> None:
    assert parse_script("R*3,RJ*2,-*1") == [RIGHT] * 3 + [RIGHT | JUMP] * 2 + [0]


def test_a_missing_count_means_one_tick() -> None:
    assert parse_script("LDS,J") == [LEFT | DOWN | SPEED, JUMP]


def test_key_order_does_not_matter_and_whitespace_is_ignored() -> None:
    assert parse_script(" JR * 2 , S R ") == [RIGHT | JUMP] * 2 + [RIGHT | SPEED]


def test_an_empty_script_has_no_ticks() -> None:
    assert parse_script("") == []


@pytest.mark.parametrize("bad", ["X*3", "R*0", "R*", "R*-2", "R,,L", "*3", "RR", "-R", "R*1.5"])
def test_bad_scripts_are_errors(bad: str) -> None:
    with pytest.raises(BTError):
        parse_script(bad)


def test_a_script_of_over_a_million_ticks_is_refused_at_the_item_that_passes_it() -> None:
    # expanded one mask per tick: R*1000000000 would take 8 GB
    assert len(parse_script("R*600000,J*400000")) == MAX_TICKS
    with pytest.raises(BTError, match="longer than 1,000,000 ticks") as err:
        parse_script("R*600000,J*400001")
    assert err.value.column == 10


def test_an_error_names_the_column_of_the_item() -> None:
    with pytest.raises(BTError) as err:
        parse_script("R*3,Q*2")
    assert err.value.column == 5


@settings(max_examples=50)
@given(st.lists(st.integers(0, 31), max_size=40))
def test_format_script_is_the_inverse_of_parse_script(keys: list[int]) -> None:
    assert parse_script(format_script(keys)) == keys


def test_play_script_records_tick_0_and_every_tick() -> None:
    rows = ["-" * 20] * 13 + ["--M" + "-" * 17] + ["X" * 20] * 2
    states = play_script(rows, 0, "R*5")
    assert [s["tick"] for s in states] == list(range(6))
    assert states[0]["action"] == "-" and states[1]["action"] == "R"


def test_play_script_stops_after_the_game_ends() -> None:
    rows = ["-" * 20] * 13 + ["--M---F" + "-" * 13] + ["X" * 20] * 2
    states = play_script(rows, 0, "R*200")
    assert states[-1]["status"] == "WIN"
    assert [s["status"] for s in states[:-1]] == ["RUNNING"] * (len(states) - 1)


def test_play_script_reads_a_level_file(tmp_path) -> None:
    path = tmp_path / "lvl.txt"
    path.write_text("\r\n".join(["-" * 10] * 13 + ["--M-------"] + ["X" * 10] * 2) + "\r\n")
    states = play_script(path, 1, "-*3")
    assert states[-1]["mode"] == 1 and states[-1]["y"] == 223.0


def test_play_script_on_a_missing_file_is_an_error(tmp_path) -> None:
    with pytest.raises(BTError):
        play_script(tmp_path / "missing.txt", 0, "R")
