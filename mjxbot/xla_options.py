"""The XLA options mjxbot's commands run with, set before JAX starts its backends."""

from __future__ import annotations

from collections.abc import MutableMapping
from importlib import metadata

# XLA's CPU backend hands reductions and small products to the YNNPACK library ("ynn"
# fusions). On the robot's geometry (the separations of its footprint from the 32
# nearest boxes, reduced over 10 axes) each such call costs far more than the
# arithmetic: without them the C engine's cycle is about 1.27x faster on a CPU, and
# every robot's trajectory and metrics stay the same bit for bit (docs/BENCHMARKS.md).
# The option is XLA's own and marked experimental; an XLA that does not know it aborts,
# so it is given only to the jaxlib releases it was checked with.
CPU_LIBRARY_FUSIONS_OFF = "--xla_cpu_experimental_ynn_fusion_type="
CHECKED_JAXLIB = ((0, 10, 2), (0, 12, 0))  # [from, to)


def _release(version: str) -> tuple[int, ...]:
    parts = []
    for part in version.split(".")[:3]:
        digits = "".join(ch for ch in part if ch.isdigit()) or "0"
        parts.append(int(digits))
    return tuple(parts)


def apply(environ: MutableMapping[str, str], jaxlib_version: str | None = None) -> bool:
    """Adds `CPU_LIBRARY_FUSIONS_OFF` to ``environ["XLA_FLAGS"]`` unless the user's own
    XLA_FLAGS already sets that option or the jaxlib is not one it was checked with.
    Returns whether it was added. Takes effect only before JAX's first computation."""
    flags = environ.get("XLA_FLAGS", "")
    option = CPU_LIBRARY_FUSIONS_OFF.split("=")[0]
    if option in flags:
        return False
    if jaxlib_version is None:
        try:
            jaxlib_version = metadata.version("jaxlib")
        except metadata.PackageNotFoundError:
            return False
    low, high = CHECKED_JAXLIB
    if not low <= _release(jaxlib_version) < high:
        return False
    environ["XLA_FLAGS"] = f"{flags} {CPU_LIBRARY_FUSIONS_OFF}".strip()
    return True
