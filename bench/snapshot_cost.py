"""The forward model's price: one snapshot + restore of a running world, in engine ticks.

    python bench/snapshot_cost.py [--quick]

Per level (the testbeds, and the framework's sample levels in ../shared/platformer/levels/ when
that folder exists): a world is played 200 ticks into the level with a fixed key script, then
timed side by side in interleaved rounds: ``World.step`` on copies of that world (the tick
cost), and ``snapshot(world)`` (an exact, independent copy: restoring is using the copy, so a
snapshot + restore is one copy).  Prints the cost of one copy in ticks (issue 10's target: less
than 20) and which engine build ran.
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

from btc.stdlib.platformer import engine, load_level
from btc.stdlib.platformer.snapshot import snapshot

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared" / "platformer" / "levels" / "mario-ai-framework"
KEYS = [2, 2 | 16, 2 | 8, 2 | 8 | 16, 2, 2 | 16]


def script(n: int) -> list[int]:
    return [KEYS[(t // 7) % len(KEYS)] for t in range(n)]


def measure(path: Path, rounds: int) -> tuple[float, float]:
    level = load_level(path)
    keys = script(400)
    world = level.world()
    for k in keys[:200]:
        world.step(k)
    steps, copies = [], []
    for _ in range(rounds):
        w = snapshot(world)
        t0 = time.perf_counter()
        n = 0
        for k in keys[200:]:
            if w.status != "RUNNING":
                break
            w.step(k)
            n += 1
        steps.append((time.perf_counter() - t0) / max(1, n))
        t0 = time.perf_counter()
        for _ in range(50):
            snapshot(world)
        copies.append((time.perf_counter() - t0) / 50)
    return min(steps), min(copies)


def main() -> None:
    quick = "--quick" in sys.argv
    levels = sorted((ROOT / "examples").glob("testbed*.yaml"))
    if SHARED.is_dir():
        levels += sorted(SHARED.glob("*/*.txt"))[: 4 if quick else None]
    build = "compiled" if engine.__file__.endswith((".so", ".pyd")) else "pure Python"
    print(f"engine build: {build}")
    print(f"{'level':<28}{'tick µs':>9}{'copy µs':>9}{'copy ÷ tick':>13}")
    ratios = []
    for path in levels:
        step, copy = measure(path, 3 if quick else 7)
        ratios.append(copy / step)
        name = f"{path.parent.name}/{path.name}" if path.suffix == ".txt" else path.name
        print(f"{name:<28}{step * 1e6:>9.2f}{copy * 1e6:>9.1f}{copy / step:>13.1f}")
    median = statistics.median(ratios)
    print(f"median: one snapshot + restore = {median:.1f} ticks (target < 20: "
          f"{'met' if median < 20 else 'not met'}); worst {max(ratios):.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
