"""Errors that reach the user as one line (and the exit codes of the command line)."""

from __future__ import annotations

from pathlib import Path

EXIT_OK = 0
EXIT_FAILURE = 1  # the run went wrong (numerical failure, I/O error)
EXIT_USAGE = 2  # bad input: arguments, map, gains or checkpoint file
EXIT_INTERRUPTED = 130  # stopped by Ctrl-C / SIGTERM after saving a checkpoint


class InputError(Exception):
    """Something the user gave us is wrong; says where (file and line) and what."""

    def __init__(self, message: str, path: str | Path | None = None,
                 line: int | None = None):
        super().__init__(message)
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line

    def __str__(self) -> str:
        where = self.path or ""
        if self.path and self.line is not None:
            where += f":{self.line}"
        return f"{where}: {self.message}" if where else self.message


class SettingError(InputError):
    """A setting's value is wrong; ``field`` names the setting (e.g. ``eval_seconds``), so
    the command line can name its flag (``cli.SETTING_FLAGS``)."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field
