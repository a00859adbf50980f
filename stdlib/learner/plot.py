"""The learning curve of a ``btc learn --log`` file (``btc plot``; its command is
:mod:`btc.stdlib.learner.cli.plot`).

Best fitness so far and mean fitness of each evaluation batch against episodes (real
simulations), drawn with Pillow: axes with ticks and labels, a legend, and the phase changes of
the learner (rules) as faint vertical lines.
"""

from __future__ import annotations

import io
import math
import os
from typing import Any

from btc import jsontext
from btc.errors import BTError
from btc.files import read_text

__all__ = ["read_log", "draw_curve", "labels", "text_font", "PlotError", "FONT_SIZE"]

WIDTH, HEIGHT = 800, 500
MARGIN_LEFT, MARGIN_RIGHT, MARGIN_TOP, MARGIN_BOTTOM = 70, 20, 60, 60
#: the text size, in pixels (Pillow's default font is 10 px, where spaces all but vanish)
FONT_SIZE = 13
BEST_COLOUR = (200, 40, 40)
MEAN_COLOUR = (40, 90, 200)
GRID_COLOUR = (225, 225, 225)
RULE_COLOUR = (190, 190, 190)


class PlotError(BTError):
    """A log file that cannot be plotted."""


def read_log(path: str | os.PathLike) -> list[dict[str, Any]]:
    """The events of a ``--log`` file (one JSON object per line)."""
    name = os.fspath(path)
    events = []
    for number, line in enumerate(read_text(path).splitlines(), start=1):
        if not line.strip():
            continue
        # at any depth, without recursion
        event = jsontext.decode(line, error=PlotError, filename=name, line=number)
        if not isinstance(event, dict):
            raise PlotError("each line must be a JSON object", filename=name, line=number)
        for key in ("episodes", "best", "mean"):
            value = event.get(key)
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise PlotError(f"missing or bad {key!r}", filename=name, line=number)
        events.append(event)
    if not events:
        raise PlotError("the log has no events", filename=name)
    return events


def _nice_step(span: float, target: int = 6) -> float:
    """A 1-2-5 step giving about ``target`` ticks over ``span``."""
    raw = span / target if span > 0 else 1.0
    magnitude = 10 ** math.floor(math.log10(raw))
    for factor in (1, 2, 5):
        if magnitude * factor >= raw:
            return magnitude * factor
    return magnitude * 10


def text_font() -> Any:
    """The font of the picture's text: Pillow's own at :data:`FONT_SIZE` (at its default 10 px
    the spaces of ``best fitness so far`` all but vanish)."""
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=FONT_SIZE)
    except TypeError:  # Pillow < 10.1: the bitmap font, which has one size
        return ImageFont.load_default()


def labels(draw: Any, font: Any, title: str) -> list[tuple[tuple[float, float], str]]:
    """Where the title and the axes' labels go: the title centred on a line of its own, the
    y axis' label on the line below it (both above the plot, so that they never overlap),
    ``episodes`` centred under the x axis."""
    x0, x1 = MARGIN_LEFT, WIDTH - MARGIN_RIGHT
    centre = (x0 + x1) / 2

    def centred(text: str) -> float:
        return max(0.0, centre - draw.textlength(text, font=font) / 2)

    return [
        ((centred(title), 8), title),
        ((8, MARGIN_TOP - 24), "fitness (gamma)"),
        ((centred("episodes"), HEIGHT - 28), "episodes"),
    ]


def draw_curve(events: list[dict[str, Any]], title: str = "learning curve") -> bytes:
    """PNG bytes of best and mean fitness against episodes."""
    from PIL import Image, ImageDraw

    image = Image.new("RGB", (WIDTH, HEIGHT), "white")
    draw = ImageDraw.Draw(image)
    font = text_font()
    x0, y0 = MARGIN_LEFT, HEIGHT - MARGIN_BOTTOM
    x1, y1 = WIDTH - MARGIN_RIGHT, MARGIN_TOP
    max_episodes = max(1, max(e["episodes"] for e in events))

    def px(episodes: float, fitness: float) -> tuple[float, float]:
        fx = x0 + (x1 - x0) * episodes / max_episodes
        fy = y0 - (y0 - y1) * min(1.0, max(0.0, fitness))
        return fx, fy

    # Grid and axes.
    for i in range(11):
        _, gy = px(0, i / 10)
        draw.line([(x0, gy), (x1, gy)], fill=GRID_COLOUR)
        draw.text((x0 - 35, gy - 7), f"{i / 10:.1f}", fill="black", font=font)
    step = _nice_step(max_episodes)
    tick = 0.0
    while tick <= max_episodes + 1e-9:
        gx, _ = px(tick, 0)
        draw.line([(gx, y0), (gx, y0 + 5)], fill="black")
        label = f"{tick:g}"
        draw.text(
            (gx - draw.textlength(label, font=font) / 2, y0 + 8), label, fill="black", font=font
        )
        tick += step
    previous_rule = None
    for e in events:
        rule = e.get("rule")
        if previous_rule is not None and rule != previous_rule:
            gx, _ = px(e["episodes"], 0)
            draw.line([(gx, y0), (gx, y1)], fill=RULE_COLOUR)
        previous_rule = rule
    draw.line([(x0, y0), (x1, y0)], fill="black", width=2)
    draw.line([(x0, y0), (x0, y1)], fill="black", width=2)
    for xy, text in labels(draw, font, title):
        draw.text(xy, text, fill="black", font=font)

    # Curves.
    for key, colour in (("mean", MEAN_COLOUR), ("best", BEST_COLOUR)):
        points = [px(e["episodes"], e[key]) for e in events]
        if len(points) == 1:
            points = points * 2
        draw.line(points, fill=colour, width=2)
    # Legend.
    lx, ly = x1 - 190, y1 + 10
    for i, (label, colour) in enumerate(
        (("best fitness so far", BEST_COLOUR), ("mean of batch", MEAN_COLOUR))
    ):
        draw.line([(lx, ly + 18 * i + 7), (lx + 25, ly + 18 * i + 7)], fill=colour, width=3)
        draw.text((lx + 32, ly + 18 * i), label, fill="black", font=font)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG")
    return buffer.getvalue()
