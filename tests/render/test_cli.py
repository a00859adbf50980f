"""btc render / convert / stats on the command line: outputs, options and exit codes."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import btc
from btc.cli import main

SOURCE = "tree main: fallback(sequence(ready, go), helper)\ntree helper: wait\n"


@pytest.fixture
def bt_file(tmp_path: Path) -> Path:
    path = tmp_path / "t.bt"
    path.write_text(SOURCE, encoding="utf-8")
    return path


def test_render_writes_dot(bt_file, tmp_path):
    assert main(["render", str(bt_file), "-o", str(tmp_path / "t.dot")]) == 0
    assert "cluster_helper" in (tmp_path / "t.dot").read_text(encoding="utf-8")


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz is not installed")
def test_render_writes_svg(bt_file, tmp_path):
    assert main(["render", str(bt_file), "-o", str(tmp_path / "t.svg")]) == 0
    assert "<svg" in (tmp_path / "t.svg").read_text(encoding="utf-8")


def test_render_tree_and_expand_options(bt_file, tmp_path):
    out = tmp_path / "t.dot"
    assert main(["render", str(bt_file), "-o", str(out), "--tree", "helper"]) == 0
    assert "cluster_main" not in out.read_text(encoding="utf-8")
    assert main(["render", str(bt_file), "-o", str(out), "--expand"]) == 0
    assert '"main:1>helper:"' in out.read_text(encoding="utf-8")


def test_render_highlight_uses_the_chosen_tick(bt_file, tmp_path):
    run = tmp_path / "run.json"
    trace = [{"tick": 0, "nodes": {"main:": "running"}}, {"tick": 1, "nodes": {"main:": "failure"}}]
    run.write_text(json.dumps({"status": "dead", "trace": trace}), encoding="utf-8")
    out = tmp_path / "t.dot"
    assert (
        main(["render", str(bt_file), "-o", str(out), "--highlight", str(run), "--tick", "0"]) == 0
    )
    assert "#fdc35e" in out.read_text(encoding="utf-8")


def test_tick_without_highlight_is_a_usage_error(bt_file, tmp_path, capsys):
    assert main(["render", str(bt_file), "-o", str(tmp_path / "t.dot"), "--tick", "3"]) == 2
    assert "--tick needs --highlight" in capsys.readouterr().err


def test_render_of_a_missing_file_exits_2_with_its_name(tmp_path, capsys):
    assert main(["render", str(tmp_path / "nope.bt"), "-o", str(tmp_path / "t.dot")]) == 2
    assert "nope.bt: error: no such file" in capsys.readouterr().err


def test_convert_bt_to_xml_to_json_to_bt(bt_file, tmp_path):
    xml, js, bt = tmp_path / "t.xml", tmp_path / "t.json", tmp_path / "back.bt"
    assert main(["convert", str(bt_file), "-o", str(xml)]) == 0
    assert main(["convert", str(xml), "-o", str(js)]) == 0
    assert main(["convert", str(js), "-o", str(bt)]) == 0
    assert btc.parse_file(bt) == btc.parse(SOURCE)
    # the canonical text of the tree: a converted file has no layout of its own to keep
    assert bt.read_text(encoding="utf-8") == SOURCE.replace("\ntree", "\n\ntree")


def test_convert_refuses_unknown_extensions(bt_file, tmp_path, capsys):
    assert main(["convert", str(bt_file), "-o", str(tmp_path / "t.yaml")]) == 2
    assert "cannot tell the output format from .yaml" in capsys.readouterr().err


def test_convert_of_malformed_xml_points_at_the_line(tmp_path, capsys):
    bad = tmp_path / "bad.xml"
    bad.write_text(
        '<root BTCPP_format="4">\n<BehaviorTree ID="T">\n<A>\n</root>\n', encoding="utf-8"
    )
    assert main(["convert", str(bad), "-o", str(tmp_path / "t.bt")]) == 2
    err = capsys.readouterr().err
    assert "bad.xml:4:3: error: malformed XML" in err and "Traceback" not in err
    assert not (tmp_path / "t.bt").exists()


def test_render_accepts_xml_input(tmp_path):
    xml = Path(__file__).parent / "xml" / "nav_replanning.xml"
    out = tmp_path / "nav.dot"
    assert main(["render", str(xml), "-o", str(out)]) == 0
    assert "RecoveryNode(4)" in out.read_text(encoding="utf-8")
