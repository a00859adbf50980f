"""Rendering speed: a 1,000-node tree to DOT and to SVG (issue 5 target: SVG in under 2 s).

Run: ``.venv/bin/python bench/render_speed.py [NODES]``.  Prints the seconds of each step and
the share of the total spent in btc's own DOT writer versus graphviz's layout, measured side by
side in one run.
"""

from __future__ import annotations

import random
import shutil
import sys
import time

from btc.ast import Decorator, Fallback, Leaf, Module, Node, Parallel, Sequence, TreeDef, size
from btc.render import run_dot, to_dot


def random_tree(nodes: int, seed: int = 1) -> Node:
    """A tree of exactly ``nodes`` nodes, controls of 2-5 children, in the style of a learnt
    Mario tree (mostly sequences and fallbacks over conditions and actions)."""
    rng = random.Random(seed)
    leaves = ["right", "jump", "shoot", "left", "crouch"]

    def build(budget: int) -> Node:
        if budget == 1:
            if rng.random() < 0.5:
                return Leaf("enemy", (rng.randint(-2, 2), rng.randint(-2, 2)))
            return Leaf(rng.choice(leaves))
        if budget == 2:
            return Decorator("not", (), build(1))
        width = min(budget - 1, rng.randint(2, 5))
        shares = [1] * width
        for _ in range(budget - 1 - width):
            shares[rng.randrange(width)] += 1
        children = [build(s) for s in shares]
        kind = rng.random()
        if kind < 0.45:
            return Sequence(children, memory=rng.random() < 0.1)
        if kind < 0.9:
            return Fallback(children)
        return Parallel(rng.randint(1, width), children)

    return build(nodes)


def main() -> None:
    args = [a for a in sys.argv[1:] if a != "--quick"]  # --quick (make bench): the default size
    nodes = int(args[0]) if args else 1000
    body = random_tree(nodes)
    module = Module((), (TreeDef("main", body),))
    print(f"tree: {size(body)} nodes")
    start = time.perf_counter()
    text = to_dot(module)
    dot_seconds = time.perf_counter() - start
    print(f"to_dot: {dot_seconds:.3f} s ({len(text):,} characters)")
    if shutil.which("dot") is None:
        print("graphviz 'dot' not found: SVG not measured")
        return
    start = time.perf_counter()
    svg = run_dot(text, "svg")
    layout_seconds = time.perf_counter() - start
    total = dot_seconds + layout_seconds
    print(f"dot -Tsvg: {layout_seconds:.3f} s ({len(svg):,} bytes)")
    print(f"to_svg total: {total:.3f} s (target < 2 s: {'met' if total < 2 else 'MISSED'})")
    print(f"share in btc's DOT writer: {dot_seconds / total:.1%}")


if __name__ == "__main__":
    main()
