// Parameters tuned by mjxbot for the robust wall-follower
// (mjxbot/aria_cpp/robustFollow.cpp). Generated from robust-controller.json; do not edit by hand.
//   tuned with: mjxbot tune --controller robust --optimizer cmaes --population 16 --generations 36 --robots 8 --seconds 60 --seed 16 --coverage-floor 0.99 --coverage-mm-per-percent 50 --eval-robots 32 --eval-time 300 --out results/robust-controller.json
//   created: 2026-12-18T13:18:21+00:00
// Compile robustFollow.cpp with -DMJXBOT_GAINS_HEADER='"this file"': the
// constructor of RobustFSM then starts from these values.
#ifndef MJXBOT_ROBUST_PARAMS_H
#define MJXBOT_ROBUST_PARAMS_H

#define MJXBOT_P 0.30570603427072485  // deg of heading change per cycle per mm of error
#define MJXBOT_I 5.222622715443644e-06  // deg of heading change per cycle per mm of accumulated error
#define MJXBOT_D 2.7481471286464627  // deg of heading change per cycle per mm of change in the filtered reading
#define MJXBOT_I_MAX 33.14565188525448  // mm (symmetric integrator clamp)
#define MJXBOT_SMOOTHING 0.5823128111126636  // weight of the new reading in the derivative's filter (1: none)
#define MJXBOT_CAPTURE_MM 157.7328122166877  // mm: the largest distance error the P term sees
#define MJXBOT_MAX_TURN_DEG 66.2697160164599  // deg: the largest heading change a cycle while following
#define MJXBOT_ANGLE_WEIGHT 0.6095372085519115  // share of the derivative taken from the wall's angle (two sonars)
#define MJXBOT_ENTRY_MM 649.5769583427954  // mm: a wall is followed once the side sonar (+-90 deg) reads under this
#define MJXBOT_CORNER_MM 1013.1132048294182  // mm: a following robot stops to turn once the front (+-20 deg) reads under this
#define MJXBOT_STALL_CYCLES 3.850328932514137  // stalled cycles in a row that start a recovery
#define MJXBOT_BACKOFF_MS 748.862811344781  // ms a recovery lasts
#define MJXBOT_BACKOFF_SPEED_MM_S 200.0  // mm/s backwards
#define MJXBOT_RECOVER_TURN_DEG 30.649719882741184  // deg of heading change a cycle while recovering

#endif  // MJXBOT_ROBUST_PARAMS_H
