"""The ``btc`` command line: one verb per job, stable exit codes.

Exit codes: 0 ok; 1 the command ran and found problems; 2 bad usage or unreadable input;
130 interrupted.  Errors print as ``FILE:LINE:COL: error: MESSAGE`` with the source line and a
caret, never as a traceback.

Each verb lives in the module that does its job and offers two functions there:
``configure(parser)`` adds its arguments and ``execute(args) -> int`` runs it.
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading
from collections.abc import Sequence

import btc
from btc.errors import BTError

#: verb -> (module, one-line help).  Modules are imported only when needed.
COMMANDS: dict[str, tuple[str, str]] = {
    "check": ("btc.commands", "parse and check .bt files (exit 1 if problems are found)"),
    "fmt": ("btc.commands", "format .bt files canonically"),
    "render": ("btc.render", "draw a tree as .dot, .svg, .png or .pdf (graphviz)"),
    "convert": ("btc.convert", "convert between .bt, BehaviorTree.CPP .xml and .json"),
    "stats": ("btc.graph", "node counts, depth, leaves used and subtree reuse of a .bt file"),
    "run": ("btc.stdlib.platformer.cli", "play a platformer level with a tree"),
    "play": (
        "btc.stdlib.platformer.play",
        "play a platformer level with any agent (planner, key script, tree, keyboard), record it",
    ),
    "learn": ("btc.stdlib.learner.cli", "learn a tree from play (the paper's greedy + GP method)"),
    "plot": ("btc.stdlib.learner.plot", "draw a learning curve from a --log file"),
}


class _Parser(argparse.ArgumentParser):
    """argparse, with usage errors that exit 2 and name the verb (argparse's own behaviour)."""


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="btc",
        description="A language and toolkit for behavior trees.",
        epilog="Run 'btc VERB --help' for the options of one verb.",
    )
    parser.add_argument("--version", action="version", version=f"btc {btc.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="VERB")
    for name, (module_name, help_text) in COMMANDS.items():
        try:
            module = importlib.import_module(module_name)
        except ModuleNotFoundError as e:
            if e.name != module_name:
                raise
            continue  # a verb whose module is not part of this build
        p = sub.add_parser(name, help=help_text, description=help_text)
        configure = getattr(module, f"configure_{name}", None) or module.configure
        configure(p)
        p.set_defaults(_module=module_name)
    return parser


class _Terminated(SystemExit):
    """SIGTERM, raised as an exception so that ``finally`` blocks (temporary files) run."""


def _on_term(signum, frame) -> None:
    raise _Terminated(128 + signum)


def _install_signals() -> list[tuple[int, object]]:
    """SIGTERM unwinds like Ctrl-C (temporary files are removed); SIGXFSZ (a file size limit)
    is ignored so that the write fails with EFBIG and becomes a BTError instead of killing the
    process.  Returns the old handlers, restored when ``main`` returns."""
    old = []
    if threading.current_thread() is not threading.main_thread():
        return old
    for name, handler in (("SIGTERM", _on_term), ("SIGXFSZ", signal.SIG_IGN)):
        signum = getattr(signal, name, None)
        if signum is None:
            continue
        try:
            old.append((signum, signal.signal(signum, handler)))
        except (ValueError, OSError):
            pass
    return old


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    old_handlers = _install_signals()
    try:
        return _main(argv)
    finally:
        for signum, handler in old_handlers:
            try:
                signal.signal(signum, handler)
            except (ValueError, OSError, TypeError):
                pass


def _main(argv: list[str]) -> int:
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if args.command is None:
            parser.print_help(sys.stderr)
            return 2
        module = importlib.import_module(args._module)
        execute = getattr(module, f"execute_{args.command}", None) or module.execute
        return int(execute(args) or 0)
    except BTError as e:
        print(e.render(), file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("btc: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # `btc ... | head`: the reader went away; that is not an error of ours.
        try:
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        except OSError:
            pass
        return 0
    except SystemExit:
        raise
    except Exception as e:  # an internal error: say so plainly, no traceback unless asked
        if os.environ.get("BTC_DEBUG"):
            raise
        print(
            f"btc: internal error: {type(e).__name__}: {e}\n"
            "btc: this is a bug in btc; set BTC_DEBUG=1 to see the traceback",
            file=sys.stderr,
        )
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
