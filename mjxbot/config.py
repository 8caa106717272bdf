"""Settings that need no JAX or MuJoCo to read (the command line imports this early)."""

from __future__ import annotations

import dataclasses

from mjxbot import units
from mjxbot.errors import InputError
from mjxbot.peoplebot import CONTROL_PERIOD_MS

CONTROL_PERIOD_S = units.ms_to_s(CONTROL_PERIOD_MS)  # ARIA's cycle, MobileSim's update


@dataclasses.dataclass(frozen=True)
class PhysicsConfig:
    """MuJoCo settings of the contact check."""

    contact_slots: int = 8  # solids near the robot that MuJoCo tests it against

    def validate(self) -> None:
        """Refuses settings the model cannot run, with one line saying why."""
        if not 1 <= self.contact_slots <= 64:
            raise InputError(f"contact slots {self.contact_slots} is outside 1..64")
