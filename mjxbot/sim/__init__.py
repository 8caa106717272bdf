"""The simulation: one robot's control cycle (`core`), the batch rollout (`batch`), who
computes the contacts (`engines`), batch evaluation over devices (`evaluate`,
`sharding`) and the single-robot replay in plain MuJoCo (`replay`).

The package exports the cycle's and the batch's types and functions.
"""

from mjxbot.sim.batch import (
    Batch,
    BatchState,
    Physics,
    advance,
    advance_batch,
    contact_mjx,
    cycle_batch,
    gather_gains,
    plan,
    put_physics,
    results,
    robot_key,
    start,
    step_mjx,
)
from mjxbot.sim.core import (
    Actuation,
    Carry,
    CycleInfo,
    MobileSimTiming,
    Move,
    SimConfig,
    cycle,
    finish,
    init,
    observe,
)

__all__ = ["Actuation", "Batch", "BatchState", "Carry", "CycleInfo", "MobileSimTiming",
           "Move", "Physics", "SimConfig", "advance", "advance_batch", "contact_mjx",
           "cycle", "cycle_batch", "finish", "gather_gains", "init", "observe", "plan",
           "put_physics", "results", "robot_key", "start", "step_mjx"]
