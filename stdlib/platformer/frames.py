"""Pictures of an episode: GIF animations (Pillow) and ASCII frames for the terminal.

A :class:`FrameRecorder` is an ``on_tick`` callback for
:func:`~btc.stdlib.platformer.episode.run_episode`: every ``step`` ticks it draws the camera's
view of the world (tiles, Mario, enemies, fireballs, items) with the keys the tree pressed and
keeps the frame.  The camera follows Mario as the framework's does (camera x = mario.x - half the
view, clamped to the level; MECHANICS.md section 1); the view is 20 x 16 tiles, B's screen width.
"""

from __future__ import annotations

import io
import os

from btc.stdlib.platformer.engine import GAME_RUNNING
from btc.stdlib.platformer.tiles import TILE_SIZE

from btc.files import write_atomic

__all__ = ["FrameRecorder", "ascii_frame", "draw_frame", "save_gif", "VIEW_TILES"]

VIEW_TILES = 20  # columns shown (B's 320 px screen)
_BAR = 14  # px of the text bar above the picture

# -- colours (a fixed palette, shared by every frame of a GIF) ----------------------------------

_PALETTE = {
    "sky": (107, 140, 255),
    "ground": (160, 82, 45),
    "pyramid": (120, 60, 30),
    "brick": (200, 76, 12),
    "question": (252, 188, 60),
    "used": (150, 110, 70),
    "coin": (255, 215, 0),
    "pipe": (0, 168, 0),
    "pipe_dark": (0, 110, 0),
    "cannon": (60, 60, 60),
    "platform": (230, 160, 90),
    "hill": (130, 170, 255),
    "pole": (230, 230, 230),
    "mario": (228, 0, 40),
    "mario_fire": (255, 255, 255),
    "skin": (252, 188, 140),
    "goomba": (140, 70, 20),
    "green_koopa": (40, 200, 60),
    "red_koopa": (230, 40, 40),
    "spiky": (190, 0, 120),
    "wing": (255, 255, 255),
    "flower": (0, 200, 0),
    "bullet": (0, 0, 0),
    "fireball": (255, 140, 0),
    "mushroom": (255, 60, 60),
    "item": (255, 255, 120),
    "bar": (20, 20, 20),
    "text": (255, 255, 255),
    "key_on": (255, 220, 0),
}
_INDEX = {name: i for i, name in enumerate(_PALETTE)}
_FLAT_PALETTE = [c for rgb in _PALETTE.values() for c in rgb]

# tile id -> colour name (tiles.py / MECHANICS.md section 6); ids not listed are not drawn
_TILE_COLOUR: dict[int, str] = {
    1: "ground",
    2: "pyramid",
    6: "brick",
    7: "brick",
    50: "brick",
    51: "brick",
    8: "question",
    11: "question",
    14: "used",
    15: "coin",
    3: "cannon",
    4: "cannon",
    5: "cannon",
    43: "platform",
    44: "platform",
    45: "platform",
    46: "platform",
    47: "hill",
    39: "pole",
    40: "pole",
}
for _t in (18, 19, 20, 21, 52, 53):
    _TILE_COLOUR[_t] = "pipe"

# tile id -> ASCII character (the framework's legend read backwards)
_TILE_CHAR: dict[int, str] = {
    1: "X",
    2: "#",
    6: "S",
    7: "C",
    50: "U",
    51: "L",
    8: "?",
    11: "Q",
    14: "D",
    15: "o",
    3: "B",
    4: "b",
    5: "b",
    43: "%",
    44: "%",
    45: "%",
    46: "%",
    47: "|",
    39: "F",
    40: "F",
    18: "t",
    19: "t",
    20: "t",
    21: "t",
    52: "t",
    53: "t",
}

# sprite type -> (colour, ASCII character)
_SPRITE_LOOK: dict[str, tuple[str, str]] = {
    "GOOMBA": ("goomba", "g"),
    "GOOMBA_WINGED": ("goomba", "G"),
    "GREEN_KOOPA": ("green_koopa", "k"),
    "GREEN_KOOPA_WINGED": ("green_koopa", "K"),
    "RED_KOOPA": ("red_koopa", "r"),
    "RED_KOOPA_WINGED": ("red_koopa", "R"),
    "SPIKY": ("spiky", "y"),
    "SPIKY_WINGED": ("spiky", "Y"),
    "ENEMY_FLOWER": ("flower", "p"),
    "BULLET_BILL": ("bullet", ">"),
    "SHELL": ("green_koopa", "s"),
    "FIREBALL": ("fireball", "*"),
    "MUSHROOM": ("mushroom", "m"),
    "LIFE_MUSHROOM": ("pipe", "1"),
    "FIRE_FLOWER": ("item", "f"),
}


def _camera(world, columns: int) -> int:
    """Left tile column of the view, centred on Mario and clamped to the level."""
    level = world.level
    left = int(world.mario.x // TILE_SIZE) - columns // 2
    return max(0, min(left, level.tile_width - columns))


def _sprites(world):
    yield from world.enemies
    yield from world.others


def _status_line(world, keys: int) -> str:
    from btc.stdlib.platformer.episode import key_letters

    return f"t={world.tick:<5d} keys={key_letters(keys):<5s} {world.status.lower()}"


# -- pictures ----------------------------------------------------------------------------------


def draw_frame(world, keys: int = 0, columns: int = VIEW_TILES):
    """One paletted PIL image of the camera's view now, with a bar showing the keys pressed."""
    from PIL import Image, ImageDraw

    level = world.level
    rows = level.tile_height
    columns = min(columns, level.tile_width)
    width, height = columns * TILE_SIZE, rows * TILE_SIZE + _BAR
    image = Image.new("P", (width, height), _INDEX["sky"])
    image.putpalette(_FLAT_PALETTE)
    draw = ImageDraw.Draw(image)
    left = _camera(world, columns)
    ox, oy = -left * TILE_SIZE, _BAR

    for tx in range(left, left + columns):
        for ty in range(rows):
            tile = level.get_block(tx, ty)
            colour = _TILE_COLOUR.get(tile)
            if colour is None:
                continue
            x0, y0 = tx * TILE_SIZE + ox, ty * TILE_SIZE + oy
            if tile == 15:
                draw.ellipse((x0 + 4, y0 + 2, x0 + 11, y0 + 13), fill=_INDEX["coin"])
            elif tile in (39, 40):
                draw.rectangle((x0 + 7, y0, x0 + 8, y0 + 15), fill=_INDEX["pole"])
            elif colour == "platform":
                draw.rectangle((x0, y0, x0 + 15, y0 + 5), fill=_INDEX["platform"])
            else:
                draw.rectangle(
                    (x0, y0, x0 + 15, y0 + 15),
                    fill=_INDEX[colour],
                    outline=_INDEX["bar"] if colour != "hill" else None,
                )

    for sprite in _sprites(world):
        look = _SPRITE_LOOK.get(sprite.type)
        if look is None:
            continue
        x, y = sprite.x + ox, sprite.y + oy
        if sprite.type == "FIREBALL":
            draw.ellipse((x - 4, y - 8, x + 3, y - 1), fill=_INDEX["fireball"])
            continue
        half = 6 if sprite.type != "ENEMY_FLOWER" else 4
        tall = 22 if "KOOPA" in sprite.type else 14
        draw.rectangle((x - half, y - tall, x + half - 1, y - 1), fill=_INDEX[look[0]])
        if sprite.type.endswith("_WINGED"):
            draw.rectangle((x - half - 3, y - tall, x - half, y - tall + 5), fill=_INDEX["wing"])
            draw.rectangle(
                (x + half - 1, y - tall, x + half + 2, y - tall + 5), fill=_INDEX["wing"]
            )

    mario = world.mario
    x, y = mario.x + ox, mario.y + oy
    body = "mario_fire" if mario.mode == 2 else "mario"
    tall = mario.height
    if not (mario.invulnerable and world.tick % 2):  # blinking while invulnerable
        draw.rectangle((x - 5, y - tall, x + 4, y - 1), fill=_INDEX[body], outline=_INDEX["mario"])
        draw.rectangle((x - 3, y - tall + 2, x + 2, y - tall + 5), fill=_INDEX["skin"])

    draw.rectangle((0, 0, width, _BAR - 1), fill=_INDEX["bar"])
    draw.text((3, 1), _status_line(world, keys), fill=_INDEX["text"])
    return image


def save_gif(frames: list, path: str | os.PathLike, *, frame_ms: int) -> None:
    """Write ``frames`` as a looping GIF, atomically (``btc.files.write_atomic``)."""
    if not frames:
        raise ValueError("no frames to save")
    buffer = io.BytesIO()
    frames[0].save(
        buffer,
        format="GIF",
        save_all=True,
        append_images=frames[1:],
        duration=max(20, frame_ms),
        loop=0,
        disposal=1,
    )
    write_atomic(path, buffer.getvalue())


# -- ASCII -------------------------------------------------------------------------------------


def ascii_frame(world, keys: int = 0, columns: int = VIEW_TILES * 2) -> str:
    """The camera's view as text: the map's legend for tiles, letters for sprites, ``M`` for
    Mario (``m`` when small), with a status line on top."""
    level = world.level
    rows = level.tile_height
    columns = min(columns, level.tile_width)
    left = _camera(world, columns)
    grid = [
        [_TILE_CHAR.get(level.get_block(tx, ty), "-") for tx in range(left, left + columns)]
        for ty in range(rows)
    ]

    def put(px: float, py: float, ch: str) -> None:
        tx, ty = int(px // TILE_SIZE) - left, int((py - 1) // TILE_SIZE)
        if 0 <= tx < columns and 0 <= ty < rows:
            grid[ty][tx] = ch

    for sprite in _sprites(world):
        look = _SPRITE_LOOK.get(sprite.type)
        if look is not None:
            put(sprite.x, sprite.y, look[1])
    mario = world.mario
    put(mario.x, mario.y, "m" if mario.mode == 0 else "M")
    return _status_line(world, keys) + "\n" + "\n".join("".join(row) for row in grid)


class FrameRecorder:
    """An ``on_tick(world, ctx)`` callback keeping a GIF frame and/or printing an ASCII frame
    every ``step`` ticks (and always the last one)."""

    def __init__(self, *, gif: bool = False, ascii_out=None, step: int = 2) -> None:
        self.gif = gif
        self.ascii_out = ascii_out
        self.step = max(1, step)
        self.frames: list = []

    def __call__(self, world, ctx) -> None:
        if world.tick % self.step and world.status == GAME_RUNNING:
            return
        if self.gif:
            self.frames.append(draw_frame(world, ctx.keys))
        if self.ascii_out is not None:
            print(ascii_frame(world, ctx.keys), end="\n\n", file=self.ascii_out)

    def save(self, path: str | os.PathLike, *, tick_ms: int = 40) -> None:
        """Write the GIF; a frame lasts ``step`` ticks of ``tick_ms`` (24 fps ~ 40 ms, B's)."""
        save_gif(self.frames, path, frame_ms=self.step * tick_ms)
