"""Learning on the three testbeds: the paper's greedy + GP method vs pure GP, side by side.

    python bench/learn_testbeds.py                    # everything (about 20-40 min on 2 cores)
    python bench/learn_testbeds.py --seeds 3 --testbeds 1 --gp-budget 2000   # a quick look

Per testbed and method, over ``--seeds`` seeds: success rate (γ = 1), median and max episodes
(real simulations; cache hits excluded), ticks simulated, wall time, tree size before/after
anti-bloat.  Then generalisation: one tree learned on 5 generated levels of each testbed
(generator settings of the testbed's yaml comment, seeds 100-104) played on 20 unseen seeds
(200-219).  The table is printed as Markdown (bench/README.md keeps a copy).

The pure-GP baseline has an episode budget (``--gp-budget``); a run that does not reach γ = 1
within it counts as a failure and its episodes are reported as the budget (a lower bound).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

#: The generator settings the testbeds were made with (their yaml files say so).
GENERATORS = {
    1: "{length: 200, difficulty: 1, enemies: none, gaps: false, pipes: true, blocks: true}",
    2: "{length: 200, difficulty: 2, enemies: walking, gaps: false, pipes: true, blocks: true}",
    3: "{length: 200, difficulty: 3, enemies: flying, gaps: true, pipes: false, blocks: true}",
}


def learn(paths, method, seed, workers, budget):
    from btc.stdlib.learner.fitness import Budget, Evaluator
    from btc.stdlib.learner.learner import Learner, Settings
    from btc.stdlib.platformer.task import PlatformerTask

    task = PlatformerTask([str(p) for p in paths])
    start = time.perf_counter()
    with Evaluator(task, workers=workers, budget=Budget(episodes=budget)) as evaluator:
        result = Learner(evaluator, Settings(method=method, seed=seed)).run()
        wall = time.perf_counter() - start
        return {
            "won": result.fitness >= 1.0,
            "fitness": result.fitness,
            "episodes": evaluator.episodes,
            "learning": result.episodes_learning,
            "ticks": evaluator.ticks,
            "wall": wall,
            "size_before": result.size_before,
            "size_after": result.size_after,
            "tree": result.tree,
        }


def summarise(runs):
    episodes = [r["episodes"] for r in runs]
    learning = [r["learning"] for r in runs]
    return {
        "median_learning": statistics.median(learning),
        "max_learning": max(learning),
        "success": f"{sum(r['won'] for r in runs)}/{len(runs)}",
        "median_episodes": statistics.median(episodes),
        "max_episodes": max(episodes),
        "ticks": statistics.median(r["ticks"] for r in runs),
        "wall": statistics.median(r["wall"] for r in runs),
        "size_before": statistics.median(r["size_before"] for r in runs),
        "size_after": statistics.median(r["size_after"] for r in runs),
        "max_size_after": max(r["size_after"] for r in runs),
    }


def level_file(folder: Path, testbed: int, seed: int) -> Path:
    path = folder / f"tb{testbed}-{seed}.yaml"
    generator = GENERATORS[testbed].replace("{", f"{{seed: {seed}, ", 1)
    path.write_text(
        f"name: testbed-{testbed}-seed-{seed}\ngenerate: {generator}\n"
        "mario: {mode: fire}\ntime_limit: 3000\nobservation: {radius: 2}\n"
    )
    return path


def generalisation(testbed: int, workers: int, budget: int, folder: Path):
    from btc.stdlib.learner.fitness import module_importing
    from btc.stdlib.platformer import load_level, run_episode, vocabulary

    import btc

    train = [level_file(folder, testbed, s) for s in range(100, 105)]
    run = learn(train, "greedy", 0, workers, budget)
    tree = btc.compile(module_importing(run["tree"]), vocabularies=[vocabulary])
    wins = 0
    for s in range(200, 220):
        result = run_episode(tree, load_level(level_file(folder, testbed, s)))
        wins += result.status == "win"
    return run, wins


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--testbeds", default="1,2,3")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--budget", type=int, default=20_000, help="greedy episode budget")
    parser.add_argument("--gp-budget", type=int, default=5_000, help="pure-GP episode budget")
    parser.add_argument("--no-gp", action="store_true")
    parser.add_argument("--no-generalisation", action="store_true")
    parser.add_argument(
        "--quick", action="store_true", help="a short look (make bench): 2 seeds, testbed 1"
    )
    args = parser.parse_args(argv)
    if args.quick:
        args.seeds, args.testbeds, args.gp_budget = 2, "1", 2000
    testbeds = [int(t) for t in args.testbeds.split(",")]

    rows = []
    for tb in testbeds:
        path = ROOT / "examples" / f"testbed{tb}.yaml"
        methods = [("greedy+GP", "greedy", args.budget)]
        if not args.no_gp:
            methods.append(("pure GP", "gp", args.gp_budget))
        for label, method, budget in methods:
            runs = []
            for seed in range(args.seeds):
                r = learn([path], method, seed, args.workers, budget)
                runs.append(r)
                print(
                    f"testbed {tb} {label} seed {seed}: fitness {r['fitness']:.4f} "
                    f"episodes {r['episodes']} wall {r['wall']:.1f}s "
                    f"size {r['size_before']}->{r['size_after']}",
                    file=sys.stderr,
                    flush=True,
                )
            rows.append((tb, label, summarise(runs)))

    print(
        "| testbed | method | success | episodes to learn: median / max | episodes with "
        "anti-bloat: median / max | median ticks | median wall (s) | size before → after "
        "(median; max after) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for tb, label, s in rows:
        print(
            f"| {tb} | {label} | {s['success']} | {s['median_learning']:.0f} / "
            f"{s['max_learning']} | {s['median_episodes']:.0f} / "
            f"{s['max_episodes']} | {s['ticks']:.0f} | {s['wall']:.1f} | "
            f"{s['size_before']:.0f} → {s['size_after']:.0f}; {s['max_size_after']} |"
        )
    by_testbed = {}
    for tb, label, s in rows:
        by_testbed.setdefault(tb, {})[label] = s
    for tb, methods in by_testbed.items():
        if "pure GP" in methods:
            gp_, greedy = methods["pure GP"], methods["greedy+GP"]
            print(
                f"\ntestbed {tb}: pure GP / greedy+GP episodes (medians; GP failures counted at "
                f"their budget): {gp_['median_learning'] / greedy['median_learning']:.1f}x to "
                f"learn, {gp_['median_episodes'] / greedy['median_episodes']:.1f}x with anti-bloat"
            )

    if not args.no_generalisation:
        print("\n| testbed | trained on | training episodes | wall (s) | size | unseen seeds won |")
        print("|---|---|---|---|---|---|")
        with tempfile.TemporaryDirectory() as tmp:
            for tb in testbeds:
                run, wins = generalisation(tb, args.workers, args.budget, Path(tmp))
                print(
                    f"| {tb} | 5 generated levels (seeds 100-104), γ = {run['fitness']:.3f} | "
                    f"{run['episodes']} | {run['wall']:.1f} | {run['size_after']} | {wins}/20 |",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
