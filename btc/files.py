"""Reading inputs and writing outputs safely.

Outputs are written atomically (a temporary file in the same folder, then ``os.replace``), so a
failed or interrupted run never leaves a half-written file or destroys what the user had.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from btc.errors import BTError

__all__ = ["read_text", "write_atomic"]


def read_text(path: str | os.PathLike) -> str:
    """The UTF-8 text of ``path``; an unreadable or undecodable file is a :class:`BTError`."""
    name = os.fspath(path)
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise BTError("no such file", filename=name) from None
    except IsADirectoryError:
        raise BTError("is a directory, not a file", filename=name) from None
    except OSError as e:
        raise BTError(f"cannot read: {e.strerror or e}", filename=name) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        column = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise BTError(
            f"not UTF-8 text (byte 0x{data[e.start]:02x})", filename=name, line=line, column=column
        ) from None


def check_writable(path: str | os.PathLike) -> None:
    """Raise a :class:`BTError` now if ``path`` cannot be written later (its folder is missing or
    not writable, or it is a folder): commands that run long check their outputs first, so no
    work is lost to a bad path."""
    target = Path(path)
    folder = target.parent if str(target.parent) else Path(".")
    name = os.fspath(path)
    if not folder.is_dir():
        raise BTError("the folder does not exist", filename=name)
    if target.is_dir():
        raise BTError("is a directory, not a file", filename=name)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise BTError("the folder is not writable", filename=name)


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Write ``data`` to ``path`` so that the file is either the old one or the whole new one."""
    target = Path(path)
    mode = "wb" if isinstance(data, bytes) else "w"
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise BTError("the folder does not exist", filename=os.fspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    except OSError as e:
        raise BTError(f"cannot write: {e.strerror or e}", filename=os.fspath(path)) from None
    try:
        with os.fdopen(fd, mode, **({} if mode == "wb" else {"encoding": "utf-8"})) as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        try:
            os.chmod(tmp, 0o644 & ~_umask())
        except OSError:
            pass
        os.replace(tmp, target)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError):
            raise BTError(f"cannot write: {e.strerror or e}", filename=os.fspath(path)) from None
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
