"""The planning agent on real levels: wins, ticks of play per second, and determinism.

    python bench/planner.py                       # the 16 sample levels, twice
    python bench/planner.py --set heldout --java  # the held-out levels, and the Java A* agent
    python bench/planner.py --quick               # three sample levels (make bench)
    python bench/planner.py --set all --compare   # every real level, before/after ducking

Plays every level of the set with ``AStarAgent(budget)`` in fire mode (the levels' defaults:
3000 ticks) and ``btc play``'s stall bound (``--stall-ticks``, default that of ``btc play``),

``--repeat`` times (default 2), and prints per level the outcome, ticks, nodes
simulated, the ticks of play per second (CPU time of the process: the machine is shared),
whether every run gave the same keys (a digest of the key sequence) and the longest stretch of
ticks in which Mario got no further (the stall bound's evidence).

``--compare`` also plays each level, in the same run, with the Java agent's ten actions only
(``AStarAgent(budget, duck_after=None)``: no ducking when stalled), once, side by side.

Sets: ``samples`` = the 16 levels of ``../shared/platformer/levels/mario-ai-framework/``
(``--samples DIR``);
``heldout`` = levels of the framework kept apart from them: ``original/`` lvl-1..3 and 6..15 and
``patternCount/`` lvl-1..5, read from a checkout of the framework (``--framework``, default
``~/.cache/btc/mario-java/<commit>/framework``); ``all`` = both.

``--java`` also plays the set with the framework's own A* agent (``agents.robinBaumgarten``, its
40 ms wall-clock budget per tick, fire mode, the same 3000-tick clock) through
``bench/java/AStarDriver.java``, compiled into ``~/.cache/btc/astar-driver/``; it needs java,
javac and the framework's classes (``--classes``, default ``~/.cache/btc/mario-java/<commit>/
classes``) and says so when they are missing.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from btc.stdlib.platformer.agents.astar import DEFAULT_BUDGET, AStarAgent
from btc.stdlib.platformer.levels import load_level
from btc.stdlib.platformer.play import PLAY_STALL_TICKS, play

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared" / "platformer" / "levels" / "mario-ai-framework"
COMMIT = "b0f01f224f868cdedf6a4b1f75ecc4c7a1f53545"
DEFAULT_CLASSES = Path.home() / ".cache" / "btc" / "mario-java" / COMMIT / "classes"
DEFAULT_FRAMEWORK = Path.home() / ".cache" / "btc" / "mario-java" / COMMIT / "framework"
DRIVER = ROOT / "bench" / "java" / "AStarDriver.java"
CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "btc" / "astar-driver"
HELDOUT = [f"original/lvl-{i}.txt" for i in (1, 2, 3, *range(6, 16))] + [
    f"patternCount/lvl-{i}.txt" for i in range(1, 6)
]
#: --quick: three short sample levels.
QUICK = ("ge/lvl-2.txt", "hopper/lvl-2.txt", "notch/lvl-903.txt")
JAVA_SECONDS = 90  # 3000 ticks of 30 ms: the levels' default clock (levels.DEFAULTS)


def level_set(name: str, framework: Path, shared: Path = SHARED) -> list[tuple[str, Path]]:
    samples = [(str(p.relative_to(shared)), p) for p in sorted(shared.glob("*/*.txt"))]
    if name == "samples":
        return samples
    if not (framework / "levels").is_dir():
        sys.exit(f"planner.py: no framework checkout at {framework} (give --framework)")
    heldout = [(rel, framework / "levels" / rel) for rel in HELDOUT]
    return heldout if name == "heldout" else samples + heldout


def play_btc(path: Path, budget: int, stall_ticks: int | None, **options) -> dict:
    level = load_level(path)
    agent = AStarAgent(budget, **options)
    keys = bytearray()
    best = [float("-inf"), 0, 0]  # best x, its tick, the longest stretch without progress

    def on_tick(world, ctx) -> None:
        keys.append(ctx.keys)
        x = world.mario.x
        if x > best[0]:
            best[0] = x
            best[1] = world.tick
        best[2] = max(best[2], world.tick - best[1])

    start = time.process_time()
    result = play(agent, level, on_tick=on_tick, stall_ticks=stall_ticks)
    cpu = time.process_time() - start
    return {
        "status": "stall" if result.stalled else result.status,
        "longest": best[2],
        "ticks": result.ticks,
        "nodes": agent.nodes,
        "hurts": result.hurts,
        "rate": result.ticks / cpu if cpu > 0 else float("inf"),
        "cpu": cpu,
        "digest": hashlib.sha256(bytes(keys)).hexdigest()[:12],
    }


def play_java(paths: list[Path], classes: Path) -> dict[str, tuple[str, int, float]] | str:
    if shutil.which("java") is None or shutil.which("javac") is None:
        return "java or javac not found"
    if not classes.exists():
        return f"the framework's classes were not found at {classes} (give --classes)"
    CACHE.mkdir(parents=True, exist_ok=True)
    if not (CACHE / "AStarDriver.class").exists():
        with tempfile.TemporaryDirectory(dir=CACHE) as tmp:
            subprocess.run(
                ["javac", "-nowarn", "-cp", str(classes), "-d", tmp, str(DRIVER)], check=True
            )
            os.replace(Path(tmp) / "AStarDriver.class", CACHE / "AStarDriver.class")
    cp = os.pathsep.join([str(classes), str(CACHE)])
    out = subprocess.run(
        ["java", "-Djava.awt.headless=true", "-cp", cp, "AStarDriver", str(JAVA_SECONDS)]
        + [str(p) for p in paths],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    results = {}
    for line in out.splitlines():
        path, status, _completion, ticks, wall = line.rsplit(" ", 4)
        results[path] = (
            {"WIN": "win", "LOSE": "dead"}.get(status, "timeout"),
            int(ticks),
            float(wall),
        )
    return results


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "paths", nargs="*", type=Path, metavar="LEVEL", help="level files instead of --set"
    )
    parser.add_argument("--set", choices=("samples", "heldout", "all"), default="samples")
    parser.add_argument("--budget", type=int, default=DEFAULT_BUDGET)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--java", action="store_true", help="also play the Java A* agent")
    parser.add_argument(
        "--compare", action="store_true", help="also play without ducking (the Java actions)"
    )
    parser.add_argument(
        "--stall-ticks",
        type=int,
        default=PLAY_STALL_TICKS,
        help=f"end an episode after N ticks without progress (default {PLAY_STALL_TICKS}, "
        "0: never)",
    )
    parser.add_argument(
        "--quick", action="store_true", help=f"three levels of the set only ({', '.join(QUICK)})"
    )
    parser.add_argument("--framework", type=Path, default=DEFAULT_FRAMEWORK)
    parser.add_argument(
        "--samples", type=Path, default=SHARED, help="the folder of the 16 sample levels"
    )
    parser.add_argument("--classes", type=Path, default=DEFAULT_CLASSES)
    args = parser.parse_args()

    if args.paths:
        levels = [(str(p), p) for p in args.paths]
        args.set = "given"
    else:
        levels = level_set(args.set, args.framework, args.samples)
    if args.quick:
        quick = [(name, path) for name, path in levels if name in QUICK]
        levels = quick or levels[:3]
    java: dict | str | None = None
    if args.java:
        java = play_java([p for _, p in levels], args.classes)
        if isinstance(java, str):
            print(f"note: the Java agent was not run: {java}")
            java = None

    stall = args.stall_ticks or None
    print(
        f"AStarAgent(budget={args.budget}), {args.set}: {len(levels)} levels, {args.repeat} runs, "
        f"stall bound {stall}"
    )
    head = "| level | btc | ticks | nodes | ticks/s | same every run | longest stall |"
    rule = "|---|---|---|---|---|---|---|"
    if args.compare:
        head += " no ducking | ticks | nodes |"
        rule += "---|---|---|"
    if java is not None:
        head += " Java A* | Java ticks | Java ticks/s |"
        rule += "---|---|---|"
    print(head)
    print(rule)
    wins = [0] * args.repeat
    rates: list[float] = []
    total_ticks = 0
    total_cpu = 0.0
    java_wins = 0
    plain_wins = 0
    longest_won = 0
    all_same = True
    for name, path in levels:
        runs = [play_btc(path, args.budget, stall) for _ in range(args.repeat)]
        for i, run in enumerate(runs):
            wins[i] += run["status"] == "win"
        same = len({(r["digest"], r["status"], r["ticks"], r["nodes"]) for r in runs}) == 1
        all_same &= same
        first = runs[0]
        if first["status"] == "win":
            longest_won = max(longest_won, first["longest"])
        rate = statistics.median(r["rate"] for r in runs)
        rates.append(rate)
        total_ticks += sum(r["ticks"] for r in runs)
        total_cpu += sum(r["cpu"] for r in runs)
        row = (
            f"| {name} | {first['status']} | {first['ticks']} | {first['nodes']:,} | "
            f"{rate:,.0f} | {'yes' if same else 'NO'} | {first['longest']} |"
        )
        if args.compare:
            plain = play_btc(path, args.budget, stall, duck_after=None)
            plain_wins += plain["status"] == "win"
            row += f" {plain['status']} | {plain['ticks']} | {plain['nodes']:,} |"
        if java is not None:
            status, ticks, wall = java[str(path)]
            java_wins += status == "win"
            row += f" {status} | {ticks} | {ticks / wall:,.0f} |"
        print(row, flush=True)
    print()
    print(f"btc wins per run: {wins} of {len(levels)}; identical runs: {all_same}")
    print(f"longest stretch without progress in a won episode: {longest_won} ticks")
    if args.compare:
        print(f"without ducking: {plain_wins} of {len(levels)}")
    print(
        f"ticks of play per second: {total_ticks / total_cpu:,.0f} over all ticks, "
        f"median of levels {statistics.median(rates):,.0f}, slowest level {min(rates):,.0f}"
    )
    if java is not None:
        print(f"Java A* wins: {java_wins} of {len(levels)}")


if __name__ == "__main__":
    main()
