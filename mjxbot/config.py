"""Settings that need no JAX or MuJoCo to read (the command line imports this early)."""

from __future__ import annotations

import dataclasses

from mjxbot import units
from mjxbot.errors import InputError, SettingError

# ARIA's cycle and MobileSim's update: a pose moves by velocity x 0.1 s.
CONTROL_PERIOD_MS = 100
CONTROL_PERIOD_S = units.ms_to_s(CONTROL_PERIOD_MS)
# The built-in controllers (`mjxbot.controllers`), named here so the command line can list
# them without importing JAX.
CONTROLLER_NAMES = ("seed", "fixed", "robust", "laser")
# A robot's time in one run of the report's experiments, every command's default episode.
REPORT_SECONDS = 600.0
# The longest episode: a run's clock counts int32 milliseconds.
MAX_SECONDS = 1e6
# The maps a command runs on when none are given: the three built-in maps of the report.
DEFAULT_MAPS = ("map1", "map2", "map3")


@dataclasses.dataclass(frozen=True)
class PhysicsConfig:
    """MuJoCo settings of the contact check."""

    # The solids nearest the robot (least exact separation) that MuJoCo tests it
    # against. One suffices: the crossed boxes lie inside the octagon, so a solid they
    # touch overlaps the octagon, and the octagon's exact clearance (the least
    # separation over the nearest solids) then refuses the move already; more slots
    # change no outcome (`tests/test_sim.py`), only the cost.
    contact_slots: int = 1

    def validate(self) -> None:
        """Refuses settings the model cannot run, with one line saying why."""
        if not 1 <= self.contact_slots <= 64:
            raise InputError(f"contact slots {self.contact_slots} is outside 1..64")


def cycles(seconds: float, field: str = "seconds") -> int:
    """The number of control cycles in ``seconds``; a `SettingError` on ``field`` unless
    it is a positive multiple of the control period, at most `MAX_SECONDS`."""
    if not 0 < seconds <= MAX_SECONDS:
        raise SettingError(field, f"{seconds:g} s: must be above 0 and at most "
                                  f"{MAX_SECONDS:g} s (ARIA's clock, int32 ms, wraps at 24 days)")
    n = round(seconds / CONTROL_PERIOD_S)
    if not n >= 1 or abs(n * CONTROL_PERIOD_S - seconds) > 1e-6:
        raise SettingError(field, f"{seconds:g} s is not a positive multiple of the "
                                  f"{CONTROL_PERIOD_S:g} s control period")
    return n
