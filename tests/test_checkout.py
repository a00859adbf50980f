"""`python -m btc` and `import btc` from the repository root work as from an install.

In a checkout, grammar/ and stdlib/ sit beside btc/ (pyproject.toml's package-dir installs them as
btc.grammar and btc.stdlib); btc/__init__.py maps them for a checkout.  Each test runs Python with
``-S`` so that no ``.pth`` file (an editable install's finder) is processed: the dependencies are
on PYTHONPATH, and the current directory, first on sys.path, is the repository root or a copy.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import btc

ROOT = Path(__file__).resolve().parent.parent


def _python(
    args: list[str], cwd: Path, path: list[str] | None = None
) -> subprocess.CompletedProcess:
    """Run this interpreter without site processing, with the dependencies' folders on the path."""
    paths = sysconfig.get_paths()
    dependencies = [paths["purelib"], paths["platlib"]]
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "BTC_"))}
    env["PYTHONPATH"] = os.pathsep.join([*(path or []), *dependencies])
    return subprocess.run(
        [sys.executable, "-S", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_python_m_btc_version_from_the_repository_root():
    done = _python(["-m", "btc", "--version"], ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"btc {btc.__version__}"


def test_python_m_btc_checks_a_platformer_tree_from_the_repository_root():
    # needs btc.grammar (the parser) and btc.stdlib (the platformer vocabulary)
    done = _python(["-m", "btc", "check", "examples/mario.bt"], ROOT)
    assert done.returncode == 0, done.stderr
    assert "internal error" not in done.stderr


def test_import_btc_from_the_repository_root_is_the_checkout():
    code = (
        "import btc, btc.stdlib.platformer, importlib.resources\n"
        "print(btc.__file__)\n"
        "print(btc.stdlib.__file__)\n"
        "print(importlib.resources.files('btc.grammar').joinpath('bt.lark').is_file())\n"
        "print(btc.format(btc.parse('tree t: fallback(a, b)\\n')), end='')\n"
    )
    done = _python(["-c", code], ROOT)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0] == str(ROOT / "btc" / "__init__.py")
    assert lines[1] == str(ROOT / "stdlib" / "__init__.py")
    assert lines[2] == "True"
    assert lines[3] == "tree t: fallback(a, b)"


def test_an_installed_layout_does_not_use_the_checkout_finder(tmp_path: Path):
    # The installed layout: grammar and stdlib inside the package (pyproject.toml's package-dir).
    site = tmp_path / "site"
    ignore = shutil.ignore_patterns("__pycache__", "*.so")
    shutil.copytree(ROOT / "btc", site / "btc", ignore=ignore)
    shutil.copytree(ROOT / "grammar", site / "btc" / "grammar", ignore=ignore)
    shutil.copytree(ROOT / "stdlib", site / "btc" / "stdlib", ignore=ignore)
    code = (
        "import sys, btc, btc.stdlib\n"
        "print(any(type(f).__name__ == '_CheckoutFinder' for f in sys.meta_path))\n"
        "print(btc.stdlib.__file__)\n"
    )
    done = _python(["-c", code], tmp_path, path=[str(site)])
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == ["False", str(site / "btc" / "stdlib" / "__init__.py")]
