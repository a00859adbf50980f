"""Size and compile time of traced code against plain code (issue 13: the traced compiler).

Compiles the Mario-like trees of ``bench/compile_speed.py`` (a fallback of rules, each a
sequence of a condition, a ``not`` condition and an action) and the same with every rule a
``sequence*`` (nodes with state), with ``trace=False`` and ``trace=True``, and prints the
generated lines, bytes, functions, the seconds of one compile (parse and check excluded;
best of ``--repeat``) and ticks per second on a stand-in context where no enemy or obstacle is
seen (every rule is tried, then the last ``right``).  The ``ratio`` column is traced ÷ plain
of the same tree, measured side by side in one run.

    python bench/traced_size.py [--nodes 10000] [--repeat 3] [--quick]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from compile_speed import source  # noqa: E402

import btc  # noqa: E402
from btc import ast  # noqa: E402
from btc.compiler import compile_program  # noqa: E402


class Ctx:
    """The platformer calls the trees make: nothing seen, every key press succeeds."""

    keys = 0

    def enemy(self, dx: int, dy: int) -> bool:
        return False

    obstacle = enemy

    def press(self, key: object) -> btc.Status:
        return btc.SUCCESS


def measure(program, trace: bool, repeat: int) -> tuple[int, int, int, float, float]:
    best = float("inf")
    tree = None
    for _ in range(repeat):
        start = time.perf_counter()
        tree = compile_program(program, trace=trace)
        best = min(best, time.perf_counter() - start)
    text = tree.source
    functions = sum(1 for line in text.splitlines() if line.startswith("def "))
    ctx = Ctx()
    ticks = 0
    start = time.perf_counter()
    while time.perf_counter() - start < 0.5:
        tree.tick(ctx)
        ticks += 1
    rate = ticks / (time.perf_counter() - start)
    return len(text.splitlines()), len(text), functions, best, rate


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--nodes", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="2,000 nodes, one repetition")
    args = parser.parse_args()
    if args.quick:
        args.nodes, args.repeat = 2_000, 1
    plain = source(args.nodes)
    trees = {"rules": plain, "rules, sequence*": plain.replace("sequence:", "sequence*:")}
    print(
        f"{'tree':<18} {'nodes':>7} {'code':<7} {'lines':>8} {'bytes':>10} {'defs':>6} {'s':>7} "
        f"{'ticks/s':>8}"
    )
    for name, text in trees.items():
        module = btc.parse(text, filename="bench.bt")
        program = btc.check(module).raise_for_errors()
        nodes = sum(ast.size(t.body) for t in module.trees)
        rows = {trace: measure(program, trace, args.repeat) for trace in (False, True)}
        for trace, (lines, size, defs, seconds, rate) in rows.items():
            label = "traced" if trace else "plain"
            print(
                f"{name:<18} {nodes:>7,} {label:<7} {lines:>8,} {size:>10,} {defs:>6,} "
                f"{seconds:>7.3f} {rate:>8,.0f}"
            )
        (pl, pb, pd, ps, pr), (tl, tb, td, ts, tr) = rows[False], rows[True]
        print(
            f"{'':<18} {'':>7} {'ratio':<7} {tl / pl:>8.2f} {tb / pb:>10.2f} "
            f"{td / max(pd, 1):>6.1f} {ts / ps:>7.2f} {tr / pr:>8.2f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
