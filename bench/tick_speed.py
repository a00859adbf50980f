"""Tick speed of compiled trees against hand-written Python and py_trees (issue 2).

Three trees: a Mario-like controller (a fallback of 6 sequences of 1-3 conditions and an action,
24 nodes, conditions reading a 50-element observation), a chain 50 deep, and a fallback of 1,000
conditions.  For each: the compiled tree, the equivalent hand-written Python (the if/return code a
person would type, calling the same leaf functions), the same with the leaf bodies inlined, btc
with the vocabulary's inline templates, and py_trees 2.x (memoryless composites, tick_once).
All of them are first run on the same observations and must return identical statuses on every
tick; then each is timed side by side in this one run, and the ratios are printed.

    python bench/tick_speed.py [--quick]
"""

from __future__ import annotations

import argparse
import random
import sys
import time

import btc
from btc import ast
from btc.status import FAILURE, RUNNING, SUCCESS


class Ctx:
    __slots__ = ("obs", "keys")

    def __init__(self, obs):
        self.obs = obs
        self.keys = 0

    def press(self, k):
        self.keys |= k
        return SUCCESS


def make_vocab(inline: bool) -> btc.Vocabulary:
    v = btc.Vocabulary("bench")
    opts = {"inline": "{ctx}.obs[{i}]"} if inline else {}

    @v.condition(**opts)
    def cell(ctx, i: int) -> bool:
        return ctx.obs[i]

    @v.action(**({"inline": "{ctx}.press({k})"} if inline else {}))
    def press(ctx, k: int) -> btc.Status:
        ctx.keys |= k
        return SUCCESS

    @v.action
    def wait(ctx) -> btc.Status:
        return RUNNING

    return v


PLAIN = make_vocab(False)
INLINE = make_vocab(True)
cell = PLAIN["cell"].function
press = PLAIN["press"].function
wait = PLAIN["wait"].function


def C(i):
    return ast.Leaf("cell", (i,))


def P(k):
    return ast.Leaf("press", (k,))


# -- tree 1: the Mario-like controller ------------------------------------------------------------
MARIO = ast.Fallback(
    [
        ast.Sequence([C(13), C(38), P(8)]),
        ast.Sequence([C(12), ast.Decorator("not", (), C(37)), P(16)]),
        ast.Sequence([C(38), C(33), P(17)]),
        ast.Sequence([ast.Decorator("not", (), C(42)), C(7), P(18)]),
        ast.Sequence([C(14), P(1)]),
        ast.Sequence([C(49), ast.Decorator("not", (), C(10)), ast.Leaf("wait")]),
        P(2),
    ]
)


def mario_hand(ctx):
    if cell(ctx, 13) and cell(ctx, 38):
        return press(ctx, 8)
    if cell(ctx, 12) and not cell(ctx, 37):
        return press(ctx, 16)
    if cell(ctx, 38) and cell(ctx, 33):
        return press(ctx, 17)
    if not cell(ctx, 42) and cell(ctx, 7):
        return press(ctx, 18)
    if cell(ctx, 14):
        return press(ctx, 1)
    if cell(ctx, 49) and not cell(ctx, 10):
        return wait(ctx)
    return press(ctx, 2)


def mario_inlined(ctx):
    obs = ctx.obs
    if obs[13] and obs[38]:
        ctx.keys |= 8
        return SUCCESS
    if obs[12] and not obs[37]:
        ctx.keys |= 16
        return SUCCESS
    if obs[38] and obs[33]:
        ctx.keys |= 17
        return SUCCESS
    if not obs[42] and obs[7]:
        ctx.keys |= 18
        return SUCCESS
    if obs[14]:
        ctx.keys |= 1
        return SUCCESS
    if obs[49] and not obs[10]:
        return RUNNING
    ctx.keys |= 2
    return SUCCESS


# -- tree 2: a chain 50 deep: sequence(c, fallback(c, sequence(c, ...))) ---------------------------
DEPTH = 50


def chain_tree() -> ast.Node:
    node: ast.Node = P(4)
    for level in range(DEPTH - 1, -1, -1):
        # Conditions that let the tick go all the way down most of the time.
        if level % 2 == 0:
            node = ast.Sequence([ast.Decorator("not", (), C(level % 50)), node])
        else:
            node = ast.Fallback([C(level % 50), node])
    return node


def chain_source(inlined: bool) -> str:
    # What a person types: one test per level, returning as soon as the answer is known.
    lines = ["def chain(ctx):"]
    if inlined:
        lines.append("    obs = ctx.obs")
    for level in range(DEPTH):
        test = f"obs[{level % 50}]" if inlined else f"cell(ctx, {level % 50})"
        if level % 2 == 0:
            lines.append(f"    if {test}: return FAILURE")
        else:
            lines.append(f"    if {test}: return SUCCESS")
    lines.append("    ctx.keys |= 4\n    return SUCCESS" if inlined else "    return press(ctx, 4)")
    return "\n".join(lines)


# -- tree 3: a fallback of 1,000 conditions -----------------------------------------------------
WIDE = 1000


def wide_tree() -> ast.Node:
    return ast.Fallback([C((i * 7) % 50) for i in range(WIDE)] + [P(2)])


def wide_source(inlined: bool) -> str:
    lines = ["def wide(ctx):"]
    if inlined:
        lines.append("    obs = ctx.obs")
    for i in range(WIDE):
        test = f"obs[{(i * 7) % 50}]" if inlined else f"cell(ctx, {(i * 7) % 50})"
        lines.append(f"    if {test}: return SUCCESS")
    lines.append("    ctx.keys |= 2\n    return SUCCESS" if inlined else "    return press(ctx, 2)")
    return "\n".join(lines)


def define(source: str, name: str):
    ns = {"cell": cell, "press": press, "SUCCESS": SUCCESS, "FAILURE": FAILURE}
    exec(source, ns)
    return ns[name]


# -- py_trees ----------------------------------------------------------------------------
def py_trees_tree(node: ast.Node, box: list):
    import py_trees

    status = {
        SUCCESS: py_trees.common.Status.SUCCESS,
        FAILURE: py_trees.common.Status.FAILURE,
        RUNNING: py_trees.common.Status.RUNNING,
    }

    class Leaf(py_trees.behaviour.Behaviour):
        def __init__(self, leaf: ast.Leaf):
            super().__init__(name=leaf.name)
            self.fn = PLAIN[leaf.name].function
            self.args = leaf.args
            self.condition = PLAIN[leaf.name].kind == "condition"

        def update(self):
            result = self.fn(box[0], *self.args)
            if self.condition:
                result = SUCCESS if result else FAILURE
            return status[result]

    def build(n):
        if isinstance(n, ast.Leaf):
            return Leaf(n)
        if isinstance(n, ast.Decorator):
            return py_trees.decorators.Inverter(name="not", child=build(n.child))
        kids = [build(c) for c in n.children]
        if isinstance(n, ast.Sequence):
            return py_trees.composites.Sequence("seq", memory=False, children=kids)
        return py_trees.composites.Selector("sel", memory=False, children=kids)

    root = build(node)
    back = {v: k for k, v in status.items()}

    def tick(ctx):
        box[0] = ctx
        root.tick_once()
        return back[root.status]

    return tick


def timed(fn, ctxs, repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        for ctx in ctxs:
            fn(ctx)
        best = min(best, time.perf_counter() - start)
    return best / len(ctxs)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer ticks (a smoke run)")
    args = parser.parse_args()
    rng = random.Random(2024)
    n_ticks = 300 if args.quick else 3000
    # Observations mostly empty, as in a game: each cell true with probability 0.02.
    ctxs = [Ctx([rng.random() < 0.02 for _ in range(50)]) for _ in range(n_ticks)]
    cases = [
        ("mario (24 nodes)", MARIO, mario_hand, mario_inlined),
        (
            "chain 50 deep",
            chain_tree(),
            define(chain_source(False), "chain"),
            define(chain_source(True), "chain"),
        ),
        (
            "fallback of 1000",
            wide_tree(),
            define(wide_source(False), "wide"),
            define(wide_source(True), "wide"),
        ),
    ]
    print(
        f"{n_ticks} ticks per measurement, best of interleaved rounds "
        "(ratios: >1 means btc is faster)\n"
    )
    header = (
        f"{'tree':<18} {'btc µs':>8} {'hand µs':>8} {'inl µs':>8} {'btc-inl':>8} "
        f"{'py_trees':>9} | {'btc/hand':>8} {'inl/inl':>8} {'vs py_trees':>11}"
    )
    print(header)
    print("-" * len(header))
    failures = 0
    for name, node, hand, inlined in cases:
        tree = btc.compile(node, [PLAIN])
        tree_inline = btc.compile(node, [INLINE])
        pyt = py_trees_tree(node, [None])
        impls = [tree.tick, hand, inlined, tree_inline.tick, pyt]
        for ctx in ctxs:  # identical statuses on every tick, before any timing
            results = {fn(ctx) for fn in impls}
            if len(results) != 1:
                print(f"MISMATCH on {name}: {results}", file=sys.stderr)
                return 1
        repeat = 3 if args.quick else 7
        pyt_ctxs = ctxs[: max(50, len(ctxs) // 10)]
        # Interleaved rounds, best of each: load from other processes hits all alike.
        best = [float("inf")] * 5
        for _ in range(repeat):
            for k, fn in enumerate(impls):
                best[k] = min(best[k], timed(fn, pyt_ctxs if k == 4 else ctxs, 1))
        t_btc, t_hand, t_inl, t_btc_inl, t_pyt = best
        r_hand = t_hand / t_btc
        r_inl = t_inl / t_btc_inl
        r_pyt = t_pyt / t_btc
        print(
            f"{name:<18} {t_btc * 1e6:8.2f} {t_hand * 1e6:8.2f} {t_inl * 1e6:8.2f} "
            f"{t_btc_inl * 1e6:8.2f} {t_pyt * 1e6:9.1f} | {r_hand:8.2f} {r_inl:8.2f} {r_pyt:10.0f}x"
        )
        failures += r_hand < 0.8 or r_pyt < 100
    print(
        "\ntargets: btc/hand >= 0.8 and >= 100x py_trees on every tree:",
        "met" if not failures else f"missed on {failures} tree(s)",
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
