"""Project settings: ``btc.toml`` and ``pyproject.toml`` ``[tool.btc]`` (btc.settings,
docs/cli.md "Project settings")."""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import pytest

from btc.cli import main
from btc.settings import Settings, SettingsError, find_settings

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

VOCAB = """
import btc

vocab = btc.Vocabulary("robot")


@vocab.condition
def battery_low(ctx) -> bool:
    return False


@vocab.action
def dock(ctx) -> btc.Status:
    return btc.SUCCESS
"""
TREE = "import robot\n\ntree main: fallback(battery_low, dock)\n"


@pytest.fixture(autouse=True)
def _forget_imported_vocabularies(tmp_path_factory):
    """Each test's bot.py is another module ``bot``: forget the ones a test imported from its
    scratch folders (only those: the checkout and its virtualenv may lie under /tmp too)."""
    before = set(sys.modules)
    yield
    scratch = os.path.realpath(tmp_path_factory.getbasetemp())
    for name in set(sys.modules) - before:
        file = getattr(sys.modules[name], "__file__", None) or ""
        if os.path.realpath(file).startswith(scratch + os.sep):
            del sys.modules[name]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def project(tmp_path):
    """A project folder (a .git marks its top) with bot.py and trees/bot.bt."""
    (tmp_path / ".git").mkdir()
    (tmp_path / "bot.py").write_text(VOCAB)
    (tmp_path / "trees").mkdir()
    (tmp_path / "trees" / "bot.bt").write_text(TREE)
    return tmp_path


def test_a_folder_without_settings_has_empty_settings(project):
    assert find_settings(project / "trees" / "bot.bt") == Settings()


def test_btc_toml_is_found_from_a_file_in_a_subfolder(project):
    (project / "btc.toml").write_text('vocab = ["bot.py:vocab"]\n')
    settings = find_settings(project / "trees" / "bot.bt")
    assert settings.file == project / "btc.toml"
    assert settings.vocab == ("bot.py:vocab",)


def test_pyproject_tool_btc_is_found(project):
    (project / "pyproject.toml").write_text(
        '[project]\nname = "x"\n\n[tool.btc]\nvocab = ["bot:vocab"]\n'
    )
    assert find_settings(project / "trees" / "bot.bt").vocab == ("bot:vocab",)


def test_a_pyproject_without_tool_btc_is_passed_over(project):
    (project / "btc.toml").write_text('vocab = ["bot.py:vocab"]\n')
    (project / "trees" / "pyproject.toml").write_text("[tool.ruff]\nline-length = 99\n")
    assert find_settings(project / "trees" / "bot.bt").file == project / "btc.toml"


def test_the_closest_settings_file_wins(project):
    (project / "btc.toml").write_text('vocab = ["bot.py:vocab"]\n')
    (project / "trees" / "btc.toml").write_text("vocab = []\n")
    assert find_settings(project / "trees" / "bot.bt").file == project / "trees" / "btc.toml"


def test_btc_toml_wins_over_pyproject_in_the_same_folder(project):
    (project / "btc.toml").write_text('vocab = ["a:b"]\n')
    (project / "pyproject.toml").write_text('[tool.btc]\nvocab = ["c:d"]\n')
    assert find_settings(project / "bot.py").vocab == ("a:b",)


def test_the_walk_stops_at_the_top_of_a_repository(tmp_path):
    (tmp_path / "btc.toml").write_text('vocab = ["outside:vocab"]\n')
    repo = tmp_path / "repo"
    (repo / ".git").mkdir(parents=True)
    (repo / "a.bt").write_text(TREE)
    assert find_settings(repo / "a.bt") == Settings()


def test_path_is_relative_to_the_settings_file(project):
    (project / "btc.toml").write_text('vocab = ["bot:vocab"]\npath = ["lib", "."]\n')
    settings = find_settings(project / "trees" / "bot.bt")
    assert settings.path == (project / "lib", project)


def test_check_uses_the_settings_vocabulary(capsys, project):
    (project / "btc.toml").write_text('vocab = ["bot:vocab"]\n')
    code, _, err = run(capsys, "check", str(project / "trees" / "bot.bt"))
    assert (code, err) == (0, "1 file checked, 0 with problems\n")


def test_a_vocab_file_is_found_from_the_settings_file(capsys, project, monkeypatch):
    (project / "btc.toml").write_text('vocab = ["bot.py:vocab"]\n')
    monkeypatch.chdir(project / "trees")
    assert run(capsys, "check", "bot.bt")[0] == 0


def test_isolated_ignores_the_settings(capsys, project):
    (project / "btc.toml").write_text('vocab = ["bot:vocab"]\n')
    code, _, err = run(capsys, "check", "--isolated", str(project / "trees" / "bot.bt"))
    assert code == 1 and "unknown vocabulary 'robot'" in err


def test_vocab_on_the_command_line_replaces_a_settings_vocabulary_of_the_same_name(capsys, project):
    (project / "btc.toml").write_text('vocab = ["bot:vocab"]\n')
    (project / "other.py").write_text(VOCAB.replace("def dock", "def undock"))
    tree = project / "trees" / "bot.bt"
    tree.write_text("import robot\n\ntree main: fallback(battery_low, undock)\n")
    code, _, err = run(capsys, "check", "--vocab", f"{project / 'other.py'}:vocab", str(tree))
    assert (code, err) == (0, "1 file checked, 0 with problems\n")


def test_vocab_module_in_the_working_folder_is_found_as_python_m_finds_it(
    capsys, project, monkeypatch
):
    shutil.copy(project / "bot.py", project / "trees" / "mybot.py")
    monkeypatch.chdir(project / "trees")
    assert run(capsys, "check", "--vocab", "mybot:vocab", "bot.bt")[0] == 0


def test_an_unknown_key_names_the_file_line_and_key_with_a_suggestion(capsys, project):
    (project / "btc.toml").write_text('vocab = ["bot:vocab"]\nvocabs = []\n')
    code, _, err = run(capsys, "check", str(project / "trees" / "bot.bt"))
    assert code == 2
    assert "btc.toml:2:1: error: vocabs: unknown key (did you mean 'vocab'?)" in err


def test_a_key_of_the_wrong_type_is_an_error_at_its_line(project):
    (project / "pyproject.toml").write_text('[tool.btc]\n\nvocab = "bot:vocab"\n')
    with pytest.raises(SettingsError) as caught:
        find_settings(project / "bot.py")
    e = caught.value
    assert (e.line, e.message.split(":")[0]) == (3, "tool.btc.vocab")
    assert "expected a list of strings" in e.message


def test_malformed_toml_is_an_error_with_its_line_and_column(capsys, project):
    (project / "btc.toml").write_text('vocab = ["bot:vocab"]\npath = [\n  "a" "b"]\n')
    code, _, err = run(capsys, "check", str(project / "trees" / "bot.bt"))
    assert code == 2
    assert "btc.toml:3:" in err and "not valid TOML" in err and "Traceback" not in err


def test_a_vocabulary_that_does_not_import_is_an_error_at_the_vocab_key(capsys, project):
    (project / "btc.toml").write_text('# project\nvocab = ["nosuchmodule:vocab"]\n')
    code, _, err = run(capsys, "check", str(project / "trees" / "bot.bt"))
    assert code == 2
    assert "btc.toml:2:1: error: vocab: [0] 'nosuchmodule:vocab': cannot import" in err


def test_files_under_one_bad_settings_file_report_it_once(capsys, project):
    (project / "btc.toml").write_text("vocab = 1\n")
    (project / "trees" / "two.bt").write_text(TREE)
    code, _, err = run(capsys, "check", str(project / "trees"))
    assert code == 2 and err.count("error:") == 1
    assert err.splitlines()[-1] == "2 files checked, 0 with problems, 2 not checked"


def test_stats_render_and_convert_use_the_settings(capsys, project):
    (project / "btc.toml").write_text('vocab = ["bot:vocab"]\n')
    tree = str(project / "trees" / "bot.bt")
    code, out, err = run(capsys, "stats", tree, "--json")
    assert code == 0 and err == "" and '"condition": 1' in out
    assert run(capsys, "render", tree, "-o", str(project / "bot.dot"))[0] == 0
    code, _, err = run(capsys, "convert", tree, "-o", str(project / "bot.xml"))
    assert (code, err) == (0, "")
    assert "<battery_low/>" in (project / "bot.xml").read_text()
    assert '<Condition ID="battery_low"/>' in (project / "bot.xml").read_text()


def test_the_examples_folder_checks_clean_with_the_settings_it_ships(capsys):
    code, _, err = run(capsys, "check", "-q", str(EXAMPLES))
    assert code == 0, err


def test_learn_plays_the_settings_level_when_none_is_given(tmp_path, monkeypatch):
    from btc.stdlib.learner.cli.learn import _settings_levels

    (tmp_path / ".git").mkdir()
    (tmp_path / "btc.toml").write_text('level = "levels/gen.yaml@1-3"\n')
    (tmp_path / "levels").mkdir()
    (tmp_path / "sub").mkdir()
    monkeypatch.chdir(tmp_path / "sub")
    expected = [f"../levels/gen.yaml@{seed}" for seed in (1, 2, 3)]
    assert [str(level) for level in _settings_levels(None)] == expected


def test_a_settings_file_linked_out_of_its_folder_is_not_quoted(capsys, project, tmp_path_factory):
    secret = tmp_path_factory.mktemp("home") / "secret.toml"
    secret.write_text("password = hunter2\n")
    (project / "btc.toml").symlink_to(secret)
    code, _, err = run(capsys, "check", str(project / "trees" / "bot.bt"))
    assert code == 2 and "btc.toml:1:" in err and "not a valid settings file" in err
    assert "hunter2" not in err and "password" not in err


def test_standard_input_takes_the_settings_of_the_working_folder(capsys, project, monkeypatch):
    import io

    (project / "btc.toml").write_text('vocab = ["bot:vocab"]\n')
    monkeypatch.chdir(project)
    monkeypatch.setattr("sys.stdin", io.StringIO(TREE))
    assert run(capsys, "check", "-")[0] == 0


def test_a_module_of_the_same_name_in_another_project_is_an_error_not_a_stand_in(capsys, tmp_path):
    for name in ("one", "two"):
        folder = tmp_path / name
        folder.mkdir()
        (folder / "btc.toml").write_text('vocab = ["samename_vocab:vocab"]\n')
        (folder / "samename_vocab.py").write_text(VOCAB)
        (folder / "bot.bt").write_text(TREE)
    code, _, err = run(capsys, "check", str(tmp_path / "one"), str(tmp_path / "two"))
    assert code == 2
    assert "is not the module samename_vocab already imported from" in err
    assert err.splitlines()[-1] == "2 files checked, 0 with problems, 1 not checked"


def test_tool_btc_as_an_inline_table_is_found_too(project):
    (project / "pyproject.toml").write_text('[tool]\nbtc = { vocab = ["bot:vocab"] }\n')
    assert find_settings(project / "bot.py").vocab == ("bot:vocab",)
