"""The engine reproduces every reference trace of the real Mario AI Framework.

The traces live in ``../shared/platformer/traces`` relative to the repository root (or the folder
named by ``BTC_TRACES``).  Tolerances are the traces README's for a float64 port: positions
within 0.01 px, velocities within 0.001 px/tick, completion within 1e-5, everything else exact.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from btc.stdlib.platformer.script import parse_script, play_script

POSITION_TOLERANCE = 0.01
VELOCITY_TOLERANCE = 0.001
COMPLETION_TOLERANCE = 1e-5
_FLOAT_FIELDS = {"x": POSITION_TOLERANCE, "y": POSITION_TOLERANCE}
_FLOAT_FIELDS |= {"xa": VELOCITY_TOLERANCE, "ya": VELOCITY_TOLERANCE}


def _traces_dir() -> Path | None:
    env = os.environ.get("BTC_TRACES")
    candidates = [Path(env)] if env else []
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "pyproject.toml").exists():
            candidates.append(parent.parent / "shared" / "platformer" / "traces")
            break
    candidates.append(Path("/work/shared/platformer/traces"))
    for c in candidates:
        if c.is_dir() and any(c.glob("*.jsonl")):
            return c
    return None


TRACES = _traces_dir()
TRACE_FILES = sorted(TRACES.glob("*.jsonl")) if TRACES else []
pytestmark = pytest.mark.skipif(
    TRACES is None, reason="reference traces not found (../shared/platformer/traces)"
)


def _load(path: Path) -> tuple[dict, list[dict]]:
    lines = path.read_text().splitlines()
    return json.loads(lines[0]), [json.loads(line) for line in lines[1:]]


def _replay(path: Path) -> tuple[dict, list[dict], list[dict]]:
    header, reference = _load(path)
    level = path.parent / header["level"]
    if header.get("level_origin") != "traces-folder" or not level.exists():
        pytest.skip(f"level {header['level']} is not beside the trace")
    states = play_script(level, header["mode"], header["script"], header["timer_s"] * 1000)
    return header, reference, states


def _compare_sprites(kind: str, tick: int, ref: list[dict], got: list[dict]) -> None:
    assert [s["type"] for s in got] == [s["type"] for s in ref], f"tick {tick} {kind}"
    for a, b in zip(ref, got, strict=True):
        assert set(b) == set(a), f"tick {tick} {kind} keys"
        for field, value in a.items():
            if field in _FLOAT_FIELDS:
                assert abs(b[field] - value) <= _FLOAT_FIELDS[field], (
                    f"tick {tick} {kind} {a['type']} {field}: {b[field]} vs {value}"
                )
            else:
                assert b[field] == value, f"tick {tick} {kind} {a['type']} {field}"


@pytest.mark.parametrize("path", TRACE_FILES, ids=[p.stem for p in TRACE_FILES])
def test_trace_is_reproduced(path: Path) -> None:
    header, reference, states = _replay(path)
    assert len(states) == len(reference)
    for ref, got in zip(reference, states, strict=True):
        tick = ref["tick"]
        for field in header["fields"]:
            value = ref[field]
            if field in _FLOAT_FIELDS:
                assert abs(got[field] - value) <= _FLOAT_FIELDS[field], f"tick {tick} {field}"
            elif field == "completion":
                assert abs(got[field] - value) <= COMPLETION_TOLERANCE, f"tick {tick} {field}"
            elif field in ("enemies", "others"):
                _compare_sprites(field, tick, value, got[field])
            else:
                assert got[field] == value, f"tick {tick} {field}: {got[field]!r} vs {value!r}"


@pytest.mark.parametrize("path", TRACE_FILES, ids=[p.stem for p in TRACE_FILES])
def test_trace_header_matches_the_parsed_level(path: Path) -> None:
    from btc.stdlib.platformer.engine import World
    from btc.stdlib.platformer.tiles import split_level_text

    header, _ = _load(path)
    rows = split_level_text((path.parent / header["level"]).read_text())
    world = World(rows, mode=header["mode"])
    assert [world.width, world.height] == header["level_tiles"]
    assert list(world.level.mario_tile) == header["mario_start_tile"]
    assert list(world.level.exit_tile) == header["exit_tile"]
    assert len(parse_script(header["script"])) == header["script_ticks"]
