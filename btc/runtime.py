"""The runtime of ticking trees: node lifecycle, halting, and the errors that name a leaf.

Leaves and vocabulary decorators are plain functions (the fast path: nothing here is involved)
or *stateful nodes*: classes with hooks, one object per node instance, in the manner of
BehaviorTree.CPP's ``StatefulActionNode`` (``onStart`` / ``onRunning`` / ``onHalted``) and
py_trees' ``Behaviour`` (``initialise`` / ``update`` / ``terminate``)::

    @vocab.action
    class MoveTo(btc.StatefulAction):
        def start(self, ctx, place: str) -> btc.Status:   # first tick of a run
            self.left = ctx.distance(place)
            return btc.RUNNING
        def tick(self, ctx, place: str) -> btc.Status:    # the ticks after, while RUNNING
            self.left -= 1
            return btc.SUCCESS if self.left <= 0 else btc.RUNNING
        def halt(self, ctx) -> None:                      # stopped while RUNNING
            ctx.stop_motors()

A run starts on a tick where the node was not RUNNING (``start``, which defaults to ``tick``),
continues while it returns RUNNING (``tick``) and ends when it returns SUCCESS or FAILURE, or
when its parent halts it (``halt``; only a RUNNING node is halted).  docs/semantics.md says when
parents halt children and in which order; the compiler and the interpreter both drive the
runners below, so they cannot disagree on it.
"""

from __future__ import annotations

from typing import Any

from btc.errors import BTRuntimeError
from btc.status import RUNNING, Status

__all__ = [
    "Blackboard",
    "Port",
    "StatefulAction",
    "StatefulDecorator",
    "ActionRunner",
    "DecoratorRunner",
    "FunctionDecoratorRunner",
    "Place",
    "runtime_error",
]


class StatefulAction:
    """Optional base class of stateful actions: override ``tick``, and ``start`` / ``halt`` when
    a run needs set-up or clean-up.  One object is made per node instance of a tree (no
    arguments); literal arguments are passed to ``start`` and ``tick`` on every call."""

    def start(self, ctx: Any, *args: Any) -> Status:
        return self.tick(ctx, *args)

    def tick(self, ctx: Any, *args: Any) -> Status:  # pragma: no cover - overridden
        raise NotImplementedError

    def halt(self, ctx: Any) -> None:
        return None


class StatefulDecorator:
    """Optional base class of stateful decorators: ``tick(ctx, child, *args)`` where ``child()``
    ticks the child and returns its status; ``start`` and ``halt`` as for actions.  When the
    decorator returns SUCCESS or FAILURE, btc halts its child if the child is still RUNNING."""

    def start(self, ctx: Any, child: Any, *args: Any) -> Status:
        return self.tick(ctx, child, *args)

    def tick(self, ctx: Any, child: Any, *args: Any) -> Status:  # pragma: no cover
        raise NotImplementedError

    def halt(self, ctx: Any) -> None:
        return None


class Place:
    """Where a node stands, for runtime errors: its name, kind, file, line and column."""

    __slots__ = ("name", "kind", "filename", "line", "column", "end_column", "source")

    def __init__(
        self,
        name: str,
        kind: str,
        filename: str | None = None,
        line: int | None = None,
        column: int | None = None,
        end_column: int | None = None,
        source: str | None = None,
    ) -> None:
        self.name = name
        self.kind = kind
        self.filename = filename
        self.line = line
        self.column = column
        self.end_column = end_column
        self.source = source

    @classmethod
    def of(cls, node: Any, kind: str, module: Any = None) -> Place:
        span = getattr(node, "span", None)
        return cls(
            node.name,
            kind,
            getattr(module, "filename", None),
            span.line if span else None,
            span.column if span else None,
            span.end_column if span and span.end_line == span.line else None,
            getattr(module, "source", None),
        )

    def describe(self) -> str:
        return f"{self.kind} '{self.name}'"


def runtime_error(place: Place, message: str) -> BTRuntimeError:
    """A :class:`btc.BTRuntimeError` at ``place``."""
    return BTRuntimeError(
        f"{place.describe()} {message}",
        filename=place.filename,
        line=place.line,
        column=place.column,
        end_column=place.end_column,
        source=place.source,
    )


def bad_status(place: Place, value: Any) -> BTRuntimeError:
    if place.kind == "condition":
        hint = "conditions return True or False"
    else:
        hint = f"{place.kind}s return btc.SUCCESS, btc.FAILURE or btc.RUNNING"
    return runtime_error(place, f"returned {value!r}, not a {_wanted(place)} ({hint})")


def _wanted(place: Place) -> str:
    return "truth value" if place.kind == "condition" else "btc.Status"


class ActionRunner:
    """Drives one instance of a stateful action: ``start`` or ``tick``, and ``halt``."""

    __slots__ = ("cls", "node", "active", "place")

    def __init__(self, cls: type, place: Place) -> None:
        self.cls = cls
        self.node = cls()
        self.active = False
        self.place = place

    def reset(self) -> None:
        """Forget everything: a fresh object, no hook called (``Tree.reset``)."""
        self.node = self.cls()
        self.active = False

    def __call__(self, ctx: Any, *args: Any) -> Status:
        node = self.node
        try:
            s = node.tick(ctx, *args) if self.active else _start(node)(ctx, *args)
        except BTRuntimeError:
            raise
        except Exception as e:
            if _raised_below(e):
                raise
            raise runtime_error(self.place, f"raised {type(e).__name__}: {e}") from e
        if s.__class__ is not Status:
            raise bad_status(self.place, s)
        self.active = s is RUNNING
        return s

    def halt(self, ctx: Any) -> bool:
        """Run the halt hook if the node is RUNNING; whether it was."""
        if not self.active:
            return False
        self.active = False
        hook = getattr(self.node, "halt", None)
        if hook is not None:
            hook(ctx)
        return True


def _raised_below(error: BaseException) -> bool:
    """Whether ``error`` came from a tree a decorator ticked (its child), not the decorator:
    the tree's own code names the culprit leaf then."""
    tb = error.__traceback__
    while tb is not None:
        if tb.tb_frame.f_code.co_filename.startswith("<btc "):
            return True
        tb = tb.tb_next
    return False


def _start(node: Any):
    start = getattr(node, "start", None)
    return start if start is not None else node.tick


class DecoratorRunner(ActionRunner):
    """Drives one instance of a stateful (class) vocabulary decorator."""

    __slots__ = ()

    def __call__(self, ctx: Any, child: Any, *args: Any) -> Status:  # type: ignore[override]
        node = self.node
        try:
            s = node.tick(ctx, child, *args) if self.active else _start(node)(ctx, child, *args)
        except BTRuntimeError:
            raise
        except Exception as e:
            if _raised_below(e):
                raise
            raise runtime_error(self.place, f"raised {type(e).__name__}: {e}") from e
        if s.__class__ is not Status:
            raise bad_status(self.place, s)
        self.active = s is RUNNING
        return s


class FunctionDecoratorRunner:
    """Drives one instance of a function decorator ``fn(ctx, child, state, *args)``: ``state``
    is this instance's dict, emptied when the decorator is halted (or the tree reset)."""

    __slots__ = ("function", "state", "active", "place")

    def __init__(self, function: Any, place: Place) -> None:
        self.function = function
        self.state: dict = {}
        self.active = False
        self.place = place

    def __call__(self, ctx: Any, child: Any, *args: Any) -> Status:
        try:
            s = self.function(ctx, child, self.state, *args)
        except BTRuntimeError:
            raise
        except Exception as e:
            if _raised_below(e):
                raise
            raise runtime_error(self.place, f"raised {type(e).__name__}: {e}") from e
        if s.__class__ is not Status:
            raise bad_status(self.place, s)
        self.active = s is RUNNING
        return s

    def halt(self, ctx: Any) -> bool:
        if not self.active:
            return False
        self.active = False
        self.state.clear()
        return True

    def reset(self) -> None:
        self.active = False
        self.state.clear()


# ---------------------------------------------------------------------------------------------
# The blackboard


class Blackboard:
    """The key/value store a tree's ``{key}`` ports read and write; one per tree instance
    (``tree.blackboard``).  Typed: each key has the type the checker found for it from the
    ports that use it, and a value of another type is refused.  Set inputs from Python with
    ``tree.blackboard["goal"] = "bin"``; ``tree.reset()`` leaves the blackboard alone."""

    __slots__ = ("data", "types")

    def __init__(self, types: dict[str, type] | None = None) -> None:
        self.data: dict[str, Any] = {}
        self.types: dict[str, type] = dict(types or {})

    def __getitem__(self, key: str) -> Any:
        return self.data[key]

    def __setitem__(self, key: str, value: Any) -> None:
        kind = self.types.get(key)
        if kind is not None and not _accepts(kind, value):
            raise BTRuntimeError(f"blackboard key {{{key}}} holds a {kind.__name__}, not {value!r}")
        self.data[key] = value

    def __delitem__(self, key: str) -> None:
        del self.data[key]

    def __contains__(self, key: object) -> bool:
        return key in self.data

    def get(self, key: str, default: Any = None) -> Any:
        return self.data.get(key, default)

    def keys(self):
        return self.data.keys()

    def items(self):
        return self.data.items()

    def clear(self) -> None:
        self.data.clear()

    def __len__(self) -> int:
        return len(self.data)

    def __repr__(self) -> str:
        return f"Blackboard({self.data!r})"


def _accepts(kind: type, value: Any) -> bool:
    from btc.vocabulary import accepts

    return accepts(kind, value)


class Port:
    """An output port bound to one blackboard key: the leaf calls ``port.set(value)``
    (BehaviorTree.CPP's ``setOutput``); ``port.get()`` reads the current value."""

    __slots__ = ("blackboard", "key", "type", "place")

    def __init__(self, blackboard: Blackboard, key: str, kind: type, place: Place) -> None:
        self.blackboard = blackboard
        self.key = key
        self.type = kind
        self.place = place

    def set(self, value: Any) -> None:
        if not _accepts(self.type, value):
            raise runtime_error(
                self.place,
                f"wrote {value!r} to the blackboard key {{{self.key}}}, which holds a "
                f"{self.type.__name__}",
            )
        self.blackboard.data[self.key] = value

    def get(self, default: Any = None) -> Any:
        return self.blackboard.data.get(self.key, default)

    def reset(self) -> None:
        return None

    def __repr__(self) -> str:
        return f"<Port {{{self.key}}}>"


def read_port(blackboard: Blackboard, key: str, place: Place) -> Any:
    """The value of an input port's key; a missing value is an error naming the leaf."""
    try:
        return blackboard.data[key]
    except KeyError:
        raise runtime_error(
            place, f"reads the blackboard key {{{key}}}, which has no value"
        ) from None
