"""Tiles of the platformer: the ASCII legend, tile ids, tile features and the tile map.

Everything here follows the Mario AI Framework (source A, ``amidos2006/Mario-AI-Framework`` @
b0f01f22): ``engine/core/MarioLevel.java`` (how an ASCII level becomes tile ids and enemy spawn
cells, including the auto-tiling of pipes, platforms and cannons and the flag pole written into
the exit column) and ``engine/helper/TileFeature.java`` (what each tile id does).  MECHANICS.md
section 6 lists the same legend.

The tile map is column-major (``tiles[x * height + y]``), like the framework's
``int[x][y]``, in a ``bytearray`` (every tile id is below 64).
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any, ClassVar, Final, NamedTuple, cast

from btc.errors import BTError

__all__ = [
    "BLOCK_UPPER",
    "BLOCK_ALL",
    "BLOCK_LOWER",
    "SPECIAL",
    "LIFE",
    "BUMPABLE",
    "BREAKABLE",
    "PICKABLE",
    "ANIMATED",
    "SPAWNER",
    "FEATURE_NAMES",
    "FEATURES",
    "LEGEND",
    "LegendEntry",
    "ENEMY_CHARS",
    "SPRITE_VALUES",
    "TILE_SIZE",
    "TILES_PER_PX",
    "MOVE_STEP",
    "Level",
    "SpawnCell",
    "tile_features",
    "split_level_text",
]

TILE_SIZE: Final = 16
#: ``int(v * TILES_PER_PX)`` is the tile column or row of a coordinate v in px, the framework's
#: ``(int) (v / 16)``: 0.0625 = 1/16 is a power of two, so the product is the exact quotient.
TILES_PER_PX: Final = 0.0625
#: move() splits a motion into steps of at most 8 px, so no tile is jumped over (the framework's
#: ``while (xa > 8) { if (!move(8, 0)) return false; xa -= 8; }`` in MarioSprite subclasses and
#: Mario.java).
MOVE_STEP: Final = 8.0

# Tile feature bits (TileFeature.java, same order).
BLOCK_UPPER: Final = 1  # solid only to something moving up into it (invisible blocks)
BLOCK_ALL: Final = 2  # solid
BLOCK_LOWER: Final = 4  # solid only to something moving down onto it (jump-through platforms)
SPECIAL: Final = 8  # holds a mushroom (small Mario) or a fire flower (large Mario)
LIFE: Final = 16  # holds a 1-up mushroom
BUMPABLE: Final = 32  # bumping it from below gives its content and turns it into a used block (14)
BREAKABLE: Final = 64  # a normal brick: a large Mario breaks it
PICKABLE: Final = 128  # a coin: collected on touch
ANIMATED: Final = 256
SPAWNER: Final = 512  # a cannon head: fires bullet bills

FEATURE_NAMES = {
    BLOCK_UPPER: "BLOCK_UPPER",
    BLOCK_ALL: "BLOCK_ALL",
    BLOCK_LOWER: "BLOCK_LOWER",
    SPECIAL: "SPECIAL",
    LIFE: "LIFE",
    BUMPABLE: "BUMPABLE",
    BREAKABLE: "BREAKABLE",
    PICKABLE: "PICKABLE",
    ANIMATED: "ANIMATED",
    SPAWNER: "SPAWNER",
}


def _feature_table() -> tuple[int, ...]:
    table = [0] * 256
    for tile in (1, 2, 14, 18, 19, 20, 21, 4, 5, 52, 53):
        table[tile] = BLOCK_ALL
    for tile in (43, 44, 45, 46):
        table[tile] = BLOCK_LOWER
    table[48] = BLOCK_UPPER | LIFE | BUMPABLE
    table[49] = BUMPABLE | BLOCK_UPPER
    table[3] = BLOCK_ALL | SPAWNER
    table[8] = BLOCK_ALL | SPECIAL | BUMPABLE | ANIMATED
    table[11] = BLOCK_ALL | BUMPABLE | ANIMATED
    table[6] = BLOCK_ALL | BREAKABLE
    table[7] = BLOCK_ALL | BUMPABLE
    table[15] = PICKABLE | ANIMATED
    table[50] = BLOCK_ALL | SPECIAL | BUMPABLE
    table[51] = BLOCK_ALL | LIFE | BUMPABLE
    return tuple(table)


#: Feature bits of every tile id (index = tile id), as ``TileFeature.getTileType``.
FEATURES: tuple[int, ...] = _feature_table()

# Blocking tables by the sign of the vertical speed (MarioLevel.isBlocking): ya < 0 also meets
# BLOCK_UPPER tiles, ya > 0 also BLOCK_LOWER tiles.  bytes for fast indexing.
BLOCKS_LEVEL: Final = bytes(1 if f & BLOCK_ALL else 0 for f in FEATURES)
BLOCKS_RISING: Final = bytes(1 if f & (BLOCK_ALL | BLOCK_UPPER) else 0 for f in FEATURES)
BLOCKS_FALLING: Final = bytes(1 if f & (BLOCK_ALL | BLOCK_LOWER) else 0 for f in FEATURES)
IS_PICKABLE: Final = bytes(1 if f & PICKABLE else 0 for f in FEATURES)


def tile_features(tile: int) -> frozenset[str]:
    """The feature names of a tile id, e.g. ``tile_features(8)`` -> BLOCK_ALL, SPECIAL, ..."""
    bits = FEATURES[tile] if 0 <= tile < len(FEATURES) else 0
    return frozenset(name for bit, name in FEATURE_NAMES.items() if bits & bit)


# Sprite type values (engine/helper/SpriteType.java).
SPRITE_VALUES: dict[str, int] = {
    "MARIO": -31,
    "GOOMBA": 2,
    "GOOMBA_WINGED": 3,
    "RED_KOOPA": 4,
    "RED_KOOPA_WINGED": 5,
    "GREEN_KOOPA": 6,
    "GREEN_KOOPA_WINGED": 7,
    "SPIKY": 8,
    "SPIKY_WINGED": 9,
    "BULLET_BILL": 10,
    "ENEMY_FLOWER": 11,
    "MUSHROOM": 12,
    "FIRE_FLOWER": 13,
    "SHELL": 14,
    "LIFE_MUSHROOM": 15,
    "FIREBALL": 16,
}


class LegendEntry(NamedTuple):
    """One character of the ASCII format.

    ``tile`` is the tile id the character writes (the base id for auto-tiled pieces: pipes
    18-21 or 52/53, platforms 43-46, cannons 3-5), ``None`` when it writes none.  ``sprite`` is
    the enemy spawned from that cell (a SpriteType name) or ``None``.  ``coins`` is what the
    tile adds to the level's coin count (``MarioLevel`` counts ``Q``, ``!``, ``2``, ``C``, ``o``).
    ``auto_tiled`` characters get their tile id from their neighbours (:func:`_auto_tile`).
    """

    char: str
    tile: int | None
    sprite: str | None
    meaning: str
    coins: int = 0
    auto_tiled: bool = False


def _legend() -> dict[str, LegendEntry]:
    rows: list[tuple[Any, ...]] = [
        ("-", 0, None, "empty"),
        ("M", None, None, "Mario start"),
        ("F", None, None, "finish column (flag pole)"),
        ("X", 1, None, "ground"),
        ("#", 2, None, "pyramid block"),
        ("S", 6, None, "normal brick (breakable when large)"),
        ("C", 7, None, "coin brick", 1, False),
        ("U", 50, None, "mushroom brick"),
        ("L", 51, None, "1-up brick"),
        ("?", 8, None, "special ?-block (mushroom or flower)"),
        ("@", 8, None, "special ?-block (mushroom or flower)"),
        ("Q", 11, None, "coin ?-block", 1, False),
        ("!", 11, None, "coin ?-block", 1, False),
        ("1", 48, None, "invisible 1-up block"),
        ("2", 49, None, "invisible coin block", 1, False),
        ("D", 14, None, "used block"),
        ("o", 15, None, "coin", 1, False),
        ("t", 18, None, "pipe (auto-tiled)", 0, True),
        ("T", 18, "ENEMY_FLOWER", "pipe with a piranha plant (auto-tiled)", 0, True),
        ("<", 18, None, "pipe top left"),
        (">", 19, None, "pipe top right"),
        ("[", 20, None, "pipe body left"),
        ("]", 21, None, "pipe body right"),
        ("*", 3, None, "bullet bill cannon column (auto-tiled; the top is the head)", 0, True),
        ("B", 3, None, "bullet bill cannon head"),
        ("b", 4, None, "bullet bill cannon neck/body", 0, True),
        ("%", 43, None, "jump-through platform (auto-tiled)", 0, True),
        ("|", 47, None, "background under a platform"),
        ("g", None, "GOOMBA", "goomba"),
        ("E", None, "GOOMBA", "goomba"),
        ("G", None, "GOOMBA_WINGED", "winged goomba"),
        ("k", None, "GREEN_KOOPA", "green koopa"),
        ("K", None, "GREEN_KOOPA_WINGED", "winged green koopa"),
        ("r", None, "RED_KOOPA", "red koopa"),
        ("R", None, "RED_KOOPA_WINGED", "winged red koopa"),
        ("y", None, "SPIKY", "spiky"),
        ("Y", None, "SPIKY_WINGED", "winged spiky"),
    ]
    return {row[0]: LegendEntry(*row) for row in rows}


#: Every character the framework's ``MarioLevel`` gives a meaning.  Any other character is
#: read as empty by the framework.
LEGEND: dict[str, LegendEntry] = _legend()

#: Enemy spawn characters -> SpriteType name (the piranha comes from ``T``).
ENEMY_CHARS: dict[str, str] = {
    c: e.sprite for c, e in LEGEND.items() if e.sprite is not None and c != "T"
}

# Characters that count as ground when the start or exit has to be found without M / F
# (MarioLevel.isSolid).
_SOLID_CHARS = frozenset("X#@!BCQ<>[]?SUD%tT")

_LINE_BREAK = re.compile(r"\r?\n")


def split_level_text(text: str) -> list[str]:
    """Split a level file's text into rows as Java's ``split("\\r?\\n")`` does (trailing empty
    rows dropped)."""
    rows = _LINE_BREAK.split(text)
    while rows and rows[-1] == "":
        rows.pop()
    return rows


def _char(rows: Sequence[str], x: int, y: int) -> str:
    row = rows[y]
    return row[x] if 0 <= x < len(row) else ""


def _auto_tile(c: str, rows: Sequence[str], x: int, y: int, tiles: bytearray) -> int:
    """The tile id of an auto-tiled character at (x, y), from its neighbours (MarioLevel's
    constructor): platforms ``%`` by their left and right neighbours, cannons ``*`` and ``b`` by
    the cells above, pipes ``t``/``T`` by the pipe left of them (already written to ``tiles``,
    the map being read row by row) and above."""
    row = rows[y]
    if c == "%":
        index = 0
        if x > 0 and _char(rows, x - 1, y) == "%":
            index += 2
        if x < len(rows[0]) - 1 and _char(rows, x + 1, y) == "%":
            index += 1
        return 43 + index
    if c == "*":
        index = 0
        if y > 0 and _char(rows, x, y - 1) == "*":
            index += 1
        if y > 1 and _char(rows, x, y - 2) == "*":
            index += 1
        return 3 + index
    if c == "b":
        return 5 if y > 1 and _char(rows, x, y - 2) == "B" else 4
    # t, T: a pipe with no pipe left or right of it is a 1-wide pipe (52/53).
    index = 0
    single = (
        x < len(row) - 1
        and _char(rows, x + 1, y).lower() != "t"
        and x > 0
        and _char(rows, x - 1, y).lower() != "t"
    )
    if x > 0 and tiles[(x - 1) * len(rows) + y] in (18, 20):
        index += 1
    if y > 0 and _char(rows, x, y - 1).lower() == "t":
        index += 1 if single else 2
    return 52 + index if single else 18 + index


class SpawnCell:
    """An enemy spawn cell: where, what, its sprite code and the last tick it was in view."""

    __slots__ = ("x", "y", "sprite", "code", "last_seen")

    def __init__(self, x: int = 0, y: int = 0, sprite: str = "", code: int = 0) -> None:
        self.x = x
        self.y = y
        self.sprite = sprite
        self.code = code
        self.last_seen = -40  # MarioLevel.lastSpawnTime starts at -40


class Level:
    """The tile map of one world, parsed from ASCII rows exactly as ``MarioLevel`` does.

    ``tiles`` is mutable (bricks break, blocks get used, coins vanish).  ``spawns[x]`` lists the
    enemy spawn cells of column x, top to bottom; ``cannons[x]`` the rows of its cannon heads.
    """

    __slots__ = (
        "tile_width",
        "tile_height",
        "width",
        "height",
        "tiles",
        "mario_tile",
        "exit_tile",
        "spawns",
        "spawn_columns",
        "cannons",
        "total_coins",
    )

    tile_width: int
    tile_height: int
    width: int
    height: int
    tiles: bytearray
    mario_tile: tuple[int, int]
    exit_tile: tuple[int, int]
    spawns: list[list[SpawnCell]]
    spawn_columns: list[int]
    cannons: list[list[int]]
    total_coins: int

    def __init__(self, rows: Sequence[str] | None = None, filename: str | None = None) -> None:
        if rows is None:
            # An empty 0 x 0 map, filled in by copy() (and by copy/pickle of a compiled Level,
            # whose instances can only be made through __init__).
            self.tile_width = self.tile_height = self.width = self.height = 0
            self.tiles = bytearray()
            self.mario_tile = self.exit_tile = (0, 0)
            self.spawns = []
            self.spawn_columns = []
            self.cannons = []
            self.total_coins = 0
            return
        rows = [r[:-1] if r.endswith("\r") else r for r in rows]
        if not rows or not "".join(rows).strip():
            raise BTError("the level is empty", filename=filename)
        w = len(rows[0])
        h = len(rows)
        for y, row in enumerate(rows):
            if len(row) > w:
                raise BTError(
                    f"row {y + 1} is {len(row)} characters long, longer than the first row ({w})",
                    filename=filename,
                    line=y + 1,
                    column=w + 1,
                )
        self.tile_width = w
        self.tile_height = h
        self.width = w * TILE_SIZE
        self.height = h * TILE_SIZE
        tiles = bytearray(w * h)
        self.tiles = tiles
        sprites: dict[tuple[int, int], str] = {}
        mario = exit_ = None
        coins = 0

        for y, row in enumerate(rows):
            for x, c in enumerate(row):
                entry = LEGEND.get(c)
                if entry is None:
                    continue  # MarioLevel reads an unknown character as empty
                if c == "M":
                    mario = (x, y)
                elif c == "F":
                    exit_ = (x, y)
                elif entry.tile is None:  # an enemy's spawn cell
                    sprites[x, y] = cast(str, entry.sprite)
                else:
                    coins += entry.coins
                    tile = entry.tile
                    if entry.auto_tiled:
                        tile = _auto_tile(c, rows, x, y, tiles)
                        if c == "T" and tile == 18:
                            # the piranha lives in the top-left cell of a 2-wide pipe only
                            sprites[x, y] = "ENEMY_FLOWER"
                    tiles[x * h + y] = tile

        if mario is None:
            mario = (0, self._first_floor(rows, 0))
        if exit_ is None:
            exit_ = (w - 1, self._first_floor(rows, w - 1))
        ex, ey = exit_
        top = max(1, ey - 11)
        if h > top:
            for y in range(ey, top, -1):
                tiles[ex * h + y] = 40  # flag pole: passable
            tiles[ex * h + top] = 39
        self.mario_tile = mario
        self.exit_tile = exit_
        self.total_coins = coins

        self.spawns = [[] for _ in range(w)]
        for (x, y), sprite in sorted(sprites.items()):
            code = (x * h + y) * 32 + SPRITE_VALUES[sprite]
            self.spawns[x].append(SpawnCell(x, y, sprite, code))
        self.spawn_columns = [x for x in range(w) if self.spawns[x]]
        self.cannons = [
            [y for y in range(h) if FEATURES[tiles[x * h + y]] & SPAWNER] for x in range(w)
        ]

    _cache: ClassVar[dict[tuple[str, ...], Level]] = {}

    @classmethod
    def cached(cls, rows: Sequence[str], filename: str | None = None) -> Level:
        """A fresh copy of the level parsed from ``rows``; the parse is cached, since
        learners replay the same level many times."""
        key = tuple(rows)
        template = cls._cache.get(key)
        if template is None:
            template = cls(list(rows), filename=filename)
            if len(cls._cache) >= 512:  # a learner's level set (e.g. gen.yaml@1-300)
                cls._cache.clear()
            cls._cache[key] = template
        return template.copy()

    def copy(self) -> Level:
        """A copy with its own tiles and spawn cells (the rest never changes)."""
        return self._copy(False)

    def clone(self) -> Level:
        """An independent copy in the same state: its own tiles and spawn cells, with the
        cells' last-seen ticks (a running world's copy, World.__deepcopy__)."""
        return self._copy(True)

    def _copy(self, seen: bool) -> Level:
        other = Level()
        other.tile_width = self.tile_width
        other.tile_height = self.tile_height
        other.width = self.width
        other.height = self.height
        other.mario_tile = self.mario_tile
        other.exit_tile = self.exit_tile
        other.spawn_columns = self.spawn_columns
        other.cannons = self.cannons
        other.total_coins = self.total_coins
        other.tiles = bytearray(self.tiles)
        # The column lists are never changed after parsing, so the empty ones are shared.
        spawns = list(self.spawns)
        for x in self.spawn_columns:
            column = []
            for c in spawns[x]:
                cell = SpawnCell(c.x, c.y, c.sprite, c.code)
                if seen:
                    cell.last_seen = c.last_seen
                column.append(cell)
            spawns[x] = column
        other.spawns = spawns
        return other

    @staticmethod
    def _first_floor(rows: list[str], x: int) -> int:
        """MarioLevel.findFirstFloor: the first non-solid row above the lowest solid run."""
        skip = True
        for i in range(len(rows) - 1, -1, -1):
            row = rows[i]
            c = row[x] if x < len(row) else ""
            if c and c in _SOLID_CHARS:
                skip = False
                continue
            if not skip:
                return i
        return -1

    def get_block(self, x: int, y: int) -> int:
        """The tile id at (x, y); x is clamped to the map, rows outside it are empty."""
        h = self.tile_height
        if y < 0 or y >= h:
            return 0
        if x < 0:
            x = 0
        elif x >= self.tile_width:
            x = self.tile_width - 1
        return self.tiles[x * h + y]

    def set_block(self, x: int, y: int, tile: int) -> None:
        """Write a tile id; writes outside the map are ignored (as in the framework)."""
        if 0 <= x < self.tile_width and 0 <= y < self.tile_height:
            self.tiles[x * self.tile_height + y] = tile

    def is_blocking(self, x: int, y: int, xa: float, ya: float) -> bool:
        """MarioLevel.isBlocking: solid, or blocks-up when rising, or blocks-down when falling."""
        h = self.tile_height
        if y < 0 or y >= h:
            return False
        if x < 0:
            x = 0
        elif x >= self.tile_width:
            x = self.tile_width - 1
        t = self.tiles[x * h + y]
        if ya < 0:
            return BLOCKS_RISING[t] == 1
        if ya > 0:
            return BLOCKS_FALLING[t] == 1
        return BLOCKS_LEVEL[t] == 1

    def features(self, x: int, y: int) -> int:
        """Feature bits of the tile at (x, y) (clamped like :meth:`get_block`)."""
        return FEATURES[self.get_block(x, y)]
