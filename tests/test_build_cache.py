"""Issue 24: the engine is compiled once per install of the same sources — setup.py keeps what
mypyc and the C compiler made in ``build/engine-cache/KEY/`` and a later build (``pip install
'.[gym]'`` after ``pip install .``) copies it from there (docs/engine.md, "Builds")."""

from __future__ import annotations

import importlib.util
import json
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def setup_py(tmp_path, monkeypatch):
    """setup.py as a module (importing it builds nothing), its cache in ``tmp_path``."""
    spec = importlib.util.spec_from_file_location("btc_setup", ROOT / "setup.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    monkeypatch.setattr(module, "cache_folder", lambda: tmp_path / "cache")
    return module


def fill(folder: Path, names: dict[str, str]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for module, filename in names.items():
        (folder / filename).write_bytes(f"compiled {module}".encode())
    (folder / "modules.json").write_text(json.dumps(names))


def names_of(setup_py, *modules: str) -> dict[str, str]:
    from setuptools import Distribution

    command = setup_py.CachedBuildExt(Distribution({"name": "x"}))
    return {m: Path(command.get_ext_filename(m)).name for m in modules}


def test_a_complete_cache_gives_the_modules_without_running_mypyc(setup_py, tmp_path):
    names = names_of(setup_py, "pkg.engine", "pkg_group__mypyc")
    fill(tmp_path / "cache", names)
    extensions = setup_py.cached_extensions()
    assert sorted(e.name for e in extensions) == sorted(names)
    assert all(e.sources == [] for e in extensions)


def test_a_cache_missing_a_module_is_not_used(setup_py, tmp_path):
    names = names_of(setup_py, "pkg.engine", "pkg_group__mypyc")
    fill(tmp_path / "cache", names)
    (tmp_path / "cache" / names["pkg.engine"]).unlink()
    assert setup_py.cached_extensions() == []


def test_no_cache_means_a_build(setup_py):
    assert setup_py.cached_extensions() == []


def test_build_ext_copies_the_cached_modules_where_the_build_puts_them(setup_py, tmp_path):
    from setuptools import Distribution

    names = names_of(setup_py, "pkg.engine", "pkg_group__mypyc")
    fill(tmp_path / "cache", names)
    extensions = setup_py.cached_extensions()
    command = setup_py.CachedBuildExt(Distribution({"name": "x", "ext_modules": extensions}))
    command.build_lib = str(tmp_path / "lib")
    command.build_temp = str(tmp_path / "temp")
    command.ensure_finalized()
    command.run()
    engine = tmp_path / "lib" / "pkg" / names["pkg.engine"]
    assert engine.read_bytes() == b"compiled pkg.engine"
    assert (
        tmp_path / "lib" / names["pkg_group__mypyc"]
    ).read_bytes() == b"compiled pkg_group__mypyc"
    assert not (tmp_path / "temp").exists()  # nothing was compiled


def test_the_cache_key_changes_with_the_engine_sources(setup_py, monkeypatch, tmp_path):
    monkeypatch.undo()  # the real cache_folder
    spec = importlib.util.spec_from_file_location("btc_setup2", ROOT / "setup.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    # the key names the mypy version of the build (mypy is a build requirement only)
    fake = types.ModuleType("mypy.version")
    fake.__version__ = "1.99"
    monkeypatch.setitem(sys.modules, "mypy", types.ModuleType("mypy"))
    monkeypatch.setitem(sys.modules, "mypy.version", fake)
    before = module.cache_folder()
    sources = tmp_path / "platformer"
    sources.mkdir()
    for name in module.COMPILED:
        (sources / f"{name}.py").write_text(f"# {name}, edited\n")
    module.SOURCES = sources
    assert module.cache_folder() != before
