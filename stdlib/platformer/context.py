"""What a platformer tree ticks with, and the learner's per-tick condition trace.

:class:`PlatformerContext` and :func:`observe` are documented with the vocabulary
(``vocabulary.py`` re-exports them); they live in this module because setup.py compiles it with
the engine (mypyc), so the conditions a tree asks every tick and the 52-bit trace cost a native
call instead of interpreted Python.  The ``.py`` source is the pure-Python fallback and gives
the same answers (tests/platformer/test_vocabulary.py checks every condition against
:func:`observe`; tests/platformer/test_compiled.py compares the builds).

Cell (0, 0) is Mario's feet tile, the tile containing (mario.x, mario.y - 1); dx grows to the
right and dy **upward**.  Bit ``(r - dy) * (2r + 1) + dx + r`` of a field of radius r is the
cell (dx, dy): rows from the top, each row from the left.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Final

from btc.stdlib.platformer.engine import GAME_LOSE, GAME_RUNNING, GAME_WIN, World
from btc.stdlib.platformer.tiles import BLOCK_ALL, BLOCK_LOWER, FEATURES
from mypy_extensions import mypyc_attr

from btc.status import SUCCESS, Status

__all__ = [
    "PlatformerContext",
    "observe",
    "perceive",
    "DEFAULT_RADIUS",
    "DERIVED",
    "Scorer",
    "play_episode",
]

DEFAULT_RADIUS: Final = 2

# 1 for the tile ids World.tile_blocks calls obstacles (solid or jump-through).
_OBSTACLE: Final = bytes(1 if f & (BLOCK_ALL | BLOCK_LOWER) else 0 for f in FEATURES)

#: Obstacle bits of a window of the map, by (radius, feet row, the window's columns' tiles).
_WINDOWS: dict[tuple[int, int, bytes], int] = {}
_WINDOWS_MAX: Final = 200_000  # entries (a few per tile of the levels played); cleared when full

# -- the derived conditions (docs/platformer.md, "Derived conditions") -------------------------
# Bit j of PlatformerContext.derived() is DERIVED[j].  The tile part (gaps, drops, walls, the
# block above, the landing) depends only on the feet row and the map's columns fx .. fx+5; the
# enemy part on the enemies' boxes in the cells dx -2..4, dy -3..4.

#: The largest k of gap_ahead(k) in the derived perception (the landing of a walking jump).
GAP_MAX: Final = 5
#: Columns 4 and 5 ahead: where a full jump started walking lands (4.2-5.4 tiles ahead).
LANDING: Final = (4, 5)
_ON_GROUND: Final = 0
_FALLING: Final = 1
_GAP: Final = 2  # gap_ahead(0..5): bits 2..7
_DROP: Final = 8  # drop_ahead(1..3): bits 8..10
_WALL: Final = 11  # wall_ahead(k, h), k 1..3, h 1..4: bit 11 + 4 (k - 1) + h - 1
_BLOCK_ABOVE: Final = 23
_LANDING_SAFE: Final = 24
_ENEMY_AHEAD: Final = 25  # enemy_ahead(1..4): bits 25..28
_ENEMY_BEHIND: Final = 29
_ENEMY_ABOVE: Final = 30
_ENEMY_BELOW: Final = 31


def _derived_table() -> tuple[tuple[str, tuple[int, ...]], ...]:
    out: list[tuple[str, tuple[int, ...]]] = [("on_ground", ()), ("falling", ())]
    out += [("gap_ahead", (k,)) for k in range(GAP_MAX + 1)]
    out += [("drop_ahead", (k,)) for k in range(1, 4)]
    out += [("wall_ahead", (k, h)) for k in range(1, 4) for h in range(1, 5)]
    out += [("block_above", ()), ("landing_safe", ())]
    out += [("enemy_ahead", (k,)) for k in range(1, 5)]
    out += [("enemy_behind", ()), ("enemy_above", ()), ("enemy_below", ())]
    return tuple(out)


#: The derived conditions as (name, args), in the order of PlatformerContext.derived()'s bits.
DERIVED: Final = _derived_table()

#: The radius of the enemy field derived() reads its enemy conditions from, and their cells
#: (dx, dy) per condition: enemy_ahead(k) dx 1..k, dy 0..1 (Mario's rows); enemy_behind dx
#: -2..-1, dy 0..1; enemy_above dx -1..2, dy 2..4; enemy_below dx -1..2, dy -3..-1.
_ENEMY_RADIUS: Final = 4


def _enemy_region(dx0: int, dx1: int, dy0: int, dy1: int) -> int:
    """The bits of the cells dx0..dx1 x dy0..dy1 in an enemy_field of radius _ENEMY_RADIUS."""
    r = _ENEMY_RADIUS
    side = 2 * r + 1
    bits = 0
    for dy in range(dy0, dy1 + 1):
        for dx in range(dx0, dx1 + 1):
            bits |= 1 << ((r - dy) * side + dx + r)
    return bits


_AHEAD_CELLS: Final = tuple(_enemy_region(1, k, 0, 1) for k in range(1, 5))
_BEHIND_CELLS: Final = _enemy_region(-2, -1, 0, 1)
_ABOVE_CELLS: Final = _enemy_region(-1, 2, 2, 4)
_BELOW_CELLS: Final = _enemy_region(-1, 2, -3, -1)

#: Tile bits of derived(), by (feet row, the tiles of the columns fx .. fx+5).
_DERIVED_WINDOWS: dict[tuple[int, bytes], int] = {}


@mypyc_attr(allow_interpreted_subclasses=True)  # Python subclasses of the compiled class
class PlatformerContext:
    """What a platformer tree ticks with: the world and the keys its actions press.

    ``keys`` is an int bitmask (LEFT 1, RIGHT 2, DOWN 4, SPEED 8, JUMP 16) that the actions OR
    into; the episode loop clears it before each tick and passes it to ``world.step``.  Mario's
    feet tile and the enemies of the radius-2 field are read once per world tick (keyed on
    ``world.serial``, so ``world`` may be switched or restored), however many conditions ask.
    """

    __slots__ = ("world", "keys", "_serial", "_fx", "_fy", "_field", "_enemies", "_derived")

    world: World
    keys: int

    def __init__(self, world: World | None = None) -> None:
        if world is not None:
            self.world = world
        self.keys = 0
        self._serial = -1  # world.serial of the cached feet tile and field
        self._fx = 0
        self._fy = 0
        self._field = 0  # enemy bits of the radius-2 field
        self._enemies: frozenset[tuple[int, int]] | None = None  # world.enemy_cells(), lazily
        self._derived = -1  # the bits of derived(), -1 until asked for on this tick

    def _refresh(self) -> None:
        world = self.world
        mario = world.mario
        fx = int(mario.x // 16)
        fy = int((mario.y - 1) // 16)
        self._fx = fx
        self._fy = fy
        self._field = enemy_field(world, fx, fy, DEFAULT_RADIUS)
        self._enemies = None
        self._derived = -1
        self._serial = world.serial

    @property
    def feet(self) -> tuple[int, int]:
        """Mario's feet tile (tx, ty) in level tiles (ty grows downward, as in the map)."""
        world = self.world
        if self._serial != world.serial:
            self._refresh()
        return self._fx, self._fy

    def enemy(self, dx: int, dy: int) -> bool:
        world = self.world
        if self._serial != world.serial:
            self._refresh()
        if -2 <= dx <= 2 and -2 <= dy <= 2:
            return (self._field >> ((2 - dy) * 5 + dx + 2)) & 1 == 1
        cells = self._enemies
        if cells is None:
            cells = self._enemies = world.enemy_cells()
        return (self._fx + dx, self._fy - dy) in cells

    def obstacle(self, dx: int, dy: int) -> bool:
        world = self.world
        if self._serial != world.serial:
            self._refresh()
        return world.tile_blocks(self._fx + dx, self._fy - dy)

    def can_jump(self) -> bool:
        mario = self.world.mario
        return mario.may_jump or mario.jump_time > 0

    def can_shoot(self) -> bool:
        world = self.world
        mario = world.mario
        # Mario.java: a fireball needs isFire, canShoot (SPEED released last tick) and fewer
        # than 2 fireballs on screen.
        return mario.is_fire and mario.can_shoot and world.fireballs_on_screen < 2

    def press(self, key: int) -> Status:
        self.keys |= key
        return SUCCESS

    # -- the derived conditions (any argument; derived() has the perception's bits) -----------

    def _cells(self) -> frozenset[tuple[int, int]]:
        world = self.world
        if self._serial != world.serial:
            self._refresh()
        cells = self._enemies
        if cells is None:
            cells = self._enemies = world.enemy_cells()
        return cells

    def derived(self) -> int:
        """The values of :data:`DERIVED` now, as one int (bit j = ``DERIVED[j]``), computed
        once per world tick: the tile part looked up by the columns ahead, the enemy part from
        the enemy field of radius 4."""
        world = self.world
        if self._serial != world.serial:
            self._refresh()
        bits = self._derived
        if bits < 0:
            bits = derived_bits(world, self._fx, self._fy)
            self._derived = bits
        return bits

    def on_ground(self) -> bool:
        return self.world.mario.on_ground

    def falling(self) -> bool:
        mario = self.world.mario
        return not mario.on_ground and mario.ya > 0

    def gap_ahead(self, k: int) -> bool:
        fx, fy = self.feet
        return column_gap(self.world, fx + k, fy)

    def drop_ahead(self, k: int) -> bool:
        fx, fy = self.feet
        return column_drop(self.world, fx + k, fy)

    def wall_ahead(self, k: int, h: int) -> bool:
        fx, fy = self.feet
        world = self.world
        for i in range(h):
            if not world.tile_blocks(fx + k, fy - i):
                return False
        return True

    def block_above(self) -> bool:
        fx, fy = self.feet
        world = self.world
        return any(world.tile_blocks(fx, fy - i) for i in range(2, 5))

    def landing_safe(self) -> bool:
        fx, fy = self.feet
        world = self.world
        return not any(column_gap(world, fx + k, fy) for k in LANDING)

    def _enemy_in(self, dx0: int, dx1: int, dy0: int, dy1: int) -> bool:
        fx, fy = self.feet
        cells = self._cells()
        for dy in range(dy0, dy1 + 1):
            for dx in range(dx0, dx1 + 1):
                if (fx + dx, fy - dy) in cells:
                    return True
        return False

    def enemy_ahead(self, k: int) -> bool:
        return self._enemy_in(1, k, 0, 1)

    def enemy_behind(self) -> bool:
        return self._enemy_in(-2, -1, 0, 1)

    def enemy_above(self) -> bool:
        return self._enemy_in(-1, 2, 2, 4)

    def enemy_below(self) -> bool:
        return self._enemy_in(-1, 2, -3, -1)


def column_gap(world: World, tx: int, fy: int) -> bool:
    """No tile of column ``tx`` blocks at Mario's feet row ``fy`` or below it, down to the
    bottom of the map: walking into that column falls out of the level.  Left and right of the
    map are walls (``World.tile_blocks``), so never gaps."""
    level = world.level
    height = level.tile_height
    if tx < 0 or tx >= level.tile_width:
        return False
    tiles = level.tiles
    base = tx * height
    for ty in range(fy if fy > 0 else 0, height):
        if _OBSTACLE[tiles[base + ty]]:
            return False
    return True


def column_drop(world: World, tx: int, fy: int) -> bool:
    """Column ``tx`` has ground lower than Mario's: its tiles at the feet row and the row under
    it are open, and one further down blocks (not a gap)."""
    return (
        not world.tile_blocks(tx, fy)
        and not world.tile_blocks(tx, fy + 1)
        and not column_gap(world, tx, fy)
    )


def derived_bits(world: World, fx: int, fy: int) -> int:
    """:meth:`PlatformerContext.derived` for Mario's feet tile (fx, fy)."""
    level = world.level
    tiles = level.tiles
    height = level.tile_height
    width = level.tile_width
    if fx >= 0 and fx + GAP_MAX < width:
        key = (fy, bytes(tiles[fx * height : (fx + GAP_MAX + 1) * height]))
        tile_part = _DERIVED_WINDOWS.get(key)
        if tile_part is None:
            if len(_DERIVED_WINDOWS) >= _WINDOWS_MAX:
                _DERIVED_WINDOWS.clear()
            tile_part = _derived_tiles(world, fx, fy)
            _DERIVED_WINDOWS[key] = tile_part
    else:
        tile_part = _derived_tiles(world, fx, fy)
    bits = tile_part
    mario = world.mario
    if mario.on_ground:
        bits |= 1 << _ON_GROUND
    elif mario.ya > 0:
        bits |= 1 << _FALLING
    field = enemy_field(world, fx, fy, _ENEMY_RADIUS)
    if field:
        for k in range(4):
            if field & _AHEAD_CELLS[k]:
                bits |= 1 << (_ENEMY_AHEAD + k)
        if field & _BEHIND_CELLS:
            bits |= 1 << _ENEMY_BEHIND
        if field & _ABOVE_CELLS:
            bits |= 1 << _ENEMY_ABOVE
        if field & _BELOW_CELLS:
            bits |= 1 << _ENEMY_BELOW
    return bits


def _derived_tiles(world: World, fx: int, fy: int) -> int:
    """The tile bits of derived(): gaps, drops, walls, the block above and the landing."""
    bits = 0
    gaps = 0
    for k in range(GAP_MAX + 1):
        if column_gap(world, fx + k, fy):
            gaps |= 1 << k
            bits |= 1 << (_GAP + k)
    for k in range(1, 4):
        if not gaps >> k & 1 and column_drop(world, fx + k, fy):
            bits |= 1 << (_DROP + k - 1)
        for h in range(1, 5):
            if not world.tile_blocks(fx + k, fy - h + 1):
                break
            bits |= 1 << (_WALL + 4 * (k - 1) + h - 1)
    for i in range(2, 5):
        if world.tile_blocks(fx, fy - i):
            bits |= 1 << _BLOCK_ABOVE
            break
    safe = True
    for k in LANDING:
        if gaps >> k & 1:
            safe = False
    if safe:
        bits |= 1 << _LANDING_SAFE
    return bits


def enemy_field(world: World, fx: int, fy: int, radius: int) -> int:
    """The enemy bits of the field of ``radius`` around the feet tile (fx, fy): a cell is set
    when it is in ``world.enemy_cells()`` (the half-open box [x - w, x + w) x [y - h, y) of a
    live enemy, piranha, bullet bill or shell overlaps it), computed from the sprites."""
    side = 2 * radius + 1
    x0 = fx - radius
    y0 = fy - radius
    x1 = x0 + side - 1
    y1 = y0 + side - 1
    bits = 0
    mario = world.mario
    for s in world.sprites:
        if not s.alive or s is mario or not (s.is_enemy or s.type_value == 14):
            continue
        # floor(a / 16) == a // 16 and ceil(b / 16) == -(-b // 16) exactly (16 is a power of 2)
        tx0 = int((s.x - s.width) // 16)
        tx1 = -int(-(s.x + s.width) // 16) - 1
        ty0 = int((s.y - s.height) // 16)
        ty1 = -int(-s.y // 16) - 1
        if tx1 < x0 or tx0 > x1 or ty1 < y0 or ty0 > y1:
            continue
        if tx0 < x0:
            tx0 = x0
        if tx1 > x1:
            tx1 = x1
        if ty0 < y0:
            ty0 = y0
        if ty1 > y1:
            ty1 = y1
        for ty in range(ty0, ty1 + 1):
            row = (ty - y0) * side - x0
            for tx in range(tx0, tx1 + 1):
                bits |= 1 << (row + tx)
    return bits


def _obstacle_bits(tiles: bytearray, height: int, width: int, x0: int, fy: int, radius: int) -> int:
    """The obstacle cells of the field whose left column is x0, in place (shifted past the
    enemy bits), by ``World.tile_blocks``'s rule: outside the map, left and right are walls,
    above and below are open."""
    side = 2 * radius + 1
    bit = 1 << (side * side)
    bits = 0
    for ty in range(fy - radius, fy + radius + 1):  # rows from the top of the field
        if 0 <= ty < height:
            for tx in range(x0, x0 + side):
                if tx < 0 or tx >= width or _OBSTACLE[tiles[tx * height + ty]]:
                    bits |= bit
                bit <<= 1
        else:
            bit <<= side
    return bits


def observe(ctx: PlatformerContext, radius: int = DEFAULT_RADIUS) -> int:
    """The values of ``receptive_field(radius)`` now, as one int (bit i = condition i).

    This is the learner's per-tick trace, so it is written for speed: enemy bits come from the
    (few) enemies near Mario rather than from testing every cell, and obstacle bits are looked
    up by the tiles of the columns around Mario (they only change when a block breaks or is
    used), and computed from the tile map on a miss.  A test checks it against every condition.
    """
    fx, fy = ctx.feet
    side = 2 * radius + 1
    area = side * side
    world = ctx.world
    bits = ctx._field if radius == DEFAULT_RADIUS else enemy_field(world, fx, fy, radius)
    level = world.level
    tiles = level.tiles
    height = level.tile_height
    width = level.tile_width
    x0 = fx - radius
    if x0 >= 0 and x0 + side <= width:
        key = (radius, fy, bytes(tiles[x0 * height : (x0 + side) * height]))
        obstacles = _WINDOWS.get(key)
        if obstacles is None:
            if len(_WINDOWS) >= _WINDOWS_MAX:
                _WINDOWS.clear()
            obstacles = _obstacle_bits(tiles, height, width, x0, fy, radius)
            _WINDOWS[key] = obstacles
        bits |= obstacles
    else:
        bits |= _obstacle_bits(tiles, height, width, x0, fy, radius)
    bit = 1 << (2 * area)
    if ctx.can_jump():
        bits |= bit
    if ctx.can_shoot():
        bits |= bit << 1
    return bits


def perceive(ctx: PlatformerContext, radius: int, derived: bool) -> int:
    """The values of a perception's conditions now (``perception_conditions(radius,
    derived)``, bit i = condition i): the receptive field of ``radius`` (with ``can_jump`` and
    ``can_shoot``; radius -1: those two alone), then, with ``derived``, :data:`DERIVED`."""
    if radius >= 0:
        bits = observe(ctx, radius)
        side = 2 * radius + 1
        offset = 2 * side * side + 2
    else:
        bits = 0
        if ctx.can_jump():
            bits |= 1
        if ctx.can_shoot():
            bits |= 2
        offset = 2
    if derived:
        bits |= ctx.derived() << offset
    return bits


class Scorer:
    """The fitness gamma of one level, with its constants bound: episode.py's formula (its
    module docstring), scored on every tick of a traced episode."""

    __slots__ = ("inverse", "hurt", "death", "kill", "scale")

    def __init__(
        self,
        inverse: float = 0.0,
        hurt: float = 0.0,
        death: float = 0.0,
        kill: float = 0.0,
        scale: float = 1.0,
    ) -> None:
        self.inverse = inverse  # 1 / the level's length in px (0 for an empty one)
        self.hurt = hurt
        self.death = death
        self.kill = kill
        self.scale = scale  # 1 - epsilon

    def score(self, distance: float, hurts: int, kills: int, won: bool, dead: bool) -> float:
        if won:
            return 1.0
        progress = distance * self.inverse
        progress = 0.0 if progress < 0.0 else 1.0 if progress > 1.0 else progress
        # The penalties scale the progress (episode.py's docstring: never flat where Mario
        # makes progress).
        if hurts:
            progress *= (1.0 - self.hurt) ** hurts
        if dead:
            progress *= 1.0 - self.death
        raw = progress + self.kill * kills
        return (0.0 if raw < 0.0 else 1.0 if raw > 1.0 else raw) * self.scale


def play_episode(
    world: World,
    ctx: PlatformerContext,
    tick: Callable[[PlatformerContext], Any],
    limit: int,
    stall_ticks: int | None,
    on_tick: Callable[[World, PlatformerContext], Any] | None,
    scorer: Scorer,
    radius: int,
    trace: list[Any] | None,
    best_x: float,
    best_tick: int,
    checkpoint: Callable[[World, float, int], Any] | None = None,
    every: int = 25,
    derived: bool = False,
) -> tuple[float, bool]:
    """The loop of ``episode.run_episode``: ``keys = 0; tree.tick(ctx); world.step(keys)``
    until the game ends, ``limit`` ticks (-1: none) or ``stall_ticks`` without progress (None:
    never).  With ``trace`` = [masks, keys, xs, ys, gammas] it records every tick there.
    ``best_x``/``best_tick`` are the episode's so far (Mario's start and 0 from tick 0; a
    checkpoint's when resumed); ``checkpoint(world, best_x, best_tick)`` is called before every
    ``every``-th tick.  The masks are the perception's of ``radius`` and ``derived``
    (:func:`perceive`).  Returns Mario's best x and whether the episode stalled."""
    mario = world.mario
    start_x = world.start_x
    masks: list[int] = trace[0] if trace is not None else []
    keys_seen: bytearray = trace[1] if trace is not None else bytearray()
    xs: list[float] = trace[2] if trace is not None else []
    ys: list[float] = trace[3] if trace is not None else []
    gammas: list[float] = trace[4] if trace is not None else []
    recording = trace is not None
    plain = not derived and radius >= 0  # the receptive field alone (the paper's)
    while world.status == GAME_RUNNING and world.tick != limit:
        if checkpoint is not None and world.tick % every == 0:
            checkpoint(world, best_x, best_tick)
        ctx.keys = 0
        if recording:
            masks.append(observe(ctx, radius) if plain else perceive(ctx, radius, derived))
        tick(ctx)
        world.step(ctx.keys)
        mario = world.mario
        x = mario.x
        if x > best_x:
            best_x = x
            best_tick = world.tick
        if recording:
            keys_seen.append(ctx.keys)
            xs.append(x)
            ys.append(mario.y)
            status = world.status
            gammas.append(
                scorer.score(
                    best_x - start_x,
                    world.hits,
                    world.kills,
                    status == GAME_WIN,
                    status == GAME_LOSE,
                )
            )
        if on_tick is not None:
            on_tick(world, ctx)
        if stall_ticks is not None and world.tick - best_tick >= stall_ticks:
            if world.status == GAME_RUNNING:
                return best_x, True
    return best_x, False
