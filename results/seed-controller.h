// PID gains tuned by mjxbot for the seed wall-follower (FSM + updatePID).
// Generated from seed-controller.json; do not edit by hand.
//   controller: seed
//   units: degrees of heading change per 100 ms cycle per mm (as in the seed)
//   tuned with: mjxbot tune --verify --out results/seed-controller.json
//   created: 2026-12-18T16:55:06+00:00
//
// Use in the seed's source (wanderAndAvoid.cpp): include this header, and in FSM::FSM()
// replace "pGain = 0.02; iGain = 0; dGain = 2;" with "mjxbotApplyTunedGains();", or set
// pGain, iGain, dGain, iMin and iMax from the constants below.
#ifndef MJXBOT_TUNED_GAINS_H
#define MJXBOT_TUNED_GAINS_H

const double MJXBOT_P_GAIN = 0.16805266726756676;
const double MJXBOT_I_GAIN = 6.368088788885737e-06;
const double MJXBOT_D_GAIN = 1.8684600468655237;
const double MJXBOT_I_MIN = -1.0;  // integrator clamp (the seed leaves it at 0)
const double MJXBOT_I_MAX = 1.0;

// Sets the seed's PID globals (declared in wanderAndAvoid.cpp) to the tuned values.
#define mjxbotApplyTunedGains() \
    (pGain = MJXBOT_P_GAIN, iGain = MJXBOT_I_GAIN, dGain = MJXBOT_D_GAIN, \
     iMin = MJXBOT_I_MIN, iMax = MJXBOT_I_MAX)

#endif  // MJXBOT_TUNED_GAINS_H
