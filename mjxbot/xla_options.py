"""The XLA options mjxbot's commands run with, set before JAX starts its backends."""

from __future__ import annotations

from collections.abc import MutableMapping
from importlib import metadata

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


def apply(environ: MutableMapping[str, str], jaxlib_version: str | None = None) -> bool:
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
