"""btc.jsontext against Python's json on a big stack: same text and values, and how fast.

Before issue 13's "no recursion" change, ``btc convert`` wrote and read JSON with ``json.dumps``
/ ``json.loads`` run through ``btc.recursion.deep_call`` (a thread with a 512 MB stack); now
:mod:`btc.jsontext` does, with ``json`` itself up to 200 levels of nesting and an explicit stack
past that.  For each module -- examples/mario.bt, a tree 10,000 levels deep (every kind of
node), a chain of 10,000 references, a sequence of 100,000 actions -- this checks that both
give the same text (indented as ``to_json`` indents it) and the same data back, then prints
the CPU time (``time.process_time``: the machine is shared) of each, best of ``--repeat``,
and the ratio (jsontext / json).

    python bench/json_text.py [--repeat 5] [--quick]
"""

from __future__ import annotations

import argparse
import gc
import json
import sys
import time
from pathlib import Path

from btc import ast, jsontext
from btc.convert.json import MAX_INDENTED_DEPTH, module_to_data
from btc.parser import parse_file
from btc.recursion import deep_call

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests" / "language"))
sys.path.insert(0, str(ROOT / "tests"))
from test_no_recursion import deep_tree, reference_chain  # noqa: E402


def wide(n: int) -> ast.Module:
    body = ast.Sequence([ast.Leaf("a", (i % 7,)) for i in range(n)])
    return ast.Module((), (ast.TreeDef("main", body),))


def best(fn, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        gc.collect()
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return min(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="one repetition (make bench)")
    args = parser.parse_args()
    if args.quick:
        args.repeat = 1
    cases = {
        "examples/mario.bt": parse_file(ROOT / "examples" / "mario.bt"),
        "10,000 deep": deep_tree(10_000),
        "10,000 reference chain": reference_chain(10_000),
        "100,000 wide": wide(100_000),
    }
    print(f"{'module':24} {'way':6} {'json ms':>9} {'jsontext ms':>12} {'ratio':>6}")
    for label, module in cases.items():
        data = module_to_data(module)
        deepest = max(ast.depth(t.body) for t in module.trees)
        indent = 2 if deepest <= MAX_INDENTED_DEPTH else None
        nesting = 2 * deepest + 5

        def old_dumps(data=data, indent=indent):
            return deep_call(json.dumps, data, indent=indent, ensure_ascii=False, allow_nan=False)

        def new_dumps(data=data, indent=indent, nesting=nesting):
            return jsontext.dumps(data, indent=indent, depth=nesting)

        text = old_dumps()
        if new_dumps() != text:
            print(f"{label}: the texts differ")
            return 1

        def old_loads(text=text):
            return deep_call(json.loads, text)

        def new_loads(text=text):
            return jsontext.loads(text)

        if jsontext.dumps(new_loads(), indent=indent) != text:
            print(f"{label}: the data read differ")
            return 1
        for way, old, new in (("write", old_dumps, new_dumps), ("read", old_loads, new_loads)):
            t_old = t_new = float("inf")
            for _ in range(2):  # alternate, so that neither always runs on a warmer machine
                t_old = min(t_old, best(old, args.repeat))
                t_new = min(t_new, best(new, args.repeat))
            print(
                f"{label:24} {way:6} {t_old * 1000:9.2f} {t_new * 1000:12.2f} {t_new / t_old:6.2f}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
