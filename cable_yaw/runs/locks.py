"""A run folder's edges: its lock, the temporaries a killed process left, and Ctrl-C while its
log is written."""

from __future__ import annotations

import errno
import fcntl
import os
import re
import signal
import threading
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

LOCK_NAME = ".run.lock"  # the lock file a run holds in its folder while it runs
_TMP_RE = re.compile(r"^\..+\.tmp-(\d+)$")  # runlog's temporary files: .<name>.tmp-<pid>
_held_locks: dict[str, int] = {}  # folders this process holds (resolved path -> lock file fd)


class RunDirBusy(RuntimeError):
    """Another process holds the run folder's lock (the message is one line)."""


@contextmanager
def lock_run_dir(out_dir: str | Path, lock_name: str = LOCK_NAME) -> Iterator[Path]:
    """Hold an exclusive lock on a run folder (``flock`` on its lock file, created with the folder)
    for the duration of the block; re-entrant within this process. A folder another process holds
    raises :class:`RunDirBusy`: two runs never write into one folder."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    key = str((out / lock_name).resolve())
    if key in _held_locks:
        yield out
        return
    fd = os.open(out / lock_name, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as exc:
        os.close(fd)
        if exc.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
            raise RunDirBusy(
                f"{out}: another cable-yaw process is running in this folder (it holds {out / lock_name});"
                " choose another output folder or wait for it"
            ) from None
        raise
    _held_locks[key] = fd
    try:
        yield out
    finally:
        del _held_locks[key]
        os.close(fd)


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. EPERM: it exists
        return True
    return True


def remove_stale_temporaries(out_dir: Path) -> list[Path]:
    """Remove the temporary files (``.<name>.tmp-<pid>``) a killed process left in a run folder:
    those of a process that no longer exists (call with the folder's lock held). Returns them."""
    removed = []
    for f in out_dir.iterdir():
        m = _TMP_RE.match(f.name)
        if m and int(m.group(1)) != os.getpid() and not _pid_alive(int(m.group(1))):
            try:
                f.unlink()
                removed.append(f)
            except OSError:
                pass
    return removed


@contextmanager
def deferred_sigint() -> Iterator[Callable[[], bool]]:
    """A critical section: SIGINT (Ctrl-C) is held back until the block ends. Yields a function
    telling whether one arrived; the caller honours it afterwards. Outside the main thread (where
    Python cannot install signal handlers) the block runs as is."""
    if threading.current_thread() is not threading.main_thread():
        yield lambda: False
        return
    got: list[int] = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: got.append(signum))
    try:
        yield lambda: bool(got)
    finally:
        signal.signal(signal.SIGINT, old)
