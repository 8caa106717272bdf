"""The process around the simulation, set up before JAX starts its backends: the XLA
options mjxbot's commands run with (`apply_xla_options`), the persistent compilation
cache (`enable_compilation_cache`) and joining a multi-host run (`start_distributed`)."""

from __future__ import annotations

import errno
import os
import tempfile
from collections.abc import Mapping, MutableMapping
from importlib import metadata
from pathlib import Path

from mjxbot.errors import InputError

# XLA's CPU backend hands reductions and small products to the YNNPACK library ("ynn"
# fusions). On the robot's geometry (the separations of its footprint from the 32
# nearest boxes, reduced over 10 axes) each such call costs far more than its
# arithmetic: without them the C engine ran 1.16-1.52x and MJX 1.31-1.40x faster on a
# 2-core CPU, and every robot's trajectory stayed the same bit for bit
# (docs/BENCHMARKS.md). The option is XLA's own and marked experimental, and an XLA that
# does not know an option in XLA_FLAGS aborts, so it is given only to the jaxlib
# releases it was checked with.
CPU_LIBRARY_FUSIONS_OFF = "--xla_cpu_experimental_ynn_fusion_type="
CHECKED_JAXLIB = ("0.10.2",)


def apply_xla_options(environ: MutableMapping[str, str],
                      jaxlib_version: str | None = None) -> bool:
    """Adds `CPU_LIBRARY_FUSIONS_OFF` to ``environ["XLA_FLAGS"]`` unless the user's own
    XLA_FLAGS already sets that option or the jaxlib is not one it was checked with.
    Returns whether it was added. Takes effect only before JAX's first computation."""
    flags = environ.get("XLA_FLAGS", "")
    if CPU_LIBRARY_FUSIONS_OFF.split("=")[0] in flags:
        return False
    if jaxlib_version is None:
        try:
            jaxlib_version = metadata.version("jaxlib")
        except metadata.PackageNotFoundError:
            return False
    if jaxlib_version not in CHECKED_JAXLIB:
        return False
    environ["XLA_FLAGS"] = f"{flags} {CPU_LIBRARY_FUSIONS_OFF}".strip()
    return True


# Where compiled programs are kept between runs: $MJXBOT_CACHE_DIR, else JAX's own
# $JAX_COMPILATION_CACHE_DIR, else the user's cache folder ($XDG_CACHE_HOME or ~/.cache)
# / mjxbot / jax; "off" keeps none.
CACHE_VARIABLE = "MJXBOT_CACHE_DIR"
JAX_CACHE_VARIABLE = "JAX_COMPILATION_CACHE_DIR"
CACHE_OFF = "off"


def compilation_cache_dir(environ: Mapping[str, str], given: str | None = None
                          ) -> Path | None:
    """The folder of the persistent compilation cache: ``given``, else
    ``$MJXBOT_CACHE_DIR``, else JAX's own setting, else the user's cache folder; None
    where it is "off"."""
    choice = given or environ.get(CACHE_VARIABLE, "") or environ.get(JAX_CACHE_VARIABLE, "")
    if choice.strip().lower() == CACHE_OFF:
        return None
    if choice:
        return _expanded(Path(choice))
    base = environ.get("XDG_CACHE_HOME") or str(Path(environ.get("HOME", "~")) / ".cache")
    return _expanded(Path(base)) / "mjxbot" / "jax"


def _expanded(path: Path) -> Path:
    try:
        return path.expanduser()
    except RuntimeError:  # ~user of no such user: refused where the folder is made
        return path


def enable_compilation_cache(folder: Path | None) -> str | None:
    """Keeps every compiled program in ``folder`` for later runs (JAX's persistent
    cache, keyed by the program, its shapes and the backend). A folder that cannot be
    made or written turns the cache off; returns why, for a warning (None: on, or off as
    asked)."""
    if folder is None:
        return None
    try:
        if folder.parts and folder.parts[0].startswith("~"):
            raise OSError(errno.ENOENT, "no such home folder")
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe-"):
            pass
    except (OSError, ValueError) as err:  # ValueError: a NUL in the name
        why = getattr(err, "strerror", None) or err
        return f"the compilation cache {folder} cannot be written ({why}); running without it"
    import jax

    jax.config.update("jax_compilation_cache_dir", os.fspath(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    return None


def start_distributed(environ: Mapping[str, str]) -> None:
    """Joins a multi-host run when ``MJXBOT_COORDINATOR`` is set (before any JAX work).

    ``MJXBOT_COORDINATOR=host:port`` with ``MJXBOT_NUM_PROCESSES`` and ``MJXBOT_PROCESS_ID``
    names the cluster explicitly; ``MJXBOT_COORDINATOR=auto`` lets JAX read it from Slurm,
    Open MPI or a TPU pod.
    """
    address = environ.get("MJXBOT_COORDINATOR", "")
    if not address:
        return
    import jax

    if address == "auto":
        jax.distributed.initialize()
        return
    try:
        n = int(environ["MJXBOT_NUM_PROCESSES"])
        i = int(environ["MJXBOT_PROCESS_ID"])
    except (KeyError, ValueError):
        raise InputError("MJXBOT_COORDINATOR is set, so MJXBOT_NUM_PROCESSES and "
                         "MJXBOT_PROCESS_ID must be set to whole numbers") from None
    if not 0 <= i < n:
        raise InputError(f"MJXBOT_PROCESS_ID {i} is outside 0..{n - 1}")
    jax.distributed.initialize(coordinator_address=address, num_processes=n, process_id=i)
