"""Issue 24, item 5: long runs say how long — the progress line's budget fraction, rate and
time left, a compact ``# levels:`` header, a plot whose texts do not overlap."""

from __future__ import annotations

import io
import itertools

from btc.stdlib.learner.fitness import Budget
from btc.stdlib.learner.plot import HEIGHT, WIDTH, labels, text_font
from btc.stdlib.learner.session import Progress
from btc.stdlib.platformer.levels import compact_levels, expand_levels
from PIL import Image, ImageDraw

from btc.cli import main

GEN = """\
name: tiny
generate: {seed: 1, length: 50, difficulty: 1, enemies: none, gaps: false}
mario: {mode: fire}
time_limit: 300
"""


def event(episodes: int, elapsed: float, phase: str = "rule 1 greedy") -> dict:
    return {
        "phase": phase,
        "rule": 1,
        "generation": 2,
        "best": 0.5,
        "episodes": episodes,
        "cache_hits": 0,
        "elapsed": elapsed,
    }


def lines_of(budget: Budget, *events: dict) -> list[str]:
    stream = io.StringIO()  # not a terminal: one plain line per event 2 s apart
    progress = Progress(stream, None, budget)
    for e in events:
        progress(e)
    return stream.getvalue().splitlines()


def test_progress_shows_the_episode_budget_fraction_rate_and_time_left():
    last = lines_of(Budget(episodes=1000), event(0, 0.0), event(500, 10.0))[-1]
    assert "episodes 500/1000 (50%)" in last
    assert "50 ep/s" in last
    assert last.endswith("~10s left")


def test_progress_time_left_of_a_time_budget_is_the_clock():
    last = lines_of(Budget(seconds=600), event(0, 0.0), event(10, 150.0))[-1]
    assert "(25%)" in last and last.endswith("~7m 30s left")


def test_progress_time_left_is_the_budget_that_ends_first():
    last = lines_of(Budget(episodes=1000, seconds=20), event(0, 0.0), event(100, 10.0))[-1]
    assert "episodes 100/1000 (50%)" in last  # the time budget is further along
    assert last.endswith("~10s left")


def test_progress_rate_is_of_this_run_not_of_the_run_resumed():
    # A resumed run starts at 900 episodes and 100 s: its rate is from there.
    last = lines_of(Budget(episodes=2000), event(900, 100.0), event(1000, 110.0))[-1]
    assert "10 ep/s" in last and last.endswith("~1m 40s left")


def test_progress_of_an_endless_time_budget_has_no_time_left():
    last = lines_of(Budget(seconds=float("inf")), event(0, 0.0), event(10, 10.0))[-1]
    assert "1.0 ep/s" in last and "left" not in last  # --budget 1e400s: no crash either


def test_progress_prints_nothing_when_quiet():
    progress = Progress(None, None, Budget(episodes=10))
    progress(event(1, 0.0))  # no stream, no error


def test_compact_levels_joins_consecutive_seeds_of_one_file():
    specs = ["g.yaml@1", "g.yaml@2", "g.yaml@3", "m.txt", "g.yaml@7", "h.yaml@4", "h.yaml@5"]
    assert compact_levels(specs) == ["g.yaml@1-3", "m.txt", "g.yaml@7", "h.yaml@4-5"]


def test_compact_levels_is_the_inverse_of_expand_levels(tmp_path):
    specs = [f"{tmp_path}/g.yaml@{n}" for n in (*range(1, 21), 30, 31)]
    assert expand_levels(compact_levels(specs)) == specs


def test_the_learned_files_levels_header_is_compact(tmp_path, capsys):
    gen = tmp_path / "gen.yaml"
    gen.write_text(GEN)
    out = tmp_path / "o.bt"
    code = main(["learn", f"{gen}@1-3", "-o", str(out), "--budget", "40", "--workers", "1", "-q"])
    assert code in (0, 1)
    assert f"# levels: {gen}@1-3\n" in out.read_text()


def test_the_plots_title_and_axis_labels_do_not_overlap():
    draw = ImageDraw.Draw(Image.new("RGB", (WIDTH, HEIGHT)))
    font = text_font()
    title = "learning curve: a-rather-long-log-file-name-of-a-run.jsonl"
    boxes = [draw.textbbox(xy, text, font=font) for xy, text in labels(draw, font, title)]
    for a, b in itertools.combinations(boxes, 2):
        disjoint = a[2] <= b[0] or b[2] <= a[0] or a[3] <= b[1] or b[3] <= a[1]
        assert disjoint, (a, b)


def test_the_plots_text_has_spaces_that_show():
    draw = ImageDraw.Draw(Image.new("RGB", (10, 10)))
    assert draw.textlength(" ", font=text_font()) >= 3  # "best fitness so far", not "fitnesssofar"
