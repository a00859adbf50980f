"""The compiler as a visitor against the compiler of another revision: same code, and how fast.

Loads ``btc/compiler.py`` as it is at ``--against`` (default ``main``; read with ``git show``)
beside the current one and generates the Python source of the same checked programs with both
-- the Mario-like files of ``compile_speed.py`` at 10,000 and 30,000 nodes, every ``.bt`` file of
``examples/`` (platformer vocabulary), and 300 random trees over the scripted vocabulary of
``tests/language/treegen.py`` (every control node, decorator and leaf kind, references, wide
nodes, 20- to 120-deep chains) -- each plain, ``inline=False`` and ``trace=True``.  It stops if
any source differs, then prints each compiler's CPU time (``time.process_time``: the machine is
shared) of generating the source (``_Generator.generate``, the part the visitor changed; Python's
own ``compile`` of the text is the same for both): the best of ``--rounds`` runs each, and the
median ratio (current / other) of runs made back to back in one process.

    python bench/compile_visitor.py [--against main] [--rounds 10] [--quick]
"""

from __future__ import annotations

import argparse
import gc
import glob
import importlib.util
import pathlib
import random
import statistics
import subprocess
import sys
import tempfile
import time

import btc
from btc import ast
from btc import compiler as current
from btc.recursion import deep_call

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
sys.path.insert(0, str(ROOT / "tests" / "language"))
from compile_speed import source as mario_source  # noqa: E402
from treegen import vocab as scripted  # noqa: E402

DECORATORS = ["not", "force_success", "force_failure", "repeat", "retry", "repeat*", "retry*"]
DECORATORS += ["gate", "limit"]  # treegen's function and stateful decorators


def load_compiler(revision: str):
    text = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{revision}:btc/compiler.py"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    folder = tempfile.mkdtemp(prefix="btc-compiler-")
    path = pathlib.Path(folder) / "compiler_other.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location("compiler_other", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def leaf(rng: random.Random, refs: list[str]) -> ast.Leaf:
    k = rng.randrange(7 if refs else 5)
    if k == 0:
        return ast.Leaf("c", (rng.randrange(4),))
    if k == 1:
        return ast.Leaf("a", (rng.randrange(4),))
    if k == 2:
        return ast.Leaf("w", (rng.randrange(4),))  # a stateful action
    if k == 3:
        return ast.Leaf("put", (rng.randrange(4), ast.Ref(rng.choice("xy"))))
    if k == 4:
        return ast.Leaf("even", (ast.Ref(rng.choice("xy")),))
    return ast.Leaf(rng.choice(refs), ())


def node(rng: random.Random, depth: int, refs: list[str], wide: bool = False) -> ast.Node:
    if depth <= 0 or rng.random() < 0.25:
        return leaf(rng, refs)
    k = rng.randrange(8)
    if wide and rng.random() < 0.05:  # past WIDE_CHILDREN: loops over runs of plain leaves
        kids = [
            ast.Leaf(rng.choice("ca"), (rng.randrange(4),))
            if rng.random() < 0.97
            else node(rng, 2, refs)
            for _ in range(2100)
        ]
    else:
        kids = [node(rng, depth - 1, refs, wide) for _ in range(rng.randint(k >= 2, 5))]
    if k == 0:
        return ast.Sequence(kids, memory=rng.random() < 0.3)
    if k == 1:
        return ast.Fallback(kids, memory=rng.random() < 0.3)
    if k == 2:
        return ast.Parallel(rng.randint(1, len(kids)), kids, rng.random() < 0.5)
    name = rng.choice(DECORATORS)
    if name in DECORATORS[:3]:
        args: tuple = ()
    else:
        args = (rng.choice([-1, 1, 2, 3]),) if name.endswith("*") else (rng.randint(1, 3),)
    return ast.Decorator(name, args, node(rng, depth - 1, refs, wide))


def chain(rng: random.Random, depth: int) -> ast.Node:
    """Past MAX_LEVEL, MAX_EXPR_DEPTH and LONG_ID (long traced ids get names)."""
    tree: ast.Node = ast.Leaf("c", (0,))
    for _ in range(depth):
        tree = rng.choice([ast.Sequence, ast.Fallback])([node(rng, 1, []), tree, node(rng, 1, [])])
    return tree


def programs() -> list[tuple[str, list]]:
    from btc.stdlib.platformer import vocabulary as platformer

    def check(source, vocabularies, **kw):
        module = source if isinstance(source, ast.Module) else btc.parse(source, **kw)
        return btc.check(module, vocabularies).raise_for_errors()

    groups = [
        (f"compile_speed.py, {n:,} nodes", [check(mario_source(n), [platformer])])
        for n in (10_000, 30_000)
    ]
    examples = []
    paths = sorted(glob.glob(str(ROOT / "examples" / "**" / "*.bt"), recursive=True))
    for path in paths:
        text = pathlib.Path(path).read_text()
        try:
            examples.append(check(text, [platformer], filename=path))
        except btc.BTError as error:
            print(f"skipped {path}: {error}")
    groups.append((f"{len(examples)} examples/ files", examples))
    rng = random.Random(14)
    randoms = []
    for i in range(300):
        names = [f"t{j}" for j in range(rng.randint(1, 3))]
        trees = [
            ast.TreeDef(name, node(rng, rng.randint(1, 6), names[j + 1 :], wide=i % 10 == 0))
            for j, name in enumerate(names)
        ]
        randoms.append(check(ast.Module((), trees), [scripted]))
    for depth in (20, 35, 60, 120):
        randoms.append(check(ast.Module((), [ast.TreeDef("main", chain(rng, depth))]), [scripted]))
    groups.append((f"{len(randoms)} random trees", randoms))
    return groups


def generate(module, program, mode: str) -> str:
    if mode == "trace":
        gen = module._TracedGenerator(program)
    else:
        gen = module._Generator(program, inline=mode == "plain")
    return deep_call(gen.generate, depth=10_000)


def cpu(module, group: list, mode: str) -> float:
    gc.collect()
    start = time.process_time()
    for program in group:
        generate(module, program, mode)
    return time.process_time() - start


def paired(other, group: list, mode: str, rounds: int) -> tuple[float, float, float]:
    """(best time of other, best of current, median of current / other over rounds of the two
    run back to back, in alternating order): a ratio of neighbours is steadier than one of
    bests on a machine whose load changes from second to second."""
    a_times, b_times, ratios = [], [], []
    for r in range(rounds):
        if r % 2:
            b, a = cpu(current, group, mode), cpu(other, group, mode)
        else:
            a, b = cpu(other, group, mode), cpu(current, group, mode)
        a_times.append(a)
        b_times.append(b)
        ratios.append(b / a)
    return min(a_times), min(b_times), statistics.median(ratios)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", default="main", help="git revision (default: main)")
    parser.add_argument("--rounds", type=int, default=10, help="paired runs per row")
    parser.add_argument("--quick", action="store_true", help="2 rounds (make bench)")
    args = parser.parse_args()
    if args.quick:
        args.rounds = 2
    other = load_compiler(args.against)
    groups = programs()
    modes = ("plain", "no-inline", "trace")
    compared = 0
    for label, group in groups:
        for program in group:
            for mode in modes:
                if generate(current, program, mode) != generate(other, program, mode):
                    print(f"DIFFERENT source: {label}, {mode}, tree {program.root.name}")
                    return 1
                compared += 1
    print(f"{compared} sources byte-identical to {args.against}'s")
    print(
        f"{'':34} {'mode':>9} {args.against + ' ms':>10} {'now ms':>9} "
        f"{'median now/' + args.against:>17}"
    )
    for label, group in groups:
        for mode in modes:
            a, b, ratio = paired(other, group, mode, args.rounds)
            print(f"{label:34} {mode:>9} {1e3 * a:10.1f} {1e3 * b:9.1f} {ratio:17.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
