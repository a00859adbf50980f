"""How fast are whole episodes?  Ticks per second with a compiled tree, side by side with the raw
engine.

For each level (the three testbeds and every sample level of the Mario AI Framework found in
``../shared/platformer/levels/mario-ai-framework/``) it plays ``examples/mario.bt`` (a compiled
tree of about 20 nodes, ticked every frame) with ``run_episode``:

- **tree**: ``run_episode(tree, level)``, what ``btc run`` and the learner's fitness do;
- **tree+trace**: the same with ``trace=True`` (the learner's replays, 52 condition bits a tick);
- **raw**: the same key sequence replayed on a bare ``World`` with ``world.step`` only.

Each is repeated until ``--seconds`` of play; the figures are whole episodes (world
construction included), in game ticks per second on one core, and episodes per second.  The
engine is the installed build (compiled, or ``BTC_PURE_ENGINE=1`` for the pure-Python sources);
``bench/engine_vs_java.py`` compares it with the Java framework side by side.  Finally the peak
memory (tracemalloc) of a traced episode on a 1,000-tile level holding 100 enemies.

    python bench/episode_speed.py [--seconds S] [--quick]
"""

from __future__ import annotations

import argparse
import time
import tracemalloc
from pathlib import Path

from btc.stdlib.platformer import engine_build
from btc.stdlib.platformer.episode import run_episode
from btc.stdlib.platformer.generator import generate
from btc.stdlib.platformer.levels import Level, load_level

import btc
from btc.ast import size

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT.parent / "shared" / "platformer" / "levels" / "mario-ai-framework"


def levels() -> list[tuple[str, Level]]:
    found = [(f"testbed{i}", load_level(ROOT / "examples" / f"testbed{i}.yaml")) for i in (1, 2, 3)]
    for path in sorted(SAMPLES.glob("*/*.txt")):
        found.append((f"{path.parent.name}/{path.stem}", load_level(path)))
    return found


def rate(play, seconds: float) -> tuple[float, float]:
    """Ticks and episodes per CPU second of ``play()`` (which plays one episode and returns its
    ticks), repeated for ``seconds``."""
    ticks = 0
    episodes = 0
    clock = time.thread_time
    start = clock()
    while True:
        ticks += play()
        episodes += 1
        elapsed = clock() - start
        if elapsed >= seconds:
            return ticks / elapsed, episodes / elapsed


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
        "--quick", action="store_true", help="a smoke run: 0.1 s per measure, four levels"
    )
    args = parser.parse_args(argv)
    if args.quick:
        args.seconds = 0.1

    source = (ROOT / "examples" / "mario.bt").read_text(encoding="utf-8")
    tree = btc.compile(source)
    nodes = sum(size(t.body) for t in btc.parse(source).trees)
    print(f"tree: examples/mario.bt, {nodes} nodes; engine: {engine_build()}")
    print(f"{'level':14s} {'ticks':>5s} {'outcome':>7s} | {'raw ticks/s':>11s} | "
          f"{'tree ticks/s':>12s} {'episodes/s':>10s} | {'traced ticks/s':>14s} "
          f"{'episodes/s':>10s} | tree/raw")  # fmt: skip
    totals: dict[str, list[float]] = {k: [] for k in ("raw", "tree", "trace", "tree_e", "trace_e")}
    for name, level in levels()[: 4 if args.quick else None]:
        result = run_episode(tree, level, trace=True)
        keys = result.trace.keys
        raw, _ = rate(lambda lv=level, k=keys: raw_replay(lv, k), args.seconds)
        plain, plain_e = rate(lambda lv=level: run_episode(tree, lv).ticks, args.seconds)
        traced, traced_e = rate(
            lambda lv=level: run_episode(tree, lv, trace=True).ticks, args.seconds
        )
        for key, value in zip(totals, (raw, plain, traced, plain_e, traced_e), strict=True):
            totals[key].append(value)
        print(f"{name:14s} {result.ticks:5d} {result.status:>7s} | {raw:11,.0f} | "
              f"{plain:12,.0f} {plain_e:10,.0f} | {traced:14,.0f} {traced_e:10,.0f} | "
              f"{plain / raw:.2f}")  # fmt: skip
    m = {k: sorted(v)[len(v) // 2] for k, v in totals.items()}
    print(f"{'median':28s} | {m['raw']:11,.0f} | {m['tree']:12,.0f} {m['tree_e']:10,.0f} | "
          f"{m['trace']:14,.0f} {m['trace_e']:10,.0f} | {m['tree'] / m['raw']:.2f}")  # fmt: skip

    big = big_level()
    enemies = sum(ch in "gkr" for row in big.rows for ch in row)
    mb, ticks = peak_memory_mb(tree, big)
    print(f"peak memory of a traced episode ({ticks} ticks), {big.width} tiles, {enemies} enemies:"
          f" {mb:.1f} MB (limit 50 MB)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
