"""Perceptions: the condition sets a tree sees (paper, fieldN, derived) and the derived
conditions, each checked on a hand-built scene (docs/platformer.md, "Derived conditions")."""

from __future__ import annotations

import pickle

import pytest
from btc.stdlib.platformer.context import DERIVED
from btc.stdlib.platformer.engine import JUMP, RIGHT, World
from btc.stdlib.platformer.episode import run_episode
from btc.stdlib.platformer.levels import (
    Level,
    LevelError,
    load_level,
    parse_perception,
    perception_name,
)
from btc.stdlib.platformer.task import PlatformerTask
from btc.stdlib.platformer.vocabulary import (
    PlatformerContext,
    derived_conditions,
    perceive,
    perception_conditions,
    receptive_field,
    vocabulary,
)
from hypothesis import given, settings
from hypothesis import strategies as st

import btc
from btc.ast import Leaf


def world_of(*rows: str, mode: int = 2) -> World:
    return World(list(rows), mode=mode, timer_ms=0)


def settled(*rows: str, ticks: int = 3) -> PlatformerContext:
    """A context on ``rows`` after Mario has stood still for ``ticks`` ticks."""
    world = world_of(*rows)
    for _ in range(ticks):
        world.step(0)
    return PlatformerContext(world)


def value(ctx: PlatformerContext, name: str, *args: int) -> bool:
    """A condition as a tree asks it (the vocabulary's function)."""
    return bool(vocabulary[name].function(ctx, *args))


def bit(ctx: PlatformerContext, name: str, *args: int) -> bool:
    """The condition's bit in the derived perception's trace mask."""
    index = perception_conditions(-1, True).index(Leaf(name, args))
    return bool(perceive(ctx, -1, True) >> index & 1)


# -- names ------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("paper", (2, False)),
        ("field3", (3, False)),
        ("field4", (4, False)),
        ("field0", (0, False)),
        ("derived", (-1, True)),
        ("derived+paper", (2, True)),
        ("derived+field3", (3, True)),
    ],
)
def test_a_perception_name_gives_its_field_radius_and_derived_flag(name, expected):
    assert parse_perception(name) == expected
    assert parse_perception(perception_name(*expected)) == expected


def test_field2_is_the_paper_perception():
    assert perception_name(*parse_perception("field2")) == "paper"


@pytest.mark.parametrize("name", ["", "field", "field9", "field-1", "fields", "derived+", "Paper"])
def test_an_unknown_perception_name_is_refused_with_the_forms_allowed(name):
    with pytest.raises(ValueError, match="expected paper, fieldN"):
        parse_perception(name)


def test_the_paper_perception_is_the_receptive_field_of_radius_2():
    assert perception_conditions(2, False) == receptive_field(2)
    assert len(perception_conditions(2, False)) == 52


def test_the_derived_perception_is_can_jump_can_shoot_then_the_derived_conditions():
    conditions = perception_conditions(-1, True)
    assert conditions[:2] == (Leaf("can_jump", ()), Leaf("can_shoot", ()))
    assert conditions[2:] == derived_conditions()
    assert len(set(conditions)) == len(conditions) == 2 + len(DERIVED)


def test_derived_plus_a_field_puts_the_derived_conditions_after_the_field():
    assert perception_conditions(3, True) == (*receptive_field(3), *derived_conditions())


def test_every_derived_condition_is_in_the_vocabulary_with_its_domain():
    instances = set(vocabulary.instances("condition"))
    assert set(derived_conditions()) <= instances


# -- level files -------------------------------------------------------------------------------


def write_level(tmp_path, observation: str):
    path = tmp_path / "level.yaml"
    path.write_text(
        "map_text: |\n  --------\n  -M----F-\n  XXXXXXXX\n" + f"observation: {observation}\n"
    )
    return path


def test_a_level_file_chooses_its_perception(tmp_path):
    level = load_level(write_level(tmp_path, "{perception: derived}"))
    assert level.perception == "derived"
    assert level.conditions == perception_conditions(-1, True)


def test_a_level_file_radius_is_a_field_perception(tmp_path):
    assert load_level(write_level(tmp_path, "{radius: 3}")).perception == "field3"


def test_an_unknown_perception_in_a_level_file_names_the_key(tmp_path):
    with pytest.raises(LevelError) as info:
        load_level(write_level(tmp_path, "{perception: fov9}"))
    assert info.value.key == "observation.perception"
    assert info.value.line == 5


def test_a_level_file_giving_radius_and_perception_is_refused(tmp_path):
    with pytest.raises(LevelError, match="'radius' or 'perception', not both"):
        load_level(write_level(tmp_path, "{radius: 3, perception: derived}"))


def test_perceived_replaces_the_conditions_and_keeps_the_map():
    level = Level("flat", ("--------", "-M----F-", "XXXXXXXX"))
    derived = level.perceived("derived")
    assert derived.rows == level.rows and derived.conditions == perception_conditions(-1, True)
    assert level.perceived("paper") is level


# -- the derived conditions on hand-built scenes -------------------------------------------------

GAP = (
    "------------",
    "------------",
    "-M--------F-",
    "XXXX--XXXXXX",
    "XXXX--XXXXXX",
)


def test_gap_ahead_is_a_column_without_ground_below_the_feet():
    ctx = settled(*GAP)
    assert ctx.feet == (1, 2)
    assert [value(ctx, "gap_ahead", k) for k in range(6)] == [0, 0, 0, 1, 1, 0]


def test_a_two_tile_drop_is_a_drop_not_a_gap():
    # Through the 5x5 field both columns ahead look alike (obstacle(2, -1) and (2, -2) open);
    # the drop has ground further down.
    ctx = settled(
        "------------",
        "-M--------F-",
        "XXX---------",
        "XXX---------",
        "XXXXXXXXXXXX",
    )
    assert ctx.feet == (1, 1)
    assert not value(ctx, "obstacle", 2, -1) and not value(ctx, "obstacle", 2, -2)
    assert value(ctx, "drop_ahead", 2) and not value(ctx, "gap_ahead", 2)
    assert not value(ctx, "drop_ahead", 1)  # Mario's ground goes on under column 1


def test_a_gap_is_not_a_drop():
    ctx = settled(*GAP)
    assert not value(ctx, "drop_ahead", 3) and value(ctx, "gap_ahead", 3)


def test_wall_ahead_is_a_column_blocked_from_the_feet_up_to_its_height():
    ctx = settled(
        "------------",
        "------------",
        "---t--------",
        "-M-t------F-",
        "XXXXXXXXXXXX",
    )
    assert ctx.feet == (1, 3)
    heights = {(k, h): value(ctx, "wall_ahead", k, h) for k in (1, 2, 3) for h in (1, 2, 3, 4)}
    assert [h for (k, h), v in heights.items() if v] == [1, 2]
    assert all(k == 2 for (k, h), v in heights.items() if v)


def test_block_above_is_a_tile_two_to_four_rows_over_the_feet():
    rows = ["------", "------", "------", "------", "-M--F-", "XXXXXX"]
    assert not value(settled(*rows), "block_above")
    for row in (1, 2):  # 3 and 2 rows above the feet (row 4)
        scene = list(rows)
        scene[row] = "-S----"
        assert value(settled(*scene), "block_above"), row
    scene = list(rows)
    scene[3] = "-S----"  # right over the head of small... Mario's feet row minus 1
    assert not value(settled(*scene), "block_above")


def test_landing_safe_is_ground_four_and_five_columns_ahead():
    assert not value(settled(*GAP), "landing_safe")  # the gap is 3 to 4 columns ahead
    assert not value(settled("------------", "-M--------F-", "XXXXX-XXXXXX"), "landing_safe")
    assert not value(settled("------------", "-M--------F-", "XXXXXX-XXXXX"), "landing_safe")
    assert value(settled("------------", "-M--------F-", "XXXXXXX-XXXX"), "landing_safe")


def test_enemy_ahead_counts_the_columns_up_to_k_at_marios_height():
    ctx = settled("------------", "-M--g-----F-", "XXXXXXXXXXXX", ticks=1)
    fx, fy = ctx.feet
    columns = sorted({x - fx for x, y in ctx.world.enemy_cells() if y == fy})
    assert columns[0] == 3
    assert [value(ctx, "enemy_ahead", k) for k in range(1, 5)] == [0, 0, 1, 1]
    assert not value(ctx, "enemy_behind")


def test_enemy_behind_above_and_below():
    ctx = settled("-g----------", "------------", "--M-------F-", "XXXXXXXXXXXX", ticks=1)
    assert value(ctx, "enemy_above")  # the goomba (not yet fallen) is 2 rows above, 1 left
    ctx = settled("------------", "g-M-------F-", "XXXXXXXXXXXX", ticks=1)
    assert value(ctx, "enemy_behind") and not value(ctx, "enemy_ahead", 4)
    world = world_of("-----------", "--M--------", "-----------", "---------F-", "XXXgXXXXXXX")
    ctx = PlatformerContext(world)
    assert value(ctx, "enemy_below")


def test_on_ground_is_false_in_a_jump():
    ctx = settled("------------", "------------", "-M--------F-", "XXXXXXXXXXXX")
    assert value(ctx, "on_ground")
    ctx.world.step(JUMP)
    ctx.world.step(JUMP)
    assert not value(ctx, "on_ground")


def test_falling_is_the_way_down_of_a_jump_not_the_way_up():
    ctx = settled(*(["------------"] * 6), "-M--------F-", "XXXXXXXXXXXX")
    assert not value(ctx, "falling")  # on the ground
    seen = []
    for _ in range(40):
        ctx.world.step(JUMP)
        seen.append(value(ctx, "falling"))
        if ctx.world.mario.on_ground:
            break
    up = seen.index(True)
    assert up > 3 and all(seen[up:-1]) and not any(seen[:up])
    assert not seen[-1]  # landed


# -- the trace mask agrees with the conditions ---------------------------------------------------


def _check_perceive(world: World, radius: int) -> None:
    ctx = PlatformerContext(world)
    mask = perceive(ctx, radius, True)
    for i, leaf in enumerate(perception_conditions(radius, True)):
        assert bool(mask >> i & 1) == value(ctx, leaf.name, *leaf.args), (world.tick, leaf)


@settings(max_examples=20, deadline=None)
@given(keys=st.lists(st.integers(0, 31), min_size=1, max_size=80), radius=st.sampled_from([-1, 2]))
def test_perceive_agrees_with_every_condition(keys, radius):
    world = world_of(
        "-----------------------",
        "------G-------S?-------",
        "------------------t---F",
        "--M---g--k---tt---t----",
        "XXXXXXXXXXXXXXXXX--XXXX",
        "XXXXXXXXXXXXXXXXX--XX--",
    )
    for k in keys:
        world.step(k)
        _check_perceive(world, radius)


def test_perceive_agrees_at_the_right_edge_of_the_map():
    world = world_of("------", "---M-F", "XXXX-X")
    for _ in range(6):
        world.step(RIGHT)
        _check_perceive(world, -1)


def test_the_derived_bits_follow_a_tile_that_changed():
    ctx = settled("------", "------", "------", "-S----", "------", "-M--F-", "XXXXXX")
    assert bit(ctx, "block_above")
    ctx.world.level.set_block(1, 3, 0)
    ctx.world.step(0)
    assert not bit(ctx, "block_above")


# -- trees and the learner's task ----------------------------------------------------------------

HAND = """import platformer

tree main:
    fallback:
        sequence:
            gap_ahead(1)
            jump
            right
        sequence:
            wall_ahead(1, 1)
            jump
            right
        sequence:
            enemy_ahead(2)
            can_shoot
            shoot
            right
        sequence:
            can_jump
            not on_ground
            jump
            right
        right
"""


def test_btc_check_knows_the_derived_conditions():
    report = btc.check(btc.parse(HAND))
    assert report.diagnostics == []
    assert report.kind("gap_ahead") == report.kind("landing_safe") == "condition"


def test_btc_check_refuses_a_derived_condition_without_its_argument():
    report = btc.check(btc.parse("import platformer\ntree main: sequence(gap_ahead, right)\n"))
    assert not report.ok


def test_a_hand_written_tree_of_derived_conditions_plays_the_same_inlined_and_called():
    level = Level("gap", GAP).perceived("derived")
    inlined = run_episode(btc.compile(HAND), level, trace=True)
    called = run_episode(btc.compile(HAND, inline=False), level, trace=True)
    assert inlined.status == "win"
    assert inlined == called and inlined.trace == called.trace


def test_a_task_with_a_perception_traces_its_conditions(tmp_path):
    path = tmp_path / "gap.txt"
    path.write_text("\n".join(GAP) + "\n")
    task = PlatformerTask([str(path)], perception="derived")
    assert task.conditions() == list(perception_conditions(-1, True))
    trace = task.trace(Leaf("right"), 0)
    assert trace.conditions == perception_conditions(-1, True)
    died_over_gap = [m >> task.conditions().index(Leaf("gap_ahead", (0,))) & 1 for m in trace.masks]
    assert any(died_over_gap)


def test_a_task_keeps_its_perception_when_sent_to_a_worker(tmp_path):
    path = tmp_path / "gap.txt"
    path.write_text("\n".join(GAP) + "\n")
    task = pickle.loads(pickle.dumps(PlatformerTask([str(path)], perception="field3")))
    assert task.levels[0].perception == "field3"
    shipped = pickle.loads(pickle.dumps(task.shippable()))
    assert shipped.conditions() == list(receptive_field(3))


def test_a_task_refuses_an_unknown_perception(tmp_path):
    with pytest.raises(ValueError, match="unknown perception"):
        PlatformerTask(["x.txt"], perception="eyes")


def test_recording_a_demo_on_a_level_without_a_field_is_refused_before_playing(tmp_path, capsys):
    from btc.cli import main

    path = tmp_path / "derived.yaml"
    path.write_text(
        "map_text: |\n  --------\n  -M----F-\n  XXXXXXXX\nobservation: {perception: derived}\n"
    )
    demo = tmp_path / "d.jsonl"
    code = main(["play", str(path), "--agent", "keys:R*10", "--record", str(demo)])
    assert code == 2
    assert "observed with perception derived" in capsys.readouterr().err
    assert not demo.exists()


def test_play_records_the_levels_perception():
    from btc.stdlib.platformer.play import play

    level = Level("gap", GAP).perceived("derived")
    result = play(lambda ctx: None, level, record=True, max_ticks=5)
    expected = run_episode(lambda ctx: None, level, trace=True, max_ticks=5)
    assert result.trace.conditions == expected.trace.conditions
