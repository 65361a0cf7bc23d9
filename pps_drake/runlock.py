"""One writer per target: a run holds a lock on its output folder or graph file while it writes there.

The lock is an advisory `flock` on a small file beside the target (`DIR/.pps-drake.lock`, or
`FILE.lock` for a graph file) that holds the holder's pid. The kernel drops a `flock` when its process
dies, however it dies (SIGKILL too), so a lock left by a dead process is simply taken over; the pid in
the file only names the holder in the error. A second run on a held target refuses at once.
"""
from __future__ import annotations

import fcntl
import os
from pathlib import Path

from pps_drake.errors import PpsError

LOCK_NAME = ".pps-drake.lock"


class TargetBusy(PpsError):
    """Another live run holds the target's lock."""


def lock_path(target: str | Path, folder: bool) -> Path:
    target = Path(target)
    return target / LOCK_NAME if folder else target.with_name(target.name + ".lock")


class RunLock:
    """`with RunLock(target, folder=True):` holds the target for this process, or raises TargetBusy.

    Locks nest per process: taking a target this process already holds is a no-op."""

    _held: dict[Path, int] = {}  # lock file -> depth, in this process

    def __init__(self, target: str | Path, folder: bool = True):
        self.target = Path(target)
        self.path = lock_path(target, folder)
        self.folder = folder
        self._fd: int | None = None

    def __enter__(self) -> RunLock:
        key = self._key = self.path.resolve()
        if RunLock._held.get(key):
            RunLock._held[key] += 1
            return self
        if self.folder:
            if self.target.exists() and not self.target.is_dir():
                raise PpsError(f"{self.target} is a file, not a folder: choose another --out")
        elif self.target.is_dir():
            raise PpsError(f"{self.target} is a folder: --out must name a file, e.g. {self.target / 'graph.npz'}")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except (FileExistsError, NotADirectoryError):
            raise PpsError(f"cannot create {self.path.parent}: a part of that path is a file") from None
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "unknown"
                os.close(fd)
                raise TargetBusy(f"{self.target} is in use by another pps-drake run (pid {holder}); "
                                 "wait for it to end or stop it") from None
            # The file may have been removed and made anew between open and flock: lock the one on disk.
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        self._fd = fd
        RunLock._held[key] = 1
        return self

    def __exit__(self, *exc) -> None:
        key = self._key  # as taken: the path may resolve otherwise by now
        RunLock._held[key] -= 1
        if RunLock._held[key] or self._fd is None:
            return
        del RunLock._held[key]
        try:
            self.path.unlink(missing_ok=True)  # holding the lock: nobody else can be between open and flock
        finally:
            os.close(self._fd)
            self._fd = None
