// mjxbot's "robust" wall-follower for ARIA: the report's FSM (seedFsm.h) with stall
// recovery, a filtered derivative and a clamped capture. It is the C++ twin of
// mjxbot/controllers/robust.py, cycle for cycle (tests/test_robust_faithful.py).
// Units are ARIA's: mm, degrees, ms.
#ifndef MJXBOT_ROBUST_FOLLOW_H
#define MJXBOT_ROBUST_FOLLOW_H

#include "seedFsm.h"

class RobustFSM : public SeedFsm {
public:
    RobustFSM();
    explicit RobustFSM(const char *name);
    virtual bool setParameter(const char *name, double value);
    virtual void printParameters(FILE *out) const;
    virtual void printState(FILE *out) const;

    // Parameters (mjxbot's names in the comments).
    double pGain;  // p
    double iGain;  // i
    double dGain;  // d
    double iMax;  // i_max: the integrator is clamped to [-iMax, iMax]
    double smoothing;  // smoothing: weight of the new reading in the derivative's filter
    double captureMm;  // capture_mm: the P term sees the error clamped to +-captureMm
    double maxTurnDeg;  // max_turn_deg: the heading change while following is clamped
    double angleWeight;  // angle_weight: share of the derivative from the wall's angle
    double entryMm;  // entry_mm: a wall is followed once the side sonar reads under this
    double cornerMm;  // corner_mm: a following robot stops to turn once the front reads
                      // under this
    double stallCycles;  // stall_cycles: stalled cycles in a row that start a recovery
    double backoffMs;  // backoff_ms: how long a recovery lasts
    double backoffSpeedMmS;  // backoff_speed_mm_s: reverse speed while recovering
    double recoverTurnDeg;  // recover_turn_deg: heading change a cycle while recovering

    ArTime startedRecover;
    bool recoverLeft;  // the recovery turns left (counter-clockwise)
    bool recoverSpin;  // backing off stalled too: the recovery turns on the spot
    bool stalled;  // this cycle: ARIA reports a stall
    int stallCount;  // stalled cycles in a row
    // Per side (0 left, 1 right): filtered reading, integrator, filter holds this wall.
    double filtered[2];
    double iState[2];
    bool primed[2];

protected:
    virtual double followTurn(int side, double reading);
    virtual void forgetWall(int side);
    virtual void beforeStates();
    virtual bool mayFollow(int side) const;
    virtual double followFrontLimit() const;
    virtual void otherState();
    // The sine of the wall's angle to the heading on `side`; false where unknown.
    virtual bool wallSlope(int side, double *slope) const;
    void findSonars();

    // Per side: the sonars facing it and ahead to it (-1: none), once connected.
    bool sonarsFound;
    int sideSonar[2];
    int obliqueSonar[2];

private:
    void setDefaults();
};

#endif  // MJXBOT_ROBUST_FOLLOW_H
