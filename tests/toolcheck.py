"""Tests that need a program this machine may lack: skip saying why, or fail where required.

``MJXBOT_REQUIRE_MOBILESIM=1`` (set by ``.ci/run`` once it has built ARIA and MobileSim, which
needs g++) turns the skip into a failure. ``MJXBOT_HIDE_TOOLS=1`` hides the programs, as on a
machine without them (`mjxbot.mobilesim.tools.which`).
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from mjxbot.mobilesim import tools


def program_or_skip(name: str, why: str) -> Path:
    """The program ``name`` on PATH, else a skip (a failure where required) saying ``why``."""
    found = tools.which(name)
    if found is None:
        reason = f"{name} is not on PATH: {why} (install {name})"
        if os.environ.get("MJXBOT_REQUIRE_MOBILESIM") == "1":
            pytest.fail(f"MJXBOT_REQUIRE_MOBILESIM=1 but {reason}")
        pytest.skip(reason)
    return found
