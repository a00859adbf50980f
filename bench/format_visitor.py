"""The formatter as a visitor against the formatter of another revision: same text, and how fast.

Loads ``btc/formatter.py`` as it is at ``--against`` (default ``main``; read with ``git show``)
beside the current one, formats the same parsed modules with both -- every ``.bt`` file of the
repository, block-form and compact-form files of 10,000 nodes, a 10,000-deep tree, each
without its source text and comments -- checks the texts are byte-identical, and prints each
one's CPU time (``time.process_time``: the machine is shared) and the ratio (current / other),
measured alternately in one run (best of ``--repeat``).

    python bench/format_visitor.py [--against main] [--repeat 3] [--quick]
"""

from __future__ import annotations

import argparse
import gc
import importlib.util
import pathlib
import subprocess
import sys
import tempfile
import time

from btc import formatter as current
from btc.ast import Module
from btc.parser import parse, parse_file

ROOT = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "bench"))
from parse_speed import block_source, compact_source  # noqa: E402

DEEP = "tree t: " + "sequence(" * 10_000 + "x" + ")" * 10_000


def load_formatter(revision: str):
    text = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{revision}:btc/formatter.py"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    folder = tempfile.mkdtemp(prefix="btc-formatter-")
    path = pathlib.Path(folder) / "formatter_other.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location("formatter_other", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def best(fn, arg, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        gc.collect()
        start = time.process_time()
        fn(arg)
        times.append(time.process_time() - start)
    return min(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", default="main", help="git revision (default: main)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="one repetition (make bench)")
    args = parser.parse_args()
    if args.quick:
        args.repeat = 1
    other = load_formatter(args.against)
    files = sorted(p for p in ROOT.rglob("*.bt") if ".venv" not in p.parts)
    modules = []
    for path in files:
        try:
            modules.append(parse_file(path))
        except Exception:  # deliberately broken examples
            continue
    cases = [
        (f"{len(modules)} repository .bt files", modules),
        ("block form, 10,000 nodes", [parse(block_source(10_000))]),
        ("compact form, 10,000 nodes", [parse(compact_source(10_000))]),
        ("10,000 nested sequences", [parse(DEEP)]),
    ]
    # Without the source text (and comments): the formatter keeps a parsed file's layout
    # (docs/language.md, "Canonical format"), which a revision before that did not, so the two
    # agree on layout-free modules, and those are what is timed.
    cases = [(label, [Module(m.imports, m.trees) for m in group]) for label, group in cases]
    for label, group in cases:
        for m in group:
            if current.format(m) != other.format(m):
                raise SystemExit(f"{label}: the texts differ ({m.filename})")
            for width in (40, 100):
                if current.format(m, width=width) != other.format(m, width=width):
                    raise SystemExit(f"{label}: the texts differ at width {width}")

        def run_all(fmt, group=group):
            for m in group:
                fmt(m)

        t_other = t_current = float("inf")
        for _ in range(2):  # alternate, so that neither always runs on a warmer machine
            t_other = min(t_other, best(lambda _, f=other.format: run_all(f), None, args.repeat))
            t_current = min(
                t_current, best(lambda _, f=current.format: run_all(f), None, args.repeat)
            )
        print(
            f"{label:32} identical  {args.against} {t_other * 1000:8.1f} ms"
            f"  visitor {t_current * 1000:8.1f} ms  ratio {t_current / t_other:5.2f}"
        )


if __name__ == "__main__":
    main()
