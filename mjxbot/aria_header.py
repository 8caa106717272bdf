"""The ARIA header format: a gains file as C++ constants for the report's controller."""

from __future__ import annotations

from pathlib import Path

from mjxbot import files, gains

HEADER_TEMPLATE = """\
// PID gains tuned by mjxbot for the seed wall-follower (FSM + updatePID).
// Generated from {source}; do not edit by hand.
//   controller variant: {variant}
//   units: degrees of heading change per 100 ms cycle per mm (as in the seed)
//   tuned with: {command}
//   created: {created}
{variant_note}//
// Use in the seed's source (wanderAndAvoid.cpp): include this header, and in FSM::FSM()
// replace "pGain = 0.02; iGain = 0; dGain = 2;" with "mjxbotApplyTunedGains();", or set
// pGain, iGain, dGain, iMin and iMax from the constants below.
#ifndef MJXBOT_TUNED_GAINS_H
#define MJXBOT_TUNED_GAINS_H

const double MJXBOT_P_GAIN = {p!r};
const double MJXBOT_I_GAIN = {i!r};
const double MJXBOT_D_GAIN = {d!r};
const double MJXBOT_I_MIN = {i_min!r};  // integrator clamp (the seed leaves it at 0)
const double MJXBOT_I_MAX = {i_max!r};

// Sets the seed's PID globals (declared in wanderAndAvoid.cpp) to the tuned values.
#define mjxbotApplyTunedGains() \\
    (pGain = MJXBOT_P_GAIN, iGain = MJXBOT_I_GAIN, dGain = MJXBOT_D_GAIN, \\
     iMin = MJXBOT_I_MIN, iMax = MJXBOT_I_MAX)

#endif  // MJXBOT_TUNED_GAINS_H
"""

FIXED_NOTE = """\
//   NOTE: these gains are for the "fixed" PID: separate left/right dState/iState, no
//   derivative kick on the first cycle of a wall, a working clamped integrator. The
//   seed's updatePID() needs those three changes for them to behave as tuned.
"""


def aria_header(chosen: gains.GainsFile, source: str) -> str:
    record = chosen.record
    g = chosen.gains
    return HEADER_TEMPLATE.format(
        source=source, variant=chosen.variant,
        command=record.get("command", "unknown"), created=record.get("created", "unknown"),
        variant_note=FIXED_NOTE if chosen.variant == "fixed" else "",
        p=float(g.p), i=float(g.i), d=float(g.d), i_min=float(g.i_min) + 0.0,
        i_max=float(g.i_max))


def write_aria_header(path: Path, chosen: gains.GainsFile, source: str) -> None:
    files.write_atomic(path, aria_header(chosen, source).encode("utf-8"))
