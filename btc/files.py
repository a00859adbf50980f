"""Reading inputs and writing outputs safely.

Inputs are read only from regular files (a FIFO, a device such as ``/dev/zero`` or a folder is
refused before anything is read) and at most :data:`MAX_INPUT_BYTES` of them.

Outputs are written atomically (a temporary file in the same folder, then ``os.replace``), so a
failed or interrupted run never leaves a half-written file or destroys what the user had.  The
file keeps its identity: a symlink is followed and the real file replaced (the link stays a
link), the mode and, where permitted, the owner of the old file are kept, and a file with other
hard links, or without write permission, is refused (replacing it would silently break the
links, or rewrite a file its owner protected).  Temporary files carry the writer's process id, so
one left behind by a process that was killed (``kill -9`` cannot be caught) is removed by the
next write to the same file.
"""

from __future__ import annotations

import errno
import os
import re
import stat
import tempfile
from pathlib import Path

from btc.errors import SYSTEM_FOLDERS, BTError

__all__ = [
    "read_text",
    "read_bytes",
    "write_atomic",
    "check_writable",
    "quote_refusal",
    "refused_quote",
    "MAX_INPUT_BYTES",
    "SYSTEM_FOLDERS",
]

#: Largest input file read (bytes).  The largest real inputs (learned trees, 100,000-node
#: generated trees, framework maps) are below 10 MB; the cap keeps a wrong path from
#: exhausting memory.
MAX_INPUT_BYTES = 64 * 1024 * 1024


def _describe_special(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "is a directory, not a file"
    if stat.S_ISFIFO(mode):
        return "is a FIFO (named pipe), not a regular file"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "is a device, not a regular file"
    if stat.S_ISSOCK(mode):
        return "is a socket, not a regular file"
    return "is not a regular file"


def read_bytes(path: str | os.PathLike, *, limit: int | None = None) -> bytes:
    """The bytes of the regular file ``path`` (at most ``limit``, default MAX_INPUT_BYTES);
    anything else is a :class:`BTError` that names the file and never quotes its content."""
    name = os.fspath(path)
    limit = MAX_INPUT_BYTES if limit is None else limit
    if "\0" in name:
        raise BTError("a file name cannot contain a NUL character", filename=repr(name)[1:-1])
    try:
        # O_NONBLOCK: opening a FIFO must not wait for a writer; fstat then refuses it.
        fd = os.open(name, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        raise BTError("no such file", filename=name) from None
    except IsADirectoryError:
        raise BTError("is a directory, not a file", filename=name) from None
    except OSError as e:
        raise BTError(f"cannot read: {e.strerror or e}", filename=name) from None
    try:
        info = os.fstat(fd)
        if not stat.S_ISREG(info.st_mode):
            raise BTError(_describe_special(info.st_mode), filename=name)
        if info.st_size > limit:
            raise BTError(
                f"is {info.st_size:,} bytes; inputs are limited to {limit:,} bytes",
                filename=name,
            )
        chunks = []
        total = 0
        while True:
            chunk = os.read(fd, 1 << 20)
            if not chunk:
                break
            total += len(chunk)
            if total > limit:  # the file grew while we read it
                raise BTError(f"is over the input limit of {limit:,} bytes", filename=name)
            chunks.append(chunk)
        return b"".join(chunks)
    except OSError as e:
        raise BTError(f"cannot read: {e.strerror or e}", filename=name) from None
    finally:
        os.close(fd)


def read_text(path: str | os.PathLike) -> str:
    """The UTF-8 text of ``path``; an unreadable or undecodable file is a :class:`BTError`."""
    name = os.fspath(path)
    data = read_bytes(path)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        column = e.start - (data.rfind(b"\n", 0, e.start) + 1) + 1
        raise BTError(
            f"not UTF-8 text (byte 0x{data[e.start]:02x})", filename=name, line=line, column=column
        ) from None


def quote_refusal(
    path: str | os.PathLike, *, within: str | os.PathLike | None = None, kinds: tuple = ()
) -> str | None:
    """Why an error in the file ``path`` must not quote its text, or None when it may.

    This is the one rule for what error messages quote (docs/cli.md, "What error messages
    quote").  An error may show a line of a file under the caret, and words of it in the
    message, only when all of these hold:

    - the file's real path (symlinks followed) is a regular file outside :data:`SYSTEM_FOLDERS`;
    - its real path lies inside the real path of ``within``: for a file the user named, the
      folder they named it in (the default); for a file another file refers to (an import, a
      level's ``map:``, a demo's ``level.path``), the folder of the file the user named that
      led to it.  A ``..`` or a symlink out of that tree breaks the rule;
    - ``kinds`` (suffixes such as ``(".bt",)``) given, the real file's name ends with one:
      a file reached by reference is quoted only when it is a kind of file btc reads.

    A file that breaks the rule is still read when it must be; its errors keep the file name
    and position, and say what is wrong without quoting it (:meth:`btc.BTError.without_text`).
    """
    name = os.fspath(path)
    if "\0" in name:
        return "its name is not a file name"
    try:
        real = os.path.realpath(name)
    except (OSError, ValueError):
        return "its real path cannot be found"
    system = _system_folder(real)
    if system is not None:
        return f"it is a system file under {system}"
    try:
        info = os.stat(real)
    except OSError:
        return "it cannot be inspected"
    if not stat.S_ISREG(info.st_mode):
        return "it is not a regular file"
    folder = os.fspath(within) if within is not None else (os.path.dirname(name) or ".")
    try:
        root = os.path.realpath(folder)
    except (OSError, ValueError):
        return "its folder cannot be found"
    if os.path.commonpath([root, real]) != root:
        if within is None:
            return f"it is a symlink out of its folder {folder}/"
        return (
            f"it is outside {folder}/, the folder it was reached from; check it on its own to"
            " see the problem in full"
        )
    if kinds and not real.lower().endswith(tuple(k.lower() for k in kinds)):
        return f"it is not a {' or '.join(kinds)} file"
    return None


def refused_quote(
    error: BTError,
    path: str | os.PathLike,
    summary: str,
    *,
    within: str | os.PathLike | None = None,
    kinds: tuple = (),
) -> BTError:
    """``error``, if it is an error in the file ``path`` that may not be quoted
    (:func:`quote_refusal`), as :meth:`btc.BTError.without_text` with ``summary``; else
    ``error`` itself (an error in another file is that file's reader's business)."""
    name = os.fspath(path)
    if error.filename != name:
        return error
    reason = quote_refusal(name, within=within, kinds=kinds)
    return error if reason is None else error.without_text(summary, reason)


def _system_folder(real: str) -> str | None:
    for folder in SYSTEM_FOLDERS:
        if real == folder or real.startswith(folder + os.sep):
            return folder
    return None


def _real_target(path: str | os.PathLike) -> Path:
    """The file a write to ``path`` replaces: symlinks followed (also dangling ones, whose target
    is created)."""
    name = os.fspath(path)
    if "\0" in name:
        raise BTError("a file name cannot contain a NUL character", filename=repr(name)[1:-1])
    return Path(os.path.realpath(name))


def check_writable(path: str | os.PathLike) -> None:
    """Raise a :class:`BTError` now if ``path`` cannot be written later (its folder is missing or
    not writable, it is a folder or a special file, it has other hard links, it is read-only):
    commands that run long check their outputs first, so no work is lost to a bad path."""
    name = os.fspath(path)
    target = _real_target(path)
    folder = target.parent
    if not folder.is_dir():
        raise BTError("the folder does not exist", filename=name)
    try:
        info = os.stat(target)
    except FileNotFoundError:
        info = None
    except OSError as e:
        raise BTError(f"cannot write: {e.strerror or e}", filename=name) from None
    if info is not None:
        if stat.S_ISDIR(info.st_mode):
            raise BTError("is a directory, not a file", filename=name)
        if not stat.S_ISREG(info.st_mode):
            raise BTError(_describe_special(info.st_mode) + "; not replaced", filename=name)
        if info.st_nlink > 1:
            raise BTError(
                f"has {info.st_nlink} hard links; replacing it would break them "
                "(write to another path, or remove the other links first)",
                filename=name,
            )
        if not info.st_mode & 0o222 or not os.access(target, os.W_OK):
            raise BTError("the file is read-only; not replaced", filename=name)
    if not os.access(folder, os.W_OK | os.X_OK):
        raise BTError("the folder is not writable", filename=name)


_TMP = re.compile(r"^\.(?P<name>.+)\.(?P<pid>\d+)\.[^.]+\.tmp$")


def _remove_stale(folder: Path, target_name: str) -> None:
    """Remove temporary files of writes to ``target_name`` whose process is gone."""
    try:
        entries = os.listdir(folder)
    except OSError:
        return
    for entry in entries:
        m = _TMP.match(entry)
        if not m or m.group("name") != target_name:
            continue
        pid = int(m.group("pid"))
        if pid == os.getpid() or _alive(pid):
            continue
        try:
            os.unlink(folder / entry)
        except OSError:
            pass


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError):
        return True
    return True


def write_atomic(path: str | os.PathLike, data: str | bytes) -> None:
    """Write ``data`` to ``path`` so that the file is either the old one or the whole new one,
    keeping the file's identity (module docstring)."""
    name = os.fspath(path)
    check_writable(path)
    target = _real_target(path)
    folder = target.parent
    try:
        old = os.stat(target)
    except OSError:
        old = None
    _remove_stale(folder, target.name)
    payload = data.encode("utf-8") if isinstance(data, str) else data
    try:
        fd, tmp = tempfile.mkstemp(
            prefix=f".{target.name}.{os.getpid()}.", suffix=".tmp", dir=folder
        )
    except OSError as e:
        raise BTError(f"cannot write: {e.strerror or e}", filename=name) from None
    try:
        try:
            view = memoryview(payload)
            while view:
                written = os.write(fd, view)
                view = view[written:]
            os.fsync(fd)
            if old is not None:
                os.fchmod(fd, stat.S_IMODE(old.st_mode))
                try:
                    os.fchown(fd, old.st_uid, old.st_gid)
                except OSError:  # not permitted for a user who is not the owner: keep ours
                    pass
            else:
                os.fchmod(fd, 0o666 & ~_umask())
        finally:
            os.close(fd)
        os.replace(tmp, target)
    except BaseException as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(e, OSError):
            message = e.strerror or str(e)
            if e.errno == errno.EFBIG:
                message = "the file is too large for this file system or limit"
            raise BTError(f"cannot write: {message}", filename=name) from None
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask
