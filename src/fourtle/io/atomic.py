"""Write a file so that a crash leaves either the old file or the new one, never half of either.

The data goes to a temporary file in the same directory (so the rename stays on one file system),
is flushed and fsynced, and then replaces the target with :func:`os.replace`, which is atomic on
POSIX and Windows.  On any failure the temporary file is removed and the target is untouched.

A process killed during a save (``kill -9``, a power cut) cannot remove its temporary file, so
the names say whose they are, ``.<target>.fourtle-tmp-<pid>-<random><suffix>``, and every later
save (and every session opened) in that folder removes the ones whose process is gone or that
have not been written to for :data:`STALE_SECONDS`.  Nothing else in the folder is touched.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import secrets
import time
from pathlib import Path
from typing import Callable, Iterator

TEMP_MARK = ".fourtle-tmp-"
#: a temporary file untouched for this long is stale even if its pid is alive (pids are reused)
STALE_SECONDS = 5 * 60
_TEMP_NAME = re.compile(r"^\..+" + re.escape(TEMP_MARK) + r"(\d+)-[0-9a-f]{8,}(?:\..*)?$")


def _default_mode() -> int:
    # mkstemp creates 0600; a saved file should get the permissions a plain open() would give
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``.

    ``suffix`` defaults to the target's extension, so writers that pick a format from the file
    name (meshio) still see the right one.  The caller writes and closes the file; this fsyncs
    it, renames it over ``path`` and fsyncs the directory.
    """
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    remove_stale_temp_files(directory)
    tmp = _create_temp(directory, target.name, target.suffix if suffix is None else suffix)
    try:
        yield tmp
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        try:
            mode = target.stat().st_mode & 0o7777
        except FileNotFoundError:
            mode = _default_mode()
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise
    _fsync_directory(directory)


def atomic_write_bytes(path: str | os.PathLike, data: bytes | Callable[[object], None]) -> None:
    """Write ``data`` (bytes, or a function that writes to a binary file object) atomically."""
    with atomic_path(path) as tmp:
        with open(tmp, "wb") as f:
            if callable(data):
                data(f)
            else:
                f.write(data)
            f.flush()


def temp_name(target_name: str, suffix: str = "", pid: int | None = None) -> str:
    """The name of one of our temporary files for ``target_name`` (random part included)."""
    pid = os.getpid() if pid is None else pid
    return f".{target_name}{TEMP_MARK}{pid}-{secrets.token_hex(6)}{suffix}"


def _create_temp(directory: Path, target_name: str, suffix: str) -> Path:
    for _ in range(100):
        tmp = directory / temp_name(target_name, suffix)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        except FileExistsError:  # pragma: no cover - 48 random bits
            continue
        os.close(fd)
        return tmp
    raise FileExistsError(errno.EEXIST, "could not create a temporary file", str(directory))  # pragma: no cover


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's live process
        return True
    except (OSError, OverflowError, ValueError):  # pragma: no cover - e.g. Windows semantics
        return True
    return True


def remove_stale_temp_files(directory: str | os.PathLike, now: float | None = None) -> list[str]:
    """Delete our temporary files in ``directory`` left by saves that never finished.

    A file is stale when the process in its name no longer runs, or when it has not changed for
    :data:`STALE_SECONDS`.  Returns the names removed.  Never raises: a folder we cannot list or
    a file we cannot delete is left as it is.
    """
    now = time.time() if now is None else now
    removed = []
    try:
        entries = list(os.scandir(directory))
    except OSError:
        return removed
    for entry in entries:
        m = _TEMP_NAME.match(entry.name)
        if not m:
            continue
        try:
            if not entry.is_file(follow_symlinks=False):
                continue
            age = now - entry.stat(follow_symlinks=False).st_mtime
            pid = int(m.group(1))
            if pid == os.getpid() and age < STALE_SECONDS:
                continue  # possibly a save of this very process in another thread
            if _pid_alive(pid) and age < STALE_SECONDS:
                continue
            os.unlink(entry.path)
            removed.append(entry.name)
        except (OSError, ValueError, OverflowError):
            continue
    return removed


def writable_problem(path: str | os.PathLike) -> str | None:
    """Why ``path`` cannot be written (a sentence fragment), or None if it looks writable.

    A cheap check before long work (a fine mesh, a rendering), so that a typo in the output path
    fails at once; the write itself still reports any error it meets.
    """
    target = Path(path)
    directory = target.parent if str(target.parent) else Path(".")
    if target.is_dir():
        return "it is a directory"
    if not directory.is_dir():
        return f"the folder {os.fspath(directory)} does not exist" if not directory.exists() \
            else f"{os.fspath(directory)} is not a folder"
    if not os.access(directory, os.W_OK | os.X_OK):
        return f"the folder {os.fspath(directory)} is not writable"
    return None


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    atomic_write_bytes(path, text.encode(encoding))


def _fsync_directory(directory: Path) -> None:
    """Make the rename itself durable (POSIX); harmless to skip where unsupported."""
    if os.name != "posix":  # pragma: no cover
        return
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # pragma: no cover
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover - some file systems refuse fsync on directories
        pass
    finally:
        os.close(fd)
