"""Episodes: the loop, the result, the fitness, the trace, early termination, determinism."""

from __future__ import annotations

from pathlib import Path

import pytest
from btc.stdlib.platformer.engine import JUMP, RIGHT, SPEED
from btc.stdlib.platformer.episode import EpisodeResult, fitness, key_letters, run_episode
from btc.stdlib.platformer.levels import FitnessWeights, Level, load_level
from btc.stdlib.platformer.vocabulary import PlatformerContext, observe
from hypothesis import given, settings
from hypothesis import strategies as st

import btc

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
SAMPLES = ROOT.parent / "shared" / "platformer" / "levels" / "mario-ai-framework"
SAMPLE_FILES = sorted(SAMPLES.glob("*/*.txt")) if SAMPLES.is_dir() else []

FLAT = Level("flat", ("-" * 30, "--M" + "-" * 24 + "F--", "X" * 30), time_limit=400)
GAP = Level("gap", ("-" * 30, "--M" + "-" * 24 + "F--", "X" * 8 + "-" * 6 + "X" * 16))
GOOMBA = Level("goomba", ("-" * 30, "--M" + "-" * 5 + "g" + "-" * 18 + "F--", "X" * 30))


def press(keys: int):
    def tree(ctx: PlatformerContext) -> None:
        ctx.keys |= keys

    return tree


def mario() -> btc.Tree:
    return btc.compile((EXAMPLES / "mario.bt").read_text(encoding="utf-8"))


@pytest.mark.parametrize("name", ["testbed1", "testbed2", "testbed3"])
def test_mario_bt_finishes_the_testbeds(name):
    result = run_episode(mario(), load_level(EXAMPLES / f"{name}.yaml"))
    assert result.status == "win"
    assert result.fitness == 1.0


def test_walking_right_on_a_flat_level_wins_with_fitness_one():
    result = run_episode(press(RIGHT), FLAT)
    assert result.status == "win" and result.fitness == 1.0
    assert result.distance > 0 and result.hurts == 0 and result.mode == "fire"


def test_walking_into_a_gap_is_death():
    result = run_episode(press(RIGHT), GAP)
    assert result.status == "dead"
    assert 0 < result.fitness < 1


def test_a_hurt_costs_fitness_and_a_mode():
    hurt = run_episode(press(RIGHT), GOOMBA, max_ticks=60)
    clean = run_episode(press(RIGHT), GOOMBA.replace(rows=FLAT.rows), max_ticks=60)
    assert hurt.hurts == 1 and hurt.mode == "large"
    assert hurt.fitness < clean.fitness


def test_a_fireball_kill_is_counted_by_cause():
    def shoot_then_wait(ctx: PlatformerContext) -> None:
        if ctx.world.tick % 2 == 0:
            ctx.keys |= SPEED

    result = run_episode(shoot_then_wait, GOOMBA, max_ticks=80)
    assert result.kills == 1 and result.kills_by["fire"] == 1


def test_standing_still_stalls_after_stall_ticks():
    result = run_episode(press(0), FLAT, stall_ticks=25)
    assert result.status == "timeout" and result.stalled
    assert result.ticks == 25


def test_max_ticks_stops_the_episode_without_calling_it_a_stall():
    result = run_episode(press(RIGHT), load_level(EXAMPLES / "testbed1.yaml"), max_ticks=50)
    assert result.ticks == 50 and result.status == "timeout" and not result.stalled


def test_the_clock_ends_the_episode_at_the_time_limit():
    result = run_episode(press(0), FLAT.replace(time_limit=120))
    assert result.status == "timeout" and result.ticks == 120 and result.time_left == 0
    assert not result.stalled


def test_time_left_counts_the_ticks_left_on_the_clock():
    result = run_episode(press(RIGHT), FLAT)
    assert result.status == "win"
    assert result.time_left == FLAT.time_limit - result.ticks


def test_a_compiled_tree_is_reset_before_the_episode():
    tree = btc.compile("import platformer\ntree main: sequence*(repeat(3) right, jump)\n")
    first = run_episode(tree, FLAT, max_ticks=30, trace=True)
    second = run_episode(tree, FLAT, max_ticks=30, trace=True)
    assert first.trace == second.trace


def test_the_same_episode_twice_gives_the_same_result_and_trace():
    level = load_level(EXAMPLES / "testbed2.yaml")
    first = run_episode(mario(), level, trace=True)
    second = run_episode(mario(), level, trace=True)
    assert first == second
    assert first.trace == second.trace
    assert first.to_json() == second.to_json()


def test_to_json_has_the_documented_keys():
    data = run_episode(press(RIGHT), FLAT).to_json()
    assert list(data)[:8] == [
        "status", "fitness", "distance", "ticks", "kills", "hurts", "mode", "time_left",
    ]  # fmt: skip
    assert set(data["kills_by"]) == {"stomp", "fire", "shell", "fall"}
    assert data["mode"] in ("small", "large", "fire")


def test_the_trace_has_one_record_per_tick():
    result = run_episode(mario(), load_level(EXAMPLES / "testbed1.yaml"), trace=True)
    trace = result.trace
    n = result.ticks
    assert len(trace) == n
    assert len(trace.conditions) == len(trace.xs) == len(trace.ys) == len(trace.fitness) == n
    assert trace.names == load_level(EXAMPLES / "testbed1.yaml").conditions
    assert trace.fitness[-1] == result.fitness == 1.0
    assert all(f < 1 for f in trace.fitness[:-1])


def test_the_trace_records_what_the_tree_saw_and_pressed():
    level = load_level(EXAMPLES / "testbed2.yaml")
    seen: list[tuple[int, int]] = []

    def spy(ctx: PlatformerContext) -> None:
        ctx.keys |= RIGHT | (JUMP if ctx.can_jump() and ctx.world.tick % 20 < 8 else 0)
        seen.append((observe(ctx, level.radius), ctx.keys))

    result = run_episode(spy, level, trace=True, max_ticks=300)
    assert list(zip(result.trace.conditions, result.trace.keys, strict=True)) == seen


def test_a_non_win_trace_ends_at_the_result_fitness():
    result = run_episode(press(RIGHT), GAP, trace=True)
    assert result.trace.fitness[-1] == result.fitness


def test_trace_values_name_the_conditions():
    result = run_episode(press(RIGHT), FLAT, trace=True, max_ticks=5)
    values = result.trace.values(3)
    assert values["obstacle(0, -1)"] is True and values["can_shoot"] is True
    assert len(values) == 52


def test_key_letters_use_the_traces_script_letters():
    assert key_letters(0) == "-"
    assert key_letters(RIGHT | JUMP) == "RJ"
    assert key_letters(31) == "LRDSJ"


# -- fitness -----------------------------------------------------------------------------------

weights = st.builds(
    FitnessWeights,
    st.floats(0, 1),
    st.floats(0, 1),
    st.floats(0, 0.1),
    st.floats(1e-6, 0.5),
)


@settings(max_examples=200, deadline=None)
@given(
    weights,
    st.booleans(),
    st.floats(-100, 5000),
    st.floats(1, 4000),
    st.integers(0, 5),
    st.integers(0, 30),
)
def test_fitness_is_in_0_1_and_below_one_unless_won(w, dead, distance, length, hurts, kills):
    gamma = fitness(w, won=False, dead=dead, distance=distance, length=length, hurts=hurts,
                    kills=kills)  # fmt: skip
    assert 0.0 <= gamma < 1.0


def test_a_win_is_fitness_one_whatever_the_hurts():
    assert fitness(FitnessWeights(), won=True, dead=False, distance=10, length=100, hurts=3,
                   kills=0) == 1.0  # fmt: skip


@settings(max_examples=100, deadline=None)
@given(weights, st.floats(0, 1000), st.floats(0, 1000), st.integers(0, 3))
def test_fitness_grows_with_distance_and_falls_with_hurts(w, a, b, hurts):
    low, high = sorted((a, b))
    common = dict(won=False, dead=False, length=1000.0, kills=0)
    assert fitness(w, distance=low, hurts=hurts, **common) <= fitness(
        w, distance=high, hurts=hurts, **common
    )
    assert fitness(w, distance=high, hurts=hurts + 1, **common) <= fitness(
        w, distance=high, hurts=hurts, **common
    )


@settings(max_examples=15, deadline=None)
@given(st.lists(st.sampled_from([0, RIGHT, RIGHT | JUMP, RIGHT | SPEED, JUMP]), min_size=1))
def test_only_a_win_scores_one(script):
    def play(ctx: PlatformerContext) -> None:
        ctx.keys = script[ctx.world.tick % len(script)]

    result = run_episode(play, GOOMBA.replace(time_limit=300))
    assert isinstance(result, EpisodeResult)
    assert (result.fitness == 1.0) == (result.status == "win")


# -- every sample level ------------------------------------------------------------------------


@pytest.mark.skipif(not SAMPLE_FILES, reason="the shared sample levels are not on this machine")
@pytest.mark.parametrize("path", SAMPLE_FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_a_scripted_run_on_every_sample_level_never_raises(path):
    script = [RIGHT] * 10 + [RIGHT | JUMP] * 8 + [RIGHT | SPEED] * 6 + [SPEED | JUMP] * 3

    def play(ctx: PlatformerContext) -> None:
        ctx.keys = script[ctx.world.tick % len(script)]

    result = run_episode(play, load_level(path), trace=True, max_ticks=800)
    assert result.status in ("win", "dead", "timeout")
    assert 0.0 <= result.fitness <= 1.0


@settings(max_examples=100, deadline=None)
@given(st.floats(1, 999), st.floats(1, 999), st.integers(0, 3))
def test_deaths_early_in_a_level_still_rank_by_distance(a, b, hurts):
    # A subtracted death penalty clamped every early death to 0: a flat landscape (issue 8).
    low, high = sorted((a, b))
    common = dict(won=False, dead=True, length=20_000.0, kills=0, hurts=hurts)
    w = FitnessWeights()
    assert 0.0 < fitness(w, distance=low, **common)
    if high > low * 1.001:
        assert fitness(w, distance=low, **common) < fitness(w, distance=high, **common)


@pytest.mark.parametrize("name", ["testbed4", "testbed5"])
def test_the_harder_testbeds_load_and_mario_bt_does_not_finish_them(name):
    level = load_level(EXAMPLES / f"{name}.yaml")
    assert level.mode == 2 and level.time_limit == 3000
    assert run_episode(mario(), level).status != "win"


@pytest.mark.parametrize("kind", ["testbed1", "testbed2", "testbed3", "notchlike"])
def test_every_generated_family_loads_with_any_seed(kind):
    from btc.stdlib.platformer.levels import load_spec

    rows = {load_spec(f"{EXAMPLES}/generated/{kind}.yaml@{s}").rows for s in (0, 1, 2)}
    assert len(rows) == 3
