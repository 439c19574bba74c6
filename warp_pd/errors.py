"""Errors that the command line reports as one short paragraph, without a traceback, and the
one way a run prints a warning."""

import sys


def warn(text: str) -> None:
    """Warnings go to stderr even with --quiet."""
    print(f"warning: {text}", file=sys.stderr, flush=True)


class WarpPdError(Exception):
    """Base class: a problem the user can fix (bad input, unstable settings, missing file)."""


class ConfigError(WarpPdError):
    """A scenario field is missing, unknown, of the wrong type or out of range."""

    def __init__(self, field: str, message: str):
        self.field, self.message = field, message
        super().__init__(f"scenario field `{field}`: {message}")


class StabilityError(WarpPdError):
    """The time step is above a stability limit of the model."""


class InstabilityDetected(WarpPdError):
    """The run produced non-finite values."""


class Interrupted(WarpPdError):
    """The run was stopped by a signal after writing a checkpoint."""

    exit_code = 3
