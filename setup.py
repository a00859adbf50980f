"""Build hook: compile the platformer engine with mypyc when it can be, else install it as is.

The metadata lives in pyproject.toml; this file only adds the optional extension modules.
``btc.stdlib.platformer.engine``, ``.sprites``, ``.tiles`` and ``.context`` are compiled
together by mypyc (their ``.py`` sources are installed beside the compiled modules and are the
pure-Python fallback: ``BTC_PURE_ENGINE=1`` selects them, see ``stdlib/platformer/__init__.py``).
Without mypyc or a C compiler, or with ``BTC_PURE_BUILD=1``, btc installs the pure-Python engine
alone.

The shared library's name carries a digest of their sources, so an installed or in-place
build is only used while the sources it was compiled from are unchanged.

The engine is compiled once per source digest, Python and mypy version (issue 24): pip builds a
local folder in the folder itself, so ``build/engine-cache/KEY/`` survives from one ``pip
install .`` to the next, and a second install (``pip install '.[gym]'`` after ``pip install .``,
a reinstall) copies the compiled modules from there instead of running mypyc and the C compiler
again.  docs/engine.md ("Builds") says what pip still does each time.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import sys
import sysconfig
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent
SOURCES = HERE / "stdlib" / "platformer"
#: The compiled modules, in the order their digest is taken (the same list and digest as
#: stdlib/platformer/__init__.py's).
COMPILED = ("engine", "sprites", "tiles", "context")


def source_digest() -> str:
    h = hashlib.sha256()
    for name in COMPILED:
        h.update((SOURCES / f"{name}.py").read_bytes())
    return h.hexdigest()[:16]


#: setup.py commands that build extension modules (metadata queries need none).
BUILDS = {"build", "build_ext", "bdist_wheel", "editable_wheel", "develop", "install"}


def cache_folder() -> Path | None:
    """Where the compiled modules of these sources are kept between builds: one folder per
    source digest, Python ABI (the extension suffix) and mypy version; None without mypy."""
    try:
        from mypy.version import __version__ as mypy_version
    except ImportError:
        return None
    suffix = sysconfig.get_config_var("EXT_SUFFIX") or sys.implementation.cache_tag
    recipe = hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:8]  # this file's flags
    abi = suffix.strip(".").replace(".", "-")
    key = f"{source_digest()}-{recipe}-{abi}-mypy{mypy_version}"
    return HERE / "build" / "engine-cache" / key


#: the cache's list of the extension modules it holds (their names), written last
MANIFEST = "modules.json"


def cached_extensions() -> list:
    """The extension modules of a complete cache of these sources (no mypyc run: their C
    sources are not needed, :class:`CachedBuildExt` copies the compiled files), else []."""
    folder = cache_folder()
    if folder is None or not (folder / MANIFEST).is_file():
        return []
    try:
        names = json.loads((folder / MANIFEST).read_text())
    except (OSError, ValueError):
        return []
    if not all(isinstance(n, str) and (folder / n).is_file() for n in names.values()):
        return []
    print(f"btc: the engine compiled before is reused from {os.path.relpath(folder, HERE)}")
    return [Extension(name, sources=[], optional=True) for name in names]


class CachedBuildExt(build_ext):
    """``build_ext`` that takes a module compiled before from :func:`cache_folder` and keeps
    each module it compiles there."""

    def build_extension(self, ext: Extension) -> None:
        folder = cache_folder()
        target = self.get_ext_fullpath(ext.name)
        filename = os.path.basename(self.get_ext_filename(ext.name))
        cached = folder / filename if folder is not None else None
        if cached is not None and cached.is_file() and not ext.sources:
            os.makedirs(os.path.dirname(target) or ".", exist_ok=True)
            shutil.copyfile(cached, target)
            return
        super().build_extension(ext)
        if folder is not None and os.path.isfile(target):
            folder.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(target, folder / filename)

    def run(self) -> None:
        super().run()
        folder = cache_folder()
        if folder is None or not self.extensions or not all(e.sources for e in self.extensions):
            return
        names = {e.name: os.path.basename(self.get_ext_filename(e.name)) for e in self.extensions}
        if all((folder / n).is_file() for n in names.values()):
            (folder / MANIFEST).write_text(json.dumps(names, indent=1))  # the cache is complete


def extensions() -> list:
    if not BUILDS.intersection(sys.argv[1:]):
        return []
    if os.environ.get("BTC_PURE_BUILD", "") not in ("", "0"):
        print("btc: BTC_PURE_BUILD is set: the pure-Python engine only")
        return []
    try:
        from mypyc.build import mypycify
    except ImportError:
        print("btc: mypyc is not available: the pure-Python engine only")
        return []
    cached = cached_extensions()
    if cached:
        return cached
    # mypyc names a module after its path, so the sources are laid out as the installed
    # package (btc/stdlib/platformer/*.py) in a staging folder.
    stage = HERE / "build" / "mypyc-src"
    shutil.rmtree(stage, ignore_errors=True)
    package = stage / "btc" / "stdlib" / "platformer"
    package.mkdir(parents=True)
    for folder in (stage / "btc", stage / "btc" / "stdlib", package):
        (folder / "__init__.py").write_text("")
    for name in COMPILED:
        shutil.copyfile(SOURCES / f"{name}.py", package / f"{name}.py")
    cwd = os.getcwd()
    os.chdir(stage)
    try:
        modules = mypycify(
            [
                "--ignore-missing-imports",  # btc.errors is not staged
                *(f"btc/stdlib/platformer/{name}.py" for name in COMPILED),
            ],
            opt_level="3",
            group_name=f"btc_platformer_{source_digest()}",
            target_dir=str(stage / "c"),
        )
    except BaseException as error:  # mypy type errors exit through SystemExit
        print(f"btc: mypyc failed ({error!r}): the pure-Python engine only", file=sys.stderr)
        return []
    finally:
        os.chdir(cwd)
    for ext in modules:
        ext.sources = [s if os.path.isabs(s) else str(stage / s) for s in ext.sources]
        ext.include_dirs = [d if os.path.isabs(d) else str(stage / d) for d in ext.include_dirs]
        ext.optional = True  # a failed C build leaves the pure-Python engine
    return modules


if __name__ == "__main__":  # pip's build backend runs this file as __main__; tests import it
    setup(ext_modules=extensions(), cmdclass={"build_ext": CachedBuildExt})
