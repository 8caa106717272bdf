// Parameters tuned by mjxbot for the robust wall-follower
// (mjxbot/aria_cpp/robustFollow.cpp). Generated from robust-controller.json; do not edit by hand.
//   tuned with: mjxbot tune --controller robust --optimizer cmaes --population 16 --generations 36 --robots 8 --seconds 60 --seed 16 --coverage-floor 0.99 --coverage-mm-per-percent 50 --eval-robots 32 --eval-time 300 --out results/robust-controller.json
//   created: 2026-12-17T14:00:58+00:00
// Compile robustFollow.cpp with -DMJXBOT_GAINS_HEADER='"this file"': the
// constructor of RobustFSM then starts from these values.
#ifndef MJXBOT_ROBUST_PARAMS_H
#define MJXBOT_ROBUST_PARAMS_H

#define MJXBOT_P 0.36724135929489266  // deg of heading change per cycle per mm of error
#define MJXBOT_I 2.847466852645824e-05  // deg of heading change per cycle per mm of accumulated error
#define MJXBOT_D 3.3059287228742087  // deg of heading change per cycle per mm of change in the filtered reading
#define MJXBOT_I_MAX 2.6092875303604663  // mm (symmetric integrator clamp)
#define MJXBOT_SMOOTHING 0.6369490177531185  // weight of the new reading in the derivative's filter (1: none)
#define MJXBOT_CAPTURE_MM 463.84538963151095  // mm: the largest distance error the P term sees
#define MJXBOT_MAX_TURN_DEG 70.60749737701822  // deg: the largest heading change a cycle while following
#define MJXBOT_ANGLE_WEIGHT 0.6777157964310067  // share of the derivative taken from the wall's angle (two sonars)
#define MJXBOT_ENTRY_MM 718.2839736495121  // mm: a wall is followed once the side sonar (+-90 deg) reads under this
#define MJXBOT_STALL_CYCLES 6.051343557399469  // stalled cycles in a row that start a recovery
#define MJXBOT_BACKOFF_MS 699.5804083413844  // ms a recovery lasts
#define MJXBOT_BACKOFF_SPEED_MM_S 200.0  // mm/s backwards
#define MJXBOT_RECOVER_TURN_DEG 45.47510036627328  // deg of heading change a cycle while recovering

#endif  // MJXBOT_ROBUST_PARAMS_H
