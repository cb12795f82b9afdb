"""One writer per output folder: the lock file a batch holds while it runs.

Two batches writing one output folder would race on its files (one's clean-up
removing a report the other has just written, a summary listing a result
whose file is gone).  :class:`FolderLock` makes the second one stop at once,
naming the first.  The lock is an advisory ``flock`` on a small file in the
folder, held for the batch's lifetime: the kernel releases it when the
holder's process ends, however it ends (``kill -9`` included), so a lock left
by a dead process is simply taken over.  Where ``flock`` does not exist
(Windows) the file is created exclusively and a lock whose process is gone
is taken over.
"""

from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path

try:  # POSIX
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

__all__ = ["FolderLock", "FolderBusy", "LOCK_NAME"]

#: The lock file's name inside the folder (hidden: never taken as a mesh).
LOCK_NAME = ".spherical-batch.lock"


class FolderBusy(OSError):
    """Another live process holds the folder's lock.

    Attributes
    ----------
    holder : dict
        What the holder wrote in the lock file (``pid``, ``host``,
        ``started``, ``command``), as far as it could be read.
    """

    def __init__(self, message, holder=None):
        super().__init__(message)
        self.holder = holder or {}


def _describe(holder):
    parts = []
    if holder.get("pid") is not None:
        parts.append(f"process {holder['pid']}")
    if holder.get("host"):
        parts.append(f"on {holder['host']}")
    if holder.get("started"):
        parts.append(f"since {holder['started']}")
    text = " ".join(parts) or "another process"
    if holder.get("command"):
        text += f": {holder['command']}"
    return text


def _read(fd_or_path):
    try:
        if isinstance(fd_or_path, int):
            os.lseek(fd_or_path, 0, os.SEEK_SET)
            data = os.read(fd_or_path, 65536)
        else:
            data = Path(fd_or_path).read_bytes()
        holder = json.loads(data.decode("utf-8") or "{}")
        return holder if isinstance(holder, dict) else {}
    except (OSError, ValueError):
        return {}


def _alive(pid):
    """Whether process ``pid`` exists (on this host)."""
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OSError, ValueError, TypeError):
        return True  # it exists but is not ours, or we cannot tell
    return True


class FolderLock:
    """The lock of an output folder, held from :meth:`acquire` to :meth:`release`.

    Parameters
    ----------
    folder : str or os.PathLike
        An existing folder.
    command : str, optional
        What the holder runs, for the message another process gets.

    Attributes
    ----------
    path : pathlib.Path
        The lock file.
    stale : dict or None
        After :meth:`acquire`: what a previous holder that died without
        releasing the lock had written (None when the lock was free): its
        partial files may still be in the folder.

    Examples
    --------
    >>> import tempfile
    >>> d = tempfile.mkdtemp()
    >>> with FolderLock(d) as lock:
    ...     FolderLock(d).acquire()
    Traceback (most recent call last):
    ...
    spherical.cli.folder_lock.FolderBusy: ...
    """

    def __init__(self, folder, *, command=None):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self.command = command
        self.stale = None
        self._fd = None

    def _content(self):
        return json.dumps({
            "pid": os.getpid(), "host": socket.gethostname(),
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "command": self.command,
        }).encode("utf-8")

    def acquire(self):
        """Take the lock, or raise :class:`FolderBusy` naming its holder.

        Returns
        -------
        FolderLock
            ``self``.
        """
        if self._fd is not None:
            return self
        if fcntl is None:  # pragma: no cover - Windows
            return self._acquire_exclusive()
        for _ in range(100):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = _read(fd)
                os.close(fd)
                raise FolderBusy(
                    f"output folder {self.folder} is in use by another batch "
                    f"({_describe(holder)}); wait for it to finish, or give "
                    "another output folder", holder) from None
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # the holder removed this file as we opened it
                os.close(fd)
                continue
            previous = _read(fd)
            self.stale = previous or None
            os.ftruncate(fd, 0)
            os.lseek(fd, 0, os.SEEK_SET)
            os.write(fd, self._content())
            self._fd = fd
            return self
        raise FolderBusy(f"output folder {self.folder}: could not take its lock "
                         f"file {self.path}")  # pragma: no cover

    def _acquire_exclusive(self):  # pragma: no cover - Windows
        for _ in range(2):
            try:
                fd = os.open(self.path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                holder = _read(self.path)
                if holder.get("host") == socket.gethostname() and not _alive(
                        holder.get("pid")):
                    self.stale = holder
                    os.remove(self.path)
                    continue
                raise FolderBusy(
                    f"output folder {self.folder} is in use by another batch "
                    f"({_describe(holder)}); wait for it to finish, or give "
                    "another output folder", holder) from None
            os.write(fd, self._content())
            self._fd = fd
            return self
        raise FolderBusy(f"output folder {self.folder}: could not take its lock "
                         f"file {self.path}")

    def release(self):
        """Give the lock up and remove its file (nothing when not held)."""
        if self._fd is None:
            return
        try:
            os.remove(self.path)
        except OSError:
            pass
        os.close(self._fd)  # closing releases the flock
        self._fd = None

    @property
    def held(self):
        """Whether this object holds the lock."""
        return self._fd is not None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()
        return False
