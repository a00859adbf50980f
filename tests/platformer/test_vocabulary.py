"""The platformer vocabulary: key actions, receptive-field coordinates, can_jump, can_shoot."""

from __future__ import annotations

from pathlib import Path

import pytest
from btc.stdlib.platformer.engine import DOWN, JUMP, LEFT, RIGHT, SPEED, World
from btc.stdlib.platformer.episode import run_episode
from btc.stdlib.platformer.levels import Level
from btc.stdlib.platformer.vocabulary import (
    PlatformerContext,
    derived_conditions,
    observe,
    receptive_field,
    vocabulary,
)
from hypothesis import given, settings
from hypothesis import strategies as st

import btc
from btc.ast import Leaf
from btc.vocabulary import resolve

FLOOR = "XXXXXXXXXXXX"


def world_of(*rows: str, mode: int = 2) -> World:
    return World(list(rows), mode=mode, timer_ms=0)


def settle(world: World, ticks: int = 3, keys: int = 0) -> World:
    for _ in range(ticks):
        world.step(keys)
    return world


def tick_once(source: str, world: World) -> int:
    """The keys a tree presses on one tick."""
    tree = btc.compile(f"import platformer\ntree main: {source}\n")
    ctx = PlatformerContext(world)
    tree.tick(ctx)
    return ctx.keys


def test_import_platformer_resolves_to_this_vocabulary():
    assert resolve("platformer") is vocabulary
    from btc.stdlib import platformer

    assert platformer.vocabulary is vocabulary


def test_the_vocabulary_has_five_actions_the_papers_52_conditions_and_the_derived_ones():
    assert sorted(vocabulary.names("action")) == ["crouch", "jump", "left", "right", "shoot"]
    conditions = vocabulary.instances("condition")
    assert len(receptive_field(2)) == 52
    assert set(conditions) == set(receptive_field(2)) | set(derived_conditions())


@pytest.mark.parametrize(
    ("action", "key"),
    [("right", RIGHT), ("left", LEFT), ("crouch", DOWN), ("shoot", SPEED), ("jump", JUMP)],
)
def test_each_action_presses_its_key(action, key):
    world = world_of("------------", "--M------F--", FLOOR)
    assert tick_once(action, world) == key


def test_a_sequence_of_actions_presses_all_their_keys():
    world = world_of("------------", "--M------F--", FLOOR)
    assert tick_once("sequence(jump, right)", world) == JUMP | RIGHT


def test_a_fallback_of_actions_presses_only_the_first():
    world = world_of("------------", "--M------F--", FLOOR)
    assert tick_once("fallback(jump, right)", world) == JUMP


def test_actions_return_success():
    world = world_of("------------", "--M------F--", FLOOR)
    ctx = PlatformerContext(world)
    for entry in vocabulary.entries("action"):
        assert entry.function(ctx) is btc.SUCCESS


def test_an_enemy_one_tile_right_of_mario_is_enemy_1_0():
    world = world_of("------------", "--Mg-----F--", FLOOR)
    ctx = PlatformerContext(world)
    assert ctx.feet == (2, 1)
    assert ctx.enemy(1, 0)
    assert not ctx.enemy(-1, 0) and not ctx.enemy(1, 1) and not ctx.enemy(0, 0)


def test_an_enemy_two_tiles_right_and_one_up_is_enemy_2_1():
    world = world_of("------------", "----g-------", "--M------F--", FLOOR)
    ctx = PlatformerContext(world)
    assert world.enemy_cells() == {(4, 1)}
    assert ctx.feet == (2, 2) and ctx.enemy(2, 1)


def test_dy_grows_upward_for_obstacles():
    world = settle(world_of("------------", "---S--------", "--M------F--", FLOOR))
    ctx = PlatformerContext(world)
    assert ctx.obstacle(0, -1)  # the ground under Mario's feet
    assert ctx.obstacle(1, 1)  # the brick up and to the right
    assert not ctx.obstacle(1, 0) and not ctx.obstacle(0, 1)


def test_a_pipe_ahead_is_an_obstacle_at_mario_height():
    world = settle(world_of("------------", "----tt------", "--M-tt---F--", FLOOR))
    ctx = PlatformerContext(world)
    assert ctx.obstacle(2, 0) and ctx.obstacle(2, 1) and not ctx.obstacle(1, 0)


def test_conditions_follow_mario_after_he_moves():
    world = world_of("------------", "--M---g--F--", FLOOR)
    ctx = PlatformerContext(world)
    before = ctx.feet
    settle(world, 12, RIGHT)
    assert ctx.feet[0] > before[0]


def test_can_jump_is_true_on_the_ground_and_false_after_a_full_jump_is_held():
    world = settle(world_of("------------", "--M------F--", FLOOR))
    ctx = PlatformerContext(world)
    assert ctx.can_jump()
    world.step(JUMP)
    assert ctx.can_jump()  # still able to hold the jump higher
    settle(world, 8, JUMP)
    assert not ctx.can_jump()  # the jump's rising time is spent


def test_can_jump_is_false_while_jump_is_still_held_on_landing():
    world = settle(world_of("------------", "--M------F--", FLOOR))
    ctx = PlatformerContext(world)
    for _ in range(40):
        world.step(JUMP)
    assert world.mario.on_ground and not ctx.can_jump()
    world.step(0)
    assert ctx.can_jump()


def test_can_shoot_needs_fire_mode():
    assert PlatformerContext(settle(world_of("-------", "-M---F-", "XXXXXXX", mode=2))).can_shoot()
    assert not PlatformerContext(
        settle(world_of("-------", "-M---F-", "XXXXXXX", mode=1))
    ).can_shoot()


def test_can_shoot_is_false_while_speed_is_held_and_with_two_fireballs():
    world = settle(world_of("-" * 40, "-M" + "-" * 36 + "F-", "X" * 40))
    ctx = PlatformerContext(world)
    world.step(SPEED)  # first fireball
    assert not ctx.can_shoot()  # SPEED held on the last tick
    world.step(0)
    assert ctx.can_shoot()
    world.step(SPEED)  # second fireball
    world.step(0)
    assert sum(s.type == "FIREBALL" for s in world.others) == 2
    assert not ctx.can_shoot()


def test_the_receptive_field_order_reads_like_the_map():
    field = receptive_field(1)
    assert field[:3] == (Leaf("enemy", (-1, 1)), Leaf("enemy", (0, 1)), Leaf("enemy", (1, 1)))
    assert field[9] == Leaf("obstacle", (-1, 1))
    assert field[-2:] == (Leaf("can_jump", ()), Leaf("can_shoot", ()))
    assert len(receptive_field(3)) == 2 * 49 + 2


def _check_observe_matches_conditions(world: World, radius: int) -> None:
    ctx = PlatformerContext(world)
    mask = observe(ctx, radius)
    for i, leaf in enumerate(receptive_field(radius)):
        value = vocabulary[leaf.name].function(ctx, *leaf.args)
        assert bool(mask >> i & 1) == bool(value), (world.tick, leaf)
    # enemy(dx, dy) is world.enemy_cells() seen from the feet tile, in the field and beyond it
    fx, fy = ctx.feet
    cells = world.enemy_cells()
    for dx in range(-4, 5):
        for dy in range(-4, 5):
            assert ctx.enemy(dx, dy) == ((fx + dx, fy - dy) in cells), (world.tick, dx, dy)


@settings(max_examples=20, deadline=None)
@given(
    keys=st.lists(st.integers(0, 31), min_size=1, max_size=60),
    radius=st.integers(0, 3),
)
def test_observe_agrees_with_every_condition(keys, radius):
    world = world_of(
        "----------------------",
        "------G-------S?------",
        "---------------------F",
        "--M---g--k---tt-------",
        "XXXXXXXXXXXXXXXXX--XXX",
    )
    for k in keys:
        world.step(k)
        _check_observe_matches_conditions(world, radius)


def test_inline_and_called_conditions_give_the_same_episode():
    rows = (
        "------------------------------",
        "------------------------------",
        "----------------tt------------",
        "--M------g------tt-------k--F-",
        "XXXXXXXXXXXXXXXXXXXXXXXXXXXXXX",
    )
    level = Level("inline", rows)
    source = (Path(__file__).resolve().parents[2] / "examples" / "mario.bt").read_text()
    inlined = run_episode(btc.compile(source), level, trace=True)
    called = run_episode(btc.compile(source, inline=False), level, trace=True)
    assert inlined == called
    assert inlined.trace == called.trace


def test_observe_sees_a_tile_that_changed_since_the_last_tick():
    world = settle(world_of("------------", "----S-------", "--M------F--", FLOOR))
    ctx = PlatformerContext(world)
    brick = receptive_field(2).index(Leaf("obstacle", (2, 1)))
    assert observe(ctx) >> brick & 1
    world.level.set_block(4, 1, 0)  # the brick breaks
    world.step(0)
    assert not observe(ctx) >> brick & 1
    _check_observe_matches_conditions(world, 2)


def test_the_context_follows_a_world_restored_from_a_copy():
    import copy

    world = world_of(
        "----------------------",
        "------G-------S?------",
        "---------------------F",
        "--M---g--k---tt-------",
        "XXXXXXXXXXXXXXXXX--XXX",
    )
    settle(world, 5, RIGHT)
    snapshot = copy.deepcopy(world)
    ctx = PlatformerContext(world)
    for keys in (RIGHT | SPEED, LEFT):  # two branches from the same snapshot, same tick numbers
        ctx.world = world = copy.deepcopy(snapshot)
        for _ in range(12):
            world.step(keys)
            fresh = PlatformerContext(world)
            assert observe(ctx) == observe(fresh)
            assert [ctx.enemy(dx, 0) for dx in range(-4, 5)] == [
                fresh.enemy(dx, 0) for dx in range(-4, 5)
            ]
