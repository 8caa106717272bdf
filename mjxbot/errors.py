"""The library's errors: what a user gave that is wrong, said in one line.

A message names a setting (not a command-line flag) as ```name``` in backticks, e.g.
``use `engine` mjx``; a `SettingError` carries the name of the setting whose value is
wrong. The command line shows each named setting as its flag.
"""

from __future__ import annotations

from pathlib import Path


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
    """A setting's value is wrong; ``field`` names the setting (e.g. ``eval_seconds``,
    ``weights.stuck_mm``), so that whoever took the value can say where it came from."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field
