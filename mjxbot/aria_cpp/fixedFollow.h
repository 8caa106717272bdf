// mjxbot's "fixed" controller for ARIA: the report's FSM (seedFsm.h) with its PID
// repaired: a dState/iState pair per side, no derivative kick on a wall's first cycle, the
// integrator clamped to [iMin, iMax]. It is the C++ twin of the "fixed" variant in
// mjxbot/controllers/seed.py, cycle for cycle (tests/test_fixed_faithful.py). Units are
// ARIA's: mm, degrees, ms.
#ifndef MJXBOT_FIXED_FOLLOW_H
#define MJXBOT_FIXED_FOLLOW_H

#include "seedFsm.h"

class FixedFSM : public SeedFsm {
public:
    FixedFSM();
    virtual bool setParameter(const char *name, double value);
    virtual void printParameters(FILE *out) const;
    virtual void printState(FILE *out) const;

    double pGain, iGain, dGain, iMin, iMax;
    // Per side (0 left, 1 right): the last reading, the integrator, and whether the
    // reading is this wall's.
    double dState[2];
    double iState[2];
    bool primed[2];

protected:
    virtual double followTurn(int side, double reading);
    virtual void forgetWall(int side);
};

#endif  // MJXBOT_FIXED_FOLLOW_H
