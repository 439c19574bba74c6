"""Starting Warp quietly: no banner, no compile messages, and none of the native notices a
machine without a GPU prints on every start (they would open every CPU command's output)."""

from __future__ import annotations

import contextlib
import os
import sys
import tempfile

import warp as wp

# Lines Warp's native code writes to stderr when there is no CUDA driver, or a CUDA device is
# asked for where none is: the command's own message says the same in one line.
NO_GPU_NOTICES = ("Could not find or load the NVIDIA CUDA driver", "Warp CUDA error")


@contextlib.contextmanager
def native_stderr(drop: tuple[str, ...]):
    """Capture what native code writes to file descriptor 2 and pass it on afterwards, less the
    lines containing any of `drop`."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            for line in tmp.read().decode(errors="replace").splitlines(keepends=True):
                if not any(p in line for p in drop):
                    sys.stderr.write(line)
            sys.stderr.flush()


def quiet_warp() -> None:
    """Keep Warp's start-up banner, per-module compile messages and no-driver notice out of
    our report, and start it."""
    wp.config.quiet = True
    wp.config.log_level = wp.LOG_WARNING
    with native_stderr(NO_GPU_NOTICES):
        wp.init()


def find_device(name: str):
    """wp.get_device(name), or None where there is no such device (without Warp's native error
    lines, which the caller's message replaces)."""
    quiet_warp()
    with native_stderr(NO_GPU_NOTICES):
        try:
            return wp.get_device(name)
        except (RuntimeError, ValueError):
            return None
