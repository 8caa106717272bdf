// mjxbot's "fixed" controller for ARIA: the seed's FSM (wanderAndAvoid.cpp) with its PID
// repaired: a dState/iState pair per side, no derivative kick on a wall's first cycle, the
// integrator clamped to [iMin, iMax]. It is the C++ twin of the "fixed" variant in
// mjxbot/controllers/seed.py, cycle for cycle (tests/test_fixed_faithful.py). Units are
// ARIA's: mm, degrees, ms.
#ifndef MJXBOT_FIXED_FOLLOW_H
#define MJXBOT_FIXED_FOLLOW_H

class FixedFSM : public ArAction {
public:
    FixedFSM();
    virtual ~FixedFSM() {}
    virtual ArActionDesired *fire(ArActionDesired currentDesired);
    // Sets a parameter by its mjxbot name (p, i, d, i_min, i_max); false if unknown.
    bool setParameter(const char *name, double value);
    // Writes "name=value" for every parameter, separated by spaces.
    void printParameters(FILE *out) const;

    ArActionDesired desiredState;

    enum state {
        WANDER,
        FOLLOW_WALL_LEFT,
        FOLLOW_WALL_RIGHT,
        OBSTACLE_INFRONT,
        TURN_RANDOMLY
    };

    double pGain, iGain, dGain, iMin, iMax;
    int speed;  // mm/s
    double deltaHeading;  // deg
    double leftSonar, rightSonar, frontSonar;
    state currentState;
    double startWanderX, startWanderY;
    double wanderDistance;
    ArTime startedRandom;
    bool obstacleLeft;
    // Per side (0 left, 1 right): the last reading, the integrator, and whether the
    // reading is this wall's.
    double dState[2];
    double iState[2];
    bool primed[2];

    static const int FULL_SPEED = 500;
    static const int OBSTACLE_DISTANCE = 100;
    static const int FIND_WALL_DISTANCE = 1000;
    static const int FOLLOW_WALL_DISTANCE = 500;

private:
    double updatePID(int side, double error, double position);
    void restartWander();
};

#endif  // MJXBOT_FIXED_FOLLOW_H
