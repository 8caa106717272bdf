"""A toolchain of stand-ins (``tests/fakesim/``) for MobileSim, its controller, g++ and
Xvfb, so that the fault handling of `mjxbot mobilesim` and `mjxbot tune --verify` is
tested where none of them is installed: each fake "run", whatever its map and start,
replays the cycles of one real MobileSim log (map1's first start) at a tick per cycle,
and misbehaves on cue (``fakesim/mobilesim.py`` lists how)."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

FAKES = Path(__file__).parent / "fakesim"
LOG = Path(__file__).parent / "data" / "mobilesim" / "map1-seed-30s.log"


def _script(path: Path, target: Path) -> None:
    path.write_text(f"#!/bin/sh\nexec '{sys.executable}' '{target}' \"$@\"\n")
    path.chmod(0o755)


def install(folder: Path, faults: dict[str, list[str]] | None = None,
            tick_s: float = 0.01) -> dict[str, str]:
    """The fakes under ``folder``; returns the environment variables that make mjxbot
    find them (ARIA, MOBILESIM, the fakes first on PATH; with ``MJXBOT_HIDE_TOOLS`` to
    be left out) and tell the fakes what to do."""
    aria, sim, bin_dir = folder / "aria", folder / "ms", folder / "bin"
    for path in (aria / "include" / "Aria.h", aria / "lib" / "libAria.so",
                 sim / "PioneerRobotModels.world.inc"):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
    bin_dir.mkdir(exist_ok=True)
    _script(sim / "MobileSim", FAKES / "mobilesim.py")
    _script(bin_dir / "g++", FAKES / "gxx.py")
    _script(bin_dir / "Xvfb", FAKES / "xvfb.py")
    return {"ARIA": str(aria), "MOBILESIM": str(sim), "FAKESIM_LOG": str(LOG),
            "FAKESIM_FAULTS": json.dumps(faults or {}), "FAKESIM_TICK_S": str(tick_s),
            "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', os.defpath)}"}
