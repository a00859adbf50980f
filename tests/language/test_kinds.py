"""btc.kinds labels leaves from the names in scope (btc.scope), without the checker, and gives
the checker's answer (Report.kind) wherever the checker has one."""

from __future__ import annotations

import ast as pyast
import pathlib
import subprocess
import sys

import pytest
from btc.stdlib.platformer import vocabulary as platformer

import btc
from btc import ast
from btc.checker import check
from btc.kinds import leaf_kinds, vocabulary_entries
from btc.scope import Scope
from btc.vocabulary import Vocabulary

ROOT = pathlib.Path(__file__).resolve().parents[2]
FILES = sorted(
    p
    for folder in ("examples", "tests", "bench")
    for p in (ROOT / folder).rglob("*.bt")
    if ".venv" not in p.parts
)


def names_used(scope: Scope) -> tuple[set[str], set[str]]:
    """(leaf names, decorator names) of every tree in scope."""
    leaves, decorators = set(), set()
    for tree in scope.trees.values():
        for node in ast.walk(tree.body):
            if isinstance(node, ast.Leaf):
                leaves.add(node.name)
            elif isinstance(node, ast.Decorator):
                decorators.add(node.name)
    return leaves, decorators


def the_checkers_answer(module, vocabularies, name: str) -> str | None:
    """What btc.kinds answered before it stopped running the checker: a tree of the module,
    else the checker's Report.kind, else the vocabularies given and imported by name."""
    if name in {t.name for t in module.trees}:
        return "tree"
    answer = check(module, vocabularies).kind(name)
    if answer is not None:
        return answer
    entry = vocabulary_entries(module, vocabularies).get(name)
    return entry.kind if entry is not None else None


def assert_same_answers(module, vocabularies=()) -> int:
    kind = leaf_kinds(module, vocabularies)
    scope = Scope(module, vocabularies, None).load()
    report = check(module, vocabularies)
    leaves, decorators = names_used(scope)
    for name in leaves:
        assert kind(name) == the_checkers_answer(module, vocabularies, name), name
    # Decorator names too (the metadata attributes kept from XML are the checker's own).
    for name in decorators - {"_description", "_autoremap"}:
        assert scope.kind(name) == report.kind(name), name
    return len(leaves)


def test_the_files_are_found():
    assert len(FILES) >= 15
    assert ROOT / "examples" / "mario.bt" in FILES


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
@pytest.mark.parametrize("given", [(), (platformer,)], ids=["imports only", "platformer given"])
def test_leaf_kinds_answer_as_the_checker_does(path, given):
    module = btc.parse_file(path)
    assert_same_answers(module, given)


def test_files_that_do_not_check(tmp_path):
    lib = tmp_path / "lib.bt"
    lib.write_text("import platformer\ntree helper: sequence(enemy(1, 0), jump)\n")
    (tmp_path / "broken.bt").write_text("tree : (\n")
    cases = {
        # a misspelt leaf, a tree shadowing a vocabulary name, a reference to an imported tree
        "misspelt.bt": 'import "lib.bt"\n'
        "tree main: fallback(helper, rihgt, jump)\n"
        "tree jump: shoot\n",
        # the vocabulary is missing: its names are unknown, the imported file's are known
        "missing.bt": 'import nowhere\nimport "lib.bt"\n'
        "tree main: sequence(scan, helper, enemy(0, 1))\n",
        # an imported file that does not exist, and one that does not parse
        "absent.bt": 'import "absent.bt"\nimport "broken.bt"\ntree main: sequence(helper, go)\n',
        # a tree of the imported file defined again; a file importing itself
        "twice.bt": 'import "twice.bt"\nimport "lib.bt"\n'
        "tree main: sequence(helper, right)\n"
        "tree helper: enemy(1, 1)\n",
    }
    for name, text in cases.items():
        path = tmp_path / name
        path.write_text(text)
        module = btc.parse_file(path)
        assert check(module).errors, name  # none of them checks
        assert assert_same_answers(module) >= 2, name
    kind = leaf_kinds(btc.parse_file(tmp_path / "missing.bt"))
    assert [kind(n) for n in ("scan", "helper", "enemy")] == [None, "tree", "condition"]
    kind = leaf_kinds(btc.parse_file(tmp_path / "misspelt.bt"))
    assert [kind(n) for n in ("rihgt", "jump", "helper")] == [None, "tree", "tree"]


def test_an_ambiguous_name_has_the_first_vocabulary_s_kind():
    first, second = Vocabulary("first"), Vocabulary("second")
    first.add("condition", lambda ctx: True, name="x")
    second.add("action", lambda ctx: btc.SUCCESS, name="x")
    module = btc.parse("tree main: x\n")
    assert leaf_kinds(module, [first, second])("x") == "condition"
    assert check(module, [first, second]).kind("x") == "condition"
    assert assert_same_answers(module, [first, second]) == 1


def test_a_broken_vocabulary_leaves_the_other_names_known(monkeypatch):
    import btc.scope

    def resolve(name):
        if name == "bad":
            raise RuntimeError("no")
        return btc.vocabulary.resolve(name)

    monkeypatch.setattr(btc.scope, "resolve", resolve)
    module = btc.parse("import bad\nimport platformer\ntree main: sequence(enemy(1, 0), zzz)\n")
    kind = leaf_kinds(module)
    assert (kind("enemy"), kind("zzz"), kind("main")) == ("condition", None, "tree")


def test_kinds_does_not_import_the_checker():
    # In a fresh interpreter: everything btc.kinds needs, transitively, is loaded by its import.
    code = "import sys, btc.kinds; print(sorted(m for m in sys.modules if m.startswith('btc.')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = pyast.literal_eval(out.stdout)
    assert "btc.kinds" in loaded and "btc.scope" in loaded
    assert "btc.checker" not in loaded
