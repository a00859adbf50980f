"""Every sprite of the platformer except Mario: enemies, shells, fireballs, items, bullet bills.

A line-by-line port of the Mario AI Framework's sprites (source A, package ``engine.sprites``:
``Enemy.java``, ``FlowerEnemy.java``, ``Shell.java``, ``Fireball.java``, ``BulletBill.java``,
``Mushroom.java``, ``FireFlower.java``, ``LifeMushroom.java``; the base ``MarioSprite.java``),
keeping the order of operations, in float64 (MECHANICS.md sections 4 and 5 list the numbers).

Positions are the bottom centre of the box, in px, y down.  A sprite talks to its world only
through ``world.level`` (the tile map), ``world.mario``, ``world.add_sprite``,
``world.remove_sprite``, ``world.add_event``, ``world.bump`` and the two collision queues.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar, Final, cast

from .tiles import (
    BLOCKS_FALLING,
    BLOCKS_LEVEL,
    BLOCKS_RISING,
    MOVE_STEP,
    SPRITE_VALUES,
    TILE_SIZE,
    TILES_PER_PX,
)

if TYPE_CHECKING:
    from .engine import World

__all__ = [
    "Sprite",
    "Enemy",
    "FlowerEnemy",
    "Shell",
    "Fireball",
    "BulletBill",
    "Mushroom",
    "FireFlower",
    "LifeMushroom",
    "spawn_enemy",
    "snap_left",
    "snap_right",
    "snap_under",
    "snap_onto",
    "INERTIA",
    "FALL_DRAG",
    "FLOAT_DRAG",
    "WALKER_GRAVITY",
    "WINGED_GRAVITY",
    "FIREBALL_GRAVITY",
]

# -- the end of a tick, shared with Mario (engine.py) ------------------------------------------
# Every moving sprite ends its tick with ``ya *= drag``, ``xa *= INERTIA`` and, in the air,
# ``ya += gravity`` (MECHANICS.md sections 2 and 4; the classes of engine.sprites).

#: ``xa *= INERTIA`` every tick, on the ground and in the air alike: GROUND_INERTIA ==
#: AIR_INERTIA == 0.89 in Mario.java and every sprite class (MECHANICS.md section 2).
INERTIA: Final = 0.89
#: ``ya *= FALL_DRAG`` every tick: Mario, walking enemies, shells and mushrooms.
FALL_DRAG: Final = 0.85
#: ``ya *= FLOAT_DRAG`` every tick: winged enemies and fireballs (Enemy.java, Fireball.java).
FLOAT_DRAG: Final = 0.95
#: ``ya += WALKER_GRAVITY`` per airborne tick: walking enemies, shells and mushrooms (terminal
#: fall 13.3 px/tick with FALL_DRAG, MECHANICS.md section 4).
WALKER_GRAVITY: Final = 2.0
#: ``ya += WINGED_GRAVITY`` per airborne tick of a winged enemy (Enemy.java).
WINGED_GRAVITY: Final = 0.6
#: ``ya += FIREBALL_GRAVITY`` per airborne tick of a fireball (Fireball.java).
FIREBALL_GRAVITY: Final = 1.5


# -- snapping to a tile edge, shared with Mario (engine.py) ------------------------------------
# The framework's move() (MarioSprite subclasses and Mario.java) puts a blocked sprite against
# the tile edge it hit with these formulas; the +1 / -1 keep it just outside the tile.


def snap_left(x: float, w: int) -> float:
    """x after a blocked move to the left: the box's left edge on the wall's right side."""
    return float(int((x - w) * TILES_PER_PX) * TILE_SIZE + w)


def snap_right(x: float, w: int) -> float:
    """x after a blocked move to the right: the box's right edge just left of the wall."""
    return float(int((x + w) * TILES_PER_PX + 1) * TILE_SIZE - w - 1)


def snap_under(y: float, h: int) -> float:
    """y after a blocked move up: the box's top on the ceiling tile's bottom edge."""
    return float(int((y - h) * TILES_PER_PX) * TILE_SIZE + h)


def snap_onto(y: float) -> float:
    """y after a blocked move down: the feet on the last pixel row above the floor tile."""
    return float(int(y * TILES_PER_PX + 1) * TILE_SIZE - 1)


class Sprite:
    """Common state of every sprite (MarioSprite.java)."""

    __slots__ = (
        "type",
        "type_value",
        "is_enemy",
        "x",
        "y",
        "xa",
        "ya",
        "width",
        "height",
        "facing",
        "alive",
        "world",
        "initial_code",
        "on_ground",
        "avoid_cliffs",
    )

    #: reported in the trace's ``enemies`` list (Enemy, FlowerEnemy, BulletBill)
    IS_ENEMY: ClassVar[bool] = False

    #: the world, set by ``World.add_sprite`` (unset before)
    world: World

    # Every constructor can be called without arguments: copy and pickle of the compiled
    # engine make their instances through __init__.
    def __init__(self, x: float = 0.0, y: float = 0.0, type_: str = "MUSHROOM") -> None:
        self.type = type_
        self.type_value = SPRITE_VALUES[type_]
        self.is_enemy = self.IS_ENEMY
        self.x = x
        self.y = y
        self.xa = 0.0
        self.ya = 0.0
        self.width = 16
        self.height = 16
        self.facing = 1
        self.alive = True
        self.initial_code = -1
        self.on_ground = False
        self.avoid_cliffs = False

    def clone(self, world: World) -> Sprite:
        """A copy of this sprite, every field, belonging to ``world`` (World.__deepcopy__)."""
        other = type(self)()
        self._copy_into(other)
        other.world = world
        return other

    def _copy_into(self, other: Sprite) -> None:
        # Every field but world; each subclass adds its own (test_compiled checks them all).
        other.type = self.type
        other.type_value = self.type_value
        other.is_enemy = self.is_enemy
        other.x = self.x
        other.y = self.y
        other.xa = self.xa
        other.ya = self.ya
        other.width = self.width
        other.height = self.height
        other.facing = self.facing
        other.alive = self.alive
        other.initial_code = self.initial_code
        other.on_ground = self.on_ground
        other.avoid_cliffs = self.avoid_cliffs

    def update(self) -> None:
        pass

    def collide_check(self) -> None:
        pass

    def bump_check(self, tx: int, ty: int) -> None:
        pass

    def shell_collide_check(self, shell: Shell) -> bool:
        return False

    def fireball_collide_check(self, fireball: Fireball) -> bool:
        return False

    def to_dict(self) -> dict[str, object]:
        """The trace's sprite object (type, x, y, xa, ya, facing)."""
        return {
            "type": self.type,
            "x": self.x,
            "y": self.y,
            "xa": self.xa,
            "ya": self.ya,
            "facing": self.facing,
        }

    def __repr__(self) -> str:
        return f"<{self.type} x={self.x:.2f} y={self.y:.2f} xa={self.xa:.3f} ya={self.ya:.3f}>"

    # -- movement shared by the walking sprites -------------------------------------------------
    # Enemy.move (and its copies in Shell, Fireball, Mushroom, LifeMushroom) is only ever called
    # as move(xa, 0) or move(0, ya), so it is split into _move_x and _move_y with the tile
    # probes inlined.  A probe reads the tile under a point (column clamped to the map, rows
    # outside it empty) and never the sprite's own tile.  The probes and their order are the
    # framework's.

    def _move_x(self, xa: float) -> bool:
        """move(xa, 0): False (and snapped to the wall, xa zeroed) when blocked."""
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
        col = (xt if xt < cols else cols - 1) if xt >= 0 else 0
        base = col * rows
        own = xt == int(x * TILES_PER_PX)
        own_y = int(y * TILES_PER_PX)
        # head, middle, feet: the first blocking probe ends the test
        yt = int((y - h) * TILES_PER_PX)
        collide = 0 <= yt < rows and not (own and yt == own_y) and BLOCKS_LEVEL[tiles[base + yt]]
        if not collide:
            yt = int((y - h // 2) * TILES_PER_PX)
            collide = (
                0 <= yt < rows and not (own and yt == own_y) and BLOCKS_LEVEL[tiles[base + yt]]
            )
        if not collide:
            yt = int(y * TILES_PER_PX)
            collide = (
                0 <= yt < rows and not (own and yt == own_y) and BLOCKS_LEVEL[tiles[base + yt]]
            )
        if not collide and self.avoid_cliffs and self.on_ground:
            # Red koopas turn at ledges: the cell below the leading edge must block.
            yt = int(y * TILES_PER_PX + 1)
            if not (0 <= yt < rows and BLOCKS_FALLING[tiles[base + yt]]):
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
        """move(0, ya): False (and snapped, on_ground set when falling) when blocked."""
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
            # feet probes at y + ya (solid only), then at y + ya + 1 (solid or platform)
            yt = int((y + ya) * TILES_PER_PX)
            collide = 0 <= yt < rows and (
                (not (xl == own_x and yt == own_y) and BLOCKS_LEVEL[tiles[bl + yt]])
                or (not (xr == own_x and yt == own_y) and BLOCKS_LEVEL[tiles[br + yt]])
            )
            if not collide:
                yt = int((y + ya + 1) * TILES_PER_PX)
                collide = 0 <= yt < rows and (
                    (not (xl == own_x and yt == own_y) and BLOCKS_FALLING[tiles[bl + yt]])
                    or (not (xr == own_x and yt == own_y) and BLOCKS_FALLING[tiles[br + yt]])
                )
            if collide:
                self.y = snap_onto(y)
                self.on_ground = True
                return False
        else:
            h = self.height
            yt = int((y + ya - h) * TILES_PER_PX)
            if 0 <= yt < rows:
                xm = own_x
                bm = ((xm if xm < cols else cols - 1) if xm >= 0 else 0) * rows
                if (
                    (yt != own_y and BLOCKS_RISING[tiles[bm + yt]])
                    or (not (xl == own_x and yt == own_y) and BLOCKS_RISING[tiles[bl + yt]])
                    or (not (xr == own_x and yt == own_y) and BLOCKS_RISING[tiles[br + yt]])
                ):
                    self.y = snap_under(y, h)
                    self.ya = 0.0
                    return False
        self.y = y + ya
        return True


class Enemy(Sprite):
    """Goombas, koopas and spikies, winged or not (Enemy.java).

    Walks at 1.75 px/tick and turns at walls; gravity ``ya = 0.85 ya + 2``; winged ones fall
    with ``ya = 0.95 ya + 0.6`` and hop with ``ya = -10`` on landing.  Red koopas turn at ledges.
    """

    __slots__ = ("winged", "no_fireball_death")
    IS_ENEMY = True

    def __init__(
        self, x: float = 0.0, y: float = 0.0, facing: int = 1, type_: str = "GOOMBA"
    ) -> None:
        super().__init__(x, y, type_)
        self.width = 4
        self.height = 24 if "KOOPA" in type_ else 12
        self.winged = self.type_value % 2 == 1
        self.avoid_cliffs = type_ in ("RED_KOOPA", "RED_KOOPA_WINGED")
        self.no_fireball_death = type_ in ("SPIKY", "SPIKY_WINGED")
        self.facing = facing if facing != 0 else 1

    def to_dict(self) -> dict[str, object]:
        d = super().to_dict()
        d["winged"] = self.winged
        return d

    def _copy_into(self, other: Sprite) -> None:
        super()._copy_into(other)
        o = cast(Enemy, other)
        o.winged = self.winged
        o.no_fireball_death = self.no_fireball_death

    def update(self) -> None:
        if not self.alive:
            return
        if self.xa > 2:
            self.facing = 1
        if self.xa < -2:
            self.facing = -1
        self.xa = self.facing * 1.75
        if not self._move_x(self.xa):
            self.facing = -self.facing
        self.on_ground = False
        self._move_y(self.ya)
        winged = self.winged
        self.ya *= FLOAT_DRAG if winged else FALL_DRAG
        self.xa *= INERTIA
        if not self.on_ground:
            self.ya += WINGED_GRAVITY if winged else WALKER_GRAVITY
        elif winged:
            self.ya = -10.0

    def collide_check(self) -> None:
        if not self.alive:
            return
        world = self.world
        mario = world.mario
        dx = mario.x - self.x
        dy = mario.y - self.y
        reach = self.width * 2 + 4
        if -reach < dx < reach and -self.height < dy < mario.height:
            if (
                self.type_value not in (8, 9, 11)  # spikies and piranhas cannot be stomped
                and mario.ya > 0
                and dy <= 0
                and (not mario.on_ground or not mario.was_on_ground)
            ):
                mario.stomp(self)
                if self.winged:
                    self.winged = False
                    self.ya = 0.0
                else:
                    t = self.type_value
                    if t == 6 or t == 7:
                        world.add_sprite(Shell(self.x, self.y, 1, self.initial_code))
                    elif t == 4 or t == 5:
                        world.add_sprite(Shell(self.x, self.y, 0, self.initial_code))
                    world.add_event("STOMP_KILL", t)
                    world.remove_sprite(self)
            else:
                world.add_event("HURT", self.type_value)
                mario.get_hurt()

    def shell_collide_check(self, shell: Shell) -> bool:
        if not self.alive:
            return False
        dx = shell.x - self.x
        dy = shell.y - self.y
        if -16 < dx < 16 and -self.height < dy < shell.height:
            self.xa = shell.facing * 2.0
            self.ya = -5.0
            self.world.add_event("SHELL_KILL", self.type_value)
            self.world.remove_sprite(self)
            return True
        return False

    def fireball_collide_check(self, fireball: Fireball) -> bool:
        if not self.alive:
            return False
        dx = fireball.x - self.x
        dy = fireball.y - self.y
        if -16 < dx < 16 and -self.height < dy < fireball.height:
            if self.no_fireball_death:
                return True  # spikies absorb the fireball
            self.xa = fireball.facing * 2.0
            self.ya = -5.0
            self.world.add_event("FIRE_KILL", self.type_value)
            self.world.remove_sprite(self)
            return True
        return False

    def bump_check(self, tx: int, ty: int) -> None:
        # An enemy standing on a bumped tile dies, with no kill event.
        if not self.alive:
            return
        if (
            self.x + self.width > tx * 16
            and self.x - self.width < tx * 16 + 16
            and ty == int((self.y - 1) * TILES_PER_PX)
        ):
            self.xa = -self.world.mario.facing * 2.0
            self.ya = -5.0
            self.world.remove_sprite(self)


class FlowerEnemy(Enemy):
    """The piranha plant of a ``T`` pipe (FlowerEnemy.java @ b0f01f22).

    It rises 1 px/tick to 20 px above its start, waits 40 ticks, sinks, waits 40 ticks and
    rises again only when Mario is more than 24 px away horizontally.
    """

    __slots__ = ("y_start", "wait_time")

    def __init__(self, x: float = 0.0, y: float = 0.0) -> None:
        super().__init__(x, y, 0, "ENEMY_FLOWER")
        self.winged = False
        self.no_fireball_death = False
        self.width = 2
        self.y_start = self.y
        self.ya = -1.0
        self.wait_time = 0

    def to_dict(self) -> dict[str, object]:
        return Sprite.to_dict(self)

    def _copy_into(self, other: Sprite) -> None:
        super()._copy_into(other)
        o = cast(FlowerEnemy, other)
        o.y_start = self.y_start
        o.wait_time = self.wait_time

    def update(self) -> None:
        if not self.alive:
            return
        if self.ya > 0:
            if self.y >= self.y_start:
                self.y = self.y_start
                xd = int(abs(self.world.mario.x - self.x))
                self.wait_time += 1
                if self.wait_time > 40 and xd > 24:
                    self.wait_time = 0
                    self.ya = -1.0
        elif self.ya < 0:
            if self.y_start - self.y > 20:
                self.y = self.y_start - 20
                self.wait_time += 1
                if self.wait_time > 40:
                    self.wait_time = 0
                    self.ya = 1.0
        self.y += self.ya


def spawn_enemy(sprite: str, tx: int, ty: int, facing: int) -> Enemy:
    """SpriteType.spawnSprite: the enemy of a spawn cell, placed in that cell."""
    if sprite == "ENEMY_FLOWER":
        return FlowerEnemy(tx * 16 + 17.0, ty * 16 + 18.0)
    return Enemy(tx * 16 + 8.0, ty * 16 + 15.0, facing, sprite)


class Shell(Sprite):
    """A koopa's shell (Shell.java): still (facing 0) or sliding at 11 px/tick.

    A sliding shell kills what it touches, bounces off walls and bumps the blocks it hits
    sideways.  It keeps its koopa's spawn code, so the koopa does not respawn while it exists.
    """

    __slots__ = ("shell_type",)

    def __init__(self, x: float = 0.0, y: float = 0.0, shell_type: int = 0, code: int = -1) -> None:
        super().__init__(x, y, "SHELL")
        self.width = 4
        self.height = 12
        self.facing = 0
        self.ya = -5.0
        self.shell_type = shell_type
        self.initial_code = code

    def _copy_into(self, other: Sprite) -> None:
        super()._copy_into(other)
        cast(Shell, other).shell_type = self.shell_type

    def update(self) -> None:
        if not self.alive:
            return
        if self.xa > 2:
            self.facing = 1
        if self.xa < -2:
            self.facing = -1
        self.xa = self.facing * 11.0
        if self.facing != 0:
            self.world.check_shell_collide(self)
        if not self._move_x(self.xa):
            self.facing = -self.facing
        self.on_ground = False
        self._move_y(self.ya)
        self.ya *= FALL_DRAG
        self.xa *= INERTIA
        if not self.on_ground:
            self.ya += WALKER_GRAVITY

    def _move_x(self, xa: float) -> bool:
        """A sliding shell's move(xa, 0): every blocking probe also bumps that tile (so a
        shell breaks bricks and empties ?-blocks it runs into)."""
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
        world = self.world
        level = world.level
        xt = int((x + xa + w if xa > 0 else x + xa - w) * TILES_PER_PX)
        own = xt == int(x * TILES_PER_PX)
        own_y = int(y * TILES_PER_PX)
        collide = False
        for py in (y - h, y - h // 2, y):  # all three probes, each may bump
            yt = int(py * TILES_PER_PX)
            if own and yt == own_y:
                continue
            if level.is_blocking(xt, yt, xa, 0):
                collide = True
                world.bump(xt, yt, True)
        if collide:
            if xa < 0:
                self.x = snap_left(x, w)
            else:
                self.x = snap_right(x, w)
            self.xa = 0.0
            return False
        self.x = x + xa
        return True

    def fireball_collide_check(self, fireball: Fireball) -> bool:
        if not self.alive:
            return False
        dx = fireball.x - self.x
        dy = fireball.y - self.y
        if -16 < dx < 16 and -self.height < dy < fireball.height:
            if self.facing != 0:
                return True  # a moving shell absorbs it
            self.xa = fireball.facing * 2.0
            self.ya = -5.0
            self.world.remove_sprite(self)
            return True
        return False

    def collide_check(self) -> None:
        if not self.alive:
            return
        world = self.world
        mario = world.mario
        dx = mario.x - self.x
        dy = mario.y - self.y
        if -16 < dx < 16 and -self.height < dy < mario.height:
            if mario.ya > 0 and dy <= 0 and (not mario.on_ground or not mario.was_on_ground):
                mario.stomp(self)
                if self.facing != 0:
                    self.xa = 0.0
                    self.facing = 0
                else:
                    self.facing = mario.facing
            elif self.facing != 0:
                world.add_event("HURT", self.type_value)
                mario.get_hurt()
            else:
                world.add_event("KICK", self.type_value)
                mario.kick(self)
                self.facing = mario.facing

    def bump_check(self, tx: int, ty: int) -> None:
        if not self.alive:
            return
        if (
            self.x + self.width > tx * 16
            and self.x - self.width < tx * 16 + 16
            and ty == int((self.y - 1) * TILES_PER_PX)
        ):
            self.facing = -self.world.mario.facing
            self.ya = -10.0

    def shell_collide_check(self, shell: Shell) -> bool:
        if not self.alive:
            return False
        dx = shell.x - self.x
        dy = shell.y - self.y
        if -16 < dx < 16 and -self.height < dy < shell.height:
            world = self.world
            world.add_event("SHELL_KILL", self.type_value)
            if self is not shell:
                world.remove_sprite(shell)
            world.remove_sprite(self)
            return True
        return False


class Fireball(Sprite):
    """Mario's fireball (Fireball.java): 8 px/tick, ``ya = 0.95 ya + 1.5``, bounces with
    ``ya = -10``, vanishes when it hits a wall."""

    __slots__ = ()

    def __init__(self, x: float = 0.0, y: float = 0.0, facing: int = 1) -> None:
        super().__init__(x, y, "FIREBALL")
        self.facing = facing
        self.ya = 4.0
        self.width = 4
        self.height = 8

    def update(self) -> None:
        if not self.alive:
            return
        if self.xa > 2:
            self.facing = 1
        if self.xa < -2:
            self.facing = -1
        self.xa = self.facing * 8.0
        world = self.world
        world.check_fireball_collide(self)
        if not self._move_x(self.xa):
            world.remove_sprite(self)
            return
        self.on_ground = False
        self._move_y(self.ya)
        if self.on_ground:
            self.ya = -10.0
        self.ya *= FLOAT_DRAG
        self.xa *= INERTIA
        if not self.on_ground:
            self.ya += FIREBALL_GRAVITY


class BulletBill(Sprite):
    """A cannon's bullet (BulletBill.java): flies straight at 4 px/tick, no gravity."""

    __slots__ = ()
    IS_ENEMY = True

    def __init__(self, x: float = 0.0, y: float = 0.0, facing: int = 1) -> None:
        super().__init__(x, y, "BULLET_BILL")
        self.width = 4
        self.height = 12
        self.ya = -5.0
        self.facing = facing

    def update(self) -> None:
        if not self.alive:
            return
        self.xa = self.facing * 4.0
        self.x += self.xa

    def collide_check(self) -> None:
        if not self.alive:
            return
        world = self.world
        mario = world.mario
        dx = mario.x - self.x
        dy = mario.y - self.y
        if -16 < dx < 16 and -self.height < dy < mario.height:
            if mario.ya > 0 and dy <= 0 and (not mario.on_ground or not mario.was_on_ground):
                mario.stomp(self)
                world.remove_sprite(self)  # no kill event in framework A
            else:
                world.add_event("HURT", self.type_value)
                mario.get_hurt()

    def fireball_collide_check(self, fireball: Fireball) -> bool:
        if not self.alive:
            return False
        dx = fireball.x - self.x
        dy = fireball.y - self.y
        return -16 < dx < 16 and -self.height < dy < fireball.height

    def shell_collide_check(self, shell: Shell) -> bool:
        if not self.alive:
            return False
        dx = shell.x - self.x
        dy = shell.y - self.y
        if -16 < dx < 16 and -self.height < dy < shell.height:
            self.world.add_event("SHELL_KILL", self.type_value)
            self.world.remove_sprite(self)
            return True
        return False


class Mushroom(Sprite):
    """The mushroom of a special block (Mushroom.java): rises 9 px, then walks at 1.75 px/tick.
    Small Mario becomes large; a large one gets a coin."""

    __slots__ = ("life",)

    def __init__(self, x: float = 0.0, y: float = 0.0, type_: str = "MUSHROOM") -> None:
        super().__init__(x, y, type_)
        self.width = 4
        self.height = 12
        self.facing = 1
        self.life = 0

    def _copy_into(self, other: Sprite) -> None:
        super()._copy_into(other)
        cast(Mushroom, other).life = self.life

    def update(self) -> None:
        if not self.alive:
            return
        if self.life < 9:
            self.y -= 1
            self.life += 1
            return
        if self.xa > 2:
            self.facing = 1
        if self.xa < -2:
            self.facing = -1
        self.xa = self.facing * 1.75
        if not self._move_x(self.xa):
            self.facing = -self.facing
        self.on_ground = False
        self._move_y(self.ya)
        self.ya *= FALL_DRAG
        self.xa *= INERTIA
        if not self.on_ground:
            self.ya += WALKER_GRAVITY

    def _collect(self) -> None:
        self.world.mario.get_mushroom()

    def collide_check(self) -> None:
        if not self.alive:
            return
        world = self.world
        mario = world.mario
        dx = mario.x - self.x
        dy = mario.y - self.y
        if -16 < dx < 16 and -self.height < dy < mario.height:
            world.add_event("COLLECT", self.type_value)
            self._collect()
            world.remove_sprite(self)

    def bump_check(self, tx: int, ty: int) -> None:
        if not self.alive:
            return
        if (
            self.x + self.width > tx * 16
            and self.x - self.width < tx * 16 + 16
            and ty == int((self.y - 1) * TILES_PER_PX)
        ):
            self.facing = -self.world.mario.facing
            self.ya = -10.0


class LifeMushroom(Mushroom):
    """The 1-up mushroom (LifeMushroom.java): moves like a mushroom, gives a life."""

    __slots__ = ()

    def __init__(self, x: float = 0.0, y: float = 0.0) -> None:
        super().__init__(x, y, "LIFE_MUSHROOM")

    def _collect(self) -> None:
        self.world.mario.collect_1up()


class FireFlower(Sprite):
    """The fire flower of a special block (FireFlower.java): rises 8 px and stays.  Large
    Mario gets fire; a fire Mario gets a coin."""

    __slots__ = ("life",)

    def __init__(self, x: float = 0.0, y: float = 0.0) -> None:
        super().__init__(x, y, "FIRE_FLOWER")
        self.width = 4
        self.height = 12
        self.facing = 1
        self.life = 0

    def _copy_into(self, other: Sprite) -> None:
        super()._copy_into(other)
        cast(FireFlower, other).life = self.life

    def update(self) -> None:
        self.life += 1
        if self.life < 9:
            self.y -= 1

    def collide_check(self) -> None:
        world = self.world
        mario = world.mario
        dx = mario.x - self.x
        dy = mario.y - self.y
        if -16 < dx < 16 and -self.height < dy < mario.height:
            world.add_event("COLLECT", self.type_value)
            mario.get_flower()
            world.remove_sprite(self)
