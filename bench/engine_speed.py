"""How fast is the platformer engine?  Ticks per second of the raw engine, per level.

Runs a forward-jump policy (hold RIGHT + SPEED, press JUMP whenever Mario may jump and keep it
held while the jump can go higher) on every sample level of the Mario AI Framework found in
``../shared/platformer/levels/mario-ai-framework/`` and on the traces' levels, restarting the
level whenever an episode ends (20 s game timer, as the framework's PlayLevel).  Only
``World.step`` is timed, in CPU time (so the figure is per core), best of ``--repeat`` runs, in
the installed build of the engine (compiled, or ``BTC_PURE_ENGINE=1`` for the pure-Python
sources).  The comparison with the Java framework, side by side on the same keys, is
``bench/engine_vs_java.py``.

It also measures, with tracemalloc, the peak memory of a 1,000-column level holding 100
enemies while it is played.

    python bench/engine_speed.py [--quick] [--ticks N] [--repeat R] [LEVEL.txt ...]
"""

from __future__ import annotations

import argparse
import sys
import time
import tracemalloc
from pathlib import Path

from btc.stdlib.platformer import engine_build
from btc.stdlib.platformer.engine import JUMP, RIGHT, SPEED, World
from btc.stdlib.platformer.tiles import split_level_text

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared" / "platformer"


def sample_levels() -> list[Path]:
    found = sorted((SHARED / "levels" / "mario-ai-framework").glob("**/*.txt"))
    found += sorted((SHARED / "traces" / "levels").glob("*.txt"))
    return found


def forward_jump(world: World) -> int:
    mario = world.mario
    if mario.may_jump or mario.jump_time > 0:
        return RIGHT | SPEED | JUMP
    return RIGHT | SPEED


def ticks_per_second(rows: list[str], ticks: int) -> tuple[float, int]:
    """Timed ticks/s of World.step over ``ticks`` ticks, and the number of episodes."""
    elapsed = 0.0
    done = 0
    episodes = 0
    clock = time.process_time  # CPU time of this process: ticks per second per core
    while done < ticks:
        world = World(rows, mode=0, timer_ms=20000)
        episodes += 1
        step = world.step
        start = clock()
        while world.status == "RUNNING" and done < ticks:
            mario = world.mario
            step(RIGHT | SPEED | JUMP if mario.may_jump or mario.jump_time > 0 else RIGHT | SPEED)
            done += 1
        elapsed += clock() - start
    return done / elapsed, episodes


def big_level(columns: int = 1000, enemies: int = 100) -> list[str]:
    """A 16-row level ``columns`` wide with ``enemies`` goombas and koopas spread along it."""
    rows = [["-"] * columns for _ in range(16)]
    for y in (14, 15):
        rows[y] = ["X"] * columns
    rows[13][2] = "M"
    rows[13][columns - 4] = "F"
    kinds = "gkrGy"
    for i in range(enemies):
        x = 12 + i * (columns - 20) // enemies
        rows[13 if i % 2 else 12][x] = kinds[i % len(kinds)]
    return ["".join(r) for r in rows]


def peak_memory_mb(rows: list[str], ticks: int = 2000) -> float:
    tracemalloc.start()
    world = World(rows, mode=0, timer_ms=0)
    for _ in range(ticks):
        world.step(forward_jump(world))
        if world.status != "RUNNING":
            world = World(rows, mode=0, timer_ms=0)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 1e6


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("levels", nargs="*", type=Path, help="level files (default: samples)")
    parser.add_argument("--ticks", type=int, default=20_000, help="ticks per level and run")
    parser.add_argument("--repeat", type=int, default=3, help="runs per level (best is kept)")
    parser.add_argument("--quick", action="store_true", help="2,000 ticks per level, one run")
    args = parser.parse_args(argv)
    if args.quick:
        args.ticks, args.repeat = 2_000, 1
    levels = args.levels or sample_levels()
    if not levels:
        print("no levels found; pass level files", file=sys.stderr)
        return 2
    print(f"engine: {engine_build()}")
    print(f"{'level':40s} {'ticks/s':>10s} {'episodes':>8s}")
    rates = []
    for path in levels:
        rows = split_level_text(path.read_text())
        runs = [ticks_per_second(rows, args.ticks) for _ in range(args.repeat)]
        rate, episodes = max(runs)
        rates.append(rate)
        name = str(path.relative_to(SHARED)) if path.is_relative_to(SHARED) else str(path)
        print(f"{name:40s} {rate:10,.0f} {episodes:8d}")
    rates.sort()
    median = rates[len(rates) // 2]
    print(f"{'min / median / max':40s} {rates[0]:,.0f} / {median:,.0f} / {rates[-1]:,.0f} ticks/s")
    mb = peak_memory_mb(big_level())
    print(f"peak memory, 1000x16 level with 100 enemies: {mb:.2f} MB (limit 50 MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
