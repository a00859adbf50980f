"""Hypothesis strategies for btc ASTs, shared by every test folder.

Stable API (import as ``from strategies import ...`` or ``from tests.strategies import ...``):

``names()``
    valid identifiers that are neither keywords nor builtin decorator names (nor ``invert``).
``values()``
    arguments: ints, finite floats (including ``-0.0`` and tiny/huge magnitudes), strings
    with odd characters (quotes, backslashes, newlines, control characters, non-ASCII), bools,
    and blackboard references ``Ref(key)``.
``leaves(names=None)``
    ``Leaf`` nodes with 0..3 arguments; ``names`` is a strategy of names or a sequence of names
    to choose from (default: :func:`names`).
``nodes(leaves=None, max_leaves=12, memory=True, parallel=True, decorators=True)``
    random node trees built from ``leaves`` (default :func:`leaves`): sequences and fallbacks
    with 0..4 children (memory variants if ``memory``), parallels with 1..4 children and a
    threshold in 1..N (if ``parallel``), decorators from the builtins (with valid arguments)
    and random names with random arguments (if ``decorators``).
``modules(nodes=None, max_trees=3, imports=True)``
    ``Module`` with 0..3 imports (vocabulary names and ``"file.bt"`` paths, if ``imports``) and
    1..``max_trees`` trees with unique names, 0..2 parameters and bodies drawn from ``nodes``
    (default :func:`nodes`).

The ASTs carry no spans and no comments.  Keep example counts modest (the machine is shared).
"""

from __future__ import annotations

from collections.abc import Sequence as SequenceABC

from hypothesis import strategies as st

from btc.ast import (
    BUILTIN_DECORATORS,
    DECORATOR_ALIASES,
    Decorator,
    Fallback,
    Import,
    Leaf,
    Module,
    Node,
    Parallel,
    Ref,
    Sequence,
    TreeDef,
)

__all__ = ["names", "values", "leaves", "nodes", "modules", "KEYWORDS"]

#: The language's keywords (docs/language.md); names never use them.
KEYWORDS = frozenset(
    {"tree", "import", "sequence", "fallback", "selector", "parallel", "true", "false"}
)
_RESERVED = KEYWORDS | set(BUILTIN_DECORATORS) | set(DECORATOR_ALIASES)

# Characters that stress string escaping: quotes, backslashes, line breaks, controls, a BOM,
# a line separator, a combining mark, CJK and an astral-plane emoji.
_ODD = '"\\\n\r\t\x00\x01\x1f\x7f\x85\ufeff\u2028\u0301中😀 #()'


def names() -> st.SearchStrategy[str]:
    """Identifiers ``[A-Za-z_][A-Za-z0-9_]*`` (1..10 characters) that are not reserved."""
    return st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,9}", fullmatch=True).filter(
        lambda n: n not in _RESERVED
    )


def values() -> st.SearchStrategy[int | float | str | bool]:
    """Literal argument values of every type the language has."""
    strings = st.text(
        alphabet=st.one_of(st.sampled_from(_ODD), st.characters(exclude_categories=("Cs",))),
        max_size=8,
    )
    return st.one_of(
        st.integers(min_value=-(10**12), max_value=10**12),
        st.floats(allow_nan=False, allow_infinity=False),
        strings,
        st.booleans(),
        names().map(Ref),
    )


def leaves(
    names: st.SearchStrategy[str] | SequenceABC[str] | None = None,
) -> st.SearchStrategy[Leaf]:
    """Leaves with 0..3 literal arguments."""
    name_strategy = _names_from(names)
    return st.builds(Leaf, name_strategy, st.lists(values(), max_size=3).map(tuple))


def _names_from(names) -> st.SearchStrategy[str]:
    if names is None:
        return globals()["names"]()
    if isinstance(names, st.SearchStrategy):
        return names
    return st.sampled_from(list(names))


def _decorator(child: st.SearchStrategy[Node]) -> st.SearchStrategy[Decorator]:
    builtin = st.one_of(
        st.sampled_from(["not", "force_success", "force_failure"]).map(lambda n: (n, ())),
        st.tuples(st.sampled_from(["repeat", "retry"]), st.integers(1, 5).map(lambda k: (k,))),
    )
    custom = st.tuples(names(), st.lists(values(), max_size=2).map(tuple))
    return st.builds(
        lambda head, c: Decorator(head[0], head[1], c), st.one_of(builtin, custom), child
    )


def nodes(
    leaves: st.SearchStrategy[Node] | None = None,
    max_leaves: int = 12,
    memory: bool = True,
    parallel: bool = True,
    decorators: bool = True,
) -> st.SearchStrategy[Node]:
    """Random behaviour trees over ``leaves``."""
    base = globals()["leaves"]() if leaves is None else leaves
    memory_flag = st.booleans() if memory else st.just(False)

    def extend(children: st.SearchStrategy[Node]) -> st.SearchStrategy[Node]:
        kids = st.lists(children, max_size=4).map(tuple)
        options = [
            st.builds(Sequence, kids, memory_flag),
            st.builds(Fallback, kids, memory_flag),
        ]
        if parallel:
            options.append(
                st.lists(children, min_size=1, max_size=4).flatmap(
                    lambda cs: st.integers(1, len(cs)).map(lambda m: Parallel(m, cs))
                )
            )
        if decorators:
            options.append(_decorator(children))
        return st.one_of(options)

    return st.recursive(base, extend, max_leaves=max_leaves)


def modules(
    nodes: st.SearchStrategy[Node] | None = None, max_trees: int = 3, imports: bool = True
) -> st.SearchStrategy[Module]:
    """Random modules: imports, then 1..``max_trees`` uniquely named trees."""
    bodies = globals()["nodes"]() if nodes is None else nodes
    import_list = (
        st.lists(
            st.one_of(
                st.builds(Import, names(), st.just(False)),
                st.builds(
                    Import, st.from_regex(r"[a-z_/]{1,12}\.bt", fullmatch=True), st.just(True)
                ),
            ),
            max_size=3,
        )
        if imports
        else st.just([])
    )
    params = st.lists(names(), max_size=2, unique=True)
    trees = st.lists(
        st.tuples(names(), bodies, params),
        min_size=1,
        max_size=max_trees,
        unique_by=lambda t: t[0],
    ).map(lambda triples: [TreeDef(n, b, p) for n, b, p in triples])
    return st.builds(Module, import_list, trees)
