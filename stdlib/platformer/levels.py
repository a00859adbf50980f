"""Levels: the Mario AI Framework's ASCII maps and ``level.yaml`` files.

A framework ``.txt`` map (MECHANICS.md section 6: one character per tile, one line per row, the
top line is row 0) loads directly, with the defaults of :data:`DEFAULTS`.  A ``level.yaml`` adds
settings::

    name: testbed-2
    map: maps/t2.txt        # a framework map, relative to this yaml; or
    map_text: |             # the same format inline; or
    generate: {seed: 3, length: 150, difficulty: 1, enemies: walking, gaps: false}
    mario: {mode: fire}     # small | large | fire
    time_limit: 3000        # ticks
    observation: {radius: 2}    # or {perception: derived}: the conditions a tree sees
    fitness: {hurt_penalty: 0.02, death_penalty: 0.05, kill_bonus: 0.0, epsilon: 0.01}

Every problem is a :class:`LevelError` naming the file and the key (``mario.mode``) or the
line and column of the bad character.  Nothing is silently dropped: unknown keys, duplicate keys,
unknown map characters (the framework reads them as empty; only ``-`` is empty here), ragged rows
and maps without any ground are refused.
"""

from __future__ import annotations

import difflib
import functools
import glob
import os
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import yaml

from btc.ast import Leaf
from btc.errors import BTError
from btc.files import quote_refusal, read_text

__all__ = [
    "Level",
    "FitnessWeights",
    "LevelError",
    "load_level",
    "load_spec",
    "level_from_text",
    "split_seed",
    "parse_seeds",
    "expand_levels",
    "compact_levels",
    "MODES",
    "DEFAULTS",
    "PERCEPTIONS",
    "parse_perception",
    "perception_name",
]

#: Mario's modes by name (MECHANICS.md section 3: 0 small, 1 large, 2 fire).
MODES = {"small": 0, "large": 1, "fire": 2}
MODE_NAMES = {v: k for k, v in MODES.items()}

#: Settings of a level given without them (a bare ``.txt`` map).  Fire mode and 3000 ticks are
#: the 2010-12 benchmark's defaults (MECHANICS.md section 1 and 11: ``-mm 2``, ``-tl 200`` = 3000
#: ticks), the generation the paper used; radius 2 is the paper's 5x5 receptive field.
DEFAULTS = {"mode": 2, "time_limit": 3000, "radius": 2}

#: Largest receptive-field radius (the framework's grids are 16x16 / 19x19 around Mario).
MAX_RADIUS = 8


#: The perceptions by name (docs/platformer.md, "Perceptions"): the conditions a tree sees and
#: the learner's traces hold, as (receptive-field radius or -1 for none, derived conditions).
PERCEPTIONS = {
    "paper": (2, False),
    "field3": (3, False),
    "field4": (4, False),
    "derived": (-1, True),
    "derived+paper": (2, True),
}

PERCEPTION_FORMS = "paper, fieldN (N = 0..8), derived, derived+paper or derived+fieldN"


def parse_perception(name: str) -> tuple[int, bool]:
    """``(radius, derived)`` of a perception's name: ``paper`` (the 5x5 field, radius 2),
    ``fieldN`` (the field of radius N), ``derived`` (the derived conditions with ``can_jump``
    and ``can_shoot``) or ``derived+`` one of the fields.  ValueError otherwise."""
    text = name.strip()
    derived = False
    if text == "derived":
        return -1, True
    if text.startswith("derived+"):
        derived, text = True, text[len("derived+") :]
    if text == "paper":
        return DEFAULTS["radius"], derived
    digits = text[len("field") :]
    if text.startswith("field") and digits.isdigit() and len(digits) == 1:
        radius = int(digits)
        if radius <= MAX_RADIUS:
            return radius, derived
    raise ValueError(f"unknown perception {name!r}; expected {PERCEPTION_FORMS}")


def perception_name(radius: int, derived: bool) -> str:
    """The canonical name of a perception (:func:`parse_perception`'s inverse)."""
    if radius < 0:
        return "derived"
    field = "paper" if radius == DEFAULTS["radius"] else f"field{radius}"
    return f"derived+{field}" if derived else field


class LevelError(BTError):
    """A level file (``.txt`` map or ``level.yaml``) is malformed."""


@dataclass(frozen=True)
class FitnessWeights:
    """Weights of the fitness formula (docs/platformer.md, "Fitness").

    ``gamma = 1`` on a win; otherwise
    ``clamp(progress * (1 - hurt_penalty)**hurts * (1 - death_penalty*dead) + kill_bonus*kills,
    0, 1) * (1 - epsilon)``, with ``progress`` = distance / length of the level.
    """

    hurt_penalty: float = 0.02
    death_penalty: float = 0.05
    kill_bonus: float = 0.0
    epsilon: float = 0.01


@dataclass(frozen=True)
class Level:
    """A playable level: its map and its settings.  ``level.world()`` builds a fresh world."""

    name: str
    rows: tuple[str, ...]
    mode: int = DEFAULTS["mode"]
    time_limit: int = DEFAULTS["time_limit"]
    radius: int = DEFAULTS["radius"]
    fitness: FitnessWeights = field(default_factory=FitnessWeights)
    source: str | None = None
    #: with the derived conditions (``radius`` -1: those alone, no receptive field)
    derived: bool = False

    @property
    def width(self) -> int:
        """Columns (tiles)."""
        return len(self.rows[0])

    @property
    def height(self) -> int:
        """Rows (tiles)."""
        return len(self.rows)

    @property
    def mode_name(self) -> str:
        return MODE_NAMES[self.mode]

    def world(self, *, mode: int | None = None, time_limit: int | None = None):
        """A new :class:`~btc.stdlib.platformer.engine.World` at tick 0.

        The engine's clock runs 30 ms per tick (MECHANICS.md section 1) and its constructor
        already plays tick 0, so the timer is ``30 * (time_limit + 1)`` ms: the clock shows
        ``time_limit`` ticks at tick 0 and the game times out on tick ``time_limit``.
        """
        from btc.stdlib.platformer.engine import World

        ticks = self.time_limit if time_limit is None else time_limit
        return World(
            list(self.rows), mode=self.mode if mode is None else mode, timer_ms=30 * (ticks + 1)
        )

    @property
    def perception(self) -> str:
        """The name of the conditions this level is observed with (:func:`parse_perception`)."""
        return perception_name(self.radius, self.derived)

    def perceived(self, perception: str) -> Level:
        """This level observed with another perception (a name; ValueError if unknown)."""
        radius, derived = parse_perception(perception)
        if (radius, derived) == (self.radius, self.derived):
            return self
        return self.replace(radius=radius, derived=derived)

    @functools.cached_property
    def conditions(self) -> tuple[Leaf, ...]:
        """The condition leaves of this level's perception, in trace-bit order."""
        from btc.stdlib.platformer.vocabulary import perception_conditions

        return perception_conditions(self.radius, self.derived)

    def replace(self, **changes: Any) -> Level:
        """A copy with some fields changed (``level.replace(mode=0)``)."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        values.update(changes)
        return Level(**values)


# ---------------------------------------------------------------------------------------------
# Maps

#: Position of a map character: (row, column), both 0-based -> (line, column) 1-based in the file.
Locator = Callable[[int, int], tuple[int, int]]


@functools.cache
def _legend() -> tuple[frozenset[str], frozenset[str]]:
    """(every legal character, the characters Mario can stand on: solid or jump-through)."""
    from btc.stdlib.platformer.tiles import BLOCK_ALL, BLOCK_LOWER, FEATURES, LEGEND

    standable = {
        c
        for c, e in LEGEND.items()
        if e.tile is not None and FEATURES[e.tile] & (BLOCK_ALL | BLOCK_LOWER)
    }
    return frozenset(LEGEND), frozenset(standable)


def check_rows(
    lines: list[str],
    *,
    filename: str,
    source: str | None,
    locate: Locator,
    quote: bool = True,
) -> tuple[str, ...]:
    """Validate the rows of a map and return them.

    The width is the length of the first row (the framework's rule); a row of another length, an
    unknown character, an empty map and a map with nothing to stand on are errors.  Without
    ``quote`` (a file that may not be quoted, btc.files.quote_refusal) no message names a
    character of the map: the others quote nothing of it (row numbers, lengths, the legend's
    ``M`` and ``F``).
    """
    while lines and lines[-1] == "":
        lines = lines[:-1]  # the final newline(s) of the file
    if not lines:
        raise LevelError(
            "the map has no rows", filename=filename, source=source, **_at(locate, 0, 0)
        )
    legal, standable = _legend()
    width = len(lines[0])
    if width == 0:
        raise LevelError(
            "the first row of the map is empty",
            filename=filename,
            source=source,
            **_at(locate, 0, 0),
        )
    ground = False
    for r, row in enumerate(lines):
        for c, ch in enumerate(row):
            if ch not in legal:
                shown = "space" if ch == " " else "tab" if ch == "\t" else repr(ch)
                raise LevelError(
                    f"unknown map character{' ' + shown if quote else ''} (use '-' for an"
                    " empty tile)",
                    filename=filename,
                    source=source,
                    **_at(locate, r, c),
                )
            if ch in standable:
                ground = True
        if len(row) != width:
            raise LevelError(
                f"row {r + 1} has {len(row)} tiles but the first row has {width}",
                filename=filename,
                source=source,
                **_at(locate, r, min(len(row), width)),
            )
    for marker, what in (("M", "Mario start"), ("F", "finish")):
        seen = [(r, c) for r, row in enumerate(lines) for c, ch in enumerate(row) if ch == marker]
        if len(seen) > 1:
            raise LevelError(
                f"more than one {what} '{marker}' in the map (also at row {seen[0][0] + 1}, "
                f"column {seen[0][1] + 1})",
                filename=filename,
                source=source,
                **_at(locate, *seen[1]),
            )
    if not ground:
        raise LevelError(
            "the map has no ground: no tile Mario can stand on",
            filename=filename,
            source=source,
            **_at(locate, 0, 0),
        )
    return tuple(lines)


def _at(locate: Locator, row: int, col: int) -> dict[str, int]:
    line, column = locate(row, col)
    return {"line": line, "column": column}


def _file_locator(row: int, col: int) -> tuple[int, int]:
    return row + 1, col + 1


def level_from_text(
    text: str, *, name: str = "level", filename: str = "<map>", quote: bool = True
) -> Level:
    """A level with default settings from the text of a framework ASCII map (``quote`` as for
    :func:`check_rows`)."""
    text = _without_bom(text)
    rows = check_rows(
        text.splitlines(), filename=filename, source=text, locate=_file_locator, quote=quote
    )
    return Level(name=name, rows=rows, source=filename)


def _without_bom(text: str) -> str:
    """The text of a map file without the UTF-8 byte-order mark some editors write first: it is
    invisible to the user, as in ``.bt`` and level.yaml files (columns are counted without it)."""
    return text[1:] if text.startswith("\ufeff") else text


# ---------------------------------------------------------------------------------------------
# level.yaml


#: The files a level is read from: a level.yaml, a framework ASCII map.  Errors quote a file
#: reached by reference (a ``map:``, a demo's ``level.path``) only when it is one of these.
LEVEL_KINDS = (".yaml", ".yml", ".txt")


def load_level(
    path: str | os.PathLike, *, seed: int | None = None, within: str | os.PathLike | None = None
) -> Level:
    """Load a framework ASCII map (``.txt``) or a ``level.yaml`` (``.yaml`` / ``.yml``).

    ``seed`` replaces the generator seed of a ``level.yaml`` whose map comes from
    ``generate:`` (one file then stands for a whole family of levels: ``btc learn gen.yaml@1-50``);
    giving a seed for any other level is an error.

    ``within`` is for a level another file refers to (a demo's ``level.path``, a checkpoint's
    levels): the folder of that file.  Errors in a level file, or in its ``map:`` file, quote
    them only as :func:`btc.files.quote_refusal` allows (the folder tree is ``within``, else the
    level file's own folder)."""
    name = os.fspath(path)
    text = read_text(path)
    reason = quote_refusal(name, within=within, kinds=LEVEL_KINDS if within is not None else ())
    root = os.fspath(within) if within is not None else (os.path.dirname(name) or ".")
    yaml_file = Path(name).suffix.lower() in (".yaml", ".yml")
    try:
        if yaml_file:
            return _YamlLevel(name, text, seed=seed, root=root).load()
        if seed is not None:
            raise LevelError(
                "a seed needs a level.yaml whose map comes from 'generate:'", filename=name
            )
        return level_from_text(text, name=Path(name).stem, filename=name, quote=reason is None)
    except BTError as e:
        if reason is not None and e.filename == name:
            # a YAML message can quote the file (an unknown key); a map's, unquoted, cannot
            summary = "not a valid level file" if yaml_file else e.message
            raise e.without_text(summary, reason) from None
        raise


def split_seed(spec: str) -> tuple[str, int | None]:
    """``"gen.yaml@7"`` -> ``("gen.yaml", 7)``; a spec without ``@N`` -> ``(spec, None)``."""
    path, at, tail = spec.rpartition("@")
    if at and path and tail.lstrip("-").isdigit():
        return path, int(tail)
    return spec, None


def parse_seeds(text: str, *, key: str = "--seeds") -> list[int]:
    """``"100-149"``, ``"1,3,5"``, ``"7"`` or a mix (``"1-3,9"``) -> the seeds, in order."""
    seeds: list[int] = []
    for part in text.split(","):
        part = part.strip()
        low, dash, high = part.partition("-")
        try:
            if dash and low:
                a, b = int(low), int(high)
                if b < a:
                    raise ValueError
                if b - a >= 100_000:
                    raise LevelError(f"seed range {part!r} is too large", key=key)
                seeds.extend(range(a, b + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise LevelError(
                f"bad seeds {part!r}: expected N, N-M or a comma-separated list", key=key
            ) from None
    return seeds


def expand_levels(specs: list[str], seeds: str | None = None, *, key: str = "LEVEL") -> list[str]:
    """The levels named on the command line, one spec each (a path, or ``path@seed``): the one
    level syntax of every verb that takes levels (``btc run``, ``btc play``, ``btc learn``).

    A spec may be a glob (``levels/*.txt``, sorted), a file, or ``gen.yaml@SEEDS`` (a
    ``generate:`` level.yaml played with each seed; SEEDS as :func:`parse_seeds`); ``seeds``
    (``--seeds``) gives the seeds of every ``.yaml`` named without ``@``."""
    out: list[str] = []
    for spec in specs:
        path, at, tail = spec.rpartition("@")
        if at and path and tail and tail[0].isdigit():
            out.extend(f"{path}@{n}" for n in parse_seeds(tail, key=key))
            continue
        if any(ch in spec for ch in "*?["):
            matches = sorted(glob.glob(spec))
            if not matches:
                raise LevelError(f"no level matches {spec!r}", key=key)
        else:
            matches = [spec]
        for m in matches:
            if seeds is not None and m.lower().endswith((".yaml", ".yml")):
                out.extend(f"{m}@{n}" for n in parse_seeds(seeds))
            else:
                out.append(m)
    return out


def compact_levels(specs: list[str]) -> list[str]:
    """The inverse of :func:`expand_levels` for seeds: runs of ``gen.yaml@N`` specs of one file
    with consecutive seeds become ``gen.yaml@A-B`` (``["g@1", "g@2", "g@3", "m.txt"]`` ->
    ``["g@1-3", "m.txt"]``), in order; a header names 20 generated levels in one word."""
    out: list[str] = []
    run_path: str | None = None
    low = high = 0

    def flush() -> None:
        if run_path is not None:
            out.append(f"{run_path}@{low}" if low == high else f"{run_path}@{low}-{high}")

    for spec in specs:
        path, seed = split_seed(spec)
        if seed is not None and seed >= 0 and path == run_path and seed == high + 1:
            high = seed
            continue
        flush()
        if seed is not None and seed >= 0:
            run_path, low, high = path, seed, seed
        else:
            run_path = None
            out.append(spec)
    flush()
    return out


def load_spec(spec: str, *, within: str | os.PathLike | None = None) -> Level:
    """A level named as ``btc learn`` names them: a path, or ``path@seed`` for a generator
    (``within`` as for :func:`load_level`)."""
    path, seed = split_seed(spec)
    return load_level(path, seed=seed, within=within)


_TOP_KEYS = (
    "name",
    "description",
    "map",
    "map_text",
    "generate",
    "mario",
    "time_limit",
    "observation",
    "fitness",
)
_GENERATE_KEYS = ("seed", "length", "difficulty", "enemies", "gaps", "pipes", "blocks", "coins")


class _YamlLevel:
    """One ``level.yaml``: walks PyYAML's composed nodes so that errors carry line and column."""

    def __init__(
        self, filename: str, text: str, seed: int | None = None, root: str | None = None
    ) -> None:
        self.filename = filename
        self.text = text
        self.seed = seed
        #: the folder tree a ``map:`` file is quoted from (btc.files.quote_refusal)
        self.root = root if root is not None else (os.path.dirname(filename) or ".")
        self.loader: yaml.SafeLoader | None = None

    # -- errors --------------------------------------------------------------------------------

    def error(self, message: str, node: yaml.Node | None = None, key: str | None = None):
        where: dict[str, Any] = {}
        if node is not None:
            where = {"line": node.start_mark.line + 1, "column": node.start_mark.column + 1}
        return LevelError(message, filename=self.filename, source=self.text, key=key, **where)

    # -- walking -------------------------------------------------------------------------------

    def load(self) -> Level:
        try:
            # The reader checks the characters when it is made: inside the try.
            self.loader = _BoundedLoader(self.text)
            root = self.loader.get_single_node()
        except yaml.reader.ReaderError as e:
            # a character YAML does not allow (a NUL byte, a control character): at its place
            line, column = _position(self.text, e.position)
            raise LevelError(
                f"malformed YAML: the character {_codepoint(e.character)} is not allowed",
                filename=self.filename,
                source=self.text,
                line=line,
                column=column,
            ) from None
        except _TooDeep as e:
            raise LevelError(
                f"malformed YAML: lists and mappings nested more than {MAX_YAML_NESTING} deep"
                " (a level file needs 3)",
                filename=self.filename,
                source=self.text,
                line=e.mark.line + 1,
                column=e.mark.column + 1,
            ) from None
        except yaml.MarkedYAMLError as e:
            mark = e.problem_mark or e.context_mark
            where = {"line": mark.line + 1, "column": mark.column + 1} if mark else {}
            problem = e.problem or e.context or "malformed YAML"
            raise LevelError(
                f"malformed YAML: {problem}", filename=self.filename, source=self.text, **where
            ) from None
        except yaml.YAMLError as e:
            raise LevelError(
                f"malformed YAML: {_excerpt(str(e))}", filename=self.filename
            ) from None
        except RecursionError:
            # PyYAML composes nested collections recursively.
            raise LevelError(
                "malformed YAML: nested too deeply for a level file", filename=self.filename
            ) from None
        finally:
            if self.loader is not None:
                self.loader.dispose()
        if root is None:
            raise LevelError("the level file is empty", filename=self.filename)
        top = self.mapping(root, "", _TOP_KEYS)

        sources = sorted(
            (k for k in ("map", "map_text", "generate") if k in top),
            key=lambda k: top[k][0].start_mark.index,
        )
        if not sources:
            raise self.error("a level needs one of 'map', 'map_text' or 'generate'", root)
        if len(sources) > 1:
            key_node = top[sources[1]][0]
            raise self.error(
                f"'{sources[1]}' and '{sources[0]}' both give the map; keep one",
                key_node,
                key=sources[1],
            )
        if self.seed is not None and sources[0] != "generate":
            raise self.error(
                f"a seed (@{self.seed}) needs a map from 'generate:', not '{sources[0]}'",
                top[sources[0]][0],
                key=sources[0],
            )
        rows = getattr(self, "rows_from_" + sources[0])(*top[sources[0]])

        name = Path(self.filename).stem
        if "name" in top:
            name = self.string(top["name"][1], "name")
        if self.seed is not None:
            name = f"{name}@{self.seed}"
        if "description" in top:
            self.string(top["description"][1], "description")
        mode = DEFAULTS["mode"]
        if "mario" in top:
            mario = self.mapping(top["mario"][1], "mario", ("mode",))
            if "mode" in mario:
                mode = self.mode(mario["mode"][1])
        time_limit = DEFAULTS["time_limit"]
        if "time_limit" in top:
            time_limit = self.integer(top["time_limit"][1], "time_limit", low=1)
        radius = DEFAULTS["radius"]
        derived = False
        if "observation" in top:
            obs = self.mapping(top["observation"][1], "observation", ("radius", "perception"))
            if "radius" in obs and "perception" in obs:
                raise self.error(
                    "'observation' takes 'radius' or 'perception', not both "
                    "(perception field3 is radius 3)",
                    obs["perception"][0],
                    key="observation.perception",
                )
            if "radius" in obs:
                radius = self.integer(obs["radius"][1], "observation.radius", 0, MAX_RADIUS)
            if "perception" in obs:
                text = self.string(obs["perception"][1], "observation.perception")
                try:
                    radius, derived = parse_perception(text)
                except ValueError as e:
                    raise self.error(
                        str(e), obs["perception"][1], key="observation.perception"
                    ) from None
        weights = FitnessWeights()
        if "fitness" in top:
            weights = self.fitness(top["fitness"][1])
        return Level(
            name=name,
            rows=rows,
            mode=mode,
            time_limit=time_limit,
            radius=radius,
            fitness=weights,
            source=self.filename,
            derived=derived,
        )

    def mapping(self, node: yaml.Node, path: str, allowed: tuple[str, ...]):
        """key -> (key node, value node) of a mapping node, refusing unknown and repeated keys."""
        what = f"'{path}'" if path else "the level file"
        if not isinstance(node, yaml.MappingNode):
            raise self.error(f"{what} must be a mapping of keys to values", node, key=path or None)
        out: dict[str, tuple[yaml.Node, yaml.Node]] = {}
        for key_node, value_node in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                kind = "list" if isinstance(key_node, yaml.SequenceNode) else "mapping"
                raise self.error(
                    f"a key of {what} must be a name, not a {kind}; expected one of: "
                    f"{', '.join(allowed)}",
                    key_node,
                    key=path or None,
                )
            key = key_node.value
            full = f"{path}.{key}" if path else str(key)
            if not isinstance(key, str) or key not in allowed:
                hint = difflib.get_close_matches(str(key), allowed, n=1)
                suggestion = f" (did you mean '{hint[0]}'?)" if hint else ""
                raise self.error(
                    f"unknown key '{full}'{suggestion}; expected one of: {', '.join(allowed)}",
                    key_node,
                    key=full,
                )
            if key in out:
                raise self.error(f"key '{full}' is given twice", key_node, key=full)
            out[key] = (key_node, value_node)
        return out

    def value(self, node: yaml.Node) -> Any:
        """The Python value of a scalar node.  No key of a level takes a list or a mapping, so
        those are never constructed (constructing and printing nested aliases is exponential:
        a 428-byte file of nested aliases would expand to gigabytes); an unknown tag or a tagged
        value that does not parse (``!!int "abc"``) is an error at the node."""
        if isinstance(node, yaml.SequenceNode):
            return _Structure("a list")
        if isinstance(node, yaml.MappingNode):
            return _Structure("a mapping")
        try:
            return self.loader.construct_object(node, deep=False)
        except yaml.constructor.ConstructorError as e:
            problem = e.problem or "cannot be read"
            raise self.error(f"{_excerpt(problem)}", node) from None
        except (ValueError, TypeError, OverflowError) as e:
            raise self.error(f"{node.tag} value cannot be read: {_excerpt(str(e))}", node) from None

    def string(self, node: yaml.Node, path: str, *, file_name: bool = False) -> str:
        """A string; a lone surrogate ("\\ud800") is refused, as no UTF-8 output can hold it,
        except, in a ``file_name``, the ones that stand for an undecodable byte of a file name
        ("\\udcff", as Python's os functions read them)."""
        value = self.value(node)
        if not isinstance(value, str):
            raise self.error(f"'{path}' must be a string, not {_kind(value)}", node, key=path)
        try:
            os.fsencode(value) if file_name else value.encode("utf-8")
        except UnicodeEncodeError:
            message = f"'{path}' holds a lone surrogate (not Unicode text)"
            raise self.error(message, node, key=path) from None
        return value

    def integer(
        self, node: yaml.Node, path: str, low: int | None = None, high: int | None = None
    ) -> int:
        value = self.value(node)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(f"'{path}' must be an integer, not {_kind(value)}", node, key=path)
        if (low is not None and value < low) or (high is not None and value > high):
            bounds = f"at least {low}" if high is None else f"between {low} and {high}"
            raise self.error(f"'{path}' must be {bounds}, not {value}", node, key=path)
        return value

    def number(self, node: yaml.Node, path: str, low: float, high: float) -> float:
        value = self.value(node)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(f"'{path}' must be a number, not {_kind(value)}", node, key=path)
        if not low <= value <= high:
            raise self.error(
                f"'{path}' must be between {low} and {high}, not {value}", node, key=path
            )
        return float(value)

    def boolean(self, node: yaml.Node, path: str) -> bool:
        value = self.value(node)
        if not isinstance(value, bool):
            raise self.error(f"'{path}' must be true or false, not {_kind(value)}", node, key=path)
        return value

    def choice(self, node: yaml.Node, path: str, choices: tuple[str, ...]) -> str:
        value = self.value(node)
        if not isinstance(value, str) or value not in choices:
            raise self.error(
                f"'{path}' must be one of {', '.join(choices)}, not {_excerpt(repr(value))}",
                node,
                key=path,
            )
        return value

    def mode(self, node: yaml.Node) -> int:
        value = self.value(node)
        if isinstance(value, str) and value in MODES:
            return MODES[value]
        if isinstance(value, int) and not isinstance(value, bool) and value in MODE_NAMES:
            return value
        raise self.error(
            f"'mario.mode' must be small, large or fire (or 0, 1, 2), not {_excerpt(repr(value))}",
            node,
            key="mario.mode",
        )

    def fitness(self, node: yaml.Node) -> FitnessWeights:
        names = tuple(f.name for f in fields(FitnessWeights))
        given = self.mapping(node, "fitness", names)
        values = {}
        for key, (_, value_node) in given.items():
            high = 1.0 if key == "epsilon" else 10.0
            low = 1e-9 if key == "epsilon" else 0.0  # epsilon 0 would let a non-win reach 1
            values[key] = self.number(value_node, f"fitness.{key}", low, high)
        if "epsilon" in values and values["epsilon"] >= 1.0:
            raise self.error(
                "'fitness.epsilon' must be below 1", given["epsilon"][1], key="fitness.epsilon"
            )
        return FitnessWeights(**values)

    # -- the three map sources -----------------------------------------------------------------

    def rows_from_map(self, key_node: yaml.Node, node: yaml.Node) -> tuple[str, ...]:
        relative = self.string(node, "map", file_name=True)
        path = Path(self.filename).parent / relative
        try:
            text = read_text(path)
        except BTError as e:
            raise self.error(
                f"cannot read map file '{relative}' ({path}): {e.message}", node, key="map"
            ) from None
        text = _without_bom(text)
        reason = quote_refusal(path, within=self.root, kinds=(".txt",))
        try:
            return check_rows(
                text.splitlines(),
                filename=os.fspath(path),
                source=text,
                locate=_file_locator,
                quote=reason is None,
            )
        except LevelError as e:
            if reason is None:
                raise
            raise e.without_text(e.message, reason) from None  # the message quotes nothing

    def rows_from_map_text(self, key_node: yaml.Node, node: yaml.Node) -> tuple[str, ...]:
        text = self.string(node, "map_text")
        lines = text.splitlines()
        return check_rows(
            lines, filename=self.filename, source=self.text, locate=self._block_locator(node)
        )

    def _block_locator(self, node: yaml.Node) -> Locator:
        """Where row r, column c of a ``map_text`` block sits in the yaml file.

        For a literal block (``map_text: |``) row r is on the r-th line after the indicator,
        indented like its first non-empty line.  Other styles fold or escape the text, so rows
        cannot be mapped back; errors then point at the value and give the row in the message.
        """
        if node.style == "|":
            first = node.start_mark.line + 1  # 0-based line of row 0
            source_lines = self.text.splitlines()
            indent = 0
            for raw in source_lines[first:]:
                if raw.strip():
                    indent = len(raw) - len(raw.lstrip(" "))
                    break
            return lambda r, c: (first + r + 1, indent + c + 1)
        return lambda r, c: (node.start_mark.line + 1, node.start_mark.column + 1)

    def rows_from_generate(self, key_node: yaml.Node, node: yaml.Node) -> tuple[str, ...]:
        from btc.stdlib.platformer import generator

        given = self.mapping(node, "generate", _GENERATE_KEYS)
        options: dict[str, Any] = {}
        for key, (_, value_node) in given.items():
            path = f"generate.{key}"
            if key == "seed":
                options[key] = self.integer(value_node, path)
            elif key == "length":
                options[key] = self.integer(
                    value_node, path, generator.MIN_LENGTH, generator.MAX_LENGTH
                )
            elif key == "difficulty":
                options[key] = self.integer(value_node, path, 0, generator.MAX_DIFFICULTY)
            elif key == "enemies":
                options[key] = self.choice(value_node, path, generator.ENEMY_SETS)
            else:
                options[key] = self.boolean(value_node, path)
        if self.seed is not None:
            options["seed"] = self.seed
        return tuple(generator.generate(**options))


#: Deepest nesting of lists and mappings in a level.yaml (the deepest real one is 3: the top
#: mapping, ``fitness:``, a flow value); far above that, well below PyYAML's recursion.
MAX_YAML_NESTING = 32


class _TooDeep(Exception):
    def __init__(self, mark: yaml.Mark) -> None:
        super().__init__("nested too deeply")
        self.mark = mark


class _BoundedLoader(yaml.SafeLoader):
    """PyYAML's safe loader, refusing collections nested deeper than :data:`MAX_YAML_NESTING`
    at the one that goes too deep: flow collections (``[``, ``{``) when they are scanned, block
    ones when they are composed.  PyYAML composes nodes recursively, a few frames per level:
    1,000 nested ``[`` in 2 KB took 1.1 s to end in a RecursionError without a position."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.nesting = 0

    def fetch_flow_collection_start(self, TokenClass):  # noqa: ANN001, ANN201, N803
        # The scanner looks ahead over every open flow collection for each token (PyYAML's
        # possible simple keys): refuse the too-deep ``[`` or ``{`` before that costs
        # depth x tokens (1,000 nested ``[`` spent 0.2 s here).
        if self.flow_level >= MAX_YAML_NESTING:
            raise _TooDeep(self.get_mark())
        super().fetch_flow_collection_start(TokenClass)

    def compose_node(self, parent, index):  # noqa: ANN001, ANN201 (PyYAML's signature)
        if self.check_event(yaml.CollectionStartEvent):
            if self.nesting >= MAX_YAML_NESTING:
                raise _TooDeep(self.peek_event().start_mark)
            self.nesting += 1
            try:
                return super().compose_node(parent, index)
            finally:
                self.nesting -= 1
        return super().compose_node(parent, index)


def _position(text: str, index: int) -> tuple[int, int]:
    """1-based (line, column) of the character at ``index`` of ``text``."""
    index = max(0, min(index, len(text)))
    line = text.count("\n", 0, index) + 1
    return line, index - (text.rfind("\n", 0, index) + 1) + 1


def _codepoint(character: object) -> str:
    if isinstance(character, int):
        return f"U+{character:04X}"
    if isinstance(character, str) and len(character) == 1:
        return f"U+{ord(character):04X}"
    return "here"


class _Structure:
    """A list or mapping value where a key takes a scalar: named in errors, never expanded."""

    __slots__ = ("kind",)

    def __init__(self, kind: str) -> None:
        self.kind = kind

    def __repr__(self) -> str:
        return self.kind


def _excerpt(text: str, limit: int = 200) -> str:
    """At most ``limit`` characters of ``text`` for an error message."""
    return text if len(text) <= limit else text[:limit] + f"... ({len(text)} characters)"


def _kind(value: Any) -> str:
    if isinstance(value, _Structure):
        return value.kind
    if value is None:
        return "nothing (null)"
    return {
        bool: "a boolean",
        int: "an integer",
        float: "a number",
        str: "a string",
        list: "a list",
        dict: "a mapping",
    }.get(type(value), type(value).__name__)
