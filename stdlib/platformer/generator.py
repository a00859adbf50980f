"""A seeded level generator in the manner of the framework's ``notch`` generator.

MECHANICS.md section 7a describes Notch's generator: a safe start of 10-14 tiles, then zones
picked with odds straight 20, hill-straight 10, tubes 2 + d, jump (gap) 2d, cannons
max(0, 5d - 10); every zone floor is ``height - 1 - rand(4)``; enemies stand on "enemy lines"
with probability (d + 1)/35 per column.  This version keeps those odds and sizes but is always
valid, which Notch's is not (it throws for some seeds, section 7a "bug"):

- 16 rows; Mario's start ``M`` on a safe flat start; a finish column ``F`` on a flat end;
- floors never step up by more than 3 tiles (a full jump rises 4.16 tiles, section 2), pipes are
  at most 3 tall, gaps at most 3 wide (a walking jump spans 5.4 tiles);
- every option can be switched off: ``enemies`` (none | walking | flying | mixed), ``gaps``,
  ``pipes`` (pipes, piranhas and cannons), ``blocks`` (bricks, ?-blocks, stairs, platforms),
  ``coins``.

The same arguments give the same level (``random.Random(seed)``, one draw sequence).
"""

from __future__ import annotations

import random

__all__ = ["generate", "ENEMY_SETS", "MIN_LENGTH", "MAX_LENGTH", "MAX_DIFFICULTY", "HEIGHT"]

HEIGHT = 16
MIN_LENGTH = 40
MAX_LENGTH = 10_000
MAX_DIFFICULTY = 4
ENEMY_SETS = ("none", "walking", "flying", "mixed")

_START = (10, 14)  # the safe start, MECHANICS 7a
_END = 12  # flat columns at the end; the finish stands 4 columns before the last


def generate(
    seed: int = 0,
    length: int = 150,
    difficulty: int = 1,
    enemies: str = "walking",
    gaps: bool = False,
    pipes: bool = True,
    blocks: bool = True,
    coins: bool = True,
) -> list[str]:
    """The rows (top first) of a ``length`` x 16 level in the framework's ASCII format."""
    if not MIN_LENGTH <= length <= MAX_LENGTH:
        raise ValueError(f"length must be between {MIN_LENGTH} and {MAX_LENGTH}")
    if not 0 <= difficulty <= MAX_DIFFICULTY:
        raise ValueError(f"difficulty must be between 0 and {MAX_DIFFICULTY}")
    if enemies not in ENEMY_SETS:
        raise ValueError(f"enemies must be one of {ENEMY_SETS}")
    return _Builder(
        random.Random(seed), length, difficulty, enemies, gaps, pipes, blocks, coins
    ).build()


class _Builder:
    def __init__(self, rng, length, difficulty, enemies, gaps, pipes, blocks, coins):
        self.rng = rng
        self.length = length
        self.d = difficulty
        self.enemies = enemies
        self.gaps = gaps
        self.pipes = pipes
        self.blocks = blocks
        self.coins = coins
        self.grid = [["-"] * length for _ in range(HEIGHT)]
        self.floor = HEIGHT - 1  # row of the ground's top of the previous zone

    # -- cells ---------------------------------------------------------------------------------

    def put(self, x: int, y: int, ch: str) -> None:
        if 0 <= x < self.length and 0 <= y < HEIGHT:
            self.grid[y][x] = ch

    def ground(self, x0: int, x1: int, floor: int) -> None:
        for x in range(x0, x1):
            for y in range(floor, HEIGHT):
                self.put(x, y, "X")

    def new_floor(self) -> int:
        """A zone floor ``height - 1 - rand(4)`` (MECHANICS 7a), at most 3 above the last one."""
        floor = HEIGHT - 1 - self.rng.randrange(4)
        return max(floor, self.floor - 3)

    # -- the level -----------------------------------------------------------------------------

    def build(self) -> list[str]:
        rng = self.rng
        start = rng.randint(*_START)
        self.floor = HEIGHT - 1 - rng.randrange(4)
        self.ground(0, start, self.floor)
        self.put(2, self.floor - 1, "M")
        x = start
        end = self.length - _END
        odds = self.zone_odds()
        while x < end:
            kind = _pick(rng, odds)
            x += getattr(self, "zone_" + kind)(x, end - x)
        self.floor = self.new_floor() if x == end else self.floor
        self.ground(end, self.length, self.floor)
        self.put(self.length - 4, self.floor - 1, "F")
        return ["".join(row) for row in self.grid]

    def zone_odds(self) -> list[tuple[str, int]]:
        d = self.d
        odds = [("straight", 20)]
        if self.blocks:
            odds.append(("hill", 10))
        if self.pipes:
            odds.append(("tubes", 2 + d))
            if self.enemies != "none" and d >= 3:
                odds.append(("cannons", 5 * d - 10))
        if self.gaps:
            odds.append(("jump", 2 * max(d, 1)))  # gaps asked for at d = 0 still appear
        return odds

    def zone_straight(self, x0: int, room: int) -> int:
        rng = self.rng
        n = min(room, rng.randint(2, 11))
        self.floor = self.new_floor()
        self.ground(x0, x0 + n, self.floor)
        if n > 5:
            self.decorate(x0, x0 + n, self.floor)
        return n

    def zone_hill(self, x0: int, room: int) -> int:
        """Stacked jump-through platforms (``%`` top, ``|`` body) over a straight floor."""
        rng = self.rng
        n = min(room, rng.randint(10, 19))
        self.floor = self.new_floor()
        self.ground(x0, x0 + n, self.floor)
        top = self.floor
        for _ in range(rng.randint(1, 2)):
            top -= rng.randint(2, 4)  # each 2-4 rows above the last, MECHANICS 7a
            if top < 4 or n < 5:
                break
            w = rng.randint(3, min(7, n - 2))
            left = x0 + 1 + rng.randrange(max(1, n - w - 1))
            for x in range(left, left + w):
                if self.grid[top][x] != "-":
                    continue
                self.put(x, top, "%")
                for y in range(top + 1, self.floor):
                    if self.grid[y][x] == "-":
                        self.put(x, y, "|")
            self.enemy_line(left, left + w, top)
        return n

    def zone_tubes(self, x0: int, room: int) -> int:
        """2-wide pipes, 2-3 tall, every 3-6 tiles; a piranha with probability (d + 1)/11."""
        rng = self.rng
        n = min(room, rng.randint(5, 14))
        self.floor = self.new_floor()
        self.ground(x0, x0 + n, self.floor)
        x = x0 + rng.randint(1, 3)
        while x + 2 < x0 + n:
            height = rng.randint(2, 3)
            piranha = self.enemies != "none" and rng.random() < (self.d + 1) / 11
            for dx in range(2):
                for y in range(self.floor - height, self.floor):
                    self.put(x + dx, y, "T" if piranha else "t")
            x += rng.randint(3, 6) + 2
        return n

    def zone_cannons(self, x0: int, room: int) -> int:
        """A cannon every 2-5 tiles, 1-3 tall (``B`` head over ``b`` body)."""
        rng = self.rng
        n = min(room, rng.randint(2, 11))
        self.floor = self.new_floor()
        self.ground(x0, x0 + n, self.floor)
        x = x0 + rng.randint(1, 2)
        while x < x0 + n - 1:
            height = rng.randint(1, 3)
            self.put(x, self.floor - height, "B")
            for y in range(self.floor - height + 1, self.floor):
                self.put(x, y, "b")
            x += rng.randint(2, 5)
        return n

    def zone_jump(self, x0: int, room: int) -> int:
        """Ground of 2-5 tiles, a gap of 2-3, ground of 2-5; 1 in 3 with stairs by the gap."""
        rng = self.rng
        before, gap, after = rng.randint(2, 5), rng.randint(2, 3), rng.randint(2, 5)
        n = before + gap + after
        if n > room:
            return self.zone_straight(x0, room)
        self.floor = self.new_floor()
        self.ground(x0, x0 + before, self.floor)
        self.ground(x0 + before + gap, x0 + n, self.floor)
        if self.blocks and rng.randrange(3) == 0:
            for i in range(min(before, 3)):  # steps up to the edge
                for y in range(self.floor - 1 - i, self.floor):
                    self.put(x0 + before - min(before, 3) + i, y, "#")
        return n

    # -- decoration ----------------------------------------------------------------------------

    def decorate(self, x0: int, x1: int, floor: int) -> None:
        """An enemy line, a coin row 2 above the floor, a brick/coin row 4 above (7a)."""
        rng = self.rng
        self.enemy_line(x0 + 1, x1 - 1, floor)
        if self.coins and rng.randrange(3) == 0:
            y = floor - 2 - rng.randrange(2)
            for x in range(x0 + 1 + rng.randrange(2), x1 - 1 - rng.randrange(2)):
                self.put(x, y, "o")
        if self.blocks and rng.randrange(2) == 0:
            y = floor - 4
            for x in range(x0 + 1 + rng.randrange(2), x1 - 1 - rng.randrange(2)):
                r = rng.randrange(8)
                ch = "S" if r < 5 else "C" if r == 5 else "?" if r == 6 else "Q"
                if self.grid[y][x] == "-":
                    self.put(x, y, ch)

    def enemy_line(self, x0: int, x1: int, floor: int) -> None:
        """Each column gets an enemy with probability (d + 1)/35, standing on ``floor``."""
        if self.enemies == "none":
            return
        rng = self.rng
        for x in range(x0, x1):
            if rng.random() < (self.d + 1) / 35 and self.grid[floor - 1][x] == "-":
                self.put(x, floor - 1, self.enemy_kind())

    def enemy_kind(self) -> str:
        """Goombas at d = 0, koopas from d = 1, spikies from d = 3 (``mixed`` only)."""
        rng = self.rng
        kinds = "g" if self.d == 0 else "gkr"
        if self.enemies == "mixed" and self.d >= 3:
            kinds += "y"
        kind = rng.choice(kinds)
        winged = self.enemies == "flying" or (
            self.enemies == "mixed" and rng.random() < max(self.d, 1) / 10
        )
        return kind.upper() if winged else kind


def _pick(rng: random.Random, odds: list[tuple[str, int]]) -> str:
    total = sum(w for _, w in odds)
    r = rng.randrange(total)
    for name, weight in odds:
        if r < weight:
            return name
        r -= weight
    raise AssertionError("unreachable")
