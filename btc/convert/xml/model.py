"""What BehaviorTree.CPP knows about node types: ``TreeNodesModel`` models and their ports,
its own node types and the ones btc maps to its nodes (the decorator tables, once each way), and
port values as text and back.  Shared by :mod:`.reader` and :mod:`.writer`."""

from __future__ import annotations

import contextlib
import gc
import math
import re
from collections.abc import Iterator
from dataclasses import dataclass, field

from btc.ast import Ref, Value
from btc.errors import BTError


class BTXMLError(BTError):
    """An XML file that is malformed or not a BehaviorTree.CPP tree btc can read."""


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """The cyclic garbage collector paused: reading or writing a big tree allocates millions of
    small acyclic objects, and the collector would rescan the growing heap again and again
    (issue 13: it was 40 % of importing a 100,000-wide XML file).  btc.parser pauses it for the
    same reason."""
    collecting = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if collecting:
            gc.enable()


# ---------------------------------------------------------------------------------------------
# Node models: what BehaviorTree.CPP's TreeNodesModel says about a node type


@dataclass(frozen=True)
class Port:
    name: str
    direction: str = "input"  # input | output | inout
    type: str | None = None  # the C++ type name as written, e.g. "int", "std::string"
    default: str | None = None


@dataclass
class NodeModel:
    kind: str  # action | condition | control | decorator | subtree
    ports: list[Port] = field(default_factory=list)

    def port_names(self) -> list[str]:
        return [p.name for p in self.ports]


_MODEL_TAGS = {
    "Action": "action",
    "Condition": "condition",
    "Control": "control",
    "Decorator": "decorator",
    "SubTree": "subtree",
}
_PORT_TAGS = {"input_port": "input", "output_port": "output", "inout_port": "inout"}


# BehaviorTree.CPP's own node types btc has no word for: their kinds, so they import as the
# right kind of node without a TreeNodesModel (BehaviorTree.CPP 4.x, src/bt_factory.cpp).
_BUILTIN_KINDS: dict[str, str] = {
    **dict.fromkeys(
        # SequenceWithMemory yields after each child that succeeds at once and resumes at a
        # failed child: no btc sequence does that, so it is kept as BehaviorTree.CPP's own.
        [
            "ParallelAll",
            "IfThenElse",
            "WhileDoElse",
            "ManualSelector",
            "FallbackStar",
            "SequenceWithMemory",
        ],
        "control",
    ),
    **{f"Switch{i}": "control" for i in range(2, 7)},
    **dict.fromkeys(
        [
            "KeepRunningUntilFailure",
            "Delay",
            "Timeout",
            "RunOnce",
            "Precondition",
            "SkipUnlessUpdated",
            "WaitValueUpdate",
            "LoopInt",
            "LoopDouble",
            "LoopString",
            "LoopBool",
            "BlackboardCheckInt",
            "BlackboardCheckDouble",
            "BlackboardCheckString",
            "BlackboardCheckBool",
        ],
        "decorator",
    ),
    **dict.fromkeys(["ScriptCondition", "WasEntryUpdated"], "condition"),
    **dict.fromkeys(
        ["AlwaysSuccess", "AlwaysFailure", "Script", "SetBlackboard", "UnsetBlackboard", "Sleep"],
        "action",
    ),
}
# Tags btc maps to its own nodes; a leaf with such a name is written in the explicit form.
_NATIVE = {
    "Sequence",
    "ReactiveSequence",
    "SequenceStar",
    "Fallback",
    "ReactiveFallback",
    "Parallel",
    "Inverter",
    "ForceSuccess",
    "ForceFailure",
    "Repeat",
    "RetryUntilSuccessful",
    "RetryUntilSuccesful",
    "SubTree",
    "SubTreePlus",
    "BehaviorTree",
    "TreeNodesModel",
    "include",
    "root",
    *_MODEL_TAGS,
}
#: Attributes that are not ports: the instance name is dropped (btc nodes have none).
_NOT_PORTS = {"name", "ID"}

#: BehaviorTree.CPP 4's reserved attributes (src/xml_parsing.cpp; docs/formats.md): pre- and
#: post-conditions, _autoremap and _description.  Every attribute that starts with "_" is
#: reserved there; they import as the decorator ``_name("text")`` over their node.
RESERVED_ATTRIBUTES = (
    "_skipIf",
    "_successIf",
    "_failureIf",
    "_while",
    "_onSuccess",
    "_onFailure",
    "_onHalted",
    "_post",
    "_autoremap",
    "_description",
)


def _is_port(attr: str) -> bool:
    # "_" attributes are BehaviorTree.CPP's own (conditions, _autoremap): never ports
    return attr not in _NOT_PORTS and not attr.startswith("_")


_CPP_INT = {"int", "unsigned", "unsigned int", "long", "int64_t", "uint64_t", "int32_t", "size_t"}
_CPP_FLOAT = {"double", "float"}
_CPP_BOOL = {"bool"}
_CPP_STR = {"std::string", "string", "std::basic_string<char>", "BT::StringView"}

_INT_TEXT = re.compile(r"-?(0|[1-9][0-9]*)\Z")


def _cpp_type(value: Value) -> str:
    if isinstance(value, bool):
        return "bool"
    if isinstance(value, int):
        return "int"
    if isinstance(value, float):
        return "double"
    return "std::string"


def port_text(value: Value) -> str:
    """How a literal is written as a port value (floats as ``repr``, so they read back); a
    blackboard reference as BehaviorTree.CPP writes it, ``{key}``."""
    if isinstance(value, Ref):
        return "{" + value.key + "}"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    try:
        text = str(value)
    except ValueError:  # an int longer than Python writes (sys.get_int_max_str_digits)
        raise BTXMLError(f"an integer of {value.bit_length()} bits is too long to write") from None
    if _PORT_REF.match(text):
        raise BTXMLError(
            f"the string {text!r} would read back as a blackboard port in BehaviorTree.CPP"
        )
    bad = _NOT_XML.search(text)
    if bad is not None:
        raise BTXMLError(
            f"the string {text!r} holds the character U+{ord(bad.group()):04X}, which XML 1.0"
            " cannot carry"
        )
    return text


# Characters XML 1.0 cannot hold, even as character references (XML 1.0 section 2.2).
_NOT_XML = re.compile("[^\t\n\r\u0020-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")


#: Digits of the longest integer read as an int (Python refuses to convert more than 4,300 by
#: default, sys.get_int_max_str_digits; longer digit strings stay strings).
MAX_INT_DIGITS = 4000


def _as_int(text: str) -> int | None:
    # Only the text btc itself writes ("-0" and "007" stay strings).
    if len(text) > MAX_INT_DIGITS or not _INT_TEXT.match(text) or text == "-0":
        return None
    return int(text)


def _as_float(text: str) -> float | None:
    if len(text) > 40:  # longer than any repr of a float
        return None
    try:
        value = float(text)
    except ValueError:
        return None
    # Only the text btc itself writes, so other spellings ("1.50") stay strings; "nan" and
    # "inf" too, as .bt has no literal for them (they stay the strings BehaviorTree.CPP parses).
    return value if repr(value) == text and math.isfinite(value) else None


def _as_bool(text: str) -> bool | None:
    return {"true": True, "false": False}.get(text)


#: A port value that is a blackboard reference, ``{key}`` (BehaviorTree.CPP 4).
_PORT_REF = re.compile(r"\{([A-Za-z_][A-Za-z0-9_]*)\}\Z")


def port_value(text: str, cpp_type: str | None) -> Value:
    """A port's text as a literal: by the declared type, else by its spelling; ``{key}`` is a
    blackboard reference."""
    ref = _PORT_REF.match(text)
    if ref is not None:
        return Ref(ref.group(1))
    if cpp_type is not None:
        t = cpp_type.strip()
        if t in _CPP_STR:
            return text
        for names, reader in ((_CPP_INT, _as_int), (_CPP_FLOAT, _as_float), (_CPP_BOOL, _as_bool)):
            if t in names:
                value = reader(text)
                if value is not None:
                    return value
    for reader in (_as_int, _as_float, _as_bool):
        value = reader(text)
        if value is not None:
            return value
    return text


def _shown(text: str, limit: int = 60) -> str:
    """``text`` for an error message: printable, at most ``limit`` characters."""
    text = "".join(ch if ch.isprintable() else "?" for ch in text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


# btc decorators -> (XML tag, count port).  The starred forms are BehaviorTree.CPP's own nodes;
# btc's repeat and retry tick their child once per tick, which no BehaviorTree.CPP node does, so
# they are written as the custom nodes of _BTC_NODES.
_EXPORT_DECORATORS: dict[str, tuple[str, str | None]] = {
    "not": ("Inverter", None),
    "force_success": ("ForceSuccess", None),
    "force_failure": ("ForceFailure", None),
    "repeat*": ("Repeat", "num_cycles"),
    "retry*": ("RetryUntilSuccessful", "num_attempts"),
    "repeat": ("BtcRepeat", "num_cycles"),
    "retry": ("BtcRetry", "num_attempts"),
}
#: XML tag -> (btc decorator, count port): the inverse of _EXPORT_DECORATORS, and
#: BehaviorTree.CPP 3's spelling ``RetryUntilSuccesful``, read as its 4's.
_DECORATOR_MAP: dict[str, tuple[str, str | None]] = {
    tag: (name, port) for name, (tag, port) in _EXPORT_DECORATORS.items()
}
_DECORATOR_MAP["RetryUntilSuccesful"] = _DECORATOR_MAP["RetryUntilSuccessful"]
#: btc's own nodes as custom BehaviorTree.CPP nodes -> their one (int) port.  A reference
#: implementation of each is in bench/btcpp/driver.cpp.
_BTC_NODES = {"BtcParallel": "success_count", "BtcRepeat": "num_cycles", "BtcRetry": "num_attempts"}

_NATIVE_MAPPED = {
    "Sequence",
    "ReactiveSequence",
    "SequenceStar",
    "Fallback",
    "ReactiveFallback",
    "BtcParallel",
    *_DECORATOR_MAP,
}


def _builtin_kind(name: str) -> str | None:
    """The kind BehaviorTree.CPP gives its own node type ``name`` ("special" for the
    structural tags), or None when ``name`` is not one of its node types."""
    if name in _NATIVE_MAPPED and name not in _DECORATOR_MAP or name == "Parallel":
        return "control"
    if name in _DECORATOR_MAP:
        return "decorator"
    if name in _BUILTIN_KINDS:
        return _BUILTIN_KINDS[name]
    return "special" if name in _NATIVE else None


def _needs_explicit(name: str, kind: str) -> bool:
    """Whether a node of ours called ``name`` must be written ``<Kind ID="name">`` so that it
    is not read back as BehaviorTree.CPP's node type of the same name."""
    builtin = _builtin_kind(name)
    return builtin is not None and builtin != kind
