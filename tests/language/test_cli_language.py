"""`btc check`, `btc fmt` and the CLI's exit codes and error format."""

from __future__ import annotations

import subprocess
import sys

import pytest

from btc.cli import main

GOOD = "import platformer\n\ntree main: fallback(sequence(enemy(1, 0), shoot), right)\n"


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def good(tmp_path):
    path = tmp_path / "good.bt"
    path.write_text(GOOD)
    return path


def test_check_clean_file_exits_0(capsys, good):
    assert run(capsys, "check", str(good))[0] == 0


def test_check_problem_exits_1_with_location_and_caret(capsys, tmp_path):
    path = tmp_path / "bad.bt"
    path.write_text("import platformer\ntree main: sequence(enemy(1, 0), jupm)\n")
    code, _, err = run(capsys, "check", str(path))
    assert code == 1
    first, line, caret = err.splitlines()[:3]
    assert first == f"{path}:2:34: error: unknown action or condition 'jupm' (did you mean 'jump'?)"
    assert caret.index("^") == line.index("jupm")


def test_check_syntax_error_exits_1(capsys, tmp_path):
    # docs/cli.md (issue 24): a syntax error is a problem check found, as a name error is.
    path = tmp_path / "bad.bt"
    path.write_text("tree main: sequence(a, b\n")
    code, _, err = run(capsys, "check", str(path))
    assert code == 1 and f"{path}:" in err and "error:" in err


def test_check_missing_file_exits_2(capsys, tmp_path):
    code, _, err = run(capsys, "check", str(tmp_path / "nope.bt"))
    assert code == 2 and "no such file" in err


def test_check_warnings_exit_0_unless_strict(capsys, tmp_path):
    path = tmp_path / "w.bt"
    path.write_text("import platformer\ntree main: right\ntree spare: left\n")
    code, _, err = run(capsys, "check", str(path))
    assert code == 0 and "warning: tree 'spare' is never used" in err
    assert run(capsys, "check", "--strict", str(path))[0] == 1


def test_fmt_prints_canonical_text(capsys, tmp_path):
    path = tmp_path / "x.bt"
    path.write_text("import platformer\ntree main:   selector( right )\n")
    code, out, _ = run(capsys, "fmt", str(path))
    assert code == 0 and out == "import platformer\n\ntree main: fallback(right)\n"


def test_fmt_check_exits_1_when_a_file_would_change_and_changes_nothing(capsys, tmp_path):
    path = tmp_path / "x.bt"
    original = "import platformer\ntree main:   right\n"
    path.write_text(original)
    code, _, err = run(capsys, "fmt", "--check", str(path))
    assert code == 1 and "would reformat" in err
    assert path.read_text() == original


def test_fmt_check_exits_0_on_formatted_files(capsys, good):
    assert run(capsys, "fmt", "--check", str(good))[0] == 0


def test_fmt_in_place_rewrites_and_is_then_stable(capsys, tmp_path):
    path = tmp_path / "x.bt"
    path.write_text("import platformer\ntree main:   right  # go\n")
    assert run(capsys, "fmt", "-i", str(path))[0] == 0
    assert path.read_text() == "import platformer\n\ntree main: right  # go\n"
    assert run(capsys, "fmt", "--check", str(path))[0] == 0


def test_fmt_in_place_leaves_a_broken_file_untouched(capsys, tmp_path):
    path = tmp_path / "x.bt"
    path.write_text("tree main: (\n")
    code, _, err = run(capsys, "fmt", "-i", str(path))
    assert code == 2 and "error:" in err
    assert path.read_text() == "tree main: (\n"


def test_bad_flag_exits_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["check", "--no-such-flag", "x.bt"])
    assert info.value.code == 2


def test_no_verb_prints_help_and_exits_2(capsys):
    code, _, err = run(capsys)
    assert code == 2 and "usage" in err


def test_version(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out.startswith("btc ")


def test_python_dash_m_runs_the_cli_without_traceback(tmp_path):
    path = tmp_path / "bad.bt"
    path.write_bytes(b"\x00\xff\xfe garbage")
    proc = subprocess.run(
        [sys.executable, "-m", "btc", "check", str(path)],
        capture_output=True,
        text=True,
        cwd=tmp_path,  # not the checkout, whose btc/ would shadow the installed package
    )
    assert proc.returncode in (1, 2)
    assert "Traceback" not in proc.stderr and "error:" in proc.stderr
