"""Ticks and halts of 10,000-deep trees, compiled and interpreted, in one process (issue 13).

Five trees 10,000 levels deep: nested ``sequence*(…, done)`` over a stateful action, nested
``repeat(2)`` over it, a chain of 10,000 tree references ending in it, and two with no state
above it: nested ``not`` and nested (reactive) ``sequence(…, done)``.  For each,
``btc.compile`` and ``btc.Interpreter``: CPU seconds to build, to tick 20 times (the action
RUNNING, then SUCCESS, in turn) and to halt (after a RUNNING tick).  Then the interpreter's
microseconds per tick on the Mario-like tree of bench/tick_speed.py, plain and with
``record=True`` (what the learner's anti-bloat pass uses), to see that ordinary trees do not
tick slower.  It uses only the public API, so the same script measures another checkout:
``PYTHONPATH=<export of main> python bench/deep_ticks.py``.

    python bench/deep_ticks.py [--quick]    # --quick: 2,000 levels instead of 10,000
"""

from __future__ import annotations

import argparse
import json
import random
import sys
import time
from pathlib import Path

import btc
from btc import ast
from btc.status import RUNNING, SUCCESS

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tick_speed  # noqa: E402  (the Mario-like tree and its vocabulary)

vocab = btc.Vocabulary("deep")


@vocab.action
class work(btc.StatefulAction):
    """RUNNING or SUCCESS as the context says; counts its halts."""

    def tick(self, ctx) -> btc.Status:
        return ctx.outcome

    def halt(self, ctx) -> None:
        ctx.halts += 1


@vocab.action
def done(ctx) -> btc.Status:
    return SUCCESS


class Ctx:
    def __init__(self, outcome: btc.Status) -> None:
        self.outcome = outcome
        self.halts = 0


def trees(depth: int) -> dict[str, ast.Node | ast.Module]:
    leaf = ast.Leaf("work")
    sequences: ast.Node = leaf
    repeats: ast.Node = leaf
    nots: ast.Node = leaf
    plain: ast.Node = leaf
    for _ in range(depth):
        sequences = ast.Sequence([sequences, ast.Leaf("done")], memory=True)
        repeats = ast.Decorator("repeat", (2,), repeats)
        nots = ast.Decorator("not", (), nots)
        plain = ast.Sequence([plain, ast.Leaf("done")])
    chain = [ast.TreeDef(f"t{i}", ast.Leaf(f"t{i + 1}")) for i in range(depth)]
    chain.append(ast.TreeDef(f"t{depth}", leaf))
    return {
        "sequence* nest": sequences,
        "repeat(2) nest": repeats,
        "reference chain": ast.Module((), tuple(chain)),
        # no state above the action: generated code until issue 13's "no recursion" change
        # sent every tree deeper than DEEP_TICK to the evaluator
        "not nest": nots,
        "sequence nest": plain,
    }


def cpu(fn):
    start = time.process_time()
    result = fn()
    return time.process_time() - start, result


def deep_rows(depth: int) -> dict[str, list[float]]:
    rows = {}
    outcomes = [RUNNING, SUCCESS] * 10
    for name, source in trees(depth).items():
        for how, make in (("compiled", btc.compile), ("interpreted", btc.Interpreter)):
            build, tree = cpu(lambda make=make, source=source: make(source, [vocab]))
            ticks, _ = cpu(lambda tree=tree: [tree.tick(Ctx(o)) for o in outcomes])
            tree.tick(Ctx(RUNNING))
            ctx = Ctx(RUNNING)
            halt, _ = cpu(lambda tree=tree, ctx=ctx: tree.halt(ctx))
            assert ctx.halts == 1, (name, how, ctx.halts)
            rows[f"{name} {how}"] = [round(build, 3), round(ticks / 20 * 1000, 2), round(halt, 4)]
    return rows


def interpreter_rows(rounds: int) -> dict[str, float]:
    rng = random.Random(1)
    observations = [[rng.random() < 0.3 for _ in range(50)] for _ in range(200)]
    best: dict[str, float] = {}
    for _ in range(rounds):
        for record in (False, True):
            tree = btc.Interpreter(tick_speed.MARIO, [tick_speed.PLAIN], record=record)
            contexts = [tick_speed.Ctx(o) for o in observations]
            start = time.process_time()  # CPU time: the machine is shared
            for _ in range(10):
                for ctx in contexts:
                    tree.tick(ctx)
            micros = (time.process_time() - start) / (10 * len(contexts)) * 1e6
            key = "mario record" if record else "mario plain"
            best[key] = round(min(best.get(key, micros), micros), 2)
    return best


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="2,000 levels instead of 10,000")
    args = parser.parse_args()
    depth = 2_000 if args.quick else 10_000
    print(f"{'tree':32} {'build CPU s':>11} {'tick ms':>9} {'halt CPU s':>10}   ({depth} deep)")
    rows = deep_rows(depth)
    for name, (build, tick, halt) in rows.items():
        print(f"{name:32} {build:11.3f} {tick:9.2f} {halt:10.4f}")
    micros = interpreter_rows(5)
    for name, value in micros.items():
        print(f"interpreter, {name:19} {value:8.2f} us/tick (CPU, best of 5 rounds of 2,000 ticks)")
    print(json.dumps({"depth": depth, "deep": rows, "interpreter_us_per_tick": micros}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
