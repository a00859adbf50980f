"""Issue 14: `btc check` and `btc fmt` follow ruff/black habits (folders, several paths,
summary lines, JSON diagnostics, `-`, `--check --diff`, exit codes of docs/cli.md)."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from btc.cli import main

CLEAN = "import platformer\n\ntree main: right\n"
UGLY = "import platformer\n\ntree main:   right\n"
BAD = "import platformer\n\ntree main: jupm\n"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def tree(tmp_path):
    """A folder: two files at the top, one in a subfolder, one in a hidden folder, one not .bt."""
    (tmp_path / "b.bt").write_text(CLEAN)
    (tmp_path / "a.bt").write_text(UGLY)
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "c.bt").write_text(BAD.replace("\n\n", "\n"))
    (tmp_path / ".hidden").mkdir()
    (tmp_path / ".hidden" / "d.bt").write_text(BAD)
    (tmp_path / "notes.txt").write_text("tree main: (((")
    return tmp_path


def test_check_folder_checks_bt_files_sorted_skipping_hidden(capsys, tree):
    code, out, err = run(capsys, "check", "--output-format", "json", tree)
    assert code == 1
    doc = json.loads(out)
    assert doc["files"] == [str(tree / "a.bt"), str(tree / "b.bt"), str(tree / "sub" / "c.bt")]
    assert [d["file"] for d in doc["diagnostics"]] == [str(tree / "sub" / "c.bt")]


def test_check_summary_line(capsys, tree):
    code, _, err = run(capsys, "check", tree)
    assert code == 1
    assert err.splitlines()[-1] == "3 files checked, 1 with problems"
    assert f"{tree / 'sub' / 'c.bt'}:2:12: error: unknown action" in err
    code, _, err = run(capsys, "check", tree / "b.bt")
    assert code == 0 and err.splitlines() == ["1 file checked, 0 with problems"]


def test_check_quiet_prints_no_summary(capsys, tree):
    code, _, err = run(capsys, "check", "-q", tree / "b.bt")
    assert code == 0 and err == ""


def test_check_several_files_and_a_file_named_twice(capsys, tree):
    code, _, err = run(capsys, "check", tree / "b.bt", tree / "a.bt", tree / "b.bt")
    assert code == 0 and err.splitlines()[-1] == "2 files checked, 0 with problems"


def test_check_unreadable_file_among_others_exits_2(capsys, tree):
    code, _, err = run(capsys, "check", tree / "b.bt", tree / "nope.bt")
    assert code == 2
    assert "no such file" in err
    assert err.splitlines()[-1] == "2 files checked, 0 with problems, 1 not checked"


def test_check_json_schema(capsys, tmp_path):
    bad = tmp_path / "bad.bt"
    bad.write_text(BAD)
    broken = tmp_path / "broken.bt"
    broken.write_text("tree main: sequence(a,\n")
    code, out, err = run(capsys, "check", "--output-format", "json", bad, broken)
    assert code == 1  # a syntax error is a problem found, as a name error is (issue 24)
    doc = json.loads(out)  # one document, nothing else on stdout
    assert doc["version"] == 1
    assert doc["summary"] == {"files": 2, "with_problems": 2, "not_checked": 0, "exit_code": 1}
    first, second = doc["diagnostics"]
    assert first == {
        "file": str(bad),
        "line": 3,
        "column": 12,
        "end_column": 16,
        "key": None,
        "severity": "error",
        "kind": "check",
        "message": "unknown action or condition 'jupm' (did you mean 'jump'?)",
    }
    assert second["file"] == str(broken) and second["kind"] == "syntax"
    assert second["severity"] == "error" and isinstance(second["line"], int)
    assert "error:" not in err.splitlines()[0]  # the diagnostics are in the JSON, not on stderr


def test_check_json_warnings_and_quiet(capsys, tmp_path):
    path = tmp_path / "w.bt"
    path.write_text("import platformer\ntree main: right\ntree spare: left\n")
    code, out, _ = run(capsys, "check", "--output-format", "json", path)
    assert code == 0
    (d,) = json.loads(out)["diagnostics"]
    assert d["severity"] == "warning" and d["line"] == 3
    code, out, err = run(capsys, "check", "--output-format", "json", "-q", path)
    assert code == 0 and json.loads(out)["diagnostics"] == [] and err == ""


def test_check_stdin(capsys, monkeypatch):
    monkeypatch.setattr("sys.stdin", io.StringIO(BAD))
    code, out, _ = run(capsys, "check", "--output-format", "json", "-")
    assert code == 1
    assert json.loads(out)["diagnostics"][0]["file"] == "<stdin>"


def test_stdin_only_once(capsys, monkeypatch):
    monkeypatch.setattr("sys.stdin", io.StringIO(CLEAN))
    code, _, err = run(capsys, "check", "-", "-")
    assert code == 2 and "only once" in err


def test_check_unknown_tree_is_a_usage_error(capsys, tree):
    code, _, err = run(capsys, "check", "--tree", "nope", tree / "b.bt")
    assert code == 2
    assert "--tree nope: no such tree (the trees are main)" in err
    assert run(capsys, "check", "--tree", "main", tree / "b.bt")[0] == 0


def test_render_unknown_tree_is_a_usage_error(capsys, tree):
    code, _, err = run(capsys, "render", tree / "b.bt", "--tree", "nope", "-o", tree / "t.dot")
    assert code == 2 and "no tree named 'nope'" in err
    assert not (tree / "t.dot").exists()


def test_fmt_check_folder_summary(capsys, tree):
    code, out, err = run(capsys, "fmt", "--check", tree)
    assert code == 1 and out == ""
    lines = err.splitlines()
    assert lines[:-1] == [
        f"would reformat {tree / 'a.bt'}",
        f"would reformat {tree / 'sub' / 'c.bt'}",
    ]
    assert lines[-1] == "2 files would be reformatted, 1 unchanged"
    code, _, err = run(capsys, "fmt", "--check", tree / "b.bt")
    assert code == 0 and err == "0 files would be reformatted, 1 unchanged\n"
    assert (tree / "a.bt").read_text() == UGLY  # --check changes nothing


def test_fmt_check_summary_counts_failures(capsys, tmp_path):
    (tmp_path / "broken.bt").write_text("tree main: sequence(a,\n")
    (tmp_path / "ok.bt").write_text(CLEAN)
    code, _, err = run(capsys, "fmt", "--check", tmp_path)
    assert code == 2
    assert (
        err.splitlines()[-1]
        == "0 files would be reformatted, 1 unchanged, 1 could not be formatted"
    )


def test_fmt_check_diff_prints_the_diff_and_exits_1(capsys, tree):
    code, out, err = run(capsys, "fmt", "--check", "--diff", tree / "a.bt", tree / "b.bt")
    assert code == 1
    assert out.startswith(f"--- {tree / 'a.bt'}\n") and "+tree main: right\n" in out
    assert str(tree / "b.bt") not in out
    assert err.splitlines()[-1] == "1 file would be reformatted, 1 unchanged"
    assert run(capsys, "fmt", "--check", "--diff", tree / "b.bt")[:2] == (0, "")


def test_fmt_diff_exits_1_when_there_is_a_diff(capsys, tree):
    # ruff format --diff's convention (issue 24): a diff is a finding, as with --check.
    code, out, _ = run(capsys, "fmt", "--diff", tree / "a.bt")
    assert code == 1 and "+tree main: right" in out


def test_fmt_diff_exits_0_when_nothing_would_change(capsys, tree):
    assert run(capsys, "fmt", "--diff", tree / "b.bt")[:2] == (0, "")


def test_fmt_folder_takes_markdown_pages_and_formats_their_bt_blocks(capsys, tree):
    page = "# Notes\n\n```bt\n" + UGLY + "```\n\n```python\nx  =  1\n```\n"
    (tree / "notes.md").write_text(page)
    code, _, err = run(capsys, "fmt", "--check", tree)
    assert code == 1 and f"would reformat {tree / 'notes.md'}" in err
    assert run(capsys, "fmt", "-i", tree)[0] == 0
    assert (tree / "notes.md").read_text() == page.replace(UGLY, CLEAN)  # python untouched


def test_fmt_in_place_folder(capsys, tree):
    code, out, _ = run(capsys, "fmt", "-i", tree)
    assert code == 0 and out == ""
    assert (tree / "a.bt").read_text() == CLEAN
    assert (tree / ".hidden" / "d.bt").read_text() == BAD  # hidden folders are skipped


@pytest.mark.parametrize("extra", [["b.bt"], ["."]])
def test_fmt_several_inputs_to_stdout_refused(capsys, tree, monkeypatch, extra):
    monkeypatch.chdir(tree)
    argv = ["fmt", *(["a.bt", *extra] if extra != ["."] else extra)]
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert "several inputs" in err and "-i" in err and "Traceback" not in err


def test_fmt_one_file_still_prints(capsys, tree):
    assert run(capsys, "fmt", tree / "a.bt")[:2] == (0, CLEAN)


def test_fmt_in_place_and_check_refused(capsys, tree):
    code, _, err = run(capsys, "fmt", "-i", "--check", tree / "a.bt")
    assert code == 2 and "cannot be used together" in err
    assert (tree / "a.bt").read_text() == UGLY


@pytest.mark.parametrize("flags", [[], ["-i"]])
def test_fmt_stdin_to_stdout(capsys, monkeypatch, flags):
    monkeypatch.setattr("sys.stdin", io.StringIO(UGLY))
    assert run(capsys, "fmt", *flags, "-")[:2] == (0, CLEAN)


def test_fmt_check_stdin(capsys, monkeypatch):
    monkeypatch.setattr("sys.stdin", io.StringIO(UGLY))
    code, out, err = run(capsys, "fmt", "--check", "-")
    assert code == 1 and out == "" and "would reformat <stdin>" in err


def test_empty_folder_warns_and_exits_0(capsys, tmp_path):
    code, _, err = run(capsys, "check", tmp_path)
    assert code == 0
    assert f"no .bt files in {tmp_path}" in err and "0 files checked" in err


def test_every_example_and_every_bt_block_of_the_docs_is_formatted(capsys):
    # issue 24: `btc fmt --check examples docs README.md` is clean
    root = Path(__file__).resolve().parents[2]
    code, out, err = run(
        capsys, "fmt", "--check", root / "examples", root / "docs", root / "README.md"
    )
    assert (code, out) == (0, ""), err
    assert err.startswith("0 files would be reformatted")


def test_fmt_markdown_block_keeps_its_fence_indentation(capsys, tmp_path):
    page = tmp_path / "list.md"
    page.write_text("1. Step:\n\n   ```bt\n   tree main:   right\n\n   tree b: x\n   ```\n")
    assert run(capsys, "fmt", "-i", page)[0] == 0
    assert page.read_text() == "1. Step:\n\n   ```bt\n   tree main: right\n\n   tree b: x\n   ```\n"


def test_fmt_markdown_syntax_error_is_reported_at_its_line_in_the_page(capsys, tmp_path):
    page = tmp_path / "bad.md"
    page.write_text("text\n\n```bt\ntree main: sequence(a,\n```\n")
    code, _, err = run(capsys, "fmt", "--check", page)
    assert code == 2 and f"{page}:4:" in err and "Traceback" not in err


def test_fmt_markdown_leaves_other_blocks_and_text_alone(capsys, tmp_path):
    page = tmp_path / "other.md"
    text = (
        "tree main:   right\n\n```text\ntree main:   right\n```\n\n~~~bt\ntree main: right\n~~~\n"
    )
    page.write_text(text)
    assert run(capsys, "fmt", "--check", page)[0] == 0


def test_fmt_markdown_page_with_crlf_line_ends_keeps_them(capsys, tmp_path):
    page = tmp_path / "crlf.md"
    page.write_bytes(b"text\r\n\r\n```bt\r\ntree main:   right\r\n```\r\n")
    assert run(capsys, "fmt", "-i", page)[0] == 0
    assert page.read_bytes() == b"text\r\n\r\n```bt\r\ntree main: right\r\n```\r\n"
