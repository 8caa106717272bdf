"""The process around the simulation, set up before JAX starts its backends: the XLA
options mjxbot's commands run with (`apply_xla_options`) and joining a multi-host run
(`start_distributed`)."""

from __future__ import annotations

from collections.abc import Mapping, MutableMapping
from importlib import metadata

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
