// mjxbot's "fixed" controller (see fixedFollow.h). Compiled against ARIA (or the test
// stand-in) with seedFsm.cpp. Its gains start at the seed's (P=0.02, I=0, D=2, clamp 0); an
// `mjxbot export` header named by -DMJXBOT_GAINS_HEADER="file" at compile time replaces
// them, and setParameter() at run time.
#include <cstdio>
#include <cstring>

#include <Aria.h>

#include "fixedFollow.h"
#ifdef MJXBOT_GAINS_HEADER
#include MJXBOT_GAINS_HEADER
#endif

FixedFSM::FixedFSM() : SeedFsm("FixedFSM") {
    pGain = 0.02;
    iGain = 0.0;
    dGain = 2.0;
    iMin = 0.0;
    iMax = 0.0;
#ifdef MJXBOT_GAINS_HEADER
    pGain = MJXBOT_P_GAIN;
    iGain = MJXBOT_I_GAIN;
    dGain = MJXBOT_D_GAIN;
    iMin = MJXBOT_I_MIN;
    iMax = MJXBOT_I_MAX;
#endif
    for (int side = 0; side < 2; side++) {
        dState[side] = 0;
        iState[side] = 0;
        primed[side] = false;
    }
}

bool FixedFSM::setParameter(const char *name, double value) {
    struct Entry {
        const char *name;
        double *field;
    } entries[] = {{"p", &pGain}, {"i", &iGain}, {"d", &dGain}, {"i_min", &iMin},
                   {"i_max", &iMax}};
    for (const Entry &entry : entries) {
        if (strcmp(entry.name, name) == 0) {
            *entry.field = value;
            return true;
        }
    }
    return false;
}

void FixedFSM::printParameters(FILE *out) const {
    fprintf(out, "p=%.17g i=%.17g d=%.17g i_min=%.17g i_max=%.17g", pGain, iGain, dGain,
            iMin, iMax);
}

void FixedFSM::printState(FILE *out) const {
    fprintf(out, " %.17g %.17g %.17g %.17g", dState[0], dState[1], iState[0], iState[1]);
    SeedFsm::printState(out);
}

// The report's updatePID on one side's state; a wall's first cycle has no derivative.
double FixedFSM::followTurn(int side, double reading) {
    double error = FOLLOW_WALL_DISTANCE - reading;
    double previous = primed[side] ? dState[side] : reading;
    iState[side] += error;
    if (iState[side] > iMax) {
        iState[side] = iMax;
    } else if (iState[side] < iMin) {
        iState[side] = iMin;
    }
    double output = pGain * error + iGain * iState[side] - dGain * (reading - previous);
    dState[side] = reading;
    primed[side] = true;
    return output;
}

void FixedFSM::forgetWall(int side) {
    primed[side] = false;
}
