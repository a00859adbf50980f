"""BehaviorTree.CPP 4's rules for a tree file, as a test oracle for btc's XML export.

The rules are those BehaviorTree.CPP's XML parser enforces when it loads a file
(src/xml_parsing.cpp, VerifyXML) and the names of DESIGN.md section 8: a <root> with
BTCPP_format="4", BehaviorTrees with an ID and exactly one child, decorators with exactly one
child, the ports each built-in node type requires, SubTree IDs that name a tree, and every other
node type declared in TreeNodesModel with the kind it is used as and the ports it is given.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

CONTROLS = {
    "Sequence",
    "ReactiveSequence",
    "SequenceWithMemory",
    "Fallback",
    "ReactiveFallback",
    "Parallel",
    "ParallelAll",
    "IfThenElse",
    "WhileDoElse",
    "ManualSelector",
}
DECORATORS = {
    "Inverter": set(),
    "ForceSuccess": set(),
    "ForceFailure": set(),
    "Repeat": {"num_cycles"},
    "RetryUntilSuccessful": {"num_attempts"},
    "KeepRunningUntilFailure": set(),
    "Delay": {"delay_msec"},
    "Timeout": {"msec"},
    "RunOnce": set(),
}
LEAVES = {"AlwaysSuccess", "AlwaysFailure", "Script", "ScriptCondition", "SetBlackboard", "Sleep"}
REQUIRED = {"Parallel": {"success_count", "failure_count"}, **DECORATORS}
MODEL_KINDS = {
    "Action": "leaf",
    "Condition": "leaf",
    "Control": "control",
    "Decorator": "decorator",
    "SubTree": "subtree",
}


def violations(text: str) -> list[str]:
    """Every rule the XML breaks (empty when BehaviorTree.CPP would load it)."""
    problems: list[str] = []
    root = ET.fromstring(text)
    if root.tag != "root" or root.get("BTCPP_format") != "4":
        problems.append('the document element must be <root BTCPP_format="4">')
    trees = {t.get("ID"): t for t in root.findall("BehaviorTree")}
    if None in trees:
        problems.append("a BehaviorTree without ID")
    if root.get("main_tree_to_execute") not in trees:
        problems.append("main_tree_to_execute names no BehaviorTree")
    models: dict[str, tuple[str, set[str]]] = {}
    for model in root.findall("TreeNodesModel"):
        for m in model:
            ports = {p.get("name") for p in m if p.tag.endswith("_port")}
            models[m.get("ID")] = (MODEL_KINDS[m.tag], ports)
    for name, tree in trees.items():
        if len(tree) != 1:
            problems.append(f"BehaviorTree {name} must have exactly one child")
        for e in tree.iter():
            if e is tree:
                continue
            tag = e.tag
            node_type = (
                e.get("ID") if tag in ("Action", "Condition", "Control", "Decorator") else tag
            )
            ports = set(e.attrib) - {"ID", "name"}
            if tag == "SubTree":
                if e.get("ID") not in trees:
                    problems.append(f"SubTree {e.get('ID')} names no tree")
                continue
            if node_type in REQUIRED and tag == node_type:
                missing = REQUIRED[node_type] - ports
                if missing:
                    problems.append(f"{tag} lacks {sorted(missing)}")
            if node_type in DECORATORS and tag in (node_type, "Decorator") and len(e) != 1:
                problems.append(f"decorator {node_type} must have exactly one child")
            builtin = node_type in CONTROLS | set(DECORATORS) | LEAVES and tag in (
                node_type,
                "Control",
                "Decorator",
                "Action",
                "Condition",
            )
            if builtin:
                continue
            if node_type not in models:
                problems.append(f"{node_type} is not declared in TreeNodesModel")
                continue
            kind, declared = models[node_type]
            if kind == "decorator" and len(e) != 1:
                problems.append(f"decorator {node_type} must have exactly one child")
            if kind == "leaf" and len(e):
                problems.append(f"leaf {node_type} has children")
            undeclared = ports - declared
            if undeclared:
                problems.append(f"{node_type} uses undeclared ports {sorted(undeclared)}")
    return problems
