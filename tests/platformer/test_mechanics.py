"""One test per game mechanic, on tiny levels written inline.

Expected numbers come from MECHANICS.md and the reference traces' README (measured on the real
framework), not from this engine.
"""

from __future__ import annotations

import pytest
from btc.stdlib.platformer.engine import DOWN, JUMP, LEFT, RIGHT, SPEED, World
from btc.stdlib.platformer.script import parse_script
from btc.stdlib.platformer.sprites import Shell
from btc.stdlib.platformer.tiles import Level

from btc.errors import BTError

GROUND_Y = 223.0  # feet of a Mario standing on ground whose top is row 14 (y = 224)


def level(*above: str, width: int = 40, rows: int = 16) -> list[str]:
    """A level of ``rows`` rows: the given rows sit just above two rows of ground."""
    body = ["-" * width] * (rows - 2 - len(above)) + [r.ljust(width, "-") for r in above]
    return body + ["X" * width] * 2


def play(world: World, script: str) -> list[dict]:
    states = []
    for keys in parse_script(script):
        world.step(keys)
        states.append(world.state())
        if world.status != "RUNNING":
            break
    return states


def events(states: list[dict]) -> list[tuple[int, str, int]]:
    return [(s["tick"], e["type"], e["param"]) for s in states for e in s["events"]]


# -- Mario's movement ------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("ticks", "height"),
    [(1, 26.1), (2, 39.4), (3, 47.4), (4, 53.9), (5, 58.6), (6, 62.6), (8, 66.5)],
)
def test_jump_height_grows_with_the_ticks_jump_is_held(ticks: int, height: float) -> None:
    # traces/README.md, "Measured numbers": flat_jump_heights_settled
    world = World(level("--M"), timer_ms=0)
    states = play(world, f"-*2,J*{ticks},-*30")
    apex = GROUND_Y - min(s["y"] for s in states)
    assert apex == pytest.approx(height, abs=0.05)
    assert states[-1]["y"] == GROUND_Y and states[-1]["on_ground"]


def test_holding_jump_from_the_spawn_never_jumps() -> None:
    world = World(level("--M"), timer_ms=0)
    states = play(world, "J*20")
    assert all(s["y"] == GROUND_Y for s in states)
    assert not any(t == "JUMP" for _, t, _ in events(states))


def test_a_new_jump_needs_the_key_released_on_the_ground() -> None:
    world = World(level("--M"), timer_ms=0)
    states = play(world, "-*2,J*40")
    assert [t for _, t, _ in events(states)] == ["JUMP", "LAND"]


def test_walking_top_speed_is_5_45_px_per_tick() -> None:
    world = World(level("--M", width=100), timer_ms=0)
    states = play(world, "R*80")
    assert states[-1]["xa"] == pytest.approx(4.85, abs=0.01)
    assert states[-1]["x"] - states[-2]["x"] == pytest.approx(5.45, abs=0.01)


def test_running_top_speed_is_10_9_px_per_tick() -> None:
    world = World(level("--M", width=200), timer_ms=0)
    states = play(world, "RS*80")
    assert states[-1]["xa"] == pytest.approx(9.70, abs=0.02)
    assert states[-1]["x"] - states[-2]["x"] == pytest.approx(10.90, abs=0.02)


def test_releasing_at_walking_speed_stops_in_21_ticks() -> None:
    # traces/README.md: "Stopping from walking takes 21 ticks and 39.8 px".
    world = World(level("--M", width=100), timer_ms=0)
    play(world, "R*60")
    x0 = world.mario.x
    states = play(world, "-*40")
    stopped = next(i for i, s in enumerate(states, 1) if s["xa"] == 0)
    assert stopped == 21
    assert states[-1]["x"] - x0 == pytest.approx(39.8, abs=0.1)


def test_mario_cannot_leave_the_left_edge() -> None:
    world = World(level("M"), timer_ms=0)
    states = play(world, "L*20")
    assert min(s["x"] for s in states) == 0.0


def test_ducking_needs_a_large_mario_on_the_ground() -> None:
    small = World(level("--M"), timer_ms=0)
    play(small, "-*3,D*3")
    assert not small.mario.ducking and small.mario.height == 12
    large = World(level("--M"), mode=1, timer_ms=0)
    play(large, "-*3,D*3")
    assert large.mario.ducking and large.mario.height == 12


def test_ducking_ignores_left_and_right() -> None:
    world = World(level("--M"), mode=1, timer_ms=0)
    play(world, "-*3,D*2")
    x = world.mario.x
    play(world, "DR*10")
    assert world.mario.x == x


def test_walls_stop_mario() -> None:
    world = World(level("--M----#", "-------#"), timer_ms=0)
    play(world, "R*40")
    assert world.mario.x == 7 * 16 - 4 - 1  # snapped 1 px short of the wall
    assert world.mario.xa == 0


# -- enemies -----------------------------------------------------------------------------------


def test_stomping_a_goomba_kills_it_and_bounces_mario() -> None:
    # The goomba is boxed in a 1-wide pit so that Mario falls right onto it.
    world = World(level("--M", "-#g#"), timer_ms=0)
    states = play(world, "-*30")
    stomp = next(s for s in states if s["events"])
    assert stomp["events"] == [{"type": "STOMP_KILL", "param": 2}]
    assert stomp["ya"] == pytest.approx(-15.2)
    assert stomp["jump_time"] == 8 and stomp["invulnerable"] == 1
    assert stomp["y"] == GROUND_Y - 6  # feet moved to the goomba's middle
    assert world.kills == 1 and world.kills_by["stomp"] == 1
    assert world.enemies == [] and world.hurts == 0


def test_walking_into_a_goomba_kills_a_small_mario() -> None:
    world = World(level("--M-----g"), timer_ms=0)
    states = play(world, "R*60")
    assert world.status == "LOSE"
    assert [t for _, t, _ in events(states)] == ["HURT", "LOSE"]
    assert world.hurts == 1 and world.hits == 1


def test_a_hit_shrinks_a_large_mario_and_freezes_the_world() -> None:
    world = World(level("--M-----g"), mode=1, timer_ms=0)
    states = play(world, "R*60")
    hit = next(i for i, s in enumerate(states) if s["events"])
    assert states[hit]["mode"] == 0 and states[hit]["pause_timer"] == 9
    assert states[hit]["invulnerable"] == 32
    frozen = states[hit + 1 : hit + 10]
    assert [s["pause_timer"] for s in frozen] == list(range(8, -1, -1))
    assert {s["world_tick"] for s in frozen} == {states[hit]["world_tick"]}
    assert {s["x"] for s in frozen} == {states[hit]["x"]}
    assert world.status == "RUNNING" and world.hits == 1
    # The HURT event is reported again on every pause tick (traces README, note 4).
    assert world.hurts > 1


def test_a_fire_mario_loses_fire_first() -> None:
    world = World(level("--M-----g"), mode=2, timer_ms=0)
    play(world, "R*40")
    assert world.mario.mode == 1


def test_spiky_cannot_be_stomped() -> None:
    world = World(level("--M", "-#y#"), timer_ms=0)
    states = play(world, "-*30")
    assert world.status == "LOSE"
    assert ("HURT", 8) in [(t, p) for _, t, p in events(states)]


def test_stomping_a_koopa_leaves_a_still_shell() -> None:
    world = World(level("--M", "-#k#"), timer_ms=0)
    states = play(world, "-*3")
    stomp = next(s for s in states if s["events"])
    assert stomp["events"] == [{"type": "STOMP_KILL", "param": 6}]
    assert [o["type"] for o in stomp["others"]] == ["SHELL"]
    assert stomp["others"][0]["facing"] == 0


def test_walking_into_a_still_shell_kicks_it() -> None:
    world = World(level("--M", width=60), timer_ms=0)
    world.add_sprite(Shell(90.0, GROUND_Y, 1, -1))
    states = play(world, "R*40")
    kicks = [(t, p) for _, t, p in events(states) if t == "KICK"]
    assert kicks == [("KICK", 14)]
    shell = world.others[0]
    assert shell.facing == 1 and shell.xa == pytest.approx(11 * 0.89)
    assert world.status == "RUNNING"


def test_a_kicked_shell_kills_the_enemies_it_meets() -> None:
    world = World(level("--M-------g", width=60), timer_ms=0)
    world.add_sprite(Shell(60.0, GROUND_Y, 1, -1))
    states = play(world, "R*3,-*40")
    assert ("SHELL_KILL", 2) in [(t, p) for _, t, p in events(states)]
    assert world.kills_by["shell"] == 1
    assert all(e.type != "GOOMBA" for e in world.enemies)


def test_a_red_koopa_turns_at_ledges_and_a_green_one_walks_off() -> None:
    island = ("-------####", "--M--------")
    for kind, stays in (("r", True), ("k", False)):
        rows = level(f"--------{kind}", *island)
        world = World(rows, timer_ms=0)
        ys = set()
        for _ in range(150):
            world.step(0)
            ys.update(e.y for e in world.enemies)
        assert (ys == {16 * 12 - 1.0}) is stays, kind  # the island's top is row 12


def test_winged_goombas_hop() -> None:
    world = World(level("--M------G"), timer_ms=0)
    ys = []
    for _ in range(60):
        world.step(0)
        ys.extend(e.y for e in world.enemies)
    assert min(ys) < GROUND_Y - 40  # a hop of about 58 px (MECHANICS.md section 4)
    assert world.enemies[0].winged


def test_enemies_spawn_in_view_facing_mario() -> None:
    world = World(level("--M-------g", width=80), timer_ms=0)
    goomba = world.enemies[0]
    # Spawned at tick 0 and updated once on its spawn tick (traces README, note 6).
    assert goomba.facing == -1 and goomba.x == pytest.approx(10 * 16 + 8 - 1.75)


def test_enemies_out_of_view_are_not_spawned() -> None:
    world = World(level("--M" + "-" * 30 + "g", width=80), timer_ms=0)
    assert world.enemies == []


def test_a_killed_enemy_respawns_when_its_cell_leaves_the_view_and_comes_back() -> None:
    world = World(level("--M", "-#g#", width=80), timer_ms=0)
    play(world, "-*3,RS*50")
    assert world.kills == 1 and world.enemies == []
    play(world, "LS*80")
    assert [e.type for e in world.enemies] == ["GOOMBA"]


def test_enemy_cells_are_the_tiles_under_live_enemy_boxes() -> None:
    world = World(level("--M-------g"), timer_ms=0)
    goomba = world.enemies[0]
    tx = int(goomba.x // 16)
    assert (tx, 13) in world.enemy_cells()
    assert all(ty == 13 for _, ty in world.enemy_cells())


def test_piranha_rises_20_px_from_its_pipe() -> None:
    world = World(level("-------Tt", "--M----tt"), timer_ms=0)
    flower = world.enemies[0]
    assert flower.type == "ENEMY_FLOWER"
    start = flower.y + 1  # updated once when spawned
    lowest = start
    for _ in range(40):
        world.step(0)
        lowest = min(lowest, flower.y)
    assert start - lowest == pytest.approx(20, abs=1)


def test_cannons_fire_bullet_bills_toward_mario_every_100_ticks() -> None:
    world = World(level("--M---------B", "------------b"), timer_ms=0)
    seen = []
    for _ in range(220):
        world.step(0)
        seen.extend((world.world_tick, e.facing) for e in world.enemies if e.type == "BULLET_BILL")
    first_ticks = sorted({t for t, _ in seen if t % 100 == 0})
    assert first_ticks == [100, 200]
    assert {f for _, f in seen} == {-1}


# -- fire --------------------------------------------------------------------------------------


def test_at_most_two_fireballs_at_once() -> None:
    world = World(level("--M", width=60), mode=2, timer_ms=0)
    counts = []
    for keys in parse_script(",".join(["S,-"] * 15)):
        world.step(keys)
        counts.append(sum(1 for o in world.others if o.type == "FIREBALL"))
    assert max(counts) == 2


def test_holding_speed_shoots_once() -> None:
    world = World(level("--M", width=60), mode=2, timer_ms=0)
    play(world, "-*2,S*6")
    assert sum(1 for o in world.others if o.type == "FIREBALL") == 1


def test_only_a_fire_mario_shoots() -> None:
    world = World(level("--M", width=60), mode=1, timer_ms=0)
    play(world, "-*2,S,-,S")
    assert world.others == []


def test_a_fireball_kills_a_goomba() -> None:
    # The goomba is met where the fireball bounces low (it bounces every ~13 ticks).
    world = World(level("--M---------g", width=60), mode=2, timer_ms=0)
    states = play(world, "-*2,S,-*20")
    assert ("FIRE_KILL", 2) in [(t, p) for _, t, p in events(states)]
    assert world.kills_by["fire"] == 1


# -- tiles -------------------------------------------------------------------------------------


def test_a_large_mario_breaks_bricks_and_a_small_one_only_bumps_them() -> None:
    rows = level("--S", "", "", "--M")
    small = World(rows, timer_ms=0)
    play(small, "-*2,J*8,-*30")
    assert small.level.get_block(2, 10) == 6
    large = World(rows, mode=1, timer_ms=0)
    states = play(large, "-*2,J*8,-*30")
    assert large.level.get_block(2, 10) == 0
    assert ("BUMP", 22) in [(t, p) for _, t, p in events(states)]


def test_a_question_block_gives_a_mushroom_that_makes_mario_large() -> None:
    world = World(level("--?", "", "", "--M"), timer_ms=0)
    states = play(world, "-*2,J*8,-*5,R*60")
    assert world.level.get_block(2, 10) == 14  # used
    collects = [(t, p) for _, t, p in events(states) if t == "COLLECT"]
    assert collects == [("COLLECT", 12)] * 10  # counted again on the 9 pause ticks
    assert world.mario.mode == 1


def test_a_question_block_gives_a_large_mario_a_fire_flower() -> None:
    world = World(level("--?", "", "--M"), mode=1, timer_ms=0)
    play(world, "-*2,J*8,-*20")
    assert [o.type for o in world.others] == ["FIRE_FLOWER"]
    play(world, "R*3,-*20,J*8,-*20")
    assert world.mario.mode == 2


def test_a_coin_block_gives_a_coin() -> None:
    world = World(level("--Q", "", "", "--M"), timer_ms=0)
    play(world, "-*2,J*8,-*20")
    assert world.coins == 1 and world.level.get_block(2, 10) == 14


def test_coins_are_collected_on_touch() -> None:
    world = World(level("--M---o"), timer_ms=0)
    play(world, "R*20")
    assert world.coins == 1 and world.level.get_block(6, 13) == 0


def test_jump_through_platforms_carry_mario_but_let_him_pass_from_below() -> None:
    world = World(level("--%%%", "", "", "--M"), timer_ms=0)
    play(world, "-*2,J*8,-*30")
    assert world.mario.y == 16 * 10 - 1  # landed on top of the platform row
    assert world.tile_blocks(2, 10) and not world.tile_blocks(2, 9)


def test_tile_blocks_treats_the_map_sides_as_walls() -> None:
    world = World(level("--M"), timer_ms=0)
    assert world.tile_blocks(-1, 5) and world.tile_blocks(world.width, 5)
    assert not world.tile_blocks(3, world.height) and not world.tile_blocks(3, -1)
    assert world.tile_blocks(3, 14) and not world.tile_blocks(3, 13)


def test_pipes_are_auto_tiled() -> None:
    lvl = Level(["-tt-t-F", "-tt-t-X"])
    assert [lvl.get_block(x, 0) for x in range(6)] == [0, 18, 19, 0, 52, 0]
    assert [lvl.get_block(x, 1) for x in range(6)] == [0, 20, 21, 0, 53, 0]


def test_platforms_and_cannons_are_auto_tiled() -> None:
    lvl = Level(["%%%-*-", "-%--*-", "----*-"])
    assert [lvl.get_block(x, 0) for x in range(4)] == [44, 46, 45, 0]
    assert lvl.get_block(1, 1) == 43
    assert [lvl.get_block(4, y) for y in range(3)] == [3, 4, 5]


def test_the_exit_column_becomes_a_flag_pole() -> None:
    lvl = Level(level("--M---F"))
    assert lvl.exit_tile == (6, 13)
    assert lvl.get_block(6, 13) == 40 and lvl.get_block(6, 2) == 39


def test_an_empty_level_is_an_error() -> None:
    with pytest.raises(BTError):
        World(["", "   "])


def test_a_row_longer_than_the_first_is_an_error() -> None:
    with pytest.raises(BTError, match="row 2"):
        World(["M---", "XXXXX"])


# -- the game ----------------------------------------------------------------------------------


def test_falling_into_a_gap_loses() -> None:
    rows = level("--M", width=30)
    rows[-1] = rows[-2] = "XXXXXX---" + "X" * 21
    world = World(rows, timer_ms=0)
    states = play(world, "R*80")
    assert world.status == "LOSE"
    assert states[-1]["events"] == [{"type": "LOSE", "param": 0}]
    assert states[-2]["y"] > 16 * 16 + 32  # the LOSE tick shows the previous position
    assert states[-1]["y"] == states[-2]["y"]


def test_reaching_the_exit_column_wins() -> None:
    world = World(level("--M-----F"), timer_ms=0)
    states = play(world, "R*60")
    assert world.status == "WIN"
    assert states[-1]["x"] == 8 * 16 and states[-1]["completion"] == 1.0
    assert ("WIN", 0) in [(t, p) for _, t, p in events(states)]


def test_the_clock_runs_out() -> None:
    world = World(level("--M"), timer_ms=300)  # 30 ms per tick, tick 0 included
    assert world.time_left_ms == 270
    play(world, "-*8")
    assert world.status == "RUNNING" and world.time_left_ms == 30
    world.step(0)
    assert world.status == "TIME_OUT" and world.time_left_ms == 0


def test_no_time_limit_when_the_timer_is_zero() -> None:
    world = World(level("--M"), timer_ms=0)
    play(world, "-*1000")
    assert world.status == "RUNNING"


def test_steps_after_the_end_change_nothing() -> None:
    world = World(level("--M-----g"), timer_ms=0)
    play(world, "R*60")
    before = world.state()
    world.step(RIGHT)
    assert world.state() == before


def test_the_same_run_twice_gives_identical_states() -> None:
    rows = level("--M---g---?---k---S--G----r--", "-----------------###---------", width=60)
    script = "R*10,RJ*8,RS*30,LS*5,RSJ*10,R*40,DS*3,-*10"

    def run() -> list[dict]:
        world = World(rows, mode=2)
        return [world.state()] + play(world, script)

    assert run() == run()


def test_key_bits_are_distinct() -> None:
    assert sorted({LEFT, RIGHT, DOWN, SPEED, JUMP}) == [1, 2, 4, 8, 16]
