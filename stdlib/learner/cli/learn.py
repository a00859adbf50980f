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
import os
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from btc import ast
from btc.cli.common import ExitCode, note, write_stdout
from btc.files import check_writable, write_atomic

from .. import checkpoint
from ..cluster import CONNECT_TIMEOUT
from ..fitness import DEFAULT_STALL_TICKS, Budget, Evaluator, Outcome
from ..gp_search import SELECTIONS
from ..imitation import dagger, dagger_lines, imitate, relabel
from ..learner import Learner, Result, Settings
from ..session import (
    DEFAULT_BUDGET_EPISODES,
    MISSING,
    SETTING_KEYS,
    LearnError,
    Progress,
    ReplayingEvaluator,
    check_referenced_levels,
    checkpoint_settings,
    default_level,
    demo_header,
    demo_level,
    examples_of,
    file_places,
    learner_event,
    load_demos,
    locked,
    parse_budget,
    render_output,
    reproducing_command,
    resumed_settings,
    settings_of,
    spec_path,
    written_imitation,
)

if TYPE_CHECKING:
    from btc.stdlib.platformer.task import PlatformerTask

__all__ = ["configure", "execute"]

#: Seconds between checkpoints (--checkpoint-every).
DEFAULT_CHECKPOINT_EVERY = 30.0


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


def _perception(text: str) -> str:
    """An argparse type: a perception's name (levels.parse_perception), made canonical."""
    from btc.stdlib.platformer.levels import parse_perception, perception_name

    try:
        return perception_name(*parse_perception(text))
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


_positive_int = _whole(1)
_count = _whole(0)
_probability = _fraction(True)
_gain = _fraction(False)


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "levels",
        nargs="*",
        metavar="LEVEL",
        help="level files (.yaml or framework .txt), globs, or GEN.yaml@SEEDS (a generator "
        "level with each seed, e.g. gen.yaml@100-149); one tree is learned for all of them "
        "(default: the level of the project settings, btc.toml or [tool.btc], else "
        "examples/testbed1.yaml)",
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
        "--batch",
        type=_count,
        default=0,
        metavar="B",
        help="search each rule on B training levels drawn at random (seeded), drawn anew "
        "after every rule and when the search on them is stuck; for hundreds of levels "
        "(default 0: all levels at once)",
    )
    parser.add_argument(
        "--demo",
        action="append",
        metavar="DEMO.jsonl",
        help="learn from a demonstration (btc play --record; repeat --demo for each file): "
        "start from a tree that imitates them, one subtree per key, then refine it on fitness; "
        "without LEVEL the demos' levels are the training levels",
    )
    parser.add_argument(
        "--dagger",
        type=_count,
        default=0,
        metavar="ROUNDS",
        help="with --demo: ROUNDS times, play the imitation tree on the training levels, label "
        "the states it visits with the planning agent's keys and induce again (DAgger; "
        "default 0)",
    )
    parser.add_argument(
        "--perception",
        type=_perception,
        default=None,
        metavar="NAME",
        help="the conditions the tree sees: paper (the paper's 5x5 field, 52 conditions), "
        "field3, field4 (wider fields), derived (gap_ahead, wall_ahead, enemy_ahead, ...) or "
        "derived+paper (default: the levels' own, 'observation:' in their files; paper)",
    )
    parser.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="OUT.bt",
        help="the tree file, or '-' for standard output (progress stays on stderr)",
    )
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
    parser.add_argument("--population", type=_whole(2), default=None, help="GP population size")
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
        help="continue the run saved in this checkpoint, killed or finished, from any folder "
        "(its levels and settings are used; a different one given too is refused)",
    )
    parser.add_argument(
        "--no-timing",
        action="store_true",
        help="leave the wall time out of the output header (byte-reproducible files)",
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress line")


def execute(args: argparse.Namespace) -> int:
    """``btc learn`` in named steps, as black's and ruff's ``main`` are: settle what to learn
    and check every level and output before any work (a bad path costs no run), build the
    session, learn (checkpoints on the way, Ctrl-C writing the best tree so far), write the
    tree atomically, report."""
    from btc.stdlib.platformer import slow_engine_note

    with _locked_outputs(args):
        plan = _plan(args)
        task, held_out = _tasks(plan)
        slow = slow_engine_note()  # issue 22: the source tree's engine, said once
        if slow is not None:
            note(slow)
        command = _check_outputs(args, plan)
        if plan.finished and not args.quiet:
            note(f"{args.resume}: the run had finished; its tree is written again")
        session = _Session(args, plan, task, held_out, command)
        try:
            with (
                session.resources,
                session.evaluator,
                session.validator or contextlib.nullcontext(),
            ):
                result = _learn(session)
                if result is None:
                    return ExitCode.INTERRUPTED
                written = _write_output(session, result)
        finally:
            session.close()
        return _report(args, session, written)


def _locked_outputs(args: argparse.Namespace) -> contextlib.AbstractContextManager[None]:
    """Check that the files the run writes (``-o``, ``--checkpoint``, ``--log``) can be
    written and are three files (none of them the checkpoint resumed, unless it is the one
    ``--checkpoint`` goes on writing), then hold their locks (session.locked): a second run writing
    one of them is refused now, not the last writer winning."""
    paths = [path for path in (args.output, args.checkpoint, args.log) if path and path != "-"]
    for path in paths:
        check_writable(path)
    seen: dict[str, str] = {}
    for flag, path in (("-o", args.output), ("--checkpoint", args.checkpoint), ("--log", args.log)):
        if not path or path == "-":
            continue
        real = os.path.realpath(path)
        if real in seen:
            raise LearnError(f"{seen[real]} and {flag} name the same file", filename=path)
        seen[real] = flag
    resumed = os.path.realpath(args.resume) if args.resume else None
    if resumed in seen and seen[resumed] != "--checkpoint":
        raise LearnError(
            f"{seen[resumed]} would overwrite the checkpoint --resume reads", filename=args.resume
        )
    return locked(paths)


@dataclass
class _Plan:
    """What to learn: from the command line, or from the checkpoint of ``--resume``."""

    #: the settings (SETTING_KEYS, budget, validation and demo files, the level words given)
    options: dict[str, Any]
    #: the levels as the first run named them (the header's), and as they are loaded now
    levels: list[str]
    validation: list[str]
    demos: list[Any]
    budget: Budget
    settings: Settings
    #: each file the levels and demos name -> its absolute path (kept in a checkpoint)
    files: dict[str, str] = field(default_factory=dict)
    #: what a resumed run had already played, and for how long, and whether it had finished
    entries: list = field(default_factory=list)
    elapsed_offset: float = 0.0
    finished: bool = False
    #: the budget checks of the run resumed, and the ones that stopped it
    replay: tuple[int, list[int]] = (0, [])

    def located(self, specs: list[str]) -> list[str]:
        """``specs`` (levels or demos as named) where they are found now."""
        return self.located_in(self.files, specs)

    @staticmethod
    def located_in(files: dict[str, str], specs: list[str]) -> list[str]:
        out = []
        for spec in specs:
            path, seed = spec_path(spec)
            out.append(files.get(path, path) + seed)
        return out


def _settings_levels(seeds: str | None) -> list[str]:
    """The ``level`` of the project settings of the working folder (docs/cli.md, "Project
    settings"), as ``LEVEL`` would give it; none without settings or without the key."""
    from btc.stdlib.platformer.levels import expand_levels

    from btc.settings import find_settings

    settings = find_settings(".")
    if settings.level is None:
        return []
    name, at, spec = (
        settings.level.rpartition("@") if "@" in settings.level else (settings.level, "", "")
    )
    return expand_levels([os.path.relpath(name) + at + spec], seeds)


def _plan(args: argparse.Namespace) -> _Plan:
    """The settings and levels of the run, the demonstrations read (each checked against the
    map it was recorded on when that map is learned on), the budget parsed."""
    from btc.stdlib.platformer.levels import expand_levels

    options = {key: getattr(args, key) for key in SETTING_KEYS}
    options["budget"] = args.budget
    levels = expand_levels(list(args.levels), args.seeds)
    validation = expand_levels(list(args.validate or []), None, key="--validate")
    options["validate"] = validation
    options["validate_args"] = list(args.validate or [])
    options["level_args"] = [*args.levels, *(["--seeds", args.seeds] if args.seeds else [])]
    options["demo"] = list(args.demo or [])
    entries: list = []
    elapsed_offset = 0.0
    finished = False
    replay: tuple[int, list[int]] = (0, [])
    files: dict[str, str] = {}
    if args.resume:
        saved, entries, elapsed_offset = checkpoint.load(args.resume)
        resumed = resumed_settings(saved, args.resume, _setting_check(args.resume))
        _refuse_other_settings(options, resumed.options)
        levels, validation, options = resumed.levels, resumed.validation, resumed.options
        files, finished = resumed.files, resumed.finished
        replay = (resumed.checks, resumed.stops)
        check_referenced_levels(_Plan.located_in(files, [*levels, *validation]), args.resume)
    demos = load_demos(_Plan.located_in(files, options["demo"]), referrer=args.resume)
    if options["dagger"] and not demos:
        raise LearnError("--dagger relabels the play of an imitation tree: it needs --demo",
                         key="--dagger")  # fmt: skip
    if demos and options["method"] == "gp":
        raise LearnError("--demo refines its imitation tree with the greedy learner; it does not "
                         "go with --method gp", key="--demo")  # fmt: skip
    if not levels and demos:
        levels = list(dict.fromkeys(demo_level(d) for d in demos))
        options["level_args"] = []
    if not levels:
        levels = _settings_levels(args.seeds) or [default_level()]
    if not args.resume:
        files = file_places([*levels, *validation, *options["demo"]])
    budget = parse_budget(options["budget"])
    try:
        settings = settings_of(options)
    except ValueError as e:
        raise LearnError(str(e)) from None
    plan = _Plan(options, levels, validation, demos, budget, settings, files)
    plan.entries, plan.elapsed_offset, plan.finished = entries, elapsed_offset, finished
    plan.replay = replay
    if args.resume:
        _check_demo_maps(demos, plan.located(levels))
    else:
        _check_demo_maps(demos, levels)
    return plan


def _check_demo_maps(demos: list[Any], levels: list[str]) -> None:
    """A demo whose level (file and seed) is one of the training levels must have been
    recorded on that map as it is now (its ``level.digest``, docs/demos.md): a DemoError
    naming the demo file and line 1 otherwise."""
    from btc.stdlib.platformer.levels import split_seed

    learned = set()
    for spec in levels:
        path, seed = split_seed(spec)
        learned.add((os.path.realpath(path), seed))
    for demo in demos:
        if (os.path.realpath(demo.resolved_level_path()), demo.seed) in learned:
            demo.level()  # loads the map and compares its digest


def _flag_actions() -> dict[str, argparse.Action]:
    """configure()'s flags by their setting (``dest``)."""
    parser = argparse.ArgumentParser(add_help=False)
    configure(parser)
    return {action.dest: action for action in parser._actions}


def _refuse_other_settings(given: dict[str, Any], saved: dict[str, Any]) -> None:
    """A setting given on the command line of ``--resume`` (other than its default) must be
    the checkpoint's: the resumed run uses the checkpoint's, and a silently ignored ``--budget``
    or level is a surprise.  A LearnError naming the flag otherwise."""
    actions = _flag_actions()
    for key in (*SETTING_KEYS, "budget", "level_args", "validate_args", "demo"):
        value = given[key]
        if key in actions and value == actions[key].default or value in (None, []):
            continue
        if value != saved[key]:
            flag = actions[key].option_strings[-1] if key in actions else {
                "level_args": "LEVEL", "validate_args": "--validate", "demo": "--demo"
            }[key]  # fmt: skip
            raise LearnError(
                f"--resume continues the checkpointed run with its own settings; {flag} "
                f"{_words(value)} is not the checkpoint's {_words(saved[key])} (leave it out)",
                key=flag,
            )


def _words(value: Any) -> str:
    if isinstance(value, list):
        return " ".join(value) if value else "(none)"
    return str(value).lower() if isinstance(value, bool) else str(value)


def _setting_check(filename: str) -> Callable[[str, Any], Any]:
    """``check(key, value)`` for session.resumed_settings: a setting read from a checkpoint
    passes through its flag's own check (the argparse type and choices configure() gives the
    flag), so a checkpoint can hold nothing the command line would refuse; a missing setting
    takes the flag's default."""
    actions = _flag_actions()

    def check(key: str, value: Any) -> Any:
        action = actions[key]
        if value is MISSING:
            return action.default
        flag = action.option_strings[-1]

        def refuse(why: str) -> checkpoint.CheckpointError:
            return checkpoint.CheckpointError(
                f"damaged checkpoint: setting {key!r} ({flag}) {why}", filename=filename, key=key
            )

        if action.nargs == 0:  # a store_true flag
            if not isinstance(value, bool):
                raise refuse(f"must be true or false, got {_shown(value)}")
            return value
        if value is None and action.default is None:
            return None
        if isinstance(value, bool) or not isinstance(value, int | float | str):
            raise refuse(f"has the wrong type: {_shown(value)}")
        text = repr(value) if isinstance(value, float) else str(value)
        try:
            parsed = action.type(text) if action.type is not None else text
        except (argparse.ArgumentTypeError, ValueError) as e:
            raise refuse(f"is refused: {e}") from None
        if action.choices is not None and parsed not in action.choices:
            raise refuse(f"must be one of {', '.join(map(str, action.choices))}, got {text!r}")
        if isinstance(parsed, str) != isinstance(value, str) or parsed != value:
            raise refuse(f"has the wrong type: {_shown(value)}")
        return parsed

    return check


def _shown(value: Any) -> str:
    import json

    text = json.dumps(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _saved_settings(
    plan: _Plan, path: str, *, finished: bool, evaluator: ReplayingEvaluator | None = None
) -> dict[str, Any]:
    """The settings a checkpoint at ``path`` keeps of the run ``plan`` (what ``--resume`` gives
    back to :func:`_plan`), with ``evaluator``'s budget checks."""
    return checkpoint_settings(
        levels=plan.levels,
        options=plan.options,
        files=plan.files,
        path=path,
        finished=finished,
        checks=evaluator.checks if evaluator is not None else 0,
        stops=evaluator.stops if evaluator is not None else [],
    )


def _tasks(plan: _Plan) -> tuple[PlatformerTask, PlatformerTask | None]:
    """The training task and the held-out one, every level loaded (and so validated) now: from
    where its files are now, named as the run was given them."""
    # The game's task, imported here: the learner's modules do not import the platformer
    from btc.stdlib.platformer.task import PlatformerTask

    stall = plan.options["stall_ticks"]
    seen = plan.options["perception"]
    task = PlatformerTask(
        plan.located(plan.levels), stall_ticks=stall, names=plan.levels, perception=seen
    )
    perceptions = {level.perception for level in task.levels}
    if len(perceptions) > 1:  # one tree, one set of conditions
        raise LearnError(
            f"the training levels are observed with different perceptions "
            f"({', '.join(sorted(perceptions))}); give --perception NAME for all of them",
            key="--perception",
        )
    held_out = (
        PlatformerTask(
            plan.located(plan.validation),
            stall_ticks=stall,
            names=plan.validation,
            perception=seen,
        )
        if plan.validation
        else None
    )
    if held_out is not None:
        _ = held_out.levels
    return task, held_out


def _check_outputs(args: argparse.Namespace, plan: _Plan) -> str:
    """Refuse what cannot run or be written before learning starts (no run is lost to a bad
    path); the command that reproduces the run, for the output's header."""
    if args.cluster and args.workers:
        raise LearnError("--workers and --cluster exclude each other (local:N sets the workers)")
    if not args.cluster_timeout > 0:
        raise LearnError("--cluster-timeout must be a positive number of seconds")
    options = plan.options
    level_words = options["level_args"] if plan.demos else options["level_args"] or plan.levels
    return reproducing_command(options, level_words, args.output)


class _Session:
    """What a run holds open and works with: the log and the progress line, the cluster, the
    evaluators (training, held-out), the learner, the demonstrations' examples, and when the
    last checkpoint was written (every ``--checkpoint-every`` seconds of evaluation)."""

    def __init__(
        self,
        args: argparse.Namespace,
        plan: _Plan,
        task: PlatformerTask,
        held_out: PlatformerTask | None,
        command: str,
    ) -> None:
        self.args, self.plan, self.task, self.command = args, plan, task, command
        try:
            self.log = open(args.log, "w", encoding="utf-8") if args.log else None  # noqa: SIM115
        except OSError as e:
            raise LearnError(
                f"cannot write the log: {e.strerror or e}", filename=args.log
            ) from None
        self.progress = Progress(None if args.quiet else sys.stderr, self.log, plan.budget)
        self.resources = contextlib.ExitStack()
        backends: list[Any] = [None, None]
        if args.cluster:
            from ..cluster import Cluster

            try:
                cluster = self.resources.enter_context(
                    Cluster(args.cluster, timeout=args.cluster_timeout)
                )
            except BaseException:
                self.close()
                raise
            backends = [cluster.backend(task), cluster.backend(held_out) if held_out else None]
        workers = args.workers or os.cpu_count() or 1
        self.evaluator = ReplayingEvaluator(
            task,
            workers=workers,
            budget=plan.budget,
            elapsed_offset=plan.elapsed_offset,
            backend=backends[0],
        )
        self.evaluator.preload(plan.entries)
        self.evaluator.replay(*plan.replay)
        self.validator = (
            Evaluator(held_out, workers=workers, backend=backends[1])
            if held_out is not None
            else None
        )
        validator = self.validator
        self.learner = Learner(
            self.evaluator,
            plan.settings,
            observer=self.observe,
            validate=(lambda tree: validator.fitness([tree])[0]) if validator is not None else None,
        )
        self.examples = examples_of(plan.demos, task) if plan.demos else []
        #: the output header's lines on the demonstrations (set by imitation)
        self.demo_lines: list[str] = []
        self.last_checkpoint = self.evaluator.elapsed

    def observe(self, event: dict[str, Any]) -> None:
        self.progress(event)
        every = self.args.checkpoint_every
        if self.args.checkpoint and event["elapsed"] - self.last_checkpoint >= every:
            self.save_checkpoint()

    def save_checkpoint(self, *, finished: bool = False) -> None:
        path = self.args.checkpoint
        if path:
            checkpoint.save(
                path,
                settings=_saved_settings(
                    self.plan, path, finished=finished, evaluator=self.evaluator
                ),
                entries=self.evaluator.entries(),
                elapsed=self.evaluator.elapsed,
            )
            self.last_checkpoint = self.evaluator.elapsed

    def output_text(
        self,
        tree: ast.Node,
        result: Result | None,
        outcomes: list[Outcome],
        *,
        size_before: int,
        **details: Any,
    ) -> str:
        """The output file of ``tree`` (session.render_output) with this run's command, seed,
        levels, method and timing, and ``outcomes``, its episodes on the training levels;
        ``details`` are render_output's optional parts (validation, demo lines, a note)."""
        return render_output(
            tree,
            result,
            command=self.command,
            seed=self.plan.options["seed"],
            levels=self.plan.levels,
            per_level=[o.fitness for o in outcomes],
            won=[o.won for o in outcomes],
            evaluator=self.evaluator,
            size_before=size_before,
            size_after=ast.size(tree),
            timing=not self.args.no_timing,
            method=self.plan.options["method"],
            perception=(self.task.levels[0].perception, len(self.task.conditions())),
            **details,
        )

    def close(self) -> None:
        if self.log is not None:
            self.log.close()


def _learn(session: _Session) -> Result | None:
    """Imitate the demonstrations (if any), then learn; the result, or None when Ctrl-C
    stopped the run (the best tree so far and a checkpoint are written then)."""
    learner, evaluator = session.learner, session.evaluator
    if session.examples:
        learner.phase = "imitation"
        task = session.task
        rounds = session.plan.options["dagger"]
        fitness = lambda trees: learner.evaluate(trees, enforce_budget=False)  # noqa: E731
        if rounds:
            start, imitation, tried, history = dagger(
                session.examples,
                task.conditions(),
                task.actions(),
                fitness,
                lambda tree: relabel(tree, task.levels, stall_ticks=task.stall_ticks),
                rounds,
            )
        else:
            start, imitation, tried = imitate(
                session.examples, task.conditions(), task.actions(), fitness
            )
            history = []
        learner.start = start
        session.demo_lines = demo_header(session.plan.demos, imitation, tried)
        session.demo_lines += dagger_lines(history)
    try:
        result = learner.run()
    except KeyboardInterrupt:
        # The best tree is played here: Ctrl-C may be the way out of a lost cluster.
        evaluator.backend = None
        session.progress.done()
        _write_best(session)
        session.save_checkpoint()
        note(f"interrupted; best tree so far written to {_shown(session.args.output)}")
        return None
    session.save_checkpoint(finished=True)
    return result


@dataclass
class _Written:
    """The tree written and how it plays: on the training levels, and held out."""

    tree: ast.Node
    result: Result
    outcomes: list[Outcome]
    held: list[Outcome] | None
    size: int


def _write_output(session: _Session, result: Result) -> _Written:
    """Play the learned tree once more for the header's figures and write the file
    atomically."""
    args, plan, evaluator = session.args, session.plan, session.evaluator
    validator = session.validator
    tree = result.tree if result.tree is not None else session.task.actions()[0]
    outcomes = evaluator.outcomes([tree], enforce_budget=False)[0]
    held = validator.outcomes([tree])[0] if validator is not None else None
    session.progress.show(learner_event(session.learner))  # the same counts as the header's
    session.progress.done()
    size = ast.size(tree)
    text = session.output_text(
        tree,
        result,
        outcomes,
        size_before=result.size_before if result.tree is not None else size,
        validation=(plan.validation, held, validator) if held is not None else None,
        demo_lines=session.demo_lines + written_imitation(tree, session.examples, session.task),
    )
    _write(args.output, text)
    return _Written(tree, result, outcomes, held, size)


def _write(output: str, text: str) -> None:
    """The learned file, written atomically, or to standard output for ``-o -``."""
    if output == "-":
        write_stdout(text)
    else:
        write_atomic(output, text)


def _shown(output: str) -> str:
    return "standard output" if output == "-" else output


def _report(args: argparse.Namespace, session: _Session, written: _Written) -> int:
    """The summary line (unless ``--quiet``) and the exit code: 0 when every training level
    is won (fitness 1), else 1."""
    result, outcomes, held = written.result, written.outcomes, written.held
    wins = sum(o.won for o in outcomes)
    shown = result.per_level if len(result.per_level) <= 8 else []
    summary = f" ({', '.join(f'{f:.4f}' for f in shown)})" if shown else ""
    if not args.quiet:
        line = (
            f"fitness {result.fitness:.4f}{summary}; won {wins} of {len(outcomes)} training levels"
        )
        if held is not None:
            line += f", {sum(o.won for o in held)} of {len(held)} validation levels"
        episodes = session.evaluator.episodes
        note(f"{line}; {episodes} episodes; {written.size} nodes; wrote {_shown(args.output)}")
        for text_line in result.stuck:
            note(f"stuck on {text_line}")
    return ExitCode.OK if result.fitness >= 1.0 else ExitCode.PROBLEMS


def _write_best(session: _Session) -> None:
    """The output of an interrupted run: the best tree so far, before anti-bloat."""
    args, evaluator = session.args, session.evaluator
    learner = session.learner
    tree = learner.best if learner.best is not None else evaluator.task.actions()[0]
    outcomes = evaluator.outcomes([tree], enforce_budget=False)[0]
    text = session.output_text(
        tree,
        None,
        outcomes,
        size_before=ast.size(tree),
        note="interrupted: the best tree so far, before anti-bloat",
    )
    _write(args.output, text)
