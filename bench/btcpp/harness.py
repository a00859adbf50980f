"""Differential testing of btc against a real BehaviorTree.CPP 4 (issue 12).

Every leaf, on both sides, answers from the same deterministic function of (leaf name, tick
number, how often that leaf was ticked before): :func:`leaf_status` here, ``leafStatus`` in
``driver.cpp``.  A run is 20 root ticks; what is compared is, per tick, the leaves ticked and
the actions halted, in one sequence in the order they happened, and the root's status.  Every
action is halted only while RUNNING on both sides (BehaviorTree.CPP's ``haltChild``; btc's
runtime, docs/semantics.md "Who halts whom").

BehaviorTree.CPP itself is not built here: point ``BTCPP_PREFIX`` at an installed
BehaviorTree.CPP 4 (a CMake install prefix holding ``include/behaviortree_cpp`` and
``lib/libbehaviortree_cpp.so``), else the newest ``~/.cache/btc/btcpp/*/install`` is used.
``BTCPP_SOURCE`` (else ``../src`` beside that install) is the source tree whose XML files are
imported.  The driver is compiled with g++ once per (driver source, prefix) and cached under
``~/.cache/btc/btcpp-driver/``.
"""

from __future__ import annotations

import hashlib
import inspect
import json
import os
import random
import re
import shutil
import subprocess
import tempfile
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import btc
from btc import ast
from btc.ast import Ref
from btc.convert.xml import to_xml
from btc.status import FAILURE, RUNNING, SUCCESS, Status
from btc.vocabulary import Vocabulary

HERE = Path(__file__).resolve().parent
DRIVER_SOURCE = HERE / "driver.cpp"
CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "btc"
TICKS = 20

# -- the status function (driver.cpp: leafStatus) -------------------------------------------------

_M32 = 0xFFFFFFFF


def _fnv1a(text: str) -> int:
    h = 2166136261
    for b in text.encode("utf-8"):
        h = ((h ^ b) * 16777619) & _M32
    return h


def _mix(x: int) -> int:
    x &= _M32
    x ^= x >> 16
    x = (x * 0x7FEB352D) & _M32
    x ^= x >> 15
    x = (x * 0x846CA68B) & _M32
    x ^= x >> 16
    return x


def leaf_status(name: str, condition: bool, tick: int, count: int, seed: int = 0) -> Status:
    """The status leaf ``name`` answers on root tick ``tick`` (1-based) when it was ticked
    ``count`` times before; conditions never answer RUNNING."""
    x = _mix(_fnv1a(name) ^ _mix(tick * 0x9E3779B1 + count * 0x85EBCA77 + seed * 0xC2B2AE3D))
    if condition:
        return SUCCESS if x % 2 == 0 else FAILURE
    r = x % 8
    return SUCCESS if r < 3 else FAILURE if r < 6 else RUNNING


# -- finding BehaviorTree.CPP and building the driver --------------------------------------------


def find_prefix() -> Path | None:
    """An installed BehaviorTree.CPP 4: ``$BTCPP_PREFIX``, else the newest cached install."""
    env = os.environ.get("BTCPP_PREFIX")
    candidates = (
        [Path(env)]
        if env
        else sorted(
            (CACHE / "btcpp").glob("*/install"), key=lambda p: p.stat().st_mtime, reverse=True
        )
    )
    for prefix in candidates:
        if (prefix / "include/behaviortree_cpp/bt_factory.h").exists():
            return prefix
    return None


def find_source(prefix: Path | None) -> Path | None:
    """BehaviorTree.CPP's source tree (for its XML files): ``$BTCPP_SOURCE``, else ``../src``."""
    env = os.environ.get("BTCPP_SOURCE")
    if env:
        return Path(env) if Path(env).is_dir() else None
    if prefix is not None and (prefix.parent / "src" / "include").is_dir():
        return prefix.parent / "src"
    return None


class Unavailable(Exception):
    """BehaviorTree.CPP or a compiler is missing, or the driver does not build."""


def build_driver(prefix: Path | None = None) -> Path:
    """The compiled driver (built once per driver source and prefix)."""
    prefix = prefix or find_prefix()
    if prefix is None:
        raise Unavailable(
            "no BehaviorTree.CPP 4 install found: set BTCPP_PREFIX to its CMake install prefix"
        )
    compiler = shutil.which("g++") or shutil.which("c++")
    if compiler is None:
        raise Unavailable("no C++ compiler (g++) on PATH")
    key = hashlib.sha256(DRIVER_SOURCE.read_bytes() + str(prefix).encode()).hexdigest()[:16]
    target = CACHE / "btcpp-driver" / key / "driver"
    if target.exists():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = target.with_suffix(".tmp")
    lib = prefix / "lib"
    cmd = [
        compiler,
        "-std=c++17",
        "-O1",
        str(DRIVER_SOURCE),
        f"-I{prefix / 'include'}",
        f"-L{lib}",
        "-lbehaviortree_cpp",
        f"-Wl,-rpath,{lib}",
        "-o",
        str(tmp),
    ]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise Unavailable(f"the driver does not build:\n{done.stderr[-2000:]}")
    os.replace(tmp, target)
    return target


# -- running jobs in BehaviorTree.CPP -------------------------------------------------------------


@dataclass
class Job:
    path: Path
    leaves: dict[str, tuple[str, list[str]]]  # name -> (kind, ports)
    ticks: int = TICKS
    seed: int = 0


def _job_lines(job: Job) -> list[str]:
    lines = [f"job\t{Path(job.path).resolve()}", f"ticks\t{job.ticks}", f"seed\t{job.seed}"]
    for name, (kind, ports) in job.leaves.items():
        lines.append("\t".join(["leaf", kind, name, *ports]))
    return lines + ["run"]


def run_driver(driver: Path, jobs: Sequence[Job]) -> list[dict]:
    """The driver's JSON result for every job, in order.  A job that kills the driver (some
    BehaviorTree.CPP errors end in std::terminate) gets an error result; the rest run on."""
    results: list[dict] = []
    while len(results) < len(jobs):
        todo = jobs[len(results) :]
        text = "\n".join(line for job in todo for line in _job_lines(job)) + "\n"
        done = subprocess.run(
            [str(driver)], input=text, capture_output=True, text=True, timeout=600
        )
        got = [json.loads(x[5:]) for x in done.stdout.splitlines() if x.startswith("@btc ")]
        results += got
        if len(got) < len(todo):
            results.append({"error": f"the driver died: {done.stderr.strip()[-300:]}"})
    return results


def events(result: dict) -> Run:
    """What is compared: per tick, the root status and the leaves ticked and halted, in
    order (``("tick", "a0")``, ``("halt", "a1")``)."""
    return [(t["status"], tuple((e[0], e[1]) for e in t["events"])) for t in result["ticks"]]


# -- running the same in btc -----------------------------------------------------------------------


class Ctx:
    def __init__(self, seed: int) -> None:
        self.seed = seed
        self.tick = 0
        self.counts: dict[str, int] = {}
        self.log: list[tuple[str, str]] = []  # ("tick", leaf) and ("halt", leaf), in order


def _signature(types: Sequence[type], first: Sequence[str]) -> inspect.Signature:
    # One positional parameter per port, so btc's checker types the arguments.
    params = [inspect.Parameter(n, inspect.Parameter.POSITIONAL_OR_KEYWORD) for n in first]
    params += [
        inspect.Parameter(f"p{i}", inspect.Parameter.POSITIONAL_OR_KEYWORD, annotation=t)
        for i, t in enumerate(types)
    ]
    return inspect.Signature(params)


def _leaf_function(name: str, kind: str, types: Sequence[type]):
    """A condition function, or a stateful action whose ``halt`` is logged as the driver's
    ``Action::halt`` logs it (btc calls it only on a RUNNING action, as BehaviorTree.CPP's
    ``haltChild`` does)."""
    condition = kind == "condition"

    def answer(ctx: Ctx) -> Status:
        count = ctx.counts.get(name, 0)
        ctx.counts[name] = count + 1
        ctx.log.append(("tick", name))
        return leaf_status(name, condition, ctx.tick, count, ctx.seed)

    annotations = {f"p{i}": t for i, t in enumerate(types)}
    if condition:

        def leaf(ctx: Ctx, *_args: Any) -> bool:
            return answer(ctx) is SUCCESS

        leaf.__signature__ = _signature(types, ["ctx"])  # type: ignore[attr-defined]
        leaf.__annotations__ = annotations
        leaf.__name__ = "leaf"
        return leaf

    def tick(self, ctx: Ctx, *_args: Any) -> Status:
        return answer(ctx)

    def halt(self, ctx: Ctx) -> None:
        ctx.log.append(("halt", name))

    tick.__signature__ = _signature(types, ["self", "ctx"])  # type: ignore[attr-defined]
    tick.__annotations__ = annotations
    return type("leaf", (), {"tick": tick, "halt": halt})


def vocabulary(leaves: dict[str, tuple[str, Sequence[type]]]) -> Vocabulary:
    """A vocabulary whose leaves answer :func:`leaf_status` and log their ticks and halts."""
    vocab = Vocabulary("btcpp_diff")
    for name, (kind, types) in leaves.items():
        vocab.add(kind, _leaf_function(name, kind, types), name=name)
    return vocab


Run = list[tuple[str, tuple[tuple[str, str], ...]]]


def btc_run(
    module: ast.Module, vocab: Vocabulary, *, compiled: bool, ticks: int = TICKS, seed: int = 0
) -> Run:
    """Per root tick: the root status and the leaves ticked and halted, in order."""
    tree = btc.compile(module, [vocab]) if compiled else btc.Interpreter(module, [vocab])
    tree.blackboard["x"] = "X"  # the key random trees pass through ports
    ctx = Ctx(seed)
    out = []
    for t in range(1, ticks + 1):
        ctx.tick = t
        ctx.log = []
        status = tree.tick(ctx)
        out.append((status.name, tuple(ctx.log)))
    return out


# -- random trees ----------------------------------------------------------------------------------

ACTIONS = [f"a{i}" for i in range(5)]
CONDITIONS = [f"c{i}" for i in range(3)]
#: Every node form btc exports, with its weight in random trees.
FORMS = [
    "sequence",
    "fallback",
    "sequence*",
    "fallback*",
    "parallel",
    "parallel*",
    "not",
    "force_success",
    "force_failure",
    "repeat",
    "retry",
    "repeat*",
    "retry*",
    "_description",
]
#: The forms reported (and required in the slow test): FORMS and the _autoremap references.
REPORTED_FORMS = [*FORMS, "_autoremap", "tree parameters"]


#: An action with one string port (``p0``), so trees pass keys and literals through ports.
KEYED = "k0"


def random_node(
    rng: random.Random, budget: list[int], depth: int, refs: list[tuple[str, int]], key: str = "x"
) -> ast.Node:
    """A random subtree; ``refs`` are the trees it may refer to (name, parameter count) and
    ``key`` the blackboard key its keyed leaves use."""

    def again() -> ast.Node:
        return random_node(rng, budget, depth + 1, refs, key)

    if budget[0] <= 0 or depth > 5 or rng.random() < 0.3:
        budget[0] -= 1
        if refs and rng.random() < 0.1:
            name, count = rng.choice(refs)
            # a parameter bound to the caller's key or to a literal (SubTree remapping)
            args = [Ref(key) if rng.random() < 0.5 else "lit" for _ in range(count)]
            ref = ast.Leaf(name, tuple(args))
            # half the references as BehaviorTree.CPP's <SubTree _autoremap="true">
            return ast.Decorator("_autoremap", ("true",), ref) if rng.random() < 0.5 else ref
        if rng.random() < 0.1:
            return ast.Leaf(KEYED, (Ref(key) if rng.random() < 0.7 else "lit",))
        return ast.Leaf(rng.choice(ACTIONS if rng.random() < 0.65 else CONDITIONS))
    form = rng.choice(FORMS)
    budget[0] -= 1
    if form == "_description":  # metadata: the attribute on its child's element
        child = again()
        inner = child
        while isinstance(inner, ast.Decorator) and inner.name.startswith("_"):
            if inner.name == form:  # an element carries an attribute once
                return child
            inner = inner.child
        return ast.Decorator(form, (f"d{budget[0]}",), child)
    if form in ("not", "force_success", "force_failure"):
        return ast.Decorator(form, (), again())
    if form in ("repeat", "retry", "repeat*", "retry*"):
        counts = [1, 2, 3, 4] + ([-1] if form.endswith("*") else [])
        child = again()
        return ast.Decorator(form, (rng.choice(counts),), child)
    children = [again() for _ in range(rng.randint(1, 4))]
    if form.startswith("parallel"):
        return ast.Parallel(rng.randint(1, len(children)), children, form == "parallel*")
    cls = ast.Sequence if form.startswith("sequence") else ast.Fallback
    return cls(children, form.endswith("*"))


def random_module(seed: int) -> ast.Module:
    """A random file: ``main`` and, one time in three, a tree ``sub`` that main refers to;
    half the time ``sub(p)`` has a parameter, which its first leaf reads (``k0({p})``)."""
    rng = random.Random(seed)
    trees = []
    refs: list[tuple[str, int]] = []
    if rng.random() < 0.33:
        if rng.random() < 0.5:
            body = random_node(rng, [6], 1, [], key="p")
            body = ast.Sequence([ast.Leaf(KEYED, (Ref("p"),)), body], rng.random() < 0.5)
            trees.append(ast.TreeDef("sub", body, ("p",)))
            refs = [("sub", 1)]
        else:
            trees.append(ast.TreeDef("sub", random_node(rng, [6], 1, [])))
            refs = [("sub", 0)]
    main = ast.TreeDef("main", random_node(rng, [rng.randint(3, 16)], 0, refs))
    return ast.Module((), [main, *trees])


def random_vocabulary() -> Vocabulary:
    return vocabulary(
        {
            **{a: ("action", ()) for a in ACTIONS},
            **{c: ("condition", ()) for c in CONDITIONS},
            KEYED: ("action", (str,)),
        }
    )


def random_leaves() -> dict[str, tuple[str, list[str]]]:
    """The leaves the driver registers for random trees (``p0``: the port of KEYED)."""
    leaves = {a: ("action", []) for a in ACTIONS} | {c: ("condition", []) for c in CONDITIONS}
    return leaves | {KEYED: ("action", ["p0"])}


@dataclass
class Outcome:
    """One comparison: what disagreed (empty when everything agreed)."""

    name: str
    problems: list[str] = field(default_factory=list)
    forms: set[str] = field(default_factory=set)
    halts: int = 0  # halt events BehaviorTree.CPP recorded (each compared)


def forms_of(module: ast.Module) -> set[str]:
    found = set()
    for t in module.trees:
        for n in ast.walk(t.body):
            if isinstance(n, ast.Parallel):
                found.add("parallel*" if n.memory else "parallel")
            elif isinstance(n, ast.Sequence | ast.Fallback):
                found.add(n.keyword + ("*" if n.memory else ""))
            elif isinstance(n, ast.Decorator):
                found.add(n.name)
        if t.params:
            found.add("tree parameters")
    return found


def _show(log: Iterable[tuple[str, str]]) -> str:
    return "[" + ", ".join(n if e == "tick" else f"halt {n}" for e, n in log) + "]"


def _first_difference(a, b) -> str:
    for t, (x, y) in enumerate(zip(a, b, strict=True), 1):
        if x != y:
            return f"tick {t}: {x[0]} {_show(x[1])} vs {y[0]} {_show(y[1])}"
    return "same"


def random_trees(count: int, driver: Path, first_seed: int = 0) -> list[Outcome]:
    """btc → XML → BehaviorTree.CPP against btc's interpreter and compiled tree."""
    vocab = random_vocabulary()
    leaves = random_leaves()
    outcomes, jobs, runs = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(first_seed, first_seed + count):
            module = random_module(seed)
            # through the text, so the parser and formatter take part too
            module = btc.parse(btc.format(module))
            path = Path(tmp) / f"t{seed}.xml"
            path.write_text(to_xml(module, [vocab], warn=lambda _m: None))
            jobs.append(Job(path, leaves, seed=seed))
            interp = btc_run(module, vocab, compiled=False, seed=seed)
            comp = btc_run(module, vocab, compiled=True, seed=seed)
            runs.append((module, interp, comp))
        results = run_driver(driver, jobs)
    for seed, (module, interp, comp), result in zip(
        range(first_seed, first_seed + count), runs, results, strict=True
    ):
        out = Outcome(f"random tree {seed}", forms=forms_of(module))
        if "error" in result:
            out.problems.append(f"BehaviorTree.CPP: {result['error']}")
        else:
            cpp = events(result)
            out.halts = sum(1 for _, log in cpp for e, _ in log if e == "halt")
            if interp != cpp:
                out.problems.append("interpreter: " + _first_difference(interp, cpp))
            if comp != cpp:
                out.problems.append("compiled: " + _first_difference(comp, cpp))
        outcomes.append(out)
    return outcomes


# -- BehaviorTree.CPP's own files --------------------------------------------------------------

#: Node types BehaviorTree.CPP registers itself (BehaviorTreeFactory's constructor, 4.x).
_STRUCTURE = {"root", "BehaviorTree", "TreeNodesModel", "include", "SubTree", "SubTreePlus"}
_EXPLICIT = {"Action", "Condition", "Control", "Decorator"}
_RAW_XML = re.compile(r'R"\(\s*(<root.*?</root>)\s*\)"', re.S)


def source_xml_files(source: Path) -> list[tuple[str, str]]:
    """(name, text) of every XML tree in BehaviorTree.CPP's source tree: its .xml files and
    the ``R"(<root ...>)"`` strings of its C++ sources."""
    found = []
    for path in sorted(source.rglob("*.xml")):
        if "build" in path.parts or path.name in ("package.xml",):
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue
        if "<root" in text:
            found.append((str(path.relative_to(source)), text))
    for path in sorted(source.rglob("*.cpp")):
        try:
            text = path.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue
        for i, m in enumerate(_RAW_XML.finditer(text)):
            found.append((f"{path.relative_to(source)}#{i}", m.group(1)))
    return found


def leaf_spec(text: str, builtin: Iterable[str]) -> dict[str, tuple[str, list[str]]]:
    """The leaves to register for an XML text: every node type that is no built-in, no
    structure and not declared as a control or decorator, with the ports its instances use."""
    import xml.etree.ElementTree as ET

    root = ET.fromstring(text)
    builtin = set(builtin)
    declared: dict[str, str] = {}
    for model in root.iter("TreeNodesModel"):
        for m in model:
            if m.get("ID"):
                declared[m.get("ID")] = m.tag.lower()
    spec: dict[str, tuple[str, list[str]]] = {}
    for e in root.iter():
        if e.tag in _STRUCTURE or any(e.tag == m.tag for m in root.iter("TreeNodesModel")):
            continue
        name = e.get("ID") if e.tag in _EXPLICIT else e.tag
        if name is None or name in builtin or len(e) > 0:
            continue
        kind = declared.get(name) or ("condition" if e.tag == "Condition" else "action")
        if kind not in ("action", "condition"):
            continue
        ports = [a for a in e.attrib if a not in ("name", "ID") and not a.startswith("_")]
        old = spec.get(name, (kind, []))[1]
        spec[name] = (kind, old + [p for p in ports if p not in old])
    # the model's ports too (a port may only appear in some files)
    for model in root.iter("TreeNodesModel"):
        for m in model:
            name = m.get("ID")
            if name in spec:
                more = [p.get("name") for p in m if p.tag.endswith("_port") and p.get("name")]
                spec[name][1].extend(p for p in more if p not in spec[name][1])
    return spec


def _builtin_names() -> set[str]:
    from btc.convert.xml.model import _BUILTIN_KINDS, _NATIVE

    return set(_BUILTIN_KINDS) | set(_NATIVE) | {"BtcParallel", "BtcRepeat", "BtcRetry"}


def source_files(source: Path, driver: Path) -> tuple[list[Outcome], int]:
    """BehaviorTree.CPP's own XML: each file BehaviorTree.CPP loads is imported into btc,
    exported back, loaded again and ticked (same ticks, order, halts and root statuses); when
    btc's checker accepts it, btc's interpreter and compiled tree are compared too.  Returns
    the outcomes and how many files BehaviorTree.CPP itself refused."""
    from btc.convert.xml import from_xml

    builtin = _builtin_names()
    found = source_xml_files(source)
    outcomes: list[Outcome] = []
    with tempfile.TemporaryDirectory() as tmp:
        jobs, entries = [], []
        for i, (name, text) in enumerate(found):
            try:
                spec = leaf_spec(text, builtin)
            except Exception:  # not well-formed: BehaviorTree.CPP refuses it too
                continue
            where = source / name.split("#")[0]
            path = where if "#" not in name else Path(tmp) / f"s{i}.xml"
            if "#" in name:
                path.write_text(text, encoding="utf-8")
            jobs.append(Job(path, spec))
            entries.append((name, text, where, spec))
        originals = run_driver(driver, jobs)
        loaded = [(e, r) for e, r in zip(entries, originals, strict=True) if "error" not in r]
        back_jobs, modules, problems = [], [], []
        for i, ((_name, text, where, spec), _r) in enumerate(loaded):
            try:
                module = from_xml(text, str(where))
                xml = to_xml(module, warn=lambda _m: None)
            except Exception as e:  # noqa: BLE001 - every failure is a finding
                problems.append(f"{type(e).__name__}: {e}")
                back_jobs.append(None)
                modules.append(None)
                continue
            path = Path(tmp) / f"back{i}.xml"
            path.write_text(xml, encoding="utf-8")
            back_jobs.append(Job(path, spec))
            modules.append(module)
            problems.append("")
        backs = run_driver(driver, [j for j in back_jobs if j is not None])
        it = iter(backs)
        for ((name, _text, _where, spec), original), job, module, problem in zip(
            loaded, back_jobs, modules, problems, strict=True
        ):
            out = Outcome(name)
            out.halts = sum(1 for _, log in events(original) for e, _ in log if e == "halt")
            if job is None:
                out.problems.append("btc import/export: " + problem)
                outcomes.append(out)
                continue
            back = next(it)
            if "error" in back:
                out.problems.append("re-exported XML: " + back["error"])
            elif back != original:
                out.problems.append(
                    "re-exported XML: " + _first_difference(events(back), events(original))
                )
            out.forms = forms_of(module)
            runnable = _btc_runnable(module, spec)
            if runnable is not None:
                cpp = events(original)
                for compiled in (False, True):
                    mine = btc_run(module, runnable, compiled=compiled)
                    if mine != cpp:
                        label = "compiled" if compiled else "interpreter"
                        out.problems.append(f"{label}: " + _first_difference(mine, cpp))
                out.forms.add("(run by btc)")
            outcomes.append(out)
    return outcomes, len(originals) - len(loaded)


def _btc_runnable(module: ast.Module, spec) -> Vocabulary | None:
    """A vocabulary that runs ``module`` with the status function, or None when btc's checker
    refuses it (foreign nodes, blackboard scripts, ...)."""
    types: dict[str, list[type]] = {}
    for t in module.trees:
        for n in ast.walk(t.body):
            if isinstance(n, ast.Leaf) and n.name in spec:
                types[n.name] = [type(a) for a in n.args]
    leaves = {name: (spec[name][0], tuple(ts)) for name, ts in types.items()}
    try:
        vocab = vocabulary(leaves)
        btc.check(module, [vocab]).raise_for_errors()
    except Exception:  # noqa: BLE001
        return None
    return vocab
