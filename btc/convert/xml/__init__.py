"""BehaviorTree.CPP XML: export (format 4) and import (formats 3 and 4).

The mapping (DESIGN.md section 8; docs/formats.md has the full table):

==========================  ===========================================================
btc                         BehaviorTree.CPP
==========================  ===========================================================
``sequence`` / ``fallback``  ``ReactiveSequence`` / ``ReactiveFallback`` (memoryless)
``sequence*``/``fallback*``  ``Sequence`` / ``Fallback`` (v3 ``SequenceStar``; v4
                            ``SequenceWithMemory`` stays a foreign control)
``parallel*(m)`` over N     ``Parallel success_count="m" failure_count="N-m+1"``
``parallel(m)``              ``BtcParallel success_count="m"`` (custom, declared, with a warning)
``not``, ``force_success``  ``Inverter``, ``ForceSuccess``, ``ForceFailure``
``repeat*(n)``, ``retry*(n)`` ``Repeat num_cycles``, ``RetryUntilSuccessful num_attempts``
``repeat(n)``, ``retry(n)`` ``BtcRepeat``, ``BtcRetry`` (custom, declared, with a warning)
tree reference              ``SubTree ID`` (v3 ``SubTreePlus``); tree parameters are its ports
                            (``tree visit(place)`` / ``visit({goal})`` is
                            ``<SubTree ID="visit" place="{goal}"/>``)
leaf ``enemy(1, 0)``         ``<enemy dx="1" dy="0"/>``, ports named after the vocabulary's
                            parameters, else ``arg0``, ``arg1``, ... (a :class:`Guess`,
                            reported: export never loses silently)
==========================  ===========================================================

Arguments are port values in port order.  A port's text becomes an int, float or bool when the
``TreeNodesModel`` declares that type (or, undeclared, when the text is exactly how btc writes
that literal: ``1``, ``1.5``, ``true``), and a string otherwise, so the text survives
``xml -> bt -> xml`` unchanged.  Node types btc has no word for keep their name and ports: a leaf
stays a leaf, a decorator a decorator, and a control ``X`` with children becomes the decorator
``X`` over a ``sequence`` of them.  What btc would otherwise forget about them -- the kind, the
port names, directions and types -- is written as directive comments at the top of the ``.bt``
file (``# xml ComputePathToPose: action(goal: geometry_msgs::msg::PoseStamped, out path)``) and
read back on export.  BehaviorTree.CPP's ``_`` attributes (``_skipIf``, ``_onSuccess``,
``_autoremap``, ...) become the decorator ``_skipIf("text")`` over their node and are written
back as attributes (``_description`` and ``_autoremap`` run in btc, docs/formats.md); IDs that
are no ``.bt`` names are mangled reversibly (:func:`bt_name`).  Names, types and strings from
XML are checked or escaped before they reach ``.bt`` text (issue 13).

The reader uses :mod:`xml.parsers.expat` directly, so every element knows its line and column;
document type declarations with entities are refused, and external entities are never loaded.
Import and export are iterative (any depth) and linear in the size of the file.

The package holds one concern per module, each importing only those before it:

- :mod:`.model`: what BehaviorTree.CPP knows about node types (``TreeNodesModel``, ports, its
  own node types, the decorator tables) and port values as text;
- :mod:`.names`: XML IDs as ``.bt`` names and back;
- :mod:`.directives`: the ``# xml`` comments of a ``.bt`` file and btc's XML comments;
- :mod:`.reader`: XML to a module (:func:`from_xml`, :func:`load_xml`);
- :mod:`.writer`: a module to XML (:func:`to_xml`).

Everything public is importable from ``btc.convert.xml`` itself.
"""

from __future__ import annotations

from btc.convert.xml.directives import directive_lines, parse_directives

# Public too, though not in __all__ (as before the split): limits and helpers that other
# modules and tests use ("import X as X" marks a re-export).
from btc.convert.xml.model import MAX_INT_DIGITS as MAX_INT_DIGITS
from btc.convert.xml.model import RESERVED_ATTRIBUTES as RESERVED_ATTRIBUTES
from btc.convert.xml.model import BTXMLError, NodeModel, Port
from btc.convert.xml.model import port_text as port_text
from btc.convert.xml.model import port_value as port_value
from btc.convert.xml.names import MANGLE_PREFIX as MANGLE_PREFIX
from btc.convert.xml.names import bt_name, xml_id
from btc.convert.xml.names import is_attribute_decorator as is_attribute_decorator
from btc.convert.xml.reader import MAX_INCLUDE_BYTES as MAX_INCLUDE_BYTES
from btc.convert.xml.reader import from_xml, load_xml
from btc.convert.xml.writer import BTXMLGuessWarning, BTXMLWarning, Guess, to_xml

__all__ = [
    "BTXMLError",
    "BTXMLWarning",
    "BTXMLGuessWarning",
    "Guess",
    "Port",
    "NodeModel",
    "to_xml",
    "from_xml",
    "load_xml",
    "parse_directives",
    "directive_lines",
    "bt_name",
    "xml_id",
]
