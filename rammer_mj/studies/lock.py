"""One process at a time in a study folder: a lock that names who holds it.

Two ``--resume`` runs on one folder would both run every missing trial and
append the same rows.  The lock is an ``flock`` on ``.rammer-mj.lock`` in the
folder; the kernel releases it when its holder ends, however it ends (even
SIGKILL), so a lock is never stale.  The file records the holder (process,
host, command, start time) so the second run can say whom it waits for.
"""

from __future__ import annotations

import fcntl
import json
import os
import shlex
import socket
import sys
import time
from pathlib import Path

from ..config import ConfigError

__all__ = ["LOCK_NAME", "FolderLock"]

LOCK_NAME = ".rammer-mj.lock"


def _holder_text(path: Path) -> str:
    try:
        h = json.loads(path.read_text(encoding="utf-8"))
        started = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(float(h["started"])))
        return (f"process {int(h['pid'])} on {h['host']} ({h['command'][:120]}), "
                f"running since {started}")
    except (OSError, ValueError, KeyError, TypeError):
        return "another process (it has not said which yet)"


class FolderLock:
    """``with FolderLock(folder):`` — this process alone works in ``folder``."""

    def __init__(self, folder: str | os.PathLike):
        self.folder = Path(folder)
        self.path = self.folder / LOCK_NAME
        self._fd: int | None = None

    def acquire(self) -> None:
        for _ in range(20):
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                os.close(fd)
                raise ConfigError(
                    f"{self.folder} is in use by {_holder_text(self.path)}; wait for it to "
                    "finish, or stop it, then run again") from None
            # The holder before us may have removed the file between our open and our lock:
            # then we hold a lock on a file nobody else will see; take the new one instead.
            try:
                same = os.stat(self.path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                self._fd = fd
                self._write_holder()
                return
            os.close(fd)
        raise ConfigError(f"{self.folder}: cannot take its lock {LOCK_NAME}; try again")

    def _write_holder(self) -> None:
        doc = {"pid": os.getpid(), "host": socket.gethostname(), "started": time.time(),
               "command": "rammer-mj " + shlex.join(sys.argv[1:]) if sys.argv[0].endswith(
                   ("rammer-mj", "cli.py")) else shlex.join(sys.argv)}
        data = (json.dumps(doc) + "\n").encode("utf-8")
        os.ftruncate(self._fd, 0)
        os.pwrite(self._fd, data, 0)

    def release(self) -> None:
        if self._fd is None:
            return
        try:
            self.path.unlink(missing_ok=True)   # while still held: no one locks a dead file
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> FolderLock:
        self.acquire()
        return self

    def __exit__(self, *exc) -> None:
        self.release()
