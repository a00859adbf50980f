"""Vocabularies: the actions, conditions and decorators a ``.bt`` file can use.

A vocabulary is a named set of Python functions::

    vocab = btc.Vocabulary("mine")

    @vocab.condition
    def enemy(ctx, dx: int, dy: int) -> bool: ...

    @vocab.action
    def jump(ctx) -> btc.Status: ...

    @vocab.decorator
    def cooldown(ctx, child, state, ticks: int) -> btc.Status: ...

Signatures come from the functions: every parameter after ``ctx`` (after ``ctx, child, state``
for a decorator) is a literal argument whose type is its annotation (``int``, ``float``, ``str``
or ``bool``) or the type of its default.  A condition returns a truth value (SUCCESS or FAILURE,
never RUNNING); an action returns a :class:`~btc.Status`; a decorator calls ``child()`` to tick
its child and returns a status, keeping what it must remember in ``state`` (a dict of its own,
emptied when the decorator is halted and by ``Tree.reset``).

An action or decorator may also be a *class* with lifecycle hooks (``start``, ``tick``,
``halt``; see :mod:`btc.runtime`): each node instance of a tree gets an object of its own, and
the parameters are those of ``tick`` after ``self, ctx`` (``self, ctx, child``)::

    @vocab.action
    class move_to(btc.StatefulAction):
        def start(self, ctx, place: str) -> btc.Status: ...
        def tick(self, ctx, place: str) -> btc.Status: ...
        def halt(self, ctx) -> None: ...

``domains`` lists the values a parameter may take when trees are generated (the GP operators and
the learner enumerate them); ``inline`` is an optional Python expression template the compiler may
paste instead of a call, e.g. ``"{ctx}.grid[{dy}][{dx}]"``; the placeholders are the context
variable and the parameters, substituted with ``repr`` of checked literals only.

Files name vocabularies with ``import NAME``.  A name resolves, in order, to a vocabulary passed
to :func:`btc.compile`, one registered with :func:`register`, a standard-library vocabulary, or
one installed under the ``btc.vocabularies`` entry-point group.  Nothing else is imported: a
``.bt`` file cannot load an arbitrary Python module.
"""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import itertools
import os
import sys
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Any, NamedTuple

from btc.ast import BUILTIN_DECORATORS, DECORATOR_ALIASES, Leaf
from btc.names import KEYWORDS

__all__ = [
    "Param",
    "Entry",
    "Output",
    "Vocabulary",
    "register",
    "resolve",
    "available",
    "load_spec",
    "KINDS",
    "LITERAL_TYPES",
    "RESERVED",
]

KINDS = ("action", "condition", "decorator")
LITERAL_TYPES: dict[str, type] = {"int": int, "float": float, "str": str, "bool": bool}
#: Names no vocabulary may define: keywords and the built-in decorators.
RESERVED = KEYWORDS | set(BUILTIN_DECORATORS) | set(DECORATOR_ALIASES)

_EMPTY = inspect.Parameter.empty


class Output:
    """The annotation of an output port, ``where: btc.Output[str]``: the argument must be a
    blackboard key (``find_cup({cup_pose})``) and the function receives a port to ``set`` the
    value on (BehaviorTree.CPP's ``OutputPort<T>`` / ``setOutput``)."""

    __slots__ = ("type",)

    def __init__(self, type: type) -> None:
        self.type = type

    def __class_getitem__(cls, item: type) -> Output:
        return cls(item)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Output) and other.type is self.type

    def __hash__(self) -> int:
        return hash((Output, self.type))

    def __repr__(self) -> str:
        return f"Output[{getattr(self.type, '__name__', self.type)}]"


class Param(NamedTuple):
    """One parameter of a leaf or decorator: an input (a literal or a blackboard key ``{k}``
    to read) or, with ``direction == "out"``, an output port (a blackboard key to write)."""

    name: str
    type: type
    default: Any = _EMPTY
    domain: tuple | None = None
    direction: str = "in"

    @property
    def required(self) -> bool:
        return self.default is _EMPTY

    def accepts(self, value: Any) -> bool:
        """Whether a literal may be passed here (an int is accepted where a float is wanted)."""
        return accepts(self.type, value)


def accepts(kind: type, value: Any) -> bool:
    """Whether ``value`` is a ``kind`` (int, float, str, bool; an int is a float)."""
    if kind is float:
        return isinstance(value, int | float) and not isinstance(value, bool)
    if kind is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, kind)


class Entry(NamedTuple):
    """A named action, condition or decorator of a vocabulary."""

    kind: str
    name: str
    function: Callable[..., Any]
    params: tuple[Param, ...]
    inline: str | None
    vocabulary: str
    doc: str
    #: True for a class with lifecycle hooks (one object per node instance; btc.runtime).
    stateful: bool = False

    @property
    def arity(self) -> tuple[int, int]:
        """(fewest, most) arguments."""
        return (sum(p.required for p in self.params), len(self.params))

    def signature(self) -> str:
        parts = []
        for p in self.params:
            text = f"{p.name}: {p.type.__name__}"
            if p.direction == "out":
                text = f"{p.name}: Output[{p.type.__name__}]"
            if not p.required:
                text += f" = {p.default!r}"
            parts.append(text)
        return f"{self.name}({', '.join(parts)})" if parts else self.name

    def instances(self) -> Iterator[Leaf]:
        """Every leaf this entry can form from its parameters' domains (required parameters
        without a domain make it un-enumerable: nothing is yielded)."""
        choices = []
        for p in self.params:
            if p.domain is not None:
                choices.append(p.domain)
            elif p.required:
                return
            else:
                break
        for args in itertools.product(*choices):
            yield Leaf(self.name, args)


class Vocabulary:
    """A named collection of actions, conditions and decorators."""

    def __init__(self, name: str, doc: str = "") -> None:
        if not name.isidentifier():
            raise ValueError(f"vocabulary name {name!r} is not an identifier")
        self.name = name
        self.doc = doc
        self._entries: dict[str, Entry] = {}

    # -- registration --------------------------------------------------------------------------

    def action(self, fn: Callable | None = None, **options: Any):
        """Register an action: ``fn(ctx, *params) -> Status``."""
        return self._register("action", fn, options)

    def condition(self, fn: Callable | None = None, **options: Any):
        """Register a condition: ``fn(ctx, *params) -> bool``."""
        return self._register("condition", fn, options)

    def decorator(self, fn: Callable | None = None, **options: Any):
        """Register a decorator: ``fn(ctx, child, state, *params) -> Status``."""
        return self._register("decorator", fn, options)

    def _register(self, kind: str, fn: Callable | None, options: Mapping[str, Any]):
        allowed = {"name", "domains", "inline", "doc"}
        unknown = set(options) - allowed
        if unknown:
            raise TypeError(f"unknown option(s) {sorted(unknown)}; expected {sorted(allowed)}")

        def add(function: Callable) -> Callable:
            self.add(kind, function, **options)
            return function

        return add(fn) if fn is not None else add

    def add(
        self,
        kind: str,
        function: Callable,
        *,
        name: str | None = None,
        domains: Mapping[str, Iterable] | None = None,
        inline: str | None = None,
        doc: str | None = None,
    ) -> Entry:
        """Register ``function`` as a leaf or decorator of ``kind`` and return its entry."""
        if kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}")
        name = name or function.__name__
        if not name.isidentifier() or name.startswith("__"):
            raise ValueError(f"{name!r} is not a valid leaf name")
        if name in RESERVED:
            raise ValueError(f"{name!r} is reserved by the language")
        if name in self._entries:
            raise ValueError(f"{self.name} already defines {name!r}")
        stateful = inspect.isclass(function)
        if stateful and kind == "condition":
            raise TypeError(
                f"{name}: a condition is a function returning a truth value, not a class"
            )
        if stateful and not callable(getattr(function, "tick", None)):
            raise TypeError(f"{name}: a stateful {kind} class needs a tick method")
        target = _hook_signature(function) if stateful else function
        params = _params_of(target, kind, dict(domains or {}), stateful=stateful)
        entry = Entry(
            kind,
            name,
            function,
            params,
            inline,
            self.name,
            doc if doc is not None else inspect.getdoc(function) or "",
            stateful,
        )
        self._entries[name] = entry
        return entry

    # -- lookup --------------------------------------------------------------------------------

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __getitem__(self, name: str) -> Entry:
        return self._entries[name]

    def get(self, name: str) -> Entry | None:
        return self._entries.get(name)

    def __iter__(self) -> Iterator[Entry]:
        return iter(self._entries.values())

    def __len__(self) -> int:
        return len(self._entries)

    def names(self, kind: str | None = None) -> list[str]:
        return [e.name for e in self._entries.values() if kind is None or e.kind == kind]

    def entries(self, kind: str | None = None) -> list[Entry]:
        return [e for e in self._entries.values() if kind is None or e.kind == kind]

    def instances(self, kind: str) -> list[Leaf]:
        """All enumerable leaves of one kind (``"action"`` or ``"condition"``), in order."""
        return [leaf for e in self.entries(kind) for leaf in e.instances()]

    def __repr__(self) -> str:
        counts = ", ".join(f"{len(self.entries(k))} {k}s" for k in KINDS)
        return f"<Vocabulary {self.name!r}: {counts}>"


def _hook_signature(cls: type) -> Callable:
    """The ``tick`` method of a stateful node class, as the function whose parameters after
    ``self, ctx`` (``self, ctx, child`` for a decorator) are the node's literal parameters."""
    return cls.tick


def _params_of(
    function: Callable, kind: str, domains: dict[str, Iterable], *, stateful: bool = False
) -> tuple[Param, ...]:
    sig = inspect.signature(function)
    name = function.__qualname__
    if stateful:
        skip = 3 if kind == "decorator" else 2  # self, ctx[, child]
    else:
        skip = 3 if kind == "decorator" else 1
    positional = list(sig.parameters.values())
    if len(positional) < skip:
        if stateful:
            expected = "(self, ctx, child, ...)" if kind == "decorator" else "(self, ctx, ...)"
            raise TypeError(f"{name}: tick takes {expected}")
        expected = "(ctx, child, state, ...)" if kind == "decorator" else "(ctx, ...)"
        raise TypeError(f"{function.__name__}: a {kind} takes {expected}")
    try:
        hints = inspect.get_annotations(function, eval_str=True)
    except Exception:
        hints = dict(getattr(function, "__annotations__", {}))
    params = []
    for p in positional[skip:]:
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD, p.KEYWORD_ONLY):
            raise TypeError(f"{function.__name__}: parameter {p.name!r} must be positional")
        annotation = hints.get(p.name, _EMPTY)
        if isinstance(annotation, str):
            annotation = LITERAL_TYPES.get(annotation, annotation)
        direction = "in"
        if isinstance(annotation, Output):
            direction, annotation = "out", annotation.type
        if annotation is _EMPTY and p.default is not _EMPTY:
            annotation = type(p.default)
        if annotation not in (int, float, str, bool):
            raise TypeError(
                f"{function.__name__}: parameter {p.name!r} needs an int, float, str or bool "
                "annotation (or a default of one of those types)"
            )
        domain = domains.pop(p.name, None)
        params.append(
            Param(
                p.name,
                annotation,
                p.default,
                tuple(domain) if domain is not None else None,
                direction,
            )
        )
    if domains:
        raise TypeError(f"{function.__name__}: domains for unknown parameters {sorted(domains)}")
    return tuple(params)


# ---------------------------------------------------------------------------------------------
# The registry that ``import NAME`` resolves against.

_REGISTRY: dict[str, Vocabulary] = {}

#: Standard-library vocabularies: name -> module that defines ``vocabulary``.  Loaded on demand.
_STDLIB: dict[str, str] = {
    "platformer": "btc.stdlib.platformer.vocabulary",
    "timing": "btc.timing",
}


def register(vocabulary: Vocabulary) -> Vocabulary:
    """Make ``vocabulary`` importable from ``.bt`` files as ``import <name>``."""
    _REGISTRY[vocabulary.name] = vocabulary
    return vocabulary


def resolve(name: str) -> Vocabulary | None:
    """The vocabulary an ``import NAME`` statement means, or ``None``."""
    if name in _REGISTRY:
        return _REGISTRY[name]
    module_name = _STDLIB.get(name)
    if module_name is not None:
        module = importlib.import_module(module_name)
        vocab = module.vocabulary
        _REGISTRY[name] = vocab
        return vocab
    try:
        from importlib.metadata import entry_points

        for ep in entry_points(group="btc.vocabularies"):
            if ep.name == name:
                vocab = ep.load()
                if isinstance(vocab, Vocabulary):
                    _REGISTRY[name] = vocab
                    return vocab
    except Exception:  # a broken third-party package must not break resolution of others
        return None
    return None


def available() -> list[str]:
    """Names ``import`` can resolve (registered, standard library, installed)."""
    names = set(_REGISTRY) | set(_STDLIB)
    try:
        from importlib.metadata import entry_points

        names |= {ep.name for ep in entry_points(group="btc.vocabularies")}
    except Exception:
        pass
    return sorted(names)


# ---------------------------------------------------------------------------------------------
# --vocab MODULE:ATTR (every CLI verb that resolves names; the option is btc.cli.common's)


def load_spec(
    spec: str,
    *,
    base: str | os.PathLike | None = None,
    path: Iterable[str | os.PathLike] | None = None,
    label: str | None = None,
) -> list[Vocabulary]:
    """The vocabularies ``MODULE:ATTR`` names: ``ATTR`` of the importable module ``MODULE`` (or
    of the Python file ``MODULE``, when it ends in ``.py``), a :class:`Vocabulary` or an iterable
    of them; without ``:ATTR``, the module's ``vocabulary``.  Raises :class:`btc.BTError`.

    ``MODULE`` is imported with the folders ``path`` (default: the working folder, as ``python
    -m`` puts it there) at the front of the import path, for this lookup only: so ``--vocab
    bot:vocab`` finds ``bot.py`` in the folder btc runs in.  A relative ``FILE.py`` is
    found from ``base`` (default: the working folder).  ``label`` heads the messages (default
    ``--vocab SPEC``; project settings name their key)."""
    from btc.errors import BTError

    label = label or f"--vocab {spec}"
    module_name, _, attr = spec.partition(":")
    attr = attr or "vocabulary"
    if not module_name:
        raise BTError(f"{label}: expected MODULE:ATTR (e.g. robot.vocab:vocabulary)")
    try:
        if module_name.endswith(".py"):
            file = module_name
            if base is not None and not os.path.isabs(file):
                file = os.path.join(os.fspath(base), file)
            if not os.path.isfile(file):
                raise BTError(f"{label}: no such file {file!r}")
            name = "btc_vocab_" + os.path.splitext(os.path.basename(file))[0]
            loader_spec = importlib.util.spec_from_file_location(name, file)
            assert loader_spec is not None and loader_spec.loader is not None
            module = importlib.util.module_from_spec(loader_spec)
            sys.modules[name] = module
            loader_spec.loader.exec_module(module)
        else:
            folders = [os.getcwd()] if path is None else [os.fspath(f) for f in path]
            module = _import_with(module_name, folders)
    except BTError:
        raise
    except Exception as e:
        raise BTError(f"{label}: cannot import {module_name}: {type(e).__name__}: {e}") from None
    if not hasattr(module, attr):
        raise BTError(f"{label}: module {module_name} has no attribute {attr!r}")
    value = getattr(module, attr)
    found = [value] if isinstance(value, Vocabulary) else None
    if found is None:
        try:
            found = list(value)
        except TypeError:
            found = []
        if not found or not all(isinstance(v, Vocabulary) for v in found):
            raise BTError(
                f"{label}: {module_name}.{attr} is not a btc.Vocabulary "
                f"(it is a {type(value).__name__})"
            )
    return found


def _import_with(module_name: str, folders: list[str]) -> Any:
    """``importlib.import_module(module_name)`` with ``folders`` at the front of ``sys.path``
    for the import only (those not there already); the module stays imported."""
    from importlib.machinery import PathFinder

    top = module_name.partition(".")[0]
    loaded = sys.modules.get(top)
    if loaded is not None:
        # A module of that name imported from elsewhere would silently stand in for the one
        # these folders hold (two projects' vocab.py, say): say so instead.
        spec = PathFinder.find_spec(top, list(dict.fromkeys(folders)))
        origin = getattr(loaded, "__file__", None)
        if spec is not None and spec.origin and origin and not _same_file(spec.origin, origin):
            raise ImportError(
                f"{top} in {os.path.dirname(spec.origin)} is not the module {top} already"
                f" imported from {origin} (name the vocabulary by its file, FILE.py:ATTR)"
            )
    added = [f for f in dict.fromkeys(folders) if f not in sys.path]
    sys.path[:0] = added
    try:
        importlib.invalidate_caches()
        return importlib.import_module(module_name)
    finally:
        for f in added:
            try:
                sys.path.remove(f)
            except ValueError:  # the module itself took it off
                pass


def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return os.path.realpath(a) == os.path.realpath(b)
