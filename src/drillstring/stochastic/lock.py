"""One writer at a time: an exclusive lock file on a Monte Carlo store or a run folder.

The lock is a small JSON file (the host, PID and start of the process holding it, the
command it runs, and a heartbeat).  It is created atomically: written under a private name,
then hard-linked to the lock's name, which fails when the name exists (``link`` is atomic on
local and network file systems, where ``O_EXCL`` is not always; where a file system has no
hard links, ``O_CREAT | O_EXCL``).  A second process is refused with one line naming the
holder (:class:`LockedError`), unless the lock is *stale*:

- held by a process of this host that no longer runs (its PID is gone, or now belongs to a
  process started at another time), or
- held from another host whose heartbeat is older than :data:`STALE_AFTER_S`: the holder
  rewrites the heartbeat every :data:`HEARTBEAT_S` from a thread while it holds the lock.

A stale lock is taken over with a :class:`StoreWarning` saying whose it was.  The takeover
itself is serialised by a second lock file (``<lock>.takeover``), so two runs finding the same
stale lock cannot both take it.  The holder releases the lock on every way out of its block:
a normal return, an exception, Ctrl-C (KeyboardInterrupt; on the command line, see
:func:`interrupt_ends_process`) and SIGTERM (while a lock is held, SIGTERM removes this
process's lock files and ends the process at once, status 143, as Python's default would but
without leaving the locks).  A SIGKILL or a crash of the machine
leaves the file behind; the next run takes it over.  A holder that finds
its lock taken from it (it was suspended longer than the heartbeat allows) stops writing with
:class:`LockLostError` at its next check.
"""

from __future__ import annotations

import contextlib
import json
import os
import secrets
import shlex
import signal
import socket
import sys
import threading
import time
import warnings
from datetime import UTC, datetime
from pathlib import Path

from drillstring.config import ConfigError

__all__ = ["HEARTBEAT_S", "STALE_AFTER_S", "Lock", "LockLostError", "LockedError",
           "StoreError", "StoreWarning", "interrupt_ends_process", "store_lock_path"]

#: Seconds between two heartbeats of a lock's holder.
HEARTBEAT_S = 10.0
#: A lock held from another host is stale once its heartbeat is this old (s): twelve missed
#: heartbeats, generous for clocks a few seconds apart and a busy shared file system.
STALE_AFTER_S = 120.0
#: A takeover lock older than this (s) was left by a run killed while taking over.
TAKEOVER_STALE_S = 30.0


class StoreError(ConfigError):
    """A store or run folder that cannot be used as asked (in use by another run, damaged,
    of an unknown format).  ``hint`` says what to do (the command line prints it)."""

    def __init__(self, message: str, hint: str | None = None) -> None:
        super().__init__(message)
        self.hint = hint

    def __reduce__(self):
        return type(self), (str(self), self.hint)


class LockedError(StoreError):
    """Another run holds the lock of a store or run folder."""


class LockLostError(StoreError):
    """This run's lock was taken over by another run (this one was suspended too long)."""


class StoreWarning(UserWarning):
    """Something a run did to a store or run folder that the user should know of: a stale
    lock taken over, damaged realisations recomputed, a store without checksums."""


def store_lock_path(store: str | Path) -> Path:
    """The lock file of a Monte Carlo store: beside it (``S.zarr.lock``), so that the store
    itself can be created by one atomic rename."""
    p = Path(store)
    return p.with_name(p.name + ".lock")


def _process_start(pid: int) -> str | None:
    """When process ``pid`` started (clock ticks since boot, Linux ``/proc``), None where
    unknown: a PID reused by a later process has another start."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rsplit(")", 1)[1].split()[19]


def _alive(pid: int, start: str | None) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:   # another user's process: running
        pass
    now = _process_start(pid)
    return start is None or now is None or now == start


def _command() -> str:
    argv = list(sys.argv) or ["python"]
    if argv[0].endswith("__main__.py") or Path(argv[0]).name == "drillstring":
        argv[0] = "drillstring"
    text = shlex.join(argv)
    return text if len(text) <= 300 else text[:297] + "..."


def _stamp(t: float) -> str:
    return datetime.fromtimestamp(t, UTC).isoformat(timespec="seconds").replace("+00:00", "Z")


def describe(holder: dict) -> str:
    """Who holds a lock, in words (from the lock file's content)."""
    if not holder.get("pid"):
        return "an unknown run (the lock file cannot be read)"
    return (f"pid {holder['pid']} on host {holder.get('host', '?')}, started "
            f"{_stamp(float(holder.get('started', 0)))}, running `{holder.get('command', '?')}`")


_held: dict[Path, Lock] = {}     # the locks this process holds, by lock file (re-entrant)
_held_guard = threading.Lock()
_sigterm_previous = None


def _on_sigterm(signum, frame):
    """Release this process's locks and end it at once (status 128 + signum).  Not an
    exception: one raised here could surface inside a C extension's call (a compiled kernel's
    dispatcher) that does not expect it and crash the process; what a kill leaves is safe
    (Zarr writes each chunk atomically, the status flags last), only the lock needs removing."""
    for held in list(_held.values()):
        with contextlib.suppress(OSError):
            if (held._read() or {}).get("token") == held.token:
                held.path.unlink()
    os._exit(128 + signum)


def _on_interrupt(signum, frame):
    os.write(2, b"drillstring: interrupted\n")
    _on_sigterm(signum, frame)


@contextlib.contextmanager
def interrupt_ends_process():
    """Within the block (the command line), Ctrl-C ends the process as SIGTERM does (locks
    released, status 130) instead of raising KeyboardInterrupt, which can surface inside a
    compiled kernel's dispatcher and crash the process, leaving the locks behind.  Python
    callers keep their KeyboardInterrupt."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, _on_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class Lock:
    """An exclusive lock file at ``path`` for ``what`` (e.g. ``"store S.zarr"``), as a
    context manager.  ``wait``: seconds to wait for a live holder before refusing (0: refuse
    at once).  Re-entrant within a process: a nested lock of the same file is the same lock."""

    def __init__(self, path: str | Path, what: str, wait: float = 0.0):
        self.path = Path(path).absolute()
        self.what = what
        self.wait = wait
        self.token = secrets.token_hex(8)
        self.lost = False
        self._depth = 0
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    # -- the lock file -------------------------------------------------------------------
    def _content(self) -> dict:
        now = time.time()
        started = getattr(self, "_started", now)
        self._started = started
        return {"host": socket.gethostname(), "pid": os.getpid(),
                "pid_start": _process_start(os.getpid()), "started": started,
                "command": _command(), "heartbeat": now, "token": self.token,
                "what": self.what}

    def _read(self) -> dict | None:
        """The lock file's content; None when there is none; {"mtime": ...} when it cannot
        be parsed (being written without hard links, or damaged)."""
        try:
            text = self.path.read_bytes().decode("utf-8", "replace")
            mtime = self.path.stat().st_mtime
        except FileNotFoundError:
            return None
        try:
            out = json.loads(text)
            if isinstance(out, dict) and "pid" in out:
                return out
        except ValueError:
            pass
        return {"heartbeat": mtime}

    def _write_private(self, content: dict) -> Path:
        tmp = self.path.with_name(f"{self.path.name}.{self.token}.tmp")
        tmp.write_text(json.dumps(content) + "\n")
        return tmp

    def _create(self) -> bool:
        """Create the lock file if there is none (atomically); whether this call did."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self._write_private(self._content())
        try:
            os.link(tmp, self.path)
            return True
        except FileExistsError:
            return False
        except OSError:   # no hard links on this file system
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                return False
            with os.fdopen(fd, "w") as f:
                f.write(tmp.read_text())
            return True
        finally:
            tmp.unlink(missing_ok=True)

    def _stale(self, holder: dict) -> str | None:
        """Why ``holder``'s lock is stale, or None while it is live."""
        if holder.get("pid") and holder.get("host") == socket.gethostname():
            if _alive(int(holder["pid"]), holder.get("pid_start")):
                return None
            return "its process is no longer running"
        age = time.time() - float(holder.get("heartbeat", 0.0))
        if age > STALE_AFTER_S:
            return f"no heartbeat for {age:.0f} s (stale after {STALE_AFTER_S:g} s)"
        return None

    def _take_over(self, stale: dict) -> bool:
        """Replace the stale lock ``stale`` by ours, one taker at a time."""
        guard = self.path.with_name(self.path.name + ".takeover")
        try:
            fd = os.open(guard, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                if time.time() - guard.stat().st_mtime > TAKEOVER_STALE_S:
                    guard.unlink(missing_ok=True)
            except FileNotFoundError:
                pass
            return False
        os.close(fd)
        try:
            if self._read() != stale:   # changed meanwhile: look again
                return False
            self.path.unlink(missing_ok=True)
            return self._create()
        finally:
            guard.unlink(missing_ok=True)

    # -- acquiring and releasing ---------------------------------------------------------
    def acquire(self) -> Lock:
        with _held_guard:
            mine = _held.get(self.path)
        if mine is not None:   # this process holds it already: the same lock, once more
            mine._depth += 1
            return mine
        deadline = time.monotonic() + self.wait
        while not self._create():
            holder = self._read()
            if holder is None:
                continue
            reason = self._stale(holder)
            if reason is not None:
                if self._take_over(holder):
                    warnings.warn(f"{self.what}: took over the stale lock of "
                                  f"{describe(holder)} ({reason})", StoreWarning, stacklevel=3)
                    break
                time.sleep(0.05)
                continue
            if time.monotonic() >= deadline:
                raise LockedError(
                    f"{self.what} is in use by another run: {describe(holder)} "
                    f"(lock file {self.path})",
                    hint="wait for that run to end, or use another store or folder")
            time.sleep(0.2)
        self._depth = 1
        with _held_guard:
            _held[self.path] = self
        self._thread = threading.Thread(target=self._beat, name="lock-heartbeat", daemon=True)
        self._thread.start()
        _sigterm_on()
        return self

    def _beat(self) -> None:
        while not self._stop.wait(HEARTBEAT_S):
            try:
                holder = self._read()
                if holder is None or holder.get("token") != self.token:
                    self.lost = True
                    return
                os.replace(self._write_private(self._content()), self.path)
            except OSError:   # a full disk, a file server away: the next beat tries again
                continue

    def check(self) -> None:
        """Raise :class:`LockLostError` if another run has taken this lock over."""
        if self.lost or (self._read() or {}).get("token") != self.token:
            self.lost = True
            raise LockLostError(f"{self.what}: another run took over this run's lock while "
                                "it was suspended; stopped writing",
                                hint="let the other run finish (rerunning resumes)")

    def release(self) -> None:
        self._depth -= 1
        if self._depth > 0:
            return
        self._stop.set()
        if self._thread is not None:
            self._thread.join()
        with _held_guard:
            _held.pop(self.path, None)
        if (self._read() or {}).get("token") == self.token:
            self.path.unlink(missing_ok=True)
        _sigterm_off()

    def __enter__(self) -> Lock:
        self._owner = self.acquire()
        return self._owner

    def __exit__(self, *exc) -> None:
        self._owner.release()


def _sigterm_on() -> None:
    """While this process holds a lock, SIGTERM releases it before ending the process (which
    Python's default does at once, leaving the lock)."""
    global _sigterm_previous
    if threading.current_thread() is not threading.main_thread() or len(_held) != 1:
        return
    if signal.getsignal(signal.SIGTERM) is signal.SIG_DFL:
        _sigterm_previous = signal.signal(signal.SIGTERM, _on_sigterm)


def _sigterm_off() -> None:
    global _sigterm_previous
    if _sigterm_previous is None or _held:
        return
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _sigterm_previous)
        _sigterm_previous = None
