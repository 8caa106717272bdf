"""The library's errors: what a user gave that is wrong, said in one line.

A message names a setting (not a command-line flag) as ```name``` in backticks, e.g.
``use `engine` mjx``; a `SettingError` carries the name of the setting whose value is
wrong. The command line shows each named setting as its flag.
"""

from __future__ import annotations

import contextlib
import warnings
from collections.abc import Iterator
from pathlib import Path


def one_line(text: str) -> str:
    """``text`` as one printable line: line breaks and tabs as spaces, other characters a
    terminal would act on (escapes, bells) as ``?``."""
    return "".join(c if c.isprintable() else " " if c.isspace() else "?" for c in text)


def clip(text: str, limit: int = 40) -> str:
    """Text quoted in a message: one line, printable, at most ``limit`` characters."""
    text = one_line(text[: 4 * limit])
    return text if len(text) <= limit else text[: limit - 3] + "..."


class InputError(Exception):
    """Something the user gave us is wrong; says where (file and line) and what, in one
    line whatever the file's name or the message quote."""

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
        return one_line(f"{where}: {self.message}" if where else self.message)


class SettingError(InputError):
    """A setting's value is wrong; ``field`` names the setting (e.g. ``eval_seconds``,
    ``weights.stuck_mm``), so that whoever took the value can say where it came from."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field


@contextlib.contextmanager
def warnings_held() -> Iterator[None]:
    """The warnings of the block, shown once it ends without an error: an input refused
    is told in its error's one line, not after warnings about it."""
    with warnings.catch_warnings(record=True) as held:
        yield
    for w in held:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, source=w.source)
