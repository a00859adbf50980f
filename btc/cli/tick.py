"""``btc tick TREE --vocab MODULE:ATTR``: tick a tree of any vocabulary and show its statuses.

    btc tick examples/robot/pick_and_place.bt \\
        --vocab examples/robot/btc_robot/vocabulary.py:vocabulary \\
        --context examples/robot/btc_robot/vocabulary.py:World
    btc tick bot.bt --vocab bot.py:vocab --ticks 50 --trace run.jsonl   # a replay file
    btc tick bot.bt --vocab bot.py:vocab --json                        # one JSON object

``btc run`` plays the platformer; this is the runner for every other vocabulary, the loop a
newcomer would otherwise write by hand (examples/robot/run.py): make the context (``--context``,
a class or function of no arguments; by default a :class:`TickContext`, a clock that counts
ticks), then up to ``--ticks`` times call the context's ``pre_tick()`` if it has one (where a
simulation advances its world, as py_trees' pre-tick handlers do) and tick the tree.  The loop
stops when the run is over: when the context's ``done()`` says so after a tick if it has one
(the task's own goal: a reactive tree may return SUCCESS on the way), else at the root's first
SUCCESS or FAILURE; ``--keep-going`` ticks all ``--ticks``.  Each tick prints its root status (and
the nodes halted); ``--trace FILE`` writes the replay file of :class:`btc.trace.Recorder`
(``btc render --highlight`` reads it), the records ``btc run --trace`` prints.  Exit 0 when the
tree was ticked, whatever its status (as ``btc run``); 2 when the tree, a vocabulary or the
context cannot be loaded, or a leaf raises.  docs/cli.md and docs/tracing.md document it.
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import json
import os
import sys
from typing import Any

from btc.cli.common import (
    ExitCode,
    Input,
    UsageError,
    add_vocab_option,
    load_module,
    positive_int,
    vocabularies_from,
)
from btc.errors import BTError

__all__ = ["configure", "execute", "TickContext", "load_object"]

#: Ticks at most, without --ticks.
DEFAULT_TICKS = 1000


class TickContext:
    """The context of a tree ticked without ``--context``: ``tick``, the number of the tick
    being ticked (1 on the first), and ``clock()``, the same number, which ``import timing``
    reads (so ``timeout(5)`` means five ticks)."""

    def __init__(self) -> None:
        self.tick = 0

    def pre_tick(self) -> None:
        self.tick += 1

    def clock(self) -> int:
        return self.tick

    def __repr__(self) -> str:
        return f"TickContext(tick={self.tick})"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "tree", metavar="TREE", help="a .bt file (or .xml, .json); '-' reads .bt from stdin"
    )
    add_vocab_option(parser)
    parser.add_argument(
        "--context",
        metavar="MODULE:ATTR",
        help="a class or function of no arguments that makes the context the leaves are given "
        "(e.g. bot.py:World); its pre_tick() is called before each tick and its done() after, "
        "if it has them (default: a counter of ticks whose clock() 'import timing' reads)",
    )
    parser.add_argument("--tree", dest="root", metavar="NAME", help="the root tree (default main)")
    parser.add_argument(
        "--ticks",
        type=positive_int,
        default=DEFAULT_TICKS,
        metavar="N",
        help=f"tick at most N times (default {DEFAULT_TICKS})",
    )
    parser.add_argument(
        "--keep-going",
        action="store_true",
        help="tick all --ticks times (default: stop when the context's done() is true, or "
        "without one when the root returns success or failure)",
    )
    parser.add_argument(
        "--trace",
        metavar="FILE",
        help="write a replay file, one JSON line per tick (btc render --highlight reads it)",
    )
    parser.add_argument(
        "--show",
        action="store_true",
        help="print the tree with every node's status after each tick (btc.trace.status_text)",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object: the root's status, the ticks, and every tick's record",
    )
    parser.add_argument("-q", "--quiet", action="store_true", help="print the last line only")


def load_object(spec: str, option: str) -> Any:
    """The object ``MODULE:ATTR`` names (``ATTR`` of an importable module, or of a Python file
    when ``MODULE`` ends in ``.py``, as ``--vocab`` reads them).  A file already loaded by
    ``--vocab`` is the same module, so a context class and the vocabulary share it.  Raises
    :class:`btc.BTError` naming ``option``."""
    module_name, colon, attr = spec.partition(":")
    if not module_name or not colon or not attr:
        raise UsageError(f"{option} {spec!r}: expected MODULE:ATTR (e.g. bot.py:World)")
    try:
        if module_name.endswith(".py"):
            if not os.path.isfile(module_name):
                raise BTError(f"{option} {spec}: no such file {module_name!r}")
            # the name btc.vocabulary.load_spec gives the same file
            name = "btc_vocab_" + os.path.splitext(os.path.basename(module_name))[0]
            module = sys.modules.get(name)
            if module is None or not _same_file(getattr(module, "__file__", None), module_name):
                loader_spec = importlib.util.spec_from_file_location(name, module_name)
                assert loader_spec is not None and loader_spec.loader is not None
                module = importlib.util.module_from_spec(loader_spec)
                sys.modules[name] = module
                loader_spec.loader.exec_module(module)
        else:
            module = importlib.import_module(module_name)
    except BTError:
        raise
    except Exception as e:
        raise BTError(
            f"{option} {spec}: cannot import {module_name}: {type(e).__name__}: {e}"
        ) from None
    if not hasattr(module, attr):
        raise BTError(f"{option} {spec}: module {module_name} has no attribute {attr!r}")
    return getattr(module, attr)


def _same_file(a: str | None, b: str) -> bool:
    try:
        return a is not None and os.path.samefile(a, b)
    except OSError:
        return False


def _context(spec: str | None) -> Any:
    if spec is None:
        return TickContext()
    factory = load_object(spec, "--context")
    if not callable(factory):
        raise BTError(f"--context {spec}: {type(factory).__name__} is not callable")
    try:
        return factory()
    except Exception as e:
        raise BTError(
            f"--context {spec}: making the context failed: {type(e).__name__}: {e}"
        ) from None


def execute(args: argparse.Namespace) -> int:
    import btc
    from btc.files import check_writable
    from btc.trace import Recorder, status_text

    vocabularies = vocabularies_from(args)
    item = Input(args.tree, "-" if args.tree == "-" else os.path.basename(args.tree))
    module, base = load_module(item)
    tree = btc.compile(module, vocabularies, tree=args.root, base_path=str(base), trace=True)
    if args.trace:
        check_writable(args.trace)
    ctx = _context(args.context)
    pre_tick = getattr(ctx, "pre_tick", None)
    done = getattr(ctx, "done", None)
    records: list[dict[str, Any]] = []
    tree.observe(lambda record: records.append(record.to_json()))
    recorder = Recorder(args.trace) if args.trace else None
    if recorder is not None:
        tree.observe(recorder)
    text = not (args.json or args.quiet)
    status = None
    finished = False
    try:
        for number in range(1, args.ticks + 1):
            try:
                if callable(pre_tick):
                    pre_tick()
                status = tree.tick(ctx)
                finished = bool(done()) if callable(done) else status is not btc.RUNNING
            except BTError as e:
                if args.context is None and "TickContext" in e.message:
                    e.message += "; give --context MODULE:ATTR to make the context the leaves need"
                raise
            except Exception as e:  # a leaf (or pre_tick) of the user's vocabulary raised
                raise BTError(
                    f"tick {number}: {type(e).__name__}: {e}", filename=item.shown
                ) from None
            if text:
                halted = records[-1]["halted"]
                line = f"tick {number}: {status.value}"
                print(line + (f" (halted {', '.join(halted)})" if halted else ""))
                if args.show:
                    print(status_text(tree))
            if finished and not args.keep_going:
                break
    finally:
        if recorder is not None:
            recorder.close()
    ticks = len(records)
    if args.json:
        data = {
            "tree": item.shown,
            "root": tree.root.name,
            "status": status.value if status is not None else None,
            "ticks": ticks,
            "done": finished,
            "trace": records,
        }
        print(json.dumps(data))
    else:
        end = "" if finished else " (not done: stopped at --ticks)"
        print(f"{status.value} after {ticks} tick{'' if ticks == 1 else 's'}{end}")
        if recorder is not None and not args.quiet:
            print(f"wrote {args.trace} ({recorder.ticks} ticks)")
    return ExitCode.OK
