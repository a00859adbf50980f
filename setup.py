"""Build hook: compile the platformer engine with mypyc when it can be, else install it as is.

The metadata lives in pyproject.toml; this file only adds the optional extension modules.
``btc.stdlib.platformer.engine``, ``.sprites``, ``.tiles`` and ``.context`` are compiled
together by mypyc (their ``.py`` sources are installed beside the compiled modules and are the
pure-Python fallback: ``BTC_PURE_ENGINE=1`` selects them, see ``stdlib/platformer/__init__.py``).
Without mypyc or a C compiler, or with ``BTC_PURE_BUILD=1``, btc installs the pure-Python engine
alone.

The shared library's name carries a digest of their sources, so an installed or in-place
build is only used while the sources it was compiled from are unchanged.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import sys
from pathlib import Path

from setuptools import setup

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


setup(ext_modules=extensions())
