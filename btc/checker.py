"""The checker: names, arities, types and tree references, against vocabularies.

:func:`check` returns a :class:`Report` holding every problem found (errors and warnings, in
source order) and, when there are no errors, the :class:`Program` the compiler and the
interpreter run: the root tree, every tree in scope (this file's and imported files'), and the
vocabulary entry each leaf and decorator name stands for.

What is checked:

- ``import NAME`` names a vocabulary (passed in, registered, standard library, or installed);
  ``import "file.bt"`` names a readable ``.bt`` file, relative to the importing file.
- Every leaf name is an action, a condition or a tree in scope ("did you mean ...?" otherwise),
  with the right number and types of literal arguments; tree references take no arguments.
- Every decorator name is a built-in decorator (``not``, ``force_success``, ``force_failure``,
  ``repeat(n)``, ``retry(n)``) or a vocabulary decorator, with valid arguments.
- ``parallel(m)`` over N children has 1 <= m <= N.
- Tree names are unique, do not shadow vocabulary names, and references are not recursive.
- Sharing stays in proportion: the root with its references expanded compiles to at most
  ``max(16 x source, 100,000)`` nodes (``max(4 x source, 1,024)`` with state), and one tick of
  it visits at most :func:`tick_limit` nodes (``Program.tick_visits``).
- Warnings: trees the root never uses, empty sequences and fallbacks.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from btc import ast
from btc.errors import Diagnostic
from btc.names import xml_id
from btc.scope import Scope, suggest
from btc.vocabulary import Entry, Vocabulary

__all__ = ["check", "Report", "Program", "BUILTIN_DECORATORS"]

BUILTIN_DECORATORS = ast.BUILTIN_DECORATORS


@dataclass
class Program:
    """A checked set of trees, ready to compile or interpret."""

    root: ast.TreeDef
    trees: dict[str, ast.TreeDef]
    entries: dict[str, Entry]
    module: ast.Module
    vocabularies: list[Vocabulary] = field(default_factory=list)
    #: The module (file) each tree was defined in, for runtime errors that name a place.
    tree_modules: dict[str, ast.Module] = field(default_factory=dict)
    #: The type of each blackboard key, from the ports that use it.
    key_types: dict[str, type] = field(default_factory=dict)

    #: The root tree with every reference expanded in place: (nodes, stateful nodes, depth).
    #: Ticking costs up to ``nodes`` leaf calls; the compiler sizes its stacks by ``depth``.
    expanded: tuple[int, int, int] = (0, 0, 0)
    #: For each tree the root reaches: (nodes, stateful nodes, depth) with its references
    #: expanded, and the nodes one instance of it compiles to (trees without state once).
    sizes: dict[str, tuple[int, int, int, int]] = field(default_factory=dict)
    #: The most nodes one tick of the root can visit (every child ticked, references expanded,
    #: ``repeat*``/``retry*`` children once more; saturates at ``TICK_SATURATION``), at most
    #: :func:`tick_limit` of the source (docs/semantics.md, "The cost of a tick").
    tick_visits: int = 0

    #: bodies of parameterised trees with a reference's arguments bound, by reference
    bound: dict[tuple, ast.Node] = field(default_factory=dict, repr=False)

    def module_of(self, tree: str) -> ast.Module:
        return self.tree_modules.get(tree, self.module)

    def body_of(self, reference: ast.Leaf) -> ast.Node:
        """The body a reference ticks: the tree's, with its parameters bound to the
        reference's arguments (the same object for equal references)."""
        tree = self.trees[reference.name]
        if not tree.params:
            return tree.body
        key = (reference.name, reference._key)
        body = self.bound.get(key)
        if body is None:
            body = ast.bind(tree.body, dict(zip(tree.params, reference.args, strict=True)))
            self.bound[key] = body
        return body

    def kind(self, name: str) -> str | None:
        if name in self.trees:
            return "tree"
        entry = self.entries.get(name)
        return entry.kind if entry is not None else None


@dataclass
class Report:
    """What :func:`check` found."""

    diagnostics: list[Diagnostic]
    program: Program | None
    kinds: dict[str, str] = field(default_factory=dict)
    #: the names in scope the module was checked against (its trees, its imports' trees and
    #: vocabularies, the modules read), even when there are errors: what an editor resolves
    #: names with (``btc lsp``)
    scope: Scope | None = field(default=None, repr=False)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "error"]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "warning"]

    @property
    def ok(self) -> bool:
        return not self.errors

    def kind(self, name: str) -> str | None:
        """What ``name`` means in the checked file: action, condition, decorator, tree."""
        return self.kinds.get(name)

    def raise_for_errors(self) -> Program:
        """The program, or the first error raised as a :class:`btc.BTCheckError`."""
        if self.errors or self.program is None:
            from btc.errors import BTCheckError

            first = self.errors[0] if self.errors else Diagnostic("nothing to check")
            error = BTCheckError(
                first.message,
                filename=first.filename,
                line=first.line,
                column=first.column,
                source=first.source,
                end_column=first.end_column,
            )
            error.diagnostics = self.diagnostics  # type: ignore[attr-defined]
            raise error
        return self.program


class _Checker(Scope):
    """Checks a module against its :class:`btc.scope.Scope` (the names it can use), reporting
    into the scope's diagnostics."""

    def __init__(
        self,
        module: ast.Module,
        vocabularies: Sequence[Vocabulary],
        base_path: str | None,
        read: Callable[[Path], ast.Module] | None = None,
    ) -> None:
        super().__init__(module, vocabularies, base_path, read)
        self.kinds: dict[str, str] = {}
        #: blackboard key -> (type, the leaf that decided it, its module)
        self.keys: dict[str, tuple[type, ast.Node, ast.Module]] = {}
        #: parameters of the tree being checked, and (tree, parameter) -> (type, direction)
        self.params: tuple[str, ...] = ()
        self.tree_name = ""
        self.root_name: str | None = None
        self.param_uses: dict[tuple[str, str], tuple[type, str]] = {}

    # -- checking ------------------------------------------------------------------------------

    def run(self, tree_name: str | None) -> Report:
        self.load()
        if not self.module.trees:
            self.report("the file defines no tree", None, self.module)
            return Report(self.diagnostics, None, self.kinds, self)

        for name, entry in self.entries.items():
            self.kinds[name] = entry.kind
        for name in self.trees:
            self.kinds[name] = "tree"
            entry = self.entries.get(name)
            if entry is not None:
                self.report(
                    f"tree '{name}' has the name of the {entry.kind} '{name}' of vocabulary "
                    f"'{entry.vocabulary}'; rename the tree",
                    self.trees[name],
                    self.tree_module[name],
                )

        references: dict[str, list[tuple[str, ast.Leaf]]] = {}
        for name, tree in self.trees.items():
            references[name] = self.check_tree(tree, self.tree_module[name])
        for name, refs in references.items():
            for _, leaf in refs:
                self.check_reference_args(leaf, self.tree_module[name])

        try:
            root = self.module.tree(tree_name)
        except KeyError:
            self.report(
                f"no tree named '{tree_name}'{suggest(tree_name or '', list(self.trees))}",
                None,
                self.module,
            )
            return Report(self.diagnostics, None, self.kinds, self)

        recursive = len(self.diagnostics)
        self.check_recursion(references)
        expanded = (0, 0, 0)
        sizes: dict[str, tuple[int, int, int, int]] = {}
        visits = 0
        if len(self.diagnostics) == recursive:  # a recursive reference expands forever
            expanded, sizes, visits = self.check_expansion(root, references)
        reachable = self.reachable(root.name, references)
        if tree_name is None:
            for tree in self.module.trees:
                if tree.name not in reachable:
                    self.report(
                        f"tree '{tree.name}' is never used by the root tree '{root.name}'",
                        tree,
                        self.module,
                        "warning",
                    )
        self.diagnostics.sort(key=_position)
        program = None
        if not any(d.severity == "error" for d in self.diagnostics):
            program = Program(
                root,
                dict(self.trees),
                dict(self.entries),
                self.module,
                self.vocabs,
                dict(self.tree_module),
                {key: kind for key, (kind, _, _) in self.keys.items()},
                expanded=expanded,
                sizes=sizes,
                tick_visits=visits,
            )
        return Report(self.diagnostics, program, self.kinds, self)

    def check_tree(self, tree: ast.TreeDef, module: ast.Module) -> list[tuple[str, ast.Leaf]]:
        refs: list[tuple[str, ast.Leaf]] = []
        self.params, self.tree_name = tree.params, tree.name
        if self.root_name is None:  # Module.root scans the trees: once, not once per tree
            self.root_name = self.module.root.name
        if tree.name == self.root_name and tree.params and module is self.module:
            self.report(
                f"the root tree '{tree.name}' cannot have parameters (nothing passes them)",
                tree,
                module,
            )
        for node in ast.walk(tree.body):
            if isinstance(node, ast.Leaf):
                ref = self.check_leaf(node, module)
                if ref:
                    refs.append((node.name, node))
            elif isinstance(node, ast.Decorator):
                self.check_decorator(node, module)
            elif isinstance(node, ast.Parallel):
                n = len(node.children)
                if not 1 <= node.threshold <= max(n, 1) or n == 0:
                    self.report(
                        f"parallel({node.threshold}) over {n} children: the threshold must be "
                        f"between 1 and {n}"
                        if n
                        else "parallel has no children",
                        node,
                        module,
                    )
            elif isinstance(node, ast.Sequence | ast.Fallback) and not node.children:
                kind = "sequence" if isinstance(node, ast.Sequence) else "fallback"
                result = "succeeds" if kind == "sequence" else "fails"
                self.report(f"empty {kind} always {result}", node, module, "warning")
        return refs

    def check_leaf(self, leaf: ast.Leaf, module: ast.Module) -> bool:
        """Checks one leaf; returns True when it is a tree reference."""
        name = leaf.name
        if name in self.ambiguous:
            self.report(
                f"'{name}' is defined by several vocabularies ({', '.join(self.ambiguous[name])})",
                leaf,
                module,
            )
            return False
        if name in self.trees:
            params = self.trees[name].params
            if len(leaf.args) != len(params):
                if params:
                    want = f"{len(params)} argument{'s' if len(params) != 1 else ''}"
                    self.report(
                        f"tree '{name}' takes {want} ({', '.join(params)}), got {len(leaf.args)}",
                        leaf,
                        module,
                    )
                else:
                    self.report(f"tree '{name}' takes no arguments", leaf, module)
            return True
        entry = self.entries.get(name)
        if entry is None:
            if name in BUILTIN_DECORATORS:
                self.report(f"'{name}' is a decorator and needs a child", leaf, module)
                return False
            if self.missing_vocabulary:
                return False  # probably the missing vocabulary's: reported once, at the import
            candidates = list(self.trees) + [
                e.name for e in self.entries.values() if e.kind != "decorator"
            ]
            hint = suggest(name, candidates)
            if not self.vocabs and not hint:
                hint = " (no vocabulary is imported; add e.g. 'import platformer')"
            self.report(f"unknown action or condition '{name}'{hint}", leaf, module)
            return False
        if entry.kind == "decorator":
            self.report(f"'{name}' is a decorator and needs a child", leaf, module)
            return False
        self.check_args(entry.name, entry.kind, entry.params, leaf.args, leaf, module)
        return False

    def check_decorator(self, node: ast.Decorator, module: ast.Module) -> None:
        name = node.name
        if name in BUILTIN_DECORATORS:
            types = BUILTIN_DECORATORS[name]
            if len(node.args) != len(types):
                want = f"{len(types)} argument" + ("s" if len(types) != 1 else "")
                self.report(f"decorator '{name}' takes {want}, got {len(node.args)}", node, module)
                return
            for value in node.args:
                if isinstance(value, bool) or not isinstance(value, int):
                    self.report(f"'{name}' takes an int, got {_describe(value)}", node, module)
                elif value < 1 and not (value == -1 and name.endswith("*")):
                    # BehaviorTree.CPP's -1 ("forever") exists only in its forms, repeat*/retry*
                    extra = " (or -1: forever)" if name.endswith("*") else ""
                    self.report(
                        f"'{name}({value})': the count must be at least 1{extra}", node, module
                    )
            return
        entry = self.entries.get(name)
        if entry is not None and entry is _METADATA.get(name):
            entry = None  # checked again at every use
        if entry is None or entry.kind != "decorator":
            if entry is not None:
                self.report(f"'{name}' is an {entry.kind}, not a decorator", node, module)
                return
            if name in METADATA_DECORATORS:
                problem = _metadata_problem(node, self.trees)
                if problem:
                    self.report(problem, node, module)
                    return
                # runs as a decorator that ticks its child unchanged (node addresses of
                # traces stay those of the source)
                self.entries[name] = _metadata_entry(name)
                self.kinds[name] = "decorator"
                return
            if _reserved_attribute(name):
                self.report(_reserved_attribute(name), node, module)
                return
            if self.missing_vocabulary:
                return
            names = list(BUILTIN_DECORATORS) + [
                e.name for e in self.entries.values() if e.kind == "decorator"
            ]
            self.report(f"unknown decorator '{name}'{suggest(name, names)}", node, module)
            return
        self.check_args(name, "decorator", entry.params, node.args, node, module)

    def check_args(self, name, kind, params, args, node, module) -> None:
        fewest = sum(p.required for p in params)
        if not fewest <= len(args) <= len(params):
            if fewest == len(params):
                want = f"{fewest}"
            else:
                want = f"{fewest} to {len(params)}"
            plural = "s" if len(params) != 1 else ""
            self.report(
                f"{kind} '{name}' takes {want} argument{plural}, got {len(args)}", node, module
            )
            return
        for param, value in zip(params, args, strict=False):
            if isinstance(value, ast.Ref):
                if value.key in self.params:
                    self.use_param(value.key, param, name, node, module)
                else:
                    self.use_key(value.key, param, name, node, module)
                continue
            if param.direction == "out":
                self.report(
                    f"argument '{param.name}' of '{name}' is an output port: pass a blackboard "
                    f"key to write, e.g. {{{param.name}}}",
                    node,
                    module,
                )
                continue
            if not param.accepts(value):
                self.report(
                    f"argument '{param.name}' of '{name}' must be {param.type.__name__}, "
                    f"got {_describe(value)}",
                    node,
                    module,
                )

    def use_param(self, key: str, param, name: str, node: ast.Node, module: ast.Module) -> None:
        """A port of ``name`` inside a parameterised tree uses the parameter ``key``."""
        slot = (self.tree_name, key)
        first = self.param_uses.get(slot)
        if first is None:
            self.param_uses[slot] = (param.type, param.direction)
            return
        kind, direction = first
        if {kind, param.type} == {int, float}:
            kind = float
        elif kind is not param.type:
            self.report(
                f"parameter '{key}' of tree '{self.tree_name}' is used as a {kind.__name__} and "
                f"as a {param.type.__name__} (by '{name}')",
                node,
                module,
            )
        self.param_uses[slot] = (kind, "out" if "out" in (direction, param.direction) else "in")

    def check_reference_args(self, leaf: ast.Leaf, module: ast.Module) -> None:
        """Arguments of a reference to a parameterised tree: a literal must suit every use of
        its parameter (and no use may write it); a key takes the parameter's type."""
        tree = self.trees.get(leaf.name)
        if tree is None or len(leaf.args) != len(tree.params):
            return
        for param, value in zip(tree.params, leaf.args, strict=True):
            use = self.param_uses.get((tree.name, param))
            if use is None:
                continue
            kind, direction = use
            if isinstance(value, ast.Ref):
                if value.key in self.params_of(leaf):
                    continue  # passed on from the caller's own parameter
                from btc.vocabulary import Param

                self.use_key(value.key, Param(param, kind), leaf.name, leaf, module)
            elif direction == "out":
                self.report(
                    f"parameter '{param}' of tree '{tree.name}' is written by the tree: pass a "
                    f"blackboard key, e.g. {{{param}}}",
                    leaf,
                    module,
                )
            else:
                from btc.vocabulary import accepts

                if not accepts(kind, value):
                    self.report(
                        f"argument '{param}' of tree '{tree.name}' must be {kind.__name__}, got "
                        f"{_describe(value)}",
                        leaf,
                        module,
                    )

    def params_of(self, leaf: ast.Leaf) -> tuple[str, ...]:
        for tree in self.trees.values():
            if any(n is leaf for n in ast.walk(tree.body)):
                return tree.params
        return ()

    def use_key(self, key: str, param, name: str, node: ast.Node, module: ast.Module) -> None:
        """A port of ``name`` uses the blackboard key ``key``: keys have one type."""
        first = self.keys.get(key)
        if first is None:
            self.keys[key] = (param.type, node, module)
            return
        kind, other, _ = first
        if kind is param.type:
            return
        if {kind, param.type} == {int, float}:
            self.keys[key] = (float, other, module)  # an int is a float
            return
        where = f" (line {other.span.line})" if other.span else ""
        other_name = getattr(other, "name", "?")
        self.report(
            f"blackboard key {{{key}}} is a {kind.__name__} for '{other_name}'"
            f"{where} but '{param.name}' of '{name}' is a {param.type.__name__}",
            node,
            module,
            related=[(other, first[2], f"{{{key}}} is a {kind.__name__} for '{other_name}'")],
        )

    def check_recursion(self, references: dict[str, list[tuple[str, ast.Leaf]]]) -> None:
        # Depth-first search with colours over the reference graph (iterative).
        WHITE, GREY, BLACK = 0, 1, 2
        colour = dict.fromkeys(references, WHITE)
        reported: set[str] = set()
        for start in references:
            if colour[start] != WHITE:
                continue
            stack = [(start, iter(references[start]))]
            path = [start]
            colour[start] = GREY
            while stack:
                name, it = stack[-1]
                step = next(it, None)
                if step is None:
                    colour[name] = BLACK
                    stack.pop()
                    path.pop()
                    continue
                target, leaf = step
                if target not in colour:
                    continue
                if colour[target] == GREY:
                    cycle = path[path.index(target) :] + [target]
                    if target not in reported:
                        reported.add(target)
                        self.report(
                            "recursive tree reference: " + " -> ".join(cycle),
                            leaf,
                            self.tree_module[name],
                            related=[
                                (self.trees[t], self.tree_module[t], f"tree '{t}' of the cycle")
                                for t in cycle[:-1]
                            ],
                        )
                elif colour[target] == WHITE:
                    colour[target] = GREY
                    stack.append((target, iter(references[target])))
                    path.append(target)

    def check_expansion(
        self, root: ast.TreeDef, references: dict[str, list[tuple[str, ast.Leaf]]]
    ) -> tuple[tuple[int, int, int], dict[str, tuple[int, int, int, int]], int]:
        """The size of the root with references expanded, and an error when what it compiles to
        is out of all proportion to the source, or what one tick of it can visit.

        A tree without state is compiled once and called from every use, so a reference to it
        costs one node however big it is: ``tree t_i: sequence(t_{i+1}, t_{i+1})`` over 25
        lines compiles to 25 small functions.  A tree with state is an instance of its own at
        every use (its ``sequence*``, ``repeat``, ... keep their own state, as in
        BehaviorTree.CPP), so its nodes are counted at every use: ``sequence*`` doubling per
        line is refused.  Ticking is another matter: every use of a tree ticks its body, so the
        same 25 lines may visit 2^26 nodes in one tick; :func:`tick_limit` bounds that.  Trees
        are measured once each, in post-order over the reference graph (acyclic:
        check_recursion ran), so this is linear.

        Returns the root's (nodes, stateful nodes, depth) with every reference expanded, for
        each tree reached (the same, and the nodes one instance of it compiles to), and the
        most nodes one tick of the root can visit."""
        measured: dict[str, tuple[int, int, int, int]] = {}
        #: the most nodes one tick of a tree can visit (saturating at TICK_SATURATION)
        visits: dict[str, int] = {}
        order: list[str] = []
        seen = {root.name}
        stack = [(root.name, iter(references.get(root.name, ())))]
        while stack:
            name, it = stack[-1]
            step = next(it, None)
            if step is None:
                stack.pop()
                order.append(name)
                continue
            target = step[0]
            if target in self.trees and target not in seen:
                seen.add(target)
                stack.append((target, iter(references.get(target, ()))))
        source = 0
        compiled = 0  # the nodes of the generated code: shared trees once, instances each time
        for name in order:
            body = self.trees[name].body
            nodes = stateful = instance = 0
            deepest = 0
            ticked = 0
            # (node, depth, the repeat*/retry* above it in this body: each may tick it again
            # from the start after it completed, visiting each of its nodes at most once more)
            todo = [(body, 1, 0)]
            while todo:
                node, d, again = todo.pop()
                source += 1
                if isinstance(node, ast.Leaf) and node.name in measured:
                    n, s, sub_depth, sub_instance = measured[node.name]
                    nodes, stateful = nodes + n, stateful + s
                    instance += sub_instance if s else 1
                    deepest = max(deepest, d + sub_depth)  # entering a tree is a level
                    if again:  # n >= 1 expanded nodes, at most visits[...] (big: capped)
                        ticked += again * min(n, TICK_SATURATION)
                    ticked += visits[node.name]
                    continue
                nodes += 1
                instance += 1
                deepest = max(deepest, d)
                ticked += 1 + again
                if _stateful_node(node, self.entries):
                    stateful += 1
                if isinstance(node, ast.Decorator) and node.name in TICK_AGAIN:
                    again += 1
                todo.extend((c, d + 1, again) for c in node.children)
            measured[name] = (nodes, stateful, deepest, instance)
            visits[name] = min(ticked, TICK_SATURATION)
            if not stateful or name == root.name:
                compiled += instance
        nodes, stateful, deepest, _ = measured[root.name]
        node_limit = max(EXPANSION_FACTOR * source, EXPANDED_NODES)
        state_limit = max(STATEFUL_FACTOR * source, EXPANDED_STATEFUL)
        problem = None
        if stateful > state_limit:
            problem = (
                f"{stateful:,} nodes with state, each an instance of its own "
                f"(at most {state_limit:,} for a source of {source:,})"
            )
        elif compiled > node_limit:
            problem = (
                f"{compiled:,} nodes to compile, trees with state counted at every use "
                f"(at most {node_limit:,} for a source of {source:,})"
            )
        ticked, visit_limit = visits[root.name], tick_limit(source)
        if problem is not None:
            self.report(
                f"tree '{root.name}' expands to {problem}: a tree with state (sequence*, "
                "repeat, ...) is an instance of its own at every use; share less, or write the "
                "repetition as repeat(n)",
                root,
                self.module,
            )
        elif ticked > visit_limit:
            self.report(
                f"tree '{root.name}' may visit {_figure(ticked)} nodes in one tick (at most "
                f"{visit_limit:,} for a source of {source:,} nodes): each use of a tree ticks "
                "all of it, so sharing multiplies (a tree used twice by each of n nested trees "
                "is ticked 2^n times); share less",
                root,
                self.module,
            )
        return (nodes, stateful, deepest), measured, ticked

    @staticmethod
    def reachable(root: str, references: dict[str, list[tuple[str, ast.Leaf]]]) -> set[str]:
        seen = {root}
        todo = [root]
        while todo:
            for target, _ in references.get(todo.pop(), ()):
                if target not in seen:
                    seen.add(target)
                    todo.append(target)
        return seen


#: Limits of the expanded root (every reference in place), relative to the source size with a
#: floor: a tree may use a library tree many times, but not exponentially many.  The floors keep
#: the cost of a 1 KB file under a second (compiling a stateful instance costs about 0.5 ms,
#: bench/hostile.py); 100,000-node source files get proportionally more.
EXPANSION_FACTOR = 16
EXPANDED_NODES = 100_000
STATEFUL_FACTOR = 4
EXPANDED_STATEFUL = 1_024

#: Limit of the nodes one tick of the root may visit (docs/semantics.md, "The cost of a tick"),
#: relative to the source size with a floor, as the expansion limits: a file whose every tree
#: is used once ticks at most its own nodes, and sharing may multiply that by TICK_FACTOR.  The
#: floor keeps one tick of any accepted 1 KB file well under a second in every way a tree
#: ticks: about 60 ns a node visited in the generated code, 3 us on the interpreter (which
#: ``btc run --trace`` ticks on) and the evaluator of trees over DEEP_TICK levels deep, whose
#: first tick costs twice the others (bench/hostile.py, the "under limit" rows: 0.15 s an
#: interpreted tick, 0.35 s the first).
TICK_FACTOR = 16
TICK_VISITS = 50_000
#: Counts of visits stop growing here (exact below; no big integers for 2^1000 visits).
TICK_SATURATION = 1 << 62
#: Decorators that may tick their child twice in one tick (a child that completes after being
#: RUNNING is ticked again: BehaviorTree.CPP's Repeat and RetryUntilSuccessful).  The second
#: tick starts from a completed child, under which nothing is RUNNING (docs/semantics.md, "Who
#: halts whom"), so no repeat* under it ticks twice: it visits each node at most once.
TICK_AGAIN = frozenset({"repeat*", "retry*"})


def tick_limit(source_nodes: int) -> int:
    """The most nodes one tick may visit in a program of ``source_nodes`` nodes (each tree the
    root reaches counted once)."""
    return max(TICK_FACTOR * source_nodes, TICK_VISITS)


def _figure(count: int) -> str:
    """``1,234,567`` or ``2.1e14``; ``more than 4.6e18`` for a saturated count."""
    if count >= TICK_SATURATION:
        return "more than " + _figure(TICK_SATURATION - 1)
    if count < 10**9:
        return f"{count:,}"
    mantissa, exponent = f"{count:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def _stateful_node(node: ast.Node, entries: dict[str, Entry]) -> bool:
    """Nodes that keep state per instance (compiled as an instance of their own)."""
    if ast.keeps_state(node):
        return True
    if isinstance(node, ast.Leaf):
        entry = entries.get(node.name)
        return entry is not None and entry.stateful
    return False


def _position(d: Diagnostic) -> tuple:
    return (d.filename or "", d.line or 0, d.column or 0)


def _describe(value: object) -> str:
    if isinstance(value, ast.Ref):
        return f"the blackboard key {{{value.key}}}"
    kind = {bool: "bool", int: "int", float: "float", str: "str"}.get(type(value), "?")
    text = repr(value) if not isinstance(value, bool) else ("true" if value else "false")
    return f"{kind} {text}"


_PRE_CONDITIONS = ("_skipIf", "_successIf", "_failureIf", "_while")
_POST_CONDITIONS = ("_onSuccess", "_onFailure", "_onHalted", "_post")


#: BehaviorTree.CPP attributes kept from XML that btc runs (docs/formats.md): ``_description``
#: is metadata; ``_autoremap`` over a tree reference shares the caller's keys, which is what
#: btc does with every key that is no parameter.  Both tick their child unchanged (the source
#: keeps them, and XML export writes them back).
METADATA_DECORATORS = ("_description", "_autoremap")


def _metadata_problem(node: ast.Decorator, trees: dict[str, ast.TreeDef]) -> str | None:
    if len(node.args) != 1 or not isinstance(node.args[0], str):
        return f"'{node.name}' takes one string, as its XML attribute does"
    if node.name == "_description":
        return None
    child = node.child
    while isinstance(child, ast.Decorator) and child.name in METADATA_DECORATORS:
        child = child.child
    if not isinstance(child, ast.Leaf) or child.name not in trees:
        return "'_autoremap' applies to a tree reference (a SubTree in XML)"
    value = node.args[0]
    if value not in ("true", "false", "1", "0"):
        return f'\'_autoremap("{value}")\': the value must be "true" or "false"'
    if value in ("false", "0"):
        tree = trees[child.name]
        own = sorted(
            {
                a.key
                for n in ast.walk(tree.body)
                for a in getattr(n, "args", ())
                if isinstance(a, ast.Ref) and a.key not in tree.params
            }
            if tree.body is not None
            else ()
        )
        if own:
            return (
                f"'_autoremap(\"{value}\")': BehaviorTree.CPP gives this SubTree its own keys"
                f" ({', '.join(own)}), btc shares every key that is no parameter with the caller;"
                " make them parameters of the tree"
            )
    return None


def _metadata_entry(name: str) -> Entry:
    """The vocabulary entry ``name`` (one of METADATA_DECORATORS) runs as: a decorator that
    returns its child's status.  Transparent in btc's semantics: it never halts its child (the
    child is RUNNING only when the decorator is), and halting it halts the child."""
    entry = _METADATA.get(name)
    if entry is None:

        def passthrough(ctx, child, state, text: str):
            return child()

        vocab = Vocabulary("btcpp_attributes")
        entry = _METADATA[name] = vocab.add(
            "decorator", passthrough, name=name, doc=f"BehaviorTree.CPP's {name} attribute"
        )
    return entry


_METADATA: dict[str, Entry] = {}


def _reserved_attribute(name: str) -> str | None:
    """Why the decorator ``name`` cannot run when it is a BehaviorTree.CPP ``_`` attribute
    kept from XML (docs/formats.md), else None."""
    attribute = xml_id(name)
    if not attribute.startswith("_"):
        return None
    if attribute in _PRE_CONDITIONS:
        what = "pre-condition script"
    elif attribute in _POST_CONDITIONS:
        what = "post-condition script"
    else:
        what = "attribute"
    return (
        f"'{name}' is BehaviorTree.CPP's {attribute} {what}, kept from XML: btc cannot run it"
        " (it is written back on export; remove it to run the tree in btc)"
    )


def check(
    module: ast.Module,
    vocabularies: Iterable[Vocabulary] = (),
    *,
    base_path: str | None = None,
    tree: str | None = None,
    read: Callable[[Path], ast.Module] | None = None,
) -> Report:
    """Check ``module`` against ``vocabularies`` (always in scope) and its own imports.

    ``base_path`` is the folder file imports are relative to when the module has no filename.
    ``tree`` picks the root tree (default: ``main``, else the first).  ``read`` reads and
    parses an imported file (default :func:`btc.parser.parse_file`; it raises a
    :class:`btc.BTError` for a file it cannot read or parse).
    """
    if not isinstance(module, ast.Module):
        raise TypeError("check() takes a btc.ast.Module; wrap a node in Module/TreeDef first")
    return _Checker(module, list(vocabularies), base_path, read).run(tree)
