"""Issue 14: `btc render`, `convert` and `stats` take several files and folders, as check and fmt
do: outputs named per input in `-o DIR/`, `-` for standard input and output, a summary line,
and the exit codes of docs/cli.md."""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import pytest

import btc
from btc.cli import main

A = "tree main: fallback(sequence(ready, go), helper)\ntree helper: wait\n"
B = "tree main: sequence(look, walk)\n"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def src(tmp_path: Path) -> Path:
    folder = tmp_path / "src"
    (folder / "sub").mkdir(parents=True)
    (folder / "a.bt").write_text(A)
    (folder / "sub" / "b.bt").write_text(B)
    (folder / "notes.txt").write_text("not a tree")
    return folder


def test_render_two_files_into_a_folder(capsys, src, tmp_path):
    out = tmp_path / "out"
    code, stdout, err = run(
        capsys, "render", src / "a.bt", src / "sub" / "b.bt", "-o", f"{out}/", "--format", "dot"
    )
    assert code == 0 and stdout == ""
    assert sorted(p.name for p in out.iterdir()) == ["a.dot", "b.dot"]
    assert "cluster_helper" in (out / "a.dot").read_text()
    assert err.splitlines() == [f"2 pictures written to {out}/"]


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz is not installed")
def test_render_folder_defaults_to_svg_and_mirrors_subfolders(capsys, src, tmp_path):
    out = tmp_path / "pics"
    code, _, _ = run(capsys, "render", src, "-o", f"{out}/")
    assert code == 0
    assert (out / "a.svg").read_text().lstrip().startswith("<?xml")
    assert (out / "sub" / "b.svg").exists() and not (out / "notes.svg").exists()


def test_render_several_inputs_to_one_file_is_a_usage_error(capsys, src, tmp_path):
    target = tmp_path / "t.dot"
    code, _, err = run(capsys, "render", src / "a.bt", src / "sub" / "b.bt", "-o", target)
    assert code == 2 and not target.exists()
    assert err.startswith("btc render: error: several inputs cannot all be written to one file")
    # A folder is "several inputs" whatever it holds: the form of the output never depends on it.
    code, _, err = run(capsys, "render", src / "sub", "-o", target)
    assert code == 2 and not target.exists()
    code, _, err = run(capsys, "render", src / "a.bt", src / "sub" / "b.bt", "-o", "-")
    assert code == 2 and "standard output" in err


def test_render_same_output_name_twice_is_refused_before_any_work(capsys, src, tmp_path):
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "a.bt").write_text(B)
    out = tmp_path / "out"
    code, _, err = run(
        capsys, "render", src / "a.bt", tmp_path / "other" / "a.bt", "-o", f"{out}/", "--format",
        "dot",
    )  # fmt: skip
    assert code == 2 and "would both be written to" in err
    assert not out.exists() or not any(out.iterdir())


def test_render_one_bad_file_among_good_ones(capsys, src, tmp_path):
    (src / "broken.bt").write_text("tree main: sequence(a,\n")
    out = tmp_path / "out"
    code, _, err = run(capsys, "render", src, "-o", f"{out}/", "--format", "dot")
    assert code == 2
    assert f"{src / 'broken.bt'}:" in err and ": error:" in err
    assert err.splitlines()[-1] == f"2 pictures written to {out}/, 1 could not be drawn"
    assert (out / "a.dot").exists() and (out / "sub" / "b.dot").exists()


def test_render_stdin_to_stdout(capsys, monkeypatch):
    monkeypatch.setattr("sys.stdin", io.StringIO(A))
    code, out, err = run(capsys, "render", "-", "-o", "-", "--format", "dot")
    assert code == 0 and err == ""
    assert out.startswith("digraph btc {") and "cluster_helper" in out


def test_render_format_and_extension_must_agree(capsys, src, tmp_path):
    code, _, err = run(capsys, "render", src / "a.bt", "-o", tmp_path / "a.png", "--format", "dot")
    assert code == 2 and "disagree" in err and not (tmp_path / "a.png").exists()


def test_render_one_file_into_a_folder(capsys, src, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    code, _, err = run(capsys, "render", src / "a.bt", "-o", out, "--format", "dot")
    assert code == 0 and err == ""  # one input: quiet, as before
    assert (out / "a.dot").exists()


def test_output_folder_needs_an_existing_parent(capsys, src, tmp_path):
    target = tmp_path / "no" / "such" / "folder"
    code, _, err = run(capsys, "render", src / "a.bt", "-o", f"{target}/", "--format", "dot")
    assert code == 2 and "parent does not exist" in err and not target.exists()


def test_convert_a_folder(capsys, src, tmp_path):
    out = tmp_path / "json"
    code, _, err = run(capsys, "convert", src, "-o", f"{out}/", "--to", "json")
    assert code == 0
    assert btc.convert.load(out / "a.json") == btc.parse(A)
    assert btc.convert.load(out / "sub" / "b.json") == btc.parse(B)
    assert err.splitlines() == [f"2 files converted to {out}/"]


def test_convert_to_a_folder_needs_to(capsys, src, tmp_path):
    code, _, err = run(capsys, "convert", src, "-o", f"{tmp_path / 'x'}/")
    assert code == 2 and err.startswith("btc convert: error: writing to the folder")
    assert "--to" in err


def test_convert_to_and_extension_must_agree(capsys, src, tmp_path):
    code, _, err = run(capsys, "convert", src / "a.bt", "-o", tmp_path / "a.xml", "--to", "json")
    assert code == 2 and "disagree" in err


def test_convert_as_a_filter(capsys, monkeypatch, src, tmp_path):
    xml = tmp_path / "a.xml"
    assert main(["convert", str(src / "a.bt"), "-o", str(xml)]) == 0
    monkeypatch.setattr("sys.stdin", io.StringIO(xml.read_text()))
    code, out, _ = run(capsys, "convert", "-", "--from", "xml", "-o", "-", "--to", "bt")
    assert code == 0 and out == A.replace("\ntree", "\n\ntree")  # canonical: no layout to keep


def test_convert_warnings_name_the_file(capsys, tmp_path):
    path = tmp_path / "r.bt"
    path.write_text("tree main: repeat(3) go\n")
    code, _, err = run(capsys, "convert", path, "-o", tmp_path / "r.xml")
    assert code == 0
    assert err.startswith(f"{path}: warning: repeat has no BehaviorTree.CPP equivalent")


def test_stats_one_file_is_one_object(capsys, src):
    code, out, err = run(capsys, "stats", src / "a.bt", "--json")
    assert code == 0 and ": error:" not in err  # warnings name the leaves of unknown kind
    assert json.loads(out)["file"] == str(src / "a.bt")


def test_stats_several_is_a_list_and_a_summary(capsys, src):
    code, out, err = run(capsys, "stats", src, "--json")
    assert code == 0
    assert [r["file"] for r in json.loads(out)] == [str(src / "a.bt"), str(src / "sub" / "b.bt")]
    assert err.splitlines()[-1] == "2 files reported"
    code, out, _ = run(capsys, "stats", src / "a.bt", src / "sub" / "b.bt")
    reports = out.split("\n\n")
    assert code == 0 and len(reports) == 2
    assert reports[0].startswith(f"{src / 'a.bt'}: 2 trees")
    assert reports[1].startswith(f"{src / 'sub' / 'b.bt'}: 1 tree")


def test_stats_goes_on_after_an_unreadable_file(capsys, src, tmp_path):
    code, out, err = run(capsys, "stats", src / "a.bt", tmp_path / "nope.bt", "--json")
    assert code == 2
    assert [r["file"] for r in json.loads(out)] == [str(src / "a.bt")]
    assert f"{tmp_path / 'nope.bt'}: error: no such file" in err
    assert err.splitlines()[-1] == "1 file reported, 1 could not be read"


def test_stats_of_stdin(capsys, monkeypatch):
    monkeypatch.setattr("sys.stdin", io.StringIO(B))
    code, out, _ = run(capsys, "stats", "-")
    assert code == 0 and out.startswith("<stdin>: 1 tree, 3 nodes")


def test_convert_from_needs_stdin(capsys, src, tmp_path):
    code, _, err = run(capsys, "convert", src / "a.bt", "--from", "xml", "-o", tmp_path / "a.json")
    assert code == 2 and "needs '-' among the inputs" in err
    assert not (tmp_path / "a.json").exists()
