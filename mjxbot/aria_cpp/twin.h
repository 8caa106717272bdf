// The controller twin that mjxbot's C++ programs (mobilesim_controller.cpp, and
// standin/parity_harness.cpp for `mjxbot parity`) drive: the ARIA action class
// MJXBOT_TWIN_CLASS declared in the header MJXBOT_TWIN_HEADER (both given on the compiler's
// command line by mjxbot, from what the controller's Python declares), typedef'd to
// Controller, and how a program sets and prints its parameters by their mjxbot names.
//
// A twin's class has the report's FSM members that the programs read after fire():
// currentState, leftSonar, rightSonar, frontSonar, speed and deltaHeading; and
// setParameter(name, value) and printParameters(FILE *). The report's FSM
// (wanderAndAvoid.h, -DMJXBOT_SEED) keeps its gains in globals: they are set here.
#ifndef MJXBOT_TWIN_H
#define MJXBOT_TWIN_H

#include <cstdio>
#include <cstring>

#if !defined(MJXBOT_TWIN_HEADER) || !defined(MJXBOT_TWIN_CLASS)
#error "compile with -DMJXBOT_TWIN_HEADER=\"file.h\" -DMJXBOT_TWIN_CLASS=Class"
#endif
#include MJXBOT_TWIN_HEADER

typedef MJXBOT_TWIN_CLASS Controller;

#ifdef MJXBOT_SEED
#ifdef MJXBOT_GAINS_HEADER
#include MJXBOT_GAINS_HEADER
#endif
// The seed's PID globals, defined in wanderAndAvoid.cpp.
extern double pGain, iGain, dGain, iMin, iMax;
extern double dState, iState;
extern bool obstacleLeft;
#endif

namespace mjxbot {

#ifdef MJXBOT_SEED

struct SeedGain {
    const char *name;
    double *value;
};

inline const SeedGain *seedGains(int *count) {
    static const SeedGain gains[] = {{"p", &pGain}, {"i", &iGain}, {"d", &dGain},
                                     {"i_min", &iMin}, {"i_max", &iMax}};
    *count = 5;
    return gains;
}

inline bool setParameter(Controller *, const char *name, double value) {
    int count;
    const SeedGain *gains = seedGains(&count);
    for (int k = 0; k < count; k++) {
        if (strcmp(gains[k].name, name) == 0) {
            *gains[k].value = value;
            return true;
        }
    }
    return false;
}

inline void printParameters(const Controller *, FILE *out) {
    int count;
    const SeedGain *gains = seedGains(&count);
    for (int k = 0; k < count; k++) {
        fprintf(out, "%s%s=%.17g", k == 0 ? "" : " ", gains[k].name, *gains[k].value);
    }
}

// The tuned gains of an `mjxbot export` header, where one is compiled in.
inline void applyGainsHeader() {
#ifdef MJXBOT_GAINS_HEADER
    mjxbotApplyTunedGains();
#endif
}

// The seed's state beside its outputs: its PID globals, then what SeedFsm::printState
// writes (seedFsm.h).
inline void printState(const Controller *fsm, FILE *out) {
    fprintf(out, " %.17g %.17g %d %.17g %.17g %.17g", dState, iState, obstacleLeft ? 1 : 0,
            fsm->startWanderX, fsm->startWanderY, fsm->wanderDistance);
}
#else
inline bool setParameter(Controller *fsm, const char *name, double value) {
    return fsm->setParameter(name, value);
}

inline void printParameters(const Controller *fsm, FILE *out) { fsm->printParameters(out); }

inline void applyGainsHeader() {}  // a twin reads its gains header in its constructor

// The twin's printState(FILE *), where its class has one (its values, each after a space).
template <class T>
inline auto printStateOf(const T *fsm, FILE *out, int) -> decltype(fsm->printState(out)) {
    return fsm->printState(out);
}
template <class T>
inline void printStateOf(const T *, FILE *, long) {}

inline void printState(const Controller *fsm, FILE *out) { printStateOf(fsm, out, 0); }
#endif

}  // namespace mjxbot

#endif  // MJXBOT_TWIN_H
