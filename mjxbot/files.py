"""Files mjxbot writes, each written whole or not at all, and its JSON files read back
(`read_json`), every problem one line."""

from __future__ import annotations

import json
import os
import stat
import tempfile
from pathlib import Path
from typing import Any

from mjxbot.errors import InputError

MAX_JSON_BYTES = 256 * 2**20  # a gains file or checkpoint with a long history is a few MiB


def write_atomic(path: str | Path, data: bytes) -> None:
    """Writes ``data`` to a temporary file of its own beside ``path``, then renames it into
    place: a reader (or another process writing the same file) never sees half of it. A
    file that cannot be written is an `InputError` naming it."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as err:
        raise InputError(f"cannot write: {err.strerror or err}", path) from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # as open() would have made it, not mkstemp's 0600
        os.replace(tmp, path)
    except BaseException as err:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(err, OSError):
            raise InputError(f"cannot write: {err.strerror or err}", path) from None
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def to_json(value: Any) -> Any:
    """``json.dumps``'s hook for the library's result types: their ``to_json()``."""
    if hasattr(value, "to_json"):
        return value.to_json()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


def json_text(payload: Any) -> str:
    """``payload`` as indented JSON, result types (`mjxbot.stats.Interval`, ...) included."""
    return json.dumps(payload, indent=2, default=to_json) + "\n"


def write_json_atomic(path: str | Path, payload: dict) -> None:
    write_atomic(path, json_text(payload).encode("utf-8"))


def write_text_atomic(path: str | Path, text: str) -> None:
    write_atomic(path, text.encode("utf-8"))


def read_bytes(path: str | Path, what: str, limit: int, missing: str | None = None) -> bytes:
    """A regular file's bytes, at most ``limit`` of them (a device or a pipe would never
    end); `InputError` naming the file otherwise. ``missing``: the message for a file that
    is not there (default ``no such WHAT``)."""
    path = Path(path)
    try:
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):
            kind = "a directory" if stat.S_ISDIR(info.st_mode) else "not a regular file"
            raise InputError(f"is {kind}, not a {what}", path)
        if info.st_size > limit:
            most = f"{limit // 2**20} MiB" if limit >= 2**20 else f"{limit // 2**10} KiB"
            raise InputError(f"is {info.st_size} bytes, too large for a {what} (at most "
                             f"{most})", path)
        with open(path, "rb") as f:
            return f.read(limit + 1)
    except (FileNotFoundError, NotADirectoryError):
        raise InputError(missing or f"no such {what}", path) from None
    except (OSError, ValueError) as err:  # ValueError: a NUL in the path
        raise InputError(f"cannot read the {what}: {getattr(err, 'strerror', None) or err}",
                         path) from None


def read_json(path: str | Path, what: str, missing: str | None = None) -> Any:
    """The JSON value of a file (UTF-8, a BOM allowed); any problem is an `InputError`
    naming the file and, where it has one, the line."""
    raw = read_bytes(path, what, MAX_JSON_BYTES, missing)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError("is not UTF-8 text", path, raw[: err.start].count(b"\n") + 1
                         ) from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as err:
        raise InputError(f"not valid JSON: {err.msg}", path, err.lineno) from None
    except RecursionError:
        raise InputError("not valid JSON: nested too deeply", path) from None
    except ValueError:  # the one other: an integer of more digits than Python converts
        raise InputError("not valid JSON: a number of more than 4300 digits", path) from None
