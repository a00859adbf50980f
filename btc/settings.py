"""Project settings: ``[tool.btc]`` in ``pyproject.toml``, or the same keys at the top of a
``btc.toml`` (docs/cli.md, "Project settings").

    # examples/robot/pyproject.toml
    [tool.btc]
    vocab = ["btc_robot.vocabulary:vocabulary"]   # MODULE:ATTR or FILE.py:ATTR, as --vocab
    path = ["."]                                  # import folders, relative to this file

:func:`find_settings` finds the settings of a file as ruff finds its own: from the file's folder
upwards, the closest folder holding a ``btc.toml``, or a ``pyproject.toml`` with a
``[tool.btc]`` table, wins (``btc.toml`` first when a folder has both; a ``pyproject.toml``
without the table is passed over).  The walk stops at the filesystem root and after the first
folder holding ``.git``: settings above a repository do not apply inside it.  Settings are not
merged: the closest file is the whole of them.

Keys (any other is an error naming the file, line and key):

- ``vocab``: a list of vocabularies, each ``MODULE:ATTR`` or ``FILE.py:ATTR``
  (:func:`btc.vocabulary.load_spec`); a relative ``FILE.py`` is found from the settings file;
- ``path``: a list of folders, relative to the settings file, put at the front of the import
  path while the ``vocab`` modules are imported (default ``["."]``, the settings file's folder);
- ``level``: the level ``btc learn`` plays when none is given (a file relative to the settings
  file, or ``GEN.yaml@SEEDS``).

The settings name Python code that btc imports, as pytest imports a ``conftest.py``: run btc
on repositories you trust, or pass ``--isolated`` (the verbs that take ``--vocab``), which
ignores every settings file.
"""

from __future__ import annotations

import difflib
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from btc.errors import BTError
from btc.files import quote_refusal, read_text
from btc.vocabulary import Vocabulary, load_spec

__all__ = ["Settings", "SettingsError", "find_settings", "load_settings", "SETTINGS_FILES"]

#: The files a folder's settings are read from, in order of preference.
SETTINGS_FILES = ("btc.toml", "pyproject.toml")

#: The keys a settings table may hold.
KEYS = ("vocab", "path", "level")


class SettingsError(BTError):
    """A settings file btc cannot use: malformed TOML, an unknown key, a value of the wrong
    type, a vocabulary that does not load.  Names the file, and the line and key."""


@dataclass(frozen=True)
class Settings:
    """The settings that apply to a file: ``file`` is where they were read (None: no settings
    file was found, and every field is empty)."""

    file: Path | None = None
    #: the vocabulary specs, as written
    vocab: tuple[str, ...] = ()
    #: the import folders, absolute
    path: tuple[Path, ...] = ()
    #: the default level (a path made absolute, or ``GEN.yaml@SEEDS`` with an absolute path)
    level: str | None = None
    #: line of each key in the file (for messages)
    lines: dict[str, int] = field(default_factory=dict, compare=False, repr=False)
    #: ``tool.btc.`` in a ``pyproject.toml``: what a key is called in messages
    prefix: str = field(default="", compare=False, repr=False)
    #: the text of the file (messages show the key's line)
    source: str | None = field(default=None, compare=False, repr=False)

    @property
    def folder(self) -> Path | None:
        return self.file.parent if self.file is not None else None

    def vocabularies(self) -> list[Vocabulary]:
        """The vocabularies ``vocab`` names, imported with ``path`` on the import path (each
        spec once per settings file: a second call returns the same objects).  A vocabulary
        that does not load is a :class:`SettingsError` at its key."""
        if self.file is None or not self.vocab:
            return []
        key = (self.file, self.vocab, self.path)
        cached = _LOADED.get(key)
        if cached is not None:
            return cached
        found: list[Vocabulary] = []
        for i, spec in enumerate(self.vocab):
            try:
                found.extend(
                    load_spec(spec, base=self.folder, path=self.path, label=f"[{i}] {spec!r}")
                )
            except BTError as e:
                raise self.error(e.message, "vocab") from None
        _LOADED[key] = found
        return found

    def error(self, message: str, key: str) -> SettingsError:
        """A :class:`SettingsError` at ``key`` of this file."""
        line = self.lines.get(key)
        reason = quote_refusal(self.file, kinds=(".toml",)) if self.file is not None else None
        if reason is not None:
            return SettingsError(
                f"a vocabulary of the settings does not load (its text is not shown: {reason})",
                filename=_shown(self.file),
                line=line,
                column=1 if line is not None else None,
            )
        return SettingsError(
            f"{self.prefix}{key}: {message}",
            filename=_shown(self.file),
            line=line,
            column=1 if line is not None else None,
            key=self.prefix + key,
            source=self.source,
        )


_LOADED: dict[tuple, list[Vocabulary]] = {}
_READ: dict[tuple[Path, float, int], Settings] = {}


def find_settings(
    path: str | os.PathLike, *, cache: dict[Path, Path | None] | None = None
) -> Settings:
    """The settings that apply to ``path`` (a file or a folder; ``-`` stands for the working
    folder): the closest settings file above it (see the module's docstring), read and
    checked, or ``Settings()`` when there is none.  Raises :class:`SettingsError` for a
    settings file btc cannot use.

    Each call looks at the folders afresh (a long-running caller sees settings change); a
    command that reads many files passes one ``cache`` dict to all its calls, so each folder
    is looked at once."""
    start = Path.cwd() if os.fspath(path) == "-" else Path(os.path.abspath(path))
    if not start.is_dir():
        start = start.parent
    file = _closest(start, {} if cache is None else cache)
    return Settings() if file is None else load_settings(file)


def _closest(start: Path, cache: dict[Path, Path | None]) -> Path | None:
    walked: list[Path] = []
    found: Path | None = None
    folder = start
    while True:
        if folder in cache:
            found = cache[folder]
            break
        walked.append(folder)
        hit = _settings_in(folder)
        if hit is not None:
            found = hit
            break
        if (folder / ".git").exists() or folder.parent == folder:
            break
        folder = folder.parent
    for f in walked:
        cache[f] = found
    return found


def _settings_in(folder: Path) -> Path | None:
    candidate = folder / "btc.toml"
    if candidate.is_file():
        return candidate
    candidate = folder / "pyproject.toml"
    if candidate.is_file():
        try:
            text = read_text(candidate)
        except BTError:
            return candidate  # unreadable: reading it again reports why
        if _TOOL_BTC.search(text) or ("btc" in text and _has_tool_btc(text)):
            return candidate
    return None


def _has_tool_btc(text: str) -> bool:
    """Whether a ``pyproject.toml`` without a ``[tool.btc]`` header still has the table
    (``[tool]`` with ``btc = {...}``, or dotted keys); a file that does not parse is not ours
    to report."""
    try:
        data = _toml().loads(text)
    except Exception:
        return False
    tool = data.get("tool")
    return isinstance(tool, dict) and "btc" in tool


_TOOL_BTC = re.compile(r"^\s*\[\s*tool\s*\.\s*btc\s*[\].]", re.MULTILINE)


def load_settings(file: str | os.PathLike) -> Settings:
    """The settings in ``file`` (a ``btc.toml``, or a ``pyproject.toml``'s ``[tool.btc]``)."""
    file = Path(os.path.abspath(file))
    try:
        st = file.stat()
        stamp = (file, st.st_mtime, st.st_size)
    except OSError:
        stamp = None
    if stamp is not None and stamp in _READ:
        return _READ[stamp]
    try:
        settings = _read(file)
    except SettingsError as e:
        # A settings file that is a symlink out of its folder, or a system file, is not quoted
        # (docs/cli.md, "What error messages quote"): a cloned repository's btc.toml linked to
        # a private file must not print its lines.
        reason = quote_refusal(file, kinds=(".toml",))
        if reason is not None:
            raise e.without_text("not a valid settings file", reason) from None
        raise
    if stamp is not None:
        _READ[stamp] = settings
    return settings


def _toml() -> Any:
    if sys.version_info >= (3, 11):
        import tomllib
    else:  # pragma: no cover - Python 3.10
        import tomli as tomllib
    return tomllib


_TOML_POSITION = re.compile(r"\s*\(at line (\d+), column (\d+)\)\s*$")


def _read(file: Path) -> Settings:
    shown = _shown(file)
    text = read_text(file)
    tomllib = _toml()
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        message = str(e)
        m = _TOML_POSITION.search(message)
        line = column = None
        if m:
            line, column = int(m.group(1)), int(m.group(2))
            message = message[: m.start()]
        raise SettingsError(
            f"not valid TOML: {message}", filename=shown, line=line, column=column, source=text
        ) from None
    in_pyproject = file.name == "pyproject.toml"
    if in_pyproject:
        table = data.get("tool", {}).get("btc", {}) if isinstance(data.get("tool"), dict) else {}
        prefix = "tool.btc."
    else:
        table, prefix = data, ""
    lines = _key_lines(text, "tool.btc" if in_pyproject else "")

    def error(message: str, key: str) -> SettingsError:
        line = lines.get(key)
        return SettingsError(
            f"{prefix}{key}: {message}",
            filename=shown,
            line=line,
            column=1 if line is not None else None,
            key=prefix + key,
            source=text,
        )

    if not isinstance(table, dict):
        raise SettingsError(f"{prefix or 'the file'} must be a table", filename=shown)
    for key in table:
        if key not in KEYS:
            close = difflib.get_close_matches(key, KEYS, n=1, cutoff=0.6)
            hint = (
                f" (did you mean '{close[0]}'?)" if close else f" (the keys are {', '.join(KEYS)})"
            )
            raise error(f"unknown key{hint}", key)

    def strings(key: str) -> list[str]:
        value = table.get(key, [])
        if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
            raise error('expected a list of strings (vocab = ["MODULE:ATTR", ...])', key)
        return value

    vocab = strings("vocab")
    for spec in vocab:
        if not spec.partition(":")[0]:
            raise error(f"{spec!r}: expected MODULE:ATTR or FILE.py:ATTR", "vocab")
    folders = strings("path") if "path" in table else ["."]
    path = tuple(Path(os.path.normpath(file.parent / f)) for f in folders)
    level = table.get("level")
    if level is not None:
        if not isinstance(level, str) or not level:
            raise error('expected a level file (a string: "level.yaml" or "gen.yaml@1-5")', "level")
        name, at, seeds = level.rpartition("@") if "@" in level else (level, "", "")
        level = os.path.normpath(file.parent / name) + at + seeds
    return Settings(
        file=file,
        vocab=tuple(vocab),
        path=path,
        level=level,
        lines={k: lines[k] for k in KEYS if k in lines},
        prefix=prefix,
        source=text,
    )


_HEADER = re.compile(r"^\s*\[\s*([^\[\]]+?)\s*\]\s*(?:#.*)?$")
_KEY = re.compile(r"^\s*([A-Za-z0-9_-]+|\"[^\"]*\")\s*=")


def _key_lines(text: str, table: str) -> dict[str, int]:
    """The line of each top-level key of ``table`` ("" for the top of the file) in ``text``:
    tomllib gives no positions, and a message should still point at the key."""
    found: dict[str, int] = {}
    current = ""
    for number, line in enumerate(text.splitlines(), 1):
        header = _HEADER.match(line)
        if header is not None:
            current = re.sub(r"\s*\.\s*", ".", header.group(1))
            continue
        if current != table:
            continue
        key = _KEY.match(line)
        if key is not None:
            found.setdefault(key.group(1).strip('"'), number)
    return found


def _shown(file: Path | None) -> str | None:
    """A settings file as messages name it: relative to the working folder when below it."""
    if file is None:
        return None
    try:
        return os.path.relpath(file)
    except ValueError:  # another drive (Windows)
        return os.fspath(file)
