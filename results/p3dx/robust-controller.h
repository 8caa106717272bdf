// Parameters tuned by mjxbot for the robust wall-follower
// (mjxbot/aria_cpp/robustFollow.cpp). Generated from robust-controller.json; do not edit by hand.
//   robot: p3dx (MobileSim's -r p3dx)
//   tuned with: mjxbot tune --robot p3dx --controller robust --start-gains results/robust-controller.json --optimizer cmaes --population 64 --generations 30 --robots 24 --seconds 60 --seed 16 --coverage-floor 0.99 --coverage-mm-per-percent 50 --eval-robots 512 --eval-time 100 --scale gpu --out /root/out/robust-controller.json --plot /root/out/robust-controller.png
//   created: 2026-12-22T14:35:58+00:00
// Compile robustFollow.cpp with -DMJXBOT_GAINS_HEADER='"this file"': the
// constructor of RobustFSM then starts from these values.
#ifndef MJXBOT_ROBUST_PARAMS_H
#define MJXBOT_ROBUST_PARAMS_H

#define MJXBOT_P 0.3300052231344118  // deg of heading change per cycle per mm of error
#define MJXBOT_I 0.00026368560082573004  // deg of heading change per cycle per mm of accumulated error
#define MJXBOT_D 3.1123439605767778  // deg of heading change per cycle per mm of change in the filtered reading
#define MJXBOT_I_MAX 12.947392960674883  // mm (symmetric integrator clamp)
#define MJXBOT_SMOOTHING 0.3645873856334281  // weight of the new reading in the derivative's filter (1: none)
#define MJXBOT_CAPTURE_MM 291.34907923603635  // mm: the largest distance error the P term sees
#define MJXBOT_MAX_TURN_DEG 65.16963875895775  // deg: the largest heading change a cycle while following
#define MJXBOT_ANGLE_WEIGHT 0.88579019760818  // share of the derivative taken from the wall's angle (two sonars)
#define MJXBOT_ENTRY_MM 656.7318258689517  // mm: a wall is followed once the side sonar (+-90 deg) reads under this
#define MJXBOT_CORNER_MM 980.1883479799778  // mm: a following robot stops to turn once the front (+-20 deg) reads under this
#define MJXBOT_STALL_CYCLES 7.4751565429201525  // stalled cycles in a row that start a recovery
#define MJXBOT_BACKOFF_MS 1304.9484250705866  // ms a recovery lasts
#define MJXBOT_BACKOFF_SPEED_MM_S 200.0  // mm/s backwards
#define MJXBOT_RECOVER_TURN_DEG 20.968080595365663  // deg of heading change a cycle while recovering

#endif  // MJXBOT_ROBUST_PARAMS_H
