"""btc's reactive nodes tick exactly like py_trees' memoryless composites."""

from __future__ import annotations

import py_trees
from hypothesis import given
from hypothesis import strategies as st
from treegen import Ctx, contexts, nodes, vocab

from btc import ast
from btc.compiler import compile
from btc.status import FAILURE, RUNNING, SUCCESS

TO_PY_TREES = {
    SUCCESS: py_trees.common.Status.SUCCESS,
    FAILURE: py_trees.common.Status.FAILURE,
    RUNNING: py_trees.common.Status.RUNNING,
}
FROM_PY_TREES = {v: k for k, v in TO_PY_TREES.items()}


class Scripted(py_trees.behaviour.Behaviour):
    def __init__(self, leaf: ast.Leaf, box: dict):
        super().__init__(name=f"{leaf.name}{leaf.args[0]}")
        self.leaf = leaf
        self.box = box

    def update(self):
        ctx = self.box["ctx"]
        kind, i = self.leaf.name, self.leaf.args[0]
        ctx.log.append((kind, i))
        if kind == "c":
            return TO_PY_TREES[SUCCESS if ctx.conditions[i] else FAILURE]
        return TO_PY_TREES[ctx.actions[i]]


def to_py_trees(node: ast.Node, box: dict):
    if isinstance(node, ast.Leaf):
        return Scripted(node, box)
    if isinstance(node, ast.Sequence):
        kids = [to_py_trees(c, box) for c in node.children]
        return py_trees.composites.Sequence("seq", memory=False, children=kids)
    if isinstance(node, ast.Fallback):
        kids = [to_py_trees(c, box) for c in node.children]
        return py_trees.composites.Selector("sel", memory=False, children=kids)
    child = to_py_trees(node.child, box)
    decorators = {
        "not": py_trees.decorators.Inverter,
        "force_success": py_trees.decorators.FailureIsSuccess,
        "force_failure": py_trees.decorators.SuccessIsFailure,
    }
    return decorators[node.name](name=node.name, child=child)


@given(nodes(memory=False, parallel=False, stateful=False), st.integers(0, 2**32 - 1))
def test_reactive_trees_agree_with_py_trees(node, seed):
    tree = compile(node, [vocab])
    box: dict = {}
    root = to_py_trees(node, box)
    for ctx in contexts(seed, 10):
        twin = Ctx(ctx.conditions, ctx.actions)
        box["ctx"] = twin
        root.tick_once()
        assert tree.tick(ctx) is FROM_PY_TREES[root.status]
        assert ctx.log == twin.log
