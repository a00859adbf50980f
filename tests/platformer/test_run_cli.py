"""``btc run TREE LEVEL``: summary, --json, --trace, --gif, --ascii, overrides and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from PIL import Image

from btc.cli import main

ROOT = Path(__file__).resolve().parents[2]
MARIO = str(ROOT / "examples" / "mario.bt")
TESTBED1 = str(ROOT / "examples" / "testbed1.yaml")
FLAT_MAP = "-" * 30 + "\n" + "--M" + "-" * 24 + "F--\n" + "X" * 30 + "\n"


def run(capsys, *argv: str) -> tuple[int, str, str]:
    try:
        code = main(["run", *argv])
    except SystemExit as e:  # argparse usage errors
        code = e.code
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


@pytest.fixture
def flat(tmp_path: Path) -> str:
    path = tmp_path / "flat.txt"
    path.write_text(FLAT_MAP, encoding="utf-8")
    return str(path)


def test_run_prints_a_summary_and_exits_0(capsys):
    code, out, _ = run(capsys, MARIO, TESTBED1)
    assert code == 0
    assert out.startswith("testbed-1: finished after") and "fitness 1.0000" in out


def test_run_json_prints_one_object_with_the_documented_keys(capsys):
    code, out, _ = run(capsys, MARIO, TESTBED1, "--json")
    assert code == 0
    data = json.loads(out)
    for key in ("status", "fitness", "distance", "ticks", "kills", "hurts", "mode", "time_left"):
        assert key in data
    assert data["status"] == "win" and data["fitness"] == 1.0 and data["mode"] == "fire"


def test_a_lost_episode_still_exits_0(capsys, tmp_path):
    tree = tmp_path / "still.bt"
    tree.write_text("import platformer\ntree main: crouch\n", encoding="utf-8")
    code, out, _ = run(capsys, str(tree), TESTBED1, "--json", "--max-ticks", "40")
    assert code == 0 and json.loads(out)["status"] == "timeout"


def test_run_trace_adds_per_tick_records_with_node_statuses(capsys, flat):
    code, out, _ = run(capsys, MARIO, flat, "--trace", "--max-ticks", "20")
    assert code == 0
    data = json.loads(out)
    trace = data["trace"]
    assert len(trace) == data["ticks"] == 20
    first = trace[0]
    assert set(first) == {"tick", "x", "y", "keys", "nodes"}
    assert first["tick"] == 1 and first["keys"] == "R"
    assert first["nodes"]["main:"] == "success"
    assert first["nodes"]["main:2"] == "success"  # the `right` fallback child
    assert set(first["nodes"].values()) <= {"success", "failure", "running"}


def test_run_gif_writes_a_valid_animation(capsys, tmp_path, flat):
    out_gif = tmp_path / "run.gif"
    code, out, _ = run(capsys, MARIO, flat, "--gif", str(out_gif), "--frame-step", "3")
    assert code == 0 and "wrote" in out
    with Image.open(out_gif) as image:
        assert image.format == "GIF"
        assert image.n_frames > 3
        assert image.size == (320, 16 * 3 + 14)


def test_run_gif_into_a_missing_folder_is_bad_input(capsys, tmp_path, flat):
    code, _, err = run(capsys, MARIO, flat, "--gif", str(tmp_path / "no" / "x.gif"))
    assert code == 2 and "folder" in err


def test_run_ascii_prints_frames(capsys, flat):
    code, out, _ = run(capsys, MARIO, flat, "--ascii", "--max-ticks", "6", "--frame-step", "2")
    assert code == 0
    frames = [block for block in out.split("\n\n") if block.startswith("t=")]
    assert len(frames) == 3
    assert "M" in frames[0] and "X" * 20 in frames[0]


def test_run_ascii_with_json_keeps_stdout_one_object(capsys, flat):
    code, out, err = run(capsys, MARIO, flat, "--json", "--ascii", "--max-ticks", "4")
    assert code == 0 and json.loads(out)["ticks"] == 4 and err.startswith("t=")


def test_a_bare_txt_map_plays_with_the_defaults(capsys, flat):
    code, out, _ = run(capsys, MARIO, flat, "--json")
    data = json.loads(out)
    assert code == 0 and data["status"] == "win" and data["mode"] == "fire"
    assert data["time_left"] == 3000 - data["ticks"]


def test_mode_and_time_limit_override_the_level(capsys, flat):
    code, out, _ = run(capsys, MARIO, flat, "--json", "--mode", "small", "--time-limit", "30")
    data = json.loads(out)
    assert code == 0 and data["mode"] == "small" and data["status"] == "timeout"
    assert data["ticks"] == 30


@pytest.mark.parametrize(
    "flags",
    [["--max-ticks", "0"], ["--max-ticks", "many"], ["--mode", "huge"], ["--frame-step", "-1"],
     ["--bogus"]],
)  # fmt: skip
def test_bad_flags_exit_2_without_a_traceback(capsys, flat, flags):
    code, _, err = run(capsys, MARIO, flat, *flags)
    assert code == 2 and "usage:" in err


def test_a_missing_tree_file_exits_2(capsys, flat):
    code, _, err = run(capsys, "nowhere.bt", flat)
    assert code == 2 and "nowhere.bt" in err and "no such file" in err


def test_a_bad_level_exits_2_naming_file_line_and_column(capsys, tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("-----\n-M-Z-\nXXXXX\n", encoding="utf-8")
    code, _, err = run(capsys, MARIO, str(bad))
    assert code == 2 and f"{bad}:2:4: error:" in err


def test_a_tree_with_an_unknown_leaf_exits_2(capsys, tmp_path, flat):
    tree = tmp_path / "typo.bt"
    tree.write_text("import platformer\ntree main: jupm\n", encoding="utf-8")
    code, _, err = run(capsys, str(tree), flat)
    assert code == 2 and "typo.bt:2" in err
