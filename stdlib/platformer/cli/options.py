"""Options that ``btc run`` and ``btc play`` share."""

from __future__ import annotations

import argparse
from typing import Any

from btc.cli.common import positive_int

__all__ = ["add_episode_options", "with_episode_options"]


def add_episode_options(parser: argparse.ArgumentParser) -> None:
    """The options of an episode that ``btc run`` and ``btc play`` share: pictures, the tick
    limit, Mario's mode and the clock."""
    parser.add_argument("--gif", metavar="OUT.gif", help="write an animation of the episode")
    parser.add_argument("--ascii", action="store_true", help="print frames in the terminal")
    parser.add_argument(
        "--frame-step",
        type=positive_int,
        default=2,
        metavar="N",
        help="draw one frame every N ticks for --gif and --ascii (default 2)",
    )
    parser.add_argument("--max-ticks", type=positive_int, metavar="N", help="stop after N ticks")
    parser.add_argument(
        "--mode", choices=("small", "large", "fire"), help="Mario's starting mode (overrides)"
    )
    parser.add_argument(
        "--time-limit", type=positive_int, metavar="TICKS", help="the game clock, in ticks"
    )


def with_episode_options(level: Any, args: argparse.Namespace) -> Any:
    """``level`` with the ``--mode`` and ``--time-limit`` of :func:`add_episode_options`
    applied (the level itself when neither is given)."""
    from btc.stdlib.platformer.levels import MODES

    changes: dict[str, Any] = {}
    if args.mode is not None:
        changes["mode"] = MODES[args.mode]
    if args.time_limit is not None:
        changes["time_limit"] = args.time_limit
    return level.replace(**changes) if changes else level
