"""The abstract syntax tree of ``.bt`` source.

One small class per node kind, in the manner of CPython's ``ast`` module: each class names its
structural fields in ``_fields``; source positions are kept beside the fields in ``span`` and take
no part in equality.  Nodes are immutable and hashable, and equality is structural, so two trees
that print the same compare equal (the learner's fitness cache relies on it).  Hashes are computed
once, bottom-up, at construction; equality and the walkers are iterative, so trees 10,000 levels
deep need no recursion.

Subtrees are addressed by paths: a tuple of child indices from a root (``()`` is the root itself).
:func:`breadth_first` enumerates ``(address, node)`` pairs, :func:`get` fetches the subtree at an
address and :func:`replace` returns a new tree with one subtree swapped (path copying: everything
off the path is shared).  The GP operators are built on these three.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from typing import Any, ClassVar, NamedTuple, Union

from btc.display import svg

__all__ = [
    "Span",
    "Comment",
    "Node",
    "Module",
    "Import",
    "TreeDef",
    "Control",
    "Sequence",
    "Fallback",
    "Parallel",
    "Decorator",
    "Leaf",
    "Value",
    "Ref",
    "DECORATOR_ALIASES",
    "BUILTIN_DECORATORS",
    "STATELESS_DECORATORS",
    "STARRED_DECORATORS",
    "keeps_state",
    "is_stateless",
    "walk",
    "breadth_first",
    "get",
    "replace",
    "bind",
    "size",
    "depth",
    "Numbering",
    "NodeVisitor",
    "NodeTransformer",
    "method_table",
]


class Ref(NamedTuple):
    """A blackboard port argument, ``{key}`` in source: the leaf reads (input port) or writes
    (output port) the blackboard entry ``key`` instead of taking a literal."""

    key: str

    def __repr__(self) -> str:
        return f"Ref({self.key!r})"


#: An argument: an int, float, str or bool literal, or a blackboard reference ``{key}``.
Value = Union[int, float, str, bool, Ref]  # noqa: UP007 (a runtime alias)

#: Spellings that mean the same decorator; the AST stores the canonical name.
DECORATOR_ALIASES: dict[str, str] = {"invert": "not"}

#: Decorators every file has, with their parameter types.
BUILTIN_DECORATORS: dict[str, tuple[type, ...]] = {
    "not": (),
    "force_success": (),
    "force_failure": (),
    "repeat": (int,),
    "retry": (int,),
    # BehaviorTree.CPP's Repeat and RetryUntilSuccessful (docs/semantics.md); -1 is "forever".
    "repeat*": (int,),
    "retry*": (int,),
}

#: The built-in decorators that keep no state between ticks: each maps its child's status
#: (docs/semantics.md).  ``repeat`` and ``retry`` (and their starred forms) count, and a
#: vocabulary decorator may keep state, so every other decorator is an instance of its own.
STATELESS_DECORATORS = frozenset({"not", "force_success", "force_failure"})

#: The built-in decorators whose names end in ``*`` (BehaviorTree.CPP's forms): not names.
STARRED_DECORATORS = frozenset(name for name in BUILTIN_DECORATORS if name.endswith("*"))


class Span(NamedTuple):
    """Where a node stands in its file: 1-based lines and columns; ``end_column`` is exclusive."""

    line: int
    column: int
    end_line: int
    end_column: int


class Comment(NamedTuple):
    """A ``# ...`` comment: its position and its text (including the ``#``)."""

    line: int
    column: int
    text: str


def _value_key(value: Value) -> tuple[str, Any]:
    # 1 == 1.0 == True in Python, and 0.0 == -0.0, but they print differently: the key keeps
    # the type and, for floats, the exact repr.
    if isinstance(value, Ref):
        return ("ref", value.key)
    if isinstance(value, float):
        return ("float", repr(value))
    return (type(value).__name__, value)


#: Literal types whose value is its own key part (what :func:`_value_key` gives them).
_PLAIN_VALUES = (str, int, bool)


def _checked_args(args: Iterable[Any]) -> tuple[tuple[Value, ...], tuple]:
    """``args`` checked (:func:`_check_value`) and their key parts (:func:`_value_key`), with
    the common literals (names, ints) taken without the calls: building a node is per-node
    work for a 100,000-node file (issue 13)."""
    args = tuple(args)
    keys = []
    for a in args:
        kind = a.__class__
        if kind in _PLAIN_VALUES:
            # hash(-1) == hash(-2) in CPython: without the marker, obstacle(-1, 0) and
            # obstacle(-2, 0) would share a hash and every dict of nodes would compare them
            # deeply (a third of a level's receptive field collided, issue 22).
            keys.append(("int", -1, 0) if a == -1 and kind is int else (kind.__name__, a))
        else:
            keys.append(_value_key(_check_value(a)))
    return args, tuple(keys)


def _check_value(value: Any) -> Value:
    if isinstance(value, Ref):
        if not isinstance(value.key, str) or not value.key.isidentifier():
            raise ValueError(f"blackboard key {value.key!r} is not a name")
        return value
    if isinstance(value, bool | int | str):
        return value
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"argument {value!r} is not a finite number")
        return value
    raise TypeError(f"argument {value!r} is not an int, float, str or bool literal")


class Node:
    """Base of all nodes.

    Subclasses define ``_fields`` (the structural fields, in order) and build themselves through
    :meth:`_init`.  ``children`` is the tuple of child nodes used by the walkers and addresses.
    """

    __slots__ = ("span", "_hash", "_key", "_size")
    _fields: ClassVar[tuple[str, ...]] = ()

    span: Span | None
    _hash: int
    _key: tuple

    def _init(self, key: tuple, span: Span | None, **fields: Any) -> None:
        setattr_ = object.__setattr__
        for name, value in fields.items():
            setattr_(self, name, value)
        setattr_(self, "span", span)
        setattr_(self, "_key", key)
        setattr_(
            self, "_hash", hash((type(self).__name__, key, tuple(c._hash for c in self.children)))
        )

    @property
    def children(self) -> tuple[Node, ...]:
        return ()

    def with_children(self, children: Iterable[Node]) -> Node:
        """A copy of this node with other children (same kind, same scalar fields)."""
        raise TypeError(f"{type(self).__name__} has no children")

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{type(self).__name__} nodes are immutable; use btc.ast.replace")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"{type(self).__name__} nodes are immutable")

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if not isinstance(other, Node):
            return NotImplemented
        stack = [(self, other)]
        while stack:
            a, b = stack.pop()
            if type(a) is not type(b) or a._hash != b._hash or a._key != b._key:
                return False
            ca, cb = a.children, b.children
            if len(ca) != len(cb):
                return False
            for x, y in zip(ca, cb, strict=True):
                # Shared subtrees (path copying, the learner's candidates) need no walk.
                if x is not y:
                    if x._hash != y._hash:
                        return False
                    stack.append((x, y))
        return True

    def __ne__(self, other: object) -> bool:
        result = self.__eq__(other)
        return result if result is NotImplemented else not result

    def __reduce__(self):
        return (_rebuild, (type(self), tuple(getattr(self, f) for f in self._fields), self.span))

    def __repr__(self) -> str:
        if size(self) > 200:
            return f"<{type(self).__name__} of {size(self)} nodes>"
        args = ", ".join(f"{f}={getattr(self, f)!r}" for f in self._fields)
        return f"{type(self).__name__}({args})"

    def _repr_svg_(self) -> str | None:  # Jupyter (btc.display: the renderer is layers above)
        return svg(self)


def _rebuild(cls: type[Node], values: tuple, span: Span | None) -> Node:
    node = cls(*values)
    object.__setattr__(node, "span", span)
    return node


class Leaf(Node):
    """An action, a condition, or a reference to another tree, with literal arguments.

    Which of these a name is depends on the vocabularies and trees in scope, so the parser cannot
    tell; the checker resolves it.
    """

    __slots__ = ("name", "args")
    _fields = ("name", "args")
    name: str
    args: tuple[Value, ...]

    def __init__(self, name: str, args: Iterable[Value] = (), *, span: Span | None = None) -> None:
        args, keys = _checked_args(args)
        key = (name, keys)
        # _init written out (a leaf has no children)
        set_ = object.__setattr__
        set_(self, "name", name)
        set_(self, "args", args)
        set_(self, "span", span)
        set_(self, "_key", key)
        set_(self, "_hash", hash((type(self).__name__, key, ())))


class Decorator(Node):
    """A node with one child whose status it transforms (``not``, ``repeat(3)``, ...)."""

    __slots__ = ("name", "args", "child")
    _fields = ("name", "args", "child")
    name: str
    args: tuple[Value, ...]
    child: Node

    def __init__(
        self, name: str, args: Iterable[Value], child: Node, *, span: Span | None = None
    ) -> None:
        if not isinstance(child, Node):
            raise TypeError("a decorator's child must be a node")
        name = DECORATOR_ALIASES.get(name, name)
        args, keys = _checked_args(args)
        key = (name, keys)
        # _init written out (one child)
        set_ = object.__setattr__
        set_(self, "name", name)
        set_(self, "args", args)
        set_(self, "child", child)
        set_(self, "span", span)
        set_(self, "_key", key)
        set_(self, "_hash", hash((type(self).__name__, key, (child._hash,))))

    @property
    def children(self) -> tuple[Node, ...]:
        return (self.child,)

    def with_children(self, children: Iterable[Node]) -> Decorator:
        (child,) = children
        return Decorator(self.name, self.args, child, span=self.span)


class Control(Node):
    """Base of the composite nodes (sequence, fallback, parallel)."""

    __slots__ = ("_children",)
    #: The keyword that introduces this kind in source.
    keyword: ClassVar[str] = ""

    @property
    def children(self) -> tuple[Node, ...]:
        return self._children


def _check_children(children: Iterable[Node]) -> tuple[Node, ...]:
    children = tuple(children)
    for c in children:
        if not isinstance(c, Node):
            raise TypeError(f"a child must be a node, not {type(c).__name__}")
    return children


class Sequence(Control):
    """Ticks children left to right; returns the first FAILURE or RUNNING, else SUCCESS.

    Reactive (every tick starts again from the first child) unless ``memory`` is true, in which
    case a RUNNING child is resumed on the next tick (BehaviorTree.CPP's ``Sequence``).
    """

    __slots__ = ("memory",)
    _fields = ("children", "memory")
    keyword = "sequence"
    memory: bool

    def __init__(
        self, children: Iterable[Node], memory: bool = False, *, span: Span | None = None
    ) -> None:
        self._init((bool(memory),), span, _children=_check_children(children), memory=bool(memory))

    def with_children(self, children: Iterable[Node]) -> Sequence:
        return Sequence(children, self.memory, span=self.span)


class Fallback(Control):
    """Ticks children left to right; returns the first SUCCESS or RUNNING, else FAILURE."""

    __slots__ = ("memory",)
    _fields = ("children", "memory")
    keyword = "fallback"
    memory: bool

    def __init__(
        self, children: Iterable[Node], memory: bool = False, *, span: Span | None = None
    ) -> None:
        self._init((bool(memory),), span, _children=_check_children(children), memory=bool(memory))

    def with_children(self, children: Iterable[Node]) -> Fallback:
        return Fallback(children, self.memory, span=self.span)


class Parallel(Control):
    """Ticks all N children; SUCCESS if at least ``threshold`` succeed, FAILURE if more than
    N - ``threshold`` fail, else RUNNING.

    With ``memory`` (``parallel*``, BehaviorTree.CPP's ``Parallel``) children that finished are
    not ticked again until the node completes, the node decides after each child, and halts the
    children still running when it does (docs/semantics.md)."""

    __slots__ = ("threshold", "memory")
    _fields = ("threshold", "children", "memory")
    keyword = "parallel"
    threshold: int
    memory: bool

    def __init__(
        self,
        threshold: int,
        children: Iterable[Node],
        memory: bool = False,
        *,
        span: Span | None = None,
    ) -> None:
        if isinstance(threshold, bool) or not isinstance(threshold, int):
            raise TypeError("parallel's threshold must be an int")
        key = (threshold, True) if memory else (threshold,)
        self._init(
            key,
            span,
            _children=_check_children(children),
            threshold=threshold,
            memory=bool(memory),
        )

    def with_children(self, children: Iterable[Node]) -> Parallel:
        return Parallel(self.threshold, children, self.memory, span=self.span)


class TreeDef(Node):
    """``tree NAME: BODY``, or ``tree NAME(PARAM, ...): BODY``: a tree with parameters, which
    its body uses as blackboard ports ``{PARAM}`` and each reference binds (a literal, or a
    key of the caller's blackboard: remapping)."""

    __slots__ = ("name", "body", "params")
    _fields = ("name", "body", "params")
    name: str
    body: Node
    params: tuple[str, ...]

    def __init__(
        self, name: str, body: Node, params: Iterable[str] = (), *, span: Span | None = None
    ) -> None:
        if not isinstance(body, Node):
            raise TypeError("a tree's body must be a node")
        params = tuple(params)
        if not all(isinstance(p, str) and p.isidentifier() for p in params):
            raise ValueError(f"tree parameters must be names, not {params!r}")
        self._init((name, params), span, name=name, body=body, params=params)

    @property
    def children(self) -> tuple[Node, ...]:
        return (self.body,)

    def with_children(self, children: Iterable[Node]) -> TreeDef:
        (body,) = children
        return TreeDef(self.name, body, self.params, span=self.span)


class Import(Node):
    """``import NAME`` (a registered vocabulary) or ``import "PATH"`` (another ``.bt`` file)."""

    __slots__ = ("target", "is_file")
    _fields = ("target", "is_file")
    target: str
    is_file: bool

    def __init__(self, target: str, is_file: bool = False, *, span: Span | None = None) -> None:
        self._init((target, bool(is_file)), span, target=target, is_file=bool(is_file))


class Module(Node):
    """A whole file: its imports and its trees.  The first tree (or the one named ``main``) is
    the root.  ``filename`` and ``comments`` are kept beside the fields, like spans."""

    __slots__ = ("imports", "trees", "filename", "comments", "source")
    _fields = ("imports", "trees")
    imports: tuple[Import, ...]
    trees: tuple[TreeDef, ...]
    filename: str | None
    comments: tuple[Comment, ...]
    source: str | None

    def __init__(
        self,
        imports: Iterable[Import] = (),
        trees: Iterable[TreeDef] = (),
        *,
        filename: str | None = None,
        comments: Iterable[Comment] = (),
        source: str | None = None,
        span: Span | None = None,
    ) -> None:
        imports = tuple(imports)
        trees = tuple(trees)
        if not all(isinstance(i, Import) for i in imports):
            raise TypeError("imports must be Import nodes")
        if not all(isinstance(t, TreeDef) for t in trees):
            raise TypeError("trees must be TreeDef nodes")
        self._init(
            (),
            span,
            imports=imports,
            trees=trees,
            filename=filename,
            comments=tuple(comments),
            source=source,
        )

    @property
    def children(self) -> tuple[Node, ...]:
        return self.imports + self.trees

    def with_children(self, children: Iterable[Node]) -> Module:
        children = tuple(children)
        imports = tuple(c for c in children if isinstance(c, Import))
        trees = tuple(c for c in children if isinstance(c, TreeDef))
        return Module(
            imports,
            trees,
            filename=self.filename,
            comments=self.comments,
            source=self.source,
            span=self.span,
        )

    def tree(self, name: str | None = None) -> TreeDef:
        """The tree called ``name``; by default the root tree (``main``, else the first)."""
        if name is None:
            for t in self.trees:
                if t.name == "main":
                    return t
            if not self.trees:
                raise KeyError("the module has no trees")
            return self.trees[0]
        for t in self.trees:
            if t.name == name:
                return t
        raise KeyError(name)

    @property
    def root(self) -> TreeDef:
        return self.tree()


# ---------------------------------------------------------------------------------------------
# Walking and addressing


def bind(body: Node, bindings: dict[str, Value]) -> Node:
    """``body`` with the blackboard ports ``{name}`` of ``bindings`` replaced by their values
    (a literal, or another ``Ref``): how a reference ``sub("bin")`` or ``sub({goal})`` passes
    arguments to ``tree sub(place): ...``.  Iterative; unchanged subtrees are shared."""
    if not bindings:
        return body
    order: list[Node] = []
    stack = [body]
    while stack:
        n = stack.pop()
        order.append(n)
        stack.extend(n.children)
    done: dict[int, Node] = {}
    for n in reversed(order):
        children = tuple(done[id(c)] for c in n.children)
        if isinstance(n, Leaf | Decorator):
            args = tuple(bindings.get(a.key, a) if isinstance(a, Ref) else a for a in n.args)
            if isinstance(n, Leaf):
                new: Node = Leaf(n.name, args, span=n.span) if args != n.args else n
            else:
                child = children[0]
                same = args == n.args and child is n.child
                new = n if same else Decorator(n.name, args, child, span=n.span)
        elif any(c is not o for c, o in zip(children, n.children, strict=True)):
            new = n.with_children(children)
        else:
            new = n
        done[id(n)] = new
    return done[id(body)]


def walk(node: Node) -> Iterator[Node]:
    """Every node below ``node`` (itself included), breadth-first, like :func:`ast.walk`."""
    todo = deque([node])
    while todo:
        n = todo.popleft()
        yield n
        todo.extend(n.children)


def breadth_first(node: Node) -> Iterator[tuple[tuple[int, ...], Node]]:
    """``(address, subtree)`` for every subtree, breadth-first, left to right (root: ``()``)."""
    todo: deque[tuple[tuple[int, ...], Node]] = deque([((), node)])
    while todo:
        address, n = todo.popleft()
        yield address, n
        for i, child in enumerate(n.children):
            todo.append((address + (i,), child))


def get(node: Node, address: Iterable[int]) -> Node:
    """The subtree at ``address`` (a path of child indices) below ``node``."""
    for i in address:
        children = node.children
        if not 0 <= i < len(children):
            raise IndexError(f"no child {i} in {type(node).__name__}")
        node = children[i]
    return node


def replace(node: Node, address: Iterable[int], new: Node | None) -> Node | None:
    """A copy of ``node`` with the subtree at ``address`` replaced by ``new``.

    With ``new=None`` the subtree is removed from its parent's children (a control node may end
    up with none; a decorator or tree cannot lose its only child, which raises ``ValueError``).
    Replacing the root returns ``new``.  Nodes off the path are shared, not copied.
    """
    address = tuple(address)
    if not address:
        return new
    path = [node]
    for i in address[:-1]:
        path.append(get(path[-1], (i,)))
    parent = path[-1]
    last = address[-1]
    children = list(parent.children)
    if not 0 <= last < len(children):
        raise IndexError(f"no child {last} in {type(parent).__name__}")
    if new is None:
        if not isinstance(parent, Control | Module):
            raise ValueError(f"cannot remove the only child of a {type(parent).__name__}")
        del children[last]
    else:
        children[last] = new
    rebuilt: Node = parent.with_children(children)
    for depth_ in range(len(address) - 2, -1, -1):
        up = path[depth_]
        siblings = list(up.children)
        siblings[address[depth_]] = rebuilt
        rebuilt = up.with_children(siblings)
    return rebuilt


def size(node: Node) -> int:
    """Number of nodes in the subtree (imports and tree definitions count as nodes too).

    Kept on each node once measured (nodes are immutable): the learner asks for the sizes of
    candidates that share most of their subtrees (issue 22)."""
    try:
        return node._size
    except AttributeError:
        pass
    set_ = object.__setattr__
    # Post-order without recursion: a node is measured once all its children are.
    stack: list[tuple[Node, bool]] = [(node, False)]
    while stack:
        n, ready = stack.pop()
        if ready:
            total = 1
            for c in n.children:
                total += c._size
            set_(n, "_size", total)
            continue
        if hasattr(n, "_size"):
            continue
        stack.append((n, True))
        stack.extend((c, False) for c in n.children if not hasattr(c, "_size"))
    return node._size


def depth(node: Node) -> int:
    """Height of the subtree: 1 for a leaf."""
    best = 0
    stack = [(node, 1)]
    while stack:
        n, d = stack.pop()
        best = max(best, d)
        stack.extend((c, d + 1) for c in n.children)
    return best


class Numbering:
    """Preorder numbers of the nodes below a node (the ids :func:`btc.names.numbered_id` of
    nodes deeper than ``btc.names.MAX_ADDRESS``): the node itself is 0, a node comes before its
    children, children left to right, so child ``i`` of a node numbered ``k`` is numbered
    ``k + offsets(node)[i]``: one plus the sizes of its elder siblings.

    Sizes and offsets are kept per node object, which is right for shared objects (the same
    subtree object used twice has one size wherever it stands) while the numbers are those of
    positions in the walk.  Each distinct object is measured once, without recursion, so
    numbering a 10,000-deep tree is linear; the objects measured are kept alive with their
    figures (the figures are filed under ``id``)."""

    __slots__ = ("_sizes", "_offsets")

    def __init__(self) -> None:
        self._sizes: dict[int, tuple[Node, int]] = {}
        self._offsets: dict[int, tuple[Node, tuple[int, ...]]] = {}

    def size(self, node: Node) -> int:
        """Number of nodes in the subtree (as :func:`size`), remembered for every node below."""
        sizes = self._sizes
        known = sizes.get(id(node))
        if known is not None:
            return known[1]
        stack: list[tuple[Node, bool]] = [(node, False)]
        while stack:
            n, children_done = stack.pop()
            if id(n) in sizes:  # a shared object, measured on another path
                continue
            kids = n.children
            if children_done:
                sizes[id(n)] = (n, 1 + sum(sizes[id(c)][1] for c in kids))
            else:
                stack.append((n, True))
                stack.extend((c, False) for c in kids if id(c) not in sizes)
        return sizes[id(node)][1]

    def offsets(self, node: Node) -> tuple[int, ...]:
        """How much the number of each child of ``node`` exceeds the number of ``node``."""
        known = self._offsets.get(id(node))
        if known is not None:
            return known[1]
        out = []
        at = 1
        for child in node.children:
            out.append(at)
            at += self.size(child)
        self._offsets[id(node)] = (node, tuple(out))
        return tuple(out)

    def number(self, node: Node, address: Iterable[int]) -> int:
        """The number of the node at ``address`` below ``node`` (``IndexError`` if none)."""
        number = 0
        for i in address:
            offsets = self.offsets(node)
            if not 0 <= i < len(offsets):
                raise IndexError(f"no child {i} in {type(node).__name__}")
            number += offsets[i]
            node = node.children[i]
        return number

    def address(self, node: Node, number: int) -> tuple[int, ...]:
        """The address below ``node`` of the node numbered ``number`` (``IndexError`` if
        none): the inverse of :meth:`number`, a binary search among each node's children."""
        if not 0 <= number < self.size(node):
            raise IndexError(f"no node {number} in a subtree of {self.size(node)} nodes")
        path = []
        while number:
            offsets = self.offsets(node)
            i = bisect_right(offsets, number) - 1
            path.append(i)
            number -= offsets[i]
            node = node.children[i]
        return tuple(path)


def keeps_state(node: Node) -> bool:
    """Whether ``node`` itself (not its children) keeps state between ticks by its kind: a
    memory control (``sequence*``, ``fallback*``, ``parallel*``) or a decorator other than
    :data:`STATELESS_DECORATORS`.  A leaf keeps state when its vocabulary entry is a class
    (``Entry.stateful``), and a tree reference when the referenced tree does: the checker knows
    those, this module does not."""
    if isinstance(node, Control):
        return bool(getattr(node, "memory", False))
    if isinstance(node, Decorator):
        return node.name not in STATELESS_DECORATORS
    return False


def is_stateless(node: Node, stateful_leaf: Callable[[Leaf], bool] | None = None) -> bool:
    """Whether no node of the subtree keeps state between ticks (:func:`keeps_state`; leaves
    keep state when ``stateful_leaf(leaf)`` says so, by default never).  Iterative."""
    for n in walk(node):
        if keeps_state(n):
            return False
        if stateful_leaf is not None and isinstance(n, Leaf) and stateful_leaf(n):
            return False
    return True


# ---------------------------------------------------------------------------------------------
# Visitors, in the manner of ast.NodeVisitor / ast.NodeTransformer.  generic_visit recurses, one
# frame per level: btc's own walkers over whole trees use visit() per node from an explicit stack
# (btc.formatter), so that no command recurses in proportion to a tree's depth (issue 13).


class NodeVisitor:
    """Calls ``visit_<ClassName>`` for each node; :meth:`generic_visit` visits the children.

    A node of a subclass goes to the method of its nearest class that has one (``visit_Control``
    takes the sequences, fallbacks and parallels a visitor has no method of their own for).  The
    method is looked up once per visitor class and node class and kept (a visitor that writes
    100,000 nodes dispatches 100,000 times): define ``visit_`` methods on the class, not on an
    object."""

    def visit(self, node: Node) -> Any:
        try:
            table = self._visit_table
        except AttributeError:
            table = self._visit_table = _visit_table(type(self))
        method = table.get(type(node))
        if method is None:
            method = table[type(node)] = _visit_method(type(self), type(node))
        return method(self, node)

    def generic_visit(self, node: Node) -> Any:
        for child in node.children:
            self.visit(child)
        return None


def _visit_table(visitor: type) -> dict[type, Callable[[Any, Node], Any]]:
    """Node class -> method, kept on each visitor class itself (not inherited: a subclass may
    define other methods), so that it lives as long as the class and its objects share it."""
    table = visitor.__dict__.get("_visit_methods")
    if table is None:
        table = {}
        type.__setattr__(visitor, "_visit_methods", table)
    return table


def _visit_method(visitor: type, node: type, prefix: str = "visit_") -> Callable[[Any, Node], Any]:
    for klass in node.__mro__:
        method = getattr(visitor, prefix + klass.__name__, None)
        if method is not None:
            return method
    return visitor.generic_visit


def method_table(visitor: type, prefix: str) -> dict[type, Callable[..., Any]]:
    """Node class -> the function ``<prefix><ClassName>`` of ``visitor`` (of the node's nearest
    class that has one, else ``visitor.generic_visit``), filled as classes are met and kept on
    ``visitor`` itself, as :class:`NodeVisitor` keeps ``visit_``.  For a visitor with several
    families of methods taking more than the node (btc.compiler's ``gen_``, ``bool_``...)::

        self._gen = method_table(type(self), "gen_")  # once, in __init__
        self._gen[type(node)](self, node, frame)  # at each node
    """
    tables = visitor.__dict__.get("_method_tables")
    if tables is None:
        tables = {}
        type.__setattr__(visitor, "_method_tables", tables)
    table = tables.get(prefix)
    if table is None:
        table = tables[prefix] = _MethodTable(visitor, prefix)
    return table


class _MethodTable(dict):
    __slots__ = ("visitor", "prefix")

    def __init__(self, visitor: type, prefix: str) -> None:
        super().__init__()
        self.visitor = visitor
        self.prefix = prefix

    def __missing__(self, node: type) -> Callable[..., Any]:
        method = self[node] = _visit_method(self.visitor, node, self.prefix)
        return method


class NodeTransformer(NodeVisitor):
    """A visitor whose methods return a replacement node (or ``None`` to drop a child of a
    control node).  :meth:`generic_visit` rebuilds a node whose children changed."""

    def generic_visit(self, node: Node) -> Node:
        old = node.children
        if not old:
            return node
        new = []
        changed = False
        for child in old:
            result = self.visit(child)
            if result is not child:
                changed = True
            if result is not None:
                new.append(result)
        return node.with_children(new) if changed else node
