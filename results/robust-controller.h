// Parameters tuned by mjxbot for the robust wall-follower
// (mjxbot/aria_cpp/robustFollow.cpp). Generated from robust-controller.json; do not edit by hand.
//   tuned with: mjxbot tune --controller robust --optimizer cmaes --population 16 --generations 36 --robots 8 --seconds 60 --seed 16 --eval-robots 32 --eval-time 300 --out results/robust-controller.json
//   created: 2026-12-17T07:53:51+00:00
// Compile robustFollow.cpp with -DMJXBOT_GAINS_HEADER='"this file"': the
// constructor of RobustFSM then starts from these values.
#ifndef MJXBOT_ROBUST_PARAMS_H
#define MJXBOT_ROBUST_PARAMS_H

#define MJXBOT_P 0.44971471478261177  // deg of heading change per cycle per mm of error
#define MJXBOT_I 2.279406182584601e-06  // deg of heading change per cycle per mm of accumulated error
#define MJXBOT_D 3.40102516165135  // deg of heading change per cycle per mm of change in the filtered reading
#define MJXBOT_I_MAX 5.42514792145953  // mm (symmetric integrator clamp)
#define MJXBOT_SMOOTHING 0.34931921771261387  // weight of the new reading in the derivative's filter (1: none)
#define MJXBOT_CAPTURE_MM 370.3933549808976  // mm: the largest distance error the P term sees
#define MJXBOT_MAX_TURN_DEG 67.75254633044167  // deg: the largest heading change a cycle while following
#define MJXBOT_ANGLE_WEIGHT 0.9134147032881775  // share of the derivative taken from the wall's angle (two sonars)
#define MJXBOT_STALL_CYCLES 5.273905943426472  // stalled cycles in a row that start a recovery
#define MJXBOT_BACKOFF_MS 1268.666135594384  // ms a recovery lasts
#define MJXBOT_BACKOFF_SPEED_MM_S 200.0  // mm/s backwards
#define MJXBOT_RECOVER_TURN_DEG 20.17910732750504  // deg of heading change a cycle while recovering

#endif  // MJXBOT_ROBUST_PARAMS_H
