"""Parse and format speed of .bt text: block form, compact form, deep trees, a 1 MB line.

Prints nodes per second for 1,000 / 10,000 / 100,000-node files and the ratio of the time per node
at 100k to that at 1k (near 1 means linear), measured side by side in one run.

    python bench/parse_speed.py [--quick]
"""

from __future__ import annotations

import argparse
import gc
import time

from btc import ast
from btc.formatter import format
from btc.parser import parse


def block_source(n_nodes: int) -> str:
    """Trees of 50 rules, each a sequence of a condition, a negated condition and an action."""
    lines = []
    rules = max(1, n_nodes // 5)
    for start in range(0, rules, 50):
        lines += [f"tree t{start}:", "    fallback:  # rules"]
        for k in range(start, min(rules, start + 50)):
            lines += [
                "        sequence:",
                f"            enemy({k % 5 - 2}, {k % 3 - 1})  # why",
                "            not obstacle(1, 0)",
                "            jump",
            ]
    return "\n".join(lines) + "\n"


def compact_source(n_nodes: int) -> str:
    """One line: a sequence of leaves with arguments."""
    return "tree t: sequence(" + ", ".join(f"f({i}, 1.5)" for i in range(n_nodes - 1)) + ")\n"


def timed(fn, *args) -> tuple[float, object]:
    gc.collect()  # do not bill one run for the garbage of the previous one
    start = time.perf_counter()
    result = fn(*args)
    return time.perf_counter() - start, result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="stop at 10,000 nodes")
    args = parser.parse_args()
    sizes = [1_000, 10_000] if args.quick else [1_000, 10_000, 100_000]
    parse("tree warm: a\n")
    for name, make in (("block", block_source), ("compact", compact_source)):
        per_node = {}
        for n in sizes:
            text = make(n)
            t_parse, module = timed(parse, text)
            nodes = sum(ast.size(t.body) for t in module.trees)
            t_format, _ = timed(format, module)
            per_node[n] = t_parse / nodes
            rate_parse, rate_format = nodes / t_parse, nodes / t_format
            print(
                f"{name:8} {nodes:>7} nodes  parse {t_parse:7.3f}s ({rate_parse:>9,.0f} nodes/s)"
                f"  format {t_format:6.3f}s ({rate_format:>9,.0f} nodes/s)"
            )
        growth = per_node[sizes[-1]] / per_node[1_000]
        print(f"{name:8} time per node, {sizes[-1]:,} vs 1,000: x{growth:.2f}")
    for label, text in (
        ("10,000 nested `not`", "tree t: " + "not " * 10_000 + "x\n"),
        ("10,000 nested sequences", "tree t: " + "sequence(" * 10_000 + "x" + ")" * 10_000 + "\n"),
        ("1 MB line of leaves", compact_source(250_000)),
    ):
        t_parse, module = timed(parse, text)
        t_format, _ = timed(format, module)
        print(f"{label:26} parse {t_parse:6.3f}s  format {t_format:6.3f}s")


if __name__ == "__main__":
    main()
