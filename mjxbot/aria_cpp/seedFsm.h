// What mjxbot's ARIA controllers that grow from the report's FSM (wanderAndAvoid.cpp)
// share: its states, sector readings and thresholds, its WANDER, OBSTACLE_INFRONT and
// TURN_RANDOMLY branches with their rand() calls, and the shape of its FOLLOW branch. A
// controller derived from it says how it turns toward the wall (followTurn) and may add a
// state of its own (RECOVER), a check before the states (beforeStates), a condition on
// following a wall found beside it (mayFollow), where a following robot stops for a
// wall ahead (followFrontLimit) and what it reads (readSectors). The JAX side is mjxbot/controllers/seed.py's shared
// functions. Units are ARIA's: mm, degrees, ms.
#ifndef MJXBOT_SEED_FSM_H
#define MJXBOT_SEED_FSM_H

#include <cstdio>

class SeedFsm : public ArAction {
public:
    explicit SeedFsm(const char *name);
    virtual ~SeedFsm() {}
    virtual ArActionDesired *fire(ArActionDesired currentDesired);
    // Sets a parameter by its mjxbot name; false for an unknown name.
    virtual bool setParameter(const char *name, double value) = 0;
    // Writes "name=value" for every parameter, separated by spaces.
    virtual void printParameters(FILE *out) const = 0;
    // Writes the state that persists between cycles, each value after a space: a derived
    // controller's own, then obstacleLeft, startWanderX, startWanderY, wanderDistance
    // (`mjxbot parity` compares them with the JAX state's `cpp_state`).
    virtual void printState(FILE *out) const;

    ArActionDesired desiredState;

    enum state {
        WANDER,
        FOLLOW_WALL_LEFT,
        FOLLOW_WALL_RIGHT,
        OBSTACLE_INFRONT,
        TURN_RANDOMLY,
        RECOVER
    };

    int speed;  // mm/s
    double deltaHeading;  // deg
    double leftSonar, rightSonar, frontSonar;
    state currentState;
    double startWanderX, startWanderY;
    double wanderDistance;
    ArTime startedRandom;
    bool obstacleLeft;

    static const int FULL_SPEED = 500;
    static const int OBSTACLE_DISTANCE = 100;
    static const int FIND_WALL_DISTANCE = 1000;
    static const int FOLLOW_WALL_DISTANCE = 500;

protected:
    // The report's randomBetween: rand() % (max - min + 1) + min.
    static int randomBetween(int min, int max);
    void restartWander();

    // The heading change toward the wall on `side` (0 left, 1 right) for a reading under
    // twice the setpoint, positive turning away from the wall on the right side's sign
    // (the left side's is negated).
    virtual double followTurn(int side, double reading) = 0;
    // Its memory of the wall on `side`, forgotten when that wall's FOLLOW episode ends.
    virtual void forgetWall(int side) = 0;
    // The cycle's left, right and front readings (the report: the closest sonar of its
    // three sectors).
    virtual void readSectors();
    // Before the cycle's state runs (after the sectors are read).
    virtual void beforeStates() {}
    // Whether WANDER may start following the wall found on `side` (the report: always).
    virtual bool mayFollow(int side) const;
    // The front reading under which a following robot stops to turn (the report's
    // OBSTACLE_DISTANCE + 1000).
    virtual double followFrontLimit() const;
    // A state the report does not have (RECOVER).
    virtual void otherState() {}

private:
    void wander(double distance);
    void obstacleInFront();
    void turnRandomly();
    void follow(int side);
};

#endif  // MJXBOT_SEED_FSM_H
