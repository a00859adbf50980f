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


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Write ``data`` to ``path`` so that the file is either the old one or the whole new one."""
    target = Path(path)
    mode = "wb" if isinstance(data, bytes) else "w"
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise BTError("the folder does not exist", filename=os.fspath(path))
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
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
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
