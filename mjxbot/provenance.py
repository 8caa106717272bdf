"""Where a result came from: device, software versions, date and command line."""

from __future__ import annotations

import datetime
import os
import platform
import shlex
import sys
from importlib import metadata
from pathlib import Path


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def device_description() -> str:
    """The JAX device the batch runs on, e.g. 'NVIDIA H100 80GB HBM3 x1' or a CPU model."""
    import jax

    devices = jax.devices()
    if devices[0].platform == "cpu":
        return f"CPU: {cpu_model()} ({os.cpu_count()} cores)"
    return f"{devices[0].device_kind} x{len(devices)}"


def software_versions() -> dict[str, str]:
    names = ("mjxbot", "jax", "jaxlib", "mujoco", "mujoco-mjx", "optax", "numpy")
    versions = {"python": sys.version.split()[0]}
    for name in names:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")


def stamp() -> dict[str, object]:
    """Where and when a result was made: ``device``, ``software`` (with the XLA options
    it ran with, `mjxbot.runtime`) and ``created``."""
    return {"device": device_description(),
            "software": {**software_versions(), "XLA_FLAGS": os.environ.get("XLA_FLAGS", "")},
            "created": now()}


def command_line(program: str, argv: list[str]) -> str:
    """The command that produced a result, as a user would type it."""
    return f"{program} {shlex.join(argv)}".strip()
