"""What a learning run needs around the learner: the levels and the budget it is given, the
settings it keeps in a checkpoint, its progress line and log, the header of the file it writes,
and the demonstrations it may start from.  ``btc learn`` (:mod:`btc.stdlib.learner.cli.learn`)
calls these; docs/learning.md is the user documentation.
"""

from __future__ import annotations

import contextlib
import json
import os
import shlex
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from btc import ast
from btc.ast import Node
from btc.errors import BTError
from btc.files import refused_quote

from . import checkpoint
from .fitness import DEFAULT_STALL_TICKS, Budget, BudgetSpent, Evaluator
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
    "SETTING_KEYS",
    "spec_path",
    "file_places",
    "checkpoint_settings",
    "Resumed",
    "resumed_settings",
    "ReplayingEvaluator",
    "MISSING",
    "locked",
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


# -- settings <-> checkpoint ------------------------------------------------------------------

#: The learner's settings from the command line that a checkpoint keeps under ``options``
#: (with ``budget``, ``validate``, ``validate_args``, ``level_args`` and ``demo``): everything
#: that determines the result.  The options of the invocation (``-o``, ``--workers``,
#: ``--cluster``, ``--log``, ``--checkpoint``, ``--no-timing``, ``-q``) are given anew.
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
    "batch",
    "guard",
    "no_antibloat",
    "dagger",
    "perception",
)


def spec_path(spec: str) -> tuple[str, str]:
    """``"gen.yaml@7"`` -> ``("gen.yaml", "@7")``; a plain path -> ``(path, "")`` (the
    platformer's ``split_seed`` rule)."""
    path, at, tail = spec.rpartition("@")
    if at and path and tail.lstrip("-").isdigit():
        return path, at + tail
    return spec, ""


def file_places(specs: list[str]) -> dict[str, str]:
    """Each file ``specs`` name (levels as ``path`` or ``path@seed``, demos) -> its absolute
    path: what a checkpoint stores so that a run resumes from any folder."""
    return {spec_path(s)[0]: os.path.abspath(spec_path(s)[0]) for s in specs}


def checkpoint_settings(
    *,
    levels: list[str],
    options: dict[str, Any],
    files: dict[str, str],
    path: str,
    finished: bool,
    checks: int = 0,
    stops: list[int] = (),
) -> dict[str, Any]:
    """A checkpoint's ``settings``: the levels and options as the first run was given them,
    ``files``, where each file they name is (absolute), ``checkpoint``, where the checkpoint
    was written (a file not found where ``files`` says is looked for at the same place
    relative to the checkpoint: a folder moved or copied with its checkpoint), whether the
    run had finished, and its budget checks so far and the ones that stopped it
    (:class:`ReplayingEvaluator`)."""
    return {
        "levels": list(levels),
        "options": options,
        "files": dict(files),
        "checkpoint": os.path.abspath(path),
        "finished": finished,
        "budget_checks": checks,
        "budget_stops": list(stops),
    }


@dataclass
class Resumed:
    """What a checkpoint's settings give back: the levels and validation levels as the first
    run named them (the header shows them), its options (each checked as its flag is), where
    each file named is found now, and whether the run had finished."""

    levels: list[str]
    validation: list[str]
    options: dict[str, Any]
    files: dict[str, str]
    finished: bool
    #: the budget checks the run had made, and the ones that stopped it (ReplayingEvaluator)
    checks: int = 0
    stops: list[int] = field(default_factory=list)


def resumed_settings(
    saved: dict[str, Any],
    filename: str,
    check: Callable[[str, Any], Any],
) -> Resumed:
    """The settings of the run a checkpoint saved, every one checked: ``check(key, value)`` is
    the command line's own check of the flag of ``key`` (it returns the value, or raises a
    CheckpointError); a key the checkpoint does not have takes the flag's default (the
    checkpoints of older versions)."""

    def damaged(message: str, key: str | None = None) -> checkpoint.CheckpointError:
        return checkpoint.CheckpointError(
            f"damaged checkpoint: {message}", filename=filename, key=key
        )

    given = saved.get("options")
    levels = saved.get("levels")
    if not isinstance(given, dict) or not isinstance(levels, list):
        raise damaged("no settings")
    options = {key: check(key, given[key] if key in given else MISSING) for key in SETTING_KEYS}
    budget = given.get("budget")
    if budget is not None:
        if not _strings(budget):
            raise damaged("setting 'budget' must be a list of --budget values", "budget")
        try:
            parse_budget(budget)
        except LearnError as e:
            raise damaged(f"setting 'budget': {e.message}", "budget") from None
    options["budget"] = budget
    if not _strings(levels) or not levels:
        raise damaged("setting 'levels' must be a list of level paths", "levels")
    for key, default in (
        ("validate", []),
        ("validate_args", given.get("validate", [])),
        ("level_args", levels),
        ("demo", []),
    ):
        value = given.get(key, default)
        if not _strings(value):
            raise damaged(f"setting {key!r} must be a list of strings", key)
        options[key] = list(value)
    finished = saved.get("finished", False)
    if not isinstance(finished, bool):
        raise damaged("'finished' must be true or false", "finished")
    checks, stops = saved.get("budget_checks", 0), saved.get("budget_stops", [])
    if not _whole(checks) or not isinstance(stops, list) or not all(map(_whole, stops)):
        raise damaged("'budget_checks' must be a count and 'budget_stops' a list of counts")
    files = _located(saved, [*levels, *options["validate"], *options["demo"]], filename)
    return Resumed(
        list(levels), list(options["validate"]), options, files, finished, checks, list(stops)
    )


#: ``check``'s value for a setting a checkpoint does not have.
MISSING: Any = type("Missing", (), {"__repr__": lambda self: "MISSING"})()


def _whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _strings(value: Any) -> bool:
    return isinstance(value, list) and all(isinstance(v, str) for v in value)


def _located(saved: dict[str, Any], specs: list[str], filename: str) -> dict[str, str]:
    """Where each file of ``specs`` is now: at the absolute path the checkpoint stores for it
    (``files``), else at the same place relative to the checkpoint as when it was written
    (``checkpoint``); a checkpoint without ``files`` names them relative to this folder."""
    files = saved.get("files", {})
    written_at = saved.get("checkpoint")
    if not isinstance(files, dict) or not all(
        isinstance(k, str) and isinstance(v, str) for k, v in files.items()
    ):
        raise checkpoint.CheckpointError(
            "damaged checkpoint: 'files' must map paths to paths", filename=filename, key="files"
        )
    if written_at is not None and not isinstance(written_at, str):
        raise checkpoint.CheckpointError(
            "damaged checkpoint: 'checkpoint' must be a path", filename=filename, key="checkpoint"
        )
    here = os.path.dirname(os.path.abspath(filename))
    out: dict[str, str] = {}
    for spec in specs:
        path = spec_path(spec)[0]
        if path in out:
            continue
        first = files.get(path, path)
        tried = [first]
        if written_at is not None:
            moved = os.path.relpath(os.path.abspath(first), os.path.dirname(written_at))
            tried.append(os.path.normpath(os.path.join(here, moved)))
        found = next((p for p in tried if os.path.exists(p)), None)
        if found is None:
            places = " nor at ".join(repr(p) for p in dict.fromkeys(tried))
            beside = " (where it was beside the checkpoint)" if len(set(tried)) > 1 else ""
            raise checkpoint.CheckpointError(
                f"cannot find the run's file {path!r}: not at {places}{beside}",
                filename=filename,
            )
        out[path] = found
    return out


def settings_of(options: dict[str, Any]) -> Settings:
    base = Settings()
    slot, full = base.slot_gp, base.full_gp
    changes: dict[str, Any] = {"selection": options["selection"], "p_c": options["p_c"]}
    slot_changes = dict(changes)
    full_changes = dict(changes)
    if options["population"] is not None:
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
        min_gain=options["min_gain"],
        curriculum=options["curriculum"],
        batch=options.get("batch", 0),
        guard=options["guard"],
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
        "batch": 0,
        "guard": False,
        "no_antibloat": False,
        "dagger": 0,
        "perception": None,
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
    for demo in options.get("demo") or []:
        words += ["--demo", demo]
    return shlex.join(words)


# -- a budget that replays ---------------------------------------------------------------------


class ReplayingEvaluator(Evaluator):
    """An :class:`Evaluator` whose budget checks a resumed run replays.

    The learner checks the budget before its batches; a run learns the same way as long as
    each check gives the same answer.  An episode budget does (the episodes are counted alike
    on a resumed run), a time budget does not: a resumed run starts with the first run's time
    already spent.  So this evaluator counts its checks (``checks``) and notes the ones that
    stopped the run (``stops``); a checkpoint keeps both, and a resumed run given them
    (:meth:`replay`) answers its first ``checks`` checks as the first run did, the time left
    out, then checks the budget as usual (the time of both runs counted).  A finished run
    resumed so writes the tree it wrote, whatever its ``--budget 60s`` was."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.checks = 0
        self.stops: list[int] = []
        self._replayed = 0
        self._replayed_stops: frozenset[int] = frozenset()

    def replay(self, checks: int, stops: list[int]) -> None:
        self._replayed, self._replayed_stops = checks, frozenset(stops)

    def check_budget(self) -> None:
        self.checks += 1
        if self.checks <= self._replayed:
            stop = self.checks in self._replayed_stops
        else:
            stop = self.budget.spent(self.episodes, self.elapsed)
        if stop:
            self.stops.append(self.checks)
            raise BudgetSpent()


# -- locks ------------------------------------------------------------------------------------


@contextlib.contextmanager
def locked(paths: list[str]) -> Iterator[None]:
    """Hold an advisory lock on each of ``paths`` (the files a run writes) for the ``with``
    block: ``fcntl.flock`` on ``PATH.lock`` beside the file (the file itself is replaced by
    each atomic write, so it cannot carry the lock).  A path another run holds is a LearnError
    naming it.  The kernel drops the lock when its process dies (kill -9 included), so a
    killed run never blocks the next one; the lock file is removed when the block ends (one
    a killed run leaves is reused).  Where ``fcntl`` does not exist, nothing is locked."""
    with contextlib.ExitStack() as stack:
        for path in paths:
            stack.enter_context(_locked(path))
        yield


@contextlib.contextmanager
def _locked(path: str) -> Iterator[None]:
    try:
        import fcntl
    except ImportError:  # not POSIX: no advisory locks
        yield
        return
    lock = os.path.realpath(path) + ".lock"
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as e:
            raise LearnError(
                f"cannot create the lock file {lock!r}: {e.strerror or e}", filename=path
            ) from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise LearnError(
                f"another btc learn run is writing this file (it holds {lock!r}); wait for it "
                "to end or give another path",
                filename=path,
            ) from None
        except OSError as e:
            os.close(fd)
            raise LearnError(f"cannot lock {lock!r}: {e.strerror or e}", filename=path) from None
        # The run that held the lock may have removed the file between our open and flock:
        # then this lock is on a file no one else will open, and we start again.
        if _same_file(fd, lock):
            break
        os.close(fd)
    try:
        yield
    finally:
        if _same_file(fd, lock):
            with contextlib.suppress(OSError):
                os.unlink(lock)  # removed while still held: a waiting open starts again
        os.close(fd)


def _same_file(fd: int, path: str) -> bool:
    try:
        return os.path.samestat(os.fstat(fd), os.stat(path))
    except OSError:
        return False


# -- progress and log -------------------------------------------------------------------------


class Progress:
    """The live progress line on stderr, and the --log file.

    The line says how far the run is and how long it has left: ``episodes 1234/20000 (6%)``
    (or the time budget's fraction, whichever is further), the rate of new episodes per
    second, and the time left at that rate (the time budget's own when it ends first).  It is
    written by hand, not by tqdm or rich (docs/cli.md, "Why no progress library"): one line,
    rewritten in place on a terminal, and on a pipe or file a plain line every 2 s, none with
    ``-q``."""

    def __init__(
        self, stream: TextIO | None, log: TextIO | None, budget: Budget | None = None
    ) -> None:
        self.stream = stream
        self.log = log
        self.budget = budget
        self.tty = bool(stream is not None and getattr(stream, "isatty", lambda: False)())
        self._last = -1e9
        self._width = 0
        #: the first event's (episodes, elapsed): the rate is this run's, not a resumed one's
        self._base: tuple[int, float] | None = None

    def __call__(self, event: dict[str, Any]) -> None:
        if self.log is not None:
            self.log.write(json.dumps(event, sort_keys=True) + "\n")
        if self._base is None:
            self._base = (event["episodes"], event["elapsed"])
        if self.stream is None:
            return
        now = event["elapsed"]
        if now - self._last < (0.1 if self.tty else 2.0):
            return
        self._last = now
        self.show(event)

    def line(self, event: dict[str, Any]) -> str:
        """The progress line of ``event``."""
        episodes, elapsed = event["episodes"], event["elapsed"]
        budget = self.budget
        shown = f"episodes {episodes}"
        if budget is not None and budget.episodes is not None:
            shown += f"/{budget.episodes}"
        text = (
            f"{event['phase']:<16} gen {event['generation']:>3}  best {event['best']:.4f}  "
            f"{shown}{self._fraction(episodes, elapsed)}  hits {event['cache_hits']}  "
            f"{elapsed:.1f}s"
        )
        if event["phase"] == "done":
            return text
        rate = self._rate(episodes, elapsed)
        if rate is not None:
            text += f"  {rate:.0f} ep/s" if rate >= 10 else f"  {rate:.1f} ep/s"
        left = self._left(episodes, elapsed, rate)
        if left is not None and left < 100 * 3600:  # (a budget of 1e400s has no time left)
            text += f"  ~{_duration(left)} left"
        return text

    def _fraction(self, episodes: int, elapsed: float) -> str:
        budget = self.budget
        if budget is None:
            return ""
        parts = []
        if budget.episodes:
            parts.append(episodes / budget.episodes)
        if budget.seconds:
            parts.append(elapsed / budget.seconds)
        return f" ({min(1.0, max(parts)):.0%})" if parts else ""

    def _rate(self, episodes: int, elapsed: float) -> float | None:
        if self._base is None:
            return None
        done, seconds = episodes - self._base[0], elapsed - self._base[1]
        return done / seconds if seconds >= 1.0 and done > 0 else None

    def _left(self, episodes: int, elapsed: float, rate: float | None) -> float | None:
        budget = self.budget
        if budget is None:
            return None
        candidates = []
        if budget.seconds is not None:
            candidates.append(max(0.0, budget.seconds - elapsed))
        if budget.episodes is not None and rate:
            candidates.append(max(0, budget.episodes - episodes) / rate)
        return min(candidates) if candidates else None

    def show(self, event: dict[str, Any]) -> None:
        if self.stream is None:
            return
        line = self.line(event)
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


def _duration(seconds: float) -> str:
    """``42s``, ``7m 05s``, ``2h 03m``: a time left, to the second below an hour."""
    whole = int(round(seconds))
    if whole < 60:
        return f"{whole}s"
    if whole < 3600:
        return f"{whole // 60}m {whole % 60:02d}s"
    return f"{whole // 3600}h {whole // 60 % 60:02d}m"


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
    perception: tuple[str, int] | None = None,
) -> str:
    """The .bt file: the header comment block, then the formatted module.  Every figure in
    it is of the tree written below it.  ``perception``: the name of the conditions the tree
    was learned with, and how many there are."""
    from btc.stdlib.learner.fitness import module_importing

    import btc

    how = "the pure-GP baseline" if method == "gp" else "greedy + GP learner"
    lines = [f"# Learned by `btc learn` ({how}, docs/learning.md)."]
    if note:
        lines.append(f"# NOTE: {note}")
    lines.append(f"# command: {command}")
    lines.append(f"# seed: {seed}")
    lines.append(f"# levels: {_levels_word(levels)}")
    if perception is not None:
        name, count = perception
        lines.append(f"# perception: {name} ({count} conditions, docs/platformer.md)")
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


def _levels_word(levels: list[str]) -> str:
    """The header's ``# levels:``: generated levels of one file with consecutive seeds as one
    spec (``testbed3.yaml@1-20``, :func:`~btc.stdlib.platformer.levels.compact_levels`), the
    count alone past 20 specs."""
    from btc.stdlib.platformer.levels import compact_levels

    words = compact_levels(levels)
    return " ".join(words) if len(words) <= 20 else f"{len(levels)} levels"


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

    level = task.levels[0]
    names = condition_names(level.radius) if not level.derived else ()
    out: list[Example] = []
    for demo in demos:
        if tuple(demo.conditions) != names:
            seen = (
                f"radius {level.radius}" if not level.derived else f"perception {level.perception}"
            )
            raise LearnError(
                f"the demo's conditions are the receptive field of radius {demo.radius}; the "
                f"training levels have {seen}",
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
