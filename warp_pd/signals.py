"""SIGTERM, SIGINT and SIGHUP (a closed terminal) during a run: note them, let the loop
finish its step, checkpoint, and stop. A second Ctrl-C stops at once."""

from __future__ import annotations

import signal
import threading


STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGINT", "SIGHUP") if hasattr(signal, name))


class StopRequest:
    def __init__(self):
        self.signal_name: str | None = None
        self._old = {}

    @property
    def raised(self) -> bool:
        return self.signal_name is not None

    def _handle(self, signum, frame):
        if self.signal_name is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.signal_name = signal.Signals(signum).name

    def __enter__(self):
        if threading.current_thread() is threading.main_thread():
            for sig in STOP_SIGNALS:
                self._old[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(self, *exc):
        for sig, handler in self._old.items():
            signal.signal(sig, handler)
        return False
