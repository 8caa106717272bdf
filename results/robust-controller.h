// Parameters tuned by mjxbot for the robust wall-follower
// (mjxbot/aria_cpp/robustFollow.cpp). Generated from robust-controller.json; do not edit by hand.
//   tuned with: mjxbot tune --controller robust --optimizer cmaes --population 16 --generations 30 --robots 8 --seconds 60 --seed 16 --eval-robots 32 --eval-time 300 --out /tmp/cpu-tune/robust-controller.json
//   created: 2026-12-17T07:20:59+00:00
// Compile robustFollow.cpp with -DMJXBOT_GAINS_HEADER='"this file"': the
// constructor of RobustFSM then starts from these values.
#ifndef MJXBOT_ROBUST_PARAMS_H
#define MJXBOT_ROBUST_PARAMS_H

#define MJXBOT_P 0.2028461389070271  // deg of heading change per cycle per mm of error
#define MJXBOT_I 8.14912702998668e-06  // deg of heading change per cycle per mm of accumulated error
#define MJXBOT_D 2.160875220093956  // deg of heading change per cycle per mm of change in the filtered reading
#define MJXBOT_I_MAX 3.45331865717049  // mm (symmetric integrator clamp)
#define MJXBOT_SMOOTHING 0.721985952698993  // weight of the new reading in the derivative's filter (1: none)
#define MJXBOT_CAPTURE_MM 324.8671601279957  // mm: the largest distance error the P term sees
#define MJXBOT_MAX_TURN_DEG 67.96617255036357  // deg: the largest heading change a cycle while following
#define MJXBOT_STALL_CYCLES 7.414895756690176  // stalled cycles in a row that start a recovery
#define MJXBOT_BACKOFF_MS 649.3381058752733  // ms a recovery lasts
#define MJXBOT_BACKOFF_SPEED_MM_S 200.0  // mm/s backwards
#define MJXBOT_RECOVER_TURN_DEG 28.546967652524245  // deg of heading change a cycle while recovering

#endif  // MJXBOT_ROBUST_PARAMS_H
