"""btc against a real BehaviorTree.CPP 4: random trees both ways round, and BT.CPP's own files.

    python bench/btcpp_diff.py [--trees 600] [--quick]

Needs an installed BehaviorTree.CPP 4 (``BTCPP_PREFIX``, else ``~/.cache/btc/btcpp/*/install``)
and g++; its source tree (``BTCPP_SOURCE``) for the second part.  Prints the agreement figures
recorded in bench/README.md (issue 12: per tick the leaves ticked and the actions halted, in
order, and the root status); exits 0 when it cannot run (saying why), 1 on any disagreement.
How the comparison works: bench/btcpp/harness.py.
"""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent / "btcpp"))

import harness  # noqa: E402


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trees", type=int, default=600, help="random trees (default 600)")
    parser.add_argument("--quick", action="store_true", help="100 random trees")
    args = parser.parse_args()
    count = 100 if args.quick else args.trees
    prefix = harness.find_prefix()
    try:
        driver = harness.build_driver(prefix)
    except harness.Unavailable as e:
        print(f"skipped: {e}")
        return 0
    failed = False
    outcomes = harness.random_trees(count, driver)
    bad = [o for o in outcomes if o.problems]
    print(
        f"random trees, btc -> XML -> BehaviorTree.CPP, {harness.TICKS} ticks each: "
        f"{count - len(bad)}/{count} agree (interpreter and compiled tree: ticks, halts, order, "
        "root status)"
    )
    halts = sum(o.halts for o in outcomes)
    print(f"  {halts} halts compared, in {sum(o.halts > 0 for o in outcomes)} of the trees")
    per_form = collections.Counter(f for o in outcomes for f in o.forms)
    bad_form = collections.Counter(f for o in bad for f in o.forms)
    for form in harness.REPORTED_FORMS:
        print(f"  {form:16} in {per_form[form]:4} trees, {bad_form[form]} disagreeing")
    for o in bad[:10]:
        print("  ", o.name, "|", "; ".join(o.problems))
    failed |= bool(bad)
    source = harness.find_source(prefix)
    if source is None:
        print("BehaviorTree.CPP's files: skipped (set BTCPP_SOURCE to its source tree)")
        return int(failed)
    files, refused = harness.source_files(source, driver)
    bad = [o for o in files if o.problems]
    ran = [o for o in files if "(run by btc)" in o.forms]
    ran_bad = [o for o in ran if any(not p.startswith("re-exported") for p in o.problems)]
    print(
        f"BehaviorTree.CPP's own XML ({len(files) + refused} files and test strings, "
        f"{refused} refused by BehaviorTree.CPP itself): {len(files) - len(bad)}/{len(files)} "
        "import into btc, export back and tick the same in BehaviorTree.CPP"
    )
    print(
        f"  of these, btc runs {len(ran)} (the rest use nodes btc has no word for): "
        f"{len(ran) - len(ran_bad)}/{len(ran)} agree with BehaviorTree.CPP (ticks, halts, order, "
        f"root status; {sum(o.halts for o in ran)} halts in {sum(o.halts > 0 for o in ran)} files)"
    )
    for o in bad:
        print("  ", o.name, "|", "; ".join(p.splitlines()[0] for p in o.problems))
    return int(failed or bool(bad))


if __name__ == "__main__":
    sys.exit(main())
