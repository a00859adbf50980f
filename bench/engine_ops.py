"""Work per tick of the pure-Python engine, counted instead of timed: the bytecodes and Python
calls ``World.step`` executes (``sys.settrace`` with opcode events), on the levels and with the
forward-jump policy of ``bench/engine_speed.py``.

The counts do not depend on the machine's load, so they show a difference of a few percent that
the shared machine's timings (±20 % between rounds) cannot; ``bench/engine_ab.py --count`` puts
them side by side for two builds.  They are not a speed: a call costs more than a bytecode, and
the compiled engine runs neither.

    python bench/engine_ops.py [--ticks N] [--quick] [LEVEL.txt ...]   # on the pure engine
    (run on the compiled one, it runs itself again with BTC_PURE_ENGINE=1)
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from types import FrameType
from typing import Any

from btc.stdlib.platformer import engine_build
from btc.stdlib.platformer.engine import JUMP, RIGHT, SPEED, World
from btc.stdlib.platformer.tiles import split_level_text
from engine_speed import sample_levels


def count(levels: list[Path], ticks: int) -> tuple[int, int, int]:
    """(ticks, bytecodes, Python calls) of ``ticks`` steps per level."""
    counts = [0, 0]

    def tracer(frame: FrameType, event: str, arg: Any) -> Any:
        if event == "call":
            counts[1] += 1
            frame.f_trace_opcodes = True
            frame.f_trace_lines = False
        elif event == "opcode":
            counts[0] += 1
        return tracer

    done = 0
    for path in levels:
        rows = split_level_text(path.read_text())
        world = World(rows, mode=0, timer_ms=20000)
        for _ in range(ticks):
            if world.status != "RUNNING":
                world = World(rows, mode=0, timer_ms=20000)
            mario = world.mario
            keys = RIGHT | SPEED | JUMP if mario.may_jump or mario.jump_time > 0 else RIGHT | SPEED
            sys.settrace(tracer)
            world.step(keys)
            sys.settrace(None)
            done += 1
    return done, counts[0], counts[1]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("levels", nargs="*", type=Path, help="level files (default: samples)")
    parser.add_argument("--ticks", type=int, default=1000, help="ticks per level")
    parser.add_argument("--quick", action="store_true", help="300 ticks per level")
    args = parser.parse_args(argv)
    if engine_build() != "pure":
        if os.environ.get("BTC_PURE_ENGINE") != "1":  # the compiled engine counts nothing:
            # run again on the pure one (make bench runs every script as it is)
            os.execve(
                sys.executable, [sys.executable, *sys.argv], {**os.environ, "BTC_PURE_ENGINE": "1"}
            )
        print("the pure engine could not be loaded (BTC_PURE_ENGINE=1)", file=sys.stderr)
        return 2
    levels = args.levels or sample_levels()
    if not levels:
        print("no levels found; pass level files", file=sys.stderr)
        return 2
    ticks, ops, calls = count(levels, 300 if args.quick else args.ticks)
    print(f"engine: {engine_build()}")
    print(
        f"{ticks} ticks: {ops / ticks:.1f} bytecodes and {calls / ticks:.2f} Python calls per tick"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
