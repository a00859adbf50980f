"""The TextMate grammar covers exactly the keywords of grammar/bt.lark (so they cannot drift)."""

from __future__ import annotations

import json
import re
from pathlib import Path

from btc.ast import BUILTIN_DECORATORS, DECORATOR_ALIASES

GRAMMAR = Path(__file__).parent.parent.parent / "grammar"
TM = json.loads((GRAMMAR / "bt.tmLanguage.json").read_text(encoding="utf-8"))


def lark_keywords() -> set[str]:
    """Words the lark grammar defines as terminals spelled with a fixed string."""
    text = (GRAMMAR / "bt.lark").read_text(encoding="utf-8")
    found = re.findall(r'^[A-Z_]+(?:\.\d+)?\s*:\s*"([^"]+)"\s*$', text, re.M)
    return {w for w in found if re.fullmatch(r"[a-z_]+\*?", w)}


def words(rule: str) -> set[str]:
    match = TM["repository"][rule]["match"]
    group = re.search(r"\\b\(([^()]*)\)\\b", match).group(1)
    return set(group.split("|"))


def test_scope_and_file_type():
    assert TM["scopeName"] == "source.bt" and TM["fileTypes"] == ["bt"]


def test_keywords_are_exactly_the_lark_keywords():
    tm = words("import") | words("tree") | words("control") | words("boolean")
    assert tm == {w.rstrip("*") for w in lark_keywords()}


def test_memory_marker_follows_exactly_the_starred_lark_keywords():
    starred = {w[:-1] for w in lark_keywords() if w.endswith("*")}
    assert starred <= words("control")
    assert "(\\*)?" in TM["repository"]["control"]["match"]
    assert words("control") == starred  # parallel* too


def test_builtin_decorators_are_those_of_the_ast():
    builtin = {name.rstrip("*") for name in BUILTIN_DECORATORS} | set(DECORATOR_ALIASES)
    assert words("builtin-decorator") == builtin
    assert "(\\*)?" in TM["repository"]["builtin-decorator"]["match"]  # repeat*, retry*


def test_every_included_rule_exists():
    for pattern in TM["patterns"]:
        assert pattern["include"].lstrip("#") in TM["repository"]


def test_patterns_are_valid_regular_expressions():
    def regexes(node):
        if isinstance(node, dict):
            for key, value in node.items():
                if key in ("match", "begin", "end"):
                    yield value
                else:
                    yield from regexes(value)
        elif isinstance(node, list):
            for item in node:
                yield from regexes(item)

    samples = {"number": "x(-1.5e3, 42)", "string": '"a\\"b"', "comment": "a # b"}
    for pattern in regexes(TM):
        re.compile(pattern)
    assert (
        re.search(TM["repository"]["number"]["patterns"][0]["match"], samples["number"]).group()
        == "-1.5e3"
    )
    assert re.search(TM["repository"]["comment"]["match"], samples["comment"]).group() == "# b"
