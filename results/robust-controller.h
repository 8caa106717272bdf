// Parameters tuned by mjxbot for the robust wall-follower
// (mjxbot/aria_cpp/robustFollow.cpp). Generated from robust-controller.json; do not edit by hand.
//   tuned with: mjxbot tune --controller robust --optimizer cmaes --population 16 --generations 36 --robots 8 --seconds 60 --seed 16 --coverage-floor 0.97 --eval-robots 32 --eval-time 300 --out results/robust-controller.json
//   created: 2026-12-17T11:27:01+00:00
// Compile robustFollow.cpp with -DMJXBOT_GAINS_HEADER='"this file"': the
// constructor of RobustFSM then starts from these values.
#ifndef MJXBOT_ROBUST_PARAMS_H
#define MJXBOT_ROBUST_PARAMS_H

#define MJXBOT_P 0.24727007415719707  // deg of heading change per cycle per mm of error
#define MJXBOT_I 1.8133129034969237e-05  // deg of heading change per cycle per mm of accumulated error
#define MJXBOT_D 2.9325292712871063  // deg of heading change per cycle per mm of change in the filtered reading
#define MJXBOT_I_MAX 2.438264325422305  // mm (symmetric integrator clamp)
#define MJXBOT_SMOOTHING 0.5143629986933973  // weight of the new reading in the derivative's filter (1: none)
#define MJXBOT_CAPTURE_MM 158.8719930864692  // mm: the largest distance error the P term sees
#define MJXBOT_MAX_TURN_DEG 52.764044199389176  // deg: the largest heading change a cycle while following
#define MJXBOT_ANGLE_WEIGHT 0.5918463790811529  // share of the derivative taken from the wall's angle (two sonars)
#define MJXBOT_ENTRY_MM 594.8137326097387  // mm: a wall is followed once the side sonar (+-90 deg) reads under this
#define MJXBOT_STALL_CYCLES 5.783872377888603  // stalled cycles in a row that start a recovery
#define MJXBOT_BACKOFF_MS 1376.9959860071613  // ms a recovery lasts
#define MJXBOT_BACKOFF_SPEED_MM_S 200.0  // mm/s backwards
#define MJXBOT_RECOVER_TURN_DEG 33.275462072962426  // deg of heading change a cycle while recovering

#endif  // MJXBOT_ROBUST_PARAMS_H
