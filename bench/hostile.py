"""Hostile and huge inputs through every command: seconds and peak memory (issue 13).

Each row runs one ``btc`` command in a fresh process (``python -m btc``) on one input and
prints its wall time, peak resident memory (``ru_maxrss`` of the child) and exit code.  Inputs:

- 1 KB hostile files of each format: an exponentially shared tree with state (refused by
  check: too many instances to compile) and ones without (compiled once per tree, but every use
  is ticked: refused by the bound on the nodes one tick visits, issue 21), in the three forms of
  issue 21 (``parallel(2, t, t, t)`` and ``sequence(t, t)`` per line, and a diamond of file
  imports, 2 files a level sharing the 2 of the next) through every command, files just under
  that bound (fast, traced, and over DEEP_TICK levels deep, which ticks on the evaluator), a
  YAML level of nested aliases, a level with 500 nested ``[`` (issue 21), a deeply nested JSON,
  a checkpoint of nested lists, and (4 KB) a JSON integer one digit over Python's 4,300-digit
  limit; the targets are < 1 s and < 100 MB each;
- a 10,000-deep tree (``sequence*`` nested), a chain of 10,000 tree references and
  100,000-wide trees (a sequence of actions, a fallback of conditions); the target is < 10 s
  each, memory linear in size.

The 10,000-deep and 10,000-reference rows include ``run --trace`` (every node's status on each
of 20 ticks, as JSON): node ids past ``btc.names.MAX_ADDRESS`` levels are preorder numbers, so
the output is linear in size (address ids: 100 MB a tick).

- chains of 10,000 and 50,000 ``not`` decorators in the JSON and XML forms, read by
  ``convert`` and ``stats`` (issue 21: the JSON reader built each level's error path as a
  string, 330 MB at 10,000 and a MemoryError at 50,000); the target is < 10 s, memory linear;
- with ``--corpus``, every command of the attack corpus of issue 21 (tests/test_hostile_corpus.py:
  secrets, resume, exponential ticks, surrogates, full disks, deep and huge numbers), each in
  its case's folder; the target for each case's last (hostile) command is < 1 s and < 100 MB.

    python bench/hostile.py [--quick | --wide | --trace | --chains | --corpus]
    # --quick: no 100,000-wide rows; --wide: only them; --trace: only the run --trace rows;
    # --chains: only the decorator-chain rows; --corpus: only the attack corpus
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LEVEL = ROOT / "examples" / "testbed1.yaml"


def doubling(n: int, control: str = "sequence*") -> str:
    lines = ["import platformer"]
    lines += [f"tree t{i}: {control}(t{i + 1}, t{i + 1})" for i in range(n)]
    return "\n".join(lines + [f"tree t{n}: right"]) + "\n"


def sharing(n: int, opener: str, uses: int, root: str = "t0") -> str:
    """``tree t_i: OPENER t_{i+1}, ...)`` with ``uses`` uses per line: uses^n visits a tick
    from ``tree main: ROOT``."""
    lines = ["import platformer", f"tree main: {root}"]
    lines += [f"tree t{i}: {opener}{', '.join([f't{i + 1}'] * uses)})" for i in range(n)]
    return "\n".join(lines + [f"tree t{n}: right"]) + "\n"


def diamonds(folder: Path, levels: int) -> None:
    """a_i.bt and b_i.bt both import a_{i+1}.bt and b_{i+1}.bt and use both of their trees:
    each level of this diamond of imports doubles the visits of a tick."""
    for i in range(levels):
        for name, control in (("a", "sequence"), ("b", "fallback")):
            (folder / f"{name}{i}.bt").write_text(
                f'import "a{i + 1}.bt"\nimport "b{i + 1}.bt"\n'
                f"tree {name}{i}: {control}(a{i + 1}, b{i + 1})\n"
            )
    for name in "ab":
        (folder / f"{name}{levels}.bt").write_text(
            f"import platformer\ntree {name}{levels}: right\n"
        )


def nested(n: int, opener: str = "sequence*(", closer: str = ")") -> str:
    return "import platformer\ntree t: " + opener * n + "right" + closer * n + "\n"


def chain(n: int) -> str:
    lines = ["import platformer"] + [f"tree t{i}: t{i + 1}" for i in range(n)]
    return "\n".join(lines + [f"tree t{n}: right"]) + "\n"


def json_not_chain(n: int) -> str:
    """A tree of ``n`` nested ``not`` decorators in btc's JSON form (docs/formats.md)."""
    head = '{"format":"btc","imports":[{"vocabulary":"platformer"}],"trees":[{"name":"t","root":'
    node = '{"type":"decorator","name":"not","child":'
    return head + node * n + '{"type":"leaf","name":"right"}' + "}" * n + "}]}\n"


def xml_not_chain(n: int) -> str:
    """A tree of ``n`` nested ``Inverter`` decorators in BehaviorTree.CPP's XML."""
    return (
        '<root BTCPP_format="4" main_tree_to_execute="t"><BehaviorTree ID="t">'
        + "<Inverter>" * n
        + '<Action ID="right"/>'
        + "</Inverter>" * n
        + "</BehaviorTree></root>\n"
    )


def wide(n: int) -> str:
    return "import platformer\ntree t: sequence(" + ", ".join(["right"] * n) + ")\n"


def wide_conditions(n: int) -> str:
    leaves = ", ".join(f"enemy({i % 5 - 2}, {i // 5 % 5 - 2})" for i in range(n))
    return "import platformer\ntree t: fallback(" + leaves + ", right)\n"


def aliases() -> str:
    parts = ["&a1 [" + ", ".join(["x"] * 9) + "]"]
    parts += [f"&a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(2, 10)]
    return "map_text: |\n  ---\n  M-F\n  XXX\nmario:\n  mode: [" + ", ".join(parts) + "]\n"


def child_run(
    argv: list[str], against: str | None = None, cwd: Path | None = None, stdout: str = os.devnull
) -> tuple[float, float, float, int]:
    """(wall seconds, CPU seconds, peak MB, exit code) of ``python -m btc ARGV`` in a fresh
    process; os.wait4 gives the resource use of that one child (the machine is shared, so CPU
    time is the steadier figure).  ``against``: a folder whose ``btc`` package the child
    imports instead (PYTHONPATH), to compare another version side by side; ``cwd`` the folder
    it runs in, ``stdout`` where its output goes (``/dev/full`` for the corpus's full disks)."""
    env = None
    if against is not None:
        env = dict(os.environ, PYTHONPATH=against)
    start = time.perf_counter()
    with tempfile.TemporaryFile() as err, open(stdout, "w") as out:
        child = subprocess.Popen(
            [sys.executable, "-m", "btc", *argv], stdout=out, stderr=err, env=env, cwd=cwd
        )
        _, status, usage = os.wait4(child.pid, 0)
        child.returncode = os.waitstatus_to_exitcode(status)
        seconds = time.perf_counter() - start
        err.seek(0)
        text = err.read().decode("utf-8", "replace")
    if "internal error" in text or "Traceback" in text:
        print(text[-2000:], file=sys.stderr)
    cpu = usage.ru_utime + usage.ru_stime
    return seconds, cpu, usage.ru_maxrss / 1024, child.returncode


def corpus(against: str | None) -> int:
    """Every command of the attack corpus (tests/test_hostile_corpus.py), each in its case's
    folder: the last command of a case is the hostile one (target < 1 s CPU, < 100 MB); the
    commands before it make its files (a learning run that writes a checkpoint, a recording)."""
    sys.path.insert(0, str(ROOT / "tests"))
    from test_hostile_corpus import CASES, Steps

    print(
        f"{'case':44} {'command':28} {'wall s':>7} {'CPU s':>6} {'peak MB':>8} {'exit':>4}  target"
    )
    worst = (0.0, 0.0)
    for case in CASES:
        if case.needs is not None and not os.path.exists(case.needs):
            continue
        folder = Path(tempfile.mkdtemp(prefix="btc-corpus-"))
        built = case.build(folder)
        steps = built.items if isinstance(built, Steps) else built
        commands = [s for s in steps if not callable(s)]
        for step in steps:
            if callable(step):
                step()
                continue
            argv, cwd, stdout = list(step), folder, os.devnull
            if argv[0] == "--cwd":
                cwd, argv = folder / argv[1], argv[2:]
            if argv[-1] == ">/dev/full":
                argv, stdout = argv[:-1], "/dev/full"
            hostile = step is commands[-1]
            shown = " ".join(argv[:2]).replace(str(ROOT) + "/", "")
            for where in [None, against] if against else [None]:
                if where is not None and not hostile:
                    continue
                seconds, cpu, mb, code = child_run(argv, where, cwd, stdout)
                verdict = ("ok" if cpu < 1.0 and mb < 100.0 else "MISSED") if hostile else "setup"
                name = case.name if where is None else "  (against)"
                row = f"{name[:44]:44} {shown[:28]:28} {seconds:7.2f} {cpu:6.2f} {mb:8.0f} {code:4}"
                print(f"{row}  {verdict}", flush=True)
                if hostile and where is None:
                    worst = (max(worst[0], cpu), max(worst[1], mb))
        shutil.rmtree(folder, ignore_errors=True)
    print(json.dumps({"corpus_worst_cpu_seconds": round(worst[0], 2), "corpus_worst_mb": worst[1]}))
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--quick", action="store_true", help="1 KB rows and 10,000-deep rows")
    group.add_argument("--wide", action="store_true", help="only the 100,000-wide rows")
    group.add_argument("--trace", action="store_true", help="only the run --trace rows")
    group.add_argument(
        "--corpus",
        action="store_true",
        help="only the attack corpus of tests/test_hostile_corpus.py, a row a command",
    )
    group.add_argument(
        "--chains", action="store_true", help="only the JSON and XML decorator-chain rows"
    )
    parser.add_argument(
        "--against",
        metavar="DIR",
        help="also run each row on the btc package in DIR (e.g. main's tree: git archive main"
        " | tar -x -C DIR), printed on the line below",
    )
    args = parser.parse_args()
    if args.corpus:
        return corpus(os.path.abspath(args.against) if args.against else None)
    tmp = Path(tempfile.mkdtemp(prefix="btc-hostile-"))
    files = {
        "1KB dup.bt": ("dup.bt", doubling(16)),
        # no state: one function per tree, so compiling it is linear (2^25 leaves expanded),
        # but a tick may visit 2^26 nodes: refused by the tick bound (issue 21)
        "1KB dup plain.bt": ("dupp.bt", doubling(25, "fallback")),
        # issue 21's three forms: 3^30 and 2^30 visits a tick
        "1KB share par.bt": ("par.bt", sharing(30, "parallel(2, ", 3)),
        "1KB share seq.bt": ("seq.bt", sharing(30, "sequence(", 2)),
        # just under the tick bound (50,000 visits): 1 + 32,767 + 16,383 = 49,151 visits a
        # tick, in the generated code, and on the evaluator (151 'not' over it: > DEEP_TICK)
        "1KB under limit.bt": ("under.bt", sharing(14, "sequence(", 2, "parallel(2, t0, t1)")),
        "1KB deep under.bt": (
            "deepu.bt",
            sharing(14, "sequence(", 2, "not " * 151 + "parallel(2, t0, t1)"),
        ),
        "plain tree": ("ok.bt", "import platformer\ntree main: right\n"),
        "1KB aliases.yaml": ("aliases.yaml", aliases()),
        "1KB deep.json": ("deep.json", '{"format":"btc","trees":' + "[" * 500 + "]" * 500 + "}"),
        # issue 21: nesting PyYAML recursed into (1.1 s), an integer json refuses without position
        "1KB deep[.yaml": ("deepflow.yaml", "map: x.txt\nname: " + "[" * 500 + "]" * 500 + "\n"),
        "4KB bigint.json": ("bigint.json", '{"format":"btc","version":' + "9" * 4301 + "}"),
        "10k deep.bt": ("deep.bt", nested(10_000)),
        "10k chain.bt": ("chain.bt", chain(10_000)),
    }
    for n in (10_000, 50_000):
        files[f"{n // 1000}k not.json"] = (f"not{n}.json", json_not_chain(n))
        files[f"{n // 1000}k not.xml"] = (f"not{n}.xml", xml_not_chain(n))
    if not (args.quick or args.trace or args.chains):
        files["100k wide.bt"] = ("wide.bt", wide(100_000))
        files["100k wide cond.bt"] = ("widec.bt", wide_conditions(100_000))
    for _, (name, text) in files.items():
        (tmp / name).write_text(text)
    diamonds(tmp, 30)  # a0.bt ... b30.bt: 62 files of about 60 bytes
    out = str(tmp / "out")
    rows: list[tuple[str, list[str]]] = [
        ("1KB dup.bt", ["check", "dup.bt"]),
        ("1KB dup.bt", ["run", "dup.bt", str(LEVEL), "--max-ticks", "5"]),
        ("1KB dup.bt", ["stats", "dup.bt"]),
        ("1KB dup.bt", ["render", "dup.bt", "--expand", "-o", out + ".dot"]),
        ("1KB dup plain.bt", ["check", "dupp.bt"]),
        ("1KB dup plain.bt", ["run", "dupp.bt", str(LEVEL), "--max-ticks", "5"]),
        ("1KB dup plain.bt", ["run", "dupp.bt", str(LEVEL), "--max-ticks", "5", "--trace"]),
        ("1KB dup plain.bt", ["stats", "dupp.bt"]),
        ("1KB dup plain.bt", ["convert", "dupp.bt", "-o", out + ".xml"]),
        ("1KB under limit.bt", ["check", "under.bt"]),
        ("1KB under limit.bt", ["run", "under.bt", str(LEVEL), "--max-ticks", "5"]),
        ("1KB under limit.bt", ["run", "under.bt", str(LEVEL), "--max-ticks", "2", "--trace"]),
        ("1KB deep under.bt", ["run", "deepu.bt", str(LEVEL), "--max-ticks", "2"]),
        ("1KB aliases.yaml", ["run", "ok.bt", "aliases.yaml"]),
        ("1KB deep.json", ["convert", "deep.json", "-o", out + ".bt"]),
        ("1KB deep[.yaml", ["run", "ok.bt", "deepflow.yaml"]),
        ("4KB bigint.json", ["convert", "bigint.json", "-o", out + ".bt"]),
    ]
    for label, name in [
        ("1KB share par.bt", "par.bt"),
        ("1KB share seq.bt", "seq.bt"),
        ("diamond imports", "a0.bt"),
    ]:
        o = out + name.removesuffix(".bt")
        rows += [
            (label, ["check", name]),
            (label, ["fmt", name]),
            (label, ["stats", name]),
            (label, ["render", name, "-o", o + ".dot"]),
            (label, ["render", name, "--expand", "-o", o + "x.dot"]),
            (label, ["convert", name, "-o", o + ".xml"]),
            (label, ["convert", o + ".xml", "-o", o + "x.bt"]),
            (label, ["convert", name, "-o", o + ".json"]),
            (label, ["convert", o + ".json", "-o", o + "j.bt"]),
            (label, ["run", name, str(LEVEL), "--max-ticks", "1"]),
            (label, ["run", name, str(LEVEL), "--max-ticks", "1", "--trace"]),
        ]
    chains = [
        (label, [verb, name, *(["-o", out + ".bt"] if verb == "convert" else [])])
        for label, (name, _) in files.items()
        if label.endswith(("not.json", "not.xml"))
        for verb in ("convert", "stats")
    ]
    if args.wide or args.trace or args.chains:
        rows = []
    if not (args.wide or args.trace):
        rows += chains
    if args.chains:
        files = {}
    for label in [
        k for k in files if not k.startswith(("1KB", "4KB", "plain")) and " not." not in k
    ]:
        if args.wide and not label.startswith("100k"):
            continue
        name = files[label][0]
        traced = [(label, ["run", name, str(LEVEL), "--max-ticks", "20", "--trace"])]
        if args.trace:
            rows += traced
            continue
        rows += [
            (label, ["check", name]),
            (label, ["fmt", name]),
            (label, ["stats", name]),
            (label, ["render", name, "-o", out + ".dot"]),
            *([(label, ["render", name, "-o", out + ".svg"])] if shutil.which("dot") else []),
            (label, ["convert", name, "-o", out + ".json"]),
            (label, ["convert", out + ".json", "-o", out + ".bt"]),
            (label, ["run", name, str(LEVEL), "--max-ticks", "20"]),
        ]
        if label.startswith("10k"):
            rows += traced
    print(
        f"{'input':18} {'command':48} {'wall s':>7} {'CPU s':>6} {'peak MB':>8} {'exit':>4}  target"
    )
    os.chdir(tmp)
    worst = {}
    against = os.path.abspath(args.against) if args.against else None
    for label, argv in rows:
        shown = " ".join(a if not a.startswith(str(tmp)) else Path(a).name for a in argv)
        shown = shown.replace(str(LEVEL), "testbed1.yaml")
        for where in [None, against] if against else [None]:
            seconds, cpu, mb, code = child_run(argv, where)
            small = label.startswith(("1KB", "4KB", "diamond"))
            target = (1.0, 100.0) if small else (10.0, None)
            ok = cpu < target[0] and (target[1] is None or mb < target[1])
            verdict = "ok" if ok else "MISSED"
            name = label if where is None else "  (against)"
            row = f"{name:18} {shown[:48]:48} {seconds:7.2f} {cpu:6.2f} {mb:8.0f} {code:4}"
            print(f"{row}  {verdict}")
            if where is None:
                worst[label] = max(worst.get(label, 0.0), cpu)
    print(json.dumps({"worst_cpu_seconds": {k: round(v, 2) for k, v in worst.items()}}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
