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

__all__ = ["read_log", "draw_curve", "PlotError"]

WIDTH, HEIGHT = 800, 500
MARGIN_LEFT, MARGIN_RIGHT, MARGIN_TOP, MARGIN_BOTTOM = 70, 20, 40, 60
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


def draw_curve(events: list[dict[str, Any]], title: str = "learning curve") -> bytes:
    """PNG bytes of best and mean fitness against episodes."""
    from PIL import Image, ImageDraw, ImageFont

    image = Image.new("RGB", (WIDTH, HEIGHT), "white")
    draw = ImageDraw.Draw(image)
    font = ImageFont.load_default()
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
        draw.text((x0 - 35, gy - 6), f"{i / 10:.1f}", fill="black", font=font)
    step = _nice_step(max_episodes)
    tick = 0.0
    while tick <= max_episodes + 1e-9:
        gx, _ = px(tick, 0)
        draw.line([(gx, y0), (gx, y0 + 5)], fill="black")
        draw.text((gx - 10, y0 + 8), f"{tick:g}", fill="black", font=font)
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
    draw.text(((x0 + x1) / 2 - 30, HEIGHT - 25), "episodes", fill="black", font=font)
    draw.text((8, y1 - 25), "fitness (gamma)", fill="black", font=font)
    draw.text((x0, 12), title, fill="black", font=font)

    # Curves.
    for key, colour in (("mean", MEAN_COLOUR), ("best", BEST_COLOUR)):
        points = [px(e["episodes"], e[key]) for e in events]
        if len(points) == 1:
            points = points * 2
        draw.line(points, fill=colour, width=2)
    # Legend.
    lx, ly = x1 - 170, y1 + 10
    for i, (label, colour) in enumerate(
        (("best fitness so far", BEST_COLOUR), ("mean of batch", MEAN_COLOUR))
    ):
        draw.line([(lx, ly + 16 * i + 6), (lx + 25, ly + 16 * i + 6)], fill=colour, width=3)
        draw.text((lx + 32, ly + 16 * i), label, fill="black", font=font)
    buffer = io.BytesIO()
    image.save(buffer, format="PNG")
    return buffer.getvalue()
