"""Issue 14: the CLI is the package btc/cli/ (and the standard library's cli/ packages): one
module per verb, argparse only there, one exit-code type, one head for the CLI's own messages."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import btc.cli
from btc.cli import COMMANDS, main
from btc.cli.common import ExitCode

ROOT = Path(__file__).resolve().parent.parent


def _cli_module(path: Path) -> bool:
    """A module of a cli/ package, or ``python -m btc``'s ``__main__``."""
    parts = path.relative_to(ROOT).parts
    return "cli" in parts[:-1] or parts[-1] == "__main__.py"


def _imports(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            names.add(node.module)
    return names


LIBRARY = sorted(
    p for top in ("btc", "stdlib") for p in (ROOT / top).rglob("*.py") if not _cli_module(p)
)


def test_there_are_library_modules_to_look_at():
    assert len(LIBRARY) > 30 and ROOT / "btc" / "render.py" in LIBRARY


@pytest.mark.parametrize("path", LIBRARY, ids=lambda p: str(p.relative_to(ROOT)))
def test_library_modules_have_no_argparse(path):
    assert "argparse" not in _imports(path)


def test_library_modules_do_not_import_the_cli():
    users = [str(p.relative_to(ROOT)) for p in LIBRARY if any(
        name == "btc.cli" or name.startswith("btc.cli.") for name in _imports(p)
    )]  # fmt: skip
    assert users == []


def test_the_core_names_the_standard_library_by_string_only():
    """DESIGN.md: btc/ (its CLI included) finds the stdlib's verbs and vocabularies through
    registry strings, and never imports it."""
    users = [
        str(p.relative_to(ROOT))
        for p in sorted((ROOT / "btc").rglob("*.py"))
        if any(name == "btc.stdlib" or name.startswith("btc.stdlib.") for name in _imports(p))
    ]
    assert users == []


def test_every_verb_is_a_module_of_a_cli_package():
    for verb, (module, _) in COMMANDS.items():
        package, _, name = module.rpartition(".")
        assert package.endswith(".cli") or package == "btc.cli", verb
        assert name == verb


def test_the_exit_codes_are_those_of_docs_cli_md():
    assert [(c.name, int(c)) for c in ExitCode] == [
        ("OK", 0),
        ("PROBLEMS", 1),
        ("ERROR", 2),
        ("INTERRUPTED", 130),
    ]
    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    words = " ".join(text.split())  # the page's lines are wrapped anywhere
    assert "ran and found problems" in words and "130 interrupted" in words
    assert "(`btc.cli.common.ExitCode`, in the manner of ruff's):" in words
    assert "| verb | 0 | 1 (problems found) | 2 (could not run) |" in words  # issue 24's table


@pytest.mark.parametrize(
    "argv, head",
    [
        (["fmt", "--width", "5", "x.bt"], "btc fmt: error: --width 5: must be at least 20"),
        (["render", "a.bt", "--tick", "3", "-o", "t.dot"], "btc render: error: --tick needs"),
        (["convert", "a.bt", "-o", "-"], "btc convert: error: writing to standard output"),
        (["check", "-", "-"], "btc check: error: '-' (standard input) can be given only once"),
        (["learn", "-o", "x.bt", "--budget", "lots"], "btc learn: error: bad --budget 'lots'"),
        (["play", "lvl.txt", "--agent", "astar:0"], "btc play: error:"),
    ],
)
def test_errors_without_a_file_are_headed_by_the_verb(capsys, tmp_path, monkeypatch, argv, head):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "lvl.txt").write_text("-" * 20 + "\n" + "M" + "-" * 18 + "F\n" + "X" * 20 + "\n")
    assert main(argv) == ExitCode.ERROR
    assert capsys.readouterr().err.startswith(head)


def test_argparse_usage_errors_have_the_same_head(capsys):
    with pytest.raises(SystemExit) as info:
        main(["render", "a.bt"])
    assert info.value.code == 2
    assert "btc render: error: the following arguments are required: -o/--output" in (
        capsys.readouterr().err
    )


def test_interruption_and_internal_errors_are_headed_by_the_verb(capsys, monkeypatch, tmp_path):
    import btc.cli.stats

    path = tmp_path / "t.bt"
    path.write_text("tree main: go\n")

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(btc.cli.stats, "execute", interrupted)
    assert main(["stats", str(path)]) == ExitCode.INTERRUPTED == 130
    assert capsys.readouterr().err == "btc stats: interrupted\n"

    def broken(args):
        raise RuntimeError("oops")

    monkeypatch.setattr(btc.cli.stats, "execute", broken)
    monkeypatch.delenv("BTC_DEBUG", raising=False)
    assert main(["stats", str(path)]) == ExitCode.ERROR
    err = capsys.readouterr().err
    assert err.startswith("btc stats: internal error: RuntimeError: oops\nbtc stats: this is a bug")


def test_main_is_the_entry_point():
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert 'btc = "btc.cli:main"' in text and btc.cli.main is main


def test_a_verb_imports_only_its_own_module():
    # `btc check` must not pay for the learner (numpy) or stats (networkx): only the named
    # verb's module is imported; `btc --help` lists every verb without importing any.
    import subprocess
    import sys

    probe = (
        "import sys, btc.cli\n"
        "code = btc.cli.main(sys.argv[1:])\n"
        "heavy = sorted(m for m in ('numpy', 'networkx', 'btc.stdlib.learner.cli.learn',"
        " 'btc.cli.stats', 'btc.cli.render') if m in sys.modules)\n"
        "print(code, ' '.join(heavy))\n"
    )
    run = subprocess.run(
        [sys.executable, "-c", probe, "check", str(ROOT / "examples" / "mario.bt")],
        capture_output=True,
        text=True,
        check=True,
    )
    assert run.stdout.split("\n")[-2] == "0 "
    run = subprocess.run([sys.executable, "-c", probe, "--version"], capture_output=True, text=True)
    assert run.returncode == 0 and run.stdout.startswith("btc ")
    listing = btc.cli.build_parser(None).format_help()
    assert all(verb in listing for verb in COMMANDS)
    # the default parser still knows every verb's options (docs and --help of each verb)
    assert (
        "--budget"
        in btc.cli.build_parser()._subparsers._group_actions[0].choices["learn"].format_help()
    )
