"""The ``platformer`` vocabulary: what a ``.bt`` file says with ``import platformer``.

Actions (DESIGN.md section 6): ``right``, ``left``, ``crouch``, ``shoot``, ``jump`` each press
their key (RIGHT, LEFT, DOWN, SPEED, JUMP) for this tick and return SUCCESS, so
``sequence(jump, right)`` presses both; a key no action pressed is released.

Conditions, the paper's receptive field (MECHANICS.md section 9, "Seed BT paper": binary
enemy/obstacle flags per cell of a 5x5 field, plus can-jump and can-shoot, 52 in all):

- ``enemy(dx, dy)``: an enemy occupies the cell (dx, dy);
- ``obstacle(dx, dy)``: the tile at (dx, dy) blocks (ground, blocks, pipes, cannons...);
- ``can_jump``: pressing JUMP this tick would raise Mario: a jump may start (on the ground with
  JUMP released last tick, the engine's ``may_jump``) **or** a jump in progress can still be
  held higher (``jump_time > 0``, the framework's ``getMarioCanJumpHigher``).  Including the
  second case is our decision: with it, the reactive rule ``sequence(can_jump, jump)`` holds a
  full-height jump, and on landing it releases JUMP for one tick by itself (so the next jump can
  start); with ``may_jump`` alone that rule could only make 1-tick hops (26 px, MECHANICS 2).
- ``can_shoot``: a SPEED press now would throw a fireball: fire mode, fewer than 2 fireballs in
  play and SPEED not held on the last tick (MECHANICS.md section 5).

Cell (0, 0) is Mario's feet tile, the tile containing the point (mario.x, mario.y - 1) (a
sprite's y is the bottom of its box, MECHANICS conventions); dx grows to the right and dy grows
**upward**, so ``obstacle(1, -1)`` is the ground just ahead and ``enemy(1, 0)`` an enemy walking
into Mario.  ``domains`` enumerate the default radius 2; :func:`receptive_field` gives the
conditions of any radius in the order of the trace bits (see :func:`observe`).
"""

from __future__ import annotations

from btc.stdlib.platformer.engine import DOWN, JUMP, LEFT, RIGHT, SPEED
from btc.stdlib.platformer.tiles import BLOCK_ALL, BLOCK_LOWER, FEATURES

from btc.ast import Leaf
from btc.status import SUCCESS, Status
from btc.vocabulary import Vocabulary

__all__ = ["vocabulary", "PlatformerContext", "receptive_field", "observe", "DEFAULT_RADIUS"]

DEFAULT_RADIUS = 2
_CELLS = range(-DEFAULT_RADIUS, DEFAULT_RADIUS + 1)

vocabulary = Vocabulary(
    "platformer",
    doc="Mario AI platformer: 5 key actions and the 5x5 receptive field of the paper.",
)


class PlatformerContext:
    """What a platformer tree ticks with: the world and the keys its actions press.

    ``keys`` is an int bitmask (LEFT 1, RIGHT 2, DOWN 4, SPEED 8, JUMP 16) that the actions OR
    into; the episode loop clears it before each tick and passes it to ``world.step``.  Mario's
    feet tile and the enemy cells are read once per world tick, however many conditions ask.
    """

    __slots__ = ("world", "keys", "_world", "_tick", "_fx", "_fy", "_enemies")

    def __init__(self, world) -> None:
        self.world = world
        self.keys = 0
        self._world = None
        self._tick = -1
        self._fx = self._fy = 0
        self._enemies: frozenset = frozenset()

    def _refresh(self) -> None:
        world = self.world
        mario = world.mario
        self._fx = int(mario.x // 16)
        self._fy = int((mario.y - 1) // 16)
        self._enemies = world.enemy_cells()
        self._world = world
        self._tick = world.tick

    @property
    def feet(self) -> tuple[int, int]:
        """Mario's feet tile (tx, ty) in level tiles (ty grows downward, as in the map)."""
        world = self.world
        if self._world is not world or self._tick != world.tick:
            self._refresh()
        return self._fx, self._fy

    def enemy(self, dx: int, dy: int) -> bool:
        world = self.world
        if self._world is not world or self._tick != world.tick:
            self._refresh()
        return (self._fx + dx, self._fy - dy) in self._enemies

    def obstacle(self, dx: int, dy: int) -> bool:
        world = self.world
        if self._world is not world or self._tick != world.tick:
            self._refresh()
        return world.tile_blocks(self._fx + dx, self._fy - dy)

    def can_jump(self) -> bool:
        mario = self.world.mario
        return bool(mario.may_jump or mario.jump_time > 0)

    def can_shoot(self) -> bool:
        world = self.world
        mario = world.mario
        # Mario.java: a fireball needs isFire, canShoot (SPEED released last tick) and fewer
        # than 2 fireballs on screen.
        return mario.is_fire and mario.can_shoot and world.fireballs_on_screen < 2

    def press(self, key: int) -> Status:
        self.keys |= key
        return SUCCESS


# -- actions -----------------------------------------------------------------------------------


@vocabulary.action(inline=f"{{ctx}}.press({RIGHT})")
def right(ctx: PlatformerContext) -> Status:
    """Press RIGHT this tick (walk right; 0.6 px/tick^2, MECHANICS 2)."""
    ctx.keys |= RIGHT
    return SUCCESS


@vocabulary.action(inline=f"{{ctx}}.press({LEFT})")
def left(ctx: PlatformerContext) -> Status:
    """Press LEFT this tick."""
    ctx.keys |= LEFT
    return SUCCESS


@vocabulary.action(inline=f"{{ctx}}.press({DOWN})")
def crouch(ctx: PlatformerContext) -> Status:
    """Press DOWN this tick (ducks a large Mario on the ground, MECHANICS 2)."""
    ctx.keys |= DOWN
    return SUCCESS


@vocabulary.action(inline=f"{{ctx}}.press({SPEED})")
def shoot(ctx: PlatformerContext) -> Status:
    """Press SPEED this tick: runs, and throws a fireball on a press in fire mode (MECHANICS 5)."""
    ctx.keys |= SPEED
    return SUCCESS


@vocabulary.action(inline=f"{{ctx}}.press({JUMP})")
def jump(ctx: PlatformerContext) -> Status:
    """Press JUMP this tick (starts a jump, or holds one higher, MECHANICS 2)."""
    ctx.keys |= JUMP
    return SUCCESS


# -- conditions --------------------------------------------------------------------------------


@vocabulary.condition(domains={"dx": _CELLS, "dy": _CELLS}, inline="{ctx}.enemy({dx}, {dy})")
def enemy(ctx: PlatformerContext, dx: int, dy: int) -> bool:
    """An enemy is in the cell (dx, dy) from Mario's feet tile (dy grows upward)."""
    return ctx.enemy(dx, dy)


@vocabulary.condition(domains={"dx": _CELLS, "dy": _CELLS}, inline="{ctx}.obstacle({dx}, {dy})")
def obstacle(ctx: PlatformerContext, dx: int, dy: int) -> bool:
    """The tile at (dx, dy) from Mario's feet tile blocks movement (dy grows upward)."""
    return ctx.obstacle(dx, dy)


@vocabulary.condition(inline="{ctx}.can_jump()")
def can_jump(ctx: PlatformerContext) -> bool:
    """JUMP would raise Mario now: a jump may start, or the current one can be held higher."""
    return ctx.can_jump()


@vocabulary.condition(inline="{ctx}.can_shoot()")
def can_shoot(ctx: PlatformerContext) -> bool:
    """SPEED would throw a fireball now: fire mode, < 2 fireballs, SPEED released last tick."""
    return ctx.can_shoot()


# -- the receptive field -----------------------------------------------------------------------


def receptive_field(radius: int = DEFAULT_RADIUS) -> tuple[Leaf, ...]:
    """The conditions a tree observes at ``radius``, in trace-bit order.

    Bit i of an :func:`observe` mask is ``receptive_field(radius)[i]``: first the
    ``(2r+1)**2`` enemy cells, then the obstacle cells, each read like the map (rows from the top,
    dy = r down to -r; in a row dx = -r to r), then ``can_jump`` and ``can_shoot``.
    """
    cells = _cells(radius)
    return (
        *(Leaf("enemy", cell) for cell in cells),
        *(Leaf("obstacle", cell) for cell in cells),
        Leaf("can_jump", ()),
        Leaf("can_shoot", ()),
    )


def _cells(radius: int) -> list[tuple[int, int]]:
    return [(dx, dy) for dy in range(radius, -radius - 1, -1) for dx in range(-radius, radius + 1)]


# 1 for the tile ids World.tile_blocks calls obstacles (solid or jump-through), for observe().
_OBSTACLE = bytes(1 if f & (BLOCK_ALL | BLOCK_LOWER) else 0 for f in FEATURES)


#: Obstacle bits of a window of the map, by (radius, feet row, the window's columns' tiles).
_WINDOWS: dict[tuple[int, int, bytes], int] = {}
_WINDOWS_MAX = 200_000  # entries (a few per tile of the levels played); cleared when full


def _obstacle_bits(tiles, height: int, width: int, x0: int, fy: int, radius: int) -> int:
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
    (few) enemy cells rather than from testing every cell, and obstacle bits are looked up by
    the tiles of the columns around Mario (they only change when a block breaks or is used), and
    computed from the tile map on a miss.  A test checks it against every condition.
    """
    fx, fy = ctx.feet
    side = 2 * radius + 1
    area = side * side
    bits = 0
    for ex, ey in ctx._enemies:
        dx = ex - fx
        dy = fy - ey
        if -radius <= dx <= radius and -radius <= dy <= radius:
            bits |= 1 << ((radius - dy) * side + dx + radius)
    level = ctx.world.level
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
            obstacles = _WINDOWS[key] = _obstacle_bits(tiles, height, width, x0, fy, radius)
        bits |= obstacles
    else:
        bits |= _obstacle_bits(tiles, height, width, x0, fy, radius)
    bit = 1 << (2 * area)
    if ctx.can_jump():
        bits |= bit
    if ctx.can_shoot():
        bits |= bit << 1
    return bits
