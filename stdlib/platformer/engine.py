"""The platformer engine: a headless, deterministic port of the Mario AI Framework's world.

Source A (``amidos2006/Mario-AI-Framework`` @ b0f01f22): ``engine/core/MarioWorld.java``
(:meth:`World._update`, bumps, spawning, the camera), ``engine/sprites/Mario.java``
(:class:`Mario`) and ``engine/core/MarioForwardModel.java`` (the kill counters).  The order of
operations is the framework's; numbers are float64 (the reference traces in
``platformer/traces/`` are reproduced within 0.01 px, every discrete field exactly).

Units: px and ticks, 16 px tiles, y grows downward, positions are the bottom centre of a box.

    >>> world = World(["----", "M--F", "XXXX"], timer_ms=0)
    >>> world.step(RIGHT)
    >>> world.status
    'RUNNING'
"""

from __future__ import annotations

import copy
import math
from bisect import bisect_left
from collections.abc import Sequence
from typing import Any, Final, cast

from mypy_extensions import mypyc_attr

from .sprites import (
    FALL_DRAG,
    INERTIA,
    BulletBill,
    Fireball,
    FireFlower,
    LifeMushroom,
    Mushroom,
    Shell,
    Sprite,
    snap_left,
    snap_onto,
    snap_right,
    snap_under,
    spawn_enemy,
)
from .tiles import (
    BLOCK_ALL,
    BLOCK_LOWER,
    BLOCKS_FALLING,
    BLOCKS_LEVEL,
    BLOCKS_RISING,
    BREAKABLE,
    BUMPABLE,
    FEATURES,
    IS_PICKABLE,
    LIFE,
    MOVE_STEP,
    PICKABLE,
    SPECIAL,
    TILES_PER_PX,
    Level,
    SpawnCell,
)

__all__ = [
    "World",
    "Mario",
    "LEFT",
    "RIGHT",
    "DOWN",
    "SPEED",
    "JUMP",
    "keys_to_action",
    "GAME_RUNNING",
    "GAME_WIN",
    "GAME_LOSE",
    "GAME_TIME_OUT",
]

# Buttons as bits (the framework's boolean[5] is LEFT 0, RIGHT 1, DOWN 2, SPEED 3, JUMP 4).
LEFT: Final = 1
RIGHT: Final = 2
DOWN: Final = 4
SPEED: Final = 8
JUMP: Final = 16

# World.status: the framework's GameStatus (engine/helper/GameStatus.java), spelled as its
# constants.  An episode's outcome ("win", "dead", "timeout") is another thing: episode.py's.
GAME_RUNNING: Final = "RUNNING"
GAME_WIN: Final = "WIN"
GAME_LOSE: Final = "LOSE"
GAME_TIME_OUT: Final = "TIME_OUT"

SCREEN_WIDTH: Final = 256  # MarioGame.width
SCREEN_HEIGHT: Final = 256  # MarioGame.height
_POWERUP_PAUSE: Final = 9  # 3 * POWERUP_TIME
#: ``ya += MARIO_GRAVITY`` per airborne tick (terminal fall 20 px/tick with FALL_DRAG,
#: MECHANICS.md section 2); the drag and the inertia are the sprites' (sprites.py).
MARIO_GRAVITY: Final = 3.0
_OBS_BRICK: Final = 22  # MarioForwardModel.OBS_BRICK, the param of a brick's BUMP event
_OBS_QUESTION_BLOCK: Final = 24  # MarioForwardModel.OBS_QUESTION_BLOCK

_KILL_CAUSES: Final[dict[str, str]] = {
    "STOMP_KILL": "stomp",
    "FIRE_KILL": "fire",
    "SHELL_KILL": "shell",
    "FALL_KILL": "fall",
}


#: The attributes World.__deepcopy__ copies itself.
_WORLD_FIELDS: Final = frozenset(
    "level width height exit_x status pause_timer fireballs_on_screen time_left_ms camera_x "
    "camera_y world_tick tick coins lives kills_by hurts hits events keys mario start_x sprites "
    "_added _removed _shells _fireballs _cells serial".split()
)

_SERIALS = [0]  # the last serial given to a world


def _next_serial() -> int:
    n = _SERIALS[0] + 1
    _SERIALS[0] = n
    return n


def keys_to_action(keys: int) -> str:
    """A key bitmask in the traces' canonical ``LRDSJ`` order, ``-`` for none."""
    text = "".join(
        c
        for bit, c in ((LEFT, "L"), (RIGHT, "R"), (DOWN, "D"), (SPEED, "S"), (JUMP, "J"))
        if keys & bit
    )
    return text or "-"


class Mario(Sprite):
    """Mario (Mario.java): physics, jumps, power modes, hurts and stomps.

    Per tick (MECHANICS.md section 2): invulnerability counts down, ducking is re-evaluated on
    the ground, the jump logic sets ``ya`` (``jump_time`` 7 -> ``ya = -1.9 * jump_time``), L/R
    add 0.6 (1.2 with SPEED) to ``xa``, a fireball may be shot, |xa| < 0.5 snaps to 0, he moves
    in <= 8 px steps with tile collision, then ``ya *= 0.85``, ``xa *= 0.89`` and ``ya += 3`` in
    the air.
    """

    # Mario takes part in the world's sprite loops, so he is a Sprite (his collide, bump,
    # shell and fireball checks are the base class's, which do nothing).
    __slots__ = (
        "is_large",
        "is_fire",
        "was_on_ground",
        "ducking",
        "can_shoot",
        "may_jump",
        "jump_time",
        "x_jump_speed",
        "y_jump_speed",
        "invulnerable",
        "x_jump_start",
        "keys",
    )

    def __init__(self, world: World | None = None, x: float = 0.0, y: float = 0.0) -> None:
        super().__init__(x + 8.0, y + 15.0, "MARIO")
        if world is not None:
            self.world = world
        self.width = 4
        self.height = 24
        self.is_large = False
        self.is_fire = False
        self.was_on_ground = False
        self.ducking = False
        self.can_shoot = False
        self.may_jump = False
        self.jump_time = 0
        self.x_jump_speed = 0.0
        self.y_jump_speed = 0.0
        self.invulnerable = 0
        self.x_jump_start = -100.0
        self.keys = 0

    def _copy_into(self, other: Sprite) -> None:
        super()._copy_into(other)
        o = cast(Mario, other)
        o.is_large = self.is_large
        o.is_fire = self.is_fire
        o.was_on_ground = self.was_on_ground
        o.ducking = self.ducking
        o.can_shoot = self.can_shoot
        o.may_jump = self.may_jump
        o.jump_time = self.jump_time
        o.x_jump_speed = self.x_jump_speed
        o.y_jump_speed = self.y_jump_speed
        o.invulnerable = self.invulnerable
        o.x_jump_start = self.x_jump_start
        o.keys = self.keys

    @property
    def mode(self) -> int:
        """0 small, 1 large, 2 fire (getMarioMode)."""
        return 2 if self.is_fire else 1 if self.is_large else 0

    def update(self) -> None:
        if not self.alive:
            return
        keys = self.keys
        world = self.world
        if self.invulnerable > 0:
            self.invulnerable -= 1
        on_ground = self.on_ground
        self.was_on_ground = on_ground
        sideways = 1.2 if keys & SPEED else 0.6
        if on_ground:
            self.ducking = bool(keys & DOWN) and self.is_large
        if self.is_large:
            self.height = 12 if self.ducking else 24
        else:
            self.height = 12

        xa = self.xa
        if xa > 2:
            self.facing = 1
        if xa < -2:
            self.facing = -1

        jump_time = self.jump_time
        if keys & JUMP or (jump_time < 0 and not on_ground):
            if jump_time < 0:
                self.xa = self.x_jump_speed
                self.ya = -jump_time * self.y_jump_speed
                self.jump_time = jump_time + 1
            elif on_ground and self.may_jump:
                self.x_jump_speed = 0.0
                self.y_jump_speed = -1.9
                self.jump_time = 7
                self.ya = 7 * -1.9
                self.on_ground = False
                x = self.x
                top = self.y - 4 - self.height
                w = self.width
                # The JUMP event is only reported when the head has room (the probes may bump).
                if not (
                    self._blocking(x, top, 0, -4)
                    or self._blocking(x - w, top, 0, -4)
                    or self._blocking(x + w, top, 0, -4)
                ):
                    self.x_jump_start = self.x
                    world.add_event("JUMP", 0)
            elif jump_time > 0:
                self.xa += self.x_jump_speed
                self.ya = jump_time * self.y_jump_speed
                self.jump_time = jump_time - 1
        else:
            self.jump_time = 0

        ducking = self.ducking
        if keys & LEFT and not ducking:
            self.xa -= sideways
            if self.jump_time >= 0:
                self.facing = -1
        if keys & RIGHT and not ducking:
            self.xa += sideways
            if self.jump_time >= 0:
                self.facing = 1

        if keys & SPEED and self.can_shoot and self.is_fire and world.fireballs_on_screen < 2:
            world.add_sprite(Fireball(self.x + self.facing * 6, self.y - 20, self.facing))
        self.can_shoot = not keys & SPEED
        self.may_jump = self.on_ground and not keys & JUMP

        if -0.5 < self.xa < 0.5:
            self.xa = 0.0

        self.on_ground = False
        self._move_x(self.xa)
        self._move_y(self.ya)
        if not self.was_on_ground and self.on_ground and self.x_jump_start >= 0:
            world.add_event("LAND", 0)
            self.x_jump_start = -100.0

        if self.x < 0:
            self.x = 0.0
            self.xa = 0.0
        exit_x = world.exit_x
        if self.x > exit_x:
            self.x = float(exit_x)
            self.xa = 0.0
            world._win()

        self.ya *= FALL_DRAG
        self.xa *= INERTIA
        if not self.on_ground:
            self.ya += MARIO_GRAVITY

    # Mario.move is only ever called as move(xa, 0) or move(0, ya): split in two, probes
    # inlined.  Every probe that is evaluated may collect a coin; a blocking probe while rising
    # bumps its tile.  Probe order and short-circuits are the framework's.  The 8 px step loop
    # is each class's own, as in the framework: a shared one costs the pure engine a Python
    # call per long move (bench/README.md, issue 14).

    def _move_x(self, xa: float) -> bool:
        """move(xa, 0): False (snapped to the wall, xa zeroed) when blocked."""
        while xa > MOVE_STEP:
            if not self._move_x(MOVE_STEP):
                return False
            xa -= MOVE_STEP
        while xa < -MOVE_STEP:
            if not self._move_x(-MOVE_STEP):
                return False
            xa += MOVE_STEP
        if xa == 0:
            return True
        x = self.x
        y = self.y
        w = self.width
        h = self.height
        level = self.world.level
        rows = level.tile_height
        cols = level.tile_width
        tiles = level.tiles
        xt = int((x + xa + w if xa > 0 else x + xa - w) * TILES_PER_PX)
        base = ((xt if xt < cols else cols - 1) if xt >= 0 else 0) * rows
        own = xt == int(x * TILES_PER_PX)
        own_y = int(y * TILES_PER_PX)
        collide = False
        # All three probes (head, middle, feet) are evaluated, each may collect a coin.
        yt = int((y - h) * TILES_PER_PX)
        if 0 <= yt < rows and not (own and yt == own_y):
            t = tiles[base + yt]
            if t:
                if IS_PICKABLE[t]:
                    self._collect_tile(xt, yt, t)
                if BLOCKS_LEVEL[t]:
                    collide = True
        yt = int((y - h // 2) * TILES_PER_PX)
        if 0 <= yt < rows and not (own and yt == own_y):
            t = tiles[base + yt]
            if t:
                if IS_PICKABLE[t]:
                    self._collect_tile(xt, yt, t)
                if BLOCKS_LEVEL[t]:
                    collide = True
        yt = int(y * TILES_PER_PX)
        if 0 <= yt < rows and not (own and yt == own_y):
            t = tiles[base + yt]
            if t:
                if IS_PICKABLE[t]:
                    self._collect_tile(xt, yt, t)
                if BLOCKS_LEVEL[t]:
                    collide = True
        if collide:
            if xa < 0:
                self.x = snap_left(x, w)
            else:
                self.x = snap_right(x, w)
            self.xa = 0.0
            return False
        self.x = x + xa
        return True

    def _move_y(self, ya: float) -> bool:
        """move(0, ya): False when blocked (snapped; landing sets on_ground, a head bump
        zeroes ya and jump_time)."""
        while ya > MOVE_STEP:
            if not self._move_y(MOVE_STEP):
                return False
            ya -= MOVE_STEP
        while ya < -MOVE_STEP:
            if not self._move_y(-MOVE_STEP):
                return False
            ya += MOVE_STEP
        if ya == 0:
            return True
        x = self.x
        y = self.y
        w = self.width
        level = self.world.level
        rows = level.tile_height
        cols = level.tile_width
        tiles = level.tiles
        own_x = int(x * TILES_PER_PX)
        own_y = int(y * TILES_PER_PX)
        xl = int((x - w) * TILES_PER_PX)
        xr = int((x + w) * TILES_PER_PX)
        bl = ((xl if xl < cols else cols - 1) if xl >= 0 else 0) * rows
        br = ((xr if xr < cols else cols - 1) if xr >= 0 else 0) * rows
        if ya > 0:
            # Feet: at y + ya only solid tiles block, at y + ya + 1 platforms too; the first
            # blocking probe ends the test (each one evaluated may collect a coin).
            yt = int((y + ya) * TILES_PER_PX)
            if 0 <= yt < rows:
                if not (xl == own_x and yt == own_y):
                    t = tiles[bl + yt]
                    if t:
                        if IS_PICKABLE[t]:
                            self._collect_tile(xl, yt, t)
                        if BLOCKS_LEVEL[t]:
                            return self._land(y)
                if not (xr == own_x and yt == own_y):
                    t = tiles[br + yt]
                    if t:
                        if IS_PICKABLE[t]:
                            self._collect_tile(xr, yt, t)
                        if BLOCKS_LEVEL[t]:
                            return self._land(y)
            yt = int((y + ya + 1) * TILES_PER_PX)
            if 0 <= yt < rows:
                if not (xl == own_x and yt == own_y):
                    t = tiles[bl + yt]
                    if t:
                        if IS_PICKABLE[t]:
                            self._collect_tile(xl, yt, t)
                        if BLOCKS_FALLING[t]:
                            return self._land(y)
                if not (xr == own_x and yt == own_y):
                    t = tiles[br + yt]
                    if t:
                        if IS_PICKABLE[t]:
                            self._collect_tile(xr, yt, t)
                        if BLOCKS_FALLING[t]:
                            return self._land(y)
        else:
            h = self.height
            yt = int((y + ya - h) * TILES_PER_PX)
            if 0 <= yt < rows:
                # Head: the middle column, then the left and right edges.
                if yt != own_y:
                    bm = ((own_x if own_x < cols else cols - 1) if own_x >= 0 else 0) * rows
                    t = tiles[bm + yt]
                    if t:
                        if IS_PICKABLE[t]:
                            self._collect_tile(own_x, yt, t)
                        if BLOCKS_RISING[t]:
                            return self._head_bump(own_x, yt, t, y, h)
                if not (xl == own_x and yt == own_y):
                    t = tiles[bl + yt]
                    if t:
                        if IS_PICKABLE[t]:
                            self._collect_tile(xl, yt, t)
                        if BLOCKS_RISING[t]:
                            return self._head_bump(xl, yt, t, y, h)
                if not (xr == own_x and yt == own_y):
                    t = tiles[br + yt]
                    if t:
                        if IS_PICKABLE[t]:
                            self._collect_tile(xr, yt, t)
                        if BLOCKS_RISING[t]:
                            return self._head_bump(xr, yt, t, y, h)
        self.y = y + ya
        return True

    def _land(self, y: float) -> bool:
        self.y = snap_onto(y - 1)
        self.on_ground = True
        return False

    def _head_bump(self, xt: int, yt: int, t: int, y: float, h: int) -> bool:
        if FEATURES[t] & (BUMPABLE | BREAKABLE):
            self.world.bump(xt, yt, self.is_large)
        self.y = snap_under(y, h)
        self.jump_time = 0
        self.ya = 0.0
        return False

    def _collect_tile(self, xt: int, yt: int, tile: int) -> None:
        world = self.world
        world.add_event("COLLECT", tile)
        self.collect_coin()
        world.level.set_block(xt, yt, 0)

    def _blocking(self, px: float, py: float, xa: float, ya: float) -> bool:
        """Mario.isBlocking: is the tile under (px, py) solid for this motion?  Touching a coin
        collects it; a solid tile hit while rising is bumped."""
        xt = int(px * TILES_PER_PX)
        yt = int(py * TILES_PER_PX)
        if xt == int(self.x * TILES_PER_PX) and yt == int(self.y * TILES_PER_PX):
            return False
        level = self.world.level
        # The level's isBlocking (the sprites' too); the tile itself for the coin: both are
        # empty (0, not blocking) on rows outside the map.
        blocking = level.is_blocking(xt, yt, xa, ya)
        t = level.get_block(xt, yt)
        if IS_PICKABLE[t]:
            world = self.world
            world.add_event("COLLECT", t)
            self.collect_coin()
            level.set_block(xt, yt, 0)
        if blocking and ya < 0:
            self.world.bump(xt, yt, self.is_large)
        return blocking

    def stomp(self, target: Sprite) -> None:
        """Bounce off a stomped enemy, shell or bullet bill: feet to its middle, ``ya = -15.2``,
        ``jump_time = 8``, invulnerable for 1 tick."""
        if not self.alive:
            return
        target_y = target.y - target.height // 2
        self._move_y(target_y - self.y)
        self.x_jump_speed = 0.0
        self.y_jump_speed = -1.9
        self.jump_time = 8
        self.ya = 8 * -1.9
        self.on_ground = False
        self.invulnerable = 1

    def get_hurt(self) -> None:
        """Fire -> large -> small -> dead; a hit freezes the world 9 ticks and gives 32 ticks
        of invulnerability."""
        if self.invulnerable > 0 or not self.alive:
            return
        world = self.world
        world.hits += 1
        if self.is_large:
            world.pause_timer = _POWERUP_PAUSE
            if self.is_fire:
                self.is_fire = False
            else:
                self.is_large = False
            self.invulnerable = 32
        else:
            world._lose()

    def get_flower(self) -> None:
        if not self.alive:
            return
        if not self.is_fire:
            self.world.pause_timer = _POWERUP_PAUSE
            self.is_fire = True
            self.is_large = True
        else:
            self.collect_coin()

    def get_mushroom(self) -> None:
        if not self.alive:
            return
        if not self.is_large:
            self.world.pause_timer = _POWERUP_PAUSE
            self.is_large = True
        else:
            self.collect_coin()

    def kick(self, shell: Sprite) -> None:
        if not self.alive:
            return
        self.invulnerable = 1

    def collect_1up(self) -> None:
        if not self.alive:
            return
        self.world.lives += 1

    def collect_coin(self) -> None:
        if not self.alive:
            return
        world = self.world
        world.coins += 1
        if world.coins % 100 == 0:
            self.collect_1up()


# Python classes may subclass the compiled World (mypyc's allow_interpreted_subclasses).
@mypyc_attr(allow_interpreted_subclasses=True)
class World:
    """One game: the tile map, Mario and the sprites, advanced one tick per :meth:`step`.

    ``rows`` is the ASCII level exactly as the framework's ``initializeLevel`` reads it,
    ``mode`` Mario's starting mode (0 small, 1 large, 2 fire) and ``timer_ms`` the time limit
    (30 ms per tick; <= 0 means none).  The constructor performs the framework's first update
    with no button held, so the state afterwards is the traces' tick 0.
    """

    # Every attribute is plain state (copy.deepcopy or pickle of a world gives an independent
    # game at the same tick); _cells is a per-tick cache, rebuilt from the sprites on demand.
    # ``serial`` is new on every construction and step (a counter shared by all worlds), so a
    # cache keyed on it (the tree's context) is right for a copy, and for a world restored from
    # a copy, as long as the state is only changed by step().
    level: Level
    width: int
    height: int
    exit_x: int
    status: str
    pause_timer: int
    fireballs_on_screen: int
    time_left_ms: int
    camera_x: float
    camera_y: float
    world_tick: int
    tick: int
    coins: int
    lives: int
    kills_by: dict[str, int]
    hurts: int
    hits: int
    events: list[tuple[str, int]]
    keys: int
    mario: Mario
    start_x: float
    sprites: list[Sprite]
    _added: list[Sprite]
    _removed: list[Sprite]
    _shells: list[Shell]
    _fireballs: list[Fireball]
    _cells: frozenset[tuple[int, int]] | None
    serial: int

    def __init__(
        self,
        rows: Sequence[str] | None = None,
        mode: int = 0,
        timer_ms: int = 20000,
        *,
        filename: str | None = None,
    ) -> None:
        # World() is an empty shell (a 0 x 0 map, no update played) for copy and pickle to
        # fill in: a compiled World can only be made through __init__.  Not a playable world.
        level = Level.cached(rows, filename=filename) if rows is not None else Level()
        self.level = level
        self.width = level.tile_width
        self.height = level.tile_height
        self.exit_x = level.exit_tile[0] * 16
        self.status = GAME_RUNNING
        self.pause_timer = 0
        self.fireballs_on_screen = 0
        self.time_left_ms = int(timer_ms)
        self.camera_x = 0.0
        self.camera_y = 0.0
        self.world_tick = 0
        self.tick = 0
        self.coins = 0
        self.lives = 0
        self.kills_by = {"stomp": 0, "fire": 0, "shell": 0, "fall": 0}
        self.hurts = 0
        self.hits = 0
        self.events = []
        self.keys = 0
        mx, my = level.mario_tile
        mario = Mario(self, mx * 16.0, my * 16.0)
        mario.is_large = mode > 0
        mario.is_fire = mode > 1
        self.mario = mario
        self.start_x = mario.x
        self.sprites = [mario]
        self._added: list = []
        self._removed: list = []
        self._shells: list = []
        self._fireballs: list = []
        self._cells = None
        self.serial = _next_serial()
        if rows is not None:
            self._update(0)

    def __deepcopy__(self, memo: dict[int, Any]) -> World:
        """An independent copy at the same tick (``copy.deepcopy``): the same game, field by
        field, with its own tile map, spawn cells, Mario and sprites (their links to each other
        and to the world kept), an order of magnitude faster than the generic deep copy.
        Attributes that are not the world's own (set by a caller or a subclass) are deep-copied
        the generic way."""
        cls = type(self)
        other = World() if cls is World else copy.copy(self)
        memo[id(self)] = other
        level = self.level.clone()
        memo[id(self.level)] = level
        other.level = level
        other.width = self.width
        other.height = self.height
        other.exit_x = self.exit_x
        other.status = self.status
        other.pause_timer = self.pause_timer
        other.fireballs_on_screen = self.fireballs_on_screen
        other.time_left_ms = self.time_left_ms
        other.camera_x = self.camera_x
        other.camera_y = self.camera_y
        other.world_tick = self.world_tick
        other.tick = self.tick
        other.coins = self.coins
        other.lives = self.lives
        other.kills_by = dict(self.kills_by)
        other.hurts = self.hurts
        other.hits = self.hits
        other.events = list(self.events)
        other.keys = self.keys
        other.start_x = self.start_x
        other._cells = self._cells  # a frozenset: shared
        other.serial = self.serial
        copies: dict[int, Sprite] = {}

        def twin(s: Sprite) -> Sprite:
            c = copies.get(id(s))
            if c is None:
                c = s.clone(other)
                copies[id(s)] = c
                memo[id(s)] = c
            return c

        other.mario = cast(Mario, twin(self.mario))
        other.sprites = [twin(s) for s in self.sprites]
        other._added = [twin(s) for s in self._added]
        other._removed = [twin(s) for s in self._removed]
        other._shells = [cast(Shell, twin(s)) for s in self._shells]
        other._fireballs = [cast(Fireball, twin(s)) for s in self._fireballs]
        extra = getattr(self, "__dict__", None)  # the pure World, or a Python subclass
        if extra:
            for name, value in extra.items():
                if name not in _WORLD_FIELDS:
                    setattr(other, name, copy.deepcopy(value, memo))
        return other

    # -- public interface -----------------------------------------------------------------

    def step(self, keys: int) -> None:
        """Advance one tick with ``keys`` (LEFT|RIGHT|DOWN|SPEED|JUMP) held.

        Counts the tick's events the way ``MarioForwardModel.advance`` does (so an event that
        starts a pause is counted again on each of the 9 pause ticks).  Once the game is over
        this does nothing.
        """
        if self.status != GAME_RUNNING:
            return
        self._cells = None
        self.serial = _next_serial()
        self.keys = keys
        self._update(keys)
        self.tick += 1
        if self.events:
            kills_by = self.kills_by
            for kind, _ in self.events:
                if kind == "HURT":
                    self.hurts += 1
                else:
                    cause = _KILL_CAUSES.get(kind)
                    if cause is not None:
                        kills_by[cause] += 1

    @property
    def kills(self) -> int:
        """All kills (stomp + fire + shell + fall), counted as the traces count them."""
        k = self.kills_by
        return k["stomp"] + k["fire"] + k["shell"] + k["fall"]

    @property
    def enemies(self) -> list:
        """Enemies, piranhas and bullet bills, in the engine's order (newest first)."""
        return [s for s in self.sprites if s.is_enemy and s is not self.mario]

    @property
    def others(self) -> list:
        """Shells, fireballs and items, in the engine's order."""
        mario = self.mario
        return [s for s in self.sprites if not s.is_enemy and s is not mario]

    def state(self) -> dict:
        """The trace's tick object: the same field names, values and sprite objects."""
        m = self.mario
        ex = self.exit_x
        return {
            "tick": self.tick,
            "world_tick": self.world_tick,
            "action": keys_to_action(self.keys),
            "x": m.x,
            "y": m.y,
            "xa": m.xa,
            "ya": m.ya,
            "on_ground": m.on_ground,
            "may_jump": m.may_jump,
            "jump_time": m.jump_time,
            "facing": m.facing,
            "ducking": m.ducking,
            "height": m.height,
            "invulnerable": m.invulnerable,
            "mode": m.mode,
            "status": self.status,
            "completion": m.x / ex if ex else 1.0,
            "kills": self.kills,
            "hurts": self.hurts,
            "coins": self.coins,
            "pause_timer": self.pause_timer,
            "time_left_ms": self.time_left_ms,
            "events": [{"type": t, "param": p} for t, p in self.events],
            "enemies": [s.to_dict() for s in self.enemies],
            "others": [s.to_dict() for s in self.others],
        }

    def tile_blocks(self, tx: int, ty: int) -> bool:
        """Is tile (tx, ty) an obstacle for Mario: solid or a jump-through platform?

        Below or above the map: no.  Left or right of the map: yes (walls).
        """
        level = self.level
        if ty < 0 or ty >= level.tile_height:
            return False
        if tx < 0 or tx >= level.tile_width:
            return True
        return bool(FEATURES[level.tiles[tx * level.tile_height + ty]] & (BLOCK_ALL | BLOCK_LOWER))

    def enemy_cells(self) -> frozenset[tuple[int, int]]:
        """The tiles overlapped by a live enemy's box (enemies, piranhas, bullet bills and
        shells; not fireballs or items).  The box [x - w, x + w) x [y - height, y) is
        half-open, so a box touching a tile edge does not enter that tile.  Computed once per
        tick."""
        cells = self._cells
        if cells is None:
            found = set()
            mario = self.mario
            for s in self.sprites:
                if not s.alive or s is mario or not (s.is_enemy or s.type_value == 14):
                    continue
                x0 = math.floor((s.x - s.width) / 16)
                x1 = math.ceil((s.x + s.width) / 16) - 1
                y0 = math.floor((s.y - s.height) / 16)
                y1 = math.ceil(s.y / 16) - 1
                for tx in range(x0, x1 + 1):
                    for ty in range(y0, y1 + 1):
                        found.add((tx, ty))
            cells = self._cells = frozenset(found)
        return cells

    # -- called by the sprites ---------------------------------------------------------------

    def add_event(self, kind: str, param: int) -> None:
        self.events.append((kind, param))

    def add_sprite(self, sprite: Sprite) -> None:
        """MarioWorld.addSprite: queue it for the front of the list and update it once now."""
        self._added.append(sprite)
        sprite.alive = True
        sprite.world = self
        sprite.update()

    def remove_sprite(self, sprite: Sprite) -> None:
        self._removed.append(sprite)
        sprite.alive = False

    def check_shell_collide(self, shell: Shell) -> None:
        self._shells.append(shell)

    def check_fireball_collide(self, fireball: Fireball) -> None:
        self._fireballs.append(fireball)

    def bump(self, tx: int, ty: int, can_break_bricks: bool) -> None:
        """Something hit tile (tx, ty) from below (or a shell hit it sideways)."""
        level = self.level
        block = level.get_block(tx, ty)
        features = FEATURES[block]
        if features & BUMPABLE:
            self.bump_into(tx, ty - 1)
            self.add_event("BUMP", _OBS_QUESTION_BLOCK)
            level.set_block(tx, ty, 14)
            if features & SPECIAL:
                if not self.mario.is_large:
                    self.add_sprite(Mushroom(tx * 16 + 9.0, ty * 16 + 8.0))
                else:
                    self.add_sprite(FireFlower(tx * 16 + 9.0, ty * 16 + 8.0))
            elif features & LIFE:
                self.add_sprite(LifeMushroom(tx * 16 + 9.0, ty * 16 + 8.0))
            else:
                self.mario.collect_coin()
        if features & BREAKABLE:
            self.bump_into(tx, ty - 1)
            if can_break_bricks:
                self.add_event("BUMP", _OBS_BRICK)
                level.set_block(tx, ty, 0)

    def bump_into(self, tx: int, ty: int) -> None:
        """The tile above a bumped one: a coin there is collected, sprites on it are hit."""
        level = self.level
        block = level.get_block(tx, ty)
        if FEATURES[block] & PICKABLE:
            self.add_event("COLLECT", block)
            self.mario.collect_coin()
            level.set_block(tx, ty, 0)
        for sprite in self.sprites:
            sprite.bump_check(tx, ty)

    # -- the update ------------------------------------------------------------------------

    def _win(self) -> None:
        self.add_event("WIN", 0)
        self.status = GAME_WIN

    def _lose(self) -> None:
        self.add_event("LOSE", 0)
        self.status = GAME_LOSE
        self.mario.alive = False

    def _timeout(self) -> None:
        self.status = GAME_TIME_OUT
        self.mario.alive = False

    def _spawn_and_fire(
        self, tick: int, x_first: int, x_last: int, y_first: int, y_last: int
    ) -> None:
        """The spawn scan of a tick on which cannons fire (tick % 100 == 0): every column of
        the window in order, enemies and cannon heads interleaved top to bottom.  Columns
        outside the map read the cannons of the edge column, as ``getBlock`` clamps x."""
        level = self.level
        w = level.tile_width
        spawns = level.spawns
        cannons = level.cannons
        mx = self.mario.x
        codes: set[int] | None = None
        no_cells: list[SpawnCell] = []
        for x in range(x_first, x_last + 1):
            cells = spawns[x] if 0 <= x < w else no_cells
            heads = cannons[0 if x < 0 else w - 1 if x >= w else x]
            if not cells and not heads:
                continue
            direction = 0
            if x * 16 + 8 > mx + 16:
                direction = -1
            if x * 16 + 8 < mx - 16:
                direction = 1
            # (row, 0 = enemy cell / 1 = cannon head, index into cells)
            order = [(c.y, 0, i) for i, c in enumerate(cells)]
            if heads and direction != 0:
                order += [(y, 1, 0) for y in heads]
                order.sort()
            for y, kind, i in order:
                if y < y_first or y > y_last:
                    continue
                if kind == 0:
                    cell = cells[i]
                    if cell.last_seen != tick - 1:
                        if codes is None:
                            codes = {s.initial_code for s in self.sprites}
                        if cell.code not in codes:
                            sprite = spawn_enemy(cell.sprite, x, y, direction)
                            sprite.initial_code = cell.code
                            self.add_sprite(sprite)
                    cell.last_seen = tick
                else:
                    self.add_sprite(
                        BulletBill(x * 16 + 8.0 + direction * 8, y * 16 + 15.0, direction)
                    )

    def _update(self, keys: int) -> None:
        """MarioWorld.update, step by step."""
        if self.status != GAME_RUNNING:
            return
        if self.pause_timer > 0:
            # Frozen: nothing moves and lastFrameEvents is not cleared.
            self.pause_timer -= 1
            return
        if self.time_left_ms > 0:
            self.time_left_ms -= 30
            if self.time_left_ms <= 0:
                self.time_left_ms = 0
                self._timeout()
                return
        self.world_tick += 1
        tick = self.world_tick
        level = self.level
        mario = self.mario

        cam_x = mario.x - SCREEN_WIDTH / 2
        if cam_x + SCREEN_WIDTH > level.width:
            cam_x = float(level.width - SCREEN_WIDTH)
        if cam_x < 0:
            cam_x = 0.0
        cam_y = mario.y - SCREEN_HEIGHT / 2
        if cam_y + SCREEN_HEIGHT > level.height:
            cam_y = float(level.height - SCREEN_HEIGHT)
        if cam_y < 0:
            cam_y = 0.0
        self.camera_x = cam_x
        self.camera_y = cam_y

        self.events.clear()

        # Sprites far outside the camera are removed; Mario removed means LOSE.
        sprites = self.sprites
        lo = cam_x - 64
        hi = cam_x + SCREEN_WIDTH + 64
        bottom = level.height + 32
        fireballs = 0
        for s in sprites:
            if s.x < lo or s.x > hi or s.y > bottom:
                if s is mario:
                    self._lose()
                self.remove_sprite(s)
                if s.is_enemy and s.y > SCREEN_HEIGHT + 32:
                    self.add_event("FALL_KILL", s.type_value)
                continue
            if s.type_value == 16:
                fireballs += 1
        self.fireballs_on_screen = fireballs

        # Spawn the enemies of the cells in the camera window +- 1 tile, and fire cannons.
        x_first = int(cam_x) // 16 - 1
        x_last = int(cam_x + SCREEN_WIDTH) // 16 + 1
        y_first = int(cam_y) // 16 - 1
        y_last = int(cam_y + SCREEN_HEIGHT) // 16 + 1
        if tick % 100 == 0:
            self._spawn_and_fire(tick, x_first, x_last, y_first, y_last)
        else:
            columns = level.spawn_columns
            i = bisect_left(columns, x_first)
            n = len(columns)
            if i < n and columns[i] <= x_last:
                spawns = level.spawns
                # A cell can only spawn when it was out of view last tick, so the spawn codes
                # of the live sprites are only gathered on such ticks.
                codes: set[int] | None = None
                seen = tick - 1
                mx = mario.x
                while i < n:
                    x = columns[i]
                    if x > x_last:
                        break
                    i += 1
                    direction = 0
                    if x * 16 + 8 > mx + 16:
                        direction = -1
                    if x * 16 + 8 < mx - 16:
                        direction = 1
                    for cell in spawns[x]:
                        y = cell.y
                        if y < y_first or y > y_last:
                            continue
                        if cell.last_seen != seen:
                            if codes is None:
                                codes = {s.initial_code for s in sprites}
                            if cell.code not in codes:
                                sprite = spawn_enemy(cell.sprite, x, y, direction)
                                sprite.initial_code = cell.code
                                self.add_sprite(sprite)
                        cell.last_seen = tick

        mario.keys = keys
        for s in sprites:
            if s.alive:
                s.update()
        for s in sprites:
            if s.alive:
                s.collide_check()

        shells = self._shells
        if shells:
            for shell in shells:
                for s in sprites:
                    if s is not shell and shell.alive and s.alive:
                        if s.shell_collide_check(shell):
                            self.remove_sprite(s)
            shells.clear()
        fbs = self._fireballs
        if fbs:
            for fb in fbs:
                for s in sprites:
                    if s is not fb and fb.alive and s.alive:
                        if s.fireball_collide_check(fb):
                            self.remove_sprite(fb)
            fbs.clear()

        added = self._added
        removed = self._removed
        if added or removed:
            if removed:
                gone = {id(s) for s in removed}
                kept = [s for s in sprites if id(s) not in gone]
                if added:
                    kept = [s for s in added if id(s) not in gone] + kept
            else:
                kept = added + sprites
            self.sprites = kept
            self._added = []
            removed.clear()
