"""Golden DOT text for the examples and fixtures; SVG, PNG and PDF through graphviz."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest

import btc
from btc.errors import BTError
from btc.render import INSTALL_HINT, render, to_dot, to_svg

HERE = Path(__file__).parent
ROOT = HERE.parent.parent
GOLDEN = HERE / "golden"
SOURCES = sorted(
    [*ROOT.glob("examples/*.bt"), *ROOT.glob("examples/features/*.bt"), *HERE.glob("fixtures/*.bt")]
)
needs_dot = pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz is not installed")


def golden_name(source: Path) -> str:
    return "__".join(source.relative_to(ROOT).with_suffix(".dot").parts)


@pytest.mark.parametrize("source", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_dot_text_matches_the_golden_file(source):
    dot = to_dot(btc.parse_file(source))
    golden = GOLDEN / golden_name(source)
    if os.environ.get("BTC_UPDATE_GOLDEN"):
        golden.write_text(dot, encoding="utf-8")
    if not golden.exists():
        pytest.skip(f"no golden file yet; run with BTC_UPDATE_GOLDEN=1 to write {golden.name}")
    assert dot == golden.read_text(encoding="utf-8")


def test_own_fixtures_have_golden_files():
    for source in HERE.glob("fixtures/*.bt"):
        assert (GOLDEN / golden_name(source)).exists(), source


@needs_dot
def test_svg_has_one_group_per_node():
    module = btc.parse_file(HERE / "fixtures" / "features.bt")
    svg = to_svg(module)
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    assert svg.count('class="node"') == to_dot(module).count("label=") - 2  # minus 2 clusters


@needs_dot
def test_svg_escapes_markup_in_labels():
    svg = to_svg(btc.parse('tree main: say("<b>&")'))
    assert "&lt;b&gt;&amp;" in svg


@needs_dot
@pytest.mark.parametrize(
    ("ext", "magic"), [("png", b"\x89PNG"), ("pdf", b"%PDF"), ("svg", b"<?xml")]
)
def test_render_writes_the_format_its_extension_names(tmp_path, ext, magic):
    out = tmp_path / f"tree.{ext}"
    render(btc.parse_file(HERE / "fixtures" / "features.bt"), out)
    assert out.read_bytes().startswith(magic)


@needs_dot
def test_ast_nodes_show_as_svg_in_jupyter():
    node = btc.parse("tree main: sequence(a, b)").trees[0].body
    assert "<svg" in node._repr_svg_()


@needs_dot
def test_an_interpreter_shows_its_program_with_the_leaves_it_resolved():
    # btc.display: the interpreter (layer 4) draws through the renderer btc/__init__ registered
    vocab = btc.Vocabulary("pics")
    vocab.condition(lambda ctx: True, name="ready")
    vocab.action(lambda ctx: btc.SUCCESS, name="go")
    interpreter = btc.Interpreter("tree main: sequence(ready, go)", [vocab])
    svg = interpreter._repr_svg_()
    assert "<svg" in svg and svg.count("<ellipse") == 1  # ready drawn as a condition


def test_without_a_registered_renderer_there_is_no_picture(monkeypatch):
    from btc import display

    monkeypatch.setattr(display, "_renderer", None)
    assert btc.parse("tree main: a").trees[0].body._repr_svg_() is None
    monkeypatch.setattr(display, "_renderer", lambda obj, **options: 1 / 0)
    assert display.svg(btc.parse("tree main: a")) is None  # a failing renderer: Jupyter's repr


def test_dot_output_works_without_graphviz(tmp_path, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    out = tmp_path / "tree.dot"
    render(btc.parse("tree main: a"), out)
    assert out.read_text(encoding="utf-8").startswith("digraph btc {")


def test_other_formats_without_graphviz_say_how_to_install_it(tmp_path, monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    with pytest.raises(BTError, match="apt-get install graphviz.*brew install graphviz"):
        render(btc.parse("tree main: a"), tmp_path / "tree.svg")
    assert not (tmp_path / "tree.svg").exists()
    assert "apt-get install graphviz" in INSTALL_HINT


def test_an_unknown_picture_extension_is_an_error(tmp_path):
    with pytest.raises(BTError, match="unknown picture format .gif"):
        render(btc.parse("tree main: a"), tmp_path / "tree.gif")


def test_large_pictures_are_laid_out_by_btc_in_rows_and_columns():
    # Past LARGE_DRAWING nodes the layout is btc's (dot takes minutes at 100,000 nodes): every
    # node gets a pinned position, a row per depth, leaves left to right without overlapping,
    # each parent centred over its children, and captions above the trees.
    from btc import render as r

    module = btc.parse(
        "import platformer\ntree main: fallback(sequence(enemy(1, 0), shoot), helper, right)\n"
        "tree helper: sequence*(not obstacle(1, 0), jump)\n"
    )
    lines, writer = r._drawing(module)
    positions = {}
    for line in r._layout(writer.placed):
        nid, _, rest = line.strip().partition(" [pos=")
        x, y = rest.strip('"!];').split(",")
        positions[nid.strip('"')] = (float(x), float(y))
    assert set(positions) == {nid for nid, *_ in writer.placed}
    rows = {}
    for nid, parent, *_ in writer.placed:
        rows.setdefault(positions[nid][1], []).append(positions[nid][0])
        if parent is not None:
            assert positions[parent][1] > positions[nid][1]  # parents above children
    for xs in rows.values():
        assert xs == sorted(xs) and len(set(xs)) == len(xs)  # no two nodes at one place
    assert positions["main:caption"][1] > positions["main:root"][1]
    assert positions["main:root"][0] == positions["main:"][0]
    kids = [nid for nid, parent, *_ in writer.placed if parent == "main:0"]
    assert positions["main:0"][0] == (positions[kids[0]][0] + positions[kids[-1]][0]) / 2


@needs_dot
def test_a_large_picture_is_drawn_with_every_node(monkeypatch):
    from btc import render as r

    monkeypatch.setattr(r, "LARGE_DRAWING", 3)
    svg = to_svg(btc.parse("import platformer\ntree main: sequence(enemy(1, 0), shoot, right)\n"))
    for label in ("tree main", "enemy(1, 0)", "shoot", "right", "→", "∅"):
        assert f">{label}</text>" in svg
    assert svg.count('<g id="edge') == 4
