// The C++ twin of p_follower.py as an ARIA action: follow the nearer wall with a P term,
// stop and turn on the spot when something is ahead. Units are ARIA's: mm, degrees, ms.
#ifndef P_FOLLOWER_H
#define P_FOLLOWER_H

#include <cstdio>

class PFollower : public ArAction {
public:
    PFollower();
    virtual ArActionDesired *fire(ArActionDesired currentDesired);
    // Sets a parameter by its name in p_follower.py; false for an unknown name.
    bool setParameter(const char *name, double value);
    // Writes "name=value" for every parameter, separated by spaces.
    void printParameters(FILE *out) const;

    // The shared FSM states (mjxbot.controllers.STATE_NAMES) this controller uses.
    enum state { WANDER, FOLLOW_WALL_LEFT, FOLLOW_WALL_RIGHT, OBSTACLE_INFRONT };

    double pGain;  // p: deg of heading change per cycle per mm of error
    double speedMmS;  // speed_mm_s: mm/s while following or wandering

    state currentState;
    double leftSonar, rightSonar, frontSonar;
    int speed;  // mm/s
    double deltaHeading;  // deg

private:
    ArActionDesired myDesired;
};

#endif  // P_FOLLOWER_H
