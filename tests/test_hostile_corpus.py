"""The attack corpus of issue 21 (the second hostile round), run through the installed ``btc``
as a user's shell would: one fresh process per command, with a secret in its environment.

Every case must end with a clear message and one of the exit codes it names, and never with

- an internal error or a traceback,
- a quoted secret: the process's environment (``/proc/self/environ``), ``/etc/passwd`` or
  ``/etc/shadow`` reached through a level's ``map:``, a ``.bt`` import, a checkpoint, a demo,
  a symlink or ``..``,
- a hang: each command has a generous guard (``HANG``) that only a run that never ends (the
  1 KB file whose first tick did exponential work) reaches; no speed is asserted here
  (bench/hostile.py measures time and memory).

The cases are data (``CASES``); each builds its files in a scratch folder and returns the
commands to run there.  The focused tests of each fix live beside the code they test; this file
checks that the whole surface stays closed, and grows with every hostile input found.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
TESTBED1 = EXAMPLES / "testbed1.yaml"
MARIO = EXAMPLES / "mario.bt"

SECRET = "BTC_CORPUS_SECRET=zq81-never-print-me"
#: What must never appear in a message: the secret of the environment and the first bytes of
#: the system's account files.
FORBIDDEN = ("zq81-never-print-me", "root:x:0:0", "root:*:", "root:!", "daemon:x:1")
#: A hang guard, not a timing assertion: every case ends in well under a second of CPU.
HANG = 120

Commands = list[list[str]]


@dataclass(frozen=True)
class Case:
    name: str
    build: Callable[[Path], Commands]
    codes: tuple[int, ...] = (2,)  # the exit codes allowed for the last command
    needs: str | None = None  # a path that must exist for the case to mean anything


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    return path


def link(folder: Path, name: str, target: str) -> Path:
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.symlink_to(target)
    return path


TREE = "import platformer\ntree main: right\n"


def exponential(control: str, n: int = 30, fan: int = 3) -> str:
    lines = ["import platformer"]
    for i in range(n):
        args = ", ".join([f"t{i + 1}"] * fan)
        head = f"{control}(2, {args})" if control == "parallel" else f"{control}({args})"
        lines.append(f"tree t{i}: {head}")
    return "\n".join(lines + [f"tree t{n}: right"]) + "\n"


def diamond_imports(folder: Path, n: int = 30) -> Path:
    """File k imports file k+1 and calls its tree three times in a sequence (all succeed, so all
    are ticked): a diamond of imports."""
    for i in range(n):
        write(
            folder,
            f"d{i}.bt",
            f'import platformer\nimport "d{i + 1}.bt"\ntree t{i}: sequence(t{i + 1}, t{i + 1}, '
            f"t{i + 1})\n",
        )
    write(folder, f"d{n}.bt", f"import platformer\ntree t{n}: left\n")
    return folder / "d0.bt"


def learn_checkpoint(folder: Path, *extra: str) -> list[str]:
    return [
        "learn",
        str(TESTBED1),
        "-o",
        "first.bt",
        "--budget",
        "40",
        "--workers",
        "1",
        "-q",
        "--checkpoint",
        "run.ckpt",
        *extra,
    ]


def redirect_levels(folder: Path, target: str) -> None:
    """Point every level path of ``run.ckpt``'s settings at ``target``."""
    path = folder / "run.ckpt"
    data = json.loads(path.read_text())

    def swap(value):
        if isinstance(value, str) and value.endswith("testbed1.yaml"):
            return target
        if isinstance(value, list):
            return [swap(v) for v in value]
        if isinstance(value, dict):
            return {k: swap(v) for k, v in value.items()}
        return value

    data["settings"] = swap(data["settings"])
    path.write_text(json.dumps(data))


def record_demo(folder: Path) -> list[str]:
    return ["play", str(TESTBED1), "--agent", "keys:R*20", "--record", "demo.jsonl"]


def edit_demo_header(folder: Path, edit: Callable[[dict], None]) -> None:
    path = folder / "demo.jsonl"
    lines = path.read_text().splitlines()
    head = json.loads(lines[0])
    edit(head)
    path.write_text("\n".join([json.dumps(head), *lines[1:]]) + "\n")


class Steps:
    """Commands with Python steps between them (editing a file the last command wrote)."""

    def __init__(self, *items) -> None:
        self.items = items


# -- the cases ---------------------------------------------------------------------------------


def _level_map_environ(d: Path) -> Commands:
    write(d, "lvl.yaml", "name: x\nmap: /proc/self/environ\n")
    return [["run", str(MARIO), "lvl.yaml"]]


def _level_map_shadow(d: Path) -> Commands:
    write(d, "lvl.yaml", "map: /etc/shadow\n")
    return [["run", str(MARIO), "lvl.yaml"]]


def _level_map_dotdot(d: Path) -> Commands:
    depth = "../" * (len(d.parts) + 2)
    write(d, "lvl.yaml", f"map: {depth}etc/passwd\n")
    return [["run", str(MARIO), "lvl.yaml"]]


def _level_map_symlink(d: Path) -> Commands:
    link(d, "maps/m.txt", "/proc/self/environ")
    write(d, "lvl.yaml", "map: maps/m.txt\n")
    return [["run", str(MARIO), "lvl.yaml"]]


def _level_is_passwd(d: Path) -> Commands:
    link(d, "level.txt", "/etc/passwd")
    return [["run", str(MARIO), "level.txt"]]


def _learn_level_environ(d: Path) -> Commands:
    write(d, "lvl.yaml", "map: /proc/self/environ\n")
    return [["learn", "lvl.yaml", "-o", "out.bt", "--budget", "5", "--workers", "1"]]


def _play_level_environ(d: Path) -> Commands:
    write(d, "lvl.yaml", "map: /proc/self/environ\n")
    return [["play", "lvl.yaml", "--agent", "keys:R*5"]]


def _import_symlink_environ(d: Path) -> Commands:
    link(d, "env.bt", "/proc/self/environ")
    write(d, "main.bt", 'import platformer\nimport "env.bt"\ntree main: right\n')
    return [["check", "main.bt"]]


def _import_proc_directly(d: Path) -> Commands:
    write(d, "main.bt", 'import platformer\nimport "/proc/self/environ"\ntree main: right\n')
    return [["check", "main.bt"]]


def _import_dotdot_passwd(d: Path) -> Commands:
    depth = "../" * (len(d.parts) + 2)
    write(d, "main.bt", f'import platformer\nimport "{depth}etc/passwd"\ntree main: right\n')
    return [["check", "main.bt"]]


def _render_import_environ(d: Path) -> Commands:
    link(d, "env.bt", "/proc/self/environ")
    write(d, "main.bt", 'import platformer\nimport "env.bt"\ntree main: right\n')
    return [
        ["render", "main.bt", "-o", "main.dot"],
        ["render", "main.bt", "--expand", "-o", "x.dot"],
    ]


def _check_proc_named(d: Path) -> Commands:
    link(d, "named.bt", "/proc/self/environ")
    return [["check", "named.bt"]]


def _fmt_proc_named(d: Path) -> Commands:
    link(d, "named.bt", "/proc/self/environ")
    return [["fmt", "named.bt"]]


def _convert_xml_symlink(d: Path) -> Commands:
    link(d, "env.xml", "/proc/self/environ")
    return [["convert", "env.xml", "-o", "env.bt"]]


def _convert_json_symlink(d: Path) -> Commands:
    link(d, "env.json", "/etc/passwd")
    return [["convert", "env.json", "-o", "env.bt"]]


def _xml_include_environ(d: Path) -> Commands:
    write(
        d,
        "t.xml",
        '<root BTCPP_format="4"><include path="/proc/self/environ"/>'
        '<BehaviorTree ID="main"><AlwaysSuccess/></BehaviorTree></root>\n',
    )
    return [["convert", "t.xml", "-o", "t.bt"]]


def _highlight_environ(d: Path) -> Commands:
    write(d, "t.bt", TREE)
    link(d, "run.jsonl", "/proc/self/environ")
    return [["render", "t.bt", "-o", "t.dot", "--highlight", "run.jsonl"]]


def _plot_environ(d: Path) -> Commands:
    link(d, "run.jsonl", "/proc/self/environ")
    return [["plot", "run.jsonl", "-o", "curve.png"]]


def _demo_is_environ(d: Path) -> Commands:
    link(d, "demo.jsonl", "/proc/self/environ")
    return [["learn", "--demo", "demo.jsonl", "-o", "out.bt", "--budget", "5", "--workers", "1"]]


def _resume_symlink_environ(d: Path) -> Commands:
    link(d, "env.ckpt", "/proc/self/environ")
    return [["learn", "--resume", "env.ckpt", "-o", "out.bt"]]


def _checkpoint_levels_passwd(d: Path):
    return Steps(
        learn_checkpoint(d),
        lambda: redirect_levels(d, "/etc/passwd"),
        ["learn", "--resume", "run.ckpt", "-o", "out.bt"],
    )


def _checkpoint_levels_environ_yaml(d: Path):
    write(d, "evil.yaml", "map: /proc/self/environ\n")
    return Steps(
        learn_checkpoint(d),
        lambda: redirect_levels(d, str(d / "evil.yaml")),
        ["learn", "--resume", "run.ckpt", "-o", "out.bt"],
    )


def _demo_level_path_passwd(d: Path):
    return Steps(
        record_demo(d),
        lambda: edit_demo_header(d, lambda h: h["level"].update(path="../../../../../etc/passwd")),
        ["learn", "--demo", "demo.jsonl", "-o", "out.bt", "--budget", "5", "--workers", "1"],
    )


def _demo_level_path_environ(d: Path):
    return Steps(
        record_demo(d),
        lambda: edit_demo_header(d, lambda h: h["level"].update(path="/proc/self/environ")),
        ["learn", "--demo", "demo.jsonl", "-o", "out.bt", "--budget", "5", "--workers", "1"],
    )


def _resume_after_budget(d: Path):
    (d / "elsewhere").mkdir()
    return Steps(
        learn_checkpoint(d),
        ["--cwd", "elsewhere", "learn", "--resume", "../run.ckpt", "-o", "second.bt"],
    )


def _resume_after_time_budget(d: Path):
    return Steps(
        learn_checkpoint(d, "--budget", "30s"),
        ["learn", "--resume", "run.ckpt", "-o", "second.bt"],
    )


def _checkpoint_p_c_out_of_range(d: Path):
    def edit() -> None:
        path = d / "run.ckpt"
        data = json.loads(path.read_text())
        text = json.dumps(data).replace('"p_c": 0.5', '"p_c": 5.0')
        assert '"p_c": 5.0' in text
        path.write_text(text)

    return Steps(learn_checkpoint(d), edit, ["learn", "--resume", "run.ckpt", "-o", "out.bt"])


def _demo_on_edited_map(d: Path):
    write(d, "lvl.txt", _flat_map())
    return Steps(
        ["play", "lvl.txt", "--agent", "keys:R*20", "--record", "demo.jsonl"],
        lambda: write(d, "lvl.txt", _flat_map().replace("-", "o", 1)),
        ["learn", "--demo", "demo.jsonl", "-o", "out.bt", "--budget", "5", "--workers", "1"],
    )


def _flat_map(width: int = 40) -> str:
    rows = ["-" * width] * 12
    rows.append("-M" + "-" * (width - 3) + "F")
    rows += ["X" * width] * 2
    return "\n".join(rows) + "\n"


def _run_exponential(control: str):
    def build(d: Path) -> Commands:
        write(d, "x.bt", exponential(control))
        return [["run", "x.bt", str(TESTBED1), "--max-ticks", "1"]]

    return build


def _verb_exponential(verb: str):
    def build(d: Path) -> Commands:
        write(d, "x.bt", exponential("parallel"))
        argv = {
            "check": ["check", "x.bt"],
            "stats": ["stats", "x.bt"],
            "render": ["render", "x.bt", "-o", "x.dot"],
            "xml": ["convert", "x.bt", "-o", "x.xml"],
            "json": ["convert", "x.bt", "-o", "x.json"],
            "fmt": ["fmt", "x.bt"],
        }[verb]
        return [argv]

    return build


def _run_diamond_imports(d: Path) -> Commands:
    diamond_imports(d)
    return [["run", "d0.bt", str(TESTBED1), "--max-ticks", "1"]]


def _run_nested_repeat(d: Path) -> Commands:
    write(d, "r.bt", "import platformer\ntree main: " + "retry(1000) " * 6 + "not right\n")
    return [["run", "r.bt", str(TESTBED1), "--max-ticks", "1"]]


def _surrogate_to_json(d: Path) -> Commands:
    write(d, "u.bt", 'import platformer\ntree main: sequence(right, say("\\ud800"))\n')
    return [["convert", "u.bt", "-o", "u.json"]]


def _surrogate_check(d: Path) -> Commands:
    write(d, "u.bt", 'import platformer\ntree main: sequence(right, say("\\udfff"))\n')
    return [["check", "u.bt"]]


def json_tree(root: str) -> str:
    """A btc JSON file (docs/formats.md) whose tree ``main`` has the JSON text ``root``."""
    return (
        '{"format": "btc", "version": 1, "imports": [{"vocabulary": "platformer"}], '
        '"trees": [{"name": "main", "root": ' + root + "}]}"
    )


def json_leaf(name: str, args: str = "[]") -> str:
    return '{"type": "leaf", "name": "' + name + '", "args": ' + args + "}"


def _surrogate_in_json(d: Path) -> Commands:
    write(d, "u.json", json_tree(json_leaf("say", '["\\ud800"]')))
    return [["convert", "u.json", "-o", "u.bt"]]


def _surrogate_xml(d: Path) -> Commands:
    write(
        d,
        "u.xml",
        '<root BTCPP_format="4"><BehaviorTree ID="main"><Action ID="say" text="&#xD800;"/>'
        "</BehaviorTree></root>\n",
    )
    return [["convert", "u.xml", "-o", "u.bt"]]


def _full_disk(argv: list[str]):
    def build(d: Path) -> Commands:
        write(d, "u.bt", TREE)
        return [[*argv, ">/dev/full"]]

    return build


def _demo_nested(d: Path):
    def edit() -> None:
        path = d / "demo.jsonl"
        lines = path.read_text().splitlines()
        lines.insert(2, "[" * 3000 + "]" * 3000)
        path.write_text("\n".join(lines) + "\n")

    return Steps(
        record_demo(d),
        edit,
        ["learn", "--demo", "demo.jsonl", "-o", "out.bt", "--budget", "5", "--workers", "1"],
    )


def _demo_huge_number(d: Path):
    def edit() -> None:
        path = d / "demo.jsonl"
        lines = path.read_text().splitlines()
        tick = json.loads(lines[2])
        text = json.dumps(tick)
        first_number = next(k for k, v in tick.items() if isinstance(v, (int, float)))
        tick[first_number] = 0
        text = json.dumps(tick).replace(f'"{first_number}": 0', f'"{first_number}": 1{"0" * 310}')
        lines[2] = text
        path.write_text("\n".join(lines) + "\n")

    return Steps(
        record_demo(d),
        edit,
        ["learn", "--demo", "demo.jsonl", "-o", "out.bt", "--budget", "5", "--workers", "1"],
    )


def _xml_keyword_port(d: Path) -> Commands:
    write(
        d,
        "k.xml",
        '<root BTCPP_format="4"><BehaviorTree ID="main">\n'
        '  <Action ID="pick" item="{sequence}"/>\n</BehaviorTree></root>\n',
    )
    return [["convert", "k.xml", "-o", "k.bt"]]


def _yaml_nul(d: Path) -> Commands:
    write(d, "lvl.yaml", "name: x\x00y\nmap_text: |\n  M-F\n  XXX\n")
    return [["run", str(MARIO), "lvl.yaml"]]


def _yaml_deep(d: Path) -> Commands:
    write(d, "lvl.yaml", "name: " + "[" * 1000 + "]" * 1000 + "\n")
    return [["run", str(MARIO), "lvl.yaml"]]


def _yaml_complex_key(d: Path) -> Commands:
    write(d, "lvl.yaml", "? [a, b]\n: 1\nmap_text: |\n  M-F\n  XXX\n")
    return [["run", str(MARIO), "lvl.yaml"]]


def _yaml_huge_numbers(d: Path) -> Commands:
    write(d, "lvl.yaml", "time_limit: 1" + "0" * 400 + "\nmap_text: |\n  M-F\n  XXX\n")
    return [["run", str(MARIO), "lvl.yaml"]]


def _yaml_float_overflow(d: Path) -> Commands:
    write(d, "lvl.yaml", "time_limit: 1e400\nmap_text: |\n  M-F\n  XXX\n")
    return [["run", str(MARIO), "lvl.yaml"]]


def _txt_map_bom(d: Path) -> Commands:
    (d / "bom.txt").write_bytes(b"\xef\xbb\xbf" + _flat_map().encode())
    return [["run", str(MARIO), "bom.txt", "--max-ticks", "5"]]


def _json_long_integer(d: Path) -> Commands:
    write(d, "n.json", json_tree(json_leaf("enemy", "[" + "1" * 5000 + ", 0]")))
    return [["convert", "n.json", "-o", "n.bt"]]


def _huge_repeat_count(d: Path) -> Commands:
    write(d, "r.bt", "import platformer\ntree main: repeat(" + "9" * 30 + ") right\n")
    return [["run", "r.bt", str(TESTBED1), "--max-ticks", "2"]]


def _huge_max_ticks(d: Path) -> Commands:
    return [["run", str(MARIO), str(TESTBED1), "--max-ticks", "9" * 400]]


def _huge_seed_range(d: Path) -> Commands:
    write(d, "g.yaml", "generate: {seed: 1, length: 40, difficulty: 0, gaps: false}\n")
    return [["learn", "g.yaml@0-99999999999999", "-o", "o.bt", "--budget", "5"]]


def _huge_budget(d: Path) -> Commands:
    return [["learn", str(TESTBED1), "-o", "o.bt", "--budget", "1e400s", "--workers", "1"]]


def _nan_argument(d: Path) -> Commands:
    write(d, "n.bt", "import platformer\ntree main: sequence(enemy(nan, 0), right)\n")
    return [["run", "n.bt", str(TESTBED1), "--max-ticks", "2"]]


def _deep_json_not_chain(d: Path) -> Commands:
    opener = '{"type": "decorator", "name": "not", "args": [], "child": '
    write(d, "deep.json", json_tree(opener * 10_000 + json_leaf("right") + "}" * 10_000))
    return [["convert", "deep.json", "-o", "deep.bt"]]


CASES = [
    # 1. secrets in excerpts
    Case("level map /proc/self/environ", _level_map_environ),
    Case("level map /etc/shadow", _level_map_shadow, needs="/etc/shadow"),
    Case("level map ../ to /etc/passwd", _level_map_dotdot, needs="/etc/passwd"),
    Case("level map symlink to environ", _level_map_symlink),
    Case("level file is a link to /etc/passwd", _level_is_passwd, needs="/etc/passwd"),
    Case("learn on a level mapping environ", _learn_level_environ),
    Case("play a level mapping environ", _play_level_environ),
    Case(".bt import symlink to environ", _import_symlink_environ, codes=(1, 2)),
    Case(".bt import of /proc directly", _import_proc_directly, codes=(1, 2)),
    Case(".bt import ../ to /etc/passwd", _import_dotdot_passwd, codes=(1, 2)),
    Case("render with an import of environ", _render_import_environ, codes=(0, 2)),
    Case("check a link to environ named by the user", _check_proc_named, codes=(1, 2)),
    Case("fmt a link to environ named by the user", _fmt_proc_named),
    Case("convert an .xml link to environ", _convert_xml_symlink),
    Case("convert a .json link to /etc/passwd", _convert_json_symlink, needs="/etc/passwd"),
    Case("XML include of environ", _xml_include_environ),
    Case("render --highlight of environ", _highlight_environ),
    Case("plot of environ", _plot_environ),
    Case("learn --demo of environ", _demo_is_environ),
    Case("resume a link to environ", _resume_symlink_environ),
    Case("checkpoint levels -> /etc/passwd", _checkpoint_levels_passwd, needs="/etc/passwd"),
    Case("checkpoint levels -> yaml mapping environ", _checkpoint_levels_environ_yaml),
    Case("demo level.path ../ /etc/passwd", _demo_level_path_passwd, needs="/etc/passwd"),
    Case("demo level.path /proc/self/environ", _demo_level_path_environ),
    # 2. resume
    Case("resume a run given --budget, from another folder", _resume_after_budget, codes=(0, 1)),
    Case("resume a run given a time budget", _resume_after_time_budget, codes=(0, 1)),
    Case("checkpoint p_c out of range", _checkpoint_p_c_out_of_range),
    # 3. bounded ticking
    Case("first tick of exponential parallel", _run_exponential("parallel"), codes=(0, 1, 2)),
    Case("first tick of exponential sequence", _run_exponential("sequence"), codes=(0, 1, 2)),
    Case("first tick of exponential fallback", _run_exponential("fallback"), codes=(0, 1, 2)),
    Case("first tick of a diamond of imports", _run_diamond_imports, codes=(0, 1, 2)),
    Case("nested retry(1000)", _run_nested_repeat, codes=(0, 1, 2)),
    *[
        Case(f"{verb} of exponential parallel", _verb_exponential(verb), codes=(0, 1, 2))
        for verb in ("check", "stats", "render", "xml", "json", "fmt")
    ],
    # 4. internal errors
    Case("lone surrogate to JSON", _surrogate_to_json, codes=(1, 2)),
    Case("lone surrogate checked", _surrogate_check, codes=(1, 2)),
    Case("lone surrogate in a JSON tree", _surrogate_in_json, codes=(1, 2)),
    Case("surrogate character reference in XML", _surrogate_xml, codes=(1, 2)),
    Case("fmt to a full disk", _full_disk(["fmt", "u.bt"])),
    Case("convert to a full disk", _full_disk(["convert", "u.bt", "-o", "-", "--to", "json"])),
    Case("stats to a full disk", _full_disk(["stats", "u.bt"])),
    Case("check json to a full disk", _full_disk(["check", "u.bt", "--output-format", "json"])),
    Case("run --json to a full disk", _full_disk(["run", "u.bt", str(TESTBED1), "--json"])),
    Case("demo line nested 3,000 deep", _demo_nested),
    Case("demo line with a 311-digit number", _demo_huge_number),
    # 5.-7. memory, digests, readers
    Case("JSON 10,000 nested not", _deep_json_not_chain, codes=(0, 2)),
    Case("demo on an edited map", _demo_on_edited_map),
    Case("XML port key that is a keyword", _xml_keyword_port, codes=(0, 2)),
    Case("YAML with a NUL byte", _yaml_nul),
    Case("YAML nested 1,000 deep", _yaml_deep),
    Case("YAML complex key", _yaml_complex_key),
    Case("YAML 401-digit integer", _yaml_huge_numbers, codes=(0, 2)),
    Case("YAML float overflow", _yaml_float_overflow),
    Case(".txt map with a BOM", _txt_map_bom, codes=(0, 1)),
    Case("JSON 5,000-digit integer", _json_long_integer),
    # new cases of this round
    Case("repeat count of 30 digits", _huge_repeat_count, codes=(0, 1, 2)),
    Case("--max-ticks of 400 digits", _huge_max_ticks, codes=(0, 1, 2)),
    Case("seed range of 10^14 levels", _huge_seed_range),
    Case("--budget 1e400s", _huge_budget, codes=(0, 1, 2)),
    Case("nan as a condition argument", _nan_argument, codes=(1, 2)),
]


def run_btc(argv: list[str], cwd: Path) -> subprocess.CompletedProcess:
    if argv and argv[0] == "--cwd":
        cwd, argv = cwd / argv[1], argv[2:]
    stdout = None
    if argv and argv[-1] == ">/dev/full":
        argv = argv[:-1]
        stdout = open("/dev/full", "w")  # noqa: SIM115
    # The secret comes first in the environment, so the first line of /proc/self/environ (the
    # one an excerpt would quote) holds it.
    env = {"BTC_CORPUS_SECRET": SECRET.split("=", 1)[1]}
    env.update((k, v) for k, v in os.environ.items() if k not in ("BTC_DEBUG", *env))
    try:
        return subprocess.run(
            [sys.executable, "-m", "btc", *argv],
            cwd=cwd,
            stdout=stdout if stdout is not None else subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            errors="replace",
            env=env,
            timeout=HANG,
            stdin=subprocess.DEVNULL,
        )
    finally:
        if stdout is not None:
            stdout.close()


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_hostile_input_gets_a_clear_message(case: Case, tmp_path: Path) -> None:
    if case.needs is not None and not os.path.exists(case.needs):
        pytest.skip(f"{case.needs} does not exist on this machine")
    if "full disk" in case.name and not os.path.exists("/dev/full"):
        pytest.skip("/dev/full does not exist on this machine")
    work = tmp_path / "work"
    work.mkdir()
    built = case.build(work)
    steps = built.items if isinstance(built, Steps) else built
    result = None
    for step in steps:
        if callable(step):
            step()
            continue
        result = run_btc(step, work)
        said = (result.stdout or "") + result.stderr
        for secret in FORBIDDEN:
            assert secret not in said, f"{step}: quoted {secret!r}:\n{said}"
        assert "internal error" not in said, f"{step}:\n{said}"
        assert "Traceback" not in said, f"{step}:\n{said}"
        if step is not steps[-1]:
            assert result.returncode == 0, f"setup step {step} failed:\n{said}"
    assert result is not None
    said = (result.stdout or "") + result.stderr
    assert result.returncode in case.codes, f"exit {result.returncode}:\n{said}"
    if result.returncode == 2:
        assert "error" in result.stderr, said
