"""One process per run folder: a lock file holding the owner's pid, host and command.

A second `scenario`, `resume` or sweep on a folder in use is refused with the owner named; a
lock left by a process that no longer runs (on this host) is taken over. A lock from another
host cannot be checked from here: it is refused, and the message says which file to remove
once that host's run is known to be gone.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import shlex
import socket
import sys
from pathlib import Path

from .errors import WarpPdError

RUN_LOCK = "warp-pd.lock"
SWEEP_LOCK = "warp-pd-sweep.lock"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


class FolderLock:
    def __init__(self, folder: Path, name: str = RUN_LOCK):
        self.path = Path(folder) / name
        self.held = False

    def _owner(self) -> dict | None:
        try:
            return json.loads(self.path.read_text())
        except (OSError, ValueError):
            return None  # gone, or torn by a crash while being written: not a live owner

    def acquire(self) -> "FolderLock":
        me = {"pid": os.getpid(), "host": socket.gethostname(), "command": shlex.join(sys.argv),
              "since": _dt.datetime.now().isoformat(timespec="seconds")}
        for _ in range(3):
            try:
                fd = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                owner = self._owner()
                if owner is not None and (owner.get("host") != me["host"] or _alive(int(owner.get("pid", -1)))):
                    where = "" if owner.get("host") == me["host"] else f" on {owner.get('host')}"
                    raise WarpPdError(
                        f"{self.path.parent} is in use by process {owner.get('pid')}{where} since {owner.get('since')} "
                        f"({owner.get('command')}); wait for it, or remove {self.path} if it is gone") from None
                self.path.unlink(missing_ok=True)  # stale: its owner has stopped
                continue
            with os.fdopen(fd, "w") as fh:
                fh.write(json.dumps(me))
            self.held = True
            return self
        raise WarpPdError(f"could not take the lock {self.path}")

    def release(self) -> None:
        if self.held:
            owner = self._owner()
            if owner is not None and owner.get("pid") == os.getpid():
                self.path.unlink(missing_ok=True)
            self.held = False

    def __enter__(self) -> "FolderLock":
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()
