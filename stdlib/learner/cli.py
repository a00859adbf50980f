"""``btc learn``: learn a tree from play and write it as readable source.

    btc learn examples/testbed1.yaml -o mario.bt --seed 3
    btc learn a.yaml b.yaml c.yaml -o all.bt --budget 20000 --budget 10m
    btc learn --resume run.ckpt -o mario.bt

Progress goes to stderr (one line, rewritten in place on a terminal).  The output starts with a
comment block (command, seed, levels, fitness per level, episodes, wall time, tree size before
and after anti-bloat) and is written atomically.  Ctrl-C writes the best tree so far and exits
130.  docs/learning.md is the user documentation.
"""

from __future__ import annotations

import argparse
import contextlib
import glob
import json
import os
import shlex
import sys
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from btc import ast
from btc.ast import Node
from btc.errors import BTError
from btc.files import check_writable, write_atomic

from . import checkpoint
from .cluster import CONNECT_TIMEOUT
from .fitness import DEFAULT_STALL_TICKS, Budget, Evaluator
from .gp_search import SELECTIONS, GPSettings
from .imitation import Example, Imitation, accuracy, imitate
from .learner import Learner, Result, Settings

if TYPE_CHECKING:
    from btc.stdlib.platformer.task import PlatformerTask

__all__ = ["configure", "execute", "parse_budget", "default_level"]

#: Episodes allowed when no --budget is given.
DEFAULT_BUDGET_EPISODES = 20_000
#: Seconds between checkpoints (--checkpoint-every).
DEFAULT_CHECKPOINT_EVERY = 30.0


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


def _whole(low: int) -> Callable[[str], int]:
    """An argparse type: a whole number of at least ``low``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < low:
            raise argparse.ArgumentTypeError(f"expected at least {low}, got {value}")
        return value

    return parse


def _fraction(low_open: bool) -> Callable[[str], float]:
    """An argparse type: a number in (0, 1] (``low_open``) or in [0, 1)."""
    shown = "(0, 1]" if low_open else "[0, 1)"

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not (0 < value <= 1 if low_open else 0 <= value < 1):
            raise argparse.ArgumentTypeError(f"expected a number in {shown}, got {value}")
        return value

    return parse


_positive_int = _whole(1)
_count = _whole(0)
_probability = _fraction(True)
_gain = _fraction(False)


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


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "levels",
        nargs="*",
        metavar="LEVEL",
        help="level files (.yaml or framework .txt), globs, or GEN.yaml@SEEDS (a generator "
        "level with each seed, e.g. gen.yaml@100-149); one tree is learned for all of them "
        "(default: examples/testbed1.yaml)",
    )
    parser.add_argument(
        "--seeds",
        metavar="SEEDS",
        help="generator seeds (100-149, 1,3,5) for every LEVEL .yaml given without @SEEDS",
    )
    parser.add_argument(
        "--validate",
        action="append",
        metavar="LEVEL",
        help="held-out validation levels (same forms as LEVEL; may be repeated): every tree "
        "the learner adopts is played there and the one best on validation is written",
    )
    parser.add_argument(
        "--guard",
        action="store_true",
        help="with --validate: a new rule must not lower the validation fitness either",
    )
    parser.add_argument(
        "--curriculum",
        type=_count,
        default=0,
        metavar="K",
        help="start with the K easiest levels and add K more whenever those are won or the "
        "search on them is stuck (default 0: all levels at once)",
    )
    parser.add_argument(
        "--demo",
        action="extend",
        nargs="+",
        metavar="DEMO.jsonl",
        help="learn from demonstrations (btc play --record; one or more files, give LEVELs "
        "before --demo): start from a "
        "tree that imitates them, one subtree per key, then refine it on fitness; without "
        "LEVEL the demos' levels are the training levels",
    )
    parser.add_argument("-o", "--output", required=True, metavar="OUT.bt", help="the tree file")
    parser.add_argument(
        "--method",
        choices=("greedy", "gp"),
        default="greedy",
        help="the paper's greedy + GP learner (default) or the pure-GP baseline",
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    parser.add_argument(
        "--budget",
        action="append",
        metavar="N|Ts",
        help="stop after N episodes and/or T seconds (90s, 10m); may be repeated "
        f"(default {DEFAULT_BUDGET_EPISODES} episodes)",
    )
    parser.add_argument(
        "--tau", type=_positive_int, default=10, help="the τ window in ticks (default 10)"
    )
    parser.add_argument("--population", type=_positive_int, default=None, help="GP population size")
    parser.add_argument(
        "--generations", type=_positive_int, default=None, help="GP generations per search"
    )
    parser.add_argument(
        "--selection", choices=SELECTIONS, default="rank", help="GP selection (default rank)"
    )
    parser.add_argument(
        "--p-c", type=_probability, default=0.5, help="P_c of rank selection (default 0.5)"
    )
    parser.add_argument(
        "--stall-ticks",
        type=_positive_int,
        default=DEFAULT_STALL_TICKS,
        help=f"end an episode after this many ticks without progress (default "
        f"{DEFAULT_STALL_TICKS})",
    )
    parser.add_argument(
        "--max-rules",
        type=_count,
        default=0,
        help="most rules to add (default 0: no limit; learning stops on success or the budget)",
    )
    parser.add_argument(
        "--min-gain",
        type=_gain,
        default=0.002,
        help="smallest fitness gain a new rule must bring to be kept (default 0.002)",
    )
    parser.add_argument("--no-antibloat", action="store_true", help="skip the anti-bloat pass")
    parser.add_argument(
        "--workers",
        type=_positive_int,
        default=None,
        help="parallel evaluation processes (default: all cores); never changes the result",
    )
    parser.add_argument(
        "--cluster",
        metavar="ADDRESS",
        help="evaluate on a Dask cluster instead: tcp://HOST:PORT or tls://HOST:PORT of its "
        "scheduler, or local:N for N local worker processes (needs btc[cluster]); never "
        "changes the result",
    )
    parser.add_argument(
        "--cluster-timeout",
        type=float,
        default=CONNECT_TIMEOUT,
        metavar="SECONDS",
        help=f"give up on an unreachable scheduler after this long (default {CONNECT_TIMEOUT:g})",
    )
    parser.add_argument("--log", metavar="RUN.jsonl", help="one JSON object per evaluation batch")
    parser.add_argument("--checkpoint", metavar="FILE", help="write a checkpoint every so often")
    parser.add_argument(
        "--checkpoint-every",
        type=float,
        default=DEFAULT_CHECKPOINT_EVERY,
        metavar="SECONDS",
        help=f"seconds between checkpoints (default {DEFAULT_CHECKPOINT_EVERY:g})",
    )
    parser.add_argument(
        "--resume",
        metavar="FILE",
        help="continue the run saved in this checkpoint (its levels and settings are used)",
    )
    parser.add_argument(
        "--no-timing",
        action="store_true",
        help="leave the wall time out of the output header (byte-reproducible files)",
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress line")


# -- settings <-> checkpoint ------------------------------------------------------------------

_SETTING_KEYS = (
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


def _check_types(saved: dict[str, Any], fresh: dict[str, Any], filename: str) -> None:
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


def _settings_of(options: dict[str, Any]) -> Settings:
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


def _command(options: dict[str, Any], levels: list[str], output: str) -> str:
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
    from btc.stdlib.learner.fitness import as_module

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
    return "\n".join(lines) + "\n\n" + btc.format(as_module(tree))


def _level_lines(
    lines: list[str], label: str, names: list[str], fitness: list[float], won: list[bool]
) -> None:
    """One header line per level (only the lost ones past 20 levels)."""
    many = len(names) > 20
    for path, f, w in zip(names, fitness, won, strict=True):
        if many and w:
            continue
        lines.append(f"# {label}: {f:.6f} on {path}{' (completed)' if w else ''}")


def execute(args: argparse.Namespace) -> int:
    options = {key: getattr(args, key) for key in _SETTING_KEYS}
    options["budget"] = args.budget
    levels = expand_levels(list(args.levels), args.seeds)
    validation = expand_levels(list(args.validate or []), None, key="--validate")
    options["validate"] = validation
    options["validate_args"] = list(args.validate or [])
    options["level_args"] = [*args.levels, *(["--seeds", args.seeds] if args.seeds else [])]
    options["demo"] = list(args.demo or [])
    entries: list = []
    elapsed_offset = 0.0
    if args.resume:
        saved, entries, elapsed_offset = checkpoint.load(args.resume)
        from_command_line = options
        try:
            levels = list(saved["levels"])
            given = saved["options"]
            options = {key: given[key] for key in (*_SETTING_KEYS, "budget") if key in given}
            _check_types(options, from_command_line, args.resume)
            if not all(isinstance(level, str) for level in levels):
                raise TypeError("levels")
            options.setdefault("min_gain", 0.002)
            options.setdefault("curriculum", 0)
            options.setdefault("guard", False)
            validation = list(given.get("validate", []))
            options["validate"] = validation
            options["validate_args"] = list(given.get("validate_args", validation))
            options["level_args"] = list(given.get("level_args", levels))
            options["demo"] = list(given.get("demo", []))
        except (KeyError, TypeError):
            raise checkpoint.CheckpointError(
                "damaged checkpoint: no settings", filename=args.resume
            ) from None
    demos = _load_demos(options["demo"])
    if demos and options["method"] == "gp":
        raise LearnError("--demo refines its imitation tree with the greedy learner; it does not "
                         "go with --method gp", key="--demo")  # fmt: skip
    if not levels and demos:
        levels = list(dict.fromkeys(_demo_level(d) for d in demos))
        options["level_args"] = []
    if not levels:
        levels = [default_level()]
    budget = parse_budget(options["budget"])
    try:
        settings = _settings_of(options)
    except ValueError as e:
        raise LearnError(str(e)) from None
    # The game's task, imported here: the learner's modules do not import the platformer
    from btc.stdlib.platformer.task import PlatformerTask

    task = PlatformerTask(levels, stall_ticks=options["stall_ticks"])
    _ = task.levels  # load (and validate) every level before anything starts
    held_out = (
        PlatformerTask(validation, stall_ticks=options["stall_ticks"]) if validation else None
    )
    if held_out is not None:
        _ = held_out.levels
    if args.cluster and args.workers:
        raise LearnError("--workers and --cluster exclude each other (local:N sets the workers)")
    if not args.cluster_timeout > 0:
        raise LearnError("--cluster-timeout must be a positive number of seconds")
    workers = args.workers or os.cpu_count() or 1
    level_words = options["level_args"] if demos else options["level_args"] or levels
    command = _command(options, level_words, args.output)
    # Every output is checked before learning starts: no run is lost to a bad path.
    for path in (args.output, args.checkpoint, args.log):
        if path:
            check_writable(path)

    try:
        log = open(args.log, "w", encoding="utf-8") if args.log else None  # noqa: SIM115
    except OSError as e:
        raise LearnError(f"cannot write the log: {e.strerror or e}", filename=args.log) from None
    progress = Progress(None if args.quiet else sys.stderr, log)
    resources = contextlib.ExitStack()
    backends: list[Any] = [None, None]
    if args.cluster:
        from .cluster import Cluster

        try:
            cluster = resources.enter_context(Cluster(args.cluster, timeout=args.cluster_timeout))
        except BaseException:
            if log is not None:
                log.close()
            raise
        backends = [cluster.backend(task), cluster.backend(held_out) if held_out else None]
    evaluator = Evaluator(
        task, workers=workers, budget=budget, elapsed_offset=elapsed_offset, backend=backends[0]
    )
    evaluator.preload(entries)
    validator = (
        Evaluator(held_out, workers=workers, backend=backends[1]) if held_out is not None else None
    )
    learner = Learner(
        evaluator,
        settings,
        observer=progress,
        validate=(lambda tree: validator.fitness([tree])[0]) if validator is not None else None,
    )
    examples = _examples(demos, task) if demos else []
    last_checkpoint = [evaluator.elapsed]

    def save_checkpoint() -> None:
        if args.checkpoint:
            checkpoint.save(
                args.checkpoint,
                settings={"levels": levels, "options": options},
                entries=evaluator.entries(),
                elapsed=evaluator.elapsed,
            )
            last_checkpoint[0] = evaluator.elapsed

    def observe(event: dict[str, Any]) -> None:
        progress(event)
        if args.checkpoint and event["elapsed"] - last_checkpoint[0] >= args.checkpoint_every:
            save_checkpoint()

    learner.observer = observe
    try:
        with resources, evaluator, validator or contextlib.nullcontext():
            demo_lines: list[str] = []
            if examples:
                learner.phase = "imitation"
                start, imitation, tried = imitate(
                    examples,
                    task.conditions(),
                    task.actions(),
                    lambda trees: learner.evaluate(trees, enforce_budget=False),
                )
                learner.start = start
                demo_lines = _demo_header(demos, imitation, tried)
            try:
                result = learner.run()
            except KeyboardInterrupt:
                # The best tree is played here: Ctrl-C may be the way out of a lost cluster.
                evaluator.backend = None
                progress.done()
                _write_best(args, learner, evaluator, command, options, levels)
                save_checkpoint()
                print(
                    "btc learn: interrupted; best tree so far written to",
                    args.output,
                    file=sys.stderr,
                )
                return 130
            save_checkpoint()
            tree = result.tree if result.tree is not None else task.actions()[0]
            outcomes = evaluator.outcomes([tree], enforce_budget=False)[0]
            held = validator.outcomes([tree])[0] if validator is not None else None
            progress.show(learner_event(learner))  # the same counts as the header's
            progress.done()
            size = ast.size(tree)
            text = render_output(
                tree,
                result,
                command=command,
                seed=options["seed"],
                levels=levels,
                per_level=[o.fitness for o in outcomes],
                won=[o.won for o in outcomes],
                evaluator=evaluator,
                size_before=result.size_before if result.tree is not None else size,
                size_after=size,
                timing=not args.no_timing,
                method=options["method"],
                validation=(validation, held, validator) if held is not None else None,
                demo_lines=demo_lines + _written_imitation(tree, examples, task),
            )
            write_atomic(args.output, text)
    finally:
        if log is not None:
            log.close()
    wins = sum(o.won for o in outcomes)
    shown = result.per_level if len(result.per_level) <= 8 else []
    summary = f" ({', '.join(f'{f:.4f}' for f in shown)})" if shown else ""
    if not args.quiet:
        line = (
            f"btc learn: fitness {result.fitness:.4f}{summary}; won {wins} of {len(outcomes)}"
            f" training levels"
        )
        if held is not None:
            line += f", {sum(o.won for o in held)} of {len(held)} validation levels"
        print(
            f"{line}; {evaluator.episodes} episodes; {size} nodes; wrote {args.output}",
            file=sys.stderr,
        )
        for text_line in result.stuck:
            print(f"btc learn: stuck on {text_line}", file=sys.stderr)
    return 0 if result.fitness >= 1.0 else 1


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


def _write_best(args, learner: Learner, evaluator: Evaluator, command, options, levels) -> None:
    tree = learner.best if learner.best is not None else evaluator.task.actions()[0]
    outcomes = evaluator.outcomes([tree], enforce_budget=False)[0]
    size = ast.size(tree)
    text = render_output(
        tree,
        None,
        command=command,
        seed=options["seed"],
        levels=levels,
        per_level=[o.fitness for o in outcomes],
        won=[o.won for o in outcomes],
        evaluator=evaluator,
        size_before=size,
        size_after=size,
        timing=not args.no_timing,
        note="interrupted: the best tree so far, before anti-bloat",
        method=options["method"],
    )
    write_atomic(args.output, text)


# -- demonstrations ----------------------------------------------------------------------------


def _load_demos(paths: list[str]) -> list[Any]:
    from btc.stdlib.platformer.demo import load_demo

    return [load_demo(path) for path in paths]


def _demo_level(demo: Any) -> str:
    """The level spec a demo was played on (``path`` or ``GEN.yaml@seed``)."""
    path = demo.resolved_level_path()
    relative = os.path.relpath(path)
    if not relative.startswith(".."):
        path = relative  # as a user in this folder would type it
    return path if demo.seed is None else f"{path}@{demo.seed}"


def _examples(demos: list[Any], task: PlatformerTask) -> list[Example]:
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


def _written_imitation(tree: Node, examples: list[Example], task: PlatformerTask) -> list[str]:
    if not examples:
        return []
    return [
        f"# imitation: the tree written {_percent(accuracy(tree, examples, task.conditions()))}"
    ]


def _percent(imitation: Imitation) -> str:
    keys = ", ".join(f"{k} {v:.1%}" for k, v in imitation.per_key.items())
    return f"presses exactly the demonstrated keys on {imitation.exact:.1%} of ticks ({keys})"


def _demo_header(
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
