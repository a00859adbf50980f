"""How fast are whole episodes?  Ticks per second with a compiled tree, side by side with the raw
engine.

For each level (testbed 3 and every sample level of the Mario AI Framework found in
``../shared/platformer/levels/mario-ai-framework/``) it plays ``examples/mario.bt`` (a compiled
tree of about 20 nodes, ticked every frame) with ``run_episode``:

- **tree**: ``run_episode(tree, level)``, what ``btc run`` and the learner's fitness do;
- **tree+trace**: the same with ``trace=True`` (the learner's replays, 52 condition bits a tick);
- **raw**: the same key sequence replayed on a bare ``World`` with ``world.step`` only.

Each is repeated until ``--seconds`` of play; the figures are whole episodes (world
construction included), in game ticks per second on one core, with the ratio to 53k ticks/s,
the Java framework's headless rate (MECHANICS.md section 10).  Finally the peak memory
(tracemalloc) of a traced episode on a 1,000-tile level holding 100 enemies.

    python bench/episode_speed.py [--seconds S] [--quick]
"""

from __future__ import annotations

import argparse
import time
import tracemalloc
from pathlib import Path

from btc.stdlib.platformer.episode import run_episode
from btc.stdlib.platformer.generator import generate
from btc.stdlib.platformer.levels import Level, load_level

import btc
from btc.ast import size

JAVA_TICKS_PER_SECOND = 53_000
ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT.parent / "shared" / "platformer" / "levels" / "mario-ai-framework"


def levels() -> list[tuple[str, Level]]:
    found = [("testbed3", load_level(ROOT / "examples" / "testbed3.yaml"))]
    for path in sorted(SAMPLES.glob("*/*.txt")):
        found.append((f"{path.parent.name}/{path.stem}", load_level(path)))
    return found


def rate(play, seconds: float) -> float:
    """Ticks per second of ``play()`` (which returns the ticks it played), repeated."""
    ticks = 0
    clock = time.perf_counter
    start = clock()
    while True:
        ticks += play()
        elapsed = clock() - start
        if elapsed >= seconds:
            return ticks / elapsed


def raw_replay(level: Level, keys: bytes) -> int:
    world = level.world()
    step = world.step
    for k in keys:
        step(k)
    return world.tick


def big_level(columns: int = 1000, enemies: int = 100) -> Level:
    """A generated 1,000-tile level with ``enemies`` walkers added on its floors."""
    rows = [list(r) for r in generate(seed=1, length=columns, difficulty=2, enemies="none")]
    placed = 0
    x = 20
    while placed < enemies and x < columns - 20:
        for y in range(1, 16):
            if rows[y][x] in "X#%" and rows[y - 1][x] == "-":
                rows[y - 1][x] = "gkr"[placed % 3]
                placed += 1
                break
        x += (columns - 40) // enemies
    return Level("big", tuple("".join(r) for r in rows))


def peak_memory_mb(tree, level: Level) -> tuple[float, int]:
    """Peak traced memory (MB) of a traced episode, and the ticks it lasted."""
    tracemalloc.start()
    result = run_episode(tree, level, trace=True)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 1e6, result.ticks


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=1.0, help="play time per measure")
    parser.add_argument(
        "--quick", action="store_true", help="a smoke run: 0.1 s per measure, three levels"
    )
    args = parser.parse_args(argv)
    if args.quick:
        args.seconds = 0.1

    source = (ROOT / "examples" / "mario.bt").read_text(encoding="utf-8")
    tree = btc.compile(source)
    nodes = sum(size(t.body) for t in btc.parse(source).trees)
    print(f"tree: examples/mario.bt, {nodes} nodes; ratios are to 53k ticks/s (Java framework)")
    print(f"{'level':14s} {'ticks':>5s} {'outcome':>7s} | {'raw':>14s} | {'tree':>14s} | "
          f"{'tree+trace':>14s} | tree/raw")  # fmt: skip
    totals = {"raw": [], "tree": [], "trace": []}
    for name, level in levels()[: 3 if args.quick else None]:
        result = run_episode(tree, level, trace=True)
        keys = result.trace.keys
        measured = {
            "raw": rate(lambda lv=level, k=keys: raw_replay(lv, k), args.seconds),
            "tree": rate(lambda lv=level: run_episode(tree, lv).ticks, args.seconds),
            "trace": rate(lambda lv=level: run_episode(tree, lv, trace=True).ticks, args.seconds),
        }
        for key, value in measured.items():
            totals[key].append(value)
        cells = " | ".join(
            f"{measured[k]:8,.0f} x{measured[k] / JAVA_TICKS_PER_SECOND:4.2f}"
            for k in ("raw", "tree", "trace")
        )
        print(f"{name:14s} {result.ticks:5d} {result.status:>7s} | {cells} | "
              f"{measured['tree'] / measured['raw']:.2f}")  # fmt: skip
    medians = {k: sorted(v)[len(v) // 2] for k, v in totals.items()}
    cells = " | ".join(
        f"{medians[k]:8,.0f} x{medians[k] / JAVA_TICKS_PER_SECOND:4.2f}"
        for k in ("raw", "tree", "trace")
    )
    print(f"{'median':28s} | {cells} | {medians['tree'] / medians['raw']:.2f}")

    big = big_level()
    enemies = sum(ch in "gkr" for row in big.rows for ch in row)
    mb, ticks = peak_memory_mb(tree, big)
    print(f"peak memory of a traced episode ({ticks} ticks), {big.width} tiles, {enemies} enemies:"
          f" {mb:.1f} MB (limit 50 MB)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
