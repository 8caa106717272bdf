"""Settings that need no JAX or MuJoCo to read (the command line imports this early)."""

from __future__ import annotations

import dataclasses

from mjxbot import units
from mjxbot.errors import InputError
from mjxbot.peoplebot import CONTROL_PERIOD_MS

CONTROL_PERIOD_S = units.ms_to_s(CONTROL_PERIOD_MS)  # ARIA's cycle, MobileSim's update
SOLVERS = ("Newton", "CG")
# Euler is offered for the benchmark's comparison: it integrates the drive's velocity servo
# explicitly, which rings when the servo's time constant is below the timestep.
INTEGRATORS = ("implicitfast", "Euler")


@dataclasses.dataclass(frozen=True)
class PhysicsConfig:
    """MuJoCo settings; the defaults are what the agreement and tunnelling tests check."""

    timestep: float = 0.02
    iterations: int = 3
    ls_iterations: int = 4
    contact_walls: int = 2
    solver: str = "Newton"
    integrator: str = "implicitfast"

    @property
    def substeps(self) -> int:
        return round(CONTROL_PERIOD_S / self.timestep)

    def validate(self) -> None:
        """Refuses settings the model cannot run stably, with one line saying why."""
        if not 0.0 < self.timestep <= 0.05:
            raise InputError(f"physics timestep {self.timestep} s is outside (0, 0.05]: "
                             "contact is not stiff enough to stop the robot above 0.05 s")
        if abs(self.substeps * self.timestep - CONTROL_PERIOD_S) > 1e-9:
            raise InputError(f"physics timestep {self.timestep} s does not divide the "
                             f"{CONTROL_PERIOD_S} s control period")
        if self.iterations < 2:
            raise InputError(f"solver iterations {self.iterations}: at least 2 are needed "
                             "for the robot to stay stable while pushing into a corner")
        if self.ls_iterations < 1:
            raise InputError("solver ls_iterations must be at least 1")
        if self.solver not in SOLVERS:
            raise InputError(f"solver '{self.solver}' is not one of {', '.join(SOLVERS)}")
        if self.integrator not in INTEGRATORS:
            raise InputError(f"integrator '{self.integrator}' is not one of "
                             f"{', '.join(INTEGRATORS)}")
        if not 1 <= self.contact_walls <= 32:
            raise InputError(f"contact_walls {self.contact_walls} is outside 1..32")
