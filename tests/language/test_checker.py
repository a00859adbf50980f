"""The checker finds unknown names, wrong arities and types, bad references — with positions."""

from __future__ import annotations

import pytest

import btc
from btc import ast
from btc.checker import check


def vocab():
    v = btc.Vocabulary("mine")

    @v.condition
    def enemy(ctx, dx: int, dy: int) -> bool:
        return False

    @v.condition
    def near(ctx, distance: float = 1.0) -> bool:
        return False

    @v.action
    def jump(ctx) -> btc.Status:
        return btc.SUCCESS

    @v.action
    def say(ctx, text: str) -> btc.Status:
        return btc.SUCCESS

    @v.decorator
    def cooldown(ctx, child, state, ticks: int) -> btc.Status:
        return child()

    return v


def errors(text: str, vocabularies=None) -> list:
    module = btc.parse(text, filename="t.bt")
    return check(module, [vocab()] if vocabularies is None else vocabularies).errors


def warnings(text: str) -> list:
    return check(btc.parse(text, filename="t.bt"), [vocab()]).warnings


def test_a_correct_file_checks_clean():
    text = 'tree main: fallback(sequence(enemy(1, 0), jump), cooldown(3) say("hi"), near)\n'
    report = check(btc.parse(text), [vocab()])
    assert report.ok and not report.diagnostics
    assert report.kind("enemy") == "condition" and report.kind("jump") == "action"


def test_unknown_name_suggests_the_closest():
    (error,) = errors("tree main:\n    sequence:\n        jupm\n")
    assert "unknown action or condition 'jupm'" in error.message
    assert "did you mean 'jump'" in error.message
    assert (error.filename, error.line, error.column) == ("t.bt", 3, 9)


def test_error_renders_with_source_line_and_caret():
    (error,) = errors("tree main: sequence(enemy(1, 0), jupm)\n")
    text = error.render()
    assert text.startswith("t.bt:1:34: error: unknown action or condition 'jupm'")
    assert text.splitlines()[1].strip() == "tree main: sequence(enemy(1, 0), jupm)"
    assert text.splitlines()[2].index("^") == text.splitlines()[1].index("jupm")


def test_wrong_argument_count():
    (error,) = errors("tree main: enemy(1)\n")
    assert "takes 2 arguments, got 1" in error.message


def test_wrong_argument_type():
    (error,) = errors('tree main: enemy(1, "up")\n')
    assert "argument 'dy' of 'enemy' must be int, got str 'up'" in error.message


def test_bool_is_not_an_int_but_an_int_is_a_float():
    assert errors("tree main: enemy(true, 0)\n")
    assert not errors("tree main: near(2)\n")


def test_optional_arguments_may_be_left_out():
    assert not errors("tree main: sequence(near, near(0.5))\n")
    assert errors("tree main: near(1.0, 2.0)\n")


def test_parallel_threshold_out_of_range():
    (error,) = errors("tree main: parallel(3, jump, jump)\n")
    assert "between 1 and 2" in error.message
    assert not errors("tree main: parallel(2, jump, jump)\n")


def test_builtin_decorator_arguments():
    assert "takes 1 argument" in errors("tree main: repeat jump\n")[0].message
    assert "at least 1" in errors("tree main: repeat(0) jump\n")[0].message
    assert "takes 0 arguments" in errors("tree main: not(2) jump\n")[0].message


def test_unknown_decorator_and_leaf_used_as_decorator():
    assert "unknown decorator 'coldown'" in errors("tree main: coldown(3) jump\n")[0].message
    assert "is an action, not a decorator" in errors("tree main: jump jump\n")[0].message
    assert "needs a child" in errors("tree main: cooldown(3)\n")[0].message


def test_undefined_tree_reference():
    (error,) = errors("tree main: sequence(jump, helper)\n")
    assert "unknown action or condition 'helper'" in error.message


def test_duplicate_tree():
    module = ast.Module((), (ast.TreeDef("main", ast.Leaf("jump")),) * 2)
    (error,) = check(module, [vocab()]).errors
    assert "defined twice" in error.message
    with pytest.raises(btc.BTSyntaxError, match="already defined"):
        btc.parse("tree main: jump\ntree main: jump\n")


def test_recursive_references_are_errors():
    (error,) = errors("tree main: a\ntree a: sequence(jump, b)\ntree b: fallback(a, jump)\n")
    assert "recursive tree reference" in error.message and "a -> b -> a" in error.message


def test_tree_reference_takes_no_arguments():
    assert "takes no arguments" in errors("tree main: helper(1)\ntree helper: jump\n")[0].message


def test_tree_may_not_shadow_a_vocabulary_name():
    assert "rename the tree" in errors('tree main: jump\ntree jump: say("x")\n')[0].message


def test_unused_tree_is_a_warning_not_an_error():
    text = "tree main: jump\ntree spare: jump\n"
    assert not errors(text)
    (warning,) = warnings(text)
    assert "tree 'spare' is never used" in warning.message and warning.line == 2


def test_empty_control_is_a_warning():
    (warning,) = warnings("tree main: sequence()\n")
    assert "empty sequence always succeeds" in warning.message


def test_unknown_vocabulary_import():
    module = btc.parse("import platfomer\ntree main: right\n", filename="t.bt")
    report = check(module)
    assert "unknown vocabulary 'platfomer'" in report.errors[0].message
    assert "did you mean 'platformer'" in report.errors[0].message


def test_platformer_vocabulary_is_importable_by_name():
    report = check(btc.parse("import platformer\ntree main: sequence(enemy(1, 0), shoot)\n"))
    assert report.ok


def test_file_imports_bring_their_trees(tmp_path):
    (tmp_path / "lib.bt").write_text("tree helper: sequence(jump, jump)\n")
    main = tmp_path / "main.bt"
    main.write_text('import "lib.bt"\ntree main: fallback(helper, jump)\n')
    report = check(btc.parse_file(main), [vocab()])
    assert report.ok, report.diagnostics
    assert set(report.program.trees) == {"main", "helper"}


def test_missing_file_import_is_an_error(tmp_path):
    main = tmp_path / "main.bt"
    main.write_text('import "nowhere.bt"\ntree main: jump\n')
    (error,) = check(btc.parse_file(main), [vocab()]).errors
    assert "no such file" in error.message and error.line == 1


def test_syntax_error_in_an_imported_file_names_that_file(tmp_path):
    (tmp_path / "lib.bt").write_text("tree helper: sequence(jump\n")
    main = tmp_path / "main.bt"
    main.write_text('import "lib.bt"\ntree main: jump\n')
    (error,) = check(btc.parse_file(main), [vocab()]).errors
    assert error.filename.endswith("lib.bt")


def test_cyclic_file_imports_terminate(tmp_path):
    (tmp_path / "a.bt").write_text('import "b.bt"\ntree main: x\n')
    (tmp_path / "b.bt").write_text('import "a.bt"\ntree x: jump\n')
    report = check(btc.parse_file(tmp_path / "a.bt"), [vocab()])
    assert report.ok, report.diagnostics


def test_compile_raises_the_first_error_with_all_diagnostics():
    with pytest.raises(btc.BTCheckError) as info:
        btc.compile("tree main: sequence(jupm, enemy(1))\n", [vocab()])
    assert len(info.value.diagnostics) == 2


def test_root_is_main_else_the_first_tree():
    report = check(btc.parse('tree first: jump\ntree main: say("x")\n'), [vocab()])
    assert report.program.root.name == "main"
    report = check(btc.parse("tree first: jump\ntree other: first\n"), [vocab()])
    assert report.program.root.name == "first"


def test_checker_handles_deep_trees_without_recursion():
    node: ast.Node = ast.Leaf("jump")
    for _ in range(20_000):
        node = ast.Decorator("not", (), node)
    module = ast.Module((), (ast.TreeDef("main", node),))
    assert check(module, [vocab()]).ok
