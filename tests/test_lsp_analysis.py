"""What btc lsp relies on in the checker, and its analysis without the protocol (no pygls):
``check(read=...)`` reads imported files through the editor's texts, diagnostics name the other
places they speak of (``Diagnostic.related``), and an unsaved import is what the analysis
checks against."""

from __future__ import annotations

from pathlib import Path

import btc
from btc.checker import check
from btc.lsp.analysis import Project
from btc.parser import parse


def write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def test_check_reads_imported_files_with_the_reader_it_is_given(tmp_path):
    write(tmp_path, "lib.bt", "import platformer\ntree step: jump\n")
    module = parse('import "lib.bt"\ntree main: step\n', filename=str(tmp_path / "main.bt"))
    read = []

    def reader(path):
        read.append(Path(path).name)
        return parse("import platformer\ntree step: jupm\n", filename=str(path))

    report = check(module, read=reader)
    assert read == ["lib.bt"]
    assert ["unknown action or condition 'jupm' (did you mean 'jump'?)"] == [
        d.message for d in report.diagnostics
    ]


def test_a_tree_defined_twice_names_its_first_definition_as_a_related_place(tmp_path):
    lib = write(tmp_path, "lib.bt", "import platformer\ntree step: jump\n")
    module = parse('import "lib.bt"\ntree main: step\ntree step: right\n', str(tmp_path / "m.bt"))
    [d] = check(module).diagnostics
    assert d.related == ((str(lib), 2, 1, 16, "the first definition of 'step'"),)


def test_a_blackboard_key_of_two_types_names_the_leaf_that_typed_it_first(tmp_path):
    vocab = btc.Vocabulary("typed")

    @vocab.action
    def put(ctx, value: btc.Output[int]) -> btc.Status:
        return btc.SUCCESS

    @vocab.action
    def say(ctx, text: str) -> btc.Status:
        return btc.SUCCESS

    module = parse("tree main: sequence(put({k}), say({k}))\n", str(tmp_path / "m.bt"))
    [d] = check(module, [vocab]).diagnostics
    [(filename, line, column, _, what)] = d.related
    assert (line, column) == (1, 21) and "put" in what


def test_a_recursive_cycle_names_its_trees_as_related_places(tmp_path):
    module = parse("import platformer\ntree a: b\ntree b: a\n", str(tmp_path / "m.bt"))
    [d] = [d for d in check(module).diagnostics if "recursive" in d.message]
    assert sorted(line for _, line, _, _, _ in d.related) == [2, 3]


def test_an_unsaved_import_is_checked_as_the_editor_has_it(tmp_path):
    write(tmp_path, "lib.bt", "import platformer\ntree step: jump\n")
    main = write(tmp_path, "main.bt", 'import "lib.bt"\ntree main: step\n')
    project = Project()
    project.open(str(main), main.read_text())
    assert project.analysis(str(main)).problems == []
    project.open(str(tmp_path / "lib.bt"), "import platformer\ntree hop: jump\n")
    [problem] = project.analysis(str(main)).problems
    assert "'step'" in problem.message and problem.range == (1, 11, 1, 15)
