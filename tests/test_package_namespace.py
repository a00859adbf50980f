"""Issue 24: ``dir(btc)`` shows the API, not the modules ``btc/__init__.py`` uses itself."""

from __future__ import annotations

import btc


def test_dir_of_btc_shows_no_imported_helper_modules():
    names = set(dir(btc))
    assert not names & {"os", "sys", "importlib", "Any", "annotations"}


def test_dir_of_btc_lists_every_public_name_and_each_resolves():
    names = dir(btc)
    assert set(btc.__all__) <= set(names)
    assert all(hasattr(btc, name) for name in names)
