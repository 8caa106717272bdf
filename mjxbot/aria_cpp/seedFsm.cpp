// The report's FSM as mjxbot's controllers share it (see seedFsm.h). Compiled against ARIA
// (or the test stand-in) with fixedFollow.cpp or robustFollow.cpp (and laserFollow.cpp).
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <Aria.h>

#include "seedFsm.h"

SeedFsm::SeedFsm(const char *name) : ArAction(name) {
    currentState = WANDER;
    startWanderX = 0;
    startWanderY = 0;
    wanderDistance = randomBetween(500, 1500);
    speed = FULL_SPEED;
    deltaHeading = 0;
    leftSonar = rightSonar = frontSonar = 0;
    obstacleLeft = false;
}

int SeedFsm::randomBetween(int min, int max) {
    return rand() % (max - min + 1) + min;
}

void SeedFsm::restartWander() {
    currentState = WANDER;
    startWanderX = myRobot->getX();
    startWanderY = myRobot->getY();
}

void SeedFsm::printState(FILE *out) const {
    fprintf(out, " %d %.17g %.17g %.17g", obstacleLeft ? 1 : 0, startWanderX, startWanderY,
            wanderDistance);
}

bool SeedFsm::mayFollow(int) const {
    return true;
}

double SeedFsm::followFrontLimit() const {
    return OBSTACLE_DISTANCE + 1000;
}

void SeedFsm::wander(double distance) {
    speed = FULL_SPEED;
    deltaHeading = 0;
    if (frontSonar < OBSTACLE_DISTANCE + 1000) {
        currentState = OBSTACLE_INFRONT;
        obstacleLeft = leftSonar < rightSonar;
    } else if (leftSonar < FIND_WALL_DISTANCE && mayFollow(0)) {
        currentState = FOLLOW_WALL_LEFT;
    } else if (rightSonar < FIND_WALL_DISTANCE && mayFollow(1)) {
        currentState = FOLLOW_WALL_RIGHT;
    }
    if (currentState == WANDER && distance > wanderDistance) {
        currentState = TURN_RANDOMLY;
        startedRandom.setToNow();
    }
}

void SeedFsm::obstacleInFront() {
    speed = 0;
    deltaHeading = obstacleLeft ? -30 : 30;
    if (frontSonar >= OBSTACLE_DISTANCE + 1000) {
        restartWander();
    }
}

void SeedFsm::turnRandomly() {
    speed = 0;
    deltaHeading = randomBetween(20, 160);
    if (randomBetween(0, 1) == 0) {
        deltaHeading = -deltaHeading;
    }
    if (startedRandom.mSecSince() > 2000) {
        restartWander();
        wanderDistance = randomBetween(500, 1500);
    }
}

void SeedFsm::follow(int side) {
    double reading = side == 0 ? leftSonar : rightSonar;
    speed = FULL_SPEED;
    if (reading < 2 * FOLLOW_WALL_DISTANCE) {
        double turn = followTurn(side, reading);
        deltaHeading = side == 0 ? -turn : turn;
    } else {
        restartWander();
        wanderDistance = randomBetween(500, 1500);
    }
    if (frontSonar < followFrontLimit()) {
        currentState = OBSTACLE_INFRONT;
        speed = 0;
        deltaHeading = 0;
        obstacleLeft = leftSonar < rightSonar;
    }
}

void SeedFsm::readSectors() {
    leftSonar = myRobot->getClosestSonarRange(-20, 100);
    rightSonar = myRobot->getClosestSonarRange(-100, 20);
    frontSonar = myRobot->getClosestSonarRange(-20, 20);
}

ArActionDesired *SeedFsm::fire(ArActionDesired) {
    readSectors();
    double dx = myRobot->getX() - startWanderX, dy = myRobot->getY() - startWanderY;
    double distance = sqrt(dx * dx + dy * dy);
    beforeStates();

    switch (currentState) {
    case WANDER:
        wander(distance);
        break;
    case OBSTACLE_INFRONT:
        obstacleInFront();
        break;
    case TURN_RANDOMLY:
        turnRandomly();
        break;
    case FOLLOW_WALL_LEFT:
        follow(0);
        break;
    case FOLLOW_WALL_RIGHT:
        follow(1);
        break;
    case RECOVER:
        otherState();
        break;
    }

    // A wall's memory is forgotten when its FOLLOW episode ends.
    if (currentState != FOLLOW_WALL_LEFT) {
        forgetWall(0);
    }
    if (currentState != FOLLOW_WALL_RIGHT) {
        forgetWall(1);
    }

    desiredState.reset();
    desiredState.setVel(speed);
    desiredState.setDeltaHeading(deltaHeading);
    return &desiredState;
}
