"""A .bt file cannot run code: names and strings never reach generated Python unescaped, and
imports resolve only registered vocabularies and .bt files."""

from __future__ import annotations

import pytest

import btc
from btc import ast
from btc.compiler import compile

HOSTILE_STRINGS = [
    "'); import os; os.system('echo pwned'); ('",
    '"""\nimport os\n"""',
    "\\'\n__import__('os').system('true')\n",
    "{ctx}.__class__",
    "\x00\x1b[2J",
]


def echo_vocab():
    v = btc.Vocabulary("echo")

    @v.action
    def say(ctx, text: str) -> btc.Status:
        ctx.append(text)
        return btc.SUCCESS

    return v


@pytest.mark.parametrize("text", HOSTILE_STRINGS)
def test_string_arguments_arrive_verbatim_and_run_nothing(text):
    tree = compile(ast.Leaf("say", (text,)), [echo_vocab()])
    seen: list = []
    assert tree.tick(seen) is btc.SUCCESS
    assert seen == [text]


@pytest.mark.parametrize("text", HOSTILE_STRINGS)
def test_hostile_strings_survive_parse_format_compile(text):
    module = ast.Module((ast.Import("echo"),), (ast.TreeDef("main", ast.Leaf("say", (text,))),))
    source = btc.format(module)
    reparsed = btc.parse(source)
    assert reparsed == module
    seen: list = []
    compile(reparsed, [echo_vocab()]).tick(seen)
    assert seen == [text]


@pytest.mark.parametrize("name", ["__import__", "os", "system", "eval", "_bad", "SUCCESS", "ctx"])
def test_python_names_as_leaf_names_are_just_unknown_names(name):
    with pytest.raises(btc.BTCheckError, match="unknown"):
        compile(f"tree main: {name}\n")


def test_dotted_names_are_a_syntax_error():
    with pytest.raises(btc.BTSyntaxError):
        btc.parse("tree main: os.system\n")


@pytest.mark.parametrize("name", ["_L0", "_n0", "SUCCESS", "_tick", "ctx", "__import__"])
def test_tree_names_never_become_python_identifiers(name):
    v = echo_vocab()
    module = ast.Module(
        (),
        (
            ast.TreeDef("main", ast.Sequence([ast.Leaf(name), ast.Leaf("say", ("x",))])),
            ast.TreeDef(name, ast.Leaf("say", ("inner",))),
        ),
    )
    seen: list = []
    compile(module, [v]).tick(seen)
    assert seen == ["inner", "x"]


def test_generated_code_has_no_builtins():
    tree = compile(ast.Leaf("say", ("x",)), [echo_vocab()])
    assert tree._ns["__builtins__"] == {}


@pytest.mark.parametrize("target", ["os", "subprocess", "sys", "btc"])
def test_import_resolves_no_python_module(target):
    report = btc.check(btc.parse(f"import {target}\ntree main: x\n"))
    assert any("unknown vocabulary" in d.message for d in report.errors)


def test_dotted_import_is_a_syntax_error():
    with pytest.raises(btc.BTSyntaxError):
        btc.parse("import btc.compiler\ntree main: x\n")


def test_import_of_a_non_bt_path_is_refused(tmp_path):
    (tmp_path / "evil.py").write_text("raise SystemExit('ran')\n")
    main = tmp_path / "main.bt"
    main.write_text('import "evil.py"\ntree main: x\n')
    report = btc.check(btc.parse_file(main))
    assert any("only .bt files" in d.message for d in report.errors)
