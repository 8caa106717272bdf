"""Files mjxbot writes: each is written whole or not at all."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any


def write_atomic(path: str | Path, data: bytes) -> None:
    """Writes ``data`` to a temporary file of its own beside ``path``, then renames it into
    place: a reader (or another process writing the same file) never sees half of it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_umask())  # as open() would have made it, not mkstemp's 0600
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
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
