"""User-facing errors.

Anything a user can cause (a missing file, a corrupt episode, a bad option) raises a subclass of
``UserError``; the CLI prints its message on one line and exits non-zero, without a traceback.
Programming errors are left as ordinary exceptions.
"""

from __future__ import annotations


class UserError(Exception):
    """A problem the user can fix; its message is one line that names the file or field."""

    exit_code = 2


class ConfigError(UserError):
    """A bad configuration value, preset, option or embodiment definition."""


class DataError(UserError):
    """A missing, unreadable or malformed data file."""

    def __init__(self, path: object, message: str, key: str | None = None) -> None:
        self.path = str(path)
        self.key = key
        where = f"{self.path}:{key}" if key else self.path
        super().__init__(f"{where}: {message}")


class MessageError(UserError):
    """A malformed network message (counted and dropped by listeners, never fatal to a control loop)."""
