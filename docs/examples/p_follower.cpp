// p_follower.py's twin (see p_follower.h), cycle for cycle: `mjxbot parity --controller
// docs/examples/p_follower.py` compares the two. Compiled against ARIA (or mjxbot's
// stand-in).
#include <cstdio>
#include <cstring>

#include <Aria.h>

#include "p_follower.h"

namespace {
// The seed's thresholds (mjxbot.controllers.FsmParams), as p_follower.py reads them.
const double OBSTACLE_DISTANCE = 100;
const double OBSTACLE_LOOKAHEAD = 1000;
const double FIND_WALL_DISTANCE = 1000;
const double FOLLOW_WALL_DISTANCE = 500;
const double AVOID_TURN_DEG = 30;
}  // namespace

PFollower::PFollower() : ArAction("PFollower") {
    pGain = 0.1;
    speedMmS = 300;
    currentState = WANDER;
    leftSonar = rightSonar = frontSonar = 0;
    speed = 0;
    deltaHeading = 0;
}

bool PFollower::setParameter(const char *name, double value) {
    if (strcmp(name, "p") == 0) {
        pGain = value;
    } else if (strcmp(name, "speed_mm_s") == 0) {
        speedMmS = value;
    } else {
        return false;
    }
    return true;
}

void PFollower::printParameters(FILE *out) const {
    fprintf(out, "p=%.17g speed_mm_s=%.17g", pGain, speedMmS);
}

ArActionDesired *PFollower::fire(ArActionDesired) {
    leftSonar = myRobot->getClosestSonarRange(-20, 100);
    rightSonar = myRobot->getClosestSonarRange(-100, 20);
    frontSonar = myRobot->getClosestSonarRange(-20, 20);
    bool leftNearer = leftSonar <= rightSonar;
    double side = leftNearer ? leftSonar : rightSonar;
    bool blocked = frontSonar < OBSTACLE_DISTANCE + OBSTACLE_LOOKAHEAD;
    bool near = side < FIND_WALL_DISTANCE;
    // Left wall: too close (positive error) turns right; right wall: turns left.
    double turn = pGain * (FOLLOW_WALL_DISTANCE - side);
    if (leftNearer) {
        turn = -turn;
    }
    if (blocked) {
        currentState = OBSTACLE_INFRONT;
        deltaHeading = AVOID_TURN_DEG;
        speed = 0;
    } else {
        currentState = near ? (leftNearer ? FOLLOW_WALL_LEFT : FOLLOW_WALL_RIGHT) : WANDER;
        deltaHeading = near ? turn : 0;
        speed = static_cast<int>(speedMmS);
    }
    myDesired.reset();
    myDesired.setVel(speed);
    myDesired.setDeltaHeading(deltaHeading);
    return &myDesired;
}
