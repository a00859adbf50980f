"""What a learning run needs around the learner: the levels and the budget it is given, the
settings it keeps in a checkpoint, its progress line and log, the header of the file it writes,
and the demonstrations it may start from.  ``btc learn`` (:mod:`btc.stdlib.learner.cli.learn`)
calls these; docs/learning.md is the user documentation.
"""

from __future__ import annotations

import glob
import json
import os
import shlex
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from btc import ast
from btc.ast import Node
from btc.errors import BTError
from btc.files import refused_quote

from . import checkpoint
from .fitness import DEFAULT_STALL_TICKS, Budget, Evaluator
from .gp_search import GPSettings
from .imitation import Example, Imitation, accuracy
from .learner import Learner, Result, Settings

if TYPE_CHECKING:
    from btc.stdlib.platformer.task import PlatformerTask

__all__ = [
    "DEFAULT_BUDGET_EPISODES",
    "LearnError",
    "default_level",
    "parse_budget",
    "parse_seeds",
    "expand_levels",
    "SETTING_KEYS",
    "check_types",
    "settings_of",
    "reproducing_command",
    "Progress",
    "render_output",
    "learner_event",
    "load_demos",
    "demo_level",
    "check_referenced_levels",
    "examples_of",
    "written_imitation",
    "demo_header",
]


#: Episodes allowed when no --budget is given.
DEFAULT_BUDGET_EPISODES = 20_000


class LearnError(BTError):
    """Bad options of ``btc learn``."""


def default_level() -> str:
    """``examples/testbed1.yaml`` of the checkout (the level learned when none is given)."""
    here = Path(__file__).resolve()
    for folder in (Path.cwd(), *here.parents):
        candidate = folder / "examples" / "testbed1.yaml"
        if candidate.is_file():
            return os.path.relpath(candidate) if folder == Path.cwd() else str(candidate)
    return "examples/testbed1.yaml"


def parse_budget(values: list[str] | None) -> Budget:
    """``--budget`` values: ``N`` or ``Ne`` episodes, ``Ns`` / ``Nm`` / ``Nh`` seconds."""
    budget = Budget(episodes=None, seconds=None)
    for value in values or []:
        for part in value.split(","):
            text = part.strip().lower()
            unit = 1.0
            kind = "episodes"
            if text.endswith(("s", "m", "h")):
                unit = {"s": 1.0, "m": 60.0, "h": 3600.0}[text[-1]]
                kind, text = "seconds", text[:-1]
            elif text.endswith("e"):
                text = text[:-1]
            try:
                number = float(text)
            except ValueError:
                raise LearnError(
                    f"bad --budget {part!r}: expected episodes (5000) or time (90s, 10m, 1h)",
                    key="--budget",
                ) from None
            if number <= 0:
                raise LearnError(f"--budget {part!r} must be positive", key="--budget")
            if kind == "episodes":
                if number != int(number):
                    raise LearnError(f"--budget {part!r}: episodes are whole", key="--budget")
                budget.episodes = int(number)
            else:
                budget.seconds = number * unit
    if budget.episodes is None and budget.seconds is None:
        budget.episodes = DEFAULT_BUDGET_EPISODES
    return budget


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
                    raise LearnError(f"seed range {part!r} is too large", key=key)
                seeds.extend(range(a, b + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise LearnError(
                f"bad seeds {part!r}: expected N, N-M or a comma-separated list", key=key
            ) from None
    return seeds


def expand_levels(specs: list[str], seeds: str | None = None, *, key: str = "LEVEL") -> list[str]:
    """The levels named on the command line, one spec each (a path, or ``path@seed``).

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
                raise LearnError(f"no level matches {spec!r}", key=key)
        else:
            matches = [spec]
        for m in matches:
            if seeds is not None and m.lower().endswith((".yaml", ".yml")):
                out.extend(f"{m}@{n}" for n in parse_seeds(seeds))
            else:
                out.append(m)
    return out


# -- settings <-> checkpoint ------------------------------------------------------------------

SETTING_KEYS = (
    "method",
    "seed",
    "tau",
    "population",
    "generations",
    "selection",
    "p_c",
    "stall_ticks",
    "max_rules",
    "min_gain",
    "curriculum",
    "guard",
    "no_antibloat",
)


def check_types(saved: dict[str, Any], fresh: dict[str, Any], filename: str) -> None:
    """Each setting of a checkpoint has the type the command line would give it (a damaged or
    edited checkpoint is a CheckpointError naming the key, not a crash later in the run)."""
    for key, value in saved.items():
        expected = fresh.get(key)
        if expected is None:
            ok = value is None or isinstance(value, int | float | str)
        elif isinstance(expected, bool):
            ok = isinstance(value, bool)
        elif isinstance(expected, int):
            ok = isinstance(value, int) and not isinstance(value, bool)
        elif isinstance(expected, float):
            ok = isinstance(value, int | float) and not isinstance(value, bool)
        else:
            ok = isinstance(value, type(expected))
        if not ok:
            raise checkpoint.CheckpointError(
                f"damaged checkpoint: setting {key!r} has the wrong type", filename=filename
            )


def settings_of(options: dict[str, Any]) -> Settings:
    base = Settings()
    slot, full = base.slot_gp, base.full_gp
    changes: dict[str, Any] = {"selection": options["selection"], "p_c": options["p_c"]}
    slot_changes = dict(changes)
    full_changes = dict(changes)
    if options["population"] is not None:
        if options["population"] < 2:
            raise LearnError("--population must be at least 2", key="--population")
        slot_changes["population"] = full_changes["population"] = options["population"]
    if options["generations"] is not None:
        slot_changes["generations"] = full_changes["generations"] = options["generations"]
    slot = GPSettings(**{**asdict(slot), **slot_changes})
    full = GPSettings(**{**asdict(full), **full_changes})
    return Settings(
        method=options["method"],
        seed=options["seed"],
        tau=options["tau"],
        max_rules=options["max_rules"],
        min_gain=options.get("min_gain", 0.002),
        curriculum=options.get("curriculum", 0),
        guard=options.get("guard", False),
        antibloat=not options["no_antibloat"],
        slot_gp=slot,
        full_gp=full,
    )


def reproducing_command(options: dict[str, Any], levels: list[str], output: str) -> str:
    """The command that reproduces this result (options that cannot change it left out)."""
    words = ["btc", "learn", *levels, "-o", output]
    defaults = {
        "method": "greedy",
        "tau": 10,
        "population": None,
        "generations": None,
        "selection": "rank",
        "p_c": 0.5,
        "stall_ticks": DEFAULT_STALL_TICKS,
        "max_rules": 0,
        "min_gain": 0.002,
        "curriculum": 0,
        "guard": False,
        "no_antibloat": False,
    }
    words += ["--seed", str(options["seed"])]
    for key, default in defaults.items():
        value = options[key]
        if value == default:
            continue
        flag = "--" + key.replace("_", "-")
        words += [flag] if isinstance(value, bool) else [flag, str(value)]
    for part in options.get("budget") or []:
        words += ["--budget", part]
    for spec in options.get("validate_args") or []:
        words += ["--validate", spec]
    if options.get("demo"):
        words += ["--demo", *options["demo"]]
    return shlex.join(words)


# -- progress and log -------------------------------------------------------------------------


class Progress:
    """The live progress line on stderr, and the --log file."""

    def __init__(self, stream: TextIO | None, log: TextIO | None) -> None:
        self.stream = stream
        self.log = log
        self.tty = bool(stream is not None and getattr(stream, "isatty", lambda: False)())
        self._last = -1e9
        self._width = 0

    def __call__(self, event: dict[str, Any]) -> None:
        if self.log is not None:
            self.log.write(json.dumps(event, sort_keys=True) + "\n")
        if self.stream is None:
            return
        now = event["elapsed"]
        if now - self._last < (0.1 if self.tty else 2.0):
            return
        self._last = now
        self.show(event)

    def show(self, event: dict[str, Any]) -> None:
        if self.stream is None:
            return
        line = (
            f"{event['phase']:<16} gen {event['generation']:>3}  best {event['best']:.4f}  "
            f"episodes {event['episodes']}  hits {event['cache_hits']}  "
            f"{event['elapsed']:.1f}s"
        )
        if self.tty:
            self.stream.write("\r" + line.ljust(self._width))
            self._width = len(line)
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def done(self) -> None:
        if self.stream is not None and self.tty and self._width:
            self.stream.write("\n")
            self.stream.flush()


# -- output ------------------------------------------------------------------------------------


def render_output(
    tree: Node,
    result: Result | None,
    *,
    command: str,
    seed: int,
    levels: list[str],
    per_level: list[float],
    won: list[bool],
    evaluator: Evaluator,
    size_before: int,
    size_after: int,
    timing: bool,
    note: str = "",
    method: str = "greedy",
    validation: tuple[list[str], list[Any], Evaluator] | None = None,
    demo_lines: list[str] = (),
) -> str:
    """The .bt file: the header comment block, then the formatted module.  Every figure in
    it is of the tree written below it."""
    from btc.stdlib.learner.fitness import module_importing

    import btc

    how = "the pure-GP baseline" if method == "gp" else "greedy + GP learner"
    lines = [f"# Learned by `btc learn` ({how}, docs/learning.md)."]
    if note:
        lines.append(f"# NOTE: {note}")
    lines.append(f"# command: {command}")
    lines.append(f"# seed: {seed}")
    lines.append(f"# levels: {' '.join(levels) if len(levels) <= 20 else f'{len(levels)} levels'}")
    _level_lines(lines, "fitness", levels, per_level, won)
    lines.append(f"# training: won {sum(won)} of {len(won)} levels")
    if validation is not None:
        names, held, validator = validation
        _level_lines(
            lines, "validation fitness", names, [o.fitness for o in held], [o.won for o in held]
        )
        lines.append(
            f"# validation: won {sum(o.won for o in held)} of {len(held)} levels "
            f"({validator.episodes} episodes)"
        )
    lines.extend(demo_lines)
    lines.append(
        f"# episodes: {evaluator.episodes} (cache hits {evaluator.cache_hits}, "
        f"ticks simulated {evaluator.ticks})"
    )
    if timing:
        lines.append(f"# wall time: {evaluator.elapsed:.1f} s")
    lines.append(f"# tree size: {size_before} nodes before anti-bloat, {size_after} after")
    if result is not None:
        lines.append(f"# rules added: {result.rules}; stopped: {result.stopped_by}")
        for where in result.stuck:
            lines.append(f"# stuck: {where}")
    # A path with an undecodable byte (the surrogate \udcff in Python) is written escaped:
    # the file is UTF-8 text (issue 21).
    header = "\n".join(lines).encode("utf-8", "backslashreplace").decode("utf-8")
    return header + "\n\n" + btc.format(module_importing(tree))


def _level_lines(
    lines: list[str], label: str, names: list[str], fitness: list[float], won: list[bool]
) -> None:
    """One header line per level (only the lost ones past 20 levels)."""
    many = len(names) > 20
    for path, f, w in zip(names, fitness, won, strict=True):
        if many and w:
            continue
        lines.append(f"# {label}: {f:.6f} on {path}{' (completed)' if w else ''}")


def learner_event(learner: Learner) -> dict[str, Any]:
    ev = learner.evaluator
    return {
        "phase": "done",
        "rule": learner.rule,
        "generation": 0,
        "best": learner.best_fitness,
        "episodes": ev.episodes,
        "cache_hits": ev.cache_hits,
        "elapsed": ev.elapsed,
    }


# -- demonstrations ----------------------------------------------------------------------------


def load_demos(paths: list[str], referrer: str | None = None) -> list[Any]:
    """The demo files ``paths``; named by the file ``referrer`` (a checkpoint), their errors
    quote them only as :func:`btc.files.quote_refusal` allows (a ``.jsonl`` file inside the
    checkpoint's folder): a checkpoint naming a JSON credentials file prints none of it."""
    from btc.stdlib.platformer.demo import load_demo

    demos = []
    for path in paths:
        try:
            demos.append(load_demo(path))
        except BTError as e:
            if referrer is None:
                raise
            folder = os.path.dirname(os.path.abspath(referrer))
            raise refused_quote(
                e, path, "not a valid demo file", within=folder, kinds=(".jsonl",)
            ) from None
    return demos


def demo_level(demo: Any) -> str:
    """The level spec a demo was played on (``path`` or ``GEN.yaml@seed``)."""
    path = demo.resolved_level_path()
    relative = os.path.relpath(path)
    if not relative.startswith(".."):
        path = relative  # as a user in this folder would type it
    spec = path if demo.seed is None else f"{path}@{demo.seed}"
    check_referenced_levels([spec], demo.path)
    return spec


def check_referenced_levels(specs: list[str], referrer: str | os.PathLike) -> None:
    """Load (and so validate) levels that the file ``referrer`` names (a demo's ``level.path``,
    a checkpoint's levels), before anything else reads them: their errors quote them only as
    :func:`btc.files.quote_refusal` allows for a file reached from ``referrer``'s folder (a
    ``../../etc/passwd`` is named at its line and column, its text not shown)."""
    from btc.stdlib.platformer.levels import load_spec

    folder = os.path.dirname(os.path.abspath(os.fspath(referrer)))
    for spec in dict.fromkeys(specs):
        load_spec(spec, within=folder)


def examples_of(demos: list[Any], task: PlatformerTask) -> list[Example]:
    """Every demonstrated tick, checked against the training levels' receptive field."""
    from btc.stdlib.platformer.demo import condition_names

    names = condition_names(task.levels[0].radius)
    out: list[Example] = []
    for demo in demos:
        if tuple(demo.conditions) != names:
            raise LearnError(
                f"the demo's conditions are the receptive field of radius {demo.radius}; the "
                f"training levels have radius {task.levels[0].radius}",
                filename=demo.path,
                line=1,
            )
        out.extend(Example(m, k) for m, k in zip(demo.masks, demo.keys, strict=True))
    if not out:
        raise LearnError("the demonstrations hold no ticks", key="--demo")
    return out


def written_imitation(tree: Node, examples: list[Example], task: PlatformerTask) -> list[str]:
    if not examples:
        return []
    return [
        f"# imitation: the tree written {_percent(accuracy(tree, examples, task.conditions()))}"
    ]


def _percent(imitation: Imitation) -> str:
    keys = ", ".join(f"{k} {v:.1%}" for k, v in imitation.per_key.items())
    return f"presses exactly the demonstrated keys on {imitation.exact:.1%} of ticks ({keys})"


def demo_header(
    demos: list[Any], imitation: Imitation, tried: list[tuple[tuple[int, int], int, float, float]]
) -> list[str]:
    agents = sorted({d.agent for d in demos})
    lines = [
        f"# demonstrations: {len(demos)} file(s), {imitation.ticks} ticks, agent "
        f"{', '.join(agents)}"
    ]
    for (terms, literals), nodes, exact, score in tried:
        lines.append(
            f"# imitation tried: {terms} term(s) of {literals} literal(s) per key: {nodes} "
            f"nodes, {exact:.1%} of ticks, fitness {score:.6f}"
        )
    lines.append(
        f"# imitation: the start tree ({ast.size(imitation.tree)} nodes) {_percent(imitation)}"
    )
    return lines
