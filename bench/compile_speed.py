"""Parse + check + compile speed of .bt files from 1,000 to 100,000 nodes (issue 2).

The files are Mario-like controllers in block form: a fallback of rules, each a sequence of two
conditions (one under `not`) and an action, split over a few trees that reference each other.
Prints the time of each phase and nodes per second, and how the time per node changes from 1k to
100k nodes (a ratio near 1 means linear growth).

    python bench/compile_speed.py [--quick]
"""

from __future__ import annotations

import argparse
import random
import sys
import time

import btc
from btc import ast


def source(n_nodes: int, seed: int = 1) -> str:
    rng = random.Random(seed)
    rules_per_tree = 200
    n_rules = max(1, n_nodes // 5)
    actions = ["right", "left", "jump", "shoot", "crouch"]
    trees = []
    for t in range(0, n_rules, rules_per_tree):
        lines = [f"tree part{t // rules_per_tree}:", "    fallback:"]
        for _ in range(min(rules_per_tree, n_rules - t)):
            dx, dy = rng.randint(-2, 2), rng.randint(-2, 2)
            lines += [
                "        sequence:",
                f"            enemy({dx}, {dy})",
                f"            not obstacle({rng.randint(-2, 2)}, {rng.randint(-2, 2)})",
                f"            {rng.choice(actions)}",
            ]
        trees.append("\n".join(lines))
    parts = ", ".join(f"part{i}" for i in range(len(trees)))
    main = f"tree main: fallback({parts}, right)"
    return "import platformer\n\n" + main + "\n\n" + "\n\n".join(trees) + "\n"


def measure(n: int) -> tuple[int, float, float, float]:
    text = source(n)
    t0 = time.perf_counter()
    module = btc.parse(text, filename=f"bench-{n}.bt")
    t1 = time.perf_counter()
    report = btc.check(module)
    program = report.raise_for_errors()
    t2 = time.perf_counter()
    from btc.compiler import compile_program

    compile_program(program)
    t3 = time.perf_counter()
    nodes = sum(ast.size(t.body) for t in module.trees)
    return nodes, t1 - t0, t2 - t1, t3 - t2


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="stop at 10,000 nodes")
    args = parser.parse_args()
    sizes = [1_000, 3_000, 10_000, 30_000] + ([] if args.quick else [100_000])
    measure(500)  # warm up: grammar construction, imports
    print(
        f"{'nodes':>8} {'parse s':>8} {'check s':>8} {'compile s':>9} {'total s':>8} "
        f"{'nodes/s':>9} {'µs/node':>8}"
    )
    per_node = {}
    for n in sizes:
        best = None
        for _ in range(3 if n <= 10_000 else 1):
            result = measure(n)
            if best is None or sum(result[1:]) < sum(best[1:]):
                best = result
        nodes, tp, tc, tk = best
        total = tp + tc + tk
        per_node[n] = total / nodes
        print(
            f"{nodes:8d} {tp:8.3f} {tc:8.3f} {tk:9.3f} {total:8.3f} {nodes / total:9.0f} "
            f"{1e6 * total / nodes:8.1f}"
        )
    first, last = sizes[0], sizes[-1]
    print(
        f"\ntime per node at {last:,} / at {first:,} nodes: "
        f"{per_node[last] / per_node[first]:.2f} (1.0 = perfectly linear)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
