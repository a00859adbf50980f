"""``btc render``, ``stats`` and ``convert`` against another revision: the cost of labelling leaves.

``btc.kinds.leaf_kinds`` (what render and stats ask whether a leaf is an action, a condition or
a tree reference) used to run the whole checker; it now loads the module's scope
(``btc.scope``) only.  This runs each command in a fresh process (``python -m btc``) once with
the code of ``--against`` (default ``main``: an export made with ``git archive``, run from its
own folder, which ``python -m btc`` takes before the install) and once with the current
checkout, in turn first, ``--rounds`` times, and prints the median CPU time (user + system of
the child, ``os.wait4``: the machine is shared) of each and the median of the ratios of the
runs made back to back (current / other).  Inputs: ``examples/mario.bt`` and the
100,000-wide files of ``bench/hostile.py`` (a sequence of actions, a fallback of conditions).
A second table times the labelling alone, in this process: what ``leaf_kinds`` did before
(``btc.check`` of the module, and the vocabularies' entries as the fallback) against what it
does now, on the parsed module (best of ``--rounds``, CPU time).

    python bench/kinds_speed.py [--against main] [--rounds 3] [--commands render,stats] [--quick]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import btc
from btc.kinds import leaf_kinds, vocabulary_entries

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
from hostile import wide, wide_conditions  # noqa: E402


def export(revision: str) -> Path:
    folder = Path(tempfile.mkdtemp(prefix="btc-kinds-"))
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", revision], check=True, capture_output=True
    ).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def cpu(checkout: Path, argv: list[str]) -> float:
    """CPU seconds of ``python -m btc ARGV`` run from ``checkout`` (its ``btc`` is imported)."""
    with tempfile.TemporaryFile() as err:
        child = subprocess.Popen(
            [sys.executable, "-m", "btc", *argv],
            cwd=checkout,
            stdout=subprocess.DEVNULL,
            stderr=err,
        )
        _, status, usage = os.wait4(child.pid, 0)
        if os.waitstatus_to_exitcode(status) != 0:
            err.seek(0)
            sys.exit(f"{checkout}: btc {' '.join(argv)} failed:\n{err.read().decode()[-2000:]}")
    return usage.ru_utime + usage.ru_stime


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--against", default="main", help="git revision (default: main)")
    parser.add_argument("--rounds", type=int, default=3, help="runs of each command and revision")
    parser.add_argument(
        "--quick", action="store_true", help="one round, 10,000-wide files (make bench)"
    )
    parser.add_argument(
        "--commands",
        default="render,stats,convert",
        help="which commands to time (default render,stats,convert)",
    )
    args = parser.parse_args()
    width = 10_000 if args.quick else 100_000
    if args.quick:
        args.rounds = 1
    other = export(args.against)
    tmp = Path(tempfile.mkdtemp(prefix="btc-kinds-in-"))
    (tmp / "wide.bt").write_text(wide(width))
    (tmp / "widec.bt").write_text(wide_conditions(width))
    out = str(tmp / "out")
    inputs = [("mario.bt", str(ROOT / "examples" / "mario.bt"))]
    k = f"{width // 1000}k"
    inputs += [(f"{k} wide.bt", str(tmp / "wide.bt")), (f"{k} wide cond.bt", str(tmp / "widec.bt"))]
    rows = []
    for label, path in inputs:
        rows += [
            (label, ["render", path, "-o", out + ".dot"]),
            (label, ["stats", path]),
            (label, ["convert", path, "-o", out + ".xml"]),
            (label, ["convert", path, "-o", out + ".json"]),
        ]
    print(
        f"{'input':18} {'command':18} {args.against + ' CPU s':>11} {'now CPU s':>10} "
        f"{'now/' + args.against:>9}"
    )
    rows = [(label, argv) for label, argv in rows if argv[0] in args.commands.split(",")]
    for label, argv in rows:
        a_times, b_times, ratios = [], [], []
        for r in range(args.rounds):
            if r % 2:
                b, a = cpu(ROOT, argv), cpu(other, argv)
            else:
                a, b = cpu(other, argv), cpu(ROOT, argv)
            a_times.append(a)
            b_times.append(b)
            ratios.append(b / a)
        command = " ".join(argv[:1] + argv[2:]).replace(out, "OUT")
        print(
            f"{label:18} {command:18} {statistics.median(a_times):11.2f} "
            f"{statistics.median(b_times):10.2f} {statistics.median(ratios):9.2f}"
        )
    print(f"\n{'labelling alone':18} {'by check ms':>12} {'by scope ms':>12} {'ratio':>6}")
    for label, path in inputs:
        module = btc.parse_file(path)
        names = {n.name for t in module.trees for n in btc.ast.walk(t.body) if hasattr(n, "name")}
        old = best(lambda m=module, n=names: by_check(m, n), args.rounds)
        new = best(lambda m=module, n=names: by_scope(m, n), args.rounds)
        print(f"{label:18} {1e3 * old:12.3f} {1e3 * new:12.3f} {new / old:6.3f}")
    return 0


def by_check(module, names) -> list:
    """What leaf_kinds did before: the checker's Report.kind, else the entries."""
    trees = {t.name for t in module.trees}
    report = btc.check(module)
    entries = vocabulary_entries(module)
    return [
        "tree" if n in trees else report.kind(n) or (entries[n].kind if n in entries else None)
        for n in names
    ]


def by_scope(module, names) -> list:
    kind = leaf_kinds(module)
    return [kind(n) for n in names]


def best(work, rounds: int) -> float:
    times = []
    for _ in range(rounds):
        start = time.process_time()
        work()
        times.append(time.process_time() - start)
    return min(times)


if __name__ == "__main__":
    sys.exit(main())
