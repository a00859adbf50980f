"""Draw docs/perception.png: a scene with what the derived conditions see in it.

    python docs/perception_picture.py [OUT.png]

The scene is a hand-built map (below), drawn by the GIF code (stdlib/platformer/frames.py) at
tick 2; over it: Mario's feet tile (white), the columns ``gap_ahead(k)`` finds (red, from the
feet row down), the ``drop_ahead(k)`` ones (yellow), the cells of ``wall_ahead(k, h)`` (blue),
the tile ``block_above`` finds (cyan), the enemy cells of ``enemy_ahead(4)`` (orange frame) and
the landing columns 4 and 5 (green bar: ``landing_safe``; red bar: not), and beside it every
derived condition with its value, read from the same world by ``PlatformerContext``.
"""

from __future__ import annotations

import sys
from pathlib import Path

SCENE = (
    "--------------",
    "--------------",
    "--------------",
    "--S-----------",
    "--------------",
    "---t----------",
    "--Mt-g--------",
    "XXXX---XXXXXF-",
    "XXXXX--XXXXXXX",
    "XXXXX--XXXXXXX",
)

SCALE = 2
TILE = 16


def main() -> None:
    from btc.stdlib.platformer.context import DERIVED, LANDING
    from btc.stdlib.platformer.engine import World
    from btc.stdlib.platformer.frames import draw_frame
    from btc.stdlib.platformer.vocabulary import PlatformerContext, vocabulary
    from PIL import Image, ImageDraw

    from btc.files import write_atomic

    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).with_name("perception.png")
    world = World(list(SCENE), mode=2, timer_ms=0)
    for _ in range(2):  # Mario lands on the ground
        world.step(0)
    ctx = PlatformerContext(world)
    fx, fy = ctx.feet
    frame = draw_frame(world, 0, columns=len(SCENE[0])).convert("RGB")
    bar = frame.height - len(SCENE) * TILE
    frame = frame.resize((frame.width * SCALE, frame.height * SCALE), Image.NEAREST)
    overlay = Image.new("RGBA", frame.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(overlay)

    def cell(dx: int, dy: int) -> tuple[int, int, int, int]:
        x, y = (fx + dx) * TILE, (fy - dy) * TILE + bar
        return x * SCALE, y * SCALE, (x + TILE) * SCALE - 1, (y + TILE) * SCALE - 1

    def value(name: str, *args: int) -> bool:
        return bool(vocabulary[name].function(ctx, *args))

    rows_below = len(SCENE) - fy
    for k in range(6):
        for dy in range(0, -rows_below, -1):
            if value("gap_ahead", k):
                draw.rectangle(cell(k, dy), fill=(255, 0, 0, 90))
            elif k and k < 4 and value("drop_ahead", k):
                draw.rectangle(cell(k, dy), fill=(255, 230, 0, 90))
    for k in range(1, 4):
        for h in range(1, 5):
            if value("wall_ahead", k, h):
                draw.rectangle(cell(k, h - 1), outline=(0, 60, 255, 255), width=3)
    for i in range(2, 5):
        if world.tile_blocks(fx, fy - i):
            draw.rectangle(cell(0, i), outline=(0, 230, 230, 255), width=3)
            break
    left, top = cell(1, 1)[:2]
    right, bottom = cell(4, 0)[2:]
    draw.rectangle((left, top, right, bottom), outline=(255, 140, 0, 255), width=2)
    safe = value("landing_safe")
    for k in LANDING:
        x0, y0, x1, _ = cell(k, -1)
        draw.rectangle((x0, y0, x1, y0 + 5), fill=(0, 200, 0, 255) if safe else (230, 0, 0, 255))
    draw.rectangle(cell(0, 0), outline=(255, 255, 255, 255), width=2)
    frame = Image.alpha_composite(frame.convert("RGBA"), overlay)

    lines = [f"feet tile ({fx}, {fy}); derived conditions:"]
    for name, args in DERIVED:
        shown = f"{name}({', '.join(map(str, args))})" if args else name
        lines.append(f"{'x' if value(name, *args) else '.'} {shown}")
    panel_width = 210
    picture = Image.new("RGB", (frame.width + panel_width, frame.height), (255, 255, 255))
    picture.paste(frame, (0, 0))
    text = ImageDraw.Draw(picture)
    text.text((frame.width + 6, 4), lines[0], fill=(0, 0, 0))
    column_rows = (len(lines) - 1 + 1) // 2
    for i, line in enumerate(lines[1:]):
        column, row = divmod(i, column_rows)
        text.text((frame.width + 6 + 100 * column, 20 + 11 * row), line, fill=(0, 0, 0))
    import io

    buffer = io.BytesIO()
    picture.save(buffer, format="PNG", optimize=True)
    write_atomic(out, buffer.getvalue())
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
