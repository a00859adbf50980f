"""Names: any BehaviorTree.CPP XML ID as a ``.bt`` name, and back (docs/formats.md)."""

from __future__ import annotations

import re

# The .bt name of an XML ID and back live with the other names (btc.names).
from btc.names import MANGLE_PREFIX, NAME_PATTERN, bt_name, xml_id  # noqa: F401 (re-exported)

# XML 1.0 names (a simplification that is never too loose: letters, digits, _ . - and
# non-ASCII word characters, not starting with a digit, '.' or '-'); other IDs are written in
# the explicit form <Action ID="...">.
_XML_TAG = re.compile(r"[^\W\d][\w.-]*\Z")


def is_attribute_decorator(name: str) -> bool:
    """Whether the .bt decorator ``name`` stands for a ``_`` attribute of its child's XML
    element (``_skipIf("x") a`` is ``<a _skipIf="x"/>``)."""
    return xml_id(name).startswith("_")
